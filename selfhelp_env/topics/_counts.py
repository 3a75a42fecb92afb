"""Validation and conversion of document-word count matrices."""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp


def as_counts(counts: Any, name: str = "counts", n_words: int | None = None) -> sp.csr_matrix:
    """A canonical (D, W) CSR int64 matrix of non-negative integer counts, or a ``ValueError``."""
    if sp.issparse(counts):
        # scipy-stubs: csr_matrix takes any sparse matrix or array, but issparse narrows to the abstract SparseABC
        m: sp.csr_matrix = sp.csr_matrix(counts)  # type: ignore[call-overload]
    else:
        arr = np.asarray(counts)
        if arr.ndim == 1:
            raise ValueError(f"{name} has shape {arr.shape}; expected a 2-D (documents, words) matrix (use one row per document)")
        m = sp.csr_matrix(arr)
    if m.ndim != 2:
        raise ValueError(f"{name} must be a 2-D (documents, words) matrix, got ndim={m.ndim}")
    data = m.data
    if data.size:
        if not np.issubdtype(data.dtype, np.number) or np.issubdtype(data.dtype, np.complexfloating):
            raise ValueError(f"{name} has dtype {data.dtype}; expected non-negative integer counts")
        if not np.all(np.isfinite(data)):
            raise ValueError(f"{name} contains NaN or inf; expected non-negative integer counts")
        if np.any(data < 0):
            raise ValueError(f"{name} contains negative values (min {data.min()}); expected non-negative integer counts")
        if not np.issubdtype(data.dtype, np.integer) and np.any(data != np.round(data)):
            raise ValueError(f"{name} contains non-integer values; expected non-negative integer counts")
    if n_words is not None and m.shape[1] != n_words:
        raise ValueError(f"{name} has {m.shape[1]} columns; the model's vocabulary has W={n_words} words")
    m = sp.csr_matrix((data.astype(np.int64), m.indices.astype(np.int64), m.indptr.astype(np.int64)), shape=m.shape)
    m.eliminate_zeros()
    m.sum_duplicates()
    m.sort_indices()
    return m


def tokens_of(m: sp.csr_matrix, word_map: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(doc_ptr (D + 1,), words (N,)) token arrays of a canonical CSR count matrix, doc-sorted;
    ``word_map`` relabels word ids."""
    row_tokens = np.asarray(m.sum(axis=1), dtype=np.int64).ravel()
    doc_ptr = np.zeros(m.shape[0] + 1, np.int64)
    np.cumsum(row_tokens, out=doc_ptr[1:])
    cols = m.indices if word_map is None else word_map[m.indices]
    words = np.repeat(cols, m.data).astype(np.int32)
    return doc_ptr, words
