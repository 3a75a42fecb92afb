"""Topic stage (Sec. III, IV): LDA by collapsed Gibbs sampling, fold-in, model selection,
language-model retrieval with Dirichlet smoothing, perplexity, redundancy and novelty.

Works on any (documents x words) count matrix::

    from selfhelp_env.topics import LDA, select_n_topics, RetrievalModel, most_novel, draw_retrievals
    lda = LDA(50, n_iter=600, seed=0).fit(counts)
    retr = RetrievalModel.from_lda(lda, counts, lam=0.7, mu=400)
    r = retr.redundancy(route_counts, doc_index=sampling_set)
    novel = most_novel(r, k=25)
    p = retr.retrieval_distribution(route_counts[novel[0]], temperature=10.0)   # p_j ∝ P(d_q|d_j)^(tau/N_q)
    draws = draw_retrievals(retr.log_perplexity(route_counts[novel]), 10.0, 50, rng)  # (k, 50) indices
"""

from .config import PRESETS, TopicConfig
from .lda import LDA, GibbsChain, completion_log_perplexity, fit_cached, select_n_topics, split_tokens
from .novelty import (
    draw_retrievals,
    expected_unique_draws,
    most_novel,
    redundancy_from_log_perplexity,
    retrieval_distribution_from_log_perplexity,
    retrieval_log_weights,
)
from .retrieval import RetrievalModel
from .synthetic import PlantedCorpus, planted_corpus

__all__ = [
    "PRESETS",
    "TopicConfig",
    "LDA",
    "GibbsChain",
    "fit_cached",
    "select_n_topics",
    "split_tokens",
    "completion_log_perplexity",
    "RetrievalModel",
    "most_novel",
    "draw_retrievals",
    "expected_unique_draws",
    "retrieval_log_weights",
    "redundancy_from_log_perplexity",
    "retrieval_distribution_from_log_perplexity",
    "PlantedCorpus",
    "planted_corpus",
]
