"""Visual vocabulary: k-means centroids learnt with faiss, and nearest-word quantisation.

Training (:func:`train_vocabulary`) runs faiss' Lloyd k-means (``faiss.Clustering``, the engine
behind ``faiss.Kmeans``) on a seeded uniform sub-sample of the descriptors. For thousands of
words the exact assignment step (every descriptor against every centroid) dominates, so by
default from 1,000 words on the assignment during training uses a faiss HNSW graph over the
current centroids (approximate nearest centroid; on SIFT it reaches a lower k-means objective in
the same time budget than exact assignment, see ``scripts/benches/vision.py``). Quantisation after
training is always exact (BLAS blocks + numpy argmax, or ``faiss.IndexFlatL2``).

Determinism: the sub-sample comes from ``numpy.random.default_rng(seed)``, the initial centroids
from faiss' seeded sampler. faiss builds HNSW graphs with several threads in an order that may
vary, so HNSW training runs faiss' Lloyd loop step for step in :func:`lloyd`, which builds each
iteration's graph on one thread and searches it (the bulk of the work) on several: the same seed
gives the same centroids on any thread count, bit for bit, and the same as ``faiss.Clustering`` on
one thread.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import faiss
import numpy as np
from numba import njit

from selfhelp_env import _config
from selfhelp_env.vision.features import to_float

log = logging.getLogger(__name__)

#: Vocabulary size from which ``assign="auto"`` uses HNSW assignment during training.
HNSW_FROM = 1_000
HNSW_M = 8
HNSW_EF_SEARCH = 8
HNSW_EF_CONSTRUCTION = 20


@contextlib.contextmanager
def faiss_threads(n: int | None) -> Iterator[None]:
    """Run the block with ``n`` faiss (OpenMP) threads, restoring the previous count; ``None``
    leaves the setting alone."""
    if n is None:
        yield
        return
    _config.check_int("threads", n, 1)
    before = faiss.omp_get_max_threads()
    faiss.omp_set_num_threads(int(n))
    try:
        yield
    finally:
        faiss.omp_set_num_threads(before)


@dataclass(frozen=True, eq=False)
class Vocabulary:
    """A visual vocabulary: ``centroids`` ``(K, D)`` float32, one row per word.

    ``detector`` and ``rootsift`` record which descriptors the words describe, so
    :meth:`quantise_raw` can convert stored uint8 descriptors the same way. ``meta`` holds
    training facts (number of training descriptors, iterations, objective, seconds).
    """

    centroids: np.ndarray
    detector: str = "sift"
    rootsift: bool = False
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        c = np.ascontiguousarray(self.centroids, dtype=np.float32)
        if c.ndim != 2 or c.shape[0] < 1:
            raise ValueError(f"centroids must be a non-empty (K, D) array, got shape {c.shape}")
        if not np.all(np.isfinite(c)):
            raise ValueError("centroids contain NaN or inf")
        object.__setattr__(self, "centroids", c)
        object.__setattr__(self, "_index", None)
        object.__setattr__(self, "_norms", None)

    @property
    def size(self) -> int:
        """Number of words K."""
        return int(self.centroids.shape[0])

    def __len__(self) -> int:
        return self.size

    @property
    def dim(self) -> int:
        return int(self.centroids.shape[1])

    def _flat_index(self) -> faiss.IndexFlatL2:
        if self._index is None:  # type: ignore[attr-defined]
            index = faiss.IndexFlatL2(self.dim)
            index.add(self.centroids)
            object.__setattr__(self, "_index", index)
        return self._index  # type: ignore[attr-defined]

    def quantise(self, descriptors: np.ndarray, return_distance: bool = False, method: str = "blas"):
        """Nearest word (exact squared L2) of each float descriptor row.

        ``method="blas"`` (default) computes ``x @ centroids.T`` in blocks with numpy's BLAS and
        takes the row maxima of ``x . c - |c|^2 / 2`` with numpy; ``method="faiss"`` searches a faiss
        ``IndexFlatL2``. Both are exact up to float32 rounding of near-ties (they agree on
        essentially every descriptor); the BLAS path is about twice as fast on this machine
        (``scripts/benches/vision.py`` reports both). Returns ``(n,)`` int64 word ids, and with
        ``return_distance`` also the ``(n,)`` float32 squared distances.
        """
        _config.check_choice("method", method, ("blas", "faiss"))
        x = np.ascontiguousarray(descriptors, dtype=np.float32)
        if x.ndim != 2 or x.shape[1] != self.dim:
            raise ValueError(f"descriptors must be (n, {self.dim}), got shape {x.shape}")
        if len(x) == 0:
            ids, dist = np.zeros(0, np.int64), np.zeros(0, np.float32)
        elif method == "faiss":
            dist, ids = self._flat_index().search(x, 1)
            ids, dist = ids[:, 0].astype(np.int64), dist[:, 0]
        else:
            ids, dist = self._quantise_blas(x)
        return (ids, dist) if return_distance else ids

    def _quantise_blas(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # argmin_j |x - c_j|^2 = argmax_j (x . c_j - |c_j|^2 / 2); scaling by 1/2 is exact in
        # floating point, so the order (and the lowest-index tie rule) equals that of
        # |c_j|^2 - 2 x . c_j. numpy's SIMD argmax keeps the pass over the block cheap.
        c = self.centroids
        if self._norms is None:  # type: ignore[attr-defined]
            object.__setattr__(self, "_norms", 0.5 * np.einsum("ij,ij->i", c, c))
        half_norms = self._norms  # type: ignore[attr-defined]
        ids = np.empty(len(x), np.int64)
        best = np.empty(len(x), np.float32)
        block = max(256, (1 << 22) // self.size)  # ~16 MB of dot products per block
        for a in range(0, len(x), block):
            b = min(a + block, len(x))
            dots = x[a:b] @ c.T
            dots -= half_norms
            j = dots.argmax(axis=1)
            ids[a:b] = j
            best[a:b] = dots[np.arange(b - a), j]
        dist = np.einsum("ij,ij->i", x, x) - 2.0 * best
        return ids, np.maximum(dist, 0.0).astype(np.float32)

    def quantise_raw(self, raw: np.ndarray) -> np.ndarray:
        """Word ids of stored uint8 descriptors (converted as the vocabulary was trained)."""
        return self.quantise(to_float(np.asarray(raw, np.uint8), self.detector, self.rootsift))

    # persistence ---------------------------------------------------------------------------
    def to_arrays(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        meta = {"detector": self.detector, "rootsift": bool(self.rootsift), **self.meta}
        return {"centroids": self.centroids}, meta

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> Vocabulary:
        meta = dict(meta)
        detector = meta.pop("detector", "sift")
        rootsift = bool(meta.pop("rootsift", False))
        return cls(arrays["centroids"], detector, rootsift, meta)

    def save(self, path: str | os.PathLike) -> None:
        """Write to an ``.npz`` file (exact round trip with :meth:`load`)."""
        arrays, meta = self.to_arrays()
        entries: dict[str, Any] = {"meta": np.array(json.dumps(meta, sort_keys=True)), **arrays}
        np.savez(path, **entries)

    @classmethod
    def load(cls, path: str | os.PathLike) -> Vocabulary:
        with np.load(path, allow_pickle=False) as z:
            return cls.from_arrays({"centroids": z["centroids"]}, json.loads(str(z["meta"])))


#: faiss' perturbation of a split centroid (``split_clusters``: a bit above float16's epsilon)
_SPLIT_EPS = 1 / 1024.0


def lloyd(x: np.ndarray, k: int, seed: int, n_iter: int, index: faiss.Index,
          threads: int | None = None) -> tuple[np.ndarray, float]:
    """faiss' Lloyd k-means (``faiss.Clustering.train`` with one redo, random initialisation, no
    sub-sampling and its early stop on an unchanged objective), step for step and bit for bit, but
    with the index *built* on one thread and *searched* on ``threads`` (``None``: faiss' default).

    A graph index such as HNSW is built in an order that depends on the thread count, so faiss'
    own loop is reproducible only on one thread; a search of a built index is the same on any
    number, and it is what dominates. The centroid update is faiss' too: each centroid the float32
    sum of its points in their order (:func:`_centroid_sums`), times ``1 / count``; an empty cluster splits
    a larger one drawn by faiss' ``RandomGenerator(1234)``. Returns ``(centroids, objective)``,
    the objective the float32 sum of the last assignment's squared distances.
    """
    n, d = x.shape
    perm = np.empty(n, dtype=np.int32)
    faiss.rand_perm(faiss.swig_ptr(perm), n, int(seed) + 1)  # type: ignore[attr-defined]  # not in faiss' stubs
    centroids = np.ascontiguousarray(x[perm[:k]])

    def rebuild(c: np.ndarray) -> None:
        with faiss_threads(1):
            index.reset()
            index.add(c)

    rebuild(centroids)
    obj = prev = np.float32(0.0)
    for it in range(n_iter):
        with faiss_threads(threads):
            dis, assign = index.search(x, 1)
        obj = np.cumsum(dis[:, 0], dtype=np.float32)[-1]  # faiss sums in order, in float32
        hassign = np.bincount(assign[:, 0], minlength=k).astype(np.float32)
        centroids = _centroid_sums(x, assign[:, 0], k)
        filled = hassign > 0
        centroids[filled] *= (np.float32(1.0) / hassign[filled])[:, None]
        _split_empty(centroids, hassign, n)
        rebuild(centroids)
        if it > 0:
            change = np.inf if prev == 0 else abs(float(prev) - float(obj)) / abs(float(prev))
            if change <= 0.0:
                break
        prev = obj
    return centroids, float(obj)


@njit(cache=True)
def _centroid_sums(x: np.ndarray, assign: np.ndarray, k: int) -> np.ndarray:  # pragma: no cover (compiled)
    """``(k, d)`` float32: row ``c`` the sum of the rows of ``x`` assigned to ``c``, added in row
    order (faiss' ``compute_centroids``; no reassociation, so the sums are faiss', bit for bit)."""
    out = np.zeros((k, x.shape[1]), np.float32)
    for i in range(x.shape[0]):
        c = assign[i]
        for j in range(x.shape[1]):
            out[c, j] += x[i, j]
    return out


def _split_empty(centroids: np.ndarray, hassign: np.ndarray, n: int) -> None:
    """faiss' ``split_clusters``, in place: each empty cluster (in turn) takes a perturbed copy of
    a larger one, trying clusters ``0, 1, ...`` (cyclically, at most ``10 k`` tries) with chance
    ``(count_j - 1) / (n - k)`` each, else the largest. The draws are faiss' ``RandomGenerator(1234)``
    (``std::mt19937``: numpy's legacy ``RandomState(1234)`` gives the same 32-bit stream), taken
    in blocks; the tries of one empty cluster are tested at once."""
    k = len(hassign)
    empty = np.flatnonzero(hassign == 0)  # a split fills only the empty cluster it serves
    if empty.size == 0:
        return
    stream = np.random.RandomState(1234)  # noqa: NPY002 (faiss' generator, replayed)
    drawn = np.zeros(0, np.float32)
    up, down = np.ones(centroids.shape[1]), np.ones(centroids.shape[1])
    up[0::2], up[1::2] = 1 + _SPLIT_EPS, 1 - _SPLIT_EPS
    down[0::2], down[1::2] = 1 - _SPLIT_EPS, 1 + _SPLIT_EPS
    scale = float(np.float32(n - k))
    for ci in empty:
        p = ((hassign.astype(np.float64) - 1.0) / scale).astype(np.float32)
        cj, tried = -1, 0
        while tried < 10 * k and cj < 0:
            block = min(k, 10 * k - tried)  # tries tried .. tried + block - 1 look at clusters (try % k)
            if drawn.size < block:
                raw = stream.randint(0, 2**32, size=max(block, 1 << 16), dtype=np.uint64)
                drawn = np.concatenate([drawn, raw.astype(np.float32) / np.float32(4294967295.0)])
            hits = np.flatnonzero(drawn[:block] < p[(tried + np.arange(block)) % k])
            used = block if hits.size == 0 else int(hits[0]) + 1
            if hits.size:
                cj = (tried + int(hits[0])) % k
            drawn, tried = drawn[used:], tried + used
        if cj < 0:
            cj = int(np.argmax(hassign))
        centroids[ci] = (centroids[cj].astype(np.float64) * up).astype(np.float32)
        centroids[cj] = (centroids[cj].astype(np.float64) * down).astype(np.float32)
        hassign[ci] = hassign[cj] / np.float32(2)
        hassign[cj] -= hassign[ci]


def train_vocabulary(
    descriptors: np.ndarray,
    size: int,
    seed: int = 0,
    n_iter: int = 15,
    max_points: int | None = None,
    assign: str = "auto",
    threads: int | None = None,
    detector: str = "sift",
    rootsift: bool = False,
) -> Vocabulary:
    """Learn ``size`` visual words from float descriptors ``(n, D)`` by k-means (faiss).

    Parameters
    ----------
    descriptors:
        ``(n, D)`` float32 training descriptors (e.g. ``Features.descriptors(rootsift)``).
    size:
        Number of words; must not exceed the number of descriptors (``ValueError``).
    seed:
        Seeds the sub-sample and the k-means initialisation.
    n_iter:
        Lloyd iterations.
    max_points:
        Train on at most this many descriptors (a seeded uniform sub-sample); ``None`` or 0:
        all of them.
    assign:
        ``"flat"`` (exact), ``"hnsw"`` (approximate, fast for many words) or ``"auto"``
        (HNSW from :data:`HNSW_FROM` words on).
    threads:
        faiss threads (``None``: faiss' default): of the whole exact (flat) path, and of the HNSW
        path's assignment searches (its graphs are built on one thread, so the result does not
        depend on the count).
    detector, rootsift:
        Recorded in the vocabulary (how descriptors are converted before quantisation).
    """
    x = np.asarray(descriptors)
    if x.ndim != 2 or x.shape[1] < 1:
        raise ValueError(f"descriptors must be a (n, D) array, got shape {x.shape}")
    size = _config.check_int("size", size, 1)
    n_iter = _config.check_int("n_iter", n_iter, 1)
    _config.check_choice("assign", assign, ("auto", "flat", "hnsw"))
    _config.check_int("seed", seed, 0)
    n, d = x.shape
    if size > n:
        raise ValueError(
            f"size={size} visual words is larger than the number of descriptors ({n}); "
            f"use a vocabulary of at most {n} words or more images"
        )
    if max_points and max_points < size:
        raise ValueError(f"max_points={max_points} must be at least size={size} (or 0/None for all descriptors)")
    rng = np.random.default_rng(seed)
    if max_points and n > max_points:
        rows = np.sort(rng.choice(n, size=int(max_points), replace=False))
        x = x[rows]
    x = np.ascontiguousarray(x, dtype=np.float32)
    if not np.all(np.isfinite(x)):
        raise ValueError("descriptors contain NaN or inf")
    use_hnsw = assign == "hnsw" or (assign == "auto" and size >= HNSW_FROM)
    if len(x) == size:  # nothing to cluster: every descriptor is a word
        centroids = x.copy()
        objective = 0.0
        t0 = time.perf_counter()
    else:
        cp = faiss.ClusteringParameters()
        cp.niter = n_iter
        cp.seed = int(rng.integers(0, 2**31 - 1))
        cp.max_points_per_centroid = 1 << 30  # we sub-sample ourselves
        cp.min_points_per_centroid = 1
        cp.verbose = False
        t0 = time.perf_counter()
        if use_hnsw:
            hnsw = faiss.IndexHNSWFlat(d, HNSW_M)
            hnsw.hnsw.efSearch = HNSW_EF_SEARCH
            hnsw.hnsw.efConstruction = HNSW_EF_CONSTRUCTION
            centroids, obj = lloyd(x, size, cp.seed, n_iter, hnsw, threads)
            objective = obj / len(x)
        else:
            clus = faiss.Clustering(d, size, cp)
            with faiss_threads(threads):
                clus.train(x, faiss.IndexFlatL2(d))
            centroids = faiss.vector_to_array(clus.centroids).reshape(size, d)
            stats = clus.iteration_stats
            # a SWIG vector (faiss' stubs call it a list)
            objective = float(stats.at(stats.size() - 1).obj) / len(x) if stats.size() else float("nan")  # type: ignore[attr-defined]
    seconds = time.perf_counter() - t0
    log.info("k-means: %d words from %d of %d descriptors (%s, %d iterations) in %.1f s",
             size, len(x), n, "hnsw" if use_hnsw else "flat", n_iter, seconds)
    meta = dict(n_train=int(len(x)), n_descriptors=int(n), n_iter=int(n_iter), seed=int(seed),
                assign="hnsw" if use_hnsw else "flat", objective=objective, seconds=round(seconds, 3))
    return Vocabulary(centroids, detector, rootsift, meta)
