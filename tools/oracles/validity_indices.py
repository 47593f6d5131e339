#!/usr/bin/env python3
"""Oracle for the cluster validity indices of `afford_learner::meta`.

Generates a handful of fixed point sets with fixed cluster assignments,
computes scikit-learn's Davies-Bouldin, Calinski-Harabasz and silhouette
values on them (plus two independent NumPy brute-force references: Dunn's
index and the per-cluster silhouette aggregate of Ridge (2014) Eq. 4.31),
and writes `crates/learner/fixtures/validity_indices.json`.

The Rust tests only read the JSON (through `include_str!`), so `cargo test`
never needs Python. Regenerate with

    pip install scikit-learn numpy
    python3 tools/oracles/validity_indices.py

The output is deterministic for a given NumPy / scikit-learn version (the
point sets come from a seeded `numpy.random.default_rng`).
"""

from __future__ import annotations

import json
import pathlib

import numpy as np
import sklearn
from sklearn.metrics import (
    calinski_harabasz_score,
    davies_bouldin_score,
    silhouette_samples,
    silhouette_score,
)

ROOT = pathlib.Path(__file__).resolve().parents[2]
OUT = ROOT / "crates" / "learner" / "fixtures" / "validity_indices.json"


def exact_distances(x: np.ndarray) -> np.ndarray:
    """Pairwise Euclidean distances by explicit differences (no dot trick)."""
    diff = x[:, None, :] - x[None, :, :]
    return np.sqrt((diff**2).sum(axis=2))


def dunn_bruteforce(x: np.ndarray, labels: np.ndarray, k: int) -> float:
    """Dunn (1974): min single-linkage distance / max complete diameter."""
    d = exact_distances(x)
    max_diam = 0.0
    for c in range(k):
        idx = np.flatnonzero(labels == c)
        max_diam = max(max_diam, float(d[np.ix_(idx, idx)].max()))
    min_sep = np.inf
    for c in range(k):
        for e in range(c + 1, k):
            a = np.flatnonzero(labels == c)
            b = np.flatnonzero(labels == e)
            min_sep = min(min_sep, float(d[np.ix_(a, b)].min()))
    return min_sep / max_diam


def blobs(rng, centres, sizes, sd):
    pts, lab = [], []
    for c, (centre, m) in enumerate(zip(centres, sizes)):
        centre = np.asarray(centre, dtype=float)
        pts.append(centre + sd * rng.standard_normal((m, centre.size)))
        lab += [c] * m
    x = np.vstack(pts)
    lab = np.asarray(lab)
    # Shuffle so that clusters are not contiguous in the flat layout.
    perm = rng.permutation(len(lab))
    return x[perm], lab[perm]


def make_sets():
    rng = np.random.default_rng(20140101)
    sets = []

    # 1. The hand-computed 1-D example of the Rust tests.
    x = np.array([[0.0], [2.0], [9.0], [10.0], [11.0]])
    sets.append(("hand_1d", x, np.array([0, 0, 1, 1, 1]), 2))

    # 2. 2-D, three clusters, one of them a singleton.
    x, lab = blobs(rng, [[0, 0], [4, 1], [1, 5]], [6, 5, 1], 0.7)
    sets.append(("singleton_2d", x, lab, 3))

    # 3. 2-D, four clusters of unequal size (Eq. 4.31 != silhouette_score).
    x, lab = blobs(rng, [[0, 0], [3, 0], [0, 3], [3, 3]], [3, 8, 12, 5], 0.8)
    sets.append(("unequal_2d", x, lab, 4))

    # 4. 5-D, three clusters.
    centres = rng.uniform(-4, 4, size=(3, 5))
    x, lab = blobs(rng, centres, [7, 9, 8], 1.0)
    sets.append(("blobs_5d", x, lab, 3))

    # 5. 5-D, random labels on unstructured data (negative silhouettes).
    x = rng.standard_normal((20, 5))
    lab = np.concatenate([np.arange(4), rng.integers(0, 4, size=16)])
    rng.shuffle(lab)
    sets.append(("random_labels_5d", x, lab, 4))

    # 6. 12-D, 49 points (a codebook-sized set), three clusters.
    centres = rng.uniform(0, 1, size=(3, 12))
    x, lab = blobs(rng, centres, [17, 16, 16], 0.15)
    sets.append(("codebook_12d", x, lab, 3))

    # 7. 12-D, five clusters, one a singleton.
    centres = rng.uniform(-2, 2, size=(5, 12))
    x, lab = blobs(rng, centres, [10, 12, 1, 14, 12], 0.6)
    sets.append(("singleton_12d", x, lab, 5))

    return sets


def main() -> None:
    cases = []
    for name, x, lab, k in make_sets():
        assert sorted(set(lab.tolist())) == list(range(k)), name
        s = silhouette_samples(x, lab)
        # sklearn's default Euclidean distances use the dot-product trick;
        # check they agree with exact differences so the fixture is not
        # testing rounding noise.
        s_exact = silhouette_samples(exact_distances(x), lab, metric="precomputed")
        assert np.max(np.abs(s - s_exact)) < 1e-12, (name, np.max(np.abs(s - s_exact)))
        per_cluster = [float(s[lab == c].mean()) for c in range(k)]
        cases.append(
            {
                "name": name,
                "dim": int(x.shape[1]),
                "k": int(k),
                "points": [float(v) for v in x.ravel()],
                "assignments": [int(v) for v in lab],
                "davies_bouldin": float(davies_bouldin_score(x, lab)),
                "calinski_harabasz": float(calinski_harabasz_score(x, lab)),
                "silhouette_samples": [float(v) for v in s],
                "silhouette_score": float(silhouette_score(x, lab)),
                "silhouette_index": float(np.mean(per_cluster)),
                "dunn": dunn_bruteforce(x, lab, k),
            }
        )
    doc = {
        "generator": "tools/oracles/validity_indices.py",
        "sklearn_version": sklearn.__version__,
        "numpy_version": np.__version__,
        "notes": (
            "davies_bouldin, calinski_harabasz, silhouette_samples and "
            "silhouette_score are scikit-learn's; silhouette_index is Eq. 4.31 "
            "(mean over clusters of the per-cluster mean of sklearn's "
            "silhouette_samples); dunn is a NumPy brute-force Dunn (1974) index."
        ),
        "cases": cases,
    }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(doc, indent=1) + "\n")
    print(f"wrote {OUT} ({len(cases)} cases)")


if __name__ == "__main__":
    main()
