"""Configuration of the topic stage (LDA, fold-in, retrieval smoothing)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from .._config import KEY_OMITS_DEFAULT, check_float, check_int, from_preset, set_checked

#: One row per preset (NOTES.md). alpha None means the paper's 50 / T. ``city`` has the paper's
#: topics and sweeps, sampled on two document partitions (AD-LDA, :class:`~selfhelp_env.topics.LDA`).
PRESETS: dict[str, dict[str, Any]] = {
    "paper": {"n_topics": 50, "n_iter": 600, "fold_in_iter": 100},
    "small": {"n_topics": 50, "n_iter": 300, "fold_in_iter": 50},
    "tiny": {"n_topics": 8, "n_iter": 50, "fold_in_iter": 20},
    "city": {"n_topics": 50, "n_iter": 600, "fold_in_iter": 100, "partitions": 2},
}


@dataclass(frozen=True)
class TopicConfig:
    """Settings of the topic model and of language-model retrieval.

    The defaults equal the ``small`` preset (``TopicConfig() == TopicConfig.from_preset("small")``);
    the retrieval exponent tau lives in :class:`~selfhelp_env.evolution.EvolutionConfig`
    (``temperature``), where Algorithm 1 reads it.

    Attributes:
        n_topics: T, the number of topics (paper: 50).
        n_iter: collapsed Gibbs sweeps over the corpus (paper: 600).
        alpha: symmetric Dirichlet prior on topic proportions; ``None`` means 50 / T (paper).
        beta: symmetric Dirichlet prior on topics (paper: 0.1).
        fold_in_iter: Gibbs sweeps of the fold-in inference for new documents (Eq. 5).
        lam: weight of the Dirichlet-smoothed maximum-likelihood document model in retrieval;
            1 - lam goes to the topic model (Eq. 1). ``lam = 0`` is the pure topic model.
            Wei & Croft used 0.7.
        mu: Dirichlet smoothing mass towards the collection unigram (Wei & Croft used 1000 for
            text; images here have a few hundred words, so the default is about one image).
        seed: seed of the Gibbs chain.
        partitions: document partitions of the Gibbs sampler: 1 is the exact one-core collapsed
            sampler; P > 1 samples P contiguous blocks of documents against the counts of the
            previous sweep and merges the counts after each sweep (AD-LDA, Newman et al. 2009), so
            P threads can run it. The chain depends on P, never on the number of threads.
    """

    n_topics: int = 50
    n_iter: int = 300
    alpha: float | None = None
    beta: float = 0.1
    fold_in_iter: int = 50
    lam: float = 0.7
    mu: float = 400.0
    seed: int = 0
    partitions: int = field(default=1, metadata={KEY_OMITS_DEFAULT: True})

    def __post_init__(self) -> None:
        set_checked(
            self,
            n_topics=check_int("n_topics", self.n_topics, 1),
            n_iter=check_int("n_iter", self.n_iter, 1),
            alpha=None if self.alpha is None else check_float("alpha", self.alpha, 0.0, lo_open=True),
            beta=check_float("beta", self.beta, 0.0, lo_open=True),
            fold_in_iter=check_int("fold_in_iter", self.fold_in_iter, 1),
            lam=check_float("lam", self.lam, 0.0, 1.0),
            mu=check_float("mu", self.mu, 0.0),
            seed=check_int("seed", self.seed, 0),
            partitions=check_int("partitions", self.partitions, 1, 1024),
        )

    @property
    def alpha_value(self) -> float:
        """alpha, with ``None`` resolved to 50 / T."""
        return 50.0 / self.n_topics if self.alpha is None else float(self.alpha)

    @classmethod
    def from_preset(cls, preset: str, **overrides: Any) -> TopicConfig:
        """The preset's settings (NOTES.md) with ``overrides`` applied."""
        return from_preset(cls, PRESETS, preset, overrides)
