"""Chow-Liu tree over visual words (Chow & Liu 1968; FAB-MAP's observation model).

Learning follows openFABMAP's ``ChowLiuTree::make`` exactly in its estimates: marginals
``0.98 * count / N + 0.01``, conditionals ``0.98 * count / total + 0.01`` (0.01 when the parent
never / always occurs), joints unsmoothed, mutual information summed over the four cells. The
maximum spanning tree is found with Prim's algorithm on the complete graph (same total weight as
openFABMAP's Kruskal), whose mutual-information rows are computed when a vertex joins the tree
from sparse co-occurrence counts: memory is O(V), not O(V^2), so 11,000-word vocabularies fit.
The tree is rooted, as openFABMAP roots it, at the lower-index word of the highest-information
edge.
"""

from __future__ import annotations

import hashlib
import logging
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from selfhelp_env import _config
from selfhelp_env.cache import as_cache
from selfhelp_env.fabmap import _kernels
from selfhelp_env.fabmap._binary import as_binary_csr, csc_of

log = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class ChowLiuTree:
    """A Chow-Liu tree over V binary words.

    Attributes
    ----------
    parent:
        (V,) int64 parent word of each word; the root is its own parent (openFABMAP convention).
    p_marginal:
        (V,) p(z_q = 1).
    p_given_parent_present:
        (V,) p(z_q = 1 | z_parent = 1) (the marginal for the root).
    p_given_parent_absent:
        (V,) p(z_q = 1 | z_parent = 0) (the marginal for the root).
    total_mi:
        Sum of the openFABMAP mutual information of the V - 1 tree edges on the training data
        (0 for V = 1, and 0 unless given for a tree loaded from arrays; recompute it with
        :meth:`mutual_information`).
    n_train:
        Number of training images (0 when loaded from arrays).
    """

    parent: np.ndarray
    p_marginal: np.ndarray
    p_given_parent_present: np.ndarray
    p_given_parent_absent: np.ndarray
    total_mi: float = 0.0
    n_train: int = 0

    def __post_init__(self) -> None:
        parent = np.asarray(self.parent)
        if parent.ndim != 1 or parent.size == 0:
            raise ValueError(f"parent must be a non-empty 1-D array; got shape {parent.shape}")
        v = parent.size
        if not np.all(np.isfinite(parent)) or np.any(parent != np.round(parent)):
            raise ValueError("parent must hold integer word indices")
        parent = parent.astype(np.int64)
        if parent.min() < 0 or parent.max() >= v:
            raise ValueError(f"parent indices must be in [0, {v - 1}]; got [{parent.min()}, {parent.max()}]")
        object.__setattr__(self, "parent", parent)
        for name in ("p_marginal", "p_given_parent_present", "p_given_parent_absent"):
            a = np.asarray(getattr(self, name), dtype=np.float64)
            if a.shape != (v,):
                raise ValueError(f"{name} must have shape ({v},); got {a.shape}")
            if not np.all((a > 0.0) & (a < 1.0)):
                bad = a[~((a > 0.0) & (a < 1.0))][0]
                raise ValueError(
                    f"{name} must hold probabilities strictly in (0, 1) (a word that is always or never "
                    f"seen makes observations impossible); found {bad!r}"
                )
            object.__setattr__(self, name, a)
        roots = np.flatnonzero(parent == np.arange(v))
        if roots.size != 1:
            raise ValueError(f"parent must describe a tree with exactly one root (own parent); found {roots.size}")
        # acyclic: every word reaches the root
        if not np.all(_reaches_root(parent, int(roots[0]))):
            raise ValueError("parent contains a cycle: not every word reaches the root")

    # ------------------------------------------------------------------ construction
    @classmethod
    def fit(cls, binary: Any) -> ChowLiuTree:
        """Learn the tree from training images, ``binary`` (N, V) word occurrences (dense or
        scipy.sparse; entries > 0 count as present). Needs N >= 1 and V >= 1."""
        t0 = time.perf_counter()
        x = as_binary_csr(binary, "binary")
        n, v = x.shape
        if n < 1 or v < 1:
            raise ValueError(f"binary must have at least one image and one word; got shape {x.shape}")
        xc = csc_of(x)
        counts = np.diff(xc.indptr).astype(np.int64)
        if v == 1:
            parent = np.zeros(1, dtype=np.int64)
        else:
            prim_parent, edge_mi = _kernels.chowliu_prim(x.indptr, x.indices, xc.indptr, xc.indices, counts, n)
            # openFABMAP roots the tree at word1 (< word2) of the highest-information edge
            kids = np.arange(1, v)
            emi = edge_mi[kids]
            lo = np.minimum(kids, prim_parent[kids])
            hi = np.maximum(kids, prim_parent[kids])
            best = np.lexsort((hi, lo, -emi))[0]
            root = int(lo[best])
            parent = _reroot(prim_parent, root)
        pm = 0.98 * counts / n + 0.01
        kids = np.flatnonzero(parent != np.arange(v))
        par = parent[kids]
        n11 = _kernels.pair_counts(x.indptr, x.indices, xc.indptr, xc.indices, kids, par)
        cpar = counts[par]
        ppres = pm.copy()
        pabs = pm.copy()
        with np.errstate(divide="ignore", invalid="ignore"):
            ppres[kids] = np.where(cpar > 0, 0.98 * n11 / np.maximum(cpar, 1) + 0.01, 0.01)
            tot0 = n - cpar
            pabs[kids] = np.where(tot0 > 0, 0.98 * (counts[kids] - n11) / np.maximum(tot0, 1) + 0.01, 0.01)
        mi = _kernels.mutual_information_pairs(counts, n11, kids, par, n) if kids.size else np.zeros(0)
        total = float(mi.sum())
        neg = int(np.sum(mi < 0))
        if neg:
            log.warning(
                "Chow-Liu tree uses %d edges of negative (smoothed) mutual information; openFABMAP's "
                "Kruskal with information threshold 0 would fail on these data", neg)
        log.info("Chow-Liu tree: %d words, %d images, total MI %.6g, %.2f s", v, n, total, time.perf_counter() - t0)
        return cls(parent, pm, ppres, pabs, total_mi=total, n_train=n)

    @classmethod
    def from_openfabmap(cls, tree: np.ndarray, total_mi: float = 0.0) -> ChowLiuTree:
        """From openFABMAP's (4, V) float64 tree matrix: rows parent, P(z), P(z | parent present),
        P(z | parent absent)."""
        t = np.asarray(tree, dtype=np.float64)
        if t.ndim != 2 or t.shape[0] != 4:
            raise ValueError(f"tree must be openFABMAP's (4, V) matrix; got shape {t.shape}")
        return cls(t[0], t[1], t[2], t[3], total_mi=float(total_mi))

    def to_openfabmap(self) -> np.ndarray:
        """openFABMAP's (4, V) float64 tree matrix."""
        return np.stack([self.parent.astype(np.float64), self.p_marginal,
                         self.p_given_parent_present, self.p_given_parent_absent])

    # ------------------------------------------------------------------ queries
    @property
    def n_words(self) -> int:
        return int(self.parent.size)

    @property
    def root(self) -> int:
        return int(np.flatnonzero(self.parent == np.arange(self.n_words))[0])

    def edges(self) -> np.ndarray:
        """(V - 1, 2) int64 (child, parent) pairs."""
        kids = np.flatnonzero(self.parent != np.arange(self.n_words))
        return np.stack([kids, self.parent[kids]], axis=1)

    def children(self) -> tuple[np.ndarray, np.ndarray]:
        """Children lists as CSR ``(indptr (V+1,), indices)``, ascending within each word; the root
        is not its own child."""
        e = self.edges()
        order = np.lexsort((e[:, 0], e[:, 1]))
        kids = e[order, 0].astype(np.int64)
        ptr = np.zeros(self.n_words + 1, dtype=np.int64)
        np.add.at(ptr, e[:, 1] + 1, 1)
        return np.cumsum(ptr), kids

    def mutual_information(self, binary: Any) -> float:
        """Total openFABMAP mutual information of this tree's edges on the images ``binary``."""
        return float(edge_mutual_information(binary, self.edges()).sum())

    # ------------------------------------------------------------------ persistence
    def to_arrays(self) -> tuple[dict[str, Any], dict[str, Any]]:
        """``(arrays, meta)`` (the package's one cached-build protocol)."""
        arrays = {"tree": self.to_openfabmap(), "total_mi": np.float64(self.total_mi), "n_train": np.int64(self.n_train)}
        return arrays, {"n_words": int(self.n_words), "n_train": int(self.n_train)}

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray], meta: dict[str, Any] | None = None) -> ChowLiuTree:
        """Inverse of :meth:`to_arrays` (``meta`` is informational)."""
        t = cls.from_openfabmap(arrays["tree"], float(arrays["total_mi"]))
        object.__setattr__(t, "n_train", int(arrays["n_train"]))
        return t

    @classmethod
    def fit_cached(cls, binary: Any, config: None = None, cache: Any = None, *, key_parts: tuple[Any, ...] = (),
                   progress: bool = False) -> ChowLiuTree:
        """:meth:`fit` through :class:`selfhelp_env.cache.Cache` (kind ``chowliu``), with the
        package's one cached-build signature ``fit_cached(data, config, cache=None, *,
        key_parts=(), progress=False)``. The tree has no settings, so ``config`` must be None;
        ``progress`` is accepted for the protocol (the fit is one pass, it logs its time). The key
        is ``config_key(*key_parts)`` plus a digest of ``binary``, so a changed input rebuilds."""
        if config is not None:
            raise ValueError(f"config={config!r}: the Chow-Liu tree has no settings; pass None")
        _config.check_choice("progress", progress, (True, False))
        x = as_binary_csr(binary, "binary")
        h = hashlib.sha256()
        h.update(np.asarray(x.shape, dtype=np.int64).tobytes())
        h.update(x.indptr.tobytes())
        h.update(x.indices.tobytes())
        key = _config.config_key("chowliu-v1", *key_parts, h.hexdigest())
        arrays, meta = as_cache(cache).get_or_build("chowliu", key, lambda: cls.fit(x).to_arrays())
        return cls.from_arrays(arrays, meta)


def edge_mutual_information(binary: Any, pairs: np.ndarray) -> np.ndarray:
    """openFABMAP mutual information (smoothed marginals, unsmoothed joints, four cells) of word
    pairs ``pairs`` (K, 2) on the images ``binary`` (N, V)."""
    x = as_binary_csr(binary, "binary")
    n = x.shape[0]
    if n < 1:
        raise ValueError("binary must have at least one image")
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    xc = csc_of(x)
    counts = np.diff(xc.indptr).astype(np.int64)
    a = np.ascontiguousarray(pairs[:, 0])
    b = np.ascontiguousarray(pairs[:, 1])
    n11 = _kernels.pair_counts(x.indptr, x.indices, xc.indptr, xc.indices, a, b)
    return _kernels.mutual_information_pairs(counts, n11, a, b, n)


def mutual_information_matrix(binary: Any) -> np.ndarray:
    """Dense (V, V) openFABMAP mutual-information matrix (diagonal 0), by numpy matrix products.
    For small vocabularies and tests: memory is V^2 float64."""
    x = as_binary_csr(binary, "binary")
    n, v = x.shape
    xd = x.toarray().astype(np.float64)
    c = xd.sum(0)
    n11 = xd.T @ xd
    n10 = c[:, None] - n11
    n01 = c[None, :] - n11
    n00 = n - c[:, None] - c[None, :] + n11
    p1 = 0.98 * c / n + 0.01
    p0 = 1 - p1
    out = np.zeros((v, v))
    for nn, pa, pb in ((n00, p0[:, None], p0[None, :]), (n01, p0[:, None], p1[None, :]),
                       (n10, p1[:, None], p0[None, :]), (n11, p1[:, None], p1[None, :])):
        pj = nn / n
        with np.errstate(divide="ignore", invalid="ignore"):
            out += np.where(nn > 0, pj * np.log(np.where(nn > 0, pj, 1.0) / (pa * pb)), 0.0)
    np.fill_diagonal(out, 0.0)
    return out


def _reroot(prim_parent: np.ndarray, root: int) -> np.ndarray:
    """Parent pointers of the same undirected tree rooted at ``root`` (root is its own parent)."""
    v = prim_parent.size
    kids = np.flatnonzero(prim_parent >= 0)
    a = np.concatenate([kids, prim_parent[kids]])
    b = np.concatenate([prim_parent[kids], kids])
    order = np.argsort(a, kind="stable")
    a, b = a[order], b[order]
    ptr = np.searchsorted(a, np.arange(v + 1))
    parent = np.full(v, -1, dtype=np.int64)
    parent[root] = root
    frontier = np.array([root], dtype=np.int64)
    while frontier.size:
        starts, ends = ptr[frontier], ptr[frontier + 1]
        lens = ends - starts
        src = np.repeat(frontier, lens)
        idx = np.repeat(starts - np.cumsum(np.concatenate([[0], lens[:-1]])), lens) + np.arange(lens.sum())
        nb = b[idx]
        new = parent[nb] < 0
        parent[nb[new]] = src[new]
        frontier = nb[new]
    return parent


def _reaches_root(parent: np.ndarray, root: int) -> np.ndarray:
    """Whether each word reaches the root by following parents (False inside cycles), by pointer
    doubling: after ceil(log2 V) + 1 squarings every ancestor chain of an acyclic tree ends at
    the root, its own parent."""
    anc = parent.copy()
    for _ in range(int(np.ceil(np.log2(max(parent.size, 2)))) + 1):
        anc = anc[anc]
    result: np.ndarray = anc == root
    return result
