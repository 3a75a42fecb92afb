"""The base of every SamplingSet environment (:class:`SelfHelpEnv`): what v0, v1 and the journey
env (v2, v3) share. It is the Gymnasium loop around Algorithm 1's state (the subclass's
``evolution``): ``reset`` (option checks, a pool entry drawn or pinned by
``options={"scenario_seed": s}``, the initial sampling set), ``step`` (episode-over checks, the
reward as the subclass's gain minus cost), pickling (the episode state only; the scenario arrays
are re-attached per process), the privileged ``lookahead`` on a copy of the state, the step record
(:class:`StepRecord`) and its ``info`` keys, and the pieces of action decoding, masks and the
paper's action that every version repeats. docs/INTERFACES.md, "The env base", lists what a
subclass provides.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from selfhelp_env import _config
from selfhelp_env.envs._common import check_options, index_list
from selfhelp_env.evolution import SamplingSetEvolution

#: the ``reset`` option pinning a pool entry
SCENARIO_SEED = "scenario_seed"
#: the ``reset`` option giving the initial sampling set (repository indices)
INITIAL_SAMPLING_SET = "initial_sampling_set"

Obs = dict[str, np.ndarray]


@dataclass(frozen=True)
class StepRecord:
    """What the last step did (for ``info`` and rendering): the route section it observed (v0, v1;
    empty in the journey env), the queries (route indices), the repository images added, dropped
    by the agent and removed by the rule, the samples per query, the retrieval exponent (journey
    env) and the ignored sub-actions."""

    section: np.ndarray
    queries: np.ndarray
    added: np.ndarray
    dropped: np.ndarray
    removed: np.ndarray
    n_samples: int
    ignored: int
    temperature: float = 0.0

    @classmethod
    def empty(cls, section: np.ndarray | None = None) -> StepRecord:
        """The record of a reset: nothing done (``section``: the section shown, default none)."""
        z = np.zeros(0, dtype=np.int64)
        return cls(z if section is None else section, z, z, z, z, 0, 0)


class PickledStepRecord(StepRecord):
    """A :class:`StepRecord` unpickled from a checkpoint whose envs pickled their step records as
    ``_StepRecord`` of their own modules (``envs.journey_env``, ``envs.legacy.sampling_set_v1``; the
    journey env's had no ``section``): those names resolve to this class, which fills in what the
    old record lacks, so such training runs continue."""

    def __setstate__(self, state: dict[str, Any]) -> None:
        state = {"section": np.zeros(0, dtype=np.int64), "temperature": 0.0, **state}
        object.__setattr__(self, "__dict__", state)


def _ints(a: Any) -> tuple[Any, ...]:
    """An index array as a tuple of ints (vector envs batch ndarray infos by shape)."""
    return tuple(np.asarray(a).tolist())


class SelfHelpEnv(gym.Env):
    """The shared Gymnasium loop of the SamplingSet environments (module docstring).

    A subclass sets the class attribute :attr:`reset_options` and :attr:`unpickled`, and provides
    ``_attach``, ``_start``, ``_play``, ``_refresh``, ``_obs``, ``_info``, ``_done``,
    ``_restore``, the ``evolution`` property and, for ``render``, ``_frame``; pooled versions
    keep ``self.scenario_seeds`` and ``self._pool`` (``{seed: entry}``) for :meth:`_pick_scenario`.
    """

    action_space: spaces.MultiDiscrete
    #: the keys ``reset(options=...)`` accepts
    reset_options: ClassVar[tuple[str, ...]] = (INITIAL_SAMPLING_SET,)
    #: attributes that hold the per-process scenario arrays (not pickled; ``_attach`` re-creates them)
    unpickled: ClassVar[tuple[str, ...]] = ()
    #: what ``step`` counts (its episode-over message: "all 3 cycles done")
    step_unit: ClassVar[str] = "cycles"
    #: ``render()``'s warning without a render mode
    render_hint: ClassVar[str] = "render() called with render_mode=None; pass render_mode='rgb_array'"

    _started: bool
    _last: StepRecord
    _pool: dict[int, Any]
    scenario_seeds: tuple[int, ...]

    # -- what a subclass provides ------------------------------------------------------------

    def _attach(self) -> None:
        """Load (or reuse) the per-process scenario arrays into the :attr:`unpickled` attributes."""
        raise NotImplementedError

    def _start(self, options: dict[str, Any]) -> None:
        """Begin an episode from the checked ``options`` (draws with ``self.np_random``); set
        ``self._last``. Validate before changing any state."""
        raise NotImplementedError

    def _play(self, action: Any) -> tuple[float, float]:
        """Apply ``action`` (one step) and set ``self._last``; returns ``(gain, cost)``."""
        raise NotImplementedError

    def _refresh(self) -> None:
        """Recompute what the observation and the masks read from the current state."""
        raise NotImplementedError

    def _obs(self) -> Obs:
        raise NotImplementedError

    def _info(self, gain: float, cost: float) -> dict[str, Any]:
        raise NotImplementedError

    def _done(self) -> bool:
        """Whether the episode is over (every step done)."""
        raise NotImplementedError

    def _length(self) -> int:
        """Steps per episode (the episode-over message)."""
        raise NotImplementedError

    def _restore(self, evolution_state: tuple[np.ndarray, int]) -> None:
        """After ``_attach`` on unpickling: put the running episode's evolution state back."""
        raise NotImplementedError

    def _fork(self) -> Callable[[], None]:
        """For :meth:`_lookahead`: let the state the steps change be copies (the instance dict is
        restored by the caller); returns what undoes changes outside the instance dict."""
        raise NotImplementedError

    def _frame(self) -> np.ndarray:
        raise NotImplementedError

    @property
    def evolution(self) -> SamplingSetEvolution:
        raise NotImplementedError

    # -- Gymnasium API -----------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Obs, dict[str, Any]]:
        super().reset(seed=seed)
        self._start(check_options(options, self.reset_options))
        self._started = True
        self._refresh()
        return self._obs(), self._info(0.0, 0.0)

    def step(self, action: Any) -> tuple[Obs, float, bool, bool, dict[str, Any]]:
        if not self._started:
            raise RuntimeError("call reset() before step()")
        if self._done():
            raise RuntimeError(f"the episode is over (all {self._length()} {self.step_unit} done); call reset()")
        gain, cost = self._play(action)
        self._refresh()
        return self._obs(), float(gain - cost), self._done(), False, self._info(gain, cost)

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn(self.render_hint)
            return None
        return self._frame()

    # -- pickling: the episode state, not the scenario arrays ----------------------------------

    def __getstate__(self) -> dict[str, Any]:
        state = {k: v for k, v in self.__dict__.items() if k not in self.unpickled}
        if self._started:
            state["_evo_state"] = self.evolution.get_state()
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        evo_state = state.pop("_evo_state", None)
        self.__dict__.update(state)
        self._attach()
        if evo_state is not None:
            self._restore(evo_state)

    # -- reset helpers -------------------------------------------------------------------------

    def _pick_scenario(self, options: dict[str, Any]) -> int:
        """The episode's pool entry: ``options["scenario_seed"]`` if given (it must be in the pool),
        else one of ``self.scenario_seeds`` drawn uniformly with ``np_random``."""
        pinned = options.get(SCENARIO_SEED)
        if pinned is None:
            return self.scenario_seeds[int(self.np_random.integers(len(self.scenario_seeds)))]
        s = _config.check_int(SCENARIO_SEED, pinned, 0)
        if s not in self._pool:
            raise ValueError(f"scenario_seed={s} is not in the pool; allowed: {list(self.scenario_seeds)}")
        return s

    @staticmethod
    def _initial_set(value: Any, n_repository: int, budget: int | None) -> np.ndarray:
        """``options["initial_sampling_set"]`` as repository indices, at most ``budget`` distinct."""
        idx = index_list(INITIAL_SAMPLING_SET, value, n_repository)
        if budget is not None and np.unique(idx).size > budget:
            raise ValueError(f"initial_sampling_set has {np.unique(idx).size} images; the budget allows {budget}")
        return idx

    # -- the privileged lookahead ----------------------------------------------------------------

    def _lookahead(self, plan: Sequence[Any]) -> float:
        """The summed reward of playing ``plan`` (one action per step; fewer if the episode ends),
        with the draws the real steps will make; the env is left exactly as it was."""
        saved = dict(self.__dict__)
        rng_state = self.np_random.bit_generator.state
        undo = self._fork()
        try:
            total = 0.0
            for a in plan:
                _, r, done, _, _ = self.step(a)
                total += float(r)
                if done:
                    break
            return total
        finally:
            undo()
            self.__dict__.clear()
            self.__dict__.update(saved)
            self.np_random.bit_generator.state = rng_state

    def _check_running(self, what: str) -> None:
        if not self._started or self._done():
            raise RuntimeError(f"{what} needs a running episode (call reset(); the episode must not be over)")

    # -- action decoding, masks, the paper's action ------------------------------------------------

    @staticmethod
    def _first(items: np.ndarray, want: int) -> tuple[np.ndarray, int]:
        """The first ``want`` of ``items`` and how many of ``want`` there were not."""
        return items[: min(want, items.size)].astype(np.int64), max(0, want - int(items.size))

    @staticmethod
    def _selected(items: np.ndarray, flags: np.ndarray) -> tuple[np.ndarray, int]:
        """The ``items`` whose ``flags`` are set and how many set flags name padding."""
        n = int(items.size)
        return items[np.flatnonzero(flags[:n])].astype(np.int64), int(flags[n:].sum())

    @staticmethod
    def _keep_one(drops: np.ndarray, ignored: int, set_size: int) -> tuple[np.ndarray, int]:
        """Drops that would empty a set of ``set_size`` keep its last named image."""
        if drops.size >= set_size:
            return drops[:-1], ignored + 1
        return drops, ignored

    @staticmethod
    def _count_mask(largest: int, n_real: int) -> np.ndarray:
        """Mask of a count head ``0..largest`` with ``n_real`` real items."""
        return np.arange(largest + 1) <= n_real

    @staticmethod
    def _select_mask(n: int, n_real: int) -> np.ndarray:
        """Flat mask of ``n`` binary select heads, the first ``n_real`` real."""
        m = np.ones((n, 2), dtype=bool)
        m[n_real:, 1] = False
        return m.ravel()

    def _paper_k_n(self, k: int | None, n: int | None) -> tuple[int, int]:
        """Algorithm 1's ``k`` and ``n`` (default: the preset's), ``n`` clipped to ``max_samples``."""
        k_ = self.k_novel if k is None else _config.check_int("k", k, 0)
        n_ = self.n_samples if n is None else _config.check_int("n", n, 0)
        return int(k_), int(min(n_, self.max_samples))

    @staticmethod
    def _selection(size: int, heads: Sequence[tuple[int, int]], tail: Sequence[int]) -> np.ndarray:
        """A select-mode action of ``size`` entries: ones at ``[start, start + count)`` of each
        head, then ``tail`` as the last entries."""
        sel = np.zeros(size, dtype=np.int64)
        for start, count in heads:
            sel[start: start + count] = 1
        if tail:
            sel[-len(tail):] = tail
        return sel

    # -- info -----------------------------------------------------------------------------------

    @staticmethod
    def _step_info(last: StepRecord, gain: float, cost: float, dropped: bool = True,
                   temperature: bool = False) -> dict[str, Any]:
        """The step record's ``info`` keys (index lists as tuples of ints), then the reward's terms."""
        info: dict[str, Any] = {"queries": _ints(last.queries), "n_queries": int(last.queries.size),
                                "n_samples": int(last.n_samples)}
        if temperature:
            info["temperature"] = float(last.temperature)
        info.update({"added": _ints(last.added), "n_added": int(last.added.size)})
        if dropped:
            info["dropped"] = _ints(last.dropped)
        info.update({"removed": _ints(last.removed), "ignored": int(last.ignored),
                     "reward_metric": float(gain), "reward_cost": float(cost)})
        return info

    # attributes every subclass sets (Algorithm 1's sizes)
    k_novel: int
    n_samples: int
    max_samples: int
