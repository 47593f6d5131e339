"""afford: self-supervised multi-view learning of object push affordances.

The learners of B. Ridge, *Learning Basic Object Affordances in a Robotic
System* (PhD thesis, University of Ljubljana, 2014), implemented in Rust and
offered here as scikit-learn estimators:

- :class:`SelfSupervisedLearner`, the self-supervised multi-view learner of
  ``afford learn`` (SSLVQ, SSGLVQ, SSSOM, SOM⇔SOM and their relevance
  variants), trained on two views of each sample with no labels;
- the supervised classifiers :class:`LVQ1`, :class:`GLVQ`, :class:`RLVQ1`,
  :class:`GRLVQ`, :class:`FC1LVQ1`, :class:`FC2LVQ1`, :class:`FC1GLVQ`,
  :class:`FC2GLVQ` and :class:`SRNG`.

NaN in a sample means "missing". Errors raise ``ValueError``.
"""

from . import _afford
from ._afford import three_class_dual_view
from ._self_supervised import SelfSupervisedLearner, default_epochs
from ._supervised import FC1GLVQ, FC1LVQ1, FC2GLVQ, FC2LVQ1, GLVQ, GRLVQ, LVQ1, RLVQ1, SRNG

#: The ``format`` field and version of the JSON model ``save`` writes.
MODEL_FORMAT = (_afford.FORMAT, _afford.FORMAT_VERSION)

__all__ = [
    "SelfSupervisedLearner",
    "LVQ1",
    "GLVQ",
    "RLVQ1",
    "GRLVQ",
    "FC1LVQ1",
    "FC2LVQ1",
    "FC1GLVQ",
    "FC2GLVQ",
    "SRNG",
    "default_epochs",
    "three_class_dual_view",
    "MODEL_FORMAT",
]
__version__ = "0.1.0"
