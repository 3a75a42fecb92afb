"""Tests of the FAB-MAP stage: openFABMAP conformance, Chow-Liu learning, likelihoods against a
direct O(Q L V) re-derivation, degenerate inputs, new-place terms, posterior and precision-recall."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import minimum_spanning_tree

from selfhelp_env.fabmap import (
    HEADLINE_METRIC,
    LOG_ODDS_LIMIT,
    METRIC_KEYS,
    OPENFABMAP_SETTINGS,
    ChowLiuTree,
    FabMap,
    FabmapConfig,
    LoopClosureMetrics,
    PRCurve,
    SampledNewPlace,
    best_log_odds,
    edge_mutual_information,
    evaluate_loop_closures,
    has_true_match,
    loop_closure_pr,
    mutual_information_matrix,
    plot_pr,
    precision_recall,
    reduce_map,
    sequential_posterior,
)

CONFORMANCE = Path(__file__).resolve().parents[1].parent / "shared" / "reference" / "openfabmap" / "conformance.npz"

RUNS = {
    "fabmap1_chowliu_meanfield": dict(new_place="meanfield"),
    "fabmap1_naive_meanfield": dict(new_place="meanfield", model="naive"),
    "fabmap1_chowliu_meanfield_pzgne0_01": dict(new_place="meanfield", p_z_given_not_e=0.01),
    "fabmap2_chowliu_sampled": dict(new_place="sampled"),
    "fabmap1_chowliu_meanfield_motion": dict(new_place="meanfield", motion_model=True),
}


@pytest.fixture(scope="module")
def conformance():
    if not CONFORMANCE.exists():
        pytest.skip(f"openFABMAP conformance data not found at {CONFORMANCE} (shared/ must sit beside the repo)")
    with np.load(CONFORMANCE) as d:
        return {k: d[k] for k in d.files}


def synthetic_bags(rng, n, v, p_on=0.05, n_groups=None):
    """Binary bags with correlated words: each image switches on a few word groups."""
    n_groups = n_groups or max(v // 5, 1)
    groups = rng.integers(0, n_groups, size=v)
    active = rng.random((n, n_groups)) < 0.15
    x = (active[:, groups] & (rng.random((n, v)) < 0.7)) | (rng.random((n, v)) < p_on)
    return x.astype(np.uint8)


# ------------------------------------------------------------------ direct re-derivation
def direct_loglik(tree: ChowLiuTree, cfg: FabmapConfig, queries, locations, new_place=False):
    """log p(Z | L) written out from openFABMAP's formulas, O(Q L V), no decomposition."""
    z = np.asarray(queries, bool)
    m = tree.p_marginal
    pe, pne = cfg.p_z_given_e, cfg.p_z_given_not_e
    parent = tree.parent if cfg.model == "chowliu" else np.arange(tree.n_words)
    zp = z[:, parent]

    def pzge(zz, e):  # p(z | e)
        return np.where(zz, pe, 1 - pe) if e else np.where(zz, pne, 1 - pne)

    def p_e1(lz):  # p(e = 1 | L)
        a = np.where(lz, pe, 1 - pe) * m
        b = np.where(lz, pne, 1 - pne) * (1 - m)
        return a / (a + b)

    def cond(zz, zpp):  # p(z_q = zz | z_parent = zpp)
        c = np.where(zpp, tree.p_given_parent_present, tree.p_given_parent_absent)
        return np.where(zz, c, 1 - c)

    locs = [None] if new_place else list(np.asarray(locations, bool))
    out = np.empty((z.shape[0], len(locs)))
    for j, lz in enumerate(locs):
        e1 = m[None, :] if new_place else p_e1(lz)[None, :]
        if cfg.model == "naive":
            p = (1 - e1) * pzge(z, False) + e1 * pzge(z, True)
        else:
            pz = np.where(z, m, 1 - m)
            pnz = 1 - pz
            p = 0.0
            for e, w in ((False, 1 - e1), (True, e1)):
                a = pz * pzge(~z, e) * cond(~z, zp)
                b = pnz * pzge(z, e) * cond(z, zp)
                p = p + w * b / (a + b)
        out[:, j] = np.log(p).sum(axis=1)
    return out[:, 0] if new_place else out


@pytest.fixture(scope="module")
def small_model():
    rng = np.random.default_rng(7)
    train = synthetic_bags(rng, 80, 40)
    tree = ChowLiuTree.fit(train)
    return rng, train, tree


# ------------------------------------------------------------------ conformance
@pytest.mark.parametrize("run", list(RUNS))
def test_openfabmap_conformance(conformance, run):
    d = conformance
    tree = ChowLiuTree.from_openfabmap(d["chowliu_tree"])
    kw = dict(OPENFABMAP_SETTINGS)
    kw.update(RUNS[run])
    cfg = FabmapConfig.from_preset("paper", **kw)
    fm = FabMap(tree, cfg)
    x = d["test_bow"]
    relative = run.startswith("fabmap2")
    ll = fm.loglik_matrix(x, x, relative=relative)
    if cfg.new_place == "sampled":
        new = fm.new_place_loglik(x, d["train_bow"], relative=True)
    else:
        new = fm.new_place_loglik(x)
    post = sequential_posterior(ll, new, cfg)
    q, loc, prob = post.rows()
    np.testing.assert_array_equal(q, d[f"{run}__query"])
    np.testing.assert_array_equal(loc, d[f"{run}__location"])
    ours = np.where(loc < 0, new[q], ll[q, np.maximum(loc, 0)])
    np.testing.assert_allclose(ours, d[f"{run}__loglik"], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(prob, d[f"{run}__prob"], rtol=0, atol=1e-9)
    # FabMap.sequence (the whole pipeline) gives the same posterior
    seq = fm.sequence(x, d["train_bow"] if relative else None)
    np.testing.assert_allclose(seq.rows()[2], d[f"{run}__prob"], rtol=0, atol=1e-9)


def test_chowliu_total_mi_matches_reference(conformance):
    d = conformance
    ref = ChowLiuTree.from_openfabmap(d["chowliu_tree"])
    ours = ChowLiuTree.fit(d["train_bow"])
    ref_mi = ref.mutual_information(d["train_bow"])
    assert ours.total_mi == pytest.approx(ref_mi, rel=1e-6)
    assert ours.root == ref.root
    # the conditional tables of the shared edges agree with openFABMAP's
    same = ours.parent == ref.parent
    assert same.mean() > 0.9
    np.testing.assert_allclose(ours.p_marginal, ref.p_marginal, atol=1e-12)
    np.testing.assert_allclose(ours.p_given_parent_present[same], ref.p_given_parent_present[same], atol=1e-12)
    np.testing.assert_allclose(ours.p_given_parent_absent[same], ref.p_given_parent_absent[same], atol=1e-12)


# ------------------------------------------------------------------ Chow-Liu learning
def test_chowliu_is_maximum_spanning_tree(small_model):
    _, train, tree = small_model
    mi = mutual_information_matrix(train)
    v = mi.shape[0]
    # brute force for one pair, straight from the README's definitions
    a, b = 3, 17
    n = train.shape[0]
    pa1, pb1 = 0.98 * train[:, a].mean() + 0.01, 0.98 * train[:, b].mean() + 0.01
    s = 0.0
    for za in (0, 1):
        for zb in (0, 1):
            pj = np.mean((train[:, a] == za) & (train[:, b] == zb))
            if pj:
                s += pj * np.log(pj / ((pa1 if za else 1 - pa1) * (pb1 if zb else 1 - pb1)))
    assert mi[a, b] == pytest.approx(s, rel=1e-12)
    assert edge_mutual_information(train, [[a, b]])[0] == pytest.approx(s, rel=1e-12)
    # scipy's MST on shifted negated weights is a maximum spanning tree
    shift = mi.max() - mi.min() + 1.0
    w = np.triu(shift - mi, 1)
    best = -(minimum_spanning_tree(sp.csr_matrix(w)).sum() - shift * (v - 1))
    assert tree.total_mi == pytest.approx(best, rel=1e-10)
    assert tree.total_mi == pytest.approx(tree.mutual_information(train), rel=1e-12)
    assert tree.edges().shape == (v - 1, 2)
    # conditional tables follow the README's smoothing
    c, p = tree.edges()[0]
    tot = train[:, p].sum()
    both = np.sum(train[:, c] & train[:, p])
    assert tree.p_given_parent_present[c] == pytest.approx(0.98 * both / tot + 0.01)
    assert tree.p_given_parent_absent[c] == pytest.approx(0.98 * (train[:, c].sum() - both) / (n - tot) + 0.01)


def test_chowliu_deterministic_and_sparse_input(small_model):
    _, train, tree = small_model
    again = ChowLiuTree.fit(sp.csr_matrix(train * 3))  # counts > 0 are occurrences
    np.testing.assert_array_equal(again.parent, tree.parent)
    np.testing.assert_array_equal(again.to_openfabmap(), tree.to_openfabmap())
    assert again.total_mi == tree.total_mi


def test_chowliu_degenerate_words_and_validation(cache_dir):
    x = np.zeros((10, 6), np.uint8)
    x[:, 0] = 1  # always present
    x[::2, 1] = 1  # word 5 never present
    x[1::3, 2] = 1
    tree = ChowLiuTree.fit(x)
    arrs = tree.to_openfabmap()[1:]
    assert np.all((arrs >= 0.01 - 1e-15) & (arrs <= 0.99 + 1e-15))
    assert np.isfinite(tree.total_mi)
    fm = FabMap(tree, FabmapConfig.from_preset("tiny"))
    ll = fm.loglik_matrix(x, x)
    assert np.all(np.isfinite(ll))
    # probabilities of exactly 0 or 1 in a given tree are refused
    bad = tree.to_openfabmap()
    bad[1, 0] = 1.0
    with pytest.raises(ValueError, match="p_marginal"):
        ChowLiuTree.from_openfabmap(bad)
    cyc = tree.to_openfabmap()
    kids = np.flatnonzero(tree.parent != np.arange(6))
    cyc[0, tree.root] = kids[0]  # root now has a parent: no root / a cycle
    with pytest.raises(ValueError, match="root|cycle"):
        ChowLiuTree.from_openfabmap(cyc)
    with pytest.raises(ValueError, match="binary"):
        ChowLiuTree.fit(np.zeros((0, 5)))
    with pytest.raises(ValueError, match="non-negative"):
        ChowLiuTree.fit(-np.ones((3, 3)))
    # cached fit returns the same tree and rebuilds nothing the second time
    t1 = ChowLiuTree.fit_cached(x, None, cache_dir, key_parts=("t",))
    t2 = ChowLiuTree.fit_cached(x, None, cache_dir, key_parts=("t",))
    np.testing.assert_array_equal(t1.to_openfabmap(), tree.to_openfabmap())
    np.testing.assert_array_equal(t2.to_openfabmap(), tree.to_openfabmap())
    assert t2.total_mi == tree.total_mi
    arrays, meta = t1.to_arrays()  # the one protocol: (arrays, meta)
    assert meta["n_words"] == tree.n_words
    np.testing.assert_array_equal(ChowLiuTree.from_arrays(arrays, meta).parent, tree.parent)
    with pytest.raises(ValueError, match="config"):
        ChowLiuTree.fit_cached(x, FabmapConfig(), cache_dir)


# ------------------------------------------------------------------ likelihoods
@pytest.mark.parametrize("model", ["chowliu", "naive"])
@pytest.mark.parametrize("pzge,pzgne", [(0.61, 0.0), (0.39, 0.05), (1.0, 0.01)])
def test_loglik_matches_direct_formula(small_model, model, pzge, pzgne):
    rng, train, tree = small_model
    cfg = FabmapConfig.from_preset("tiny", model=model, p_z_given_e=pzge, p_z_given_not_e=pzgne)
    fm = FabMap(tree, cfg)
    q = synthetic_bags(rng, 12, 40)
    q[0] = 0  # an empty observation
    loc = synthetic_bags(rng, 9, 40)
    loc[1] = 0  # an empty location
    ref = direct_loglik(tree, cfg, q, loc)
    ll = fm.loglik_matrix(q, loc)
    assert np.all(np.isfinite(ll))
    np.testing.assert_allclose(ll, ref, rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(fm.loglik_matrix_dense(q, loc), ref, rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(fm.loglik_matrix(q, loc, relative=True) + fm.base_loglik(q)[:, None], ll,
                               rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(fm.base_loglik(q), direct_loglik(tree, cfg, q, np.zeros((1, 40)))[:, 0],
                               rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(fm.meanfield_loglik(q), direct_loglik(tree, cfg, q, None, new_place=True),
                               rtol=1e-12, atol=1e-10)
    # sampled new place: log mean over samples
    s = synthetic_bags(rng, 7, 40)
    lse = np.log(np.mean(np.exp(direct_loglik(tree, cfg, q, s)), axis=1))
    np.testing.assert_allclose(fm.new_place_loglik(q, s), lse, rtol=1e-12, atol=1e-10)


def test_location_models(small_model):
    _, train, tree = small_model
    cfg = FabmapConfig.from_preset("tiny")
    pe = FabMap(tree, cfg).location_models(train[:3])
    m = tree.p_marginal
    assert np.allclose(pe[train[:3] > 0], 1.0)  # p(z=1|e=0) = 0: a seen word exists
    absent = (1 - 0.61) * m / ((1 - 0.61) * m + (1 - m))
    np.testing.assert_allclose(pe[0][train[0] == 0], absent[train[0] == 0])


def test_detector_model_validation():
    with pytest.raises(ValueError, match="p_z_given_e"):
        FabmapConfig(p_z_given_e=0.3, p_z_given_not_e=0.3)  # PzGe = PzGNe: uninformative
    with pytest.raises(ValueError, match="p_z_given_e"):
        FabmapConfig(p_z_given_e=0.2, p_z_given_not_e=0.3)
    with pytest.raises(ValueError, match="perfectly reliable"):
        FabmapConfig(p_z_given_e=1.0, p_z_given_not_e=0.0)
    with pytest.raises(ValueError, match="p_z_given_not_e"):
        FabmapConfig(p_z_given_not_e=-0.1)
    with pytest.raises(ValueError, match="model"):
        FabmapConfig(model="bayes")
    with pytest.raises(ValueError, match="exclude_window"):
        FabmapConfig(exclude_window=-1)
    with pytest.raises(ValueError, match="unknown"):
        FabmapConfig.from_preset("tiny", pzge=0.5)
    c = FabmapConfig.from_preset("paper")
    assert (c.PzGe, c.PzGNe) == (0.61, 0.0)


def test_empty_inputs(small_model):
    rng, train, tree = small_model
    fm = FabMap(tree, FabmapConfig.from_preset("tiny"))
    q = synthetic_bags(rng, 4, 40)
    assert fm.loglik_matrix(q, np.zeros((0, 40))).shape == (4, 0)
    assert fm.loglik_matrix(np.zeros((0, 40)), q).shape == (0, 4)
    empty_obs = fm.loglik_matrix(np.zeros((1, 40)), q)
    assert np.all(np.isfinite(empty_obs))
    with pytest.raises(ValueError, match="samples is empty"):
        fm.new_place_loglik(q, np.zeros((0, 40)))
    snp = SampledNewPlace(fm, q)
    with pytest.raises(ValueError, match="sampling set is empty"):
        _ = snp.loglik
    with pytest.raises(ValueError, match="words"):
        fm.loglik_matrix(q, np.zeros((2, 39)))
    # localize against an empty map: everything is the new place
    p = fm.localize(q, np.zeros((0, 40)))
    np.testing.assert_allclose(p, 1.0)
    # sequences of one and zero images
    one = sequential_posterior(np.zeros((1, 1)), np.zeros(1), fm.config)
    assert one.new_place_prob[0] == 1.0 and one.best_match[0] == -1
    zero = sequential_posterior(np.zeros((0, 0)), np.zeros(0), fm.config)
    assert len(zero) == 0
    with pytest.raises(ValueError, match="samples"):
        fm.sequence(q)  # sampled config needs a sampling set
    with pytest.raises(ValueError, match="NaN"):
        sequential_posterior(np.full((3, 3), np.nan), np.zeros(3), FabmapConfig(exclude_window=0))


def test_revisit_scores_higher_than_unrelated(small_model):
    _, train, tree = small_model
    cfg = FabmapConfig.from_preset("tiny", exclude_window=0)
    fm = FabMap(tree, cfg)
    places = train[:20]
    # revisit of place 5: 60 % of its words re-detected (exactly; drawn from this test's own
    # stream, not the module's shared one, whose state depends on which tests ran before), no
    # spurious words
    words = np.flatnonzero(places[5])
    keep = np.random.default_rng(5).choice(words, int(round(0.6 * len(words))), replace=False)
    revisit = np.zeros_like(places[5])
    revisit[keep] = places[5][keep]
    ll = fm.loglik_matrix(revisit[None], places)[0]
    assert np.argmax(ll) == 5
    unrelated = np.delete(ll, 5)
    assert ll[5] > unrelated.max()
    post = fm.localize(revisit[None], places, samples=train[20:])
    assert np.argmax(post[0]) == 6  # column 0 is the new place


def test_sampled_new_place_incremental(small_model):
    rng, train, tree = small_model
    fm = FabMap(tree, FabmapConfig.from_preset("tiny"))
    q = synthetic_bags(rng, 15, 40)
    s1, s2, s3 = train[:10], train[10:11], train[11:40]
    inc = SampledNewPlace(fm, q).add(s1).add(s2).add(np.zeros((0, 40))).add(s3)
    full = fm.new_place_loglik(q, np.concatenate([s1, s2, s3]))
    assert inc.n_samples == 40
    np.testing.assert_allclose(inc.loglik, full, rtol=1e-13, atol=1e-12)
    pre = SampledNewPlace(fm, q).add_logliks(fm.loglik_matrix(q, s1)).add_logliks(fm.loglik_matrix(q, train[10:40]))
    np.testing.assert_allclose(pre.loglik, full, rtol=1e-13, atol=1e-12)
    c = inc.copy().add(train[40:41])
    assert c.n_samples == 41 and inc.n_samples == 40


def test_sequential_posterior_window_and_smoothing():
    rng = np.random.default_rng(3)
    n = 7
    ll = rng.normal(size=(n, n)) * 3
    new = rng.normal(size=n)
    cfg = FabmapConfig(exclude_window=2, smoothing=0.9)
    post = sequential_posterior(ll, new, cfg)
    for i in range(n):
        m = max(i - 2, 0)
        x = np.r_[new[i], ll[i, :m]]
        p = np.exp(x - x.max())
        p = 0.9 * p / p.sum() + 0.1 / (m + 1)
        assert post.n_candidates[i] == m
        assert post.new_place_prob[i] == pytest.approx(p[0], rel=1e-12)
        np.testing.assert_allclose(post.prob[i, :m], p[1:], rtol=1e-12)
        assert np.all(post.prob[i, m:] == 0)
        if m:
            assert post.best_match[i] == np.argmax(p[1:])
            assert post.best_prob[i] == pytest.approx(p[1:].max())
        else:
            assert post.best_match[i] == -1
    assert np.allclose(post.prob.sum(1) + post.new_place_prob, 1.0)


# ------------------------------------------------------------------ precision-recall
def test_precision_recall_hand_case():
    gt = np.array([[1, 0], [3, 2], [4, 2]])
    match = np.array([-1, 0, 0, 1, 2, 0])
    prob = np.array([0.0, 0.9, 0.2, 0.9, 0.5, 0.7])
    c = precision_recall(prob, match, gt)
    # thresholds 0.9 (queries 1, 3 tied: 1 TP), 0.7 (+5: F), 0.5 (+4: TP), 0.2 (+2: F); 3 positives
    np.testing.assert_allclose(c.thresholds, [0.9, 0.7, 0.5, 0.2])
    np.testing.assert_allclose(c.precision, [1 / 2, 1 / 3, 2 / 4, 2 / 5])
    np.testing.assert_allclose(c.recall, [1 / 3, 1 / 3, 2 / 3, 2 / 3])
    assert c.n_positive == 3
    assert c.max_precision == pytest.approx(0.5)
    assert c.average_precision == pytest.approx(1 / 3 * 1 / 2 + 1 / 3 * 1 / 2)
    assert c.recall_at_100 == 0.0
    # untie query 3: the first threshold now accepts only the true positive
    prob2 = prob.copy()
    prob2[3] = 0.8
    c2 = precision_recall(prob2, match, gt)
    np.testing.assert_allclose(c2.precision, [1, 1 / 2, 1 / 3, 2 / 4, 2 / 5])
    assert c2.max_precision == 1.0
    assert c2.recall_at_100 == pytest.approx(1 / 3)
    assert c2.average_precision == pytest.approx(1 / 3 * 1 + 1 / 3 * 1 / 2)
    # no positives at all: zeros, not NaN
    c3 = precision_recall(prob, match, np.zeros((0, 2)))
    assert c3.max_precision == 0.0 and c3.average_precision == 0.0 and not np.isnan(c3.recall).any()
    # recall denominator respects the exclusion window
    assert has_true_match(6, gt, exclude_window=1).tolist() == [False, False, False, False, True, False]


def test_loop_closure_pr_and_plot(small_model):
    import matplotlib

    matplotlib.use("Agg")
    rng, train, tree = small_model
    places = train[:15]
    revisits = (places[:10] * (rng.random((10, 40)) < 0.7)).astype(np.uint8)
    seq = np.concatenate([places, revisits])
    gt = np.stack([np.arange(15, 25), np.arange(10)], axis=1)
    fm = FabMap(tree, FabmapConfig.from_preset("tiny", exclude_window=1))
    post = fm.sequence(seq, samples=train[40:])
    c = loop_closure_pr(post, gt)
    assert isinstance(c, PRCurve) and c.n_positive == 10
    assert 0 < c.max_precision <= 1 and 0 <= c.recall_at_100 <= c.recall.max() <= 1
    ax = plot_pr({"a": c, "b": c})
    assert len(ax.get_lines()) == 2


def test_location_index_reuse(small_model):
    rng, train, tree = small_model
    fm = FabMap(tree, FabmapConfig.from_preset("tiny"))
    q = synthetic_bags(rng, 5, 40)
    idx = fm.index(train[:30])
    assert len(idx) == 30
    np.testing.assert_array_equal(fm.loglik_matrix(q, idx), fm.loglik_matrix(q, train[:30]))
    np.testing.assert_array_equal(fm.new_place_loglik(q, idx), fm.new_place_loglik(q, train[:30]))
    np.testing.assert_array_equal(SampledNewPlace(fm, q).add(idx).loglik, SampledNewPlace(fm, q).add(train[:30]).loglik)
    other = FabMap(tree, FabmapConfig.from_preset("tiny", model="naive"))
    with pytest.raises(ValueError, match="another FabMap"):
        other.loglik_matrix(q, idx)


@pytest.mark.slow
def test_chowliu_paper_scale_under_a_minute():
    """11,000 words from 2,800 images (the paper's vocabulary and repository) in < 60 s."""
    import time

    rng = np.random.default_rng(0)
    x = sp.random(2800, 11_000, density=300 / 11_000, format="csr", random_state=rng, dtype=np.float64)
    t = time.perf_counter()
    tree = ChowLiuTree.fit(x)
    assert time.perf_counter() - t < 60
    assert tree.edges().shape == (10_999, 2) and np.isfinite(tree.total_mi)


@pytest.mark.parametrize("sampled", [True, False])
def test_localize_equals_likelihoods_then_normalise(small_model, sampled):
    rng, train, tree = small_model
    fm = FabMap(tree, FabmapConfig.from_preset("tiny", smoothing=0.95))
    q = synthetic_bags(rng, 6, 40)
    places = train[:25]
    samples = train[25:60] if sampled else None
    ll = fm.loglik_matrix(q, places)
    new = fm.new_place_loglik(q, samples)
    x = np.concatenate([new[:, None], ll], axis=1)
    p = np.exp(x - x.max(1, keepdims=True))
    p = 0.95 * p / p.sum(1, keepdims=True) + 0.05 / 26
    np.testing.assert_allclose(fm.localize(q, places, samples), p, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(fm.localize(q, fm.index(places), None if samples is None else fm.index(samples)),
                               p, rtol=1e-10, atol=1e-14)


# ------------------------------------------------------------------ scoring
def _brute_log_odds(ll: np.ndarray, new: np.ndarray, w: int) -> tuple[np.ndarray, np.ndarray]:
    """Best location and its log posterior odds against every other hypothesis, one query at a
    time in extended precision-free log space (np.logaddexp.reduce over an explicit list)."""
    n = new.size
    best, odds = np.full(n, -1), np.full(n, -LOG_ODDS_LIMIT)
    for i in range(n):
        cand = list(range(max(0, i - w)))
        if not cand:
            continue
        j = max(cand, key=lambda c: (ll[i, c], -c))
        others = [ll[i, c] for c in cand if c != j] + [new[i]]
        best[i], odds[i] = j, ll[i, j] - np.logaddexp.reduce(others)
    return best, odds


def test_reduce_map_and_log_odds_equal_a_brute_force():
    rng = np.random.default_rng(4)
    n = 12
    ll = rng.normal(size=(n, n)) * 50 - 300  # posteriors far from 0.5
    ll[7, 2] = -np.inf  # an impossible location
    new = rng.normal(size=n) * 50 - 300
    for w in (0, 2):
        red = reduce_map(ll, w)
        odds = best_log_odds(red, new)
        bm, ref = _brute_log_odds(ll, new, w)
        np.testing.assert_array_equal(red.best_match, bm)
        np.testing.assert_allclose(odds, ref, rtol=1e-12)
        assert red.n_allowed.tolist() == [max(0, i - w) for i in range(n)]
        assert np.all(np.isfinite(odds))
    # odds agree with the conformance posterior where that is not saturated (smoothing off)
    post = sequential_posterior(ll / 100, new / 100, FabmapConfig(exclude_window=0, smoothing=1.0))
    ok = post.best_match >= 0
    p = post.best_prob[ok]
    np.testing.assert_allclose(post.score[ok], np.log(p / (1 - p)), rtol=1e-9)
    # every hypothesis impossible: the uniform fallback, finite
    dead = best_log_odds(reduce_map(np.full((4, 4), -np.inf), 0), np.full(4, -np.inf))
    assert dead[0] == -LOG_ODDS_LIMIT and dead[3] == pytest.approx(-np.log(3))
    with pytest.raises(ValueError, match="new_place_loglik"):
        best_log_odds(reduce_map(ll, 0), new[:3])


def test_saturated_posteriors_are_ranked_by_their_odds():
    """Posteriors of 1.0 in float64 are still ordered by their log odds. Query 2's
    hypothesis is wrong but less confident (odds e^800) than query 3's right one (e^900)."""
    n = 4
    ll = np.full((n, n), -2000.0)
    new = np.zeros(n)
    ll[3, 0] = 900.0  # right: (3, 0) is a true pair
    ll[2, 1] = 800.0  # wrong
    gt = np.array([[3, 0], [2, 0]])
    cfg = FabmapConfig(exclude_window=0, smoothing=0.99)
    post = sequential_posterior(ll, new, cfg)
    raw = sequential_posterior(ll, new, FabmapConfig(exclude_window=0, smoothing=1.0))
    assert raw.best_prob[2] == raw.best_prob[3] == 1.0  # saturated in float64
    assert post.score[3] == pytest.approx(900.0) and post.score[2] == pytest.approx(800.0)
    c = loop_closure_pr(post, gt)
    assert c.max_precision == 1.0 and c.recall_at_100 == 0.5 and c.tp_at_100 == 1 and c.fp_at_100 == 0
    # ranking by the smoothed probability instead orders them by route position (0.99 + 0.01/3
    # for query 2 > 0.99 + 0.01/4 for query 3), the wrong way round: the test above can fail
    assert precision_recall(post.best_prob, post.best_match, gt).recall_at_100 == 0.0


def test_metrics_do_not_depend_on_the_route_order():
    """Reordering the route's frames while keeping each query's likelihoods leaves every metric
    unchanged. Frames 0..9 are the map; queries 10..29 see only the map (likelihood 0 against
    other queries) and saturated posteriors, so a score that depended on the number of earlier
    frames (openFABMAP's smoothing) would rank them by position."""
    rng = np.random.default_rng(8)
    m, q = 10, 20
    n = m + q
    ll = np.full((n, n), -np.inf)
    truth = rng.integers(0, m, q)
    for k in range(q):
        ll[m + k, :m] = rng.normal(-900, 30, m)
        hit = truth[k] if rng.random() < 0.7 else (truth[k] + 1) % m
        ll[m + k, hit] = rng.normal(0, 30)  # saturated: e^~900 against the rest
    new = np.full(n, -800.0)
    strict = np.stack([m + np.arange(q), truth], 1)
    tolerant = np.concatenate([strict, np.stack([m + np.arange(q), (truth + 1) % m], 1)])

    def metrics(perm):
        """Route with the queries in order ``perm`` (map first, unchanged)."""
        order = np.r_[np.arange(m), m + perm]
        pos = np.empty(n, int)
        pos[order] = np.arange(n)
        ll_p, new_p = ll[np.ix_(order, order)], new[order]
        red = reduce_map(ll_p, 0)
        sp_, tp_ = pos[strict], pos[tolerant]
        ev = evaluate_loop_closures(best_log_odds(red, new_p), red.best_match, sp_, tp_, 0)
        smoothed = sequential_posterior(ll_p, new_p, FabmapConfig(exclude_window=0)).best_prob
        return ev.summary(), precision_recall(smoothed, red.best_match, sp_).metrics()

    base, base_smoothed = metrics(np.arange(q))
    changed = False
    for s in range(5):
        other, other_smoothed = metrics(np.random.default_rng(s).permutation(q))
        assert other == base
        changed |= other_smoothed != base_smoothed
    assert changed  # the smoothed probability is order-dependent, so the test has power


def test_hand_computed_six_hypotheses():
    """Six queries with hypotheses (2..7), hand-scored. Strict truth: (2,0), (4,1), (5,3), (6,2);
    tolerant adds (3,1) and (6,3) (neighbours of a true revisit), which makes the hypotheses of
    queries 3 and 6 correct. Query 7 has no true match (a false positive under both)."""
    score = np.array([0.0, 0.0, 9.0, 7.0, 7.0, 5.0, 3.0, 1.0])
    match = np.array([-1, -1, 0, 1, 1, 3, 3, 0])  # queries 2..7 have hypotheses
    strict = np.array([[2, 0], [4, 1], [5, 3], [6, 2]])
    tolerant = np.array([[2, 0], [4, 1], [5, 3], [6, 2], [3, 1], [6, 3]])
    ev = evaluate_loop_closures(score, match, strict, tolerant, exclude_window=1)
    assert isinstance(ev, LoopClosureMetrics)
    s, t = ev.strict, ev.tolerant
    # strict: sorted 9 (q2 T) | 7 (q3 F, q4 T tied) | 5 (q5 T) | 3 (q6 F) | 1 (q7 F); positives 2,4,5,6 -> 4
    assert s.n_positive == 4
    np.testing.assert_allclose(s.thresholds, [9, 7, 5, 3, 1])
    np.testing.assert_allclose(s.precision, [1, 2 / 3, 3 / 4, 3 / 5, 3 / 6])
    np.testing.assert_allclose(s.recall, [1 / 4, 2 / 4, 3 / 4, 3 / 4, 3 / 4])
    assert s.max_precision == 1.0
    assert s.average_precision == pytest.approx(1 / 4 * 1 + 1 / 4 * 2 / 3 + 1 / 4 * 3 / 4)
    assert (s.recall_at_100, s.tp_at_100, s.fp_at_100) == (0.25, 1, 0)
    assert (s.recall_at_99, s.tp_at_99, s.fp_at_99) == (0.25, 1, 0)
    # tolerant: q3 and q6 become true; positives 2,3,4,5,6 -> 5; only q7 (score 1) is false
    assert t.n_positive == 5
    np.testing.assert_allclose(t.precision, [1, 1, 1, 1, 5 / 6])
    np.testing.assert_allclose(t.recall, [1 / 5, 3 / 5, 4 / 5, 1, 1])
    assert t.max_precision == 1.0 and t.average_precision == pytest.approx(1.0)
    assert (t.recall_at_100, t.tp_at_100, t.fp_at_100) == (1.0, 5, 0)
    assert (t.recall_at_99, t.tp_at_99, t.fp_at_99) == (1.0, 5, 0)
    summ = ev.summary()
    assert tuple(summ) == METRIC_KEYS and summ[HEADLINE_METRIC] == pytest.approx(1.0)
    assert summ["fp_at_100"] == 0 and summ["tolerant_tp_at_99"] == 5 and summ["average_precision"] < 1
    assert ev.max_precision == 1.0 and ev.recall_at_100 == 0.25
    # the recall denominator respects the window: with w = 3 only (6, 2) is more than 3 frames apart
    assert evaluate_loop_closures(score, match, strict, tolerant, exclude_window=3).strict.n_positive == 1


def test_recall_at_99_differs_from_recall_at_100():
    """200 hypotheses, one false among the first 150: recall at 99 % precision reaches past it."""
    score = np.r_[0.0, 0.0, np.arange(200, 0, -1).astype(float)]
    match = np.r_[-1, -1, np.zeros(200, int)]
    truth = [(i, 0) for i in range(2, 202) if i != 60]
    c = precision_recall(score, match, np.array(truth))
    assert c.n_positive == 199
    assert c.recall_at_100 == pytest.approx(58 / 199) and (c.tp_at_100, c.fp_at_100) == (58, 0)
    # precision >= 0.99 with one FP holds up to 100 accepted, i.e. 99 TP; the last point is 199/200
    assert (c.tp_at_99, c.fp_at_99) == (199, 1) and c.recall_at_99 == 1.0


def test_pr_curve_matches_brute_force():
    rng = np.random.default_rng(0)
    n = 40
    best_match = np.array([-1] + [int(rng.integers(0, i)) for i in range(1, n)])
    score = np.round(rng.random(n), 1)  # many ties
    hits = [(i, int(best_match[i])) for i in range(1, n) if rng.random() < 0.5]
    misses = [(i, (int(best_match[i]) + 1) % i) for i in range(2, n) if rng.random() < 0.2]
    gt = np.unique(np.array(hits + misses, dtype=np.int64), axis=0)
    has = np.zeros(n, bool)
    has[gt[:, 0]] = True
    c = precision_recall(score, best_match, gt, has)
    pairs = {tuple(p) for p in gt.tolist()}
    for t, p, r in zip(c.thresholds, c.precision, c.recall, strict=True):
        acc = [i for i in range(n) if best_match[i] >= 0 and score[i] >= t]
        tp = sum((i, int(best_match[i])) in pairs for i in acc)
        assert p == pytest.approx(tp / len(acc)) and r == pytest.approx(tp / has.sum())
    assert c.max_precision == pytest.approx(max(p for p, r in zip(c.precision, c.recall, strict=True) if r > 0))


def test_evolution_settings_the_pipeline_cannot_honour_are_refused():
    FabmapConfig.from_preset("small").check_evolution_settings()
    for field, value in (("motion_model", True), ("new_place", "meanfield"), ("p_new", 0.5),
                         ("motion_bias", 0.7), ("smoothing", 1.0)):
        with pytest.raises(ValueError, match=field):
            FabmapConfig.from_preset("small", **{field: value}).check_evolution_settings()
        # a scenario (the pipeline) refuses it when it is configured, before any work
        from selfhelp_env.scenario import ScenarioConfig

        with pytest.raises(ValueError, match=field):
            ScenarioConfig.from_preset("tiny", **{f"fabmap__{field}": value})


def test_config_numbers_convert_exactly_or_are_refused():
    for field, bad in (("p_z_given_e", "0.7"), ("exclude_window", 2.0), ("smoothing", "1"), ("motion_model", "no")):
        with pytest.raises(ValueError, match=field):
            FabmapConfig(**{field: bad})
    assert type(FabmapConfig(p_z_given_e=np.float32(0.5)).p_z_given_e) is float
    assert FabmapConfig() == FabmapConfig.from_preset("small")  # defaults are the small preset
