"""The Katana curvature features under two quadric fits, per object.

Reads a campaign log (for the ground-truth labels, scoring only) and the
`features-katana.csv` of one or more `afford perceive` runs over the
campaign's kept trial folders (`afford campaign --keep-frames`), e.g. one
per `--curvature-fit`. Prints, per run, the median and interquartile range
of the global curvatures O3b and O4b per object, and the accuracy of a
logistic regression (standardised features) predicting the label from the
input view X^{a,b} = {O1a..O9a, O3b, O4b} under leave-one-object-out
cross-validation. A check on the features, not part of any test.

    pip install pandas scikit-learn
    afford campaign --sensors realistic --keep-frames --out out/k
    afford perceive --frames out/k/trials --out out/k-ls
    afford perceive --frames out/k/trials --out out/k-bw --curvature-fit biweight
    python3 tools/analysis/curvature_fit.py out/k/campaign.jsonl out/k-ls out/k-bw
"""
import json
import sys

import pandas as pd
from sklearn.linear_model import LogisticRegression
from sklearn.model_selection import GroupKFold, cross_val_score
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler


def labels(log):
    out = {}
    with open(log) as f:
        for line in f:
            r = json.loads(line)
            if "trial" in r and r.get("truth"):
                out[r["trial"]] = (r["object"], r["truth"]["label"])
    return out


def main():
    truth = labels(sys.argv[1])
    xab = [f"O{i}a" for i in range(1, 10)] + ["O3b", "O4b"]
    for run in sys.argv[2:]:
        d = pd.read_csv(f"{run}/features-katana.csv")
        d["index"] = d["trial"].str.split("-").str[0].astype(int)
        d["object"] = d["index"].map(lambda t: truth[t][0])
        d["label"] = d["index"].map(lambda t: truth[t][1])
        print(f"== {run}: {len(d)} trials")
        rows = []
        for obj, g in d.groupby("object", sort=False):
            cells = [obj]
            for c in ["O4b", "O3b"]:
                q = g[c].quantile([0.25, 0.5, 0.75])
                cells.append(f"{q[0.5]:.3g} [{q[0.25]:.3g}, {q[0.75]:.3g}]")
            rows.append(cells)
        print(pd.DataFrame(rows, columns=["object", "O4b", "O3b"]).to_string(index=False))
        ok = d.dropna(subset=xab)
        groups = ok["object"]
        model = make_pipeline(StandardScaler(), LogisticRegression(max_iter=5000))
        s = cross_val_score(model, ok[xab].values, ok["label"], groups=groups, cv=GroupKFold(groups.nunique()))
        print(f"X^ab LOOOCV logistic-regression accuracy {s.mean():.3f} ({len(ok)} trials with every feature)")
        print(f"  per left-out object {dict(zip(sorted(groups.unique()), s.round(2).tolist()))}")


if __name__ == "__main__":
    main()
