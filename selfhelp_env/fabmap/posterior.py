"""Posterior over locations (paper Eq. 11-13): uniform prior over the mapped locations and the
new place (the paper's setting) or openFABMAP's simple motion model, then openFABMAP's
smoothing ``s * p + (1 - s) / (n + 1)``."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from selfhelp_env.fabmap import _kernels
from selfhelp_env.fabmap.config import FabmapConfig


@dataclass(frozen=True, eq=False)
class SequentialPosterior:
    """Result of :func:`sequential_posterior` for N images.

    Attributes
    ----------
    prob:
        (N, N) ``prob[i, j]`` = p(L_j | Z_i) for the candidate locations j < i - exclude_window,
        0 elsewhere.
    new_place_prob:
        (N,) posterior of the new place.
    best_match:
        (N,) most probable candidate location (ties: lowest index), -1 when there is none.
    best_prob:
        (N,) its posterior (0 when there is none).
    n_candidates:
        (N,) number of candidate locations of each query.
    exclude_window:
        The window used.
    """

    prob: np.ndarray
    new_place_prob: np.ndarray
    best_match: np.ndarray
    best_prob: np.ndarray
    n_candidates: np.ndarray
    exclude_window: int

    def __len__(self) -> int:
        return int(self.new_place_prob.size)

    def rows(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """openFABMAP's match list: ``(query, location, prob)`` with location -1 = new place,
        per query the new place first, then the candidates in order."""
        n = len(self)
        counts = self.n_candidates + 1
        query = np.repeat(np.arange(n), counts)
        starts = np.cumsum(counts) - counts
        within = np.arange(counts.sum()) - np.repeat(starts, counts)
        location = within - 1
        prob = np.where(location < 0, self.new_place_prob[query],
                        self.prob[query, np.maximum(location, 0)])
        return query, location, prob


def sequential_posterior(loc_loglik: np.ndarray, new_place_loglik: np.ndarray,
                         config: FabmapConfig) -> SequentialPosterior:
    """Sequential ("All" mode) posterior from precomputed likelihoods.

    ``loc_loglik`` (N, N): ``loc_loglik[i, j]`` = log p(Z_i | L_j) (only j < i - window is read;
    entries may be relative to a per-query constant shared with ``new_place_loglik``);
    ``new_place_loglik`` (N,). Query i is scored against locations j < i - ``config.exclude_window``
    and the new place, with a uniform prior or, with ``config.motion_model``, openFABMAP's motion
    model; the result is smoothed with ``config.smoothing``. The first query (no candidates) has
    new-place probability 1. If every hypothesis of a query has log-likelihood -inf the
    posterior is uniform (documented fallback; never NaN).
    """
    if not isinstance(config, FabmapConfig):
        raise ValueError(f"config must be a FabmapConfig; got {type(config).__name__}")
    ll = np.ascontiguousarray(loc_loglik, dtype=np.float64)
    new = np.ascontiguousarray(new_place_loglik, dtype=np.float64)
    if new.ndim != 1:
        raise ValueError(f"new_place_loglik must be 1-D (N,); got shape {new.shape}")
    n = new.size
    if ll.shape != (n, n):
        raise ValueError(f"loc_loglik must have shape ({n}, {n}) to match new_place_loglik; got {ll.shape}")
    w = config.exclude_window
    used = np.tril(np.ones((n, n), dtype=bool), -1 - w) if n else np.zeros((0, 0), bool)
    if np.isnan(new).any() or np.isnan(ll[used]).any() or np.isposinf(new).any() or np.isposinf(ll[used]).any():
        raise ValueError("loc_loglik / new_place_loglik must not hold NaN or +inf")
    prob, new_prob, ncand = _kernels.sequential_posterior_kernel(
        ll, new, w, config.smoothing, config.motion_model, config.p_new, config.motion_bias)
    if n:
        masked = np.where(used, prob, -1.0)
        best = np.argmax(masked, axis=1)
        has = ncand > 0
        best_match = np.where(has, best, -1).astype(np.int64)
        best_prob = np.where(has, prob[np.arange(n), best], 0.0)
    else:
        best_match = np.zeros(0, dtype=np.int64)
        best_prob = np.zeros(0)
    return SequentialPosterior(prob, new_prob, best_match, best_prob, ncand, w)
