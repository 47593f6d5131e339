"""The supervised classifiers beyond scikit-learn's checks: layouts, missing
values, online training, persistence, the interpreter lock and bad inputs."""

import pickle
import threading
import time

import numpy as np
import pytest

import afford
from test_estimator_checks import SUPERVISED


def params_json(est):
    return est._core.to_json()


@pytest.mark.parametrize("cls", SUPERVISED)
@pytest.mark.parametrize("dtype", [np.float64, np.float32])
@pytest.mark.parametrize("order", ["C", "F"])
def test_layouts_and_dtypes_give_the_same_model(blobs, cls, dtype, order):
    X, y = blobs
    Xd = X.astype(dtype)
    ref = cls(max_iter=5, random_state=3).fit(Xd.astype(np.float64), y)
    est = cls(max_iter=5, random_state=3).fit(np.asarray(Xd, order=order), y)
    assert params_json(est) == params_json(ref)
    np.testing.assert_array_equal(est.predict(np.asarray(Xd, order=order)), ref.predict(Xd.astype(np.float64)))
    np.testing.assert_array_equal(
        est.decision_function(np.asarray(Xd, order=order)), ref.decision_function(Xd.astype(np.float64))
    )


@pytest.mark.parametrize("cls", SUPERVISED)
def test_shapes_and_attributes(blobs, cls):
    X, y = blobs
    est = cls(prototypes_per_class=2, max_iter=3, random_state=0).fit(X, y)
    assert est.predict(X).shape == (240,)
    assert est.decision_function(X).shape == (240, 3)
    assert est.prototypes_.shape == (6, 4)
    assert list(est.prototype_labels_) == [0, 0, 1, 1, 2, 2]
    assert est.relevances_.shape == (4,)
    np.testing.assert_allclose(est.relevances_.sum(), 1.0)
    assert est.n_iter_ == 3 * 240
    np.testing.assert_array_equal(est.classes_[est.decision_function(X).argmax(axis=1)], est.predict(X))
    two = cls(max_iter=3, random_state=0).fit(X[y < 2], y[y < 2])
    assert two.decision_function(X).shape == (240,)


@pytest.mark.parametrize("cls", SUPERVISED)
def test_nan_means_missing(blobs, cls):
    X, y = blobs
    Xm = X.copy()
    Xm[np.random.default_rng(0).random(X.shape) < 0.15] = np.nan
    est = cls(random_state=0, max_iter=20).fit(Xm, y)
    assert np.isfinite(est.prototypes_).all()
    assert est.score(Xm, y) > 0.7
    with pytest.raises(ValueError, match="no known feature"):
        est.predict(np.full((1, 4), np.nan))


@pytest.mark.parametrize("cls", SUPERVISED)
def test_partial_fit_after_unpickling_continues_the_same_run(blobs, cls):
    X, y = blobs
    whole = cls(random_state=2)
    whole.partial_fit(X[:120], y[:120], classes=[0, 1, 2])
    half = pickle.loads(pickle.dumps(whole))
    whole.partial_fit(X[120:], y[120:])
    for i in range(120, 240):  # one sample at a time
        half.partial_fit(X[i : i + 1], y[i : i + 1])
    assert params_json(half) == params_json(whole)
    assert "_core_json" in half.__getstate__()


def test_first_partial_fit_needs_the_classes(blobs):
    X, y = blobs
    with pytest.raises(ValueError, match="classes="):
        afford.GLVQ().partial_fit(X, y)
    est = afford.GLVQ(random_state=0).partial_fit(X[y == 0][:5], y[y == 0][:5], classes=[0, 1, 2])
    assert est.prototypes_.shape == (3, 4)  # classes 1 and 2 drawn within the batch's range
    with pytest.raises(ValueError, match="not among classes_"):
        est.partial_fit(X[:1], [7])


def test_string_labels_and_pipeline(blobs):
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import MinMaxScaler

    X, y = blobs
    names = np.array(["push", "roll", "slide"])[y]
    pipe = make_pipeline(MinMaxScaler(), afford.GRLVQ(max_iter=30, random_state=0)).fit(X * 50 + 7, names)
    assert pipe.score(X * 50 + 7, names) > 0.85
    assert set(pipe.predict(X * 50 + 7)) <= {"push", "roll", "slide"}


def test_same_random_state_same_model(blobs):
    X, y = blobs
    a = afford.SRNG(random_state=11, init="random").fit(X, y)
    b = afford.SRNG(random_state=11, init="random").fit(X, y)
    c = afford.SRNG(random_state=12, init="random").fit(X, y)
    assert params_json(a) == params_json(b) != params_json(c)


def test_training_releases_the_interpreter_lock():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(20_000, 12))
    y = (X[:, 0] > 0).astype(int)
    est = afford.GLVQ(max_iter=1, random_state=0).fit(X[:200], y[:200])
    # A fit long enough to tell a stall from scheduling noise on a machine
    # of any speed: the epochs doubled until it takes a quarter second.
    epochs = 30
    while True:
        t0 = time.perf_counter()
        afford.GLVQ(max_iter=epochs, random_state=0).fit(X, y)
        alone = time.perf_counter() - t0
        if alone > 0.25 or epochs >= 30 * 2**7:
            break
        epochs *= 2
    assert alone > 0.05, "too fast to tell"
    done = threading.Event()

    def train():
        afford.GLVQ(max_iter=epochs, random_state=0).fit(X, y)
        done.set()

    t = threading.Thread(target=train)
    last, gap = time.perf_counter(), 0.0
    t.start()
    while not done.is_set():
        now = time.perf_counter()
        gap, last = max(gap, now - last), now
        est.predict(X[:1])  # Python code and native calls run meanwhile
    t.join()
    # Holding the lock, the loop above would stall for the whole fit.
    assert gap < 0.5 * alone, (gap, alone)


class TestBadInputs:
    @pytest.mark.parametrize("cls", SUPERVISED)
    def test_predict_before_fit(self, cls, blobs):
        with pytest.raises(ValueError, match="not fitted"):
            cls().predict(blobs[0])

    def test_wrong_dimensionality(self, blobs):
        X, y = blobs
        with pytest.raises(ValueError):
            afford.GLVQ().fit(X[:, 0], y)
        with pytest.raises(ValueError):
            afford.GLVQ().fit(X[:, :, None], y)
        est = afford.GLVQ(max_iter=1).fit(X, y)
        with pytest.raises(ValueError):
            est.predict(X[:, :2])
        with pytest.raises(ValueError):
            est.partial_fit(X[:, :2], y)
        with pytest.raises(ValueError):
            est.predict(X[0])

    @pytest.mark.parametrize("bad", [np.inf, -np.inf])
    def test_non_finite_values_other_than_nan(self, blobs, bad):
        X, y = blobs
        Xb = X.copy()
        Xb[5, 1] = bad
        with pytest.raises(ValueError, match="(?i)infinity"):
            afford.LVQ1().fit(Xb, y)
        est = afford.LVQ1(max_iter=1).fit(X, y)
        before = params_json(est)
        with pytest.raises(ValueError, match="(?i)infinite|non-finite|infinity"):
            est.partial_fit(Xb, y)  # the native core's own check
        assert params_json(est) == before, "a rejected batch must not train"

    @pytest.mark.parametrize(
        "params, message",
        [
            ({"alpha": -0.1}, "alpha"),
            ({"alpha": 2.0}, "alpha"),
            ({"max_iter": 0}, "max_iter"),
            ({"prototypes_per_class": 0}, "prototypes_per_class"),
            ({"init": "kmeans++"}, "init"),
            ({"glvq_sigmoid": "tanh"}, "glvq_sigmoid"),
            ({"random_state": -3}, "random_state"),
        ],
    )
    def test_bad_parameters(self, blobs, params, message):
        X, y = blobs
        with pytest.raises(ValueError, match=message):
            afford.GLVQ(**params).fit(X, y)

    def test_bad_beta(self, blobs):
        X, y = blobs
        with pytest.raises(ValueError, match="beta"):
            afford.RLVQ1(beta=3.0).fit(X, y)
        with pytest.raises(ValueError, match="beta"):
            afford.SRNG(beta=-1.0).fit(X, y)

    def test_too_few_samples_for_class_means(self, blobs):
        X, y = blobs
        with pytest.raises(ValueError, match="prototypes_per_class"):
            afford.LVQ1(prototypes_per_class=500).fit(X, y)

    def test_core_rejects_what_the_wrapper_would(self):
        core = afford._afford.SupervisedCore
        with pytest.raises(ValueError, match="2-D NumPy array"):
            core.initial_prototypes([[1.0]], np.zeros(1, dtype=np.int64), 1, 1, "random", 0)
        with pytest.raises(ValueError, match="class index"):
            core.initial_prototypes(np.zeros((2, 2)), np.array([0, 5]), 2, 1, "random", 0)
        with pytest.raises(ValueError, match="not a saved classifier"):
            core.from_json("{}")
