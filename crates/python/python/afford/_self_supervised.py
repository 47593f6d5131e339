"""The self-supervised multi-view learner of ``afford learn``."""

import math

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.exceptions import NotFittedError

from . import _afford
from ._validation import as_view, is_fast_array

__all__ = ["SelfSupervisedLearner", "default_epochs"]

#: Samples of the thesis's long regime (Sec. 7.2.3.1): 100 epochs of about
#: 90 training pairs.
_LONG_REGIME_SAMPLES = 100 * 90


def default_epochs(n_pairs):
    """``afford learn``'s default number of epochs for ``n_pairs`` training
    pairs: the thesis's long regime as a number of samples, 1 to 100 epochs."""
    return min(max(math.ceil(_LONG_REGIME_SAMPLES / max(n_pairs, 1)), 1), 100)


class SelfSupervisedLearner(BaseEstimator):
    """The online self-supervised multi-view learner (Ridge, 2014, Ch. 4).

    Two views of every sample — the input view ``X`` (e.g. object features)
    and the output view ``Y`` (e.g. the effect of a push) — are each
    hyper-clustered by a codebook on a self-organising map, linked by a
    Hebbian co-occurrence map; classes are discovered by meta-clustering the
    output codebook and predicted from the input view (Algorithm 4). No
    label is ever used in training. ``fit`` trains exactly as
    ``afford learn`` does with the same options and ``--seed``, and writes
    the same JSON model (``save``).

    Parameters
    ----------
    learner : str, default="SSLVQ"
        ``SOM⇔SOM``, ``SSSOM``, ``SSLVQ``, ``SSGLVQ`` or, with training-time
        relevance (Sec. 5.3.1), ``SSRLVQ1``, ``SSGRLVQ``, ``SSFC2LVQ1``,
        ``SSFC2GLVQ``; or the thesis's notation, e.g. ``"(SOM → FC2GLVQ) ⇔ SOM"``.
    rows, cols : int, default=7
        Codebook lattice size (both views).
    lattice : {"hexagonal", "rectangular"}, default="hexagonal"
    epochs : int or None, default=None
        Passes of ``fit`` over the data (None: the command line's default,
        :func:`default_epochs`). Also sets the planned run length of a
        learner that ``partial_fit`` starts: ``epochs × len(first batch)``.
    switch : float, default=0.1
        Fraction of the run, in (0, 1), after which the input view leaves SOM.
    beta : float or None, default=None
        Relevance learning rate of SSRLVQ1 and SSGRLVQ (None: 0.1).
    fixed_output_metric : bool, default=False
        Keep the output metric fixed instead of refreshing it every epoch
        from output-view relevance (Sec. 5.3.2.1).
    scaling : {"fitted", "online"}, default="fitted"
        Min–max ranges fitted on ``fit``'s data (or on the first
        ``partial_fit`` batch), or running mean and s.d.
    culling : bool, default=False
        Classify with prototype culling (PC, Sec. 4.2.2.4).
    edge_votes : {"ignore", "count"}, default="ignore"
        Whether the meta-clustering counts a validity index's vote for the top
        of its k range.
    seed : int, default=0
        Seed of every random draw (initialisation and sample order), the
        command line's ``--seed``.

    Attributes
    ----------
    n_classes_ : int
        Classes discovered (``k*``).
    input_relevances_, output_relevances_ : ndarray
        The views' metric weights ``λ``.
    input_prototypes_, output_prototypes_ : ndarray
        The views' prototypes, ``(rows·cols) × n_features``, in each view's
        scaled space.
    notation_ : str
        The learner in the thesis's notation.
    n_samples_seen_ : int
    n_features_in_, n_output_features_ : int
    """

    def __init__(
        self,
        learner="SSLVQ",
        rows=7,
        cols=7,
        lattice="hexagonal",
        epochs=None,
        switch=0.1,
        beta=None,
        fixed_output_metric=False,
        scaling="fitted",
        culling=False,
        edge_votes="ignore",
        seed=0,
    ):
        self.learner = learner
        self.rows = rows
        self.cols = cols
        self.lattice = lattice
        self.epochs = epochs
        self.switch = switch
        self.beta = beta
        self.fixed_output_metric = fixed_output_metric
        self.scaling = scaling
        self.culling = culling
        self.edge_votes = edge_votes
        self.seed = seed

    # ----------------------------------------------------------- training
    def fit(self, X, Y, input_names=None, output_names=None):
        """Trains a new learner on the pairs ``(X[i], Y[i])`` for ``epochs``
        epochs, each in an order shuffled from ``seed`` (NaN = missing).

        ``input_names`` and ``output_names`` name the features in the saved
        model (default: a DataFrame's columns, else ``x1…`` and ``y1…``, the
        names ``afford learn`` gives its generated data)."""
        Xv, Yv = self._views(X, Y)
        epochs = self._epochs(len(Xv))
        self._core = self._new_core(Xv, Yv, epochs, X, Y, input_names, output_names)
        self._core.fit_epochs(Xv, Yv, epochs, self._seed())
        self._publish()
        return self

    def partial_fit(self, X, Y, input_names=None, output_names=None):
        """One online step (Algorithm 5) per pair ``(X[i], Y[i])``, in order.
        The first call on an unfitted learner builds it from this batch
        (fitted scaling ranges, planned length ``epochs × len(X)``)."""
        core = self.__dict__.get("_core")
        if core is not None:
            # The core checks the arrays' types, dtypes and widths itself.
            if not core.partial_fit_fast(X, Y):
                X, Y = self._views(X, Y)
                core.partial_fit(X, Y)
            return self
        Xv, Yv = self._views(X, Y)
        epochs = self._epochs(len(Xv))
        self._core = self._new_core(Xv, Yv, epochs, X, Y, input_names, output_names)
        self._core.partial_fit(Xv, Yv)
        self._publish()
        return self

    # ---------------------------------------------------------- inference
    def predict(self, X):
        """The class (``0 … n_classes_-1``) predicted from each input-view
        row, or -1 when its prototype has no class (Algorithm 4)."""
        core = self._fitted()
        if not is_fast_array(X, self.n_features_in_):
            X = as_view(X, "X")
        return core.predict(X)[0]

    def predict_proba(self, X):
        """The class posteriors ``P(V^l | w)`` of each row's classifying
        prototype, ``n_samples × n_classes_`` (a row of NaN where unknown)."""
        core = self._fitted()
        if not is_fast_array(X, self.n_features_in_):
            X = as_view(X, "X")
        return core.predict(X)[1]

    def output_clusters(self, Y):
        """The discovered class (output meta-cluster) of each output-view row."""
        core = self._fitted()
        return core.output_clusters(as_view(Y, "Y"))

    def score(self, X, Y, labels, labelled=None):
        """Class discovery and class prediction (Sec. 7.2.2) against the
        ground truth ``labels`` of the pairs ``(X, Y)``: a dict with
        ``k_star``, ``discovery`` and ``prediction`` (fractions of the pairs).
        The discovered classes are named by the majority ground truth of
        ``labelled = (Y_train, labels_train)`` (default: ``(Y, labels)``),
        as ``afford learn`` names them from its training split."""
        core = self._fitted()
        Xv, Yv = self._views(X, Y)
        labels = np.asarray(labels).reshape(-1)
        if labelled is None:
            LY, Llab = Yv, labels
        else:
            LY, Llab = labelled
            LY = as_view(LY, "Y of the labelled samples")
            Llab = np.asarray(Llab).reshape(-1)
        names, idx = np.unique(np.concatenate([labels, Llab]), return_inverse=True)
        idx = idx.astype(np.int64)
        k, disc, pred = core.score(
            Xv, Yv, idx[: len(labels)], LY, np.ascontiguousarray(idx[len(labels) :]), len(names)
        )
        return {"k_star": k, "discovery": disc, "prediction": pred}

    # ------------------------------------------------------- persistence
    def save(self, path):
        """Writes the learner in the JSON model format ``afford learn
        --save`` writes (``afford predict --model`` reads it)."""
        text = self._fitted().to_json()
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)

    @classmethod
    def load(cls, path, culling=False):
        """A learner read from a JSON model (written by :meth:`save` or
        ``afford learn``); it predicts, and trains on with ``partial_fit``,
        as the saved one would. Its ``learner`` parameter is the model's."""
        with open(path, encoding="utf-8") as f:
            text = f.read()
        return cls._from_json(text, culling)

    @classmethod
    def _from_json(cls, text, culling):
        core = _afford.SelfSupervisedCore.from_json(text, culling=culling)
        est = cls(learner=core.notation, culling=culling)
        est._core = core
        est._publish()
        return est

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
            self._core = _afford.SelfSupervisedCore.from_json(text, culling=bool(state.get("culling", False)))
            self._publish()

    # --------------------------------------------------------- attributes
    # The fitted attributes are read from the model on access, so they
    # follow it through every partial_fit at no cost to the training step.
    def _attr(self, name):
        core = self.__dict__.get("_core")
        if core is None:
            raise AttributeError(f"{name}: the learner is not fitted yet (call fit or partial_fit)")
        return core

    @property
    def n_features_in_(self):
        return self._attr("n_features_in_").dims_[0]

    @property
    def n_output_features_(self):
        return self._attr("n_output_features_").dims_[1]

    @property
    def n_classes_(self):
        return self._fitted_attr("n_classes_").n_classes

    @property
    def notation_(self):
        return self._attr("notation_").notation

    @property
    def n_samples_seen_(self):
        return self._attr("n_samples_seen_").step

    @property
    def input_relevances_(self):
        return self._attr("input_relevances_").input_relevances

    @property
    def output_relevances_(self):
        return self._attr("output_relevances_").output_relevances

    @property
    def input_prototypes_(self):
        return self._attr("input_prototypes_").input_prototypes

    @property
    def output_prototypes_(self):
        return self._attr("output_prototypes_").output_prototypes

    @property
    def feature_names_(self):
        """The input and output views' feature names, as saved with the model."""
        return self._attr("feature_names_").names

    def _fitted_attr(self, name):
        core = self._attr(name)
        core.culling = bool(self.culling)
        return core

    def _publish(self):
        self._core.culling = bool(self.culling)
        self._dims = self._core.dims_

    # ---------------------------------------------------------- internals
    def _fitted(self):
        core = getattr(self, "_core", None)
        if core is None:
            raise NotFittedError(
                "This SelfSupervisedLearner is not fitted yet; call fit or partial_fit before using it"
            )
        core.culling = bool(self.culling)
        return core

    def _seed(self):
        s = self.seed
        if not isinstance(s, (int, np.integer)) or isinstance(s, bool) or s < 0:
            raise ValueError(f"seed={s!r}: must be a non-negative integer")
        return int(s)

    def _epochs(self, n):
        e = self.epochs
        if e is None:
            return default_epochs(n)
        if not isinstance(e, (int, np.integer)) or isinstance(e, bool) or e < 1:
            raise ValueError(f"epochs={e!r}: must be an integer >= 1 (or None)")
        return int(e)

    def _views(self, X, Y):
        Xv, Yv = as_view(X, "X"), as_view(Y, "Y")
        if len(Xv) != len(Yv):
            raise ValueError(f"X and Y must have the same number of rows (got {len(Xv)} and {len(Yv)})")
        core = getattr(self, "_core", None)
        if core is not None:
            nin, nout = core.dims_
            for what, v, n in (("X", Xv, nin), ("Y", Yv, nout)):
                if v.shape[1] != n:
                    raise ValueError(f"{what} has {v.shape[1]} features, but the learner was built for {n}")
        return Xv, Yv

    def _new_core(self, Xv, Yv, epochs, X, Y, input_names, output_names):
        names = []
        for given, raw, v, prefix in ((input_names, X, Xv, "x"), (output_names, Y, Yv, "y")):
            if given is None:
                cols = getattr(raw, "columns", None)
                given = [str(c) for c in cols] if cols is not None else [f"{prefix}{i}" for i in range(1, v.shape[1] + 1)]
            names.append([str(n) for n in given])
        seed = self._seed()
        for flag in ("rows", "cols"):
            v = getattr(self, flag)
            if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < 1:
                raise ValueError(f"{flag}={v!r}: must be an integer >= 1")
        return _afford.SelfSupervisedCore(
            Xv,
            Yv,
            learner=str(self.learner),
            rows=int(self.rows),
            cols=int(self.cols),
            lattice=str(self.lattice),
            switch=float(self.switch),
            planned=int(epochs) * len(Xv),
            beta=None if self.beta is None else float(self.beta),
            fixed_output_metric=bool(self.fixed_output_metric),
            output_every=len(Xv),
            scaling=str(self.scaling),
            edge_votes=str(self.edge_votes),
            seed=seed,
            culling=bool(self.culling),
            input_names=names[0],
            output_names=names[1],
        )

