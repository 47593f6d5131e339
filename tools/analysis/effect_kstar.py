"""How many clusters the effect features of a campaign hold, before any learner.

Reads a campaign export (`afford campaign export`), scales the chosen effect
columns to [0, 1] (min-max over the campaign, as the learner's codebook sees
them), runs k-means (10 restarts, scikit-learn) for k = 2..10 on the pushes
themselves, and prints the silhouette, Calinski-Harabasz and Davies-Bouldin
index of each k and the best k of each. It then prints which objects the
k = 2 partition and the silhouette's best partition put together. It is a check
on the data a campaign produced (is "two behaviours" the data's own coarsest
structure?), not part of any test.

    pip install pandas scikit-learn
    python3 tools/analysis/effect_kstar.py out/campaign/dataset.csv 'E1a..E3d'
"""
import sys

import numpy as np
import pandas as pd
from sklearn.cluster import KMeans
from sklearn.metrics import calinski_harabasz_score, davies_bouldin_score, silhouette_score

from effect_separability import columns  # the same column ranges (`E1a..E3d`)


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    df = pd.read_csv(sys.argv[1])
    cols = columns(df, sys.argv[2])
    x = df[cols].to_numpy(dtype=float)
    keep = ~np.isnan(x).any(axis=1)
    x, objects = x[keep], df.loc[keep, "object"].to_numpy()
    span = x.max(axis=0) - x.min(axis=0)
    x = (x - x.min(axis=0)) / np.where(span > 0, span, 1.0)
    print(f"{len(x)} pushes, {len(cols)} effect features ({sys.argv[2]})")
    print(" k  silhouette  Calinski-Harabasz  Davies-Bouldin")
    rows, parts = [], {}
    for k in range(2, 11):
        labels = KMeans(k, n_init=10, random_state=0).fit(x).labels_
        parts[k] = labels
        rows.append((k, silhouette_score(x, labels), calinski_harabasz_score(x, labels), davies_bouldin_score(x, labels)))
        print(f"{k:2d}  {rows[-1][1]:10.3f}  {rows[-1][2]:17.1f}  {rows[-1][3]:14.3f}")
    best_sil = max(rows, key=lambda r: r[1])[0]
    print(
        f"best k: silhouette {best_sil}, Calinski-Harabasz {max(rows, key=lambda r: r[2])[0]}, "
        f"Davies-Bouldin {min(rows, key=lambda r: r[3])[0]}"
    )
    for k in sorted({2, best_sil}):
        print(f"\nobjects by cluster, k = {k}:")
        print(pd.crosstab(objects, parts[k]).to_string())


if __name__ == "__main__":
    main()
