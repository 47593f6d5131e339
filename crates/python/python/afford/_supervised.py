"""The supervised LVQ family as scikit-learn classifiers.

Every class wraps one learner of the Rust crate ``afford-learner`` /
``afford-relevance``, built as ``afford cv`` builds it: prototypes with
fixed class labels trained online, one sample at a time, with a constant
learning rate ``alpha`` (and ``beta`` for the relevances of RLVQ1, GRLVQ
and SRNG). ``fit`` runs ``max_iter`` epochs over the training set, the
samples shuffled anew before each epoch from ``random_state``.

The learners expect features on comparable scales (the thesis min–max
scales them); put a ``StandardScaler`` or ``MinMaxScaler`` in front of
them in a ``Pipeline``.
"""

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted

from . import _afford
from ._validation import ARRAY_KW, is_fast_array, seed_of, validate_data

__all__ = ["LVQ1", "GLVQ", "RLVQ1", "GRLVQ", "FC1LVQ1", "FC2LVQ1", "FC1GLVQ", "FC2GLVQ", "SRNG"]


class _LVQBase(ClassifierMixin, BaseEstimator):
    """What every supervised afford classifier shares; see the subclasses."""

    #: The learner's thesis name, as the native core knows it.
    _kind = None

    # The parameters a subclass does not have take these values.
    _defaults = {"beta": 0.0, "glvq_gradient": "relevance-weighted", "glvq_sigmoid": "authors-code"}

    def _param(self, name):
        return getattr(self, name, self._defaults.get(name))

    # ----------------------------------------------------------------- fit
    def fit(self, X, y):
        """Initialises the prototypes from ``(X, y)`` and trains ``max_iter``
        epochs over them. ``X`` is ``n_samples × n_features`` (NaN =
        missing), ``y`` the class labels."""
        X, y = validate_data(self, X, y, **ARRAY_KW)
        check_classification_targets(y)
        self.classes_, yi = np.unique(y, return_inverse=True)
        yi = np.ascontiguousarray(yi.reshape(-1), dtype=np.int64)
        self._check_classes(len(self.classes_))
        self._check_params()
        seed = seed_of(self.random_state)
        self._core = self._new_core(X, yi, seed, steps=int(self.max_iter) * X.shape[0])
        self._core.fit_epochs(X, yi, int(self.max_iter), seed)
        self._publish()
        return self

    def partial_fit(self, X, y, classes=None):
        """One online update per row of ``(X, y)``, in order. The first call
        must name every class (``classes=``); it also initialises the
        prototypes from its batch (a class the batch lacks gets prototypes
        drawn at random within the batch's range)."""
        core = getattr(self, "_core", None)
        if core is not None:
            # Fast path for a fitted classifier: one sample or a batch as a
            # float ndarray goes straight to the core, which checks it.
            if type(y) is np.ndarray and y.shape == (1,):
                # One sample: the core checks X's type, dtype and shape itself.
                i = self._index.get(y[0])
                if i is not None and core.partial_fit_one(X, i):
                    return self
            if is_fast_array(X, self.n_features_in_):
                core.partial_fit(X, self._encode(y))
                return self
            X, y = validate_data(self, X, y, reset=False, **ARRAY_KW)
            if classes is not None and not np.array_equal(np.unique(classes), self.classes_):
                raise ValueError(
                    f"classes={list(classes)} differ from the classes of the first partial_fit {list(self.classes_)}"
                )
            core.partial_fit(X, self._encode(y))
            return self
        if classes is None:
            raise ValueError("the first call to partial_fit must give classes= (every class the classifier will see)")
        X, y = validate_data(self, X, y, **ARRAY_KW)
        check_classification_targets(y)
        self.classes_ = np.unique(classes)
        self._check_classes(len(self.classes_))
        self._check_params()
        yi = self._encode(y)
        seed = seed_of(self.random_state)
        self._core = self._new_core(X, yi, seed, steps=int(self.max_iter) * X.shape[0], partial=True)
        self._core.partial_fit(X, yi)
        self._publish()
        return self

    # ------------------------------------------------------------- predict
    def predict(self, X):
        """The class of each row's nearest prototype."""
        check_is_fitted(self, "classes_")
        if not is_fast_array(X, self.n_features_in_):
            X = validate_data(self, X, reset=False, **ARRAY_KW)
        return self.classes_[self._core.predict(X)]

    def decision_function(self, X):
        """Minus the squared distance (in the learner's metric) to each
        class's nearest prototype, ``n_samples × n_classes``; for two classes
        the difference of the two columns, positive for ``classes_[1]``."""
        check_is_fitted(self, "classes_")
        if not is_fast_array(X, self.n_features_in_):
            X = validate_data(self, X, reset=False, **ARRAY_KW)
        d = self._core.decision(X)
        if len(self.classes_) == 2:
            return d[:, 1] - d[:, 0]
        return d

    # --------------------------------------------------------- internals
    def _check_classes(self, n):
        if n < 2:
            raise ValueError(
                f"{type(self).__name__} needs samples of at least 2 classes to learn from; got {n} class"
            )

    def _check_params(self):
        ppc = self.prototypes_per_class
        if not isinstance(ppc, (int, np.integer)) or isinstance(ppc, bool) or ppc < 1:
            raise ValueError(f"prototypes_per_class={ppc!r}: must be an integer >= 1")
        mi = self.max_iter
        if not isinstance(mi, (int, np.integer)) or isinstance(mi, bool) or mi < 1:
            raise ValueError(f"max_iter={mi!r}: must be an integer >= 1")
        if self.init not in ("class_means", "random"):
            raise ValueError(f"init={self.init!r}: expected 'class_means' or 'random'")

    def _encode(self, y):
        y = np.asarray(y)
        if y.ndim != 1:
            y = y.reshape(-1)
        idx = np.searchsorted(self.classes_, y)
        idx = np.minimum(idx, len(self.classes_) - 1)
        bad = self.classes_[idx] != y
        if np.any(bad):
            raise ValueError(f"y holds labels not among classes_ {list(self.classes_)}: {list(np.unique(y[bad]))}")
        return idx.astype(np.int64, copy=False)

    def _new_core(self, X, yi, seed, steps, partial=False):
        k, ppc = len(self.classes_), int(self.prototypes_per_class)
        if self.init == "class_means":
            counts = np.bincount(yi, minlength=k)
            ok = counts >= ppc
            if ok.all():
                W, L = _afford.SupervisedCore.initial_prototypes(X, yi, k, ppc, "class_means", seed)
            elif partial:
                # A first batch without enough samples of some class: means
                # for the classes it has, random draws for the others.
                W_rand, L_rand = _afford.SupervisedCore.initial_prototypes(X, yi, k, ppc, "random", seed)
                parts_w, parts_l = [], []
                present = np.flatnonzero(ok)
                if len(present):
                    remap = np.full(k, -1, dtype=np.int64)
                    remap[present] = np.arange(len(present))
                    mask = ok[yi]
                    if len(present) * ppc >= 2:
                        Wm, Lm = _afford.SupervisedCore.initial_prototypes(
                            X[mask], remap[yi[mask]], len(present), ppc, "class_means", seed
                        )
                        Lm = present[Lm]
                    else:
                        # one class, one prototype: its k-means is the class mean
                        known = ~np.isnan(X[mask])
                        sums = np.where(known, X[mask], 0.0).sum(axis=0, dtype=np.float64)
                        counts_f = known.sum(axis=0)
                        mean = np.where(counts_f > 0, sums / np.maximum(counts_f, 1), W_rand[L_rand == present[0]][0])
                        Wm, Lm = mean[None, :], present.astype(np.int64)
                for c in range(k):
                    if ok[c]:
                        parts_w.append(Wm[Lm == c])
                        parts_l.append(Lm[Lm == c])
                    else:
                        parts_w.append(W_rand[L_rand == c])
                        parts_l.append(L_rand[L_rand == c])
                W, L = np.vstack(parts_w), np.concatenate(parts_l).astype(np.int64)
            else:
                c = int(np.argmin(counts))
                raise ValueError(
                    f"init='class_means': class {self.classes_[c]!r} has {counts[c]} sample(s), fewer than "
                    f"prototypes_per_class={ppc}; lower prototypes_per_class or use init='random'"
                )
        else:
            W, L = _afford.SupervisedCore.initial_prototypes(X, yi, k, ppc, "random", seed)
        return _afford.SupervisedCore(
            self._kind,
            W,
            L,
            k,
            alpha=float(self.alpha),
            beta=float(self._param("beta")),
            steps=int(steps),
            gradient=self._param("glvq_gradient"),
            sigmoid=self._param("glvq_sigmoid"),
        )

    def _publish(self):
        """Done training a new core: the label index of the fast path."""
        self._index = {c: i for i, c in enumerate(self.classes_.tolist())}

    # The fitted attributes are read from the learner on access, so they
    # follow it through every partial_fit at no cost to the training step.
    def _fitted_core(self, name):
        core = self.__dict__.get("_core")
        if core is None:
            raise AttributeError(f"{name}: the classifier is not fitted yet (call fit or partial_fit)")
        return core

    @property
    def prototypes_(self):
        return self._fitted_core("prototypes_").prototypes

    @property
    def prototype_labels_(self):
        return self.classes_[self._fitted_core("prototype_labels_").labels]

    @property
    def relevances_(self):
        return self._fitted_core("relevances_").relevances

    @property
    def n_iter_(self):
        return self._fitted_core("n_iter_").step

    # ------------------------------------------------------------- pickle
    def __getstate__(self):
        state = dict(super().__getstate__())  # a copy: Python returns the live __dict__
        core = state.pop("_core", None)
        if core is not None:
            state["_core_json"] = core.to_json()
        return state

    def __setstate__(self, state):
        state = dict(state)
        text = state.pop("_core_json", None)
        super().__setstate__(state)
        if text is not None:
            self._core = _afford.SupervisedCore.from_json(text)
            self._publish()

    # --------------------------------------------------------------- tags
    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.allow_nan = True
        return tags

    def _more_tags(self):  # scikit-learn < 1.6
        return {"allow_nan": True}


_COMMON_DOC = """
    Parameters
    ----------
    prototypes_per_class : int, default=1
        Prototypes of each class.
    init : {"class_means", "random"}, default="class_means"
        Prototype initialisation (Sec. 7.1.2): k-means within each class, or
        uniform draws within the training data's range.
    max_iter : int, default=100
        Epochs of ``fit``.
    alpha : float, default=0.1
        The constant prototype learning rate (Sec. 7.1.3), in (0, 1].
    {extra}
    random_state : int, RandomState or None, default=None
        Seed of the initialisation and the epochs' sample orders; an int
        gives the same model every time.

    Attributes
    ----------
    classes_ : ndarray of shape (n_classes,)
    n_features_in_ : int
    prototypes_ : ndarray of shape (n_prototypes, n_features)
    prototype_labels_ : ndarray of shape (n_prototypes,)
    relevances_ : ndarray of shape (n_features,)
        The metric's feature relevances, normalised to sum 1 (uniform for a
        learner without relevance determination).
    n_iter_ : int
        Samples trained on.
"""

_BETA = """beta : float, default=0.01
        The relevance learning rate, in (0, 1).
    """
_GLVQ = """glvq_sigmoid : str, default="authors-code"
        The GLVQ sigmoid (``phase-time``, ``constant``, ``steep-10-unsquared``
        or ``authors-code``: the time-dependent sigmoid for plain GLVQ, the
        steep one for relevance GLVQs, as in the author's code).
    """
_GRAD = """glvq_gradient : str, default="relevance-weighted"
        The prototype step under an adaptive metric (``relevance-weighted``
        or ``as-printed``, Eqs. 4.44–4.45).
    """


def _doc(summary, extra=""):
    return summary + "\n" + _COMMON_DOC.replace("{extra}", extra)


class LVQ1(_LVQBase):
    _kind = "LVQ1"
    __doc__ = _doc("LVQ1 (Eq. 4.41): the winner moves towards a sample of its class, away from another.")

    def __init__(self, prototypes_per_class=1, init="class_means", max_iter=100, alpha=0.1, random_state=None):
        self.prototypes_per_class = prototypes_per_class
        self.init = init
        self.max_iter = max_iter
        self.alpha = alpha
        self.random_state = random_state


class GLVQ(_LVQBase):
    _kind = "GLVQ"
    __doc__ = _doc("Generalised LVQ (Eqs. 4.42–4.46).", _GLVQ)

    def __init__(
        self,
        prototypes_per_class=1,
        init="class_means",
        max_iter=100,
        alpha=0.1,
        glvq_sigmoid="authors-code",
        random_state=None,
    ):
        self.prototypes_per_class = prototypes_per_class
        self.init = init
        self.max_iter = max_iter
        self.alpha = alpha
        self.glvq_sigmoid = glvq_sigmoid
        self.random_state = random_state


class RLVQ1(_LVQBase):
    _kind = "RLVQ1"
    __doc__ = _doc("LVQ1 with RLVQ relevance learning (Eq. 5.1).", _BETA)

    def __init__(
        self, prototypes_per_class=1, init="class_means", max_iter=100, alpha=0.1, beta=0.01, random_state=None
    ):
        self.prototypes_per_class = prototypes_per_class
        self.init = init
        self.max_iter = max_iter
        self.alpha = alpha
        self.beta = beta
        self.random_state = random_state


class GRLVQ(_LVQBase):
    _kind = "GRLVQ"
    __doc__ = _doc("GLVQ with GRLVQ relevance learning (Eqs. 5.2–5.3).", _BETA + _GLVQ + _GRAD)

    def __init__(
        self,
        prototypes_per_class=1,
        init="class_means",
        max_iter=100,
        alpha=0.1,
        beta=0.01,
        glvq_sigmoid="authors-code",
        glvq_gradient="relevance-weighted",
        random_state=None,
    ):
        self.prototypes_per_class = prototypes_per_class
        self.init = init
        self.max_iter = max_iter
        self.alpha = alpha
        self.beta = beta
        self.glvq_sigmoid = glvq_sigmoid
        self.glvq_gradient = glvq_gradient
        self.random_state = random_state


class FC1LVQ1(_LVQBase):
    _kind = "FC1LVQ1"
    __doc__ = _doc("LVQ1 with the thesis's Fisher-criterion relevance FC1 (Sec. 5.2.1).")

    def __init__(self, prototypes_per_class=1, init="class_means", max_iter=100, alpha=0.1, random_state=None):
        self.prototypes_per_class = prototypes_per_class
        self.init = init
        self.max_iter = max_iter
        self.alpha = alpha
        self.random_state = random_state


class FC2LVQ1(_LVQBase):
    _kind = "FC2LVQ1"
    __doc__ = _doc("LVQ1 with the thesis's Fisher-criterion relevance FC2 (Sec. 5.2.2).")

    def __init__(self, prototypes_per_class=1, init="class_means", max_iter=100, alpha=0.1, random_state=None):
        self.prototypes_per_class = prototypes_per_class
        self.init = init
        self.max_iter = max_iter
        self.alpha = alpha
        self.random_state = random_state


class FC1GLVQ(_LVQBase):
    _kind = "FC1GLVQ"
    __doc__ = _doc("GLVQ with the thesis's Fisher-criterion relevance FC1 (Sec. 5.2.1).", _GLVQ + _GRAD)

    def __init__(
        self,
        prototypes_per_class=1,
        init="class_means",
        max_iter=100,
        alpha=0.1,
        glvq_sigmoid="authors-code",
        glvq_gradient="relevance-weighted",
        random_state=None,
    ):
        self.prototypes_per_class = prototypes_per_class
        self.init = init
        self.max_iter = max_iter
        self.alpha = alpha
        self.glvq_sigmoid = glvq_sigmoid
        self.glvq_gradient = glvq_gradient
        self.random_state = random_state


class FC2GLVQ(_LVQBase):
    _kind = "FC2GLVQ"
    __doc__ = _doc("GLVQ with the thesis's Fisher-criterion relevance FC2 (Sec. 5.2.2).", _GLVQ + _GRAD)

    def __init__(
        self,
        prototypes_per_class=1,
        init="class_means",
        max_iter=100,
        alpha=0.1,
        glvq_sigmoid="authors-code",
        glvq_gradient="relevance-weighted",
        random_state=None,
    ):
        self.prototypes_per_class = prototypes_per_class
        self.init = init
        self.max_iter = max_iter
        self.alpha = alpha
        self.glvq_sigmoid = glvq_sigmoid
        self.glvq_gradient = glvq_gradient
        self.random_state = random_state


class SRNG(_LVQBase):
    _kind = "SRNG"
    __doc__ = _doc(
        "Supervised relevance neural gas (Hammer, Strickert & Villmann, 2005): alpha⁺ = alpha, "
        "alpha⁻ = alpha/2, the neighbourhood range annealed over the planned samples.",
        _BETA,
    )

    def __init__(
        self, prototypes_per_class=1, init="class_means", max_iter=100, alpha=0.1, beta=0.01, random_state=None
    ):
        self.prototypes_per_class = prototypes_per_class
        self.init = init
        self.max_iter = max_iter
        self.alpha = alpha
        self.beta = beta
        self.random_state = random_state
