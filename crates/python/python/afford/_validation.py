"""Input validation shared by the estimators, across scikit-learn versions."""

import numbers

import numpy as np
from sklearn.utils import check_array

try:  # scikit-learn >= 1.6
    from sklearn.utils.validation import validate_data as _validate_data

    def validate_data(est, X, y="no_validation", reset=True, **kw):
        return _validate_data(est, X, y, reset=reset, **kw)

    _FINITE = "ensure_all_finite"
except ImportError:  # older scikit-learn

    def validate_data(est, X, y="no_validation", reset=True, **kw):
        return est._validate_data(X, y, reset=reset, **kw)

    _FINITE = "force_all_finite"

FLOATS = (np.float64, np.float32)
_F64, _F32 = np.dtype(np.float64), np.dtype(np.float32)
#: check_array's arguments for a view of samples: float64 or float32 kept as
#: given (so a C-contiguous float64 array is read in place), NaN allowed as
#: "missing", infinities rejected.
ARRAY_KW = {"dtype": [np.float64, np.float32], "order": None, _FINITE: "allow-nan"}


def as_view(X, what):
    """A 2-D float array of samples (NaN = missing) from ``X``."""
    try:
        return check_array(X, input_name=what, **ARRAY_KW)
    except TypeError as e:
        # e.g. sparse input: scikit-learn's TypeError, as a ValueError here
        raise ValueError(f"{what}: {e}") from e


def is_fast_array(X, n_features):
    """Whether ``X`` can go straight to the native core: a 2-D float64 or
    float32 ndarray with ``n_features`` columns (the core rejects infinities
    and rows with no known feature itself)."""
    if type(X) is not np.ndarray or X.ndim != 2:
        return False
    dt = X.dtype
    # identity first: the native float dtypes are singletons (cheap to test)
    return (dt is _F64 or dt is _F32 or dt == _F64 or dt == _F32) and X.shape[1] == n_features and X.shape[0] > 0


def seed_of(random_state):
    """A 64-bit seed from a scikit-learn ``random_state``: an int is used as
    it is (so ``random_state=3`` is the command line's ``--seed 3``); None
    or a ``RandomState`` draws one."""
    if isinstance(random_state, numbers.Integral) and not isinstance(random_state, bool):
        if random_state < 0:
            raise ValueError(f"random_state={random_state}: must be a non-negative integer")
        return int(random_state) % (1 << 64)
    if random_state is None:
        rng = np.random.mtrand._rand
    elif isinstance(random_state, np.random.RandomState):
        rng = random_state
    else:
        raise ValueError(f"random_state={random_state!r}: expected None, an int or a numpy RandomState")
    return int(rng.randint(0, 2**32, dtype=np.uint64)) << 32 | int(rng.randint(0, 2**32, dtype=np.uint64))
