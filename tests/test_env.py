"""SelfHelp/SamplingSet-v0: headless rollouts, action validation, determinism, checkers, pickling
and spawned vector envs. Runs on the synthetic tiny backend always and on the real tiny scenario
(built once per session) when the pipeline can build it."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest

import selfhelp_env  # noqa: F401  (registers the env)
from selfhelp_env.envs.legacy import EARLIER_WORLD, get_backend
from selfhelp_env.envs.legacy.sampling_set_v0 import SamplingSetEnv
from selfhelp_env.evolution import EvolutionConfig, SamplingSetEvolution

# tests that import torch (stable-baselines3) or rliable run on one xdist worker: the imports cost
# seconds in each process
TORCH_WORKER = pytest.mark.xdist_group("torch")

ENV_ID = "SelfHelp/SamplingSet-v0"


@pytest.fixture(scope="session")
def scenario_source(tiny_towns_scenario, tiny_cache):
    """The real tiny scenario of v0's world (conftest's session fixture), loaded from the session cache."""
    get_backend("scenario", "tiny", 0, tiny_cache, world=EARLIER_WORLD)
    return "scenario"


@pytest.fixture(params=["synthetic", pytest.param("scenario", marks=pytest.mark.tiny_towns_scenario)])
def source(request):
    if request.param == "scenario":
        return request.getfixturevalue("scenario_source")
    return "synthetic"


def make(source="synthetic", **kw) -> SamplingSetEnv:
    env = gym.make(ENV_ID, preset="tiny", source=source, **kw).unwrapped
    assert isinstance(env, SamplingSetEnv)
    return env


def rollout(env, actions_rng=None, seed=0, policy="paper"):
    """(observations, rewards, infos) of one whole episode."""
    obs, info = env.reset(seed=seed)
    out_obs, rewards, infos = [obs], [], [info]
    rng = np.random.default_rng(actions_rng)
    done = False
    while not done:
        a = env.paper_action() if policy == "paper" else rng.integers(0, env.action_space.nvec)
        obs, r, term, trunc, info = env.step(a)
        assert isinstance(r, float) and isinstance(term, bool) and isinstance(trunc, bool)
        out_obs.append(obs)
        rewards.append(r)
        infos.append(info)
        done = term or trunc
    return out_obs, rewards, infos


@pytest.mark.parametrize("mode", ["counts", "select"])
def test_full_episode_each_mode(source, mode):
    env = make(source, action_mode=mode, sample_cost=1e-3)
    obs, rewards, infos = rollout(env, actions_rng=1, policy="random")
    assert len(rewards) == env.n_cycles == EvolutionConfig.from_preset("tiny").n_cycles
    assert all(np.isfinite(rewards))
    for o in obs:
        assert env.observation_space.contains(o), {k: (v.dtype, v.min(), v.max()) for k, v in o.items()}
    # the return telescopes: final metric - initial metric - cost of every added image
    added = sum(i["n_added"] for i in infos[1:])
    expect = infos[-1]["max_precision"] - infos[0]["max_precision"] - 1e-3 * added
    assert np.isclose(sum(rewards), expect, atol=1e-9)
    sizes = [i["sampling_set_size"] for i in infos]
    assert sizes[0] == 1 and sizes == sorted(sizes)  # no budget: the set only grows
    assert sizes[-1] == 1 + added
    for i in infos[1:]:
        assert len(i["queries"]) == i["n_queries"] and len(set(i["added"])) == i["n_added"]
    assert obs[-1]["candidate_mask"].sum() == 0  # nothing left to observe after the last cycle


def test_paper_action_reproduces_algorithm_1(source):
    """The env driven by the paper's action is exactly SamplingSetEvolution.run with the same seed."""
    env = make(source)
    _, rewards, infos = rollout(env, seed=7)
    evo = SamplingSetEvolution(env.backend.arrays, EvolutionConfig.from_preset("tiny"))
    rng = np.random.default_rng(7)
    evo.reset(rng)
    m0 = evo.evaluate().max_precision
    res = evo.run(rng)
    assert [r.sampling_set_size for r in res] == [i["sampling_set_size"] for i in infos[1:]]
    assert [tuple(r.added.tolist()) for r in res] == [i["added"] for i in infos[1:]]
    mp = [m0] + [r.metrics.max_precision for r in res]
    assert np.allclose(rewards, np.diff(mp), atol=0, rtol=0)


def test_same_seed_same_trajectory(source):
    a = rollout(make(source, action_mode="select"), actions_rng=3, seed=11, policy="random")
    b = rollout(make(source, action_mode="select"), actions_rng=3, seed=11, policy="random")
    assert a[1] == b[1]
    for oa, ob in zip(a[0], b[0], strict=True):
        for k in oa:
            assert np.array_equal(oa[k], ob[k]), k
    assert [i["added"] for i in a[2]] == [i["added"] for i in b[2]]
    c = rollout(make(source, action_mode="select"), actions_rng=3, seed=12, policy="random")
    assert [i["added"] for i in c[2]] != [i["added"] for i in a[2]]


def test_observations_are_fresh_arrays():
    env = make()
    obs, _ = env.reset(seed=0)
    keep = {k: v.copy() for k, v in obs.items()}
    obs["metrics"][:] = -5
    obs2, *_ = env.step(env.paper_action())
    obs2_again = env._obs()
    assert not np.shares_memory(obs2["candidate_redundancy"], obs2_again["candidate_redundancy"])
    assert all(v.dtype == np.float32 for v in obs2.values())
    assert keep["metric"][0] >= 0


@pytest.mark.parametrize(
    "mode,action,match",
    [
        ("counts", [1, 2, 3], "shape"),
        ("counts", [11, 0], r"action\[0\]=11 is out of range; allowed: 0..10"),
        ("counts", [1, -1], r"action\[1\]=-1 is out of range"),
        ("counts", [1.5, 2.0], "must hold integers"),
        ("counts", [True, False], "must hold integers"),
        ("select", [1, 0], "shape"),
        ("select", [0] * 10 + [21], r"action\[10\]=21 is out of range; allowed: 0..20"),
        ("select", [2] + [0] * 9 + [1], r"action\[0\]=2 is out of range; allowed: 0..1"),
    ],
)
def test_invalid_actions_raise(mode, action, match):
    env = make(action_mode=mode)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=match):
        env.step(np.array(action))


def test_step_outside_an_episode_raises():
    env = make()
    with pytest.raises(RuntimeError, match="reset"):
        env.step(env.paper_action())
    rollout(env)
    with pytest.raises(RuntimeError, match="episode is over"):
        env.step(env.paper_action())


@pytest.mark.parametrize(
    "kw,match",
    [
        ({"reward": "precision"}, "reward='precision' is not allowed"),
        ({"action_mode": "pick"}, "action_mode='pick'"),
        ({"n_cycles": 4}, "n_cycles=4 exceeds"),
        ({"max_queries": 11}, "max_queries=11 is out of range"),
        ({"sample_cost": -1.0}, "sample_cost=-1.0"),
        ({"budget": 0}, "budget=0"),
        ({"render_mode": "human"}, "render_mode='human'"),
        ({"source": "disk"}, "source='disk'"),
    ],
)
def test_bad_arguments_raise(kw, match):
    with pytest.raises(ValueError, match=match):
        SamplingSetEnv(preset="tiny", source=kw.pop("source", "synthetic"), **kw)


def test_the_arguments_are_one_frozen_config():
    """The env keeps its resolved arguments as a frozen SamplingSetV0Config (no scenario loaded to
    make one); its attributes are the config's."""
    import dataclasses
    import inspect

    from selfhelp_env.envs.legacy.sampling_set_v0 import SamplingSetV0Config

    env = make(budget=12, max_samples=7)
    defaults = {k: p.default for k, p in inspect.signature(SamplingSetEnv.__init__).parameters.items()
                if p.default is not inspect.Parameter.empty}
    config = SamplingSetV0Config.from_arguments(**{**defaults, "preset": "tiny", "source": "synthetic", "budget": 12,
                                                   "max_samples": 7})
    assert env.config == config and config.evolution_config.budget == env.budget == 12
    assert (env.max_samples, env.n_cycles, env.k_novel) == (7, config.evolution_config.n_cycles, config.k_novel)
    with pytest.raises(dataclasses.FrozenInstanceError):
        config.reward = "average_precision"
    with pytest.raises(ValueError, match="scenario_seed=-1"):
        SamplingSetV0Config.from_arguments(**{**defaults, "preset": "tiny", "scenario_seed": -1})


def test_budget_caps_the_sampling_set(source):
    env = make(source, budget=12, action_mode="counts")
    _, rewards, infos = rollout(env, policy="paper")
    assert max(i["sampling_set_size"] for i in infos) <= 12
    assert any(i["removed"] for i in infos[1:])
    assert all(np.isfinite(rewards))


@pytest.mark.parametrize("reward", ["average_precision", "recall_at_100"])
def test_other_rewards(reward):
    env = make(reward=reward)
    _, rewards, infos = rollout(env, seed=2)
    assert np.isclose(sum(rewards), infos[-1][reward] - infos[0][reward], atol=1e-12)


def test_padded_candidates_are_masked_and_ignored():
    env = make(action_mode="select", n_candidates=25)  # tiny sections hold 20 images
    obs, _ = env.reset(seed=0)
    n_real = int(obs["candidate_mask"].sum())
    assert n_real == 20
    m = env.action_masks()
    assert m.shape == (int(env.action_space.nvec.sum()),)
    assert not m[2 * n_real + 1 : 2 * 25 : 2].any() and m[1 : 2 * n_real : 2].all()
    a = np.zeros(26, dtype=np.int64)
    a[[0, 22, 24]] = 1
    a[-1] = 5
    _, _, _, _, info = env.step(a)
    assert info["n_queries"] == 1 and info["ignored"] == 2


@TORCH_WORKER
def test_gymnasium_check_env(source):
    from gymnasium.utils.env_checker import check_env

    for mode in ("counts", "select"):
        check_env(make(source, action_mode=mode, render_mode="rgb_array"), skip_render_check=False)


def test_sb3_check_env(source):
    from stable_baselines3.common.env_checker import check_env

    for mode in ("counts", "select"):
        check_env(make(source, action_mode=mode), warn=True)


def test_render_frame(source):
    env = make(source, render_mode="rgb_array")
    env.reset(seed=0)
    f0 = env.render()
    env.step(env.paper_action())
    f1 = env.render()
    assert f0.dtype == np.uint8 and f0.ndim == 3 and f0.shape[2] == 3 and f0.shape == f1.shape
    assert not np.array_equal(f0, f1)  # the queries and the PR curve changed
    with pytest.warns(UserWarning, match="render_mode=None"):
        assert make(source).render() is None  # no render mode: warns, returns nothing


def test_pickle_mid_episode(source):
    env = gym.make(ENV_ID, preset="tiny", source=source, action_mode="select")
    env.reset(seed=5)
    env.step(env.unwrapped.paper_action())
    blob = pickle.dumps(env)
    assert len(blob) < 200_000  # the scenario arrays are not pickled, only the episode state
    clone = pickle.loads(blob)
    a = env.unwrapped.paper_action()
    o1, r1, *_, i1 = env.step(a)
    o2, r2, *_, i2 = clone.step(a)
    assert r1 == r2 and i1["added"] == i2["added"]
    assert all(np.array_equal(o1[k], o2[k]) for k in o1)


def test_async_vector_env_spawn():
    """Gymnasium's spawned workers (synthetic backend: the real scenario in spawned workers is
    covered once, by the SB3 test below; loading it in every child costs ~1 min)."""
    venv = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="async",
                        vector_kwargs={"context": "spawn"}, preset="tiny", source="synthetic")
    try:
        obs, _ = venv.reset(seed=[0, 1])
        assert obs["candidate_redundancy"].shape == (2, 10)
        total = np.zeros(2)
        for _ in range(3):
            obs, r, term, trunc, info = venv.step(np.array([[5, 10], [10, 20]]))
            total += r
        assert term.all() and np.isfinite(total).all()
        assert info["sampling_set_size"].shape == (2,)
    finally:
        venv.close()


@TORCH_WORKER
def test_sb3_subproc_vec_env_spawn(scenario_source):
    """SB3 workers import torch (slow to spawn): run once, on the real tiny scenario."""
    from stable_baselines3.common.vec_env import SubprocVecEnv

    source = scenario_source

    def fn():
        import selfhelp_env  # noqa: F401, F811  (registers the env in the spawned worker, which unpickles only fn)

        return gym.make(ENV_ID, preset="tiny", source=source)

    venv = SubprocVecEnv([fn], start_method="spawn")  # one worker: each spawned child imports torch
    try:
        venv.seed(0)
        obs = venv.reset()
        assert obs["metrics"].shape == (1, 3)
        for _ in range(3):
            obs, r, done, infos = venv.step(np.array([[5, 10]]))
            assert np.isfinite(r).all()
        assert done.all()  # auto-reset after the third cycle
    finally:
        venv.close()


@pytest.mark.parametrize(
    "options,match",
    [
        ({"initial_sampling_set": [1.5]}, "initial_sampling_set"),  # was silently image 1
        ({"initial_sampling_set": [True]}, "initial_sampling_set"),
        ({"initial_sampling_set": ["2"]}, "initial_sampling_set"),
    ],
)
def test_reset_refuses_non_integer_initial_sets(options, match):
    env = make()
    with pytest.raises(ValueError, match=match):
        env.reset(seed=0, options=options)
    env.reset(seed=0, options={"initial_sampling_set": np.array([1, 2], dtype=np.int32)})  # numpy ints are fine
    assert env.evolution.sampling_set.tolist() == [1, 2]


def test_string_temperature_is_refused_at_construction():
    """``gym.make(..., temperature="2")`` failed only at step() with a UFuncTypeError."""
    with pytest.raises(ValueError, match="temperature='2'"):
        gym.make(ENV_ID, preset="tiny", source="synthetic", temperature="2")
    env = make(temperature=np.float32(2.0))
    assert isinstance(env.evolution_config.temperature, float)
