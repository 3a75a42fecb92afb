"""Posterior over locations (paper Eq. 11-13), the one home of the sequential posterior.

- :func:`sequential_posterior`: openFABMAP's "All" mode from precomputed likelihoods, with a
  uniform prior over the mapped locations and the new place (the paper's setting) or
  openFABMAP's simple motion model, then openFABMAP's smoothing ``s * p + (1 - s) / (n + 1)``
  (the probabilities the openFABMAP conformance tests compare).
- :func:`reduce_map` and :func:`best_log_odds`: the confidence that ranks loop-closure
  hypotheses. Under the uniform prior the log posterior odds of the best location against every
  other hypothesis (the other allowed locations and the new place) are
  ``ll_best - logaddexp(logsumexp_{j != best} ll_j, ll_new)``: exact in log space, so they keep
  ordering hypotheses whose posterior is 1.0 in float64 (saturated), and they do not depend on
  smoothing or on how many locations precede the query. The map part (``reduce_map``) does not
  depend on the new-place term, so the evolution loop reduces it once and re-scores each
  sampling set with one ``(N,)`` vector operation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from selfhelp_env import _config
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
    score:
        (N,) log posterior odds of ``best_match`` against every other hypothesis (finite; the
        loop-closure confidence, see :func:`best_log_odds`). Uniform prior: exact, from the
        likelihoods (independent of smoothing). Motion model: from the smoothed probabilities,
        ``log p_best - log(sum of the other probabilities)`` (the sum taken directly).
    """

    prob: np.ndarray
    new_place_prob: np.ndarray
    best_match: np.ndarray
    best_prob: np.ndarray
    n_candidates: np.ndarray
    exclude_window: int
    score: np.ndarray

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
    used = allowed_mask(n, w)
    if np.isnan(new).any() or np.isnan(ll[used]).any() or np.isposinf(new).any() or np.isposinf(ll[used]).any():
        raise ValueError("loc_loglik / new_place_loglik must not hold NaN or +inf")
    prob, new_prob, ncand = _kernels.sequential_posterior_kernel(
        ll, new, w, config.smoothing, config.motion_model, config.p_new, config.motion_bias)
    if config.motion_model:
        if n:
            masked = np.where(used, prob, -1.0)
            best = np.argmax(masked, axis=1)
            has = ncand > 0
            best_match = np.where(has, best, -1).astype(np.int64)
            best_prob = np.where(has, prob[np.arange(n), best], 0.0)
            others = np.where(used, prob, 0.0)
            others[np.arange(n), best] = 0.0
            with np.errstate(divide="ignore"):
                score = np.log(best_prob) - np.log(others.sum(axis=1) + new_prob)
            score = _finite_odds(np.where(has, score, -np.inf), ncand)
        else:
            best_match, best_prob, score = np.zeros(0, np.int64), np.zeros(0), np.zeros(0)
    else:
        red = reduce_map(ll, w)
        best_match = red.best_match
        best_prob = np.where(best_match >= 0, prob[np.arange(n), np.maximum(best_match, 0)], 0.0) if n else np.zeros(0)
        score = best_log_odds(red, new)
    return SequentialPosterior(prob, new_prob, best_match, best_prob, ncand, w, score)


# ---------------------------------------------------------------------------------------------
# log posterior odds (the loop-closure confidence)

#: Bound of :func:`best_log_odds`: odds that are infinite in exact arithmetic (a hypothesis of
#: likelihood 0, or a query without candidates) are clipped to +-LOG_ODDS_LIMIT (finite).
LOG_ODDS_LIMIT = float(np.finfo(np.float64).max)


@dataclass(frozen=True, eq=False)
class MapReduction:
    """The map part of the uniform-prior posterior, per query (:func:`reduce_map`).

    Attributes
    ----------
    best_match:
        (N,) most likely allowed location (ties: lowest index); -1 when none is allowed.
    best_loglik:
        (N,) its log-likelihood (-inf when none is allowed).
    others_lse:
        (N,) ``logsumexp`` of the log-likelihoods of the OTHER allowed locations (computed with
        the best masked out, never by subtracting exponentials; -inf when there is no other).
    n_allowed:
        (N,) number of allowed locations ``j < i - exclude_window``.
    exclude_window:
        The window used.
    """

    best_match: np.ndarray
    best_loglik: np.ndarray
    others_lse: np.ndarray
    n_allowed: np.ndarray
    exclude_window: int

    def __len__(self) -> int:
        return int(self.best_match.size)


def allowed_mask(n: int, exclude_window: int) -> np.ndarray:
    """(n, n) bool: query i may be matched to location j when ``j < i - exclude_window``."""
    i = np.arange(n)
    return i[None, :] < (i[:, None] - exclude_window)


def logsumexp_rows(a: np.ndarray, axis: int = -1) -> np.ndarray:
    """``log(sum(exp(a)))`` along ``axis`` with max subtraction; -inf where every entry is -inf."""
    a = np.asarray(a, dtype=np.float64)
    m = np.max(a, axis=axis, keepdims=True, initial=-np.inf)
    m_safe = np.where(np.isfinite(m), m, 0.0)
    with np.errstate(divide="ignore"):
        out = np.log(np.sum(np.exp(a - m_safe), axis=axis, keepdims=True)) + m_safe
    result: np.ndarray = np.squeeze(out, axis=axis)
    return result


def reduce_map(loc_loglik: np.ndarray, exclude_window: int) -> MapReduction:
    """Reduce ``loc_loglik`` (N, N), ``[i, j] = log p(Z_i | L_j)`` (only ``j < i - exclude_window``
    is read; -inf allowed, NaN and +inf refused), to per-query best location, its
    log-likelihood, the logsumexp of the other allowed locations and their number."""
    w = _config.check_int("exclude_window", exclude_window, 0)
    ll = np.asarray(loc_loglik, dtype=np.float64)
    if ll.ndim != 2 or ll.shape[0] != ll.shape[1]:
        raise ValueError(f"loc_loglik must be a square (N, N) matrix; got shape {ll.shape}")
    n = ll.shape[0]
    allowed = allowed_mask(n, w)
    masked = np.where(allowed, ll, -np.inf)
    if np.isnan(masked).any() or np.isposinf(masked).any():
        raise ValueError("loc_loglik must not hold NaN or +inf at the allowed locations")
    n_allowed = allowed.sum(axis=1).astype(np.int64)
    has = n_allowed > 0
    best = np.argmax(masked, axis=1) if n else np.zeros(0, np.int64)
    rows = np.arange(n)
    best_ll = np.where(has, masked[rows, best], -np.inf)
    masked[rows, best] = -np.inf
    others = logsumexp_rows(masked, axis=1) if n else np.zeros(0)
    for a in (best_ll, others, n_allowed):
        a.setflags(write=False)
    bm = np.where(has, best, -1).astype(np.int64)
    bm.setflags(write=False)
    return MapReduction(bm, best_ll, others, n_allowed, w)


def best_log_odds(reduction: MapReduction, new_place_loglik: np.ndarray) -> np.ndarray:
    """(N,) log posterior odds of each query's best location against ALL other hypotheses (the
    other allowed locations and the new place), uniform prior (paper Eq. 11-13):
    ``ll_best - logaddexp(others_lse, ll_new)``.

    Finite: odds that are infinite in exact arithmetic are clipped to +-:data:`LOG_ODDS_LIMIT`;
    queries without a candidate get -LOG_ODDS_LIMIT (they are never hypotheses); if every
    hypothesis of a query has likelihood 0 the posterior is uniform (odds ``1 / n_allowed``, the
    documented fallback of :func:`sequential_posterior`).
    """
    if not isinstance(reduction, MapReduction):
        raise ValueError(f"reduction must be a MapReduction (from reduce_map); got {type(reduction).__name__}")
    new = np.asarray(new_place_loglik, dtype=np.float64)
    if new.shape != reduction.best_match.shape:
        raise ValueError(f"new_place_loglik has shape {new.shape}; expected ({len(reduction)},)")
    if np.isnan(new).any() or np.isposinf(new).any():
        raise ValueError("new_place_loglik must not hold NaN or +inf")
    with np.errstate(invalid="ignore"):
        odds = reduction.best_loglik - np.logaddexp(reduction.others_lse, new)
    return _finite_odds(np.where(reduction.best_match >= 0, odds, -np.inf), reduction.n_allowed)


def _finite_odds(odds: np.ndarray, n_allowed: np.ndarray) -> np.ndarray:
    odds = np.where(np.isnan(odds), -np.log(np.maximum(n_allowed, 1)), odds)
    result: np.ndarray = np.clip(odds, -LOG_ODDS_LIMIT, LOG_ODDS_LIMIT)
    return result
