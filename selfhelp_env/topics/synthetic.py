"""Planted LDA corpora for tests and benchmarks.

:func:`planted_corpus` draws a document-word count matrix from the LDA generative model (Fig. 1):
topics ``phi_k ~ Dirichlet(topic_beta)``, proportions ``theta_d ~ Dirichlet(doc_alpha)``, document
lengths Poisson around ``mean_length``. The planted ``phi`` and ``theta`` are returned so a
sampler's recovery can be measured.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .._config import check_float, check_int


@dataclass(frozen=True)
class PlantedCorpus:
    """A synthetic corpus with its generating topics and proportions."""

    counts: sp.csr_matrix  # (D, W) int32
    phi: np.ndarray  # (T, W) float64 planted topics
    theta: np.ndarray  # (D, T) float64 planted proportions

    @property
    def n_tokens(self) -> int:
        return int(self.counts.sum())


def planted_corpus(
    n_docs: int,
    n_words: int,
    n_topics: int,
    mean_length: float,
    seed: int,
    *,
    topic_beta: float = 0.05,
    doc_alpha: float = 0.2,
) -> PlantedCorpus:
    """Draw a corpus from the LDA generative model (vectorised; no loop over tokens)."""
    n_docs = check_int("n_docs", n_docs, 1)
    n_words = check_int("n_words", n_words, 1)
    n_topics = check_int("n_topics", n_topics, 1)
    mean_length = check_float("mean_length", mean_length, 1.0)
    topic_beta = check_float("topic_beta", topic_beta, 0.0, lo_open=True)
    doc_alpha = check_float("doc_alpha", doc_alpha, 0.0, lo_open=True)
    rng = np.random.default_rng(seed)
    phi = rng.dirichlet(np.full(n_words, topic_beta), size=n_topics)
    theta = rng.dirichlet(np.full(n_topics, doc_alpha), size=n_docs)
    lengths = np.maximum(rng.poisson(mean_length, size=n_docs), 1)
    # topic counts per document, then one word per token drawn topic by topic
    doc_topic = np.stack([rng.multinomial(n, p) for n, p in zip(lengths, theta, strict=True)])  # (D, T)
    docs_of = np.repeat(np.tile(np.arange(n_docs), n_topics), doc_topic.T.ravel())  # topic-major
    topic_sizes = doc_topic.sum(axis=0)
    words = np.concatenate([rng.choice(n_words, size=int(n), p=phi[k]) for k, n in enumerate(topic_sizes)])
    counts = sp.coo_matrix(
        (np.ones(words.size, dtype=np.int64), (docs_of, words)), shape=(n_docs, n_words)
    ).tocsr()
    counts.sum_duplicates()
    return PlantedCorpus(counts=counts.astype(np.int32), phi=phi, theta=theta)
