"""FAB-MAP loop-closure detection on binary word-occurrence matrices (paper Sec. V-A, Eq. 11-13;
Cummins & Newman; reference implementation openFABMAP).

- :class:`ChowLiuTree` learns the observation model's tree (``ChowLiuTree.fit(binary)``).
- :class:`FabMap` computes log-likelihoods (Chow-Liu or naive Bayes, inverted index), the
  mean-field and sampled new-place terms, and posteriors.
- :class:`SampledNewPlace` maintains the sampled term of Eq. 13 while the sampling set grows.
- :func:`sequential_posterior` is openFABMAP's "All" mode; :func:`precision_recall` and
  :func:`plot_pr` evaluate loop closures.
"""

from selfhelp_env.fabmap.chowliu import ChowLiuTree, edge_mutual_information, mutual_information_matrix
from selfhelp_env.fabmap.config import MODELS, NEW_PLACE, OPENFABMAP_SETTINGS, PRESETS, FabmapConfig
from selfhelp_env.fabmap.evaluate import PRCurve, has_true_match, loop_closure_pr, plot_pr, precision_recall
from selfhelp_env.fabmap.model import FabMap, LocationIndex
from selfhelp_env.fabmap.newplace import SampledNewPlace
from selfhelp_env.fabmap.posterior import SequentialPosterior, sequential_posterior

__all__ = [
    "ChowLiuTree", "FabMap", "FabmapConfig", "LocationIndex", "MODELS", "NEW_PLACE", "OPENFABMAP_SETTINGS", "PRCurve", "PRESETS",
    "SampledNewPlace", "SequentialPosterior", "edge_mutual_information", "has_true_match", "loop_closure_pr",
    "mutual_information_matrix", "plot_pr", "precision_recall", "sequential_posterior",
]
