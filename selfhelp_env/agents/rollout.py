"""Roll agents out in the SamplingSet environments and collect per-episode records.

Works with ``SelfHelp/SamplingSet-v1`` (one env over a scenario pool; each evaluation episode pins
its scenario with ``reset(options={"scenario_seed": s})``), ``-v0`` (one env per scenario seed) and
``-v2`` (a pool of journeys, pinned the same way; its episodes are :class:`JourneyRecord` objects).

Every agent acts through stable-baselines3's ``predict``: the recurrent state it returns is passed
back with ``episode_start`` (True at the first step only: sb3-contrib's ``RecurrentPPO``), and an
agent with ``action_masks_fn`` (:class:`MaskedModel`, sb3-contrib's ``MaskablePPO``) also gets the
env's ``action_masks()``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from selfhelp_env import ENV_IDS  # importing the package registers the environments

ENV_ID_V0 = ENV_IDS["v0"]
ENV_ID_V1 = ENV_IDS["v1"]
ENV_ID_V2 = ENV_IDS["v2"]


@dataclass
class EpisodeRecord:
    """One episode: the return, the metric after every cycle (index 0: the initial sampling set),
    the sampling-set size after every cycle, and how many images each cycle queried/added/dropped."""

    agent: str
    scenario_seed: int
    reset_seed: int
    episode_return: float
    metric: list[float]
    max_precision: list[float]
    average_precision: list[float]
    sampling_set_size: list[int]
    n_queries: list[int] = field(default_factory=list)
    n_samples: list[int] = field(default_factory=list)
    n_added: list[int] = field(default_factory=list)
    n_dropped: list[int] = field(default_factory=list)
    n_removed: list[int] = field(default_factory=list)

    @property
    def final_metric(self) -> float:
        return self.metric[-1]

    @property
    def final_size(self) -> int:
        return self.sampling_set_size[-1]

    def to_dict(self) -> dict[str, Any]:
        d = dict(self.__dict__)
        d["final_metric"] = self.final_metric
        d["final_size"] = self.final_size
        return d


@dataclass
class JourneyRecord:
    """One ``SamplingSet-v2`` episode: its return (AP points), the whole-journey metric after
    section 0 and after every step (``metric``; ``journey_metric`` is the last, a fraction), and per
    step: the reward, its metric part and cost (points), the queries, samples per query, images
    added, dropped (by the agent) and removed (by the rule), the set's size and the tau used.
    ``section_novelty`` is filled by callers that note what the agent saw."""

    agent: str
    scenario_seed: int
    reset_seed: int
    episode_return: float
    journey_metric: float
    metric: list[float] = field(default_factory=list)
    rewards: list[float] = field(default_factory=list)
    reward_metric: list[float] = field(default_factory=list)
    reward_cost: list[float] = field(default_factory=list)
    n_queries: list[int] = field(default_factory=list)
    n_samples: list[int] = field(default_factory=list)
    n_added: list[int] = field(default_factory=list)
    n_dropped: list[int] = field(default_factory=list)
    n_removed: list[int] = field(default_factory=list)
    sampling_set_size: list[int] = field(default_factory=list)
    temperature: list[float] = field(default_factory=list)
    section_novelty: list[float] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def is_v2(env: gym.Env) -> bool:
    """Whether ``env`` (or the env it wraps) is a journey env (``SamplingSet-v2`` or ``-v3``)."""
    from selfhelp_env.envs.journey_env import JourneyEnv

    return isinstance(env.unwrapped, JourneyEnv)


def _act(policy: Any, obs: Any, state: Any, start: np.ndarray, deterministic: bool, u: Any) -> tuple[Any, Any]:
    """The policy's action (and recurrent state); mask-aware policies get the env's masks."""
    if hasattr(policy, "action_masks_fn"):
        return policy.predict(obs, state=state, episode_start=start, deterministic=deterministic,
                              action_masks=u.action_masks())
    return policy.predict(obs, state=state, episode_start=start, deterministic=deterministic)


def run_journey(env: gym.Env, policy: Any, reset_seed: int, agent: str = "agent", deterministic: bool = True,
                options: dict[str, Any] | None = None) -> JourneyRecord:
    """One full ``SamplingSet-v2`` episode of ``policy`` from ``reset(seed=reset_seed, options=options)``."""
    obs, info = env.reset(seed=int(reset_seed), options=options)
    u: Any = env.unwrapped  # a SelfHelp env (each version has its own attributes)
    key = f"journey_{u.reward_name}"
    rec = JourneyRecord(agent, int(info["scenario_seed"]), int(reset_seed), 0.0, float(info[key]),
                        metric=[float(info[key])], sampling_set_size=[int(info["sampling_set_size"])])
    state, start, done = None, np.ones((1,), dtype=bool), False
    while not done:
        action, state = _act(policy, obs, state, start, deterministic, u)
        start = np.zeros((1,), dtype=bool)
        obs, reward, terminated, truncated, info = env.step(action)
        done = terminated or truncated
        rec.rewards.append(float(reward))
        rec.metric.append(float(info[key]))
        rec.reward_metric.append(float(info["reward_metric"]))
        rec.reward_cost.append(float(info["reward_cost"]))
        rec.n_queries.append(int(info["n_queries"]))
        rec.n_samples.append(int(info["n_samples"]))
        rec.n_added.append(int(info["n_added"]))
        rec.n_dropped.append(len(info["dropped"]))
        rec.n_removed.append(len(info["removed"]))
        rec.sampling_set_size.append(int(info["sampling_set_size"]))
        rec.temperature.append(float(info["temperature"]))
    rec.episode_return = float(np.sum(rec.rewards))
    rec.journey_metric = rec.metric[-1]
    return rec


def run_episode(
    env: gym.Env,
    policy: Any,
    reset_seed: int,
    agent: str = "agent",
    deterministic: bool = True,
    options: dict[str, Any] | None = None,
) -> EpisodeRecord | JourneyRecord:
    """One full episode of ``policy`` (anything with an SB3-style ``predict``) from
    ``reset(seed=reset_seed, options=options)`` (a :class:`JourneyRecord` on ``SamplingSet-v2``)."""
    if is_v2(env):
        return run_journey(env, policy, reset_seed, agent, deterministic, options)
    obs, info = env.reset(seed=int(reset_seed), options=options)
    u: Any = env.unwrapped  # a SelfHelp env (each version has its own attributes)
    seed = info.get("scenario_seed", getattr(u, "scenario_seed", -1))
    rec = EpisodeRecord(
        agent=agent, scenario_seed=int(seed), reset_seed=int(reset_seed), episode_return=0.0,
        metric=[float(info[u.reward_name])], max_precision=[info["max_precision"]],
        average_precision=[info["average_precision"]], sampling_set_size=[info["sampling_set_size"]],
    )
    done = False
    state = None
    start = np.ones((1,), dtype=bool)
    while not done:
        action, state = _act(policy, obs, state, start, deterministic, u)
        start = np.zeros((1,), dtype=bool)
        obs, reward, terminated, truncated, info = env.step(action)
        done = terminated or truncated
        rec.episode_return += float(reward)
        rec.metric.append(float(info[u.reward_name]))
        rec.max_precision.append(info["max_precision"])
        rec.average_precision.append(info["average_precision"])
        rec.sampling_set_size.append(info["sampling_set_size"])
        rec.n_queries.append(info["n_queries"])
        rec.n_samples.append(info["n_samples"])
        rec.n_added.append(info["n_added"])
        rec.n_dropped.append(len(info.get("dropped", ())))
        rec.n_removed.append(len(info["removed"]))
    return rec


class MaskedModel:
    """Wraps an sb3-contrib ``MaskablePPO`` so :func:`run_episode` passes the env's action masks."""

    action_masks_fn = True

    def __init__(self, model: Any) -> None:
        self.model = model

    def predict(self, observation, state=None, episode_start=None, deterministic=True, action_masks=None):
        return self.model.predict(observation, state=state, episode_start=episode_start,
                                  deterministic=deterministic, action_masks=action_masks)


def make_env(env_id: str = ENV_ID_V0, **env_kwargs: Any) -> gym.Env:
    """``gym.make(env_id, **env_kwargs)``; a first positional argument that is not an env id is
    refused (``make_env(**kwargs)`` keeps meaning v0)."""
    if env_id not in (ENV_ID_V0, ENV_ID_V1, ENV_ID_V2):
        raise ValueError(f"env_id={env_id!r} is not allowed; choose one of {ENV_ID_V0!r}, {ENV_ID_V1!r}, {ENV_ID_V2!r}")
    return gym.make(env_id, **env_kwargs)


def evaluate(
    agent: str,
    make_policy: Callable[[gym.Env], Any],
    env_kwargs: dict[str, Any],
    scenario_seeds: list[int],
    reset_seeds: list[int],
    progress: Any = None,
    env_id: str = ENV_ID_V0,
) -> list[EpisodeRecord | JourneyRecord]:
    """Every (scenario seed, reset seed) episode of one agent; ``progress`` is a tqdm bar or None.

    v1 and v2: one env over the pool ``scenario_seeds``, each episode pinned to its scenario; the same
    (scenario, reset seed) gives every agent the same initial sampling set (paired comparisons).
    """
    out = []
    if env_id in (ENV_ID_V1, ENV_ID_V2):
        env = make_env(env_id, **{**env_kwargs, "scenario_seeds": [int(s) for s in scenario_seeds]})
        policy = make_policy(env)
        for s in scenario_seeds:
            for r in reset_seeds:
                out.append(run_episode(env, policy, r, agent=agent, options={"scenario_seed": int(s)}))
                if progress is not None:
                    progress.update(1)
        env.close()
        return out
    for s in scenario_seeds:
        env = make_env(env_id, **{**env_kwargs, "scenario_seed": int(s)})
        policy = make_policy(env)
        for r in reset_seeds:
            out.append(run_episode(env, policy, r, agent=agent))
            if progress is not None:
                progress.update(1)
        env.close()
    return out
