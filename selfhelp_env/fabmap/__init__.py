"""FAB-MAP loop-closure detection on binary word-occurrence matrices (paper Sec. V-A, Eq. 11-13;
Cummins & Newman; reference implementation openFABMAP).

- :class:`ChowLiuTree` learns the observation model's tree (``ChowLiuTree.fit(binary)``).
- :class:`FabMap` computes log-likelihoods (Chow-Liu or naive Bayes, inverted index), the
  mean-field and sampled new-place terms, and posteriors.
- :class:`SampledNewPlace` maintains the sampled term of Eq. 13 while the sampling set grows.
- :func:`sequential_posterior` is openFABMAP's "All" mode (the one sequential posterior);
  :func:`reduce_map` and :func:`best_log_odds` give the loop-closure confidence (log posterior
  odds of the best location against every other hypothesis).
- :func:`evaluate_loop_closures` scores hypotheses against the strict and the tolerant ground
  truth (:class:`LoopClosureMetrics`, keys :data:`METRIC_KEYS`, headline :data:`HEADLINE_METRIC`)
  with :func:`precision_recall`, the package's one precision-recall implementation;
  :func:`plot_pr` draws curves.
"""

from selfhelp_env.fabmap.chowliu import ChowLiuTree, edge_mutual_information, mutual_information_matrix
from selfhelp_env.fabmap.config import MODELS, NEW_PLACE, OPENFABMAP_SETTINGS, PRESETS, FabmapConfig
from selfhelp_env.fabmap.evaluate import (
    HEADLINE_METRIC,
    METRIC_KEYS,
    PR_METRIC_KEYS,
    LoopClosureMetrics,
    PRCurve,
    evaluate_loop_closures,
    has_true_match,
    loop_closure_pr,
    plot_pr,
    precision_recall,
)
from selfhelp_env.fabmap.model import FabMap, LocationIndex
from selfhelp_env.fabmap.newplace import SampledNewPlace
from selfhelp_env.fabmap.posterior import (
    LOG_ODDS_LIMIT,
    MapReduction,
    SequentialPosterior,
    allowed_mask,
    best_log_odds,
    logsumexp_rows,
    reduce_map,
    sequential_posterior,
)

__all__ = [
    "ChowLiuTree", "FabMap", "FabmapConfig", "HEADLINE_METRIC", "LOG_ODDS_LIMIT", "LocationIndex", "LoopClosureMetrics",
    "METRIC_KEYS", "MODELS", "MapReduction", "NEW_PLACE", "OPENFABMAP_SETTINGS", "PRCurve", "PRESETS", "PR_METRIC_KEYS",
    "SampledNewPlace", "SequentialPosterior", "allowed_mask", "best_log_odds", "edge_mutual_information",
    "evaluate_loop_closures", "has_true_match", "logsumexp_rows", "loop_closure_pr", "mutual_information_matrix",
    "plot_pr", "precision_recall", "reduce_map", "sequential_posterior",
]
