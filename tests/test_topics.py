"""Tests of the topic stage: the Gibbs sampler against Eq. 2 and exact enumeration, topic
recovery on a planted corpus, agreement with reference LDA implementations, fold-in, degenerate
inputs, determinism, and retrieval / perplexity / redundancy against direct formulas."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.optimize import linear_sum_assignment
from scipy.special import gammaln

from selfhelp_env.topics import (
    LDA,
    GibbsChain,
    RetrievalModel,
    TopicConfig,
    completion_log_perplexity,
    most_novel,
    planted_corpus,
    redundancy_from_log_perplexity,
    retrieval_distribution_from_log_perplexity,
    select_n_topics,
    split_tokens,
)
from selfhelp_env.topics import _kernels as K


def log_p_w_given_z(nwt: np.ndarray, beta: float) -> float:
    """Griffiths & Steyvers closed form from dense (W, T) or (T, W) counts (T on axis 0 here)."""
    T, W = nwt.shape
    return float(
        T * (gammaln(W * beta) - W * gammaln(beta))
        + gammaln(nwt + beta).sum()
        - gammaln(nwt.sum(axis=1) + W * beta).sum()
    )


def matched_tv(phi_a: np.ndarray, phi_b: np.ndarray) -> np.ndarray:
    """Total-variation distances of the best one-to-one matching of topics (Hungarian)."""
    cost = 0.5 * np.abs(phi_a[:, None, :] - phi_b[None, :, :]).sum(axis=2)
    r, c = linear_sum_assignment(cost)
    return cost[r, c]


@pytest.fixture(scope="module")
def planted():
    return planted_corpus(300, 400, 5, 120, seed=3, topic_beta=0.02, doc_alpha=0.3)


@pytest.fixture(scope="module")
def planted_fit(planted):
    return LDA(5, alpha=0.1, beta=0.01, n_iter=200, seed=7).fit(planted.counts)


# ------------------------------------------------------------------------------------------ sampler


def test_conditional_matches_eq2():
    c = planted_corpus(20, 30, 3, 15, seed=1)
    chain = GibbsChain(c.counts, 4, alpha=0.7, beta=0.2, rng=np.random.default_rng(0))
    chain.sweep(3)
    nwt = chain.word_topic_counts()  # (W, T) caller ids
    ndt = chain.doc_topic_counts()
    nt = nwt.sum(axis=0)
    W = chain.n_words
    docs = np.repeat(np.arange(chain.n_docs), np.diff(chain.doc_ptr))
    orig_words = chain.order[chain.words]
    for i in range(chain.n_tokens):
        w, d, t0 = orig_words[i], docs[i], chain.z[i]
        nw = nwt[w].astype(float)
        nd = ndt[d].astype(float)
        ntx = nt.astype(float)
        nw[t0] -= 1
        nd[t0] -= 1
        ntx[t0] -= 1
        p = (nw + 0.2) / (ntx + W * 0.2) * (nd + 0.7) / (nd.sum() + 4 * 0.7)  # Eq. 2
        np.testing.assert_allclose(chain.conditional(i), p / p.sum(), rtol=1e-12, atol=1e-15)


def _exact_posterior(doc_of, word_of, T, W, alpha, beta):
    """P(z | w) by enumeration of all T^N assignments (Dirichlet-multinomial closed forms)."""
    D = max(doc_of) + 1
    states = list(itertools.product(range(T), repeat=len(word_of)))
    logp = []
    for z in states:
        nwt = np.zeros((T, W))
        ndt = np.zeros((D, T))
        for d, w, t in zip(doc_of, word_of, z, strict=True):
            nwt[t, w] += 1
            ndt[d, t] += 1
        lp = log_p_w_given_z(nwt, beta)
        lp += (D * (gammaln(T * alpha) - T * gammaln(alpha)) + gammaln(ndt + alpha).sum()
               - gammaln(ndt.sum(axis=1) + T * alpha).sum())
        logp.append(lp)
    logp = np.array(logp)
    p = np.exp(logp - logp.max())
    return states, p / p.sum()


def test_stationary_distribution_matches_enumeration():
    # 3 tokens in 2 documents, 3 words, 3 topics: 27 states; large priors so every bucket is used
    counts = np.array([[1, 1, 0], [0, 1, 0]])
    alpha, beta, T = 0.6, 0.4, 3
    chain = GibbsChain(counts, T, alpha, beta, np.random.default_rng(5))
    doc_of = list(np.repeat(np.arange(2), np.diff(chain.doc_ptr)))
    word_of = list(chain.order[chain.words])
    states, exact = _exact_posterior(doc_of, word_of, T, 3, alpha, beta)
    index = {s: k for k, s in enumerate(states)}
    n = 30000
    freq = np.zeros(len(states))
    for _ in range(n):
        chain.sweep(1)
        freq[index[tuple(int(t) for t in chain.z)]] += 1
    freq /= n
    tv = 0.5 * np.abs(freq - exact).sum()
    assert tv < 0.02, (tv, freq, exact)
    # and a wrong target is detectably far: the prior alone (beta -> large) differs
    _, other = _exact_posterior(doc_of, word_of, T, 3, alpha, 50.0)
    assert 0.5 * np.abs(freq - other).sum() > 3 * tv


def test_recovers_planted_topics(planted, planted_fit):
    tv = matched_tv(planted_fit.topic_word_, planted.phi)
    assert tv.max() < 0.15, tv
    # theta of the matched topics close to the planted proportions on average
    cost = 0.5 * np.abs(planted_fit.topic_word_[:, None] - planted.phi[None]).sum(2)
    r, c = linear_sum_assignment(cost)
    theta = planted_fit.doc_topic_[:, r]
    assert 0.5 * np.abs(theta - planted.theta[:, c]).sum(1).mean() < 0.12


def test_loglik_is_griffiths_steyvers_and_rises(planted_fit):
    ll = planted_fit.loglik_
    assert ll.shape == (200,) and np.all(np.isfinite(ll))
    assert ll[-1] > ll[0] + 0.05 * abs(ll[0])
    np.testing.assert_allclose(ll[-1], log_p_w_given_z(planted_fit.topic_word_counts_, 0.01), rtol=1e-10)


def test_final_loglik_matches_lda_package(planted, planted_fit):
    lda_pkg = pytest.importorskip("lda")
    ref = lda_pkg.LDA(n_topics=5, n_iter=200, alpha=0.1, eta=0.01, random_state=7, refresh=1000)
    import logging

    logging.getLogger("lda").setLevel(logging.WARNING)
    ref.fit(planted.counts.toarray().astype(np.int64))
    ref_ll = log_p_w_given_z(ref.nzw_.astype(float), 0.01)
    ours = planted_fit.loglik_[-1]
    assert abs(ours - ref_ll) / abs(ref_ll) < 0.005, (ours, ref_ll)


def test_final_loglik_matches_tomotopy(planted):
    tp = pytest.importorskip("tomotopy")
    X = planted.counts[:, np.flatnonzero(planted.counts.sum(0))]  # tomotopy's vocabulary: used words
    mdl = tp.LDAModel(k=5, alpha=0.1, eta=0.01, seed=7)
    mdl.optim_interval = 0  # keep the symmetric alpha fixed, as in Eq. 2
    for d in range(X.shape[0]):
        row = X.getrow(d)
        words = np.repeat(row.indices, row.data)
        if words.size:
            mdl.add_doc([f"w{w}" for w in words])
    mdl.train(200, workers=1)
    nt = np.asarray(mdl.get_count_by_topics(), dtype=float)
    W = len(mdl.used_vocabs)
    assert W == X.shape[1]
    phi = np.stack([mdl.get_topic_word_dist(k) for k in range(5)])[:, :W]
    nwt = np.rint(phi * (nt[:, None] + W * 0.01) - 0.01)  # invert Eq. 3 for the counts
    assert np.all(nwt >= 0) and int(nwt.sum()) == X.sum()
    ref_ll = log_p_w_given_z(nwt, 0.01)
    ours = LDA(5, alpha=0.1, beta=0.01, n_iter=200, seed=7).fit(X).loglik_[-1]
    assert abs(ours - ref_ll) / abs(ref_ll) < 0.005, (ours, ref_ll)


def test_fold_in_training_documents(planted, planted_fit):
    theta = planted_fit.transform(planted.counts[:40], n_iter=60, seed=1)
    assert theta.shape == (40, 5)
    np.testing.assert_allclose(theta.sum(1), 1.0)
    tv = 0.5 * np.abs(theta - planted_fit.doc_topic_[:40]).sum(1)
    assert tv.mean() < 0.08, tv
    # deterministic in the seed
    np.testing.assert_array_equal(theta, planted_fit.transform(planted.counts[:40], n_iter=60, seed=1))


def test_same_seed_same_chain():
    c = planted_corpus(60, 80, 4, 40, seed=2)
    a = LDA(6, n_iter=15, seed=11).fit(c.counts)
    b = LDA(6, n_iter=15, seed=11).fit(c.counts.toarray())  # dense input, same chain
    np.testing.assert_array_equal(a.loglik_, b.loglik_)
    np.testing.assert_array_equal(a.topic_word_counts_, b.topic_word_counts_)
    np.testing.assert_array_equal(a.doc_topic_counts_, b.doc_topic_counts_)
    c2 = LDA(6, n_iter=15, seed=12).fit(c.counts)
    assert not np.array_equal(a.topic_word_counts_, c2.topic_word_counts_)


def test_empty_documents_zero_words_and_one_topic():
    rng = np.random.default_rng(0)
    X = rng.poisson(1.0, size=(12, 10))
    X[[2, 7]] = 0  # empty documents
    X[:, [0, 5]] = 0  # words that never occur
    m = LDA(3, n_iter=10, seed=0).fit(X)
    for arr in (m.topic_word_, m.doc_topic_, m.loglik_):
        assert np.all(np.isfinite(arr))
    np.testing.assert_allclose(m.doc_topic_[2], 1 / 3)
    np.testing.assert_allclose(m.topic_word_.sum(1), 1.0)
    assert np.all(m.topic_word_[:, 0] > 0)
    np.testing.assert_allclose(m.transform(np.zeros((1, 10)))[0], 1 / 3)
    # T = 1: log P(w | z) has a closed form independent of the sampler
    one = LDA(1, n_iter=3, beta=0.1).fit(X)
    cw = X.sum(0)
    W, b = 10, 0.1
    expected = gammaln(W * b) - W * gammaln(b) + gammaln(cw + b).sum() - gammaln(cw.sum() + W * b)
    np.testing.assert_allclose(one.loglik_, expected, rtol=1e-12)
    np.testing.assert_allclose(one.doc_topic_, 1.0)
    with pytest.raises(ValueError, match="no tokens"):
        LDA(2, n_iter=2).fit(np.zeros((3, 4)))
    with pytest.raises(ValueError, match="negative"):
        LDA(2, n_iter=2).fit(-np.ones((3, 4)))
    with pytest.raises(ValueError, match="non-integer"):
        LDA(2, n_iter=2).fit(np.full((3, 4), 0.5))
    with pytest.raises(ValueError, match="n_topics"):
        LDA(0)
    with pytest.raises(ValueError, match="columns"):
        m.transform(np.ones((1, 11)))


def test_top_words_and_progress(planted):
    m = LDA(5, alpha=0.1, beta=0.01, n_iter=5, seed=0, progress=True).fit(planted.counts)
    top = m.top_words(4)
    assert top.shape == (5, 4)
    for k in range(5):
        assert np.all(np.diff(m.topic_word_[k, top[k]]) <= 0)
        assert m.topic_word_[k, top[k, -1]] >= np.sort(m.topic_word_[k])[-4]


def test_select_n_topics(planted):
    best, scores = select_n_topics(planted.counts, [1, 5], alpha=0.1, beta=0.01, n_iter=60, seed=0, tail=5)
    assert set(scores) == {1, 5} and best == max(scores, key=scores.get)
    assert best == 5


def test_config_presets_and_validation():
    assert TopicConfig.from_preset("paper").n_topics == 50
    assert TopicConfig.from_preset("paper").n_iter == 600
    assert TopicConfig.from_preset("small").n_iter == 300
    tiny = TopicConfig.from_preset("tiny")
    assert (tiny.n_topics, tiny.n_iter, tiny.alpha_value, tiny.beta) == (8, 50, 50 / 8, 0.1)
    with pytest.raises(ValueError, match="lam"):
        TopicConfig(lam=1.5)
    with pytest.raises(ValueError, match="n_topicz"):
        TopicConfig.from_preset("tiny", n_topicz=3)
    assert LDA.from_config(tiny).alpha_ == 50 / 8
    # defaults are the small preset; numbers convert exactly or are refused
    assert TopicConfig() == TopicConfig.from_preset("small")
    for field, bad in (("n_topics", 8.0), ("lam", "0.7"), ("mu", "400"), ("alpha", "1"), ("seed", True)):
        with pytest.raises(ValueError, match=field):
            TopicConfig(**{field: bad})
    assert type(TopicConfig(mu=np.int64(10)).mu) is float
    # the retrieval exponent is the evolution's (TopicConfig.temperature was never read)
    with pytest.raises(TypeError):
        TopicConfig(temperature=2.0)


def test_eq3_eq4_point_estimates(planted_fit):
    """phi (Eq. 3) and theta (Eq. 4) are the smoothed count ratios of the final chain state."""
    nwt, ndt = planted_fit.topic_word_counts_, planted_fit.doc_topic_counts_
    T, W = nwt.shape
    a, b = planted_fit.alpha_, planted_fit.beta
    np.testing.assert_allclose(planted_fit.topic_word_, (nwt + b) / (nwt.sum(1, keepdims=True) + W * b))
    np.testing.assert_allclose(planted_fit.doc_topic_, (ndt + a) / (ndt.sum(1, keepdims=True) + T * a))


def test_fit_cached_protocol(planted, tmp_path):
    """One cached-build protocol: fit_cached(data, config, cache=None, *, key_parts=(),
    progress=False) and to_arrays() -> (arrays, meta)."""
    from selfhelp_env.topics import fit_cached

    cfg = TopicConfig.from_preset("tiny", n_topics=3, n_iter=20)
    a = fit_cached(planted.counts, cfg, tmp_path, key_parts=("x",))
    b = fit_cached(planted.counts, cfg, tmp_path, key_parts=("x",))  # loaded
    np.testing.assert_array_equal(a.topic_word_counts_, b.topic_word_counts_)
    arrays, meta = a.to_arrays()
    assert meta["n_topics"] == 3 and set(arrays) >= {"topic_word_counts", "doc_topic_counts"}
    np.testing.assert_array_equal(LDA.from_arrays(arrays, meta).doc_topic_, a.doc_topic_)
    c = fit_cached(planted.counts, cfg, tmp_path, key_parts=("y",), progress=False)
    np.testing.assert_array_equal(a.topic_word_counts_, c.topic_word_counts_)  # same chain, other key
    with pytest.raises(TypeError):
        fit_cached(planted.counts, cfg, tmp_path, False)  # progress is keyword-only
    with pytest.raises(ValueError, match="TopicConfig"):
        fit_cached(planted.counts, {"n_topics": 3}, tmp_path)


def test_kernel_rng_is_uniform():
    u = K.uniform_draws(K.seed_state(np.random.default_rng(0)), 200000)
    assert u.min() >= 0 and u.max() < 1
    hist = np.bincount((u * 10).astype(int), minlength=10) / u.size
    assert np.abs(hist - 0.1).max() < 0.005


# ---------------------------------------------------------------------------------------- retrieval


def _naive_loglik(phi, theta, counts, queries, lam, mu):
    counts = np.asarray(counts, float)
    D, W = counts.shape
    p_c = counts.sum(0) / counts.sum()
    out = np.zeros((queries.shape[0], D))
    for j in range(D):
        n_d = counts[j].sum()
        for a in range(queries.shape[0]):
            ll = 0.0
            for w in np.flatnonzero(queries[a]):
                if n_d + mu > 0:
                    smoothed = (counts[j, w] + mu * p_c[w]) / (n_d + mu)
                else:  # empty document without smoothing mass: the collection model
                    smoothed = p_c[w]
                p = lam * smoothed + (1 - lam) * phi[:, w] @ theta[j]
                ll += queries[a, w] * math.log(p)
            out[a, j] = ll
    return out


def test_retrieval_matches_naive_computation():
    c = planted_corpus(15, 25, 3, 20, seed=4)
    m = LDA(3, n_iter=20, seed=0).fit(c.counts)
    X = c.counts.toarray()
    X[4] = 0  # an empty repository document
    theta = m.transform(X)
    queries = np.random.default_rng(1).poisson(0.5, size=(6, 25))
    unseen = X.sum(0) == 0
    queries[:, unseen] = 0  # lam = 1 gives such words probability 0 (floored, checked below)
    for lam, mu in ((0.7, 30.0), (0.0, 30.0), (0.5, 0.0), (1.0, 10.0)):
        retr = RetrievalModel(m.topic_word_, theta, X, lam=lam, mu=mu, chunk=4)
        ll = retr.log_likelihood(sp.csr_matrix(queries))
        np.testing.assert_allclose(ll, _naive_loglik(m.topic_word_, theta, X, queries, lam, mu), rtol=1e-10)
        n_q = queries.sum(1)
        np.testing.assert_allclose(retr.log_perplexity(queries), -ll / n_q[:, None], rtol=1e-12)
    if unseen.any():
        q = np.zeros((1, 25), int)
        q[0, np.flatnonzero(unseen)[0]] = 1
        assert np.all(np.isfinite(RetrievalModel(m.topic_word_, theta, X, lam=1.0, mu=10.0).log_perplexity(q)))
    retr = RetrievalModel.from_lda(m, c.counts, lam=0.7, mu=30.0)
    sub = retr.log_likelihood(queries, doc_index=[3, 0, 9])
    np.testing.assert_allclose(sub, retr.log_likelihood(queries)[:, [3, 0, 9]])


def test_perplexity_of_uniform_model_is_vocabulary_size():
    W, D = 37, 5
    phi = np.full((4, W), 1.0 / W)
    theta = np.random.default_rng(0).dirichlet(np.ones(4), size=D)
    docs = np.random.default_rng(1).poisson(2.0, size=(D, W))
    queries = np.random.default_rng(2).poisson(1.0, size=(3, W))
    retr = RetrievalModel(phi, theta, docs, lam=0.0, mu=10.0)
    np.testing.assert_allclose(np.exp(retr.log_perplexity(queries)), W, rtol=1e-12)
    np.testing.assert_allclose(retr.redundancy(queries), -W, rtol=1e-12)
    # an empty query is at chance, finite
    assert np.allclose(retr.log_perplexity(np.zeros((1, W))), np.log(W))


def test_redundancy_novelty_and_retrieval_distribution():
    rng = np.random.default_rng(3)
    c = planted_corpus(30, 40, 3, 30, seed=5)
    m = LDA(3, n_iter=20).fit(c.counts)
    retr = RetrievalModel.from_lda(m, c.counts, lam=0.5, mu=20.0)
    q = c.counts[:8]
    lp = retr.log_perplexity(q)
    ss = [1, 4, 9, 20]
    r = retr.redundancy(q, doc_index=ss)
    np.testing.assert_allclose(r, np.max(-np.exp(lp[:, ss]), axis=1))
    np.testing.assert_allclose(r, redundancy_from_log_perplexity(lp, ss))
    # a query that is in the sampling set is well explained
    assert r[1] == r.max() or r[1] > np.median(r)
    nov = most_novel(r, 3)
    assert list(nov) == list(np.argsort(r)[:3])
    assert list(most_novel(np.array([0.5, -2.0, -2.0, 1.0]), 2)) == [1, 2]
    with pytest.raises(ValueError, match="k="):
        most_novel(r, 0)
    # temperature 1: weights proportional to 1 / perplexity
    p = retr.retrieval_distribution(q[2])
    w = 1.0 / np.exp(lp[2])
    np.testing.assert_allclose(p, w / w.sum(), rtol=1e-10)
    # temperature N_q: the raw Eq. 6 likelihoods; larger temperature -> more peaked
    n_q = q[2].sum()
    ll = retr.log_likelihood(q[2])[0]
    raw = np.exp(ll - ll.max())
    np.testing.assert_allclose(retr.retrieval_distribution(q[2], temperature=n_q), raw / raw.sum(), rtol=1e-8)
    assert retr.retrieval_distribution(q[2], temperature=n_q).max() > p.max()
    np.testing.assert_allclose(retrieval_distribution_from_log_perplexity(lp[2]), p)
    assert np.all(np.isfinite(p)) and abs(p.sum() - 1) < 1e-12
    with pytest.raises(ValueError, match="rows"):
        retr.retrieval_distribution(q[:2])
    with pytest.raises(ValueError, match="doc_index"):
        retr.redundancy(q, doc_index=[])
    del rng


def test_chain_state_stays_consistent():
    c = planted_corpus(80, 150, 4, 60, seed=9)
    chain = GibbsChain(c.counts, 7, alpha=0.3, beta=0.05, rng=np.random.default_rng(2))
    chain.sweep(25)
    words = chain.order[chain.words]
    ref = np.zeros((chain.n_words, 7), np.int64)
    np.add.at(ref, (words, chain.z), 1)
    np.testing.assert_array_equal(chain.word_topic_counts(), ref)
    np.testing.assert_array_equal(chain.nt, ref.sum(0))
    for w in range(chain.n_words):  # list length in the header, zero padding after it
        h = chain.wptr[w]
        n = chain.wl[h]
        assert n == np.count_nonzero(ref[chain.order[w]])
        assert not chain.wl[h + 1 + n: chain.wptr[w + 1]].any()


def test_int64_packed_lists_give_the_same_chain():
    # lists switch to int64 entries when a word's count could overflow count << tb in int32
    c = planted_corpus(30, 40, 3, 30, seed=6)
    a = GibbsChain(c.counts, 5, 0.5, 0.1, np.random.default_rng(4))
    b = GibbsChain(c.counts, 5, 0.5, 0.1, np.random.default_rng(4))
    b.wl = b.wl.astype(np.int64)
    a.sweep(5)
    b.sweep(5)
    np.testing.assert_array_equal(a.z, b.z)
    assert a.log_p_w_given_z() == b.log_p_w_given_z()


# ------------------------------------------------------------------------------ partitioned sampler


def _consistent(chain) -> None:
    """The chain's packed lists and topic totals are the counts of its assignments, lists sorted by
    decreasing count and zero past their length."""
    words = chain.order[chain.words]
    ref = np.zeros((chain.n_words, chain.n_topics), np.int64)
    np.add.at(ref, (words, chain.z), 1)
    np.testing.assert_array_equal(chain.word_topic_counts(), ref)
    np.testing.assert_array_equal(chain.nt, ref.sum(0))
    for w in range(chain.n_words):
        h, n = chain.wptr[w], chain.wl[chain.wptr[w]]
        assert n == np.count_nonzero(ref[chain.order[w]])
        assert np.all(np.diff(chain.wl[h + 1:h + 1 + n]) < 0) and not chain.wl[h + 1 + n:chain.wptr[w + 1]].any()


def test_partitioned_sweeps_merge_to_the_counts_of_the_assignments():
    c = planted_corpus(90, 150, 4, 60, seed=9)
    for partitions in (2, 3, 90, 120):  # more partitions than documents leaves some empty
        chain = GibbsChain(c.counts, 7, 0.3, 0.05, np.random.default_rng(2), partitions=partitions)
        assert chain.bounds[0] == 0 and chain.bounds[-1] == chain.n_docs and np.all(np.diff(chain.bounds) >= 0)
        z0 = chain.z.copy()
        chain.sweep(6)
        assert (chain.z != z0).mean() > 0.2  # the partitions sampled
        _consistent(chain)


def test_partitioned_chain_depends_on_partitions_not_threads():
    c = planted_corpus(60, 80, 4, 40, seed=2)
    one, two = (LDA(4, n_iter=30, seed=5, partitions=2).fit(c.counts, threads=t) for t in (1, 2))
    np.testing.assert_array_equal(one.topic_word_counts_, two.topic_word_counts_)
    np.testing.assert_array_equal(one.doc_topic_counts_, two.doc_topic_counts_)
    np.testing.assert_array_equal(one.loglik_, two.loglik_)
    serial = LDA(4, n_iter=30, seed=5).fit(c.counts)
    assert not np.array_equal(serial.topic_word_counts_, one.topic_word_counts_)  # another chain
    # one partition is the one-core sampler exactly
    np.testing.assert_array_equal(serial.topic_word_counts_, LDA(4, n_iter=30, seed=5, partitions=1).fit(c.counts).topic_word_counts_)
    again = LDA.from_arrays(*one.to_arrays())
    assert again.partitions == 2 and np.array_equal(again.topic_word_, one.topic_word_)


def test_partitioned_sampler_predicts_held_out_words_as_the_one_core_sampler(planted, planted_fit):
    fit = LDA(5, alpha=0.1, beta=0.01, n_iter=200, seed=7, partitions=2).fit(planted.counts)
    tv, tv1 = matched_tv(fit.topic_word_, planted.phi), matched_tv(planted_fit.topic_word_, planted.phi)
    assert tv.max() < 0.15 and abs(tv.mean() - tv1.mean()) < 0.02, (tv, tv1)
    # document completion on held-out documents: the partitioned chains' mean is within the spread
    # of the one-core chains over seeds
    c = planted_corpus(400, 400, 5, 120, seed=3, topic_beta=0.02, doc_alpha=0.3).counts
    rng = np.random.default_rng(1)
    docs = rng.permutation(400)
    observed, scored = split_tokens(c[np.sort(docs[:40])], rng)
    assert (observed + scored - c[np.sort(docs[:40])]).nnz == 0 and 0.4 < observed.sum() / scored.sum() < 2.5
    lp = {p: [completion_log_perplexity(LDA(5, alpha=0.1, beta=0.01, n_iter=150, seed=s, partitions=p)
                                        .fit(c[np.sort(docs[40:])]), observed, scored, 50, s) for s in range(4)]
          for p in (1, 2)}
    chance = math.log(400)
    assert max(lp[1] + lp[2]) < chance - 1.5, lp  # both far better than chance
    assert abs(np.mean(lp[2]) - np.mean(lp[1])) <= np.ptp(lp[1]), lp


def test_partitions_at_their_default_leave_cache_keys_unchanged():
    import dataclasses

    from selfhelp_env._config import KEY_OMITS_DEFAULT, config_key

    @dataclasses.dataclass(frozen=True)
    class Before:
        a: int = 1

    @dataclasses.dataclass(frozen=True)
    class After:
        a: int = 1
        b: int = dataclasses.field(default=1, metadata={KEY_OMITS_DEFAULT: True})

    After.__name__ = Before.__name__
    assert config_key(After()) == config_key(Before()) != config_key(After(b=2))
    assert config_key(TopicConfig()) != config_key(TopicConfig(partitions=2))
    assert TopicConfig.from_preset("city").partitions == 2
    assert all(TopicConfig.from_preset(p).partitions == 1 for p in ("paper", "small", "tiny"))
    with pytest.raises(ValueError, match="partitions"):
        TopicConfig(partitions=0)
