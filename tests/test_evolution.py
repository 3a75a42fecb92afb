"""Algorithm 1 (sampling-set evolution) on small synthetic arrays: no rendering needed."""

from __future__ import annotations

import numpy as np
import pytest

from selfhelp_env.evolution import (
    REMOVAL_RULES,
    EvolutionArrays,
    EvolutionConfig,
    SamplingSetEvolution,
)
from selfhelp_env.fabmap import LoopClosureMetrics, logsumexp_rows
from selfhelp_env.topics.novelty import retrieval_distribution


@pytest.fixture(scope="module")
def arrays() -> EvolutionArrays:
    a = EvolutionArrays.synthetic(n_route=60, n_repository=80, n_sections=3, seed=3)
    # the "most_perplexing" rule needs the reverse matrix; any finite one will do here
    rev = np.ascontiguousarray(a.route_repo_log_perplexity.T) + 0.1
    return EvolutionArrays(**{**a.to_dict(), "exclude_window": int(a.exclude_window), "repo_route_log_perplexity": rev})


def _evo(arrays, **over) -> SamplingSetEvolution:
    # the per-word (1/perplexity) reading by default: its draws spread over the repository, which
    # exercises uniqueness, budgets and seeds better than a peaked multinomial
    return SamplingSetEvolution(arrays, EvolutionConfig.from_preset("tiny", **{"temperature": 1.0, **over}), rng=7)


def test_config_validation_names_the_field():
    with pytest.raises(ValueError, match="k_novel"):
        EvolutionConfig(k_novel=-1)
    with pytest.raises(ValueError, match="temperature"):
        EvolutionConfig(temperature=0.0)
    with pytest.raises(ValueError, match="removal"):
        EvolutionConfig(removal="smallest")
    with pytest.raises(ValueError, match="budget"):
        EvolutionConfig(budget=0)
    with pytest.raises(ValueError, match="nonsense"):
        EvolutionConfig.from_preset("tiny", nonsense=1)
    cfg = EvolutionConfig.from_preset("paper")
    assert (cfg.k_novel, cfg.n_samples, cfg.n_cycles) == (25, 50, 10)
    # numbers convert exactly or are refused
    for field, bad in (("temperature", "2"), ("k_novel", 2.0), ("n_samples", "50"), ("length_scaled", "yes")):
        with pytest.raises(ValueError, match=field):
            EvolutionConfig.from_preset("tiny", **{field: bad})
    assert type(EvolutionConfig(temperature=np.float32(2)).temperature) is float
    assert type(EvolutionConfig(k_novel=np.int64(3)).k_novel) is int
    assert EvolutionConfig() == EvolutionConfig.from_preset("small")  # defaults are the small preset


def test_arrays_validation(arrays):
    d = arrays.to_dict()
    bad = d["route_repo_loglik"].copy()
    bad[0, 0] = np.nan
    with pytest.raises(ValueError, match="route_repo_loglik"):
        EvolutionArrays(d["route_repo_log_perplexity"], bad, d["route_loc_loglik"], d["route_sections"], d["gt_pairs"])
    with pytest.raises(ValueError, match="route_loc_loglik"):
        EvolutionArrays(d["route_repo_log_perplexity"], d["route_repo_loglik"], d["route_loc_loglik"][:5],
                        d["route_sections"], d["gt_pairs"])
    with pytest.raises(ValueError, match="n_cycles"):
        SamplingSetEvolution(arrays, EvolutionConfig(n_cycles=arrays.n_sections + 1))
    back = EvolutionArrays.from_dict(arrays.to_dict())
    assert np.array_equal(back.route_loc_loglik, arrays.route_loc_loglik)
    assert back.repo_route_log_perplexity is not None


def test_reset_starts_from_one_repository_image(arrays):
    evo = _evo(arrays)
    ss = evo.sampling_set
    assert ss.shape == (1,) and 0 <= ss[0] < arrays.n_repository
    assert evo.cycle == 0 and not evo.done
    # redundancy is -perplexity against that one image
    assert np.allclose(evo.redundancy(), -np.exp(arrays.route_repo_log_perplexity[:, ss[0]]))


def test_one_cycle_adds_only_unique_new_repository_images(arrays):
    evo = _evo(arrays)
    before = evo.sampling_set
    res = evo.step(rng=11)
    after = evo.sampling_set
    assert res.added.size > 0
    assert np.unique(res.added).size == res.added.size  # unique
    assert not np.isin(res.added, before).any()  # not already in the set
    assert np.all((res.added >= 0) & (res.added < arrays.n_repository))
    assert np.array_equal(after, np.concatenate([before, res.added]))  # appended in order
    assert np.unique(after).size == after.size
    assert res.cycle == 0 and evo.cycle == 1
    # the queries were the k most novel images of section 0
    sec = evo.section_indices(0)
    assert np.all(np.isin(res.queries, sec)) and res.queries.size == 5
    r_sec = -np.exp(arrays.route_repo_log_perplexity[np.ix_(sec, before)].min(axis=1))
    assert res.query_redundancy.max() <= np.sort(r_sec)[4] + 1e-12


def test_same_seed_same_sampling_sets_and_metrics(arrays):
    config = EvolutionConfig.from_preset("tiny", length_scaled=False)  # stochastic retrieval
    runs = []
    for _ in range(2):
        evo = SamplingSetEvolution(arrays, config, rng=5)
        out = [(evo.sampling_set.copy(), None)]
        rng = np.random.default_rng(9)
        while not evo.done:
            r = evo.step(rng=rng)
            out.append((evo.sampling_set.copy(), r.metrics))
        runs.append(out)
    for (s1, m1), (s2, m2) in zip(*runs, strict=True):
        assert np.array_equal(s1, s2)
        if m1 is not None:
            assert m1.max_precision == m2.max_precision
            assert np.array_equal(m1.precision, m2.precision) and np.array_equal(m1.recall, m2.recall)
    other = SamplingSetEvolution(arrays, config, rng=5)
    other.run(rng=10)
    assert not np.array_equal(other.sampling_set, runs[0][-1][0])  # a different seed differs


@pytest.mark.parametrize("k,n", [(0, 10), (5, 0), (0, 0)])
def test_k_or_n_zero_leaves_the_sampling_set_unchanged(arrays, k, n):
    evo = _evo(arrays)
    before = evo.sampling_set
    m0 = evo.evaluate()
    res = evo.step(k=k, n=n, rng=1)
    assert np.array_equal(evo.sampling_set, before)
    assert res.added.size == 0 and res.removed.size == 0
    assert res.metrics.max_precision == m0.max_precision
    assert evo.cycle == 1  # the section was still observed


@pytest.mark.parametrize("rule", REMOVAL_RULES)
@pytest.mark.parametrize("budget", [1, 4, 12])
def test_budget_is_never_exceeded(arrays, rule, budget):
    evo = _evo(arrays, budget=budget, removal=rule, k_novel=8, n_samples=30)
    rng = np.random.default_rng(2)
    sizes = []
    while not evo.done:
        before = set(evo.sampling_set.tolist())
        r = evo.step(rng=rng)
        ss = evo.sampling_set
        sizes.append(ss.size)
        assert ss.size <= budget and np.unique(ss).size == ss.size
        assert set(ss.tolist()) == (before | set(r.added.tolist())) - set(r.removed.tolist())
        # the cached reductions follow the removals exactly
        assert np.allclose(evo.redundancy(), -np.exp(arrays.route_repo_log_perplexity[:, ss].min(axis=1)))
        assert np.allclose(evo.new_place_loglik(), logsumexp_rows(arrays.route_repo_loglik[:, ss]) - np.log(ss.size))
    assert max(sizes) == budget  # the budget was binding


@pytest.mark.parametrize("rule", REMOVAL_RULES)
def test_budget_drops_the_rules_first_candidates(arrays, rule):
    """Under a budget, improve() keeps SS ∪ new minus the first of removal_order(SS ∪ new)."""
    evo = _evo(arrays, budget=10, removal=rule, k_novel=8, n_samples=30)
    q, _ = evo.candidates()
    draws = evo.draw(q, 30, np.random.default_rng(4)).ravel()
    _, first = np.unique(draws, return_index=True)
    new = draws[np.sort(first)]
    new = new[~np.isin(new, evo.sampling_set)]
    cand = np.concatenate([evo.sampling_set, new])
    order = evo.removal_order(cand)
    assert np.array_equal(np.sort(order), np.arange(cand.size))  # a permutation
    drop = order[: cand.size - 10]
    expected = np.delete(cand, drop)
    added = evo.improve(q, 30, np.random.default_rng(4))
    assert np.array_equal(added, new)
    assert np.array_equal(evo.sampling_set, expected)
    assert set(evo.last_removed.tolist()) == set(cand[drop].tolist())
    if rule == "least_needed":
        need = evo.need(cand)
        assert need.sum() == pytest.approx(1.0) and np.all(np.diff(need[order]) >= 0)


def test_oldest_rule_is_first_in_first_out(arrays):
    evo = _evo(arrays, budget=6, removal="oldest", k_novel=8, n_samples=30)
    before = evo.sampling_set
    r = evo.step(rng=3)
    combined = np.concatenate([before, r.added])
    assert np.array_equal(evo.sampling_set, combined[-6:])


def test_metrics_are_finite_and_consistent(arrays):
    evo = _evo(arrays)
    for m in [evo.evaluate(), *[r.metrics for r in evo.run(rng=4)], evo.evaluate_sampling_set(np.arange(arrays.n_repository))]:
        for v in m.summary().values():
            assert np.isfinite(v)
        assert 0 <= m.max_precision <= 1 and 0 <= m.average_precision <= 1 and 0 <= m.recall_at_100 <= 1
        assert np.all(np.isfinite(m.precision)) and np.all(np.diff(m.recall) >= 0)
        assert np.all(np.diff(m.thresholds) < 0)
        assert np.all(np.isfinite(m.score)) and isinstance(m, LoopClosureMetrics)
        assert set(m.summary()) >= {"tolerant_average_precision", "recall_at_99", "tp_at_100", "fp_at_99"}
        assert m.tolerant.n_positive >= m.strict.n_positive  # the tolerant truth contains the strict one


def test_scores_match_a_direct_computation(arrays):
    """The loop's score is the log posterior odds of the best location against every other
    hypothesis under a uniform prior, computed here from scratch (mpmath-free: the synthetic
    likelihoods are small enough for exp after subtracting the maximum)."""
    evo = _evo(arrays)
    evo.step(rng=0)
    bm, odds = evo.scores()
    ss = evo.sampling_set
    n, w = arrays.n_route, arrays.exclude_window
    for i in range(n):
        allowed = np.arange(max(0, i - w))
        if allowed.size == 0:
            assert bm[i] == -1
            continue
        ll = arrays.route_loc_loglik[i, allowed]
        new = logsumexp_rows(arrays.route_repo_loglik[i, ss]) - np.log(ss.size)
        c = max(ll.max(), new)
        lik, new_lik = np.exp(ll - c), np.exp(new - c)
        j = int(np.argmax(lik))
        assert bm[i] == allowed[j]
        assert odds[i] == pytest.approx(np.log(lik[j] / (lik.sum() - lik[j] + new_lik)), rel=1e-9, abs=1e-9)


def test_huge_temperature_is_refused_or_stays_finite(arrays):
    """tau * N_q or tau * log perplexity overflowing to inf is refused, naming the
    field; a huge but representable tau gives a valid delta, never NaN or a negative index."""
    with pytest.raises(ValueError, match="temperature=1e\\+308"):
        EvolutionConfig(temperature=1e308)  # refused by the config itself, before any work
    big = np.ascontiguousarray(arrays.route_repo_log_perplexity) * 1e4  # arrays from elsewhere
    huge_lp = EvolutionArrays(**{**arrays.to_dict(), "exclude_window": 1, "route_repo_log_perplexity": big})
    with pytest.raises(ValueError, match="temperature.*log perplexities"):
        SamplingSetEvolution(huge_lp, EvolutionConfig.from_preset("tiny", temperature=1e305, length_scaled=False))
    long_docs = EvolutionArrays(**{**arrays.to_dict(), "exclude_window": 1,
                                   "route_lengths": np.full(arrays.n_route, 10_000)})
    with pytest.raises(ValueError, match="temperature.*N_q"):
        SamplingSetEvolution(long_docs, EvolutionConfig.from_preset("tiny", temperature=1e305, length_scaled=True))
    evo = _evo(arrays, temperature=1e300)
    q = np.arange(10)
    p = evo.retrieval_distribution(q)
    assert np.all(np.isfinite(p)) and np.allclose(p.sum(1), 1)
    d = evo.draw(q, 200, 0)
    assert d.min() >= 0 and d.max() < arrays.n_repository
    # a delta on each query's least perplexing image
    assert np.array_equal(d[:, 0], np.argmin(arrays.route_repo_log_perplexity[q], axis=1))
    res = evo.step(rng=1)
    assert res.added.min(initial=0) >= 0 and np.unique(evo.sampling_set).size == evo.sampling_set.size


def test_draws_follow_the_retrieval_multinomial(arrays):
    evo = _evo(arrays, temperature=3.0)
    q = np.array([0, 17])
    p = evo.retrieval_distribution(q)
    assert np.allclose(p.sum(axis=1), 1)
    assert np.allclose(p, retrieval_distribution(arrays.route_repo_log_perplexity[q], 3.0))
    d = evo.draw(q, 20000, np.random.default_rng(1))
    for row in range(2):
        freq = np.bincount(d[row], minlength=arrays.n_repository) / d.shape[1]
        assert np.abs(freq - p[row]).max() < 0.02
    # a peaked multinomial (high temperature) gives fewer unique draws than a flat one
    flat = _evo(arrays, temperature=0.01).draw(q, 50, 1)
    peaked = _evo(arrays, temperature=50.0).draw(q, 50, 1)
    assert np.unique(flat).size > np.unique(peaked).size


def test_controls_whole_repository_and_random_set(arrays):
    evo = _evo(arrays)
    whole = evo.evaluate_sampling_set(np.arange(arrays.n_repository))
    assert whole.sampling_set_size == arrays.n_repository
    evo.reset(initial=np.arange(arrays.n_repository))
    assert evo.evaluate().max_precision == whole.max_precision
    with pytest.raises(ValueError, match="indices"):
        evo.evaluate_sampling_set([arrays.n_repository])
    with pytest.raises(ValueError, match="queries"):
        evo.step(queries=[arrays.n_route + 3], rng=0)


def test_step_after_the_last_cycle_raises(arrays):
    evo = _evo(arrays)
    evo.run(rng=0)
    assert evo.done
    with pytest.raises(ValueError, match="cycles are done"):
        evo.step(rng=0)


def test_agrees_with_the_fabmap_stage(arrays):
    """The running reductions give the FAB-MAP stage's sequential_posterior (uniform prior, same
    window) and its loop_closure_pr on the same likelihoods."""
    from selfhelp_env import fabmap as fm

    evo = _evo(arrays)
    evo.step(rng=0)
    cfg = fm.FabmapConfig.from_preset("tiny", exclude_window=arrays.exclude_window)
    post = fm.sequential_posterior(arrays.route_loc_loglik, evo.new_place_loglik(), cfg)
    bm, odds = evo.scores()
    assert np.array_equal(post.best_match, bm)
    np.testing.assert_allclose(post.score, odds, rtol=1e-12)
    ref = fm.loop_closure_pr(post, arrays.gt_pairs)
    m = evo.evaluate()
    assert m.strict.metrics() == ref.metrics()
    tol = fm.loop_closure_pr(post, arrays.tolerant_pairs)
    assert m.tolerant.metrics() == tol.metrics()


def test_length_scaled_temperature_is_the_literal_eq6(arrays):
    evo = _evo(arrays, length_scaled=True, temperature=1.0)
    q = np.array([3, 4])
    p = evo.retrieval_distribution(q)
    n_q = arrays.route_lengths[q].astype(float)
    # p_j ∝ P(d_q|d_j) = exp(-N_q * log_perplexity)
    ref = np.exp(-n_q[:, None] * arrays.route_repo_log_perplexity[q])
    assert np.allclose(p, ref / ref.sum(1, keepdims=True))
    assert np.unique(evo.draw(q, 50, 0)).size < np.unique(_evo(arrays, temperature=1.0).draw(q, 50, 0)).size
    no_len = EvolutionArrays(**{**arrays.to_dict(), "exclude_window": 1, "route_lengths": None})
    with pytest.raises(ValueError, match="route_lengths"):
        SamplingSetEvolution(no_len, EvolutionConfig(n_cycles=1, length_scaled=True))


def test_observe_and_metrics_dict(arrays):
    evo = _evo(arrays)
    idx, r = evo.observe()
    assert np.array_equal(idx, evo.section_indices(0)) and r.shape == idx.shape
    q, rq = evo.candidates(3)
    assert np.allclose(np.sort(r)[:3], rq) and evo.cycle == 0
    d = evo.evaluate().as_dict()
    assert {"max_precision", "average_precision", "recall_at_100", "precision", "recall", "tolerant_recall"} <= set(d)


def test_tolerant_pairs_default_and_round_trip(arrays):
    d = arrays.to_dict()
    assert np.array_equal(EvolutionArrays.from_dict(d).tolerant_pairs, arrays.tolerant_pairs)
    strict_only = EvolutionArrays(**{**d, "exclude_window": 1, "tolerant_pairs": None})
    assert np.array_equal(strict_only.tolerant_pairs, strict_only.gt_pairs)
    m = SamplingSetEvolution(strict_only, EvolutionConfig.from_preset("tiny", length_scaled=False), rng=0).evaluate()
    assert m.strict.metrics() == m.tolerant.metrics()
    # an old bundle with a "smoothing" entry still loads
    assert EvolutionArrays.from_dict({**d, "smoothing": np.float64(0.99)}).n_route == arrays.n_route
    with pytest.raises(ValueError, match="tolerant_pairs"):
        EvolutionArrays(**{**d, "exclude_window": 1, "tolerant_pairs": np.array([[0, 5]])})


def test_get_and_set_state_round_trip(arrays):
    evo = _evo(arrays)
    evo.step(rng=0)
    ss, cycle = evo.get_state()
    nxt = evo.step(rng=5)
    other = _evo(arrays)
    other.set_state(ss, cycle)
    assert np.array_equal(other.sampling_set, ss) and other.cycle == cycle
    again = other.step(rng=5)
    assert np.array_equal(again.added, nxt.added) and again.metrics.max_precision == nxt.metrics.max_precision
    with pytest.raises(ValueError, match="duplicates"):
        other.set_state([1, 1], 0)


def test_preset_temperature_is_the_calibrated_one():
    """The presets' tau is the one results/calibration/retrieval.json chose by its criterion."""
    import json
    from pathlib import Path

    from selfhelp_env.evolution import RETRIEVAL_TEMPERATURE

    cal = json.loads((Path(__file__).resolve().parents[1] / "results" / "calibration" / "retrieval.json").read_text())
    spreads = [r["iqr"] for r in cal["per_tau"]]
    assert cal["chosen_tau"] == cal["per_tau"][spreads.index(max(spreads))]["tau"]  # the criterion's choice
    assert RETRIEVAL_TEMPERATURE == pytest.approx(cal["chosen_tau"], rel=1e-9)
    for preset in ("paper", "small", "tiny"):
        cfg = EvolutionConfig.from_preset(preset)
        assert cfg.temperature == RETRIEVAL_TEMPERATURE and cfg.length_scaled is False


def test_equations_table_resolves():
    """docs/EQUATIONS.md: every function it names imports and every test it names exists."""
    import importlib
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    rows = [r for r in (root / "docs" / "EQUATIONS.md").read_text().splitlines() if r.startswith("| ") and "::" in r]
    assert len(rows) >= 20
    eqs = set()
    for row in rows:
        eqs.add(row[2:].split()[0])
        func = re.findall(r"`(selfhelp_env\.[\w.]+)`", row)[0]  # the first named function is the home
        test_file, test_name = re.findall(r"`(tests/[\w/.]+)::(\w+)`", row)[-1]
        parts = func.split(".")
        for k in range(len(parts), 0, -1):  # longest importable module prefix, then attributes
            try:
                obj = importlib.import_module(".".join(parts[:k]))
            except ImportError:
                continue
            for attr in parts[k:]:
                obj = getattr(obj, attr)
            break
        else:
            raise AssertionError(f"{func} does not import")
        assert callable(obj), func
        assert re.search(rf"^def {test_name}\(", (root / test_file).read_text(), re.M), f"{test_file}::{test_name}"
    assert {str(i) for i in range(1, 14)} <= eqs  # every numbered equation of the paper
