"""Redundancy and novelty (Sec. IV, Eq. 8-10) and the retrieval multinomial of Algorithm 1,
from a precomputed matrix of log perplexities (queries x documents)."""

from __future__ import annotations

from typing import Optional, Sequence

import numpy as np

from .._config import check_float, check_int

__all__ = ["most_novel", "redundancy_from_log_perplexity", "retrieval_distribution_from_log_perplexity"]

_MAX_LOG = 700.0  # exp(700) is finite in float64


def _index(doc_index, n: int) -> np.ndarray:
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


def redundancy_from_log_perplexity(log_perplexity: np.ndarray, doc_index: Optional[Sequence[int]] = None) -> np.ndarray:
    """R(d_i | D) = max_j -Perplexity(d_i | d_j) (Eq. 8, 9) for each row of a (Q, D) matrix of log
    perplexities, over the columns ``doc_index`` (default all). Returns (Q,) values <= 0 (finite)."""
    lp = np.asarray(log_perplexity, dtype=np.float64)
    if lp.ndim != 2:
        raise ValueError(f"log_perplexity has shape {lp.shape}; expected (queries, documents)")
    if doc_index is not None:
        lp = lp[:, _index(doc_index, lp.shape[1])]
    if lp.shape[1] == 0:
        raise ValueError("log_perplexity has no document columns; redundancy needs at least one document")
    return -np.exp(np.minimum(lp.min(axis=1), _MAX_LOG))


def most_novel(redundancy: np.ndarray, k: int = 1) -> np.ndarray:
    """Indices of the ``k`` lowest redundancies (Eq. 10), lowest first; ties go to the lower index."""
    r = np.asarray(redundancy, dtype=np.float64).ravel()
    k = check_int("k", k, 1, max(1, r.size))
    if r.size == 0:
        raise ValueError("redundancy is empty; there is no image to pick")
    if not np.all(np.isfinite(r)):
        raise ValueError("redundancy contains NaN or inf")
    return np.argsort(r, kind="stable")[:k]


def retrieval_distribution_from_log_perplexity(log_perplexity_row: np.ndarray, temperature: float = 1.0) -> np.ndarray:
    """The retrieval multinomial of Algorithm 1 over documents: p_j ∝ P(d_q|d_j)^(temperature/N_q)
    = exp(-temperature * log Perplexity(d_q|d_j)), a softmax in log space. temperature = 1 gives
    1 / perplexity weights; temperature = N_q gives the raw Eq. 6 likelihoods."""
    temperature = check_float("temperature", temperature, 0.0, lo_open=True)
    lp = np.asarray(log_perplexity_row, dtype=np.float64).ravel()
    if lp.size == 0:
        raise ValueError("log_perplexity_row is empty; there is no document to retrieve")
    x = -temperature * lp
    x -= x.max()
    p = np.exp(x)
    return p / p.sum()
