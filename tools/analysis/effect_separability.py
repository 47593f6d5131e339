"""How well the ground-truth labels of a campaign separate in each view.

Reads a campaign export (`afford campaign export`) and prints, under
leave-one-object-out cross-validation, the accuracy of a logistic regression
(standardised features) predicting the label from the effect features and
from the object features, and the per-label and per-object means of the effect features.
It is a check on the data a campaign produced, not part of any test.

    pip install pandas scikit-learn
    python3 tools/analysis/effect_separability.py out/campaign/dataset.csv 'O1a..O9a,O3b,O4b'
"""
import sys

import pandas as pd
from sklearn.linear_model import LogisticRegression
from sklearn.model_selection import GroupKFold, cross_val_score
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler


def columns(df, spec):
    out = []
    for item in spec.split(","):
        if ".." in item:
            a, b = item.split("..")
            cols = list(df.columns)
            out += cols[cols.index(a) : cols.index(b) + 1]
        else:
            out.append(item)
    return out


def main():
    path = sys.argv[1]
    object_spec = sys.argv[2] if len(sys.argv) > 2 else None
    d = pd.read_csv(path)
    effects = [c for c in d.columns if c.startswith("E")]
    objects = columns(d, object_spec) if object_spec else [c for c in d.columns if c.startswith("O")]
    groups = d["object"]
    folds = GroupKFold(n_splits=groups.nunique())
    for name, cols in [("effect features", effects), ("object features", objects)]:
        model = make_pipeline(StandardScaler(), LogisticRegression(max_iter=5000))
        s = cross_val_score(model, d[cols].values, d["label"], groups=groups, cv=folds)
        print(f"{name:16} LOOOCV logistic-regression accuracy {s.mean():.3f}  per left-out object {s.round(2).tolist()}")
    pd.set_option("display.width", 200)
    print(d.groupby("label")[effects].mean().round(4).to_string())
    print(d.groupby("object")[effects].mean().round(4).to_string())


if __name__ == "__main__":
    main()
