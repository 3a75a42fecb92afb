"""Reference policies of ``SelfHelp/SamplingSet-v2`` and their evaluation over journeys.

Every policy has stable-baselines3's ``predict(obs, state=None, episode_start=None,
deterministic=True) -> (action, state)`` and works in both action modes.

Observation-only (what a learnt agent could also do):

- ``paper`` — :class:`selfhelp_env.agents.policies.PaperPolicy`: Algorithm 1, the ``k`` most novel
  candidates, ``n`` samples each (the env's ``paper_action``: base tau, never a drop; the env's
  fixed rule trims once the budget is reached).
- ``random`` — :class:`selfhelp_env.agents.policies.RandomPolicy` (uniform over the masked action
  values): the 0 of the normalised score.
- :class:`ConstantPolicy` — one fixed action; :func:`tune_constant` picks the best of a grid on
  TRAINING journeys.
- :class:`SchedulePolicy` — one action per step index (open loop); :func:`tune_schedule` tunes it
  on TRAINING journeys by coordinate ascent from the best constant.
- :class:`HeuristicPolicy` — a fixed rule on the observation (no tuned parameter): query a share
  of the candidates equal to the topic distance between the last section and the set, and, when
  the set is nearly full, drop the slots that hold little of the journey's retrieval mass.

PRIVILEGED (they call the env's ``lookahead``: the true metric and the future draws):

- :class:`GridOracle` — receding horizon over plans: every constant of a grid played to the end,
  plus the tuned constant and schedule when given; it plays the first action of the best plan and
  re-plans. The plan in hand can only keep or raise its value, so on every episode its return is
  at least that of every plan it holds (exactly: the same draws).
- :class:`GreedyLookahead` — one-step greedy: candidates (select mode; counts mode: the number of
  candidates) and drops one by one, then samples and tau, each kept if the step's reward rises.
- :class:`RecedingGreedy` — each grid action played for the next ``horizon`` steps; the best first.

The *reference* of an episode is the best of the three privileged returns on it
(:func:`evaluate_references`); scores are normalised 0 = random, 1 = reference
(:func:`normalised_scores`).
"""

from __future__ import annotations

import functools
import json
import logging
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from selfhelp_env import ENV_IDS, _config
from selfhelp_env._io import write_json_atomic
from selfhelp_env.agents.policies import TUNING_RESET_SEED, PaperPolicy, RandomPolicy
from selfhelp_env.agents.rollout import JourneyRecord, run_journey

log = logging.getLogger(__name__)

__all__ = ["PaperPolicy", "RandomPolicy", "ConstantPolicy", "SchedulePolicy", "HeuristicPolicy", "RebuildPolicy",
           "GridOracle", "RecedingGreedy", "GreedyLookahead", "TrackingPolicy", "action_grid", "action_grid_v3",
           "default_grid", "run_episode", "tune_constant", "tune_schedule", "tune_phases", "tune_rebuild",
           "tracking_set", "Tuned", "reference_factories", "evaluate_references", "normalised_scores"]

ENV_ID_V2 = ENV_IDS["v2"]
#: the references :func:`evaluate_references` reports (``reference`` = best privileged per episode)
REFERENCES = ("paper", "random", "best_constant", "best_schedule", "heuristic", "reference")
PRIVILEGED = ("grid_oracle", "greedy", "receding")
#: SamplingSet-v3's: the closed-loop ``rebuild`` rule instead of v2's heuristic; the privileged
#: ones a set tracking the true district kind and a one-step receding lookahead (v2's grid oracle
#: and greedy lookahead cost two orders of magnitude more on v3's 79-step episodes)
REFERENCES_V3 = ("paper", "random", "best_constant", "best_schedule", "rebuild", "reference")
PRIVILEGED_V3 = ("tracking", "receding")


def _u(env: gym.Env) -> Any:
    u = env.unwrapped
    if not hasattr(u, "lookahead") or not hasattr(u, "tau_factors"):
        raise ValueError(f"env={type(u).__name__} is not a SamplingSet-v2 environment")
    return u


def action_grid(env: gym.Env, k_values: Sequence[int] | None = None, n_values: Sequence[int] | None = None,
                drop_values: Sequence[int] | None = None, tau_levels: Sequence[int] | None = None) -> list[tuple[int, ...]]:
    """Actions ``paper_action(k, n, d, level)`` over a grid (default: k in {0, k/2, k, 2k}, n in
    {n/2, n, 2n}, d in {0, K}, tau levels base-1..base+1; clipped to the action space), the paper's
    action always included; querying nothing is one action per drop count. Cheapest first."""
    u = _u(env)
    ks = sorted({0, u.k_novel // 2, u.k_novel, 2 * u.k_novel} if k_values is None else set(k_values))
    ns = sorted({max(1, u.n_samples // 2), u.n_samples, 2 * u.n_samples} if n_values is None else set(n_values))
    ds = sorted({0, u.n_drop_slots} if drop_values is None else set(drop_values))
    b, top = u.base_tau_level, len(u.tau_factors) - 1
    ls = sorted({max(0, b - 1), b, min(top, b + 1)} if tau_levels is None else set(tau_levels))
    out = {tuple(u.paper_action().tolist())}
    for k in ks:
        for d in ds:
            for n in (ns if k > 0 else ns[:1]):
                for lv in (ls if k > 0 else [b]):
                    out.add(tuple(u.paper_action(min(k, u.n_candidates), min(n, u.max_samples), d, lv).tolist()))
    return sorted(out, key=lambda a: (_work(u, a), a))


def _work(u: Any, a: Sequence[int]) -> int:
    """Draws an action asks for (queries x samples): the tie-break toward cheaper actions."""
    arr = np.asarray(a)
    q = arr[0] if u.action_mode == "counts" else arr[: u.n_candidates].sum()
    n = a[1] if u.action_mode == "counts" else a[-2]
    return int(q) * int(n)


def action_grid_v3(env: gym.Env) -> list[tuple[int, ...]]:
    """SamplingSet-v3's constant grid (decisions every few images, a budget of one to two kinds):
    fetch nothing; or query half or all of the ``N`` candidates with n in {1, 2, 5, 20} samples
    each, dropping first 0, ``B / 4`` or all of the slots (clipped to ``K``); base tau; plus the
    paper's action. Cheapest first."""
    u = _u(env)
    b = u.base_tau_level
    out = {tuple(u.paper_action(0, 0, 0, b).tolist()), tuple(u.paper_action().tolist())}
    for k in sorted({max(1, u.n_candidates // 2), u.n_candidates}):
        for n in (1, 2, 5, 20):
            for d in sorted({0, u.budget // 4, u.n_drop_slots}):
                out.add(tuple(u.paper_action(k, min(n, u.max_samples), min(d, u.n_drop_slots), b).tolist()))
    return sorted(out, key=lambda a: (_work(u, a), a))


def default_grid(env: gym.Env) -> list[tuple[int, ...]]:
    """The constant grid of the env's version: :func:`action_grid_v3` when it decides every
    ``interval`` images, else :func:`action_grid`."""
    return action_grid(env) if getattr(_u(env), "interval", None) is None else action_grid_v3(env)


# ----------------------------------------------------------------------------------------------
# observation-only policies


class ConstantPolicy:
    """One fixed action (an element of the env's action space)."""

    name = "constant"

    def __init__(self, env: gym.Env, action: Sequence[int]) -> None:
        a = np.asarray(action, dtype=np.int64)
        if not env.action_space.contains(a):
            raise ValueError(f"action={list(action)!r} is not in the action space {env.action_space}")
        self.action = a

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        return self.action.copy(), state


class SchedulePolicy:
    """One action per step index, read from the observation's ``progress`` (open loop)."""

    name = "schedule"

    def __init__(self, env: gym.Env, actions: Sequence[Sequence[int]]) -> None:
        u = _u(env)
        self.actions = [np.asarray(a, dtype=np.int64) for a in actions]
        if not self.actions or not all(env.action_space.contains(a) for a in self.actions):
            raise ValueError(f"actions must be elements of {env.action_space} (one per step); got {len(self.actions)}")
        if len(self.actions) != u.n_steps and getattr(u, "interval", None) is None:
            raise ValueError(f"actions must be {u.n_steps} elements of {env.action_space}; got {len(self.actions)}")
        self.n_steps = u.n_steps

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """Step ``t`` of an ``n``-step episode plays ``actions[t * len(actions) // n]`` (the same
        step when the lengths agree; journeys of other lengths play the schedule stretched)."""
        t = int(round(float(np.asarray(observation["progress"]).ravel()[0]) * self.n_steps))
        t = min(t, self.n_steps - 1)
        return self.actions[t * len(self.actions) // self.n_steps].copy(), state


class HeuristicPolicy:
    """A fixed rule on the observation only (no tuned parameter; decided before any result):

    - queries: ``round(N_real * TV)``, the share of the real candidates equal to the total-variation
      distance ``TV = 0.5 * |section_topics - sampling_set_topics|_1`` between the last section
      and the set (0: the set looks like the section, query nothing; 1: query every candidate);
    - samples: the preset's ``n``; tau: the base level;
    - drops, only when the set is at least 90 % full: the real slots whose share of the journey's
      retrieval mass (``drop_journey_need``) is below half an even share, ``0.5 / |SS|`` (counts
      mode: that many of the first slots).
    """

    name = "heuristic"
    FULL = 0.9
    NEED_SHARE = 0.5

    def __init__(self, env: gym.Env) -> None:
        u = _u(env)
        self.mode, self.N, self.K = u.action_mode, u.n_candidates, u.n_drop_slots
        self.n, self.level, self.budget = min(u.n_samples, u.max_samples), u.base_tau_level, u.budget

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        o = {k: np.asarray(v, dtype=np.float64).ravel() for k, v in observation.items()}
        tv = 0.5 * float(np.abs(o["section_topics"] - o["sampling_set_topics"]).sum())
        n_real = int(o["candidate_mask"].sum())
        q = int(round(n_real * min(1.0, tv)))
        size = o["sampling_set_size"][0]
        drop = np.zeros(self.K, dtype=bool)
        if size >= self.FULL:
            share = self.NEED_SHARE / max(1.0, size * self.budget)
            drop = (o["drop_mask"] > 0) & (o["drop_journey_need"] < share)
        if self.mode == "counts":
            return np.array([q, self.n, int(drop.sum()), self.level], dtype=np.int64), state
        a = np.zeros(self.N + self.K + 2, dtype=np.int64)
        a[:q] = 1
        a[self.N: self.N + self.K] = drop
        a[-2:] = self.n, self.level
        return a, state


class RebuildPolicy:
    """SamplingSet-v3's closed-loop rule on the observation only, with one threshold (tuned on
    TRAINING journeys by :func:`tune_rebuild`): when the mean novelty of the last interval's real
    candidates (``candidate_novelty``) is at least ``threshold``, rebuild the set from them (query
    every real candidate with ``ceil(B / N_real)`` samples each, the draws that fill one budget,
    and drop every real slot first; base tau); otherwise fetch nothing. Novel images mean the set
    no longer explains the place the robot is in."""

    name = "rebuild"

    def __init__(self, env: gym.Env, threshold: float) -> None:
        u = _u(env)
        self.threshold = _config.check_float("threshold", threshold, 0.0, 1.0)
        self.mode, self.N, self.K, self.budget = u.action_mode, u.n_candidates, u.n_drop_slots, u.budget
        self.level, self.max_samples = u.base_tau_level, u.max_samples

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        o = {k: np.asarray(v, dtype=np.float64).ravel() for k, v in observation.items()}
        real = o["candidate_mask"] > 0
        n_real, k_real = int(real.sum()), int((o["drop_mask"] > 0).sum())
        fire = n_real > 0 and float(o["candidate_novelty"][real].mean()) >= self.threshold
        q, d = (n_real, k_real) if fire else (0, 0)
        n = min(self.max_samples, -(-self.budget // max(1, n_real))) if fire else 0
        if self.mode == "counts":
            return np.array([q, n, d, self.level], dtype=np.int64), state
        a = np.zeros(self.N + self.K + 2, dtype=np.int64)
        a[:q] = 1
        a[self.N: self.N + d] = 1
        a[-2:] = n, self.level
        return a, state


# ----------------------------------------------------------------------------------------------
# privileged policies (the env's lookahead)


class GridOracle:
    """Receding horizon over plans (PRIVILEGED; see the module docstring).

    Args:
        env: a ``SamplingSet-v2`` env (or a wrapper).
        grid: constant actions (default :func:`action_grid`).
        constants: more constant actions to hold as plans (e.g. the tuned best constant).
        schedules: open-loop schedules (one action per step) to hold as plans.
    """

    name = "grid_oracle"

    def __init__(self, env: gym.Env, grid: Sequence[Sequence[int]] | None = None,
                 constants: Sequence[Sequence[int]] = (), schedules: Sequence[Sequence[Sequence[int]]] = ()) -> None:
        self.env = _u(env)
        acts = list(action_grid(env) if grid is None else grid) + [tuple(np.asarray(c).tolist()) for c in constants]
        self.constants = [np.asarray(a, dtype=np.int64) for a in dict.fromkeys(tuple(map(int, a)) for a in acts)]
        self.schedules = [[np.asarray(a, dtype=np.int64) for a in s] for s in schedules]
        for s in self.schedules:
            if len(s) != self.env.n_steps:
                raise ValueError(f"a schedule has {len(s)} actions; the env has {self.env.n_steps} steps")

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        u = self.env
        t, left = u.step_index, u.steps_left
        plans = [[c] * left for c in self.constants] + [s[t:] for s in self.schedules]
        values = [u.lookahead(p) for p in plans]
        return plans[int(np.argmax(values))][0].copy(), state  # argmax keeps the first (cheapest) of ties


class RecedingGreedy:
    """Each grid action played for the next ``horizon`` steps; plays the best one (PRIVILEGED)."""

    name = "receding"

    def __init__(self, env: gym.Env, horizon: int = 3, grid: Sequence[Sequence[int]] | None = None) -> None:
        self.env = _u(env)
        self.horizon = _config.check_int("horizon", horizon, 1)
        self.grid = [np.asarray(a, dtype=np.int64) for a in (action_grid(env) if grid is None else grid)]

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        h = min(self.horizon, self.env.steps_left)
        values = [self.env.lookahead([a] * h) for a in self.grid]
        return self.grid[int(np.argmax(values))].copy(), state


class GreedyLookahead:
    """One-step greedy on the true reward (PRIVILEGED). Starting from "query nothing, drop nothing,
    the preset's n, base tau", it tries, keeping each change that raises the step's reward: every
    real candidate in novelty order (select mode: toggled on one at a time; counts mode: the number
    queried raised one at a time), every real drop slot likewise, then each sample count of
    ``n_values`` and each tau level."""

    name = "greedy"

    def __init__(self, env: gym.Env, n_values: Sequence[int] | None = None) -> None:
        u = self.env = _u(env)
        self.n_values = sorted({max(1, u.n_samples // 2), u.n_samples, 2 * u.n_samples} if n_values is None
                               else set(n_values))
        self.n_values = [min(n, u.max_samples) for n in self.n_values]

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        u = self.env
        a = u.paper_action(0, u.n_samples, 0)
        best = u.lookahead(a)
        heads = np.split(u.action_masks(), np.cumsum(u.action_space.nvec)[:-1])
        n_real = int(np.asarray(observation["candidate_mask"]).sum())
        k_real = int(np.asarray(observation["drop_mask"]).sum())

        def attempt(index: int, value: int) -> None:
            nonlocal a, best
            b = a.copy()
            b[index] = value
            r = u.lookahead(b)
            if r > best:
                a, best = b, r

        if u.action_mode == "counts":
            for head in (0, 2):  # more candidates (drops) while it pays, up to the masked maximum
                for value in range(1, int(np.flatnonzero(heads[head]).max()) + 1):
                    before = best
                    attempt(head, value)
                    if best == before:
                        break
        else:
            for i in range(n_real):
                attempt(i, 1)
            for j in range(k_real):
                attempt(u.n_candidates + j, 1)
        ni = 1 if u.action_mode == "counts" else a.size - 2
        for n in self.n_values:
            attempt(ni, n)
        for lv in range(len(u.tau_factors)):
            attempt(a.size - 1, lv)
        return a, state


def tracking_set(repo_kinds: np.ndarray, kind: str, budget: int, rng: np.random.Generator) -> np.ndarray:
    """``budget`` repository images of district kind ``kind`` drawn uniformly (all of them, topped
    up uniformly from the others, when it has fewer): a set made for the place being driven."""
    kinds = np.asarray(repo_kinds).astype(str)
    own = np.flatnonzero(kinds == str(kind))
    if own.size >= budget:
        return np.sort(rng.choice(own, size=budget, replace=False))
    rest = np.setdiff1d(np.arange(kinds.size), own)
    return np.sort(np.concatenate([own, rng.choice(rest, size=budget - own.size, replace=False)]))


class TrackingPolicy:
    """PRIVILEGED (SamplingSet-v3): the set tracks the true district kind. Before each step whose
    images are mostly of another kind than the set was made for, the env's set is replaced
    (``set_sampling_set``) by :func:`tracking_set` of that kind (its new images charged as
    transferred); the action fetches nothing. Draws come from ``default_rng([seed, journey])``."""

    name = "tracking"

    def __init__(self, env: gym.Env, seed: int = 0) -> None:
        self.env = _u(env)
        self.seed = int(seed)
        self._kind: str | None = None
        self._rng: np.random.Generator | None = None

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        u = self.env
        t = u.step_index
        if t == 0 or self._rng is None:
            self._rng, self._kind = np.random.default_rng([self.seed, int(u.scenario_seed)]), None
        kind = str(u.unit_kinds[t + 1])
        if kind != self._kind:
            e = u.entry
            kinds = e.repo_kinds if e.repo_kinds is not None else e.repo_styles
            u.set_sampling_set(tracking_set(kinds, kind, u.budget, self._rng))
            self._kind = kind
        return u.paper_action(0, 0, 0), state


# ----------------------------------------------------------------------------------------------
# rollouts, tuning on training journeys, evaluation


#: one episode of a reference (the v2 record of :mod:`selfhelp_env.agents.rollout`)
EpisodeResult = JourneyRecord


def run_episode(env: gym.Env, policy: Any, reset_seed: int, scenario_seed: int | None = None,
                agent: str = "agent") -> JourneyRecord:
    """One whole episode of ``policy`` from ``reset(seed=reset_seed)``, the journey pinned if given
    (:func:`selfhelp_env.agents.rollout.run_journey`: recurrent states, episode starts and, for
    mask-aware agents, the action masks are passed)."""
    opts = None if scenario_seed is None else {"scenario_seed": int(scenario_seed)}
    return run_journey(env, policy, reset_seed, agent=agent, options=opts)


def _check_training(seeds: Any) -> tuple[int, ...]:
    from selfhelp_env.scenario import training_seeds

    return training_seeds(seeds, "train_seeds", "train_seeds hold seeds", "references are tuned on training journeys only")


def _tuning_envs(env_kwargs: Mapping[str, Any], seeds: tuple[int, ...], episodes: int,
                 env_id: str = ENV_ID_V2) -> list[Any]:
    """One reset env per (training journey, tuning episode), each at its first step."""
    _config.check_int("episodes", episodes, 1)
    envs = []
    for s in seeds:
        for e in range(episodes):
            u = gym.make(env_id, **{**env_kwargs, "scenario_seeds": [int(s)]}).unwrapped
            u.reset(seed=TUNING_RESET_SEED + e)
            envs.append(u)
    return envs


@dataclass(frozen=True)
class Tuned:
    """A tuned open-loop reference (``kind`` "constant": one action; "schedule": one per step) and
    how it was chosen."""

    kind: str
    actions: list[list[Any]]  # int actions; a rebuild rule's: [[threshold]]
    env_kwargs: dict[str, Any]
    train_seeds: tuple[int, ...]
    episodes_per_seed: int
    mean_return: float
    criterion: str
    grid_return: dict[str, float] = field(default_factory=dict)
    command: str = ""  # the command that tuned it, when a command did

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["train_seeds"] = list(self.train_seeds)
        return d

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        return write_json_atomic(path, self.to_dict(), sort_keys=True, default=str)

    @classmethod
    def load(cls, path: str | Path) -> Tuned:
        d = json.loads(Path(path).read_text())
        d["train_seeds"] = tuple(d["train_seeds"])
        return cls(**d)


def _best(values: Mapping[tuple[int, ...], float], u: Any) -> tuple[int, ...]:
    """The highest mean return; ties: the cheaper action, then the smaller tuple."""
    return max(values, key=lambda a: (values[a], -_work(u, a), tuple(-x for x in a)))


def tune_constant(env_kwargs: Mapping[str, Any], train_seeds: Any = "train", episodes: int = 2,
                  grid: Sequence[Sequence[int]] | None = None, progress: bool = False, env_id: str = ENV_ID_V2) -> Tuned:
    """The constant action of highest mean return over training journeys x tuning episodes (reset
    seeds ``TUNING_RESET_SEED + e``; the same episodes for every grid action, so the comparison is
    paired). Non-training seeds are refused."""
    seeds = _check_training(train_seeds)
    envs = _tuning_envs(env_kwargs, seeds, episodes, env_id)
    u = envs[0]
    acts = [tuple(int(x) for x in a) for a in (default_grid(u) if grid is None else grid)]
    bar = _bar(progress, len(acts) * len(envs), "best constant")
    mean = {}
    for a in acts:
        mean[a] = float(np.mean([e.lookahead([np.asarray(a)] * e.steps_left) for e in envs]))
        bar.update(len(envs))
    bar.close()
    best = _best(mean, u)
    log.info("best constant %s (mean training return %.3f)", best, mean[best])
    return Tuned("constant", [list(best)], _resolved(u, env_kwargs), seeds, int(episodes), mean[best],
                 "highest mean return over training journeys x tuning episodes; ties: fewer draws",
                 {",".join(map(str, a)): v for a, v in mean.items()})


def tune_schedule(env_kwargs: Mapping[str, Any], train_seeds: Any = "train", episodes: int = 2,
                  grid: Sequence[Sequence[int]] | None = None, start: Sequence[int] | None = None,
                  passes: int = 2, progress: bool = False, env_id: str = ENV_ID_V2) -> Tuned:
    """The open-loop schedule (one action per step index) of highest mean training return, by
    coordinate ascent: from ``start`` (default: the best constant of ``grid``) every step in turn
    takes the grid action that maximises the mean return with the other steps fixed, for
    ``passes`` passes (or until a pass changes nothing). Paired episodes as :func:`tune_constant`."""
    seeds = _check_training(train_seeds)
    passes = _config.check_int("passes", passes, 1)
    u0 = _tuning_envs(env_kwargs, seeds[:1], 1, env_id)[0]
    acts = [tuple(int(x) for x in a) for a in (default_grid(u0) if grid is None else grid)]
    if start is None:
        start = tune_constant(env_kwargs, seeds, episodes, acts, env_id=env_id).actions[0]
    sched = [tuple(int(x) for x in start)] * u0.n_steps
    mean = float("nan")
    bar = _bar(progress, passes * u0.n_steps, "best schedule")
    for _ in range(passes):
        changed = False
        envs = _tuning_envs(env_kwargs, seeds, episodes, env_id)
        done = np.zeros(len(envs))  # the return of the steps already played
        for t in range(u0.n_steps):
            tail = [np.asarray(a) for a in sched[t + 1:]]

            def value(a: tuple[int, ...]) -> float:
                return float(np.mean(done + [e.lookahead([np.asarray(a)] + tail) for e in envs]))  # noqa: B023  (called in this step only)

            vals = {a: value(a) for a in acts}
            if sched[t] not in vals:
                vals[sched[t]] = value(sched[t])
            best = _best(vals, u0) if max(vals.values()) > vals[sched[t]] else sched[t]
            changed |= best != sched[t]
            sched[t] = best
            mean = vals[best]  # the whole schedule's mean return
            done += [e.step(np.asarray(best))[1] for e in envs]
            bar.update(1)
        if not changed:
            break
    bar.close()
    return Tuned("schedule", [list(a) for a in sched], _resolved(u0, env_kwargs), seeds, int(episodes), mean,
                 f"coordinate ascent over steps ({passes} passes at most) of the mean return over training "
                 "journeys x tuning episodes, from the best constant; a step changes only if it gains")


def tune_phases(env_kwargs: Mapping[str, Any], phases: int, grid: Sequence[Sequence[int]],
                train_seeds: Any = "train", episodes: int = 1, start: Sequence[int] | None = None,
                passes: int = 1, progress: bool = False, env_id: str = ENV_ID_V2) -> Tuned:
    """The open-loop schedule of highest mean training return among those constant on each of
    ``phases`` equal runs of steps (step ``t`` in phase ``t * phases // n_steps``), by coordinate
    ascent over the phases from ``start`` (default: the grid's best constant): each phase in turn
    takes the grid action that maximises the mean return with the others fixed, for ``passes``
    passes (or until a pass changes nothing). Paired episodes as :func:`tune_constant`; the
    returned actions are per step (a :class:`SchedulePolicy`'s)."""
    seeds = _check_training(train_seeds)
    phases = _config.check_int("phases", phases, 1)
    passes = _config.check_int("passes", passes, 1)
    envs = _tuning_envs(env_kwargs, seeds, episodes, env_id)
    u = envs[0]
    acts = [tuple(int(x) for x in a) for a in grid]
    n = u.n_steps

    def value(plan: Sequence[tuple[int, ...]]) -> float:
        return float(np.mean([e.lookahead([np.asarray(plan[t * phases // e.n_steps]) for t in range(e.n_steps)])
                              for e in envs]))

    if start is None:
        start = _best({a: value([a] * phases) for a in acts}, u)
    plan = [tuple(int(x) for x in start)] * phases
    mean = value(plan)
    bar = _bar(progress, passes * phases, f"schedule of {phases} phases")
    for _ in range(passes):
        changed = False
        for p in range(phases):
            vals = {a: value(plan[:p] + [a] + plan[p + 1:]) for a in acts if a != plan[p]}
            vals[plan[p]] = mean
            best = _best(vals, u) if max(vals.values()) > mean else plan[p]
            changed |= best != plan[p]
            plan[p], mean = best, vals[best]
            bar.update(1)
        if not changed:
            break
    bar.close()
    return Tuned("schedule", [list(plan[t * phases // n]) for t in range(n)], _resolved(u, env_kwargs), seeds,
                 int(episodes), mean,
                 f"coordinate ascent ({passes} passes at most) over {phases} equal phases of steps, each one grid "
                 "action, of the mean return over training journeys x tuning episodes, from the best constant; "
                 "a phase changes only if it gains",
                 {"phases": float(phases)})


#: the thresholds :func:`tune_rebuild` tries (mean candidate novelty, in [0, 1])
REBUILD_THRESHOLDS = tuple(round(0.05 * i, 2) for i in range(1, 20))


def tune_rebuild(env_kwargs: Mapping[str, Any], train_seeds: Any = "train", episodes: int = 1,
                 thresholds: Sequence[float] = REBUILD_THRESHOLDS, progress: bool = False,
                 env_id: str = ENV_ID_V2) -> Tuned:
    """The :class:`RebuildPolicy` threshold of highest mean return over training journeys x tuning
    episodes (paired as :func:`tune_constant`); ties: the higher threshold (fewer rebuilds). The
    threshold is stored as the one entry of ``actions``."""
    seeds = _check_training(train_seeds)
    _config.check_int("episodes", episodes, 1)
    env = gym.make(env_id, **{**env_kwargs, "scenario_seeds": list(seeds)})
    mean: dict[float, float] = {}
    bar = _bar(progress, len(thresholds) * len(seeds) * episodes, "rebuild threshold")
    try:
        for th in thresholds:
            policy = RebuildPolicy(env, float(th))
            r = []
            for s in seeds:
                for e in range(episodes):
                    r.append(run_episode(env, policy, TUNING_RESET_SEED + e, s, agent="rebuild").episode_return)
                    bar.update(1)
            mean[float(th)] = float(np.mean(r))
    finally:
        env.close()
        bar.close()
    best = max(mean, key=lambda t: (mean[t], t))
    return Tuned("rebuild", [[best]], _resolved(env.unwrapped, env_kwargs), seeds, int(episodes), mean[best],
                 "highest mean return over training journeys x tuning episodes of the rebuild rule's one threshold; "
                 "ties: the higher threshold", {str(t): v for t, v in mean.items()})


def _resolved(u: Any, env_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    return {**env_kwargs, "budget": u.budget, "sample_cost": u.sample_cost, "n_steps": u.n_steps,
            "action_mode": u.action_mode}


class _NoBar:
    def update(self, n: int = 1) -> None:
        pass

    def close(self) -> None:
        pass


def _bar(progress: bool, total: int, desc: str) -> Any:
    if not progress:
        return _NoBar()
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=desc, unit="episode" if "constant" in desc else "step")


def reference_factories(constant: Sequence[int] | None = None, schedule: Sequence[Sequence[int]] | None = None,
                        n_random: int = 1, threshold: float | None = None, version: str = "v2"
                        ) -> dict[str, Callable[[gym.Env], Any]]:
    """``make_policy(env)`` of every reference (observation-only ones by :data:`REFERENCES` name,
    privileged ones by :data:`PRIVILEGED` name; ``version="v3"``: :data:`REFERENCES_V3` and
    :data:`PRIVILEGED_V3`). ``constant``/``schedule``/``threshold``: the tuned actions and the
    rebuild rule's threshold (without them ``best_constant``/``best_schedule``/``rebuild`` are
    left out)."""
    _config.check_choice("version", version, ("v2", "v3"))
    out: dict[str, Callable[[gym.Env], Any]] = {"paper": PaperPolicy}
    if version == "v2":
        out["heuristic"] = HeuristicPolicy
    for i in range(n_random):
        out["random" if n_random == 1 else f"random/s{i}"] = functools.partial(RandomPolicy, seed=i)
    if constant is not None:
        out["best_constant"] = lambda env: ConstantPolicy(env, constant)
    if schedule is not None:
        out["best_schedule"] = lambda env: SchedulePolicy(env, schedule)
    if version == "v3":
        if threshold is not None:
            out["rebuild"] = lambda env: RebuildPolicy(env, threshold)
        out["tracking"] = TrackingPolicy
        out["receding"] = lambda env: RecedingGreedy(env, horizon=1, grid=_receding_grid_v3(env, constant))
        return out
    out["grid_oracle"] = lambda env: GridOracle(env, constants=[constant] if constant is not None else (),
                                                schedules=[schedule] if schedule is not None else ())
    out["greedy"] = GreedyLookahead
    out["receding"] = RecedingGreedy
    return out


def _receding_grid_v3(env: gym.Env, constant: Sequence[int] | None) -> list[tuple[int, ...]]:
    """v3's receding grid: fetch nothing, or query every candidate with 2 or 20 samples, dropping
    none or every slot, and the tuned constant (a one-step lookahead each, every step)."""
    u = _u(env)
    b = u.base_tau_level
    out = {tuple(u.paper_action(0, 0, 0, b).tolist())}
    for n in (2, 20):
        for d in (0, u.n_drop_slots):
            out.add(tuple(u.paper_action(u.n_candidates, min(n, u.max_samples), d, b).tolist()))
    if constant is not None:
        out.add(tuple(int(x) for x in constant))
    return sorted(out, key=lambda a: (_work(u, a), a))


def evaluate_references(env_kwargs: Mapping[str, Any], journeys: Any, episodes: int = 5,
                        constant: Sequence[int] | None = None, schedule: Sequence[Sequence[int]] | None = None,
                        names: Sequence[str] | None = None, progress: bool = False, env_id: str = ENV_ID_V2,
                        threshold: float | None = None) -> tuple[dict[str, np.ndarray], list[EpisodeResult]]:
    """Every reference on every (journey, reset seed ``0..episodes-1``): returns
    ``({name: (journeys, episodes) returns in AP points}, records)``, with ``reference`` the
    per-episode maximum of the privileged ones. The same (journey, reset seed) gives every policy
    the same warm start. ``names`` limits the policies run (default: all of
    :func:`reference_factories`)."""
    from selfhelp_env.scenario import resolve_seeds

    journeys = resolve_seeds(journeys, "journeys")
    episodes = _config.check_int("episodes", episodes, 1)
    version = "v3" if env_id.endswith("-v3") else "v2"
    factories = reference_factories(constant, schedule, threshold=threshold, version=version)
    names = list(factories) if names is None else list(names)
    unknown = sorted(set(names) - set(factories))
    if unknown:
        raise ValueError(f"names {unknown} are not references here; allowed: {', '.join(factories)}")
    env = gym.make(env_id, **{**env_kwargs, "scenario_seeds": list(journeys)})
    bar = _bar(progress, len(names) * len(journeys) * episodes, "references")
    returns: dict[str, np.ndarray] = {}
    records: list[EpisodeResult] = []
    try:
        for name in names:
            policy = factories[name](env)
            r = np.empty((len(journeys), episodes))
            for i, s in enumerate(journeys):
                for e in range(episodes):
                    rec = run_episode(env, policy, e, s, agent=name)
                    r[i, e] = rec.episode_return
                    records.append(rec)
                    bar.update(1)
            returns[name] = r
    finally:
        env.close()
        bar.close()
    held = [returns[n] for n in (PRIVILEGED_V3 if version == "v3" else PRIVILEGED) if n in returns]
    if held:
        returns["reference"] = np.max(np.stack(held), axis=0)
    return returns, records


def normalised_scores(returns: Mapping[str, np.ndarray], random: str = "random", reference: str = "reference"
                      ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Per-episode scores ``(journeys, episodes)`` normalised per journey, 0 = random's mean return
    on the journey, 1 = the reference's (:func:`selfhelp_env.agents.scores.normalise`; journeys
    where the reference does not beat random are dropped and listed)."""
    from selfhelp_env.agents.scores import normalise

    scores, info = normalise({k: np.asarray(v, dtype=float).T for k, v in returns.items()}, random, reference)
    return {k: v.T for k, v in scores.items()}, info
