"""The repository-size sweep (experiment/size_sweep.py) on the tiny scenario."""

from __future__ import annotations

import json

import numpy as np
import pytest

from selfhelp_env.envs.journey_env import BUDGETS
from selfhelp_env.experiment import reproduce, runs, size_sweep


@pytest.fixture(scope="module")
def sweep(tiny_scenario):
    """Three stand-in seeds (random streams of the one tiny journey), at 40, 80 and all 120 images."""
    keys = runs.metric_keys(runs.evaluator(tiny_scenario).evaluate_sampling_set(np.arange(5)).summary())
    kinds = size_sweep.training_kinds(tiny_scenario.config.world)
    points = [size_sweep.sweep_scenario(tiny_scenario, s, keys, (40, 80, 120), kinds, repeats=2) for s in range(3)]
    return keys, points


def test_subsets_are_nested_seeded_and_refuse_a_size_beyond_the_repository():
    a = size_sweep.repository_subsets(100, (10, 40, 100))
    assert all(np.all(np.diff(x) > 0) for x in a.values())
    assert set(a[10]) <= set(a[40]) <= set(a[100]) and a[100].tolist() == list(range(100))
    assert all(np.array_equal(a[n], b) for n, b in size_sweep.repository_subsets(100, (10, 40, 100)).items())
    assert not np.array_equal(a[10], np.arange(10))  # a draw, not the first images
    with pytest.raises(ValueError, match=r"^repository_sizes holds 101, larger than the repository \(100 images\)"):
        size_sweep.repository_subsets(100, (10, 101))


@pytest.mark.parametrize("bad, message", [
    ("5000", "holds one size"), ("2000,x", "is not a list of repository sizes"), ([1, 10], ">= 2"),
    ([10, 10], "holds one size"),
])
def test_sizes_are_checked(bad, message):
    with pytest.raises(ValueError, match=message):
        size_sweep.check_sizes("--repository-sizes", bad)
    assert size_sweep.check_sizes("x", "20_000, 2000,5000") == (2000, 5000, 20000)


def test_the_budget_follows_its_rule_on_the_subset(tiny_scenario):
    kinds = np.asarray(tiny_scenario.repository.kinds).astype(str)
    train = size_sweep.training_kinds(tiny_scenario.config.world)
    full = size_sweep.repository_subsets(kinds.size, (40, kinds.size))
    # the whole repository gives the preset's budget, measured by the same rule on the layouts
    assert size_sweep.subset_budget(kinds, train, full[kinds.size]) == BUDGETS["recurring"]["scenario"]["tiny"]
    sub = full[40]
    sizes = [int(np.isin(kinds[sub], list(k)).sum()) for k in train]
    assert size_sweep.subset_budget(kinds, train, sub) == min(max(int(np.floor(np.median(sizes) + 0.5)), 2), 4)


def test_at_the_full_repository_a_point_is_the_experiments_budgeted_run(tiny_scenario, sweep):
    keys, points = sweep
    budget = points[0][-1].budget
    for s, journey in enumerate(points):
        assert [p.n_repository for p in journey] == [40, 80, 120]
        run = reproduce.run_seed(tiny_scenario, s, random_repeats=2, budget=budget)
        full = journey[-1]
        assert full.final_size == run.budgeted.evolved.sizes[-1] <= budget
        assert np.array_equal(full.budgeted, run.budgeted.evolved.vector(keys))
        assert np.array_equal(full.random_set, run.budgeted.random_set.mean(0))
        assert run.budgeted.oracle_set is not None and np.array_equal(full.oracle, run.budgeted.oracle_set.mean(0))
        assert all(p.final_size <= p.budget for p in journey)


def test_the_summary_pairs_the_journeys_and_reports_the_trend(sweep):
    keys, points = sweep
    out = json.loads(json.dumps(size_sweep.summarise(points, keys)))
    assert out["metric"] == keys[0] == runs.HEADLINE_METRIC
    rows = out["sizes"]
    assert [r["n_repository"] for r in rows] == [40, 80, 120]
    for i, r in enumerate(rows):
        gap = r["oracle_minus_budgeted"]
        want = [float(j[i].oracle[0] - j[i].budgeted[0]) for j in points]
        assert gap["per_seed"] == pytest.approx(want, abs=0) and gap["mean"] == pytest.approx(np.mean(want))
        assert set(gap) >= {"mean", "ci_low", "ci_high", "verdict", "effect"} and r["budget"] >= 1
        assert r["budgeted_minus_random_set"]["n_seeds"] == 3
    trend = out["trend"]
    assert trend["per_seed"] == pytest.approx(np.subtract(rows[-1]["oracle_minus_budgeted"]["per_seed"],
                                                          rows[0]["oracle_minus_budgeted"]["per_seed"]).tolist())
    assert "120 images minus the same at 40 images" in trend["meaning"]
