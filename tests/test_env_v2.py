"""SelfHelp/SamplingSet-v2: registration and checkers in both action modes, the missing-pool error,
online per-section scoring against an independent computation, the budget and its rule, drops,
the retrieval exponent, the privileged lookahead, bad inputs, determinism, and headless rollouts
of every reference policy.

Journeys come from the synthetic source (no rendering); the real tiny scenario comes from the
session fixture ``tiny_scenario`` (one build per test run)."""

from __future__ import annotations

import pickle
import time

import gymnasium as gym
import numpy as np
import pytest

import selfhelp_env  # noqa: F401  (registers the envs)
from selfhelp_env.envs.journey_env import BUDGETS as JOURNEY_BUDGETS
from selfhelp_env.envs.journey_env import MAX_EPISODE_STEPS as JOURNEY_STEPS
from selfhelp_env.envs.journey_env import (
    TAU_FACTORS,
    VERSION_KWARGS,
    JourneyEnv,
    budget_rule,
)
from selfhelp_env.world import WorldConfig

TORCH_WORKER = pytest.mark.xdist_group("torch")
ENV_ID = "SelfHelp/SamplingSet-v2"
SYN = dict(preset="tiny", source="synthetic", scenario_seeds="0-3")
BUDGETS = JOURNEY_BUDGETS["recurring"]
MAX_EPISODE_STEPS = JOURNEY_STEPS[ENV_ID]


def SamplingSetV2Env(**kw) -> JourneyEnv:
    """The env class with SamplingSet-v2's registered keyword arguments."""
    return JourneyEnv(**{**VERSION_KWARGS[ENV_ID], **kw})


# the function stands in for the class in tests that take one, so it carries check_arguments too
SamplingSetV2Env.check_arguments = lambda **kw: JourneyEnv.check_arguments(**{**VERSION_KWARGS[ENV_ID], **kw})  # type: ignore[attr-defined]


def make(**kw) -> JourneyEnv:
    env = gym.make(ENV_ID, **{**SYN, **kw}).unwrapped
    assert isinstance(env, JourneyEnv)
    return env


def episode(env, seed=0, rng=0, options=None, policy="random"):
    obs, info = env.reset(seed=seed, options=options)
    out = [(obs, 0.0, info)]
    r = np.random.default_rng(rng)
    done = False
    while not done:
        a = env.paper_action() if policy == "paper" else r.integers(0, env.action_space.nvec)
        obs, rew, term, trunc, info = env.step(a)
        out.append((obs, rew, info))
        done = term or trunc
    return out


@pytest.fixture(scope="module")
def real_kw(tiny_scenario, tiny_cache):
    """The real tiny scenario (conftest's, seed 0) as a pool of one journey (its pool entry is made
    from the cached scenario, without rendering)."""
    from selfhelp_env.scenario import ScenarioPool

    ScenarioPool("tiny", [0], cache=tiny_cache)
    return dict(preset="tiny", source="scenario", scenario_seeds=[0], cache_dir=tiny_cache)


def test_registration_has_the_episode_length():
    spec = gym.spec(ENV_ID)
    assert spec.entry_point == "selfhelp_env.envs.journey_env:JourneyEnv"
    assert spec.kwargs == VERSION_KWARGS[ENV_ID]
    assert spec.max_episode_steps == MAX_EPISODE_STEPS == 19
    env = gym.make(ENV_ID, **SYN)
    assert env.unwrapped.n_steps == 19  # synthetic journeys have 20 sections
    steps = sum(1 for _ in episode(env.unwrapped)) - 1
    assert steps == 19
    with pytest.raises(ValueError, match="n_steps=20"):
        make(n_steps=20)


@TORCH_WORKER
@pytest.mark.parametrize("mode", ["counts", "select"])
def test_checkers_on_synthetic_journeys(mode):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    check_env(gym.make(ENV_ID, **SYN, action_mode=mode).unwrapped)
    sb3_check_env(gym.make(ENV_ID, **SYN, action_mode=mode).unwrapped, warn=True)


@TORCH_WORKER
@pytest.mark.parametrize("mode", ["counts", "select"])
def test_checkers_on_the_real_tiny_scenario(real_kw, mode):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(ENV_ID, action_mode=mode, **real_kw).unwrapped
    assert env.n_steps == WorldConfig.from_preset("tiny").n_sections - 1  # one step per section after the first
    check_env(env)
    sb3_check_env(gym.make(ENV_ID, action_mode=mode, **real_kw).unwrapped, warn=True)


def test_a_missing_pool_is_an_error_naming_the_build_command(tmp_path):
    import selfhelp_env.scenario  # noqa: F401  (imports are not what is timed)
    from selfhelp_env.envs._journeys import MissingPoolError

    root = tmp_path / "empty cache"
    t = time.perf_counter()
    with pytest.raises(MissingPoolError) as err:
        gym.make(ENV_ID, preset="tiny", scenario_seeds=[3, 5], cache_dir=root)
    assert time.perf_counter() - t < 1.0
    msg = str(err.value)
    assert f"selfhelp build --preset tiny --seeds 3,5 --cache-dir '{root}'" in msg and "build=True" in msg
    assert isinstance(err.value, FileNotFoundError)
    assert not root.exists() or not [p for p in root.rglob("*") if p.is_file()]  # nothing was built or written
    with pytest.raises(MissingPoolError, match=r"--seeds train "):
        gym.make(ENV_ID, preset="tiny", scenario_seeds="train", cache_dir=root)


@pytest.mark.tiny_scenario
def test_build_on_request(request, tiny_cache):
    request.getfixturevalue("tiny_scenario")  # its scenario is cached: the pool entry builds without rendering
    env = gym.make(ENV_ID, preset="tiny", scenario_seeds=[0], cache_dir=tiny_cache, build=True).unwrapped
    _, info = env.reset(seed=0)
    assert info["scenario_seed"] == 0 and env.entry.seed == 0


def test_action_masks_before_reset_is_a_clear_error():
    env = make()
    with pytest.raises(RuntimeError, match=r"call reset\(\) first"):
        env.action_masks()
    with pytest.raises(RuntimeError, match=r"reset\(\) before step"):
        env.step(env.paper_action())


def _independent_metric(score, best_match, pairs, positives, queries):
    """Tolerant AP of the hypotheses of ``queries`` (no shared code with the env's scoring)."""
    pairs = {tuple(p) for p in np.asarray(pairs).tolist()}
    q = [i for i in queries if best_match[i] >= 0]
    q.sort(key=lambda i: -score[i])
    n_pos = int(sum(positives[i] for i in queries))
    if n_pos == 0:
        return 0.0
    tp, ap, last_r = 0, 0.0, 0.0
    for rank, i in enumerate(q, 1):
        tp += (i, int(best_match[i])) in pairs
        r = tp / n_pos
        ap += (r - last_r) * tp / rank
        last_r = r
    return ap


@pytest.mark.parametrize("mode", ["counts", "select"])
def test_online_scoring(mode):
    """Each step's reward is 100 x the section's tolerant AP with the set held while driving it,
    minus the cost; the journey metric is the AP over every driven query as it was scored."""
    from selfhelp_env.fabmap.evaluate import has_true_match

    env = make(action_mode=mode, n_steps=6)
    obs, info = env.reset(seed=3)
    a = env.entry.arrays
    positives = has_true_match(a.n_route, a.tolerant_pairs, a.exclude_window)
    sec = [np.flatnonzero(a.route_sections == s) for s in range(a.n_sections)]
    scores = np.full(a.n_route, -np.inf)
    bm, odds = env.evolution.scores()
    scores[sec[0]] = odds[sec[0]]
    assert info["section_tolerant_average_precision"] == pytest.approx(
        _independent_metric(scores, bm, a.tolerant_pairs, positives, sec[0]), abs=1e-12)
    rng = np.random.default_rng(1)
    for t in range(1, env.n_steps + 1):
        _, r, term, _, info = env.step(rng.integers(0, env.action_space.nvec))
        _, odds = env.evolution.scores()  # the set held now drove section t
        scores[sec[t]] = odds[sec[t]]
        ap = _independent_metric(scores, bm, a.tolerant_pairs, positives, sec[t])
        assert info["section_tolerant_average_precision"] == pytest.approx(ap, abs=1e-12)
        assert r == pytest.approx(100 * ap - env.sample_cost * info["n_added"], abs=1e-9)
        assert info["reward_metric"] == pytest.approx(100 * ap) and np.isfinite(r)
    assert term
    driven = np.concatenate(sec[: env.n_steps + 1])
    journey = _independent_metric(scores, bm, a.tolerant_pairs, positives, driven)
    assert info["journey_tolerant_average_precision"] == pytest.approx(journey, abs=1e-12)
    # not the offline evaluation of the final set: earlier sections keep the scores they got
    final = env.evolution.evaluate_sampling_set(env.evolution.sampling_set)
    rescored = _independent_metric(final.score, bm, a.tolerant_pairs, positives, driven)
    assert rescored != pytest.approx(journey, abs=1e-9)


def test_a_section_without_loop_closures_scores_zero(monkeypatch):
    import dataclasses

    from selfhelp_env.envs import _journeys

    # a synthetic journey whose section 1 holds no query with a true match
    entry = _journeys.synthetic_journey("tiny", 5)
    a = entry.arrays
    sec = a.route_sections
    arrays = dataclasses.replace(a, tolerant_pairs=a.tolerant_pairs[sec[a.tolerant_pairs[:, 0]] != 1],
                                 gt_pairs=a.gt_pairs[sec[a.gt_pairs[:, 0]] != 1])
    monkeypatch.setitem(_journeys._ENTRIES, ("synthetic", "tiny", 5, None, "recurring"), dataclasses.replace(entry, arrays=arrays))
    env = gym.make(ENV_ID, preset="tiny", source="synthetic", scenario_seeds=[5]).unwrapped
    steps = episode(env, seed=0, policy="paper")
    empty = [(r, i) for _, r, i in steps[1:] if i["section_positives"] == 0]
    assert len(empty) == 1 and all(i["section_positives"] > 0 for _, _, i in steps[2:])
    for r, i in empty:
        assert i["section_tolerant_average_precision"] == 0.0 and i["reward_metric"] == 0.0
        assert r == pytest.approx(-env.sample_cost * i["n_added"])
    for o, r, _ in steps:
        assert np.isfinite(r) and all(np.all(np.isfinite(v)) for v in o.values())
        assert env.observation_space.contains(o)


def test_budget_rule():
    assert budget_rule([10, 30, 20], 400) == 20  # median, inside 5-10 % of 400
    assert budget_rule([10, 11], 400) == 20  # clipped up to 5 %
    assert budget_rule([100, 90], 400) == 40  # clipped down to 10 %
    assert budget_rule([25, 26], 1000) == 50 and budget_rule([60, 61], 1000) == 61  # halves round up
    with pytest.raises(ValueError, match="oracle_sizes"):
        budget_rule([], 100)


def test_synthetic_budget_table_is_the_rule_on_training_journeys():
    from selfhelp_env.agents.budget import measure_budget_v2 as measure_budget

    res = measure_budget("tiny", "train", source="synthetic")
    assert res["budget"] == BUDGETS["synthetic"]["tiny"] == make().budget
    assert res["budget"] == budget_rule(list(res["oracle_sizes"].values()), res["n_repository"])
    assert 0.05 * res["n_repository"] <= res["budget"] <= 0.10 * res["n_repository"]
    with pytest.raises(ValueError, match=r"seeds \[1000\] outside the training split"):
        measure_budget("tiny", [0, 1000], source="synthetic")


def test_journeys_budget_table_is_the_rule_and_the_layouts_give_the_pool_numbers(real_kw):
    from selfhelp_env.agents.budget import layout_oracle_sizes
    from selfhelp_env.agents.budget import measure_budget_v2 as measure_budget
    from selfhelp_env.scenario import ScenarioPool

    entry = ScenarioPool("tiny", [0], cache=real_kw["cache_dir"]).get(0)
    sizes, d = layout_oracle_sizes("tiny", (0,))
    assert sizes == {0: len(entry.oracle_indices())} and d == entry.arrays.n_repository
    res = measure_budget("tiny", "train", source="layouts")
    assert res["budget"] == BUDGETS["scenario"]["tiny"] == budget_rule(list(res["oracle_sizes"].values()), d)


@pytest.mark.parametrize("mode", ["counts", "select"])
def test_warm_start_budget_and_cost(mode):
    env = make(action_mode=mode)
    steps = episode(env, seed=2, rng=4, policy="paper")
    infos = [i for _, _, i in steps]
    assert infos[0]["sampling_set_size"] == env.warm_start == env.budget // 2
    assert all(i["sampling_set_size"] <= env.budget for i in infos)
    assert any(i["removed"] for i in infos)  # the paper policy fills the budget; the rule trims
    assert env.sample_cost == pytest.approx(1.0 / env.budget)
    assert all(i["reward_cost"] == pytest.approx(env.sample_cost * i["n_added"]) for i in infos[1:])
    # the warm start is drawn from the env's np_random: other seeds, other sets
    sets = {tuple(np.sort(env.reset(seed=s, options={"scenario_seed": 0})[0]["sampling_set_topics"]))
            for s in range(4)}
    assert len(sets) == 4


@pytest.mark.parametrize("mode", ["counts", "select"])
def test_drops_are_obeyed_and_not_drawn_back(mode):
    env = make(action_mode=mode)
    env.reset(seed=0)
    slots = env._slots.copy()
    assert slots.size == env.n_drop_slots
    a = env.paper_action(n_drop=2)
    _, _, _, _, info = env.step(a)
    assert info["dropped"] == tuple(slots[:2].tolist())
    assert not set(info["added"]) & set(info["dropped"])
    assert not np.isin(slots[:2], env.evolution.sampling_set).any()


def test_dropping_every_image_keeps_one():
    env = make(action_mode="select", warm_start=2, n_drop_slots=4)
    env.reset(seed=0)
    a = np.zeros(env.action_space.shape, dtype=np.int64)
    a[env.n_candidates: env.n_candidates + env.n_drop_slots] = 1  # drop both images, query nothing
    _, _, _, _, info = env.step(a)
    assert len(info["dropped"]) == 1 and info["sampling_set_size"] == 1 and info["ignored"] == 3
    masks = env.action_masks()
    assert masks.dtype == bool and masks.size == int(env.action_space.nvec.sum())


def test_the_retrieval_exponent_is_an_action():
    added = {}
    for level in (0, len(TAU_FACTORS) - 1):
        env = make(budget=200, warm_start=1)
        env.reset(seed=5, options={"scenario_seed": 1})
        _, _, _, _, info = env.step(env.paper_action(k=10, n=20, tau_level=level))
        assert info["temperature"] == pytest.approx(env.temperature * TAU_FACTORS[level])
        added[level] = info["n_added"]
    assert added[0] > added[len(TAU_FACTORS) - 1]  # a flatter multinomial gives more distinct images


def test_length_scaled_is_the_literal_eq6():
    env = make(length_scaled=True, budget=200, warm_start=1)
    assert env.temperature == 1.0 and env.evolution_config.length_scaled
    env.reset(seed=5, options={"scenario_seed": 1})
    _, _, _, _, info = env.step(env.paper_action(k=10, n=20))
    plain = make(budget=200, warm_start=1)
    plain.reset(seed=5, options={"scenario_seed": 1})
    _, _, _, _, other = plain.step(plain.paper_action(k=10, n=20))
    assert info["n_added"] <= 10 < other["n_added"]  # tau N_q: about one distinct image per query
    with pytest.raises(TypeError):
        make(per_word=True)
    with pytest.raises(ValueError, match=r"unknown SamplingSet argument\(s\) \['per_word'\]"):
        SamplingSetV2Env.check_arguments(per_word=True)


def test_lookahead_is_exact_and_changes_nothing():
    env = make(action_mode="select")
    env.reset(seed=4)
    rng = np.random.default_rng(0)
    for _ in range(3):
        acts = [rng.integers(0, env.action_space.nvec) for _ in range(4)]
        before = (env.evolution.sampling_set.copy(), env._obs(), env.np_random.bit_generator.state)
        plan = env.lookahead(acts)
        first = env.lookahead(acts[0])
        after = (env.evolution.sampling_set, env._obs(), env.np_random.bit_generator.state)
        assert np.array_equal(before[0], after[0]) and before[2] == after[2]
        assert all(np.array_equal(before[1][k], after[1][k]) for k in before[1])
        rewards = [env.step(a)[1] for a in acts]
        assert rewards[0] == first  # the one-step lookahead is the step's reward
        assert sum(rewards) == pytest.approx(plan, abs=1e-12)  # the plan's value is the steps' return
    with pytest.raises(RuntimeError, match="lookahead"):
        make().lookahead(np.zeros(4, dtype=np.int64))


@pytest.mark.parametrize(
    "kw,match",
    [
        ({"budget": 0}, "budget=0"),
        ({"budget": 2.5}, "budget=2.5"),
        ({"warm_start": 30}, "warm_start=30"),
        ({"n_steps": 0}, "n_steps=0"),
        ({"sample_cost": float("nan")}, "sample_cost=nan"),
        ({"sample_cost": 1e308}, r"sample_cost=1e\+308"),
        ({"temperature": "2"}, "temperature='2'"),
        ({"tau_factors": (0.5, 2.0)}, "must be increasing and hold 1"),
        ({"tau_factors": 3}, "tau_factors=3"),
        ({"reward": "precision"}, "reward='precision'"),
        ({"action_mode": "pick"}, "action_mode='pick'"),
        ({"removal": "newest"}, "removal='newest'"),
        ({"source": "folder"}, "source='folder'"),
        ({"render_mode": "human"}, "render_mode='human'"),
        ({"max_samples": 10**9}, "max_samples=1000000000"),
        ({"n_candidates": 10**9}, "n_candidates=1000000000"),
        ({"n_drop_slots": 10**9}, "n_drop_slots=1000000000"),
        ({"tau_factors": [1.0, 1e308]}, "tau_factors entry=1e\\+308"),
        ({"tau_factors": [1.0] + [float(2 + i) for i in range(20)]}, "tau_factors has 21 levels"),
        ({"temperature": 1e9}, "temperature=1000000000"),
        ({"scenario_seeds": "train-ish"}, "scenario_seeds=.train-ish."),
        ({"build": "yes"}, "build='yes'"),
        ({"n_drop_slots": 0}, "n_drop_slots=0"),
    ],
)
def test_bad_arguments_raise(kw, match):
    with pytest.raises(ValueError, match=match):
        SamplingSetV2Env(**{**SYN, **kw})
    if "source" not in kw:
        with pytest.raises(ValueError, match=match):
            SamplingSetV2Env.check_arguments(**{**SYN, **kw})


@pytest.mark.parametrize(
    "options,match",
    [
        ("x", "options='x' must be a dict"),
        ({"seed": 3}, r"options \['seed'\] are not understood"),
        ({"scenario_seed": 9}, r"scenario_seed=9 is not in the pool; allowed: \[0, 1, 2, 3\]"),
        ({"scenario_seed": 1.0}, "scenario_seed=1.0"),
        ({"initial_sampling_set": [1.5]}, "initial_sampling_set"),
        ({"initial_sampling_set": [9999]}, "repository indices 0..270"),
        ({"initial_sampling_set": list(range(30))}, "budget allows 24"),
    ],
)
def test_bad_reset_options_raise(options, match):
    with pytest.raises(ValueError, match=match):
        make().reset(seed=0, options=options)


@pytest.mark.parametrize("mode", ["counts", "select"])
def test_invalid_actions_raise(mode):
    env = make(action_mode=mode)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3, dtype=np.int64))
    bad = np.zeros(env.action_space.shape, dtype=np.int64)
    bad[-1] = len(TAU_FACTORS)
    with pytest.raises(ValueError, match=rf"action\[{bad.size - 1}\]={len(TAU_FACTORS)} is out of range"):
        env.step(bad)


def test_same_seed_same_episode_and_pickle():
    a = episode(make(action_mode="select"), seed=11, rng=3)
    b = episode(make(action_mode="select"), seed=11, rng=3)
    assert [r for _, r, _ in a] == [r for _, r, _ in b]
    assert [i["added"] for _, _, i in a] == [i["added"] for _, _, i in b]
    for (oa, _, _), (ob, _, _) in zip(a, b, strict=True):
        assert all(np.array_equal(oa[k], ob[k]) for k in oa)
    c = episode(make(action_mode="select"), seed=12, rng=3)
    assert [i["added"] for _, _, i in c] != [i["added"] for _, _, i in a]
    env = make()
    env.reset(seed=5)
    env.step(env.paper_action())
    clone = pickle.loads(pickle.dumps(env))
    o1, r1, *_, i1 = env.step(env.paper_action(n_drop=1))
    o2, r2, *_, i2 = clone.step(clone.paper_action(n_drop=1))
    assert i1 == i2 and r1 == r2 and all(np.array_equal(o1[k], o2[k]) for k in o1)


def test_observation_is_what_the_robot_has_seen(monkeypatch):
    """A journey that differs only after section 0 gives the same first observation (no look at the
    route ahead), and the observation names no journey."""
    import dataclasses

    from selfhelp_env.envs import _journeys

    e = _journeys.synthetic_journey("tiny", 0)
    a = e.arrays
    later = a.route_sections >= 1
    first_later = int(np.flatnonzero(later)[0])
    lp = a.route_repo_log_perplexity.copy()
    lp[later] += np.random.default_rng(0).normal(0.0, 1.0, lp[later].shape)
    theta = e.route_theta.copy()
    theta[later] = theta[later][::-1]
    other = dataclasses.replace(e, seed=4242, route_theta=theta, arrays=dataclasses.replace(
        a, route_repo_log_perplexity=lp, tolerant_pairs=a.tolerant_pairs[a.tolerant_pairs[:, 0] < first_later]))
    monkeypatch.setitem(_journeys._ENTRIES, ("synthetic", "tiny", 4242, None, "recurring"), other)
    obs = []
    for seed in (0, 4242):
        env = make(scenario_seeds=[seed])
        o, info = env.reset(seed=1, options={"initial_sampling_set": [3, 4, 5]})
        assert not any("seed" in k or "scenario" in k or "journey_id" in k for k in o)
        obs.append((o, env.step(env.paper_action())[0]))
    assert all(np.array_equal(obs[0][0][k], obs[1][0][k]) for k in obs[0][0])
    assert not all(np.array_equal(obs[0][1][k], obs[1][1][k]) for k in obs[0][1])  # after driving section 1


def test_quick_mode_runs_a_whole_episode_in_seconds():
    t = time.perf_counter()
    env = gym.make(ENV_ID, preset="tiny", source="synthetic")
    obs, _ = env.reset(seed=0)
    done = False
    while not done:
        obs, r, term, trunc, _ = env.step(env.action_space.sample())
        done = term or trunc
    assert time.perf_counter() - t < 10.0


def test_evolution_hooks():
    from selfhelp_env.evolution import EvolutionArrays, EvolutionConfig, SamplingSetEvolution

    arr = EvolutionArrays.synthetic(n_route=40, n_repository=50, n_sections=4, seed=2)
    evo = SamplingSetEvolution(arr, EvolutionConfig.from_preset("tiny"), rng=0)
    q = evo.candidates(3)[0]
    same = evo.clone()
    assert np.array_equal(evo.draw(q, 5, np.random.default_rng(1)), evo.draw(q, 5, np.random.default_rng(1), None))
    hot = evo.draw(q, 200, np.random.default_rng(1), temperature=0.1)
    cold = evo.draw(q, 200, np.random.default_rng(1), temperature=100.0)
    assert np.unique(hot).size > np.unique(cold).size
    drawn = np.unique(evo.draw(q, 20, np.random.default_rng(2)))
    added = evo.improve(q, 20, np.random.default_rng(2), exclude=drawn[:2])
    assert not np.isin(drawn[:2], added).any() and np.isin(added, drawn).all()
    assert same.sampling_set.size == 1 and evo.sampling_set.size > 1  # the clone is independent
    evo.advance()
    assert evo.cycle == 1 and same.cycle == 0
    route = np.arange(10)
    need = evo.need(route=route)
    assert need.shape == (evo.sampling_set.size,) and need.sum() == pytest.approx(1.0)


# -- reference policies -----------------------------------------------------------------------

REF_KW = dict(preset="tiny", source="synthetic", n_steps=3)
GRID_K, GRID_N = (0, 2, 5), (5, 10)


@pytest.mark.parametrize("mode", ["counts", "select"])
def test_every_reference_rolls_out_headless(mode):
    from selfhelp_env.agents import references as R

    kw = {**REF_KW, "action_mode": mode}
    env = gym.make(ENV_ID, **kw, scenario_seeds="0-1")
    grid = R.action_grid(env, GRID_K, GRID_N, (0, 5), (2,))
    constant = grid[3]
    schedule = [grid[1], grid[4], grid[2]]
    pols = {
        "paper": R.PaperPolicy(env), "constant": R.ConstantPolicy(env, constant),
        "schedule": R.SchedulePolicy(env, schedule), "heuristic": R.HeuristicPolicy(env),
        "oracle": R.GridOracle(env, grid=grid, constants=[constant], schedules=[schedule]),
        "greedy": R.GreedyLookahead(env), "receding": R.RecedingGreedy(env, horizon=2, grid=grid),
    }
    pols["random"] = R.RandomPolicy(env, seed=0)
    for s in (0, 1):
        res = {n: R.run_episode(env, p, 7, s, agent=n) for n, p in pols.items()}
        for n, r in res.items():
            assert len(r.rewards) == 3 and np.isfinite(r.episode_return) and r.scenario_seed == s, n
        # the receding-horizon oracle holds the constant, the schedule and every grid action as plans
        for other in ("constant", "schedule", "paper"):
            assert res["oracle"].episode_return >= res[other].episode_return - 1e-9
        for a in grid:
            assert res["oracle"].episode_return >= R.run_episode(env, R.ConstantPolicy(env, a), 7, s).episode_return - 1e-9
    # the schedule's actions follow the step index
    obs, _ = env.reset(seed=0)
    acts = []
    for _ in range(3):
        a, _ = pols["schedule"].predict(obs)
        acts.append(tuple(a))
        obs, *_ = env.step(a)
    assert acts == [tuple(a) for a in schedule]


def test_heuristic_reads_only_the_observation():
    from selfhelp_env.agents.references import HeuristicPolicy

    env = make(action_mode="select")
    obs, _ = env.reset(seed=0)
    pol = HeuristicPolicy(env)
    same = {k: v.copy() for k, v in obs.items()}
    far = dict(same, sampling_set_topics=np.roll(same["section_topics"], 3))
    near = dict(same, sampling_set_topics=same["section_topics"].copy())
    n_far = pol.predict(far)[0][: env.n_candidates].sum()
    assert pol.predict(near)[0][: env.n_candidates].sum() == 0 < n_far  # queries scale with the distance
    full = dict(same, sampling_set_size=np.ones(1, np.float32), drop_journey_need=np.zeros(env.n_drop_slots, np.float32))
    assert pol.predict(full)[0][env.n_candidates: env.n_candidates + env.n_drop_slots].sum() == obs["drop_mask"].sum()
    assert pol.predict(same)[0][env.n_candidates: env.n_candidates + env.n_drop_slots].sum() == 0  # not full


def test_tuning_on_training_journeys_and_evaluation(tmp_path):
    from selfhelp_env.agents import references as R

    env = gym.make(ENV_ID, **REF_KW)
    grid = R.action_grid(env, GRID_K, GRID_N, (0,), (1, 2, 3))
    c = R.tune_constant(REF_KW, "0-1", episodes=1, grid=grid)
    assert c.grid_return[",".join(map(str, c.actions[0]))] == max(c.grid_return.values())
    s = R.tune_schedule(REF_KW, "0-1", episodes=1, grid=grid, start=c.actions[0], passes=1)
    assert len(s.actions) == 3 and s.mean_return >= c.mean_return - 1e-9  # a step changes only if it gains
    assert R.Tuned.load(s.save(tmp_path / "s.json")) == s
    with pytest.raises(ValueError, match=r"seeds \[1000\] outside the training split"):
        R.tune_constant(REF_KW, [0, 1000], episodes=1, grid=grid)
    ret, recs = R.evaluate_references(REF_KW, "1000-1001", episodes=2, constant=c.actions[0],
                                      schedule=s.actions, names=["random", "paper", "best_constant", "greedy"])
    assert set(ret) == {"random", "paper", "best_constant", "greedy", "reference"}
    assert all(v.shape == (2, 2) and np.all(np.isfinite(v)) for v in ret.values())
    assert np.array_equal(ret["reference"], ret["greedy"]) and len(recs) == 16
    # the same (journey, reset seed) gives the same warm start: the paper policy's episodes repeat
    again, _ = R.evaluate_references(REF_KW, "1000-1001", episodes=2, names=["paper"])
    assert np.array_equal(again["paper"], ret["paper"])
    scores, info = R.normalised_scores({"random": np.array([[0.0, 2.0], [1.0, 1.0]]),
                                        "reference": np.array([[4.0, 6.0], [1.0, 1.0]]),
                                        "x": np.array([[3.0, 5.0], [2.0, 0.0]])})
    assert np.allclose(scores["x"], [[0.5, 1.0]]) and info["dropped_tasks"] == [1]


@TORCH_WORKER
def test_maskable_and_recurrent_ppo_train_on_it():
    from sb3_contrib import MaskablePPO, RecurrentPPO

    env = gym.make(ENV_ID, **SYN)
    model = MaskablePPO("MultiInputPolicy", env, n_steps=16, batch_size=16, n_epochs=1, seed=0, device="cpu")
    model.learn(16)
    obs, _ = env.reset(seed=0)
    a, _ = model.predict(obs, action_masks=env.unwrapped.action_masks(), deterministic=True)
    assert env.action_space.contains(a) and env.unwrapped.action_masks()[a[0]]
    rec = RecurrentPPO("MultiInputLstmPolicy", env, n_steps=8, batch_size=8, n_epochs=1, seed=0, device="cpu")
    rec.learn(8)
    a, state = rec.predict(obs, state=None, episode_start=np.ones(1, dtype=bool), deterministic=True)
    assert env.action_space.contains(a) and state is not None
