"""SelfHelp/SamplingSet-v1: checkers in both modes, scenario pools per reset, the budget and the
agent's drops, what the robot observes, the oracle's lookahead, bad inputs, determinism.

Pools of several scenarios use the synthetic backend (no rendering); the real tiny scenario comes
from the session fixture ``tiny_towns_scenario`` (one build per test run; v1 runs on world-v4)."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest

import selfhelp_env  # noqa: F401  (registers the envs)
from selfhelp_env.envs.legacy.sampling_set_v1 import BUDGETS, SamplingSetV1Env

# tests that import torch (stable-baselines3) or rliable run on one xdist worker: the imports cost
# seconds in each process
TORCH_WORKER = pytest.mark.xdist_group("torch")

ENV_ID = "SelfHelp/SamplingSet-v1"
SYN = dict(preset="tiny", source="synthetic")


def make(**kw) -> SamplingSetV1Env:
    env = gym.make(ENV_ID, **{**SYN, **kw}).unwrapped
    assert isinstance(env, SamplingSetV1Env)
    return env


def episode(env, seed=0, policy="random", rng=0, options=None):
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
def real_kw(tiny_towns_scenario, tiny_cache):
    """The real tiny scenario of v1's world (conftest's session fixture, seed 0) as a pool of one."""
    return dict(preset="tiny", source="scenario", scenario_seeds=[0], cache_dir=tiny_cache)


@TORCH_WORKER
@pytest.mark.parametrize("mode", ["counts", "select"])
def test_checkers_on_the_real_tiny_scenario(real_kw, mode):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(ENV_ID, action_mode=mode, render_mode="rgb_array", **real_kw)
    check_env(env.unwrapped, skip_render_check=False)
    sb3_check_env(gym.make(ENV_ID, action_mode=mode, **real_kw).unwrapped, warn=True)
    assert env.unwrapped.backend.label == "pool/tiny/seed0"
    assert gym.spec(ENV_ID).entry_point == "selfhelp_env.envs.legacy.sampling_set_v1:SamplingSetV1Env"


@TORCH_WORKER
@pytest.mark.parametrize("mode", ["counts", "select"])
def test_checkers_on_a_synthetic_pool(mode):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    kw = dict(SYN, scenario_seeds="0-3", action_mode=mode)
    check_env(gym.make(ENV_ID, render_mode="rgb_array", **kw).unwrapped, skip_render_check=False)
    sb3_check_env(gym.make(ENV_ID, **kw).unwrapped, warn=True)


def test_each_reset_draws_from_the_pool_and_pinning_works():
    env = make(scenario_seeds="0-3")
    seen = [env.reset(seed=s)[1]["scenario_seed"] for s in range(40)]
    assert set(seen) == {0, 1, 2, 3}  # every pool entry drawn, nothing outside it
    # one env, seeded once, keeps drawing (the draw uses the env's np_random)
    env.reset(seed=0)
    draws = [env.reset()[1]["scenario_seed"] for _ in range(30)]
    assert len(set(draws)) > 1
    for s in (2, 3):
        obs, info = env.reset(seed=7, options={"scenario_seed": s})
        assert info["scenario_seed"] == s == env.scenario_seed
        assert env.backend.label.endswith(f"seed{s}")
    with pytest.raises(ValueError, match=r"scenario_seed=9 is not in the pool; allowed: \[0, 1, 2, 3\]"):
        env.reset(options={"scenario_seed": 9})


def test_the_observation_has_no_scenario_identity():
    env = make(scenario_seeds="0-1")
    o0, _ = env.reset(seed=1, options={"scenario_seed": 0, "initial_sampling_set": [3]})
    o1, _ = env.reset(seed=1, options={"scenario_seed": 1, "initial_sampling_set": [3]})
    assert set(o0) == set(env.observation_space.spaces)
    assert not any("seed" in k or "scenario" in k for k in o0)
    assert not all(np.array_equal(o0[k], o1[k]) for k in o0)  # the worlds differ, the keys do not tell which


def test_default_budget_and_cost():
    env = make()
    assert env.budget == BUDGETS["tiny"] and env.evolution_config.budget == BUDGETS["tiny"]
    assert env.sample_cost > 0
    assert make(budget=None).budget is None


@pytest.mark.parametrize("mode", ["counts", "select"])
def test_budget_is_respected_and_the_return_telescopes(mode):
    env = make(action_mode=mode, budget=6, scenario_seeds="0-2")
    steps = episode(env, seed=3, rng=5)
    infos = [i for _, _, i in steps]
    assert all(i["sampling_set_size"] <= 6 for i in infos)
    assert any(i["removed"] or i["dropped"] for i in infos[1:])
    for o, _, _ in steps:
        assert env.observation_space.contains(o)
    total = sum(r for _, r, _ in steps)
    added = sum(i["n_added"] for i in infos[1:])
    key = env.reward_name
    expect = infos[-1][key] - infos[0][key]
    assert np.isclose(total, expect - env.sample_cost * added, atol=1e-9)
    assert np.isclose(sum(i["reward_cost"] for i in infos[1:]), env.sample_cost * added)


def test_drops_are_obeyed():
    env = make(action_mode="select", budget=None, n_drop_slots=4)
    env.reset(seed=0)
    env.step(env.paper_action())  # grow the set
    obs = env._obs()
    ss = env.evolution.sampling_set
    assert ss.size >= 3 and obs["drop_mask"].sum() == min(4, ss.size)
    slots = env._slots.copy()
    # the slots are the images the rule drops first: need ascending
    need = obs["drop_need"][: slots.size]
    assert np.all(np.diff(need) >= -1e-6)
    a = env.paper_action(n_drop=2)
    _, _, _, _, info = env.step(a)
    assert info["dropped"] == tuple(slots[:2].tolist())
    assert not np.isin(slots[:2], env.evolution.sampling_set).any()  # gone, and not re-added this step
    assert not set(info["added"]) & set(info["dropped"])


def test_dropping_every_slot_keeps_one_image():
    env = make(action_mode="select", budget=None)
    env.reset(seed=0)  # one image in the set
    a = np.zeros(env.action_space.shape, dtype=np.int64)
    a[env.n_candidates] = 1  # drop the only image, query nothing
    _, _, _, _, info = env.step(a)
    assert info["dropped"] == () and info["ignored"] == 1 and info["sampling_set_size"] == 1


def test_metric_observed_only_on_seen_frames():
    env = make(n_cycles=3)
    obs, info = env.reset(seed=0, options={"initial_sampling_set": [0, 1, 2]})
    sc = env._sc
    p = sc.observed.prefix_length(1)
    assert 0 < p < env.backend.n_route
    # the whole-route metric is not what the agent sees before the route is observed
    assert info["tolerant_average_precision"] != pytest.approx(float(obs["metric"][0]))
    assert info["observed_tolerant_average_precision"] == pytest.approx(float(obs["metric"][0]), abs=1e-6)
    # changing the ground truth after the prefix does not change the observed metric
    gt = env.backend.arrays.gt_pairs
    assert gt[:, 0].max() >= p  # there are loop closures the robot has not seen yet
    while not env.evolution.done:
        obs, _, _, _, info = env.step(env.paper_action())
    assert info["observed_tolerant_average_precision"] == pytest.approx(info["tolerant_average_precision"])


def test_lookahead_is_the_step_reward_and_changes_nothing():
    env = make(action_mode="select", scenario_seeds="0-1")
    env.reset(seed=4)
    rng = np.random.default_rng(0)
    for _ in range(2):
        acts = [rng.integers(0, env.action_space.nvec) for _ in range(5)]
        before = env.evolution.sampling_set.copy()
        gains = [env.lookahead(a) for a in acts]
        assert np.array_equal(env.evolution.sampling_set, before)
        _, r, *_ = env.step(acts[2])
        assert r == gains[2]


@pytest.mark.parametrize(
    "kw,match",
    [
        ({"temperature": "2"}, "temperature='2'"),
        ({"budget": 0}, "budget=0"),
        ({"budget": 2.5}, "budget=2.5"),
        ({"sample_cost": float("nan")}, "sample_cost=nan"),
        ({"reward": "precision"}, "reward='precision'"),
        ({"action_mode": "pick"}, "action_mode='pick'"),
        ({"n_cycles": 4}, "n_cycles=4 exceeds"),
        ({"n_cycles": 0}, "n_cycles=0"),
        ({"n_drop_slots": 0}, "n_drop_slots=0"),
        ({"scenario_seeds": "train-ish"}, "scenario_seeds=.train-ish."),
        ({"source": "disk"}, "source='disk'"),
        ({"source": "folder"}, "repository=<folder> and route=<folder>"),
        ({"repository": "/tmp"}, "only read with source='folder'"),
    ],
)
def test_bad_arguments_raise(kw, match):
    with pytest.raises(ValueError, match=match):
        SamplingSetV1Env(**{**SYN, **kw})


def test_the_arguments_are_one_frozen_config():
    """The env keeps its resolved arguments as a frozen SamplingSetV1Config, the one
    ``from_arguments`` gives without loading a scenario; its attributes are the config's."""
    import dataclasses
    import inspect

    from selfhelp_env.envs.legacy.sampling_set_v1 import SamplingSetV1Config

    env = make(budget=7, n_drop_slots=3, scenario_seeds="0-1")
    defaults = {k: p.default for k, p in inspect.signature(SamplingSetV1Env.__init__).parameters.items()
                if p.default is not inspect.Parameter.empty}
    config = SamplingSetV1Config.from_arguments(**{**defaults, **SYN, "budget": 7, "n_drop_slots": 3,
                                                   "scenario_seeds": "0-1"})
    assert env.config == config and config.scenario_seeds == (0, 1) and config.budget == 7
    assert (env.budget, env.n_drop_slots, env.n_cycles, env.max_queries) == (7, 3, config.n_cycles, config.max_queries)
    assert config.evolution_config.budget == 7 and config.sample_cost is None
    with pytest.raises(dataclasses.FrozenInstanceError):
        config.budget = 8
    with pytest.raises(ValueError, match="budget=0"):
        SamplingSetV1Config.from_arguments(**{**defaults, **SYN, "budget": 0})


@pytest.mark.parametrize(
    "options,match",
    [
        ({"initial_sampling_set": [1.5]}, "initial_sampling_set"),
        ({"initial_sampling_set": ["1"]}, "initial_sampling_set"),
        ({"initial_sampling_set": [True]}, "initial_sampling_set"),
        ({"initial_sampling_set": [999]}, "repository indices 0..59"),
        ({"initial_sampling_set": list(range(BUDGETS["tiny"] + 1))}, f"budget allows {BUDGETS['tiny']}"),
        ({"scenario_seed": 1.0}, "scenario_seed=1.0"),
        ({"seed": 3}, "options \\['seed'\\] are not understood"),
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
    bad[-1] = env.max_samples + 1
    with pytest.raises(ValueError, match=rf"action\[{bad.size - 1}\]={env.max_samples + 1} is out of range"):
        env.step(bad)
    with pytest.raises(ValueError, match="must hold integers"):
        env.step(np.full(env.action_space.shape, 0.5))


def test_same_seed_same_episode():
    a = episode(make(action_mode="select", scenario_seeds="0-3"), seed=11, rng=3)
    b = episode(make(action_mode="select", scenario_seeds="0-3"), seed=11, rng=3)
    assert [r for _, r, _ in a] == [r for _, r, _ in b]
    assert [i["scenario_seed"] for _, _, i in a] == [i["scenario_seed"] for _, _, i in b]
    for (oa, _, _), (ob, _, _) in zip(a, b, strict=True):
        assert all(np.array_equal(oa[k], ob[k]) for k in oa)
    c = episode(make(action_mode="select", scenario_seeds="0-3"), seed=12, rng=3)
    assert [i["added"] for _, _, i in c] != [i["added"] for _, _, i in a]


def test_pickle_mid_episode():
    env = make(action_mode="select", scenario_seeds="0-2")
    env.reset(seed=5)
    env.step(env.paper_action())
    clone = pickle.loads(pickle.dumps(env))
    a = env.paper_action(n_drop=1)
    o1, r1, *_, i1 = env.step(a)
    o2, r2, *_, i2 = clone.step(a)
    assert i1["scenario_seed"] == i2["scenario_seed"] and i1["added"] == i2["added"]
    assert np.isclose(r1, r2, atol=1e-12)


def test_render_record_is_frozen_and_drawn():
    from dataclasses import FrozenInstanceError

    from selfhelp_env.envs._render import draw_frame

    env = make(render_mode="rgb_array")
    env.reset(seed=0)
    env.step(env.paper_action())
    rec = env.render_record()
    with pytest.raises(FrozenInstanceError):
        rec.title = "x"
    f = draw_frame(rec)
    assert f.dtype == np.uint8 and f.shape[2] == 3
    assert np.array_equal(f, env.render())
    assert any(t.queried for t in rec.thumbs)


@pytest.mark.parametrize("mode", ["counts", "select"])
def test_one_step_oracle_beats_the_paper_policy_on_the_same_state(mode):
    from selfhelp_env.agents.oracle import OraclePolicy
    from selfhelp_env.agents.policies import PaperPolicy

    env = make(action_mode=mode, scenario_seeds="0-2", budget=8)
    obs, _ = env.reset(seed=2)
    oracle, paper = OraclePolicy(env, horizon=1), PaperPolicy(env)
    assert tuple(paper.action.tolist()) in oracle.actions
    strictly = 0
    while not env.evolution.done:
        paper_gain = env.lookahead(paper.predict(obs)[0])
        a, _ = oracle.predict(obs)
        assert max(oracle.last_gains.values()) >= paper_gain
        obs, r, *_ = env.step(a)
        assert r == max(oracle.last_gains.values())  # the lookahead was exact
        strictly += r > paper_gain
    assert strictly >= 1  # the grid holds better actions than the paper's on some state


@pytest.mark.parametrize("mode", ["counts", "select"])
def test_episode_oracle_returns_at_least_every_constant_of_its_grid(mode):
    from selfhelp_env.agents.oracle import OraclePolicy
    from selfhelp_env.agents.policies import ConstantPolicy, PaperPolicy
    from selfhelp_env.agents.rollout import run_episode

    env = gym.make(ENV_ID, **SYN, action_mode=mode, scenario_seeds="0-2", budget=8)
    oracle = OraclePolicy(env)
    for s, r in ((0, 1), (2, 3)):
        opts = {"scenario_seed": s}
        best = run_episode(env, oracle, r, options=opts).episode_return
        for pol in (PaperPolicy(env), ConstantPolicy(env, 2, 1), ConstantPolicy(env, 0, 1)):
            assert best >= run_episode(env, pol, r, options=opts).episode_return - 1e-9


def test_normalise():
    from selfhelp_env.agents.oracle import normalise

    assert np.allclose(normalise([0.1, 0.3, 0.2], 0.1, 0.3), [0.0, 1.0, 0.5])
    assert np.allclose(normalise([1.0, 2.0], [0.0, 1.0], [2.0, 3.0]), [0.5, 0.5])  # paired references
    with pytest.raises(ValueError, match="oracle - random"):
        normalise([0.1], 0.2, 0.2)
    with pytest.raises(ValueError, match="returns holds non-finite"):
        normalise([np.nan], 0.0, 1.0)


def test_best_constant_is_tuned_on_training_seeds_only(tmp_path):
    from selfhelp_env.agents.policies import load_constant, save_constant, tune_constant

    kw = dict(SYN, action_mode="counts")
    choice = tune_constant(kw, train_seeds="0-1", episodes=1, k_grid=(0, 2, 5), n_grid=(1, 10))
    assert (choice.k, choice.n) in {(0, 1), (2, 1), (2, 10), (5, 1), (5, 10)}
    best = max(choice.grid_return.values())
    assert choice.grid_return[f"{choice.k},{choice.n}"] == best and choice.train_seeds == (0, 1)
    back = load_constant(save_constant(choice, tmp_path / "c.json"))
    assert back == choice
    with pytest.raises(ValueError, match="held-out seeds \\[1000\\]"):
        tune_constant(kw, train_seeds=[0, 1000], episodes=1)


def test_random_policy_respects_drop_masks():
    from selfhelp_env.agents.policies import RandomPolicy

    env = make(action_mode="select", budget=None)
    obs, _ = env.reset(seed=0)  # one image in the set: one real drop slot
    pol = RandomPolicy(env, seed=1)
    for _ in range(30):
        a, _ = pol.predict(obs)
        assert env.action_space.contains(a)
        assert not a[env.n_candidates + 1: env.n_candidates + env.n_drop_slots].any()


def test_budget_measurement_follows_its_criterion():
    from selfhelp_env.agents.budget import measure_budget_v1 as measure_budget

    res = measure_budget("tiny", seeds="0-1", episodes=2, source="synthetic")
    assert len(res["runs"]) == 4 and res["budget"] % 5 == 0 and res["budget"] >= res["median_s90"]
    for r in res["runs"]:
        target = r["ap_initial"] + 0.9 * (r["ap_repository"] - r["ap_initial"])
        first = next((s for s, a in zip(r["sizes"], r["ap"], strict=True) if a >= target), r["final_size"])
        assert r["s90"] == (first if r["ap_repository"] > r["ap_initial"] else r["sizes"][0])
    with pytest.raises(ValueError, match="held-out seeds \\[1001\\]"):
        measure_budget("tiny", seeds=[1001], source="synthetic")
