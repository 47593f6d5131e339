"""afford.SelfSupervisedLearner: the command line's result bit for bit,
array layouts, missing values, persistence and bad inputs."""

import pickle
import subprocess

import numpy as np
import pytest

import afford


def cli_learn(afford_bin, tmp_path, *args):
    out = tmp_path / "cli.json"
    subprocess.run(
        [str(afford_bin), "learn", "--seed", "3", "--test-fraction", "0", "--save", str(out), *args],
        check=True,
        capture_output=True,
        cwd=tmp_path,
    )
    return out.read_text(encoding="utf-8")


def test_reproduces_the_command_line_bit_for_bit(afford_bin, tmp_path, three_class):
    # `afford learn --seed 3` trains on the three-class set it generates from
    # seed 3; --test-fraction 0 trains on all 99 pairs, in the file's order.
    X, Y, labels = three_class
    cli = cli_learn(afford_bin, tmp_path)
    est = afford.SelfSupervisedLearner(seed=3).fit(X, Y)
    est.save(tmp_path / "py.json")
    assert (tmp_path / "py.json").read_text(encoding="utf-8") == cli
    assert est.n_classes_ == 3
    s = est.score(X, Y, labels)
    assert s["k_star"] == 3 and s["discovery"] > 0.9 and s["prediction"] > 0.8, s


def test_reproduces_a_relevance_learner_of_the_command_line(afford_bin, tmp_path, three_class):
    X, Y, _ = three_class
    cli = cli_learn(
        afford_bin, tmp_path, "--learner", "SSFC2GLVQ", "--epochs", "4", "--rows", "5", "--cols", "4",
        "--lattice", "rectangular", "--switch", "0.5",
    )
    est = afford.SelfSupervisedLearner(
        learner="SSFC2GLVQ", epochs=4, rows=5, cols=4, lattice="rectangular", switch=0.5, seed=3
    ).fit(X, Y)
    assert est._core.to_json() == cli
    loaded = afford.SelfSupervisedLearner.load(tmp_path / "cli.json")
    assert loaded.notation_ == "(SOM → FC2GLVQ) ⇔ SOM"
    np.testing.assert_array_equal(loaded.predict(X), est.predict(X))


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
@pytest.mark.parametrize("order", ["C", "F"])
def test_layouts_and_dtypes_give_the_same_model(three_class, dtype, order):
    X, Y, _ = three_class
    X32 = X.astype(dtype)
    Y32 = Y.astype(dtype)
    ref = afford.SelfSupervisedLearner(epochs=3, seed=1).fit(X32.astype(np.float64), Y32.astype(np.float64))
    est = afford.SelfSupervisedLearner(epochs=3, seed=1).fit(
        np.asarray(X32, order=order), np.asarray(Y32, order=order)
    )
    assert est._core.to_json() == ref._core.to_json()
    got = est.predict(np.asarray(X32, order=order))
    np.testing.assert_array_equal(got, ref.predict(X32.astype(np.float64)))


def test_c_contiguous_float64_is_read_in_place():
    core = afford._afford.SelfSupervisedCore
    a = np.zeros((4, 3))
    assert core.reads_in_place(a)
    assert not core.reads_in_place(np.asfortranarray(a))
    assert not core.reads_in_place(a.astype(np.float32))
    assert not core.reads_in_place(np.zeros((4, 6))[:, ::2])


def test_shapes(three_class):
    X, Y, _ = three_class
    est = afford.SelfSupervisedLearner(epochs=5, rows=4, cols=4, seed=2).fit(X, Y)
    k = est.n_classes_
    assert est.predict(X).shape == (99,)
    assert est.predict(X).dtype == np.int64
    assert est.predict_proba(X).shape == (99, k)
    assert est.predict(X[:1]).shape == (1,)
    assert est.output_clusters(Y).shape == (99,)
    assert est.input_relevances_.shape == (13,) and est.output_relevances_.shape == (13,)
    assert est.input_prototypes_.shape == (16, 13) and est.output_prototypes_.shape == (16, 13)
    assert est.n_features_in_ == 13 and est.n_output_features_ == 13
    assert est.n_samples_seen_ == 5 * 99
    assert est.feature_names_ == ([f"x{i}" for i in range(1, 14)], [f"y{i}" for i in range(1, 14)])
    p = est.predict_proba(X)
    known = ~np.isnan(p).any(axis=1)
    np.testing.assert_allclose(p[known].sum(axis=1), 1.0)


def test_nan_means_missing(three_class):
    X, Y, labels = three_class
    Xm, Ym = X.copy(), Y.copy()
    rng = np.random.default_rng(0)
    Xm[rng.random(X.shape) < 0.1] = np.nan
    Ym[rng.random(Y.shape) < 0.1] = np.nan
    est = afford.SelfSupervisedLearner(seed=3).fit(Xm, Ym)
    assert np.isfinite(est.input_prototypes_).all()
    pred = est.predict(Xm)
    assert (pred >= -1).all() and (pred < est.n_classes_).all()
    s = est.score(Xm, Ym, labels)
    assert s["discovery"] > 0.5, s
    # one known feature is enough; a row with none is an error
    one = np.full((1, 13), np.nan)
    one[0, 4] = X[0, 4]
    assert est.predict(one).shape == (1,)
    with pytest.raises(ValueError, match="no known feature"):
        est.predict(np.full((1, 13), np.nan))


def test_partial_fit_after_load_continues_the_same_run(three_class, tmp_path):
    X, Y, _ = three_class
    whole = afford.SelfSupervisedLearner(epochs=2, seed=5)
    whole.partial_fit(X, Y)
    whole.partial_fit(X, Y)
    first = afford.SelfSupervisedLearner(epochs=2, seed=5)
    first.partial_fit(X, Y)
    first.save(tmp_path / "half.json")
    resumed = afford.SelfSupervisedLearner.load(tmp_path / "half.json")
    for i in range(len(X)):  # one sample at a time, as a robot would
        resumed.partial_fit(X[i : i + 1], Y[i : i + 1])
    assert resumed._core.to_json() == whole._core.to_json()
    assert resumed.n_samples_seen_ == 2 * 99


def test_pickling_goes_through_the_json_model(three_class):
    X, Y, _ = three_class
    est = afford.SelfSupervisedLearner(epochs=3, seed=4, culling=True).fit(X, Y)
    state = est.__getstate__()
    assert "_core" not in state and state["_core_json"].startswith('{"format":"afford-learner"')
    back = pickle.loads(pickle.dumps(est))
    assert back.get_params() == est.get_params()
    np.testing.assert_array_equal(back.predict(X), est.predict(X))
    back.partial_fit(X, Y)
    est.partial_fit(X, Y)
    assert back._core.to_json() == est._core.to_json()
    assert est._core is not None  # pickling left the original intact


def test_same_seed_same_model_other_seed_other_model(three_class):
    X, Y, _ = three_class
    a = afford.SelfSupervisedLearner(epochs=2, seed=8).fit(X, Y)
    b = afford.SelfSupervisedLearner(epochs=2, seed=8).fit(X, Y)
    c = afford.SelfSupervisedLearner(epochs=2, seed=9).fit(X, Y)
    assert a._core.to_json() == b._core.to_json() != c._core.to_json()


@pytest.mark.parametrize(
    "learner", ["SOM⇔SOM", "SSSOM", "SSLVQ", "SSGLVQ", "SSRLVQ1", "SSGRLVQ", "SSFC2LVQ1", "(SOM -> FC2GLVQ) <=> SOM"]
)
def test_every_learner_of_the_command_line(three_class, learner):
    X, Y, _ = three_class
    est = afford.SelfSupervisedLearner(learner=learner, epochs=3, rows=4, cols=4).fit(X, Y)
    assert est.predict(X).shape == (99,)


def test_online_scaling_from_the_first_sample(three_class):
    X, Y, _ = three_class
    est = afford.SelfSupervisedLearner(scaling="online", epochs=1, rows=3, cols=3)
    for i in range(len(X)):
        est.partial_fit(X[i : i + 1], Y[i : i + 1])
    assert est.n_samples_seen_ == 99


class TestBadInputs:
    def test_predict_before_fit(self, three_class):
        with pytest.raises(ValueError, match="not fitted"):
            afford.SelfSupervisedLearner().predict(three_class[0])
        with pytest.raises(ValueError, match="not fitted"):
            afford.SelfSupervisedLearner().save("never.json")

    @pytest.mark.parametrize("shape", [(99,), (99, 13, 1)])
    def test_wrong_dimensionality(self, three_class, shape):
        X, Y, _ = three_class
        with pytest.raises(ValueError):
            afford.SelfSupervisedLearner(epochs=1).fit(np.zeros(shape), Y)
        est = afford.SelfSupervisedLearner(epochs=1).fit(X, Y)
        with pytest.raises(ValueError):
            est.predict(np.zeros(shape))

    def test_wrong_feature_count(self, three_class):
        X, Y, _ = three_class
        est = afford.SelfSupervisedLearner(epochs=1).fit(X, Y)
        with pytest.raises(ValueError, match="features"):
            est.predict(X[:, :5])
        with pytest.raises(ValueError, match="features"):
            est.partial_fit(X[:, :5], Y[:, :5])
        with pytest.raises(ValueError, match="same number of rows"):
            est.partial_fit(X[:4], Y[:3])

    @pytest.mark.parametrize("bad", [np.inf, -np.inf])
    def test_non_finite_values_other_than_nan(self, three_class, bad):
        X, Y, _ = three_class
        Xb = X.copy()
        Xb[3, 2] = bad
        with pytest.raises(ValueError, match="(?i)infinity|non-finite|infinite"):
            afford.SelfSupervisedLearner(epochs=1).fit(Xb, Y)
        est = afford.SelfSupervisedLearner(epochs=1).fit(X, Y)
        with pytest.raises(ValueError, match="(?i)infinity|non-finite|infinite"):
            est.partial_fit(Xb[3:4], Y[3:4])  # straight to the native core
        with pytest.raises(ValueError, match="(?i)infinity|non-finite|infinite"):
            est.predict(Xb)

    @pytest.mark.parametrize(
        "params, message",
        [
            ({"learner": "LVQ9"}, "unknown"),
            ({"learner": "GLVQ"}, "unknown"),
            ({"rows": 1, "cols": 1}, "prototypes"),
            ({"switch": 1.5}, "switch"),
            ({"lattice": "triangular"}, "lattice"),
            ({"beta": 0.1}, "beta"),
            ({"learner": "SSRLVQ1", "beta": 2.0}, "beta"),
            ({"epochs": 0}, "epochs"),
            ({"seed": -1}, "seed"),
            ({"scaling": "zscore"}, "scaling"),
            ({"edge_votes": "maybe"}, "edge_votes"),
        ],
    )
    def test_bad_parameters(self, three_class, params, message):
        X, Y, _ = three_class
        with pytest.raises(ValueError, match=message):
            afford.SelfSupervisedLearner(**params).fit(X, Y)

    def test_not_a_model(self, tmp_path):
        p = tmp_path / "m.json"
        p.write_text('{"format": "something else"}')
        with pytest.raises(ValueError):
            afford.SelfSupervisedLearner.load(p)
        p.write_text("not json")
        with pytest.raises(ValueError, match="not a saved learner"):
            afford.SelfSupervisedLearner.load(p)

    def test_tampered_model(self, three_class, tmp_path):
        X, Y, _ = three_class
        afford.SelfSupervisedLearner(epochs=1).fit(X, Y).save(tmp_path / "m.json")
        text = (tmp_path / "m.json").read_text()
        i = text.index('"seed":')
        (tmp_path / "m.json").write_text(text[:i] + '"seed":12345,' + text[i:].split(",", 1)[1])
        with pytest.raises(ValueError):
            afford.SelfSupervisedLearner.load(tmp_path / "m.json")

    def test_non_numeric(self, three_class):
        X, Y, _ = three_class
        with pytest.raises(ValueError):
            afford.SelfSupervisedLearner(epochs=1).fit(np.full((3, 2), "a"), Y[:3])
