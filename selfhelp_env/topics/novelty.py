"""Redundancy and novelty (Sec. IV, Eq. 8-10) and the retrieval multinomial of Algorithm 1
(its one implementation: weights, draws), from a precomputed matrix of log perplexities
(queries x documents)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numba import njit

from .._config import check_float, check_int

__all__ = [
    "draw_retrievals", "expected_unique_draws", "most_novel", "redundancy_from_log_perplexity",
    "redundancy_from_min_log_perplexity", "retrieval_distribution", "retrieval_distribution_from_log_perplexity",
    "retrieval_log_weights", "unique_draw_counts",
]

_MAX_LOG = 700.0  # exp(700) is finite in float64


def _index(doc_index: Any, n: int) -> np.ndarray:
    idx = np.asarray(doc_index)
    if idx.dtype == bool:
        if idx.shape != (n,):
            raise ValueError(f"doc_index is a boolean mask of shape {idx.shape}; expected ({n},)")
        idx = np.flatnonzero(idx)
    idx = idx.astype(np.int64).ravel()
    if idx.size == 0:
        raise ValueError("doc_index is empty; redundancy needs at least one document in the set")
    if idx.min() < 0 or idx.max() >= n:
        raise ValueError(f"doc_index has entries outside [0, {n}): min {idx.min()}, max {idx.max()}")
    return idx


def redundancy_from_log_perplexity(log_perplexity: np.ndarray, doc_index: Sequence[int] | None = None) -> np.ndarray:
    """R(d_i | D) = max_j -Perplexity(d_i | d_j) (Eq. 8, 9) for each row of a (Q, D) matrix of log
    perplexities, over the columns ``doc_index`` (default all). Returns (Q,) values <= 0 (finite)."""
    lp = np.asarray(log_perplexity, dtype=np.float64)
    if lp.ndim != 2:
        raise ValueError(f"log_perplexity has shape {lp.shape}; expected (queries, documents)")
    if doc_index is not None:
        lp = lp[:, _index(doc_index, lp.shape[1])]
    if lp.shape[1] == 0:
        raise ValueError("log_perplexity has no document columns; redundancy needs at least one document")
    return redundancy_from_min_log_perplexity(lp.min(axis=1))


def redundancy_from_min_log_perplexity(min_log_perplexity: np.ndarray) -> np.ndarray:
    """R = -Perplexity of the best-explaining document (Eq. 9) from ``min_j log Perplexity(d_i | d_j)``
    (a running reduction kept by the evolution loop). Finite (<= 0)."""
    return -np.exp(np.minimum(np.asarray(min_log_perplexity, dtype=np.float64), _MAX_LOG))


def most_novel(redundancy: np.ndarray, k: int = 1) -> np.ndarray:
    """Indices of the ``k`` lowest redundancies (Eq. 10), lowest first; ties go to the lower index."""
    r = np.asarray(redundancy, dtype=np.float64).ravel()
    k = check_int("k", k, 1, max(1, r.size))
    if r.size == 0:
        raise ValueError("redundancy is empty; there is no image to pick")
    if not np.all(np.isfinite(r)):
        raise ValueError("redundancy contains NaN or inf")
    return np.argsort(r, kind="stable")[:k]


def _temperatures(temperature: float | np.ndarray, n_rows: int) -> np.ndarray:
    a = np.asarray(temperature)
    if a.ndim == 0:
        return np.full(n_rows, check_float("temperature", temperature, 0.0, lo_open=True))
    if a.shape != (n_rows,) or a.dtype == bool or not np.issubdtype(a.dtype, np.number):
        raise ValueError(f"temperature has shape {a.shape} dtype {a.dtype}; allowed: a number > 0 or "
                         f"({n_rows},) numbers > 0, one per row")
    t = a.astype(np.float64)
    bad = ~(np.isfinite(t) & (t > 0))
    if bad.any():
        raise ValueError(f"temperature[{int(np.flatnonzero(bad)[0])}]={t[bad][0]!r} is not allowed; allowed: finite numbers > 0")
    return t


def _shifted_log_weights(log_perplexity: np.ndarray, temperature: float | np.ndarray) -> tuple[np.ndarray, bool]:
    """``-temperature * log_perplexity`` minus its row maximum (validated), and whether the input was 1-D."""
    lp = np.asarray(log_perplexity, dtype=np.float64)
    one = lp.ndim == 1
    lp = np.atleast_2d(lp)
    if lp.ndim != 2 or lp.shape[1] == 0:
        raise ValueError(f"log_perplexity has shape {np.shape(log_perplexity)}; expected (D,) or (Q, D) with D >= 1")
    t = _temperatures(temperature, lp.shape[0])
    with np.errstate(over="ignore", invalid="ignore"):
        z = lp * -t[:, None]
    if not np.isfinite(z).all():
        if not np.isfinite(lp).all():
            raise ValueError("log_perplexity must be finite")
        r = int(np.flatnonzero(~np.isfinite(z).all(axis=1))[0])
        raise ValueError(
            f"temperature={t[r]!r} times the log perplexities (up to {np.abs(lp[r]).max():.4g}) overflows to inf; "
            f"allowed: temperature * |log perplexity| <= {np.finfo(np.float64).max:.3g}")
    z -= z.max(axis=1, keepdims=True)
    return z, one


def retrieval_log_weights(log_perplexity: np.ndarray, temperature: float | np.ndarray = 1.0) -> np.ndarray:
    """Log of the retrieval multinomial of Algorithm 1 (the one implementation), row-wise:
    ``log p_j = -temperature * log Perplexity(d_q | d_j) - logsumexp``, a log-softmax with max
    subtraction, i.e. ``p_j ∝ P(d_q | d_j)^(temperature / N_q)``.

    ``log_perplexity`` is (D,) or (Q, D); ``temperature`` a number > 0 or one per row (e.g.
    ``tau * N_q`` for the literal Eq. 6 at tau = 1). Large exponents stay finite (nothing is
    exponentiated before the row maximum is subtracted); a temperature whose product with the log
    perplexities overflows to inf is refused with a ``ValueError`` naming it.
    """
    z, one = _shifted_log_weights(log_perplexity, temperature)
    z -= np.log(np.exp(z).sum(axis=1, keepdims=True))
    return z[0] if one else z


def retrieval_distribution_from_log_perplexity(log_perplexity: np.ndarray, temperature: float | np.ndarray = 1.0) -> np.ndarray:
    """The retrieval multinomial of Algorithm 1 over documents, ``p_j ∝ P(d_q|d_j)^(temperature/N_q)
    = exp(-temperature * log Perplexity(d_q|d_j))``, row-wise for (D,) or (Q, D) input (the
    probabilities of :func:`retrieval_log_weights`). temperature = 1 gives 1 / perplexity weights;
    temperature = N_q gives the raw Eq. 6 likelihoods."""
    z, one = _shifted_log_weights(log_perplexity, temperature)
    p = np.exp(z, out=z)
    p /= p.sum(axis=1, keepdims=True)
    result: np.ndarray = p[0] if one else p
    return result


#: Short name used by the evolution loop.
retrieval_distribution = retrieval_distribution_from_log_perplexity


def draw_retrievals(log_perplexity: np.ndarray, temperature: float | np.ndarray, n_samples: int,
                    rng: np.random.Generator | int | None) -> np.ndarray:
    """(Q, n_samples) document indices drawn from each row's retrieval multinomial (inverse CDF,
    one uniform per draw, rows in order). Every index is in ``[0, D)``, always."""
    n_samples = check_int("n_samples", n_samples, 0)
    rng = np.random.default_rng(rng)
    lp = np.atleast_2d(np.asarray(log_perplexity, dtype=np.float64))
    q, d = lp.shape
    if q == 0 or n_samples == 0:
        return np.zeros((q, n_samples), dtype=np.int64)
    cdf = np.cumsum(retrieval_distribution_from_log_perplexity(lp, temperature), axis=1)
    u = rng.random((q, n_samples))
    result: np.ndarray = _inverse_cdf_rows(cdf, u)
    return result


def expected_unique_draws(log_perplexity: np.ndarray, temperature: float | np.ndarray, n_samples: int) -> np.ndarray:
    """(Q,) expected number of distinct documents among ``n_samples`` draws from each row's
    retrieval multinomial: ``sum_j 1 - (1 - p_j)^n`` (exact, no sampling; ``(1 - p)^n`` as
    ``exp(n log1p(-p))``). Between 1 (a delta) and ``min(n, D)`` (uniform, large D)."""
    n_samples = check_int("n_samples", n_samples, 0)
    p = np.atleast_2d(retrieval_distribution_from_log_perplexity(log_perplexity, temperature))
    with np.errstate(divide="ignore"):
        miss = np.exp(n_samples * np.log1p(-np.minimum(p, 1.0)))
    result: np.ndarray = (1.0 - miss).sum(axis=1)
    return result


@njit(cache=True)
def _inverse_cdf_rows(cdf: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Row-wise inverse CDF: for each ``u[r, s]`` in [0, 1) the first index k with
    ``cdf[r, k] > u[r, s] * cdf[r, -1]`` (binary search), clamped to ``[0, D - 1]``; a category of
    probability 0 is never drawn."""
    q, d = cdf.shape
    n = u.shape[1]
    out = np.empty((q, n), dtype=np.int64)
    for r in range(q):
        total = cdf[r, d - 1]
        for s in range(n):
            x = u[r, s] * total
            lo, hi = 0, d - 1
            while lo < hi:
                mid = (lo + hi) // 2
                if cdf[r, mid] > x:
                    hi = mid
                else:
                    lo = mid + 1
            out[r, s] = lo
    return out


def unique_draw_counts(draws: np.ndarray) -> np.ndarray:
    """(Q,) number of distinct documents among each row of ``draws`` (Q, n)."""
    d = np.sort(np.atleast_2d(np.asarray(draws, dtype=np.int64)), axis=1)
    if d.shape[1] == 0:
        return np.zeros(d.shape[0], dtype=np.int64)
    result: np.ndarray = 1 + np.count_nonzero(d[:, 1:] != d[:, :-1], axis=1)
    return result
