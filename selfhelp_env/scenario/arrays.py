"""The matrices Algorithm 1 runs on, from a repository's models and a route's bags of words: the
one home of their computation for every kind of scenario (per-seed worlds, image folders and
journeys of the shared repository).

- :func:`topic_arrays`: the route's topic proportions (fold-in, Eq. 5), ``route_repo_log_perplexity``
  ``(N, D)`` = ``-log P(d_q | d_j) / N_q`` (Eq. 6, 7) and ``repo_route_log_perplexity`` ``(D, N)``
  (a repository image under a route image's document model);
- :func:`fabmap_arrays`: FAB-MAP ``route_repo_loglik`` ``(N, D)`` = ``log p(Z_q | L_j)`` and
  ``route_loc_loglik`` ``(N, N)`` between route images.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from selfhelp_env.topics import LDA, RetrievalModel, TopicConfig

if TYPE_CHECKING:
    from selfhelp_env.fabmap import FabMap

__all__ = ["fabmap_arrays", "topic_arrays"]


def topic_arrays(lda: LDA, retrieval: RetrievalModel, route_counts: Any, repo_counts: Any,
                 topics: TopicConfig) -> dict[str, np.ndarray]:
    """``route_theta``, ``route_repo_log_perplexity`` and ``repo_route_log_perplexity``."""
    route_theta = lda.transform(route_counts, n_iter=topics.fold_in_iter, seed=topics.seed)
    route_model = RetrievalModel(lda.topic_word_, route_theta, route_counts, lam=topics.lam, mu=topics.mu)
    return {
        "route_theta": route_theta,
        "route_repo_log_perplexity": retrieval.log_perplexity(route_counts),
        "repo_route_log_perplexity": route_model.log_perplexity(repo_counts),
    }


def fabmap_arrays(fabmap: FabMap, route_binary: Any, repo_binary: Any) -> dict[str, np.ndarray]:
    """``route_repo_loglik`` and ``route_loc_loglik``."""
    return {
        "route_repo_loglik": fabmap.loglik_matrix(route_binary, repo_binary),
        "route_loc_loglik": fabmap.loglik_matrix(route_binary, route_binary),
    }
