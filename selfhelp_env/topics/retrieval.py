"""Language-model retrieval with a topic model (Sec. III-C, Eq. 1, 6, 7) smoothed as in Wei & Croft.

Each repository document d_j gets a word distribution (DESIGN.md, "Retrieval smoothing")

    p(w | d) = lam * [N_d / (N_d + mu) * p_ml(w | d) + mu / (N_d + mu) * p(w | C)]
             + (1 - lam) * sum_t phi_t(w) theta_d(t)                         (Eq. 1)

with p(w | C) the collection unigram. The (D, W) matrix of log p(w | d) is built once; the
log-likelihood of queries against every document (Eq. 6) is then one sparse-dense product
``queries (Q, W) @ log p(w | d)^T (W, D)``, chunked over queries.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.sparse as sp

from .._config import check_float, check_int
from ._counts import as_counts
from .novelty import _index, redundancy_from_log_perplexity, retrieval_distribution_from_log_perplexity

if TYPE_CHECKING:
    from .lda import LDA

log = logging.getLogger(__name__)

__all__ = ["RetrievalModel"]

_FLOOR = 1e-300  # only reached with lam = 1 and words absent from the whole collection


class RetrievalModel:
    """P(d_q | d_j) of query documents against every repository document.

    Args:
        phi: (T, W) topics (``LDA.topic_word_``).
        theta_docs: (D, T) topic proportions of the repository documents.
        doc_counts: (D, W) word counts of the same documents (CSR or dense).
        lam: weight of the Dirichlet-smoothed ML model (0 = pure topic model, Eq. 1).
        mu: Dirichlet smoothing mass towards the collection unigram.
        chunk: queries per sparse-dense product (bounds the temporary memory).
    """

    def __init__(self, phi: np.ndarray, theta_docs: np.ndarray, doc_counts: Any, lam: float = 0.7, mu: float = 400.0, chunk: int = 2048) -> None:
        phi = np.asarray(phi, dtype=np.float64)
        theta = np.asarray(theta_docs, dtype=np.float64)
        if phi.ndim != 2 or theta.ndim != 2 or theta.shape[1] != phi.shape[0]:
            raise ValueError(f"phi {phi.shape} and theta_docs {theta.shape} must be (T, W) and (D, T) with the same T")
        if not (np.all(np.isfinite(phi)) and np.all(np.isfinite(theta)) and phi.min() >= 0 and theta.min() >= 0):
            raise ValueError("phi and theta_docs must be finite and non-negative")
        T, W = phi.shape
        m = as_counts(doc_counts, "doc_counts", n_words=W)
        if m.shape[0] != theta.shape[0]:
            raise ValueError(f"doc_counts has {m.shape[0]} rows but theta_docs has {theta.shape[0]} documents")
        self.lam = check_float("lam", lam, 0.0, 1.0)
        self.mu = check_float("mu", mu, 0.0)
        self.chunk = check_int("chunk", chunk, 1)
        self.n_docs, self.n_words = m.shape
        n_d = np.asarray(m.sum(axis=1), dtype=np.float64).ravel()
        total = n_d.sum()
        p_c = np.asarray(m.sum(axis=0), dtype=np.float64).ravel() / max(total, 1.0)
        self.collection_ = p_c
        self.doc_lengths_ = n_d
        # (W, D) so that queries @ this is a row-wise sparse-dense product; built in place
        lt = phi.T @ theta.T  # sum_t phi_t(w) theta_d(t)
        lt *= 1.0 - self.lam
        if self.lam > 0:
            denom = n_d + self.mu
            w_col = np.where(denom > 0, self.mu / np.where(denom > 0, denom, 1.0), 1.0)  # empty doc and mu=0: collection
            lw = self.lam * w_col
            for a in range(0, W, 1024):  # in row blocks: no (W, D) temporary
                lt[a:a + 1024] += np.outer(p_c[a:a + 1024], lw)
            coo = m.tocoo()
            lt[coo.col, coo.row] += self.lam * coo.data / denom[coo.row]
        np.maximum(lt, _FLOOR, out=lt)
        np.log(lt, out=lt)
        self.log_pwd_T_ = lt
        log.debug("RetrievalModel: %d documents x %d words, lam=%g mu=%g", self.n_docs, self.n_words, self.lam, self.mu)

    @classmethod
    def from_lda(cls, lda: LDA, doc_counts: Any, lam: float = 0.7, mu: float = 400.0,
                 theta_docs: np.ndarray | None = None) -> RetrievalModel:
        """From a fitted :class:`~selfhelp_env.topics.LDA` (theta defaults to its ``doc_topic_``)."""
        theta = lda.doc_topic_ if theta_docs is None else theta_docs
        return cls(lda.topic_word_, theta, doc_counts, lam=lam, mu=mu)

    @property
    def log_pwd_(self) -> np.ndarray:
        """(D, W) log p(w | d) (a transposed view)."""
        result: np.ndarray = self.log_pwd_T_.T
        return result

    def _queries(self, query_counts: Any) -> sp.csr_matrix:
        q = query_counts
        if not sp.issparse(q) and np.asarray(q).ndim == 1:
            q = np.asarray(q)[None, :]
        return as_counts(q, "query_counts", n_words=self.n_words)

    def log_likelihood(self, query_counts: Any, doc_index: Sequence[int] | None = None) -> np.ndarray:
        """(Q, D) log P(d_q | d_j) (Eq. 6) of every query against every document (or the columns
        ``doc_index``). An empty query has log-likelihood 0 (the empty product)."""
        q = self._queries(query_counts).astype(np.float64)
        mat = self.log_pwd_T_ if doc_index is None else self.log_pwd_T_[:, _index(doc_index, self.n_docs)]
        out = np.empty((q.shape[0], mat.shape[1]), np.float64)
        for lo in range(0, q.shape[0], self.chunk):
            out[lo:lo + self.chunk] = q[lo:lo + self.chunk] @ mat
        return out

    def log_perplexity(self, query_counts: Any, doc_index: Sequence[int] | None = None) -> np.ndarray:
        """(Q, D) log Perplexity(d_q | d_j) = -log P(d_q | d_j) / N_q (Eq. 7 in log space).

        An empty query (N_q = 0) predicts nothing better than chance: its log perplexity is
        log W against every document (the chance value), and a warning is logged."""
        q = self._queries(query_counts)
        n_q = np.asarray(q.sum(axis=1), dtype=np.float64).ravel()
        ll = self.log_likelihood(q, doc_index)
        empty = n_q == 0
        ll /= -np.where(empty, 1.0, n_q)[:, None]
        if empty.any():
            log.warning("log_perplexity: %d empty queries get the chance value log W", int(empty.sum()))
            ll[empty] = np.log(self.n_words)
        return ll

    def redundancy(self, query_counts: Any, doc_index: Sequence[int] | None = None) -> np.ndarray:
        """(Q,) R(d_q | D) = max over the documents ``doc_index`` (default all) of -Perplexity (Eq. 8, 9)."""
        return redundancy_from_log_perplexity(self.log_perplexity(query_counts, doc_index))

    def retrieval_distribution(self, query_row: Any, temperature: float = 1.0) -> np.ndarray:
        """(D,) multinomial over the documents for one query (Algorithm 1):
        p_j ∝ P(d_q | d_j)^(temperature / N_q); temperature = 1 gives 1 / perplexity weights."""
        q = self._queries(query_row)
        if q.shape[0] != 1:
            raise ValueError(f"query_row has {q.shape[0]} rows; give one document")
        return retrieval_distribution_from_log_perplexity(self.log_perplexity(q)[0], temperature)
