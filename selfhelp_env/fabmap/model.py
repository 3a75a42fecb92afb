"""FAB-MAP observation model (Cummins & Newman; paper Sec. V-A, Eq. 11-13), as openFABMAP
(``arrenglover/openfabmap``, ``InferBinary``) computes it.

A location made from a single observation Z_L has, per word q, the existence probability
``p(e_q = 1 | L) = a / (a + b)`` with ``a = p(z = Z_Lq | e = 1) p(z_q = 1)`` and
``b = p(z = Z_Lq | e = 0) p(z_q = 0)`` (detector model and training marginal). The observation
likelihood of a query Z is ``log p(Z | L) = sum_q log p(z_q | z_parent(q), L)`` with openFABMAP's
Chow-Liu term (``PzqGzpqL``) or, for naive Bayes, ``log sum_e p(z_q | e) p(e | L)`` (``PzqGL``).
The mean-field new place replaces ``p(e_q | L)`` by the training marginal.

Everything is computed in FAB-MAP 2.0's decomposition:
``log p(Z | L) = B(Z) + D1(L) + sum over words present in L and in A(Z) of e_q(Z)``, where B(Z)
(the likelihood of Z at a location with no words) visits only the words present in Z and their
children, D1(L) only the words of L, and A(Z) is the words of Z and their tree children. So a
(Q x L) likelihood matrix costs O(sum over query words of their posting lists), never
O(Q L V).
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np
import scipy.sparse as sp

from selfhelp_env.fabmap import _kernels
from selfhelp_env.fabmap._binary import as_binary_csr, csc_of
from selfhelp_env.fabmap.chowliu import ChowLiuTree
from selfhelp_env.fabmap.config import FabmapConfig

log = logging.getLogger(__name__)


class LocationIndex:
    """Inverted index of single-observation locations for one :class:`FabMap` (its posting
    lists and FAB-MAP 2.0 ``defaults``), built by :meth:`FabMap.index`. Pass it wherever
    ``locations`` or ``samples`` are accepted to avoid rebuilding the index on every call."""

    __slots__ = ("fabmap", "n_locations", "post_ptr", "post_idx", "defaults")

    def __init__(self, fabmap: FabMap, locations: Any, name: str = "locations") -> None:
        loc = as_binary_csr(locations, name, fabmap.n_words)
        post = csc_of(loc)
        self.fabmap = fabmap
        self.n_locations = int(loc.shape[0])
        self.post_ptr = post.indptr
        self.post_idx = post.indices
        self.defaults = _kernels.location_defaults(loc.indptr, loc.indices, fabmap._d1)

    def __len__(self) -> int:
        return self.n_locations


class FabMap:
    """FAB-MAP likelihoods and posteriors for a Chow-Liu tree and a :class:`FabmapConfig`.

    All matrix arguments are (N, V) binary word occurrences, dense or scipy.sparse (entries > 0
    count as present). Locations are single observations (one image each), as in openFABMAP.
    """

    def __init__(self, tree: ChowLiuTree, config: FabmapConfig | None = None) -> None:
        if not isinstance(tree, ChowLiuTree):
            raise ValueError(f"tree must be a ChowLiuTree; got {type(tree).__name__}")
        self.tree = tree
        self.config = config if config is not None else FabmapConfig()
        if not isinstance(self.config, FabmapConfig):
            raise ValueError(f"config must be a FabmapConfig; got {type(self.config).__name__}")
        v = tree.n_words
        naive = self.config.model == "naive"
        if naive:
            self._parent = np.arange(v, dtype=np.int64)
            self._ch_ptr = np.zeros(v + 1, dtype=np.int64)
            self._ch_idx = np.zeros(0, dtype=np.int64)
        else:
            self._parent = tree.parent.astype(np.int64)
            self._ch_ptr, self._ch_idx = tree.children()
        pz = self._pzgl_tables()
        # log-tables: T[q, zq, zpq, Lzq]
        with np.errstate(divide="ignore"):
            self._log_t = np.log(pz[:, :, :, :2])
            self._log_new = np.ascontiguousarray(np.log(pz[:, :, :, 2]))
        self._tab0 = np.ascontiguousarray(self._log_t[:, :, :, 0])
        # openFABMAP FabMap2 d1..d4, computed as it computes them
        p = pz
        self._d1 = np.log(p[:, 0, 0, 1] / p[:, 0, 0, 0])
        self._d2 = np.log(p[:, 0, 1, 1] / p[:, 0, 1, 0]) - self._d1
        self._d3 = np.log(p[:, 1, 0, 1] / p[:, 1, 0, 0]) - self._d1
        self._d4 = np.log(p[:, 1, 1, 1] / p[:, 1, 1, 0]) - self._d1
        for name in ("_tab0", "_log_new", "_d1", "_d2", "_d3", "_d4"):
            if not np.all(np.isfinite(getattr(self, name))):  # excluded by config/tree validation
                raise ValueError("the detector model and tree give observations of probability 0 or 1")

    # ------------------------------------------------------------------ model tables
    def _pzgl_tables(self) -> np.ndarray:
        """(V, 2, 2, 3) p(z_q | z_parent, L) for (zq, zpq, Lzq in {0, 1}, new place)."""
        t, c = self.tree, self.config
        m = t.p_marginal
        pzge, pzgne = c.p_z_given_e, c.p_z_given_not_e

        def pzq(z: bool) -> np.ndarray:
            return m if z else 1 - m

        def pzqgzpq(z: bool, zp: int) -> np.ndarray:
            base = t.p_given_parent_present if zp else t.p_given_parent_absent
            return base if z else 1 - base

        def pzqgeq(z: bool, e: bool) -> float:
            if e:
                return pzge if z else 1 - pzge
            return pzgne if z else 1 - pzgne

        def peqglzq(lz: bool, e: bool) -> np.ndarray:
            alpha = pzqgeq(lz, True) * pzq(True)
            beta = pzqgeq(lz, False) * pzq(False)
            r = alpha / (alpha + beta)
            result: np.ndarray = r if e else 1 - r
            return result

        out = np.empty((t.n_words, 2, 2, 3))
        for zq in (0, 1):
            for zpq in (0, 1):
                for lz in (0, 1, 2):  # 2 = new place (mean field)
                    pe0 = pzq(False) if lz == 2 else peqglzq(bool(lz), False)
                    pe1 = pzq(True) if lz == 2 else peqglzq(bool(lz), True)
                    if c.model == "naive":
                        p = pe0 * pzqgeq(bool(zq), False) + pe1 * pzqgeq(bool(zq), True)
                    else:
                        z = bool(zq)
                        a = pzq(z) * pzqgeq(not z, False) * pzqgzpq(not z, zpq)
                        b = pzq(not z) * pzqgeq(z, False) * pzqgzpq(z, zpq)
                        p = pe0 * b / (a + b)
                        a = pzq(z) * pzqgeq(not z, True) * pzqgzpq(not z, zpq)
                        b = pzq(not z) * pzqgeq(z, True) * pzqgzpq(z, zpq)
                        p = p + pe1 * b / (a + b)
                    out[:, zq, zpq, lz] = p
        return out

    @property
    def n_words(self) -> int:
        return self.tree.n_words

    def _csr(self, x: Any, name: str) -> sp.csr_matrix:
        return as_binary_csr(x, name, self.n_words)

    def index(self, locations: Any) -> LocationIndex:
        """Prebuilt inverted index of ``locations`` (a map or a sampling set) for repeated calls."""
        return LocationIndex(self, locations)

    def _index(self, x: Any, name: str) -> LocationIndex:
        if isinstance(x, LocationIndex):
            if x.fabmap is not self:
                raise ValueError(f"{name} is a LocationIndex of another FabMap (its tables differ); rebuild it")
            return x
        return LocationIndex(self, x, name)

    def location_models(self, locations: Any) -> np.ndarray:
        """(L, V) p(e_q = 1 | L) of locations made from single observations (dense; for
        inspection, the likelihood routines never form it)."""
        x = self._csr(locations, "locations").toarray().astype(bool)
        m = self.tree.p_marginal
        c = self.config
        a1, b1 = c.p_z_given_e * m, c.p_z_given_not_e * (1 - m)
        a0, b0 = (1 - c.p_z_given_e) * m, (1 - c.p_z_given_not_e) * (1 - m)
        result: np.ndarray = np.where(x, a1 / (a1 + b1), a0 / (a0 + b0))
        return result

    # ------------------------------------------------------------------ likelihoods
    def base_loglik(self, queries: Any) -> np.ndarray:
        """(Q,) B(Z): log p(Z | L) at a location with no words; ``loglik_matrix(...,
        relative=True)`` is log p(Z | L) - B(Z) (openFABMAP FAB-MAP 2.0's likelihoods)."""
        q = self._csr(queries, "queries")
        return _kernels.query_table_sums(q.indptr, q.indices, self._parent, self._ch_ptr, self._ch_idx,
                                         self._tab0, self.n_words)

    def loglik_matrix(self, queries: Any, locations: Any, relative: bool = False) -> np.ndarray:
        """(Q, L) log p(Z_q | L_l) for every query and every single-observation location, by the
        inverted index (cost grows with the words present). ``relative=True`` drops B(Z_q),
        which is the same for every location of one query. Empty inputs give empty axes."""
        q = self._csr(queries, "queries")
        idx = self._index(locations, "locations")
        base = np.zeros(q.shape[0]) if relative else self.base_loglik(q)
        return _kernels.index_loglik(q.indptr, q.indices, idx.post_ptr, idx.post_idx, idx.defaults, base,
                                     self._parent, self._ch_ptr, self._ch_idx, self._d2, self._d3, self._d4,
                                     self.n_words)

    def meanfield_loglik(self, queries: Any, relative: bool = False) -> np.ndarray:
        """(Q,) mean-field new-place log-likelihood: the training marginals stand in for a new
        place's existence probabilities (openFABMAP ``MEAN_FIELD``)."""
        q = self._csr(queries, "queries")
        out = _kernels.query_table_sums(q.indptr, q.indices, self._parent, self._ch_ptr, self._ch_idx,
                                        self._log_new, self.n_words)
        if relative:
            out = out - self.base_loglik(q)
        return out

    def new_place_loglik(self, queries: Any, samples: Any = None, relative: bool = False) -> np.ndarray:
        """(Q,) new-place log-likelihood. With ``samples`` (S, V): the sampled term of Eq. 13,
        ``log mean_s p(Z_q | L_s)`` over every sample once; with ``samples=None``: the mean-field
        term. An empty sampling set (S = 0) raises ``ValueError`` (the mean is undefined)."""
        if samples is None:
            return self.meanfield_loglik(queries, relative=relative)
        s = self._index(samples, "samples")
        if len(s) == 0:
            raise ValueError("samples is empty (0 images): the sampled new-place term needs at least one "
                             "sample; pass samples=None for the mean-field term")
        q = self._csr(queries, "queries")
        ll = self.loglik_matrix(q, s, relative=True)
        out = _kernels.logmeanexp_rows(ll)
        if not relative:
            out = out + self.base_loglik(q)
        return out

    def loglik_matrix_dense(self, queries: Any, locations: Any) -> np.ndarray:
        """(Q, L) log p(Z_q | L_l) by openFABMAP FabMap1's O(Q L V) loop over every word (a
        reference for :meth:`loglik_matrix`; slow for large inputs)."""
        q = self._csr(queries, "queries").toarray().astype(np.int64)
        loc = self._csr(locations, "locations").toarray().astype(np.int64)
        return _kernels.dense_loglik_reference(q, loc, self._parent, np.ascontiguousarray(self._log_t))

    # ------------------------------------------------------------------ posteriors
    def localize(self, queries: Any, locations: Any, samples: Any = None) -> np.ndarray:
        """(Q, L + 1) posterior of each query over a fixed map of ``locations`` (column j + 1)
        and the new place (column 0): uniform prior, openFABMAP smoothing. The new-place term is
        sampled from ``samples`` or, when ``samples`` is None, mean-field."""
        q = self._csr(queries, "queries")
        idx = self._index(locations, "locations")
        if samples is None:
            sidx, new = idx, self.meanfield_loglik(q, relative=True)
        else:
            sidx = self._index(samples, "samples")
            if len(sidx) == 0:
                raise ValueError("samples is empty (0 images): the sampled new-place term needs at least one "
                                 "sample; pass samples=None for the mean-field term")
            new = np.zeros(q.shape[0])
        return _kernels.index_localize(q.indptr, q.indices, idx.post_ptr, idx.post_idx, idx.defaults,
                                       sidx.post_ptr, sidx.post_idx, sidx.defaults, samples is not None, new,
                                       self._parent, self._ch_ptr, self._ch_idx, self._d2, self._d3, self._d4,
                                       self.n_words, self.config.smoothing)

    def sequence(self, observations: Any, samples: Any = None) -> SequentialPosterior:
        """openFABMAP's "All" mode over a sequence: each image is scored against the earlier
        images (minus ``config.exclude_window``) and the new place, then added as a location.
        ``samples`` gives the sampled new-place term; None gives the mean-field term (and
        ``config.new_place == "sampled"`` then raises)."""
        if samples is None and self.config.new_place == "sampled":
            raise ValueError("config.new_place='sampled' needs samples (the sampling set); pass samples=... "
                             "or use new_place='meanfield'")
        o = self._csr(observations, "observations")
        ll = self.loglik_matrix(o, o, relative=True)
        new = self.new_place_loglik(o, samples, relative=True)
        return sequential_posterior(ll, new, self.config)


from selfhelp_env.fabmap.posterior import SequentialPosterior, sequential_posterior
