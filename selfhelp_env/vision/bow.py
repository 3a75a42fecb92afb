"""The bag-of-words container: sparse word counts per image, plus (optionally) every word
occurrence with its keypoint so that image patches of a word can be drawn (paper Fig. 5)."""

from __future__ import annotations

import logging
import os
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

from selfhelp_env import _config

log = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class BagOfWords:
    """Visual-word counts of ``N`` images over a vocabulary of ``vocab_size`` words.

    Attributes
    ----------
    counts:
        ``scipy.sparse.csr_matrix`` ``(N, vocab_size)`` int32, canonical (sorted indices, no
        explicit zeros). An image without keypoints is an all-zero row.
    vocab_size:
        Number of words V.
    words:
        Optional ``(n,)`` int32 word id of every keypoint (all images concatenated).
    keypoints:
        Optional ``(n, 3)`` float32 ``x, y, size`` of every keypoint, row-aligned with ``words``.
    offsets:
        Optional ``(N + 1,)`` int64: image ``i`` owns occurrences ``offsets[i]:offsets[i+1]``.
    """

    counts: sp.csr_matrix
    vocab_size: int
    words: np.ndarray | None = None
    keypoints: np.ndarray | None = None
    offsets: np.ndarray | None = None

    def __post_init__(self) -> None:
        _config.check_int("vocab_size", self.vocab_size, 1)
        c = sp.csr_matrix(self.counts, dtype=np.int32)
        if c.shape[1] != self.vocab_size:
            raise ValueError(f"counts has {c.shape[1]} columns but vocab_size={self.vocab_size}")
        c.eliminate_zeros()
        c.sort_indices()
        if c.nnz and c.data.min() < 0:
            raise ValueError("counts must be non-negative")
        c = sp.csr_matrix((c.data.astype(np.int32), c.indices.astype(np.int32), c.indptr.astype(np.int32)), shape=c.shape)
        object.__setattr__(self, "counts", c)
        occ = (self.words, self.keypoints, self.offsets)
        if any(o is not None for o in occ):
            if any(o is None for o in occ):
                raise ValueError("words, keypoints and offsets must be given together")
            words = np.asarray(self.words, np.int32)
            kps = np.asarray(self.keypoints, np.float32)
            off = np.asarray(self.offsets, np.int64)
            if kps.shape != (len(words), 3) or off.shape != (c.shape[0] + 1,) or off[0] != 0 or off[-1] != len(words):
                raise ValueError("words (n,), keypoints (n, 3) and offsets (N + 1,) do not match each other or counts")
            object.__setattr__(self, "words", words)
            object.__setattr__(self, "keypoints", kps)
            object.__setattr__(self, "offsets", off)

    # construction ---------------------------------------------------------------------------
    @classmethod
    def from_words(cls, words: np.ndarray, offsets: np.ndarray, vocab_size: int,
                   keypoints: np.ndarray | None = None) -> BagOfWords:
        """Counts from concatenated per-keypoint word ids and image ``offsets`` (``(N+1,)``)."""
        words = np.asarray(words, np.int64)
        offsets = np.asarray(offsets, np.int64)
        n_images = len(offsets) - 1
        if len(words) and (words.min() < 0 or words.max() >= vocab_size):
            raise ValueError(f"word ids must lie in [0, {vocab_size})")
        rows = np.repeat(np.arange(n_images, dtype=np.int64), np.diff(offsets))
        counts = sp.coo_matrix((np.ones(len(words), np.int32), (rows, words)), shape=(n_images, vocab_size)).tocsr()
        if keypoints is None:
            return cls(counts, vocab_size)
        return cls(counts, vocab_size, words.astype(np.int32), keypoints, offsets)

    # views ----------------------------------------------------------------------------------
    @property
    def n_images(self) -> int:
        return int(self.counts.shape[0])

    def __len__(self) -> int:
        return self.n_images

    @property
    def shape(self) -> tuple[int, int]:
        return (self.n_images, self.vocab_size)

    @property
    def has_occurrences(self) -> bool:
        return self.words is not None

    def words_per_image(self) -> np.ndarray:
        """``(N,)`` int64 total word count (keypoints) of each image."""
        return np.asarray(self.counts.sum(axis=1)).ravel().astype(np.int64)

    def binary(self) -> np.ndarray:
        """``(N, V)`` uint8 dense word occurrence (1 where a word appears), for FAB-MAP."""
        out = np.zeros(self.shape, np.uint8)
        c = self.counts
        rows = np.repeat(np.arange(self.n_images), np.diff(c.indptr))
        out[rows, c.indices] = 1
        return out

    def subset(self, rows: np.ndarray) -> BagOfWords:
        """The bags of images ``rows`` (in that order); occurrences are kept."""
        rows = np.asarray(rows, np.int64)
        counts = self.counts[rows]
        if not self.has_occurrences:
            return BagOfWords(counts, self.vocab_size)
        assert self.offsets is not None and self.words is not None and self.keypoints is not None
        starts, ends = self.offsets[rows], self.offsets[rows + 1]
        lengths = ends - starts
        off = np.zeros(len(rows) + 1, np.int64)
        np.cumsum(lengths, out=off[1:])
        idx = np.repeat(starts - off[:-1], lengths) + np.arange(off[-1])
        return BagOfWords(counts, self.vocab_size, self.words[idx], self.keypoints[idx], off)

    def tfidf(self, idf: np.ndarray | None = None, tf: str = "raw") -> sp.csr_matrix:
        """L2-normalised tf-idf rows (float64 CSR), see :func:`tfidf`; ``idf`` defaults to this
        set's ``log(N / df)``. Empty images give all-zero rows."""
        return tfidf(self.counts, idf, tf)

    def idf(self) -> np.ndarray:
        """``(V,)`` float64 inverse document frequency ``log(N / df)`` (0 for unseen words)."""
        return inverse_document_frequency(self.counts)

    def patches(self, word: int, max_patches: int | None = None, seed: int | None = None) -> np.ndarray:
        """Occurrences of ``word`` as ``(m, 4)`` float64 rows ``image, x, y, size``.

        For drawing image patches of a topic's top words (paper Fig. 5). ``max_patches`` keeps
        the largest keypoints (or a seeded random choice when ``seed`` is given).
        """
        if not self.has_occurrences:
            raise ValueError("these bags hold no keypoint occurrences; build them with keep_occurrences=True")
        assert self.offsets is not None and self.words is not None and self.keypoints is not None
        _config.check_int("word", word, 0, self.vocab_size - 1)
        hits = np.flatnonzero(self.words == word)
        if max_patches is not None and len(hits) > max_patches:
            if seed is None:
                order = np.argsort(-self.keypoints[hits, 2], kind="stable")
                hits = np.sort(hits[order[:max_patches]])
            else:
                hits = np.sort(np.random.default_rng(seed).choice(hits, max_patches, replace=False))
        image = np.searchsorted(self.offsets, hits, side="right") - 1
        return np.column_stack([image.astype(np.float64), self.keypoints[hits].astype(np.float64)])

    # persistence ----------------------------------------------------------------------------
    def to_arrays(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """``(arrays, meta)`` (the package's one persistence protocol; everything is in the
        arrays, ``meta`` is empty); :meth:`from_arrays` inverts it."""
        c = self.counts
        arrays: dict[str, Any] = {"data": c.data, "indices": c.indices, "indptr": c.indptr,
                  "shape": np.array(c.shape, np.int64), "vocab_size": np.array(self.vocab_size, np.int64)}
        if self.has_occurrences:
            arrays.update(words=self.words, keypoints=self.keypoints, offsets=self.offsets)
        return arrays, {}

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray], meta: dict[str, Any] | None = None) -> BagOfWords:
        shape = (int(arrays["shape"][0]), int(arrays["shape"][1]))
        counts = sp.csr_matrix((arrays["data"], arrays["indices"], arrays["indptr"]), shape=shape)
        if "words" in arrays:
            return cls(counts, int(arrays["vocab_size"]), arrays["words"], arrays["keypoints"], arrays["offsets"])
        return cls(counts, int(arrays["vocab_size"]))

    def save(self, path: str | os.PathLike) -> None:
        """Write to an ``.npz`` file; :meth:`load` gives back identical arrays."""
        entries: dict[str, Any] = self.to_arrays()[0]
        np.savez(path, **entries)

    @classmethod
    def load(cls, path: str | os.PathLike) -> BagOfWords:
        with np.load(path, allow_pickle=False) as z:
            return cls.from_arrays({k: z[k] for k in z.files})

    def __eq__(self, other: Any) -> bool:
        if not isinstance(other, BagOfWords):
            return NotImplemented
        a, b = self.to_arrays()[0], other.to_arrays()[0]
        return a.keys() == b.keys() and all(a[k].dtype == b[k].dtype and np.array_equal(a[k], b[k]) for k in a)

    __hash__ = None  # type: ignore[assignment]


def inverse_document_frequency(counts: Any) -> np.ndarray:
    """``(V,)`` float64 ``log(N / df)`` of a count matrix; 0 for words in no image."""
    c = sp.csr_matrix(counts)
    n = c.shape[0]
    df = np.bincount(c.indices[c.data > 0], minlength=c.shape[1]).astype(np.float64)
    idf = np.zeros(c.shape[1], np.float64)
    seen = df > 0
    idf[seen] = np.log(n / df[seen])
    return idf


TF_WEIGHTS = ("raw", "log", "sqrt", "binary")


def tfidf(counts: Any, idf: np.ndarray | None = None, tf: str = "raw") -> sp.csr_matrix:
    """L2-normalised tf-idf rows of ``counts`` (float64 CSR); all-zero rows stay zero.

    ``tf`` weights a word's count n in an image: ``"raw"`` n, ``"log"`` 1 + log n,
    ``"sqrt"`` sqrt(n), ``"binary"`` 1 (damping the burstiness of repeated texture, e.g.
    paving or windows). ``idf`` defaults to :func:`inverse_document_frequency` of ``counts``.
    """
    _config.check_choice("tf", tf, TF_WEIGHTS)
    c = sp.csr_matrix(counts, dtype=np.float64)
    c.eliminate_zeros()
    if idf is None:
        idf = inverse_document_frequency(c)
    idf = np.asarray(idf, np.float64)
    if idf.shape != (c.shape[1],):
        raise ValueError(f"idf must have shape ({c.shape[1]},), got {idf.shape}")
    weights: dict[str, Callable[[np.ndarray], np.ndarray]] = {
        "raw": lambda n: n, "log": lambda n: 1.0 + np.log(n), "sqrt": np.sqrt, "binary": np.ones_like}
    weight = weights[tf]
    rows = np.repeat(np.arange(c.shape[0]), np.diff(c.indptr))
    data = weight(c.data) * idf[c.indices]
    norms = np.sqrt(np.bincount(rows, weights=data * data, minlength=c.shape[0]))
    data = data / np.where(norms > 0, norms, 1.0)[rows]
    out = sp.csr_matrix((data, c.indices.copy(), c.indptr.copy()), shape=c.shape)
    out.eliminate_zeros()
    return out
