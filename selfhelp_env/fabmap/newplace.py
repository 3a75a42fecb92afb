"""Incremental sampled new-place term (paper Eq. 13) for a fixed set of queries.

The evolution loop grows the sampling set every cycle; this keeps, per query, the running
log-sum-exp of p(Z_q | L_s) over the samples so far, so adding S images costs only their
(Q x S) likelihoods, never a recomputation over the earlier samples or the map.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from selfhelp_env.fabmap._binary import as_binary_csr
from selfhelp_env.fabmap.model import FabMap


class SampledNewPlace:
    """Running ``log mean_s p(Z_q | L_s)`` for the queries given at construction.

    Parameters
    ----------
    fabmap:
        The model (tree and detector settings).
    queries:
        (Q, V) binary observations whose new-place term is maintained.
    """

    def __init__(self, fabmap: FabMap, queries: Any) -> None:
        if not isinstance(fabmap, FabMap):
            raise ValueError(f"fabmap must be a FabMap; got {type(fabmap).__name__}")
        self.fabmap = fabmap
        self._queries = as_binary_csr(queries, "queries", fabmap.n_words)
        self._base = fabmap.base_loglik(self._queries)
        self._acc = np.full(self._queries.shape[0], -np.inf)  # log sum_s p(Z_q | L_s)
        self._n = 0

    @property
    def n_queries(self) -> int:
        return int(self._queries.shape[0])

    @property
    def n_samples(self) -> int:
        """Number of samples added so far (a sample added twice counts twice)."""
        return self._n

    def add(self, samples: Any) -> SampledNewPlace:
        """Add samples (S, V) binary (or a :class:`LocationIndex` of them) to the sampling set;
        costs only their Q x S likelihoods."""
        s = self.fabmap._index(samples, "samples")
        if len(s) == 0:
            return self
        rel = self.fabmap.loglik_matrix(self._queries, s, relative=True)
        self._accumulate(rel, self._base)
        self._n += len(s)
        return self

    def add_logliks(self, ll: np.ndarray) -> SampledNewPlace:
        """Add samples given their precomputed log-likelihood columns ``ll`` (Q, S) =
        log p(Z_q | L_s) (absolute, as :meth:`FabMap.loglik_matrix` returns by default)."""
        a = np.asarray(ll, dtype=np.float64)
        if a.ndim == 1 and a.size == self.n_queries:
            a = a[:, None]
        if a.ndim != 2 or a.shape[0] != self.n_queries:
            raise ValueError(f"ll must have shape ({self.n_queries}, S); got {np.shape(ll)}")
        if np.isnan(a).any() or np.isposinf(a).any():
            raise ValueError("ll must not hold NaN or +inf")
        if a.shape[1] == 0:
            return self
        self._accumulate(a, 0.0)
        self._n += a.shape[1]
        return self

    def _accumulate(self, ll: np.ndarray, offset: float | np.ndarray) -> None:
        m = ll.max(axis=1)
        finite = np.isfinite(m)
        lse = np.full(ll.shape[0], -np.inf)
        if finite.any():
            mf = m[finite]
            lse[finite] = mf + np.log(np.exp(ll[finite] - mf[:, None]).sum(axis=1))
        self._acc = np.logaddexp(self._acc, lse + offset)

    @property
    def loglik(self) -> np.ndarray:
        """(Q,) log mean over all samples so far of p(Z_q | L_s). Raises ``ValueError`` while the
        sampling set is empty."""
        if self._n == 0:
            raise ValueError("the sampling set is empty: add samples first (the mean over no samples is "
                             "undefined), or use the mean-field term FabMap.meanfield_loglik")
        result: np.ndarray = self._acc - np.log(self._n)
        return result

    def copy(self) -> SampledNewPlace:
        """An independent copy (shares the immutable queries and model)."""
        new = object.__new__(SampledNewPlace)
        new.fabmap, new._queries, new._base = self.fabmap, self._queries, self._base
        new._acc, new._n = self._acc.copy(), self._n
        return new
