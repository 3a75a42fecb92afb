"""Validation and conversion of binary word-occurrence matrices (dense or scipy.sparse)."""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp


def as_binary_csr(x: Any, name: str, n_words: int | None = None) -> sp.csr_matrix:
    """``x`` (N, V) dense array-like or scipy sparse matrix -> CSR of int8 ones with sorted indices.

    A word is present where the entry is > 0 (openFABMAP's rule); negative or non-finite entries
    are errors. ``n_words`` checks the number of columns.
    """
    if sp.issparse(x):
        # scipy-stubs: csr_matrix takes any sparse matrix or array, but issparse narrows x to the abstract SparseABC
        m: sp.csr_matrix = sp.csr_matrix(x, copy=True)  # type: ignore[call-overload]
        if m.ndim != 2:
            raise ValueError(f"{name} must be a 2-D (images, words) matrix; got shape {m.shape}")
        data = m.data
        if data.size and (not np.all(np.isfinite(data)) or np.any(data < 0)):
            raise ValueError(f"{name} must hold non-negative finite word counts or 0/1 occurrences")
        m.data = (data > 0).astype(np.int8)
        m.eliminate_zeros()
    else:
        a = np.asarray(x)
        if a.ndim == 1 and a.size == 0:
            a = a.reshape(0, n_words or 0)
        if a.ndim != 2:
            raise ValueError(f"{name} must be a 2-D (images, words) matrix; got shape {a.shape}")
        if a.dtype == bool:
            a = a.view(np.uint8)
        elif not np.issubdtype(a.dtype, np.number):
            raise ValueError(f"{name} must be numeric (0/1 occurrences or counts); got dtype {a.dtype}")
        if a.size and np.issubdtype(a.dtype, np.floating) and not np.all(np.isfinite(a)):
            raise ValueError(f"{name} must hold finite values")
        if a.size and not np.issubdtype(a.dtype, np.unsignedinteger) and a.min() < 0:
            raise ValueError(f"{name} must hold non-negative word counts or 0/1 occurrences; min is {a.min()}")
        m = sp.csr_matrix((a > 0).astype(np.int8))
    if n_words is not None and m.shape[1] != n_words:
        raise ValueError(f"{name} has {m.shape[1]} words (columns); the model has {n_words}")
    m.sort_indices()
    m.indptr = m.indptr.astype(np.int64, copy=False)
    m.indices = m.indices.astype(np.int64, copy=False)
    return m


def csc_of(m: sp.csr_matrix) -> sp.csc_matrix:
    """CSC copy with sorted int64 indices (posting lists: word -> rows containing it)."""
    c = m.tocsc()
    c.sort_indices()
    c.indptr = c.indptr.astype(np.int64, copy=False)
    c.indices = c.indices.astype(np.int64, copy=False)
    return c
