"""The env base (``envs/_base.py``, :class:`SelfHelpEnv`), on every registered version: one class
family, reset options and pinning, the episode bookkeeping of ``step``, pickling round trips
mid-episode, the privileged lookahead leaving the env as it was, and the shared ``info`` keys.

Every env comes from the synthetic tiny source (no rendering, no cache)."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest

import selfhelp_env  # noqa: F401  (registers the envs)
from selfhelp_env.envs._base import SelfHelpEnv, StepRecord
from selfhelp_env.envs.journey_env import VERSION_KWARGS, JourneyEnv
from selfhelp_env.envs.legacy.sampling_set_v0 import SamplingSetEnv
from selfhelp_env.envs.legacy.sampling_set_v1 import SamplingSetV1Env

VERSIONS = ("v0", "v1", "v2", "v3")
POOLED = ("v1", "v2", "v3")
MODES = ("counts", "select")
#: the step record's info keys, in this order, in every version (v0 has no drops; v2/v3 add tau)
RECORD_KEYS = ("queries", "n_queries", "n_samples", "added", "n_added", "dropped", "removed", "ignored",
               "reward_metric", "reward_cost")


def make(version: str, **kw) -> SelfHelpEnv:
    pool = {} if version == "v0" else {"scenario_seeds": "0-2"}
    env = gym.make(f"SelfHelp/SamplingSet-{version}", preset="tiny", source="synthetic", **{**pool, **kw}).unwrapped
    assert isinstance(env, SelfHelpEnv)
    return env


def equal(a, b) -> bool:
    """Deep equality of observations / infos (arrays by value and dtype)."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(equal(a[k], b[k]) for k in a)
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.dtype == b.dtype and np.array_equal(a, b)
    if isinstance(a, (tuple, list)):
        return type(a) is type(b) and len(a) == len(b) and all(equal(x, y) for x, y in zip(a, b, strict=True))
    return bool(a == b)


def test_every_version_is_one_family():
    assert {SamplingSetEnv, SamplingSetV1Env, JourneyEnv} <= set(SelfHelpEnv.__subclasses__())
    for v in VERSIONS:
        env = make(v)
        for name in ("reset", "step", "__getstate__", "__setstate__"):
            assert getattr(type(env), name) is getattr(SelfHelpEnv, name), (v, name)
    assert VERSION_KWARGS["SelfHelp/SamplingSet-v2"]["journeys"] == "recurring"


@pytest.mark.parametrize("version", VERSIONS)
def test_options_are_checked_alike(version):
    env = make(version)
    with pytest.raises(ValueError, match=r"^options='x' must be a dict \(or None\); allowed keys: "):
        env.reset(seed=0, options="x")
    with pytest.raises(ValueError, match=r"options \['seed'\] are not understood; allowed: "):
        env.reset(seed=0, options={"seed": 3})
    with pytest.raises(RuntimeError, match="call reset"):
        make(version).step(np.zeros(env.action_space.shape, np.int64))
    if version == "v0":
        with pytest.raises(ValueError, match="not understood"):
            env.reset(seed=0, options={"scenario_seed": 0})


@pytest.mark.parametrize("version", POOLED)
def test_pinning(version):
    env = make(version)
    for s in (2, 0, 1, 2):
        _, info = env.reset(seed=5, options={"scenario_seed": s})
        assert info["scenario_seed"] == s == env.scenario_seed
    drawn = {env.reset(seed=k)[1]["scenario_seed"] for k in range(30)}
    assert drawn == {0, 1, 2}
    with pytest.raises(ValueError, match=r"scenario_seed=7 is not in the pool; allowed: \[0, 1, 2\]"):
        env.reset(seed=0, options={"scenario_seed": 7})
    with pytest.raises(ValueError, match="scenario_seed"):
        env.reset(seed=0, options={"scenario_seed": -1})
    obs_a, _ = env.reset(seed=11, options={"scenario_seed": 1})
    obs_b, _ = env.reset(seed=11, options={"scenario_seed": 1})
    assert equal(obs_a, obs_b)


@pytest.mark.parametrize("version", VERSIONS)
def test_initial_sampling_set(version):
    env = make(version)
    obs, info = env.reset(seed=0, options={"initial_sampling_set": [3, 5, 3]})
    assert info["sampling_set_size"] == 2
    assert sorted(env.evolution.sampling_set.tolist()) == [3, 5]
    with pytest.raises(ValueError, match="initial_sampling_set"):
        env.reset(seed=0, options={"initial_sampling_set": [1.5]})
    if version != "v0":  # v0 has no default budget
        budget = env.budget
        with pytest.raises(ValueError, match=f"the budget allows {budget}"):
            env.reset(seed=0, options={"initial_sampling_set": list(range(budget + 1))})


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("version", VERSIONS)
def test_episode_bookkeeping(version, mode):
    env = make(version, action_mode=mode)
    _, info = env.reset(seed=3)
    assert isinstance(env._last, StepRecord) and env._last.queries.size == 0
    record = tuple(k for k in info if k in RECORD_KEYS)
    expected = tuple(k for k in RECORD_KEYS if not (version == "v0" and k == "dropped"))
    assert record == expected
    assert info["reward_metric"] == 0.0 and info["reward_cost"] == 0.0 and info["n_queries"] == 0
    steps, done = 0, False
    while not done:
        _, r, done, truncated, info = env.step(env.paper_action())
        steps += 1
        assert not truncated
        assert r == pytest.approx(info["reward_metric"] - info["reward_cost"], abs=1e-12)
        assert info["n_queries"] == len(info["queries"]) and info["n_added"] == len(info["added"])
    assert steps == env._length()
    with pytest.raises(RuntimeError, match=rf"the episode is over \(all {steps} {env.step_unit} done\); call reset"):
        env.step(env.paper_action())


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("version", VERSIONS)
def test_pickle_round_trip(version, mode):
    env = make(version, action_mode=mode)
    fresh = pickle.loads(pickle.dumps(env))  # never reset: no episode state
    assert not fresh._started
    env.reset(seed=21)
    env.action_space.seed(4)
    for _ in range(2):
        env.step(env.action_space.sample())
    state = env.__getstate__()
    assert not set(type(env).unpickled) & set(state) and "_evo_state" in state
    clone = pickle.loads(pickle.dumps(env))
    assert np.array_equal(clone.evolution.sampling_set, env.evolution.sampling_set)
    assert clone.evolution.cycle == env.evolution.cycle
    assert equal(clone._obs(), env._obs())
    assert np.array_equal(clone.action_masks(), env.action_masks())
    done = False
    while not done:
        a = env.action_space.sample()
        o1, r1, done, _, i1 = env.step(a)
        o2, r2, done2, _, i2 = clone.step(a)
        assert equal(o1, o2) and r1 == r2 and done == done2 and equal(i1, i2)


@pytest.mark.parametrize("version", POOLED)
def test_lookahead_leaves_the_env_as_it_was(version):
    env = make(version)
    env.reset(seed=8)
    env.step(env.paper_action())
    before_obs, before_ss = env._obs(), env.evolution.sampling_set
    rng_state = env.np_random.bit_generator.state
    a = env.paper_action()
    predicted = env.lookahead(a)
    assert equal(env._obs(), before_obs) and np.array_equal(env.evolution.sampling_set, before_ss)
    assert env.np_random.bit_generator.state == rng_state
    _, r, _, _, _ = env.step(a)
    assert r == pytest.approx(predicted, abs=1e-12)
    while not env._done():
        env.step(a)
    with pytest.raises(RuntimeError, match=r"lookahead\(\) needs a running episode"):
        env.lookahead(a)


def test_one_pool_loader_keeps_both_caches_keys():
    from selfhelp_env.envs import _journeys
    from selfhelp_env.envs._loading import ProcessCache
    from selfhelp_env.envs.legacy import _backend

    cache: ProcessCache[tuple, str] = ProcessCache()
    calls = []

    def make_missing(names):
        calls.append(tuple(names))
        return {s: f"made{s}" for s in names}

    cache.items[("k", 2)] = "cached2"
    assert cache.load({s: ("k", s) for s in (3, 2, 1)}, make_missing) == {3: "made3", 2: "cached2", 1: "made1"}
    assert calls == [(3, 1)]
    assert cache.load({1: ("k", 1)}, make_missing) == {1: "made1"} and len(calls) == 1
    assert cache.keep(("k", 1), "other") == "made1"
    assert cache.get_or_make(("k", 9), lambda: "nine", exclusive=True) == "nine" == cache.get(("k", 9))
    # both loaders' process caches, by their own keys
    make("v1")
    assert ("synthetic", "tiny", 1, None, ()) not in _backend._BACKENDS  # v1 runs on world-v4
    assert any(k[:3] == ("synthetic", "tiny", 1) and k[4] == tuple(sorted(_backend.EARLIER_WORLD.items()))
               for k in _backend._BACKENDS)
    make("v2")
    assert ("synthetic", "tiny", 1, None, "recurring") in _journeys._ENTRIES
    assert _journeys._ENTRIES is _journeys._CACHE.items and _backend._BACKENDS is _backend._CACHE.items


def test_journey_config_is_frozen_and_resolved():
    import dataclasses

    from selfhelp_env.envs.journey_env import JourneyConfig

    env = make("v2")
    c = env.config
    assert isinstance(c, JourneyConfig) and c.journeys == "recurring" and c.interval is None
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.budget = 3
    resolved = JourneyEnv.check_arguments(preset="tiny", source="synthetic", scenario_seeds="0-2",
                                          **VERSION_KWARGS["SelfHelp/SamplingSet-v2"])
    for k, v in resolved.items():
        assert getattr(c, k) == v == getattr(env, k), k
    assert (env.reward_name, env._max_steps, env._n_steps_arg) == (c.reward, c.max_steps, c.n_steps)
    assert pickle.loads(pickle.dumps(env)).config == c
    with pytest.raises(ValueError, match="tau_factors"):
        JourneyEnv.check_arguments(preset="tiny", source="synthetic", tau_factors=(2.0, 0.5))


@pytest.mark.parametrize("module", ["selfhelp_env.envs.journey_env", "selfhelp_env.envs.sampling_set_v1"])
def test_step_records_pickled_under_their_old_names_load(module, monkeypatch):
    """Checkpoints written before the env base pickled step records as ``<module>._StepRecord``
    (the journey env's without ``section``), v1's in the module's path before it moved to
    ``envs/legacy``: the checkpoint loader reads them, with what the old record lacked filled in."""
    import sys
    import types

    from selfhelp_env.agents.train import MOVED_MODULES, unpickle_checkpoint
    from selfhelp_env.envs._base import PickledStepRecord

    class _StepRecord:  # the old record's layout, under the old name while it is pickled
        pass

    _StepRecord.__module__, _StepRecord.__qualname__ = module, "_StepRecord"
    old = _StepRecord()
    z = np.arange(3, dtype=np.int64)
    old.__dict__.update(queries=z, added=z + 1, dropped=z[:0], removed=z[:1], n_samples=5, temperature=2.0, ignored=0)
    with monkeypatch.context() as m:
        m.setitem(sys.modules, module, types.SimpleNamespace(_StepRecord=_StepRecord))
        data = pickle.dumps(old)
    if module in MOVED_MODULES:
        with pytest.raises(ModuleNotFoundError):
            pickle.loads(data)
    rec = unpickle_checkpoint(data)
    assert isinstance(rec, PickledStepRecord)
    assert rec.section.size == 0 and rec.n_samples == 5 and rec.temperature == 2.0
    np.testing.assert_array_equal(rec.added, z + 1)
