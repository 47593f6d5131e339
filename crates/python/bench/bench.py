"""Timing of the Python bindings beside sklearn-lvq's GlvqModel and MiniSom,
in one run (docs/performance.md, "Python bindings").

    python crates/python/bench/bench.py [--quick]

needs `afford` (this repository's wheel), `sklearn-lvq` 1.1.1 and `minisom`
in the same environment; sklearn-lvq fits only with numpy < 2 and
scipy < 1.11 (e.g. numpy 1.26.4, scipy 1.10.1, scikit-learn 1.3.2):

    python3 -m venv /tmp/bench && /tmp/bench/bin/pip install numpy==1.26.4 \\
        scipy==1.10.1 scikit-learn==1.3.2 sklearn-lvq==1.1.1 minisom ./crates/python

It measures

1. the Python call overhead of `partial_fit` on one sample: the time per
   call of `est.partial_fit(x, y)` with a 1-row array, minus the per-sample
   time of the same Rust steps run in one native call over a batch;
2. one online SOM-phase step per sample: afford's two-view step from
   Python beside MiniSom's one-view `update` on the same 7×7 hexagonal map;
3. `fit` of GLVQ on 50,000 × 12 five-class data beside sklearn-lvq's
   GlvqModel, with the accuracy of both on 10,000 held-out samples.

Every figure is the median of several repeats; every random draw is seeded.
"""

import argparse
import json
import os
import platform
import statistics
import sys
import time

import numpy as np

import afford
from afford import _afford


def median_time(f, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def untrained(learner, X, Y, planned, switch, fixed_output_metric=False):
    """A 7×7 hexagonal learner whose scaling is fitted on all of (X, Y), as
    `fit` fits it, before it has seen a sample."""
    est = afford.SelfSupervisedLearner(learner=learner, switch=switch, seed=1)
    est._core = _afford.SelfSupervisedCore(
        X, Y, learner=learner, rows=7, cols=7, lattice="hexagonal", switch=switch, planned=planned,
        beta=None, fixed_output_metric=fixed_output_metric, output_every=len(X), scaling="fitted",
        edge_votes="ignore", seed=1, culling=False,
        input_names=[f"x{i}" for i in range(1, X.shape[1] + 1)],
        output_names=[f"y{i}" for i in range(1, Y.shape[1] + 1)],
    )
    est._publish()
    return est


def per_call_overhead(make, X, Y, repeats, label):
    """Per-sample time of `partial_fit` called once per 1-row sample, of the
    same steps in one native call, and their difference (µs)."""
    rows_x = [X[i : i + 1] for i in range(len(X))]  # the samples, as a caller holds them
    rows_y = [Y[i : i + 1] for i in range(len(Y))]

    def one_by_one():
        est = make()
        pf = est.partial_fit
        for x, y in zip(rows_x, rows_y):
            pf(x, y)
        return est

    def batch():
        est = make()
        est._core.partial_fit(X, Y)  # the same Rust steps, one native call
        return est

    # Both paths must train the same model.
    assert one_by_one()._core.to_json() == batch()._core.to_json(), label
    n = len(X)
    t_call = median_time(one_by_one, repeats) / n * 1e6
    t_rust = median_time(batch, repeats) / n * 1e6
    return {"per_call_us": t_call, "rust_step_us": t_rust, "overhead_us": t_call - t_rust}


def bench_partial_fit(quick):
    rng = np.random.default_rng(0)
    n = 2_000 if quick else 20_000
    repeats = 3 if quick else 7
    X, Y, _ = afford.three_class_dual_view(1)
    Xs = X[rng.integers(0, len(X), n)]
    Ys = Y[rng.integers(0, len(Y), n)][:, :12]
    out = {}
    # Self-supervised: one Alg. 5 step in each phase of the input view.
    for learner, phase, epochs, switch in (
        ("SSLVQ", "SOM phase", 10_000, 0.99),
        ("SSLVQ", "SS-LVQ1 phase", 1, 0.01),
        ("SSGLVQ", "SS-GLVQ phase", 1, 0.01),
    ):
        def make_fitted(learner=learner, epochs=epochs, switch=switch):
            est = untrained(learner, Xs, Ys, planned=epochs * n, switch=switch)
            if switch < 0.5:  # into the second phase before timing
                est._core.partial_fit(Xs[: n // 50], Ys[: n // 50])
            return est

        out[f"SelfSupervisedLearner {learner}, {phase}"] = per_call_overhead(make_fitted, Xs, Ys, repeats, learner)
    # Supervised GLVQ, one update with its label.
    Xg = rng.normal(size=(n, 12))
    yg = rng.integers(0, 5, n)
    base = afford.GLVQ(random_state=0).fit(Xg[:500], yg[:500])

    def make_glvq():
        import copy

        return copy.deepcopy(base)

    rows_x = [Xg[i : i + 1] for i in range(n)]
    rows_y = [yg[i : i + 1] for i in range(n)]

    def glvq_one_by_one():
        est = make_glvq()
        pf = est.partial_fit
        for x, y in zip(rows_x, rows_y):
            pf(x, y)
        return est

    def glvq_batch():
        est = make_glvq()
        est._core.partial_fit(Xg, yg.astype(np.int64))
        return est

    assert glvq_one_by_one()._core.to_json() == glvq_batch()._core.to_json()
    t_call = median_time(glvq_one_by_one, repeats) / n * 1e6
    t_rust = median_time(glvq_batch, repeats) / n * 1e6
    out["GLVQ (supervised), 5 classes, 12-D"] = {
        "per_call_us": t_call,
        "rust_step_us": t_rust,
        "overhead_us": t_call - t_rust,
    }
    return out


def bench_som(quick):
    from minisom import MiniSom

    rng = np.random.default_rng(0)
    n = 2_000 if quick else 20_000
    repeats = 3 if quick else 5
    X = rng.random((n, 13))
    Y = rng.random((n, 12))
    rows_x = [X[i : i + 1] for i in range(n)]
    rows_y = [Y[i : i + 1] for i in range(n)]

    def afford_som():
        est = untrained("SOM⇔SOM", X, Y, planned=n, switch=0.5, fixed_output_metric=True)
        pf = est.partial_fit
        for x, y in zip(rows_x, rows_y):
            pf(x, y)

    def minisom():
        som = MiniSom(7, 7, 13, sigma=2.0, learning_rate=0.2, topology="hexagonal", random_seed=0)
        for t, x in enumerate(X):
            som.update(x, som.winner(x), t, n)

    t_afford = median_time(afford_som, repeats) / n * 1e6
    t_minisom = median_time(minisom, repeats) / n * 1e6
    return {
        "afford SOM⇔SOM step from Python (two views, 13-D + 12-D), µs": t_afford,
        "MiniSom winner + update (one view, 13-D), µs": t_minisom,
        "ratio": t_minisom / t_afford,
    }


def bench_glvq_fit(quick):
    from sklearn.datasets import make_classification
    from sklearn.preprocessing import StandardScaler
    from sklearn_lvq import GlvqModel

    n_train = 5_000 if quick else 50_000
    X, y = make_classification(
        n_samples=n_train + 10_000, n_features=12, n_informative=8, n_redundant=2, n_classes=5,
        n_clusters_per_class=1, class_sep=1.5, random_state=0,
    )
    X = StandardScaler().fit_transform(X)
    Xtr, ytr, Xte, yte = X[:n_train], y[:n_train], X[n_train:], y[n_train:]
    out = {"n_train": n_train, "n_test": len(Xte), "features": 12, "classes": 5}

    t0 = time.perf_counter()
    ref = GlvqModel(prototypes_per_class=1, random_state=0).fit(Xtr, ytr)
    out["sklearn-lvq GlvqModel (L-BFGS, default max_iter=2500)"] = {
        "fit_s": time.perf_counter() - t0,
        "accuracy": float(ref.score(Xte, yte)),
    }
    repeats = 3
    for label, est in (
        ("afford GLVQ, 1 epoch, glvq_sigmoid='steep-10-unsquared', alpha=0.05",
         afford.GLVQ(max_iter=1, alpha=0.05, glvq_sigmoid="steep-10-unsquared", random_state=0)),
        ("afford GLVQ, 5 epochs, glvq_sigmoid='steep-10-unsquared', alpha=0.05",
         afford.GLVQ(max_iter=5, alpha=0.05, glvq_sigmoid="steep-10-unsquared", random_state=0)),
        ("afford GLVQ, 5 epochs, glvq_sigmoid='constant', alpha=0.05",
         afford.GLVQ(max_iter=5, alpha=0.05, glvq_sigmoid="constant", random_state=0)),
        ("afford GLVQ, 5 epochs, defaults otherwise (authors-code sigmoid, alpha=0.1)",
         afford.GLVQ(max_iter=5, random_state=0)),
    ):
        t = median_time(lambda est=est: est.fit(Xtr, ytr), repeats)
        out[label] = {"fit_s": t, "accuracy": float(est.score(Xte, yte))}
    ref_t = out["sklearn-lvq GlvqModel (L-BFGS, default max_iter=2500)"]["fit_s"]
    for k, v in out.items():
        if isinstance(v, dict) and k.startswith("afford"):
            v["speed-up"] = ref_t / v["fit_s"]
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="smaller sizes, fewer repeats (a smoke test)")
    ap.add_argument("--json", help="also write the figures to this file")
    a = ap.parse_args()
    import sklearn

    env = {
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "scikit-learn": sklearn.__version__,
        "machine": platform.machine(),
        "load average": os.getloadavg(),
    }
    figures = {"environment": env}
    for name, f in (
        ("partial_fit overhead per call", bench_partial_fit),
        ("online SOM step", bench_som),
        ("GLVQ fit, 50,000 x 12, five classes", bench_glvq_fit),
    ):
        t0 = time.perf_counter()
        figures[name] = f(a.quick)
        print(f"== {name} ({time.perf_counter() - t0:.0f} s)")
        print(json.dumps(figures[name], indent=2, ensure_ascii=False))
    figures["environment"]["load average after"] = os.getloadavg()
    print("== environment")
    print(json.dumps(figures["environment"], indent=2))
    if a.json:
        with open(a.json, "w", encoding="utf-8") as fh:
            json.dump(figures, fh, indent=2, ensure_ascii=False)


if __name__ == "__main__":
    main()
