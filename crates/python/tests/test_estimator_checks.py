"""scikit-learn's own estimator checks, for every supervised classifier."""

import pytest
from sklearn.utils.estimator_checks import parametrize_with_checks

import afford

SUPERVISED = [
    afford.LVQ1,
    afford.GLVQ,
    afford.RLVQ1,
    afford.GRLVQ,
    afford.FC1LVQ1,
    afford.FC2LVQ1,
    afford.FC1GLVQ,
    afford.FC2GLVQ,
    afford.SRNG,
]


@parametrize_with_checks([cls(random_state=0) for cls in SUPERVISED])
def test_sklearn_compatible_estimator(estimator, check):
    check(estimator)
