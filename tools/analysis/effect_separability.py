"""How well the ground-truth labels of a campaign separate in each view.

Reads a campaign export (`afford campaign export`) and prints, under
leave-one-object-out cross-validation, the accuracy of a logistic regression
(standardised features; a missing value, NaN in the export, replaced by the
training folds' median) predicting the label from the effect features and
from the object features, with the accuracy on each left-out object, and
the per-label and per-object means of the effect features. It is a check
on the data a campaign produced, not part of any test.

    pip install pandas scikit-learn
    python3 tools/analysis/effect_separability.py out/campaign/dataset.csv 'O1a..O9a,O3b,O4b'
"""
import sys

import pandas as pd
from sklearn.impute import SimpleImputer
from sklearn.linear_model import LogisticRegression
from sklearn.model_selection import LeaveOneGroupOut, cross_val_score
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
    # LeaveOneGroupOut leaves the objects out in sorted order.
    names = sorted(groups.unique())
    for name, cols in [("effect features", effects), ("object features", objects)]:
        model = make_pipeline(
            SimpleImputer(strategy="median"), StandardScaler(), LogisticRegression(max_iter=5000)
        )
        s = cross_val_score(model, d[cols].values, d["label"], groups=groups, cv=LeaveOneGroupOut())
        missing = int(d[cols].isna().any(axis=1).sum())
        per = ", ".join(f"{o} {a:.2f}" for o, a in zip(names, s))
        print(f"{name:16} LOOOCV logistic-regression accuracy {s.mean():.3f} ({missing} rows with a missing value)")
        print(f"{'':16} per left-out object: {per}")
    pd.set_option("display.width", 200)
    print(d.groupby("label")[effects].mean().round(4).to_string())
    print(d.groupby("object")[effects].mean().round(4).to_string())


if __name__ == "__main__":
    main()
