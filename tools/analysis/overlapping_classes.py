"""Writes a labelled CSV on which no class holds a region of its own.

Six classes of 70, 76, 17, 13, 10 and 29 samples (the sizes of an imbalanced
six-class set), all drawn from one 9-dimensional Gaussian (mean 0.5, s.d.
0.1 in every feature, seed 7). Supervised LVQ1 with a constant rate collapses
on it (docs/results/table-7.2.md, "Collapsed learners"):

    python3 tools/analysis/overlapping_classes.py out/overlapping.csv
    cargo run --release -- cv --data out/overlapping.csv --label label \
        --learners LVQ1 --regimes random-1,random-300 --out out/cv-overlapping
"""
import csv
import os
import sys

import numpy as np


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    rng = np.random.default_rng(7)
    sizes = [70, 76, 17, 13, 10, 29]
    rows = []
    for c, n in enumerate(sizes):
        for x in 0.5 + rng.normal(0.0, 0.1, (n, 9)):
            rows.append([f"{v:.6f}" for v in x] + [f"c{c}"])
    os.makedirs(os.path.dirname(sys.argv[1]) or ".", exist_ok=True)
    with open(sys.argv[1], "w", newline="") as f:
        w = csv.writer(f)
        w.writerow([f"f{i}" for i in range(9)] + ["label"])
        w.writerows(rows)
    print(f"wrote {sys.argv[1]}: {len(rows)} samples, 9 features, 6 classes")


if __name__ == "__main__":
    main()
