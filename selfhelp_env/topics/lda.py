"""Latent Dirichlet Allocation by collapsed Gibbs sampling (Sec. III, Eq. 2-5; Griffiths & Steyvers).

:class:`LDA` follows the scikit-learn estimator shape: parameters stored as given, learned state
ending in ``_``. The sampler is the exact SparseLDA decomposition of Eq. 2 (see ``_kernels.py``)
running in numba; its random numbers come from a splitmix64 state kept in the kernel and seeded
from ``numpy.random.default_rng(seed)`` (never numba's global ``np.random`` state), so the same
seed gives a bit-identical chain.

With ``partitions=P > 1`` a sweep is approximate distributed LDA (AD-LDA; Newman, Asuncion, Smyth
& Welling, JMLR 2009): the documents are cut into P contiguous blocks of about equal token counts;
each block is swept by the same kernel on its own copy of the word-topic counts of the previous
sweep, with its own random stream, and the copies are then merged (each count becomes the sum of
the blocks' counts less P - 1 times the previous one: the counts of every block's assignments).
The blocks are independent within a sweep, so ``threads`` threads run them (the kernel releases
the GIL); the chain depends on P and the seed, never on the number of threads. ``P = 1`` is the
exact collapsed sampler.
"""

from __future__ import annotations

import hashlib
import logging
import math
import os
from collections.abc import Iterable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
import numpy.typing as npt
import scipy.sparse as sp
from tqdm.auto import tqdm

from .._config import check_float, check_int, config_key
from ..cache import as_cache
from . import _kernels
from ._counts import as_counts, tokens_of
from .config import TopicConfig

log = logging.getLogger(__name__)

__all__ = ["LDA", "GibbsChain", "completion_log_perplexity", "select_n_topics", "split_tokens"]


def _topic_bits(n_topics: int) -> int:
    return max(1, int(math.ceil(math.log2(max(n_topics, 2)))))


def _aligned_zeros(n: int, dtype: npt.DTypeLike) -> np.ndarray:
    """Zeroed 1-D array whose first element sits on a 64-byte boundary."""
    itemsize = np.dtype(dtype).itemsize
    raw = np.zeros(n + 64 // itemsize, dtype)
    shift = (-raw.ctypes.data % 64) // itemsize
    return raw[shift:shift + n]


class GibbsChain:
    """The state of one collapsed Gibbs chain on a corpus (used by :class:`LDA` and the benchmark).

    Words are relabelled internally by decreasing frequency (frequent words' lists sit together in
    memory); every public output uses the caller's word ids. ``partitions`` > 1 sweeps blocks of
    documents as AD-LDA (the module docstring), ``threads`` at a time (default: one per partition,
    at most the CPUs).
    """

    def __init__(self, counts: Any, n_topics: int, alpha: float, beta: float, rng: np.random.Generator,
                 partitions: int = 1, threads: int | None = None) -> None:
        m = as_counts(counts)
        self.n_docs, self.n_words = m.shape
        self.n_topics = int(n_topics)
        self.alpha = float(alpha)
        self.beta = float(beta)
        freq = np.asarray(m.sum(axis=0), dtype=np.int64).ravel()
        self.order = np.argsort(-freq, kind="stable")  # internal id -> caller's word id
        rank = np.empty(self.n_words, np.int64)
        rank[self.order] = np.arange(self.n_words)
        self.doc_ptr, self.words = tokens_of(m, rank)
        self.n_tokens = int(self.words.size)
        if self.n_tokens == 0:
            raise ValueError("counts has no tokens (every document is empty); LDA needs at least one word occurrence")
        cw = freq[self.order]
        self.tb = _topic_bits(self.n_topics)
        dtype = np.int64 if int(cw.max()) >= 2 ** (31 - self.tb) else np.int32
        self.wptr = _kernels.block_offsets(cw, self.n_topics, np.dtype(dtype).itemsize)
        self.wl = _aligned_zeros(int(self.wptr[-1]), dtype)
        self.toff = self.wptr[self.words]
        self.z = rng.integers(0, self.n_topics, size=self.n_tokens, dtype=np.int32)
        self.nt = _kernels.init_lists(self.words, self.z, self.wptr, self.wl, self.n_topics, self.tb)
        self.state = _kernels.seed_state(rng)
        self._lg = np.array([math.lgamma(n + self.beta) for n in range(int(cw.max()) + 1)])
        self.iterations = 0
        self.partitions = check_int("partitions", partitions, 1, 1024)
        self.threads = min(self.partitions, os.cpu_count() or 1) if threads is None else check_int("threads", threads, 1)
        if self.partitions > 1:
            # blocks of documents of about equal token counts; block p's stream (block 0: the chain's)
            cuts = np.searchsorted(self.doc_ptr, np.arange(1, self.partitions) * self.n_tokens / self.partitions)
            self.bounds = np.concatenate([[0], np.minimum(cuts, self.n_docs), [self.n_docs]]).astype(np.int64)
            self.states = [self.state] + [_kernels.seed_state(rng) for _ in range(self.partitions - 1)]
            # each partition's copy of the lists (rows of whole cache lines, as wl's blocks are)
            self._local_wl = _aligned_zeros(self.partitions * self.wl.size, self.wl.dtype).reshape(self.partitions, -1)
            self._local_nt = np.empty((self.partitions, self.n_topics), self.nt.dtype)
            # word ranges of equal list storage, merged one per thread
            cuts = np.searchsorted(self.wptr, np.arange(1, self.threads) * self.wptr[-1] / self.threads)
            self._word_ranges = np.concatenate([[0], np.minimum(cuts, self.n_words), [self.n_words]]).astype(np.int64)

    def sweep(self, n: int = 1) -> None:
        """Run ``n`` full Gibbs sweeps."""
        if self.partitions == 1:
            _kernels.gibbs_sweeps(
                self.doc_ptr, self.toff, self.z, self.wl, self.wptr, self.nt, self.tb,
                self.alpha, self.beta, self.n_words, self.state, int(n),
            )
        else:
            with ThreadPoolExecutor(self.threads) as pool:
                for _ in range(int(n)):
                    list(pool.map(self._sweep_block, range(self.partitions)))
                    list(pool.map(self._merge_range, range(len(self._word_ranges) - 1)))
                    self.nt = self._local_nt.sum(axis=0) - (self.partitions - 1) * self.nt
        self.iterations += int(n)

    def _merge_range(self, r: int) -> None:
        _kernels.merge_lists(self.wl, self._local_wl, self.wptr, self.tb, self._word_ranges[r], self._word_ranges[r + 1])

    def _sweep_block(self, p: int) -> None:
        """One sweep of block ``p``'s documents against a copy of the counts of the last sweep."""
        wl, nt = self._local_wl[p], self._local_nt[p]
        np.copyto(wl, self.wl)
        np.copyto(nt, self.nt)
        a, b = self.bounds[p], self.bounds[p + 1]
        _kernels.gibbs_sweeps(self.doc_ptr[a:b + 1], self.toff, self.z, wl, self.wptr, nt, self.tb,
                              self.alpha, self.beta, self.n_words, self.states[p], 1)

    def log_p_w_given_z(self) -> float:
        """log P(w | z) of the current assignments (Griffiths & Steyvers 2004)."""
        return float(_kernels.log_p_w_given_z(self.wl, self.wptr, self.nt, self.tb, self.beta, self.n_words, self._lg))

    def word_topic_counts(self) -> np.ndarray:
        """(W, T) int64 counts n_wt in the caller's word ids."""
        dense = _kernels.dense_word_topic(self.wl, self.wptr, self.n_topics, self.tb)
        out = np.empty_like(dense)
        out[self.order] = dense
        return out

    def doc_topic_counts(self) -> np.ndarray:
        """(D, T) int64 counts n_dt."""
        return _kernels.doc_topic_counts(self.doc_ptr, self.z, self.n_topics)

    def conditional(self, i: int) -> np.ndarray:
        """The sampler's normalised conditional (Eq. 2) for token ``i`` (doc-sorted token order)."""
        return _kernels.token_conditional(
            self.doc_ptr, self.toff, self.z, self.wl, self.nt, self.tb,
            self.alpha, self.beta, self.n_words, int(i),
        )


class LDA:
    """LDA topic model fit by collapsed Gibbs sampling (Eq. 2).

    Args:
        n_topics: T.
        alpha: symmetric prior on topic proportions; ``None`` gives 50 / T (the paper's choice).
        beta: symmetric prior on topics (paper: 0.1).
        n_iter: Gibbs sweeps (paper: 600).
        seed: seed of the chain; the same seed gives bit-identical results.
        progress: show a tqdm progress bar over sweeps.
        partitions: document blocks of the sampler (1: the exact collapsed sampler; P > 1: AD-LDA,
            see the module docstring).

    Learned attributes (after :meth:`fit`):
        topic_word_: (T, W) phi, Eq. 3.
        doc_topic_: (D, T) theta, Eq. 4.
        loglik_: (n_iter,) log P(w | z) after every sweep (Fig. 3).
        topic_word_counts_: (T, W) int64 n_wt; doc_topic_counts_: (D, T) int64 n_dt;
        topic_counts_: (T,) n_t; alpha_: the resolved alpha.
    """

    def __init__(
        self,
        n_topics: int,
        alpha: float | None = None,
        beta: float = 0.1,
        n_iter: int = 600,
        seed: int = 0,
        progress: bool = False,
        partitions: int = 1,
    ) -> None:
        self.n_topics = check_int("n_topics", n_topics, 1)
        if alpha is not None:
            check_float("alpha", alpha, 0.0, lo_open=True)
        self.alpha = alpha
        self.beta = check_float("beta", beta, 0.0, lo_open=True)
        self.n_iter = check_int("n_iter", n_iter, 1)
        self.seed = check_int("seed", seed, 0)
        self.progress = bool(progress)
        self.partitions = check_int("partitions", partitions, 1, 1024)

    @classmethod
    def from_config(cls, config: TopicConfig, progress: bool = False) -> LDA:
        """An unfitted model with the settings of ``config``."""
        return cls(config.n_topics, config.alpha, config.beta, config.n_iter, config.seed, progress, config.partitions)

    def __repr__(self) -> str:
        parts = "" if self.partitions == 1 else f", partitions={self.partitions}"
        return (f"LDA(n_topics={self.n_topics}, alpha={self.alpha}, beta={self.beta}, n_iter={self.n_iter}, "
                f"seed={self.seed}{parts})")

    @property
    def alpha_(self) -> float:
        return 50.0 / self.n_topics if self.alpha is None else float(self.alpha)

    def fit(self, counts: Any, threads: int | None = None) -> LDA:
        """Fit topics to ``counts`` ((D, W) CSR or dense non-negative integers); returns self.
        ``threads`` run the partitions (default: one per partition, at most the CPUs); the model
        does not depend on it."""
        rng = np.random.default_rng(self.seed)
        chain = GibbsChain(counts, self.n_topics, self.alpha_, self.beta, rng, self.partitions, threads)
        loglik = np.empty(self.n_iter, np.float64)
        bar = None
        if self.progress:
            bar = tqdm(total=self.n_iter, desc=f"LDA T={self.n_topics}", unit="sweep")
        for it in range(self.n_iter):
            chain.sweep(1)
            loglik[it] = chain.log_p_w_given_z()
            if bar is not None:
                bar.update(1)
                if it % 10 == 0:
                    bar.set_postfix(loglik=f"{loglik[it]:.4g}")
        if bar is not None:
            bar.close()
        log.info("LDA T=%d fit: %d tokens, %d sweeps on %d partitions (%d threads), final log P(w|z) = %.6g",
                 self.n_topics, chain.n_tokens, self.n_iter, self.partitions, chain.threads, loglik[-1])
        self._set_counts(chain.word_topic_counts().T.copy(), chain.doc_topic_counts())
        self.loglik_ = loglik
        self.n_tokens_ = chain.n_tokens
        return self

    def _set_counts(self, nwt: np.ndarray, ndt: np.ndarray) -> None:
        T, W = nwt.shape
        a, b = self.alpha_, self.beta
        self.topic_word_counts_ = nwt
        self.doc_topic_counts_ = ndt
        self.topic_counts_ = nwt.sum(axis=1)
        self.topic_word_ = (nwt + b) / (self.topic_counts_[:, None] + W * b)
        self.doc_topic_ = (ndt + a) / (ndt.sum(axis=1, keepdims=True) + T * a)
        self.n_words_ = W

    def _check_fitted(self) -> None:
        if not hasattr(self, "topic_word_"):
            raise ValueError("this LDA is not fitted yet; call fit(counts) first")

    def transform(self, counts: Any, n_iter: int = 100, seed: int = 0, burn_in: int | None = None) -> np.ndarray:
        """Topic proportions theta (D', T) of (new) documents by fold-in with the topics fixed (Eq. 5).

        Each document runs ``n_iter`` sweeps of Eq. 5; theta is Eq. 4 applied to the document-topic
        counts averaged over the sweeps after ``burn_in`` (default: half of ``n_iter``). Empty
        documents get the prior mean 1 / T. All documents are processed in one kernel call.
        """
        self._check_fitted()
        n_iter = check_int("n_iter", n_iter, 1)
        seed = check_int("seed", seed, 0)
        burn = n_iter // 2 if burn_in is None else check_int("burn_in", burn_in, 0, n_iter - 1)
        m = as_counts(counts, n_words=self.n_words_)
        doc_ptr, words = tokens_of(m)
        state = _kernels.seed_state(np.random.default_rng(seed))
        phi_wt = np.ascontiguousarray(self.topic_word_.T)
        nd = _kernels.fold_in(doc_ptr, words, phi_wt, self.alpha_, n_iter, burn, state)
        T, a = self.n_topics, self.alpha_
        result: np.ndarray = (nd + a) / (nd.sum(axis=1, keepdims=True) + T * a)
        return result

    def fit_transform(self, counts: Any) -> np.ndarray:
        """``fit(counts).doc_topic_``."""
        result: np.ndarray = self.fit(counts).doc_topic_
        return result

    def top_words(self, n: int = 5) -> np.ndarray:
        """(T, n) word ids of each topic's ``n`` most probable words, most probable first (Fig. 5)."""
        self._check_fitted()
        n = check_int("n", n, 1, self.n_words_)
        return np.argsort(-self.topic_word_, axis=1, kind="stable")[:, :n]

    # ---- persistence (for selfhelp_env.cache)
    def to_arrays(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """``(arrays, meta)``: the fitted state (the package's one cached-build protocol)."""
        self._check_fitted()
        arrays = {
            "topic_word_counts": self.topic_word_counts_,
            "doc_topic_counts": self.doc_topic_counts_,
            "loglik": self.loglik_,
            "params": np.array([self.n_topics, self.alpha_, self.beta, self.n_iter, self.seed], np.float64),
        }
        meta = {"n_topics": int(self.n_topics), "n_iter": int(self.n_iter), "seed": int(self.seed)}
        if self.partitions > 1:
            meta["partitions"] = int(self.partitions)
        return arrays, meta

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray], meta: dict[str, Any] | None = None) -> LDA:
        """Inverse of :meth:`to_arrays` (``meta`` holds the partitions of a partitioned fit)."""
        T, a, b, n_iter, seed = arrays["params"]
        model = cls(int(T), float(a), float(b), int(n_iter), int(seed), partitions=int((meta or {}).get("partitions", 1)))
        model._set_counts(np.asarray(arrays["topic_word_counts"]), np.asarray(arrays["doc_topic_counts"]))
        model.loglik_ = np.asarray(arrays["loglik"])
        model.n_tokens_ = int(model.topic_counts_.sum())
        return model


def fit_cached(counts: Any, config: TopicConfig, cache: Any = None, *, key_parts: Sequence[Any] = (), progress: bool = False,
               threads: int | None = None) -> LDA:
    """Fit (or load from ``cache``) an LDA with ``config`` on ``counts``.

    The package's one cached-build signature: ``fit_cached(data, config, cache=None, *,
    key_parts=(), progress=False)``, plus ``threads`` for a partitioned sampler (which does not
    change the model). The key covers the configuration, the count matrix's content hash and
    ``key_parts``."""
    if not isinstance(config, TopicConfig):
        raise ValueError(f"config must be a TopicConfig; got {type(config).__name__}")
    m = as_counts(counts)
    h = hashlib.sha256()
    for arr in (np.asarray(m.shape), m.indptr, m.indices, m.data):
        h.update(np.ascontiguousarray(arr).tobytes())
    key = config_key("lda-v2", config, h.hexdigest(), *key_parts)

    def build() -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        arrays, meta = LDA.from_config(config, progress=progress).fit(m, threads=threads).to_arrays()
        return arrays, {**meta, "config": repr(config)}

    arrays, meta = as_cache(cache).get_or_build("lda", key, build)
    return LDA.from_arrays(arrays, meta)


def split_tokens(counts: Any, rng: np.random.Generator) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """Each document's tokens in two halves drawn with ``rng`` (every token a fair coin): ``(A, B)``
    CSR count matrices with ``A + B = counts`` (document completion: fold in on A, score B)."""
    m = as_counts(counts)
    rows = np.repeat(np.repeat(np.arange(m.shape[0]), np.diff(m.indptr)), m.data)
    words = np.repeat(m.indices, m.data)
    first = rng.random(words.size) < 0.5

    def part(keep: np.ndarray) -> sp.csr_matrix:
        return as_counts(sp.csr_matrix((np.ones(int(keep.sum()), np.int64), (rows[keep], words[keep])), shape=m.shape))

    return part(first), part(~first)


def completion_log_perplexity(lda: LDA, observed: Any, scored: Any, n_iter: int = 50, seed: int = 0) -> float:
    """Held-out log perplexity by document completion: the topic proportions of each document are
    folded in on ``observed`` (Eq. 5, ``n_iter`` sweeps) and its ``scored`` tokens are scored,
    ``-sum log sum_t theta_dt phi_tw / tokens`` (lower is better; ``split_tokens`` makes the halves)."""
    theta = lda.transform(observed, n_iter=n_iter, seed=seed)
    coo = as_counts(scored, n_words=lda.n_words_).tocoo()
    if coo.data.sum() == 0:
        raise ValueError("scored has no tokens; give held-out documents with words")
    p = np.einsum("it,ti->i", theta[coo.row], lda.topic_word_[:, coo.col])
    return float(-(coo.data * np.log(p)).sum() / coo.data.sum())


def select_n_topics(
    counts: Any,
    candidates: Iterable[int],
    alpha: float | None = None,
    beta: float = 0.1,
    n_iter: int = 600,
    seed: int = 0,
    tail: int = 1,
    progress: bool = False,
) -> tuple[int, dict[int, float]]:
    """Fit one chain per T in ``candidates`` and pick the T with the highest data log-likelihood
    log P(w | T) upon convergence (Fig. 4). ``alpha=None`` uses 50 / T for each T. The score is the
    mean of log P(w | z) over the last ``tail`` sweeps. Returns (best T, {T: score})."""
    cands = [check_int("candidates[]", t, 1) for t in candidates]
    if not cands:
        raise ValueError("candidates is empty; give at least one number of topics")
    tail = check_int("tail", tail, 1, n_iter)
    m = as_counts(counts)
    scores: dict[int, float] = {}
    for t in cands:
        model = LDA(t, alpha, beta, n_iter, seed, progress).fit(m)
        scores[t] = float(np.mean(model.loglik_[-tail:]))
        log.info("select_n_topics: T=%d log P(w|T) = %.6g", t, scores[t])
    best = max(scores, key=lambda t: (scores[t], -t))
    return best, scores
