"""``SelfHelp/SamplingSet-v1``: improve FAB-MAP's sampling set under an on-board memory budget, on
a new scenario of a pool at every reset."""

from __future__ import annotations

import copy
import inspect
import logging
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from gymnasium import spaces

from selfhelp_env import _config
from selfhelp_env.envs import _metrics
from selfhelp_env.envs._base import INITIAL_SAMPLING_SET, SCENARIO_SEED, PickledStepRecord, SelfHelpEnv, StepRecord
from selfhelp_env.envs._common import check_action
from selfhelp_env.envs._render import RenderRecord, draw_frame
from selfhelp_env.envs.legacy._backend import EARLIER_WORLD, POOL_SOURCES, EnvBackend, get_pool
from selfhelp_env.envs.legacy._route_cycle import (
    RENDER_MODES,
    RouteCycleConfig,
    RouteCycleEnv,
    check_sample_cost,
)
from selfhelp_env.evolution import SamplingSetEvolution
from selfhelp_env.scenario import resolve_seeds
from selfhelp_env.world import WorldConfig

log = logging.getLogger(__name__)

REWARDS = _metrics.FRACTION_KEYS
DEFAULT_REWARD = "tolerant_average_precision"

#: Default sampling-set budget per preset (images the robot may hold on board) and default reward
#: cost per image added, measured on the TRAINING pool by ``python -m selfhelp_env.agents.budget
#: --env v1`` (criterion in its docstring; ``results/env/budget_<preset>.json`` holds each
#: measurement and its command). ``paper`` is not measured: small's budget scaled by the repository
#: size (340 / 400 x 2800), its cost by the inverse.
BUDGETS: dict[str, int] = {"tiny": 50, "small": 340, "paper": 2380}
SAMPLE_COSTS: dict[str, float] = {"tiny": 3.8e-4, "small": 9.5e-5, "paper": 1.4e-5}
_PRESET = "preset"


@dataclass(frozen=True)
class SamplingSetV1Config(RouteCycleConfig):
    """:class:`SamplingSetV1Env`'s arguments, validated and resolved (the defaults filled in; no
    scenario loaded): :meth:`from_arguments` raises ``ValueError`` naming a bad argument. What
    depends on the pool (its route sections, its topics) is checked when the env attaches it."""

    scenario_seeds: tuple[int, ...]
    budget: int | None  # ``None``: unbounded
    sample_cost: float | None  # as given (``None``: the preset's ``SAMPLE_COSTS``)
    n_cycles: int
    n_drop_slots: int
    folders: dict[str, Any] = field(default_factory=dict)  # source="folder": the image folders by role

    @classmethod
    def from_arguments(cls, *, preset: str, scenario_seeds: Any, sample_cost: float | None, budget: int | None | str,
                       n_drop_slots: int | None, source: str, repository: Any, route: Any, college: Any,
                       **shared: Any) -> SamplingSetV1Config:
        """Validate and resolve :class:`SamplingSetV1Env`'s constructor arguments (all of them, by
        name; ``shared``: those :meth:`RouteCycleConfig.check` takes)."""
        preset = _config.check_choice("preset", _config.check_preset(preset), BUDGETS)  # world-v4: no city
        resolved_budget = BUDGETS[preset] if budget == _PRESET else (
            None if budget is None else _config.check_int("budget", budget, 1))
        cost = None if sample_cost is None else check_sample_cost(sample_cost)
        checked = cls.check(preset=preset, rewards=REWARDS, source=source, sources=POOL_SOURCES,
                            budget=resolved_budget, **shared)
        drop_slots = max(1, checked["k_novel"]) if n_drop_slots is None else _config.check_int("n_drop_slots", n_drop_slots, 1)
        folders = {k: v for k, v in (("repository", repository), ("route", route), ("college", college))
                   if v is not None}
        if checked["source"] == "folder":
            if repository is None or route is None:
                raise ValueError("source='folder' needs repository=<folder> and route=<folder> (college=<folder> optional)")
            seeds: tuple[int, ...] = (0,)
        else:
            if folders:
                raise ValueError(f"repository/route/college folders are only read with source='folder', "
                                 f"not source={checked['source']!r}")
            seeds = resolve_seeds(scenario_seeds, arg="scenario_seeds")
        return cls(**checked, scenario_seeds=seeds, budget=resolved_budget, sample_cost=cost,
                   n_cycles=checked["evolution_config"].n_cycles, n_drop_slots=drop_slots, folders=folders)


@dataclass
class _Scenario:
    """What the env keeps per pool entry (built once at construction, reused by every reset)."""

    backend: EnvBackend
    evolution: SamplingSetEvolution
    observed: _metrics.ObservedRoute
    lp_lo: float  # lowest route-repository log-perplexity of the scenario
    lp_mid: float  # its median


class SamplingSetV1Env(RouteCycleEnv, SelfHelpEnv):
    r"""
    ## Description
    The robot of *Self Help* (Algorithm 1) improves its FAB-MAP loop-closure detection by adding
    repository images to its FAB-MAP *sampling set*, the images whose location models form the
    new-place term (Eq. 13). This version poses the problem a robot really has:

    - **a new world every episode**: each `reset` draws a scenario (repository, route, topic model,
      FAB-MAP likelihoods, all cached) from a pool, `scenario_seeds` (a split name such as `"train"`
      or `"heldout"`, a range `"0-3"` or a sequence of seeds). The observation carries no scenario
      identity; `info["scenario_seed"]` says which one it was (for analysis, not for the agent).
      `reset(options={"scenario_seed": s})` pins one.
    - **an on-board memory budget** (`budget`, default `BUDGETS[preset]`) and a cost per image added
      (`sample_cost`, default `SAMPLE_COSTS[preset]`), both measured on the training pool
      (`python -m selfhelp_env.agents.budget --env v1`): more is not always better.
    - **removal is part of the policy**: in `select` mode the agent names which sampling-set images
      to drop, among the `n_drop_slots` the removal rule would drop first (shown in the
      observation). Whatever still exceeds the budget is removed by the fixed rule `removal`
      (`"least_needed"`, `"most_perplexing"`, `"oldest"`).
    - **observations are what the robot knows**; the metric it observes is measured only on the
      route images it has seen so far.

    One episode = `n_cycles` improvement cycles; one step = one cycle (observe a section, query,
    retrieve, add, drop). The reward is the gain of the **whole-route** tolerant average precision
    (`reward`, `fabmap.HEADLINE_METRIC`, `tolerant_average_precision`), the quantity the paper evaluates after
    each cycle, minus `sample_cost` per image added.

    ## Action Space
    `action_mode="counts"` (default): `MultiDiscrete([max_queries + 1, max_samples + 1])`.

    | Num | Action                                                            | Min | Max           |
    |-----|-------------------------------------------------------------------|-----|---------------|
    | 0   | number of the most novel candidates to query (most novel first)   | 0   | `max_queries` |
    | 1   | samples drawn from each query's retrieval multinomial (Eq. 6, 7)  | 0   | `max_samples` |

    Removal in this mode is the fixed rule only (when the budget is exceeded).

    `action_mode="select"`: `MultiDiscrete([2] * N + [2] * K + [max_samples + 1])`, `N = n_candidates`,
    `K = n_drop_slots`.

    | Num           | Action                                                                 | Min | Max           |
    |---------------|------------------------------------------------------------------------|-----|---------------|
    | 0 .. N-1      | 1 = query candidate `i` (candidates sorted most novel first)           | 0   | 1             |
    | N .. N+K-1    | 1 = drop sampling-set slot `j` (slots: the images the rule drops first) | 0   | 1             |
    | N+K           | samples drawn for each selected candidate                              | 0   | `max_samples` |

    Order within a step: the named drops first, then retrieval and augmentation, then the fixed
    rule trims to the budget; an image dropped in a step is not re-added by that step's draws.
    Drops that would empty the sampling set keep its most needed named image. Padded candidates
    and slots (fewer real ones than `N`/`K`) are ignored (`info["ignored"]`);
    `action_masks()` gives sb3-contrib's flat mask. Anything outside the action space raises
    `ValueError`.

    ## Observation Space
    A `Dict` of `float32` `Box` arrays (`T` = LDA topics of the preset):

    | Key                   | Shape  | Min | Max | Meaning |
    |-----------------------|--------|-----|-----|---------|
    | `candidate_novelty`   | `(N,)` | 0   | 1   | novelty of the current section's `N` most novel images (most novel first): their log-perplexity under the sampling set, `(log P - l) / (2 (m - l))` clipped, with `l` the lowest and `m` the median route-repository log-perplexity of the scenario (0: explained as well as any route image can be, 0.5: as a median pair); padding 0 |
    | `candidate_mask`      | `(N,)` | 0   | 1   | 1 for a real candidate, 0 for padding |
    | `section_topics`      | `(T,)` | 0   | 1   | mean LDA topic mix of the current section (zeros after the last cycle) |
    | `sampling_set_topics` | `(T,)` | 0   | 1   | mean topic mix of the sampling set |
    | `drop_need`           | `(K,)` | 0   | 1   | need of the `K` slots (the sampling-set images the removal rule would drop first, in that order): the share of the current section's retrieval mass (Eq. 6, 7, restricted to the sampling set) that each one holds |
    | `drop_mask`           | `(K,)` | 0   | 1   | 1 for a real slot |
    | `sampling_set_size`   | `(1,)` | 0   | 1   | `|SS| / budget` (no budget: `/ repository size`) |
    | `cycle`               | `(1,)` | 0   | 1   | cycles done / `n_cycles` |
    | `metric`              | `(1,)` | 0   | 1   | the reward metric measured on the route images observed so far (sections `0..cycle`, the current one included), against the ground truth among them; 0 while they hold no loop closure |

    The topic indices are those of each scenario's own LDA model (a pool's scenarios share the
    number of topics, not their meaning).

    ## Rewards
    `reward_t = M(SS_t) - M(SS_{t-1}) - sample_cost * |added_t|`, `M` the whole-route metric
    `reward` (default `"tolerant_average_precision"`; any fraction key of
    `LoopClosureMetrics.summary()`). The return telescopes to the final minus the initial metric
    minus the cost. `info` holds the whole-route `summary()` keys, `observed_<reward>`, the
    queries, the images added, dropped (by the agent) and removed (by the rule), the cost, and the
    scenario seed.

    ## Starting State
    A scenario drawn uniformly from the pool with the env's `np_random`, its sampling set one
    uniformly random repository image, cycle 0. `options`: `scenario_seed` (pin a pool entry),
    `initial_sampling_set` (repository indices, at most `budget`).

    ## Episode End
    Terminates after `n_cycles` cycles (default: the preset's). No truncation.

    ## Arguments
    `preset`, `scenario_seeds` (default `"train"`), `n_cycles`, `reward`, `sample_cost` (in [0, 1]), `budget`
    (`None`: unbounded), `removal`, `temperature`, `per_word`, `action_mode`, `n_candidates`
    (default `2 k`), `n_drop_slots` (default `k`), `max_queries`, `max_samples`
    (default `2 n`), `render_mode` (`"rgb_array"`), `cache_dir`, `source` (`"scenario"`,
    `"synthetic"`, or `"folder"` with `repository=`, `route=` and optional `college=` image folders:
    a pool of one scenario made by `ImageSet.from_folder` and `Scenario.from_images`).

    The whole pool is loaded at construction (from the disk cache; build it first with
    `selfhelp build --preset P --seeds train`), so a reset that switches scenario only resets the
    running reductions. Start vector-env workers with `spawn`.

    ## Version History
    * v1: scenario pool per reset, default budget and cost per image, agent-chosen drops in
      `select` mode, observations limited to what the robot observed (prefix metric, no scenario
      identity, no whole-route metrics), tolerant average precision as the default reward. Later
      fixes that keep its API: `sample_cost` above 1 (one image costing the metric's whole range) and
      `options` that are not a dict raise `ValueError` naming them.
    * v0: one scenario per env, no default budget, whole-route metrics observed.
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 2}
    reset_options = (SCENARIO_SEED, INITIAL_SAMPLING_SET)
    unpickled = ("_pool", "_sc")

    def __init__(
        self,
        preset: str = "small",
        scenario_seeds: Any = "train",
        n_cycles: int | None = None,
        reward: str = DEFAULT_REWARD,
        sample_cost: float | None = None,
        budget: int | None | str = _PRESET,
        removal: str = "least_needed",
        temperature: float | None = None,
        per_word: bool = False,
        action_mode: str = "counts",
        n_candidates: int | None = None,
        n_drop_slots: int | None = None,
        max_queries: int | None = None,
        max_samples: int | None = None,
        render_mode: str | None = None,
        cache_dir: str | os.PathLike[str] | None = None,
        source: str = "scenario",
        repository: Any = None,
        route: Any = None,
        college: Any = None,
    ) -> None:
        super().__init__()
        self._configure(SamplingSetV1Config.from_arguments(
            **{k: v for k, v in locals().items() if k not in ("self", "__class__")}))
        self._attach()
        #: reward cost per image added (default: the preset's measured SAMPLE_COSTS)
        self.sample_cost = SAMPLE_COSTS[self.preset] if self._sample_cost_arg is None else self._sample_cost_arg
        T, N, K = self.n_topics, self.n_candidates, self.n_drop_slots
        f32 = np.float32
        self.observation_space = spaces.Dict({
            "candidate_novelty": spaces.Box(0.0, 1.0, (N,), f32),
            "candidate_mask": spaces.Box(0.0, 1.0, (N,), f32),
            "section_topics": spaces.Box(0.0, 1.0, (T,), f32),
            "sampling_set_topics": spaces.Box(0.0, 1.0, (T,), f32),
            "drop_need": spaces.Box(0.0, 1.0, (K,), f32),
            "drop_mask": spaces.Box(0.0, 1.0, (K,), f32),
            "sampling_set_size": spaces.Box(0.0, 1.0, (1,), f32),
            "cycle": spaces.Box(0.0, 1.0, (1,), f32),
            "metric": spaces.Box(0.0, 1.0, (1,), f32),
        })
        if self.action_mode == "counts":
            nvec = [self.max_queries + 1, self.max_samples + 1]
        else:
            nvec = [2] * N + [2] * K + [self.max_samples + 1]
        self.action_space = spaces.MultiDiscrete(np.array(nvec, dtype=np.int64))
        self._seed: int | None = None
        self._started = False

    @classmethod
    def check_arguments(cls, **kwargs: Any) -> dict[str, Any]:
        """Validate constructor arguments without loading any scenario (CLI commands call this
        before any work). Raises ``ValueError`` naming the argument; returns the resolved sizes
        (``n_cycles``, ``max_queries``, ``max_samples``, ``k_novel``, ``n_samples``, ``budget``,
        ``scenario_seeds``)."""
        allowed = set(inspect.signature(cls.__init__).parameters) - {"self"}
        unknown = sorted(set(kwargs) - allowed)
        if unknown:
            raise ValueError(f"unknown SamplingSet-v1 argument(s) {unknown}; allowed: {', '.join(sorted(allowed))}")
        config = SamplingSetV1Config.from_arguments(**{**_defaults(cls.__init__), **kwargs})
        if config.source != "folder":
            n_sec = WorldConfig.from_preset(config.preset, **EARLIER_WORLD).n_sections
            if config.n_cycles > n_sec:
                raise ValueError(f"n_cycles={config.n_cycles} exceeds the {config.preset} route's {n_sec} sections; "
                                 f"allowed: 1..{n_sec}")
        names = ("n_cycles", "max_queries", "max_samples", "k_novel", "n_samples", "budget", "scenario_seeds")
        return {k: getattr(config, k) for k in names}

    def _configure(self, config: SamplingSetV1Config) -> None:
        """Keep ``config`` (``self.config``) and its settings as the env's attributes."""
        self._keep_settings(config)
        self.budget, self._sample_cost_arg = config.budget, config.sample_cost
        self.n_cycles, self.n_drop_slots = config.n_cycles, config.n_drop_slots
        self._folders = dict(config.folders)
        self.scenario_seeds: tuple[int, ...] = config.scenario_seeds

    # -- pool attachment (not pickled) -----------------------------------------------------

    def _attach(self) -> None:
        pool = get_pool(self.source, self.preset, self.scenario_seeds, self.cache_dir, folders=self._folders,
                        world=EARLIER_WORLD)
        self._pool: dict[int, _Scenario] = {}
        topics = set()
        for s, b in pool.items():
            if self.n_cycles > b.arrays.n_sections:
                raise ValueError(f"n_cycles={self.n_cycles} exceeds the {b.arrays.n_sections} route sections of "
                                 f"{b.label}; allowed: 1..{b.arrays.n_sections}")
            lp = b.arrays.route_repo_log_perplexity
            self._pool[s] = _Scenario(b, SamplingSetEvolution(b.arrays, self.evolution_config),
                                      _metrics.ObservedRoute(b.arrays), float(lp.min()), float(np.median(lp)))
            topics.add(b.n_topics)
        if len(topics) != 1:
            raise ValueError(f"the scenarios of scenario_seeds={self.scenario_seeds} have different numbers of "
                             f"topics {sorted(topics)}; a pool must share one preset")
        self.n_topics = topics.pop()

    def _restore(self, evolution_state: tuple[np.ndarray, int]) -> None:
        assert self._seed is not None  # a started env has its scenario
        self._sc = self._pool[self._seed]
        self._sc.evolution.set_state(*evolution_state)

    # -- the episode (SelfHelpEnv's reset and step) ------------------------------------------

    def _start(self, options: dict[str, Any]) -> None:
        s = self._pick_scenario(options)
        sc = self._pool[s]
        initial = options.get(INITIAL_SAMPLING_SET)
        if initial is None:
            sc.evolution.reset(self.np_random)
        else:
            sc.evolution.reset(initial=self._initial_set(initial, sc.backend.n_repository, self.budget))
        self._seed, self._sc = s, sc
        self._metrics = sc.evolution.evaluate()
        self._initial_metrics = self._metrics
        self._last = StepRecord.empty()

    def _play(self, action: Any) -> tuple[float, float]:
        evo = self._sc.evolution
        queries, drops, n_samples, ignored = self._decode(action)
        before = self._value(self._metrics)
        section = evo.section_indices()
        if drops.size:
            evo.set_state(evo.sampling_set[~np.isin(evo.sampling_set, drops)], evo.cycle)
        res = evo.step(n=n_samples, rng=self.np_random, queries=queries)
        metrics = res.metrics
        back = np.intersect1d(evo.sampling_set, drops)
        if back.size:  # a dropped image drawn again in the same step stays dropped
            evo.set_state(evo.sampling_set[~np.isin(evo.sampling_set, back)], evo.cycle)
            metrics = evo.evaluate()
        self._metrics = metrics
        gain = self._value(metrics) - before
        added = res.added[~np.isin(res.added, back)]
        cost = self.sample_cost * added.size
        self._last = StepRecord(section, queries, added, drops, res.removed, n_samples, ignored)
        return gain, cost

    def _done(self) -> bool:
        return bool(self._sc.evolution.done)

    def _length(self) -> int:
        return self.n_cycles

    def _frame(self) -> np.ndarray:
        return draw_frame(self.render_record())

    def _fork(self) -> Callable[[], None]:
        sc = self._sc
        original = sc.evolution
        sc.evolution = copy.deepcopy(original, {id(original.arrays): original.arrays})

        def undo() -> None:
            sc.evolution = original

        return undo

    # -- helpers for agents ----------------------------------------------------------------

    def action_masks(self) -> np.ndarray:
        """Flat boolean mask over every sub-action value (sb3-contrib ``MaskablePPO`` layout)."""
        n_real, k_real = int(self._cand.size), int(self._slots.size)
        samples = np.ones(self.max_samples + 1, dtype=bool)
        if self.action_mode == "counts":
            return np.concatenate([self._count_mask(self.max_queries, n_real), samples])
        return np.concatenate([self._select_mask(self.n_candidates, n_real),
                               self._select_mask(self.n_drop_slots, k_real), samples])

    def paper_action(self, k: int | None = None, n: int | None = None, n_drop: int = 0) -> np.ndarray:
        """Algorithm 1's action: the ``k`` most novel candidates, ``n`` samples each (default: the
        preset's k and n, clipped to this action space); in ``select`` mode optionally also drop
        the first ``n_drop`` slots."""
        k, n = self._paper_k_n(k, n)
        n_drop = _config.check_int("n_drop", n_drop, 0)
        if self.action_mode == "counts":
            return np.array([min(k, self.max_queries), n], dtype=np.int64)
        N, K = self.n_candidates, self.n_drop_slots
        return self._selection(N + K + 1, [(0, min(k, N)), (N, min(n_drop, K))], [n])

    def lookahead(self, action: Any, repeat: int = 1) -> float:
        """PRIVILEGED (the oracle's): the summed reward that playing ``action`` for the next
        ``repeat`` steps (fewer if the episode ends first) would earn now, with the same random
        draws the real steps will make, leaving the env exactly as it was (the steps run on a copy
        of the evolution state; the scenario arrays are shared, not copied)."""
        self._check_running("lookahead()")
        repeat = _config.check_int("repeat", repeat, 1)
        return self._lookahead([action] * repeat)

    @property
    def evolution(self) -> SamplingSetEvolution:
        """The current scenario's Algorithm 1 object (read it; stepping it desynchronises the env)."""
        return self._sc.evolution

    @property
    def backend(self) -> EnvBackend:
        return self._sc.backend

    @property
    def scenario_seed(self) -> int | None:
        """The current episode's scenario seed (not part of the observation)."""
        return self._seed

    def render_record(self) -> RenderRecord:
        """The frozen record :func:`selfhelp_env.envs._render.draw_frame` draws."""
        b, evo = self._sc.backend, self._sc.evolution
        last = self._last
        lp = evo.log_perplexity_to_sampling_set(last.section) if last.section.size else np.zeros(0)
        tolerant = self.reward_name.startswith("tolerant_")
        return RenderRecord.build(
            label=b.label, cycle=evo.cycle, n_cycles=self.n_cycles, sampling_set_size=int(evo.sampling_set.size),
            budget=self.budget, section=last.section, bar_values=self._novelty(lp), queries=last.queries,
            route_images=b.route_images, initial=_metrics.pr_curve(self._initial_metrics, tolerant),
            current=_metrics.pr_curve(self._metrics, tolerant), metric_name=self.reward_name,
            metric=self._value(self._metrics), curve_label="tolerant ground truth" if tolerant else "strict ground truth",
        )

    # -- internals -------------------------------------------------------------------------

    def _value(self, m: Any) -> float:
        return float(_metrics.summary(m)[self.reward_name])

    def _novelty(self, lp: np.ndarray) -> np.ndarray:
        sc = self._sc
        result: np.ndarray = np.clip((lp - sc.lp_lo) / (2.0 * max(sc.lp_mid - sc.lp_lo, 1e-9)), 0.0, 1.0)
        return result

    def _n_observed(self) -> int:
        """Route sections the robot has observed: those done plus the current one."""
        return min(self._sc.evolution.cycle + 1, self.n_cycles)

    def _refresh(self) -> None:
        """Candidates (next section, most novel first) and drop slots (rule's order) of the state."""
        evo = self._sc.evolution
        if evo.done:
            self._cand, self._cand_lp = np.zeros(0, np.int64), np.zeros(0)
        else:
            self._cand, _ = evo.candidates(self.n_candidates)
            self._cand_lp = evo.log_perplexity_to_sampling_set(self._cand)
        ss = evo.sampling_set
        order, need = evo.removal_order(), evo.need()  # the rule's drop order; need within the set
        self._slots = ss[order][: self.n_drop_slots]
        self._need = need[order][: self.n_drop_slots]
        self._observed = self._sc.observed.summary(self._metrics, self._n_observed())[self.reward_name]

    def _decode(self, action: Any) -> tuple[np.ndarray, np.ndarray, int, int]:
        a = check_action(action, self.action_space, self.action_mode)
        n_samples = int(a[-1])
        if self.action_mode == "counts":
            queries, ignored = self._first(self._cand, int(a[0]))
            return queries, np.zeros(0, np.int64), n_samples, ignored
        N, K = self.n_candidates, self.n_drop_slots
        queries, ignored_q = self._selected(self._cand, a[:N].astype(bool))
        drops, ignored_d = self._selected(self._slots, a[N: N + K].astype(bool))
        # keep the most needed named image: the set may not become empty
        drops, ignored = self._keep_one(drops, ignored_q + ignored_d, int(self._sc.evolution.sampling_set.size))
        return queries, drops, n_samples, ignored

    def _obs(self) -> dict[str, np.ndarray]:
        sc, evo = self._sc, self._sc.evolution
        N, K, T = self.n_candidates, self.n_drop_slots, self.n_topics
        nov, cmask = np.zeros(N, np.float32), np.zeros(N, np.float32)
        n = self._cand.size
        nov[:n], cmask[:n] = self._novelty(self._cand_lp), 1.0
        need, dmask = np.zeros(K, np.float32), np.zeros(K, np.float32)
        k = self._slots.size
        need[:k], dmask[:k] = np.clip(self._need, 0.0, 1.0), 1.0
        sec_topics = sc.backend.route_theta[evo.section_indices()].mean(axis=0) if not evo.done else np.zeros(T)
        ss = evo.sampling_set
        cap = self.budget if self.budget is not None else sc.backend.n_repository
        f = np.float32
        return {
            "candidate_novelty": nov,
            "candidate_mask": cmask,
            "section_topics": np.clip(sec_topics, 0.0, 1.0).astype(f),
            "sampling_set_topics": np.clip(sc.backend.repo_theta[ss].mean(axis=0), 0.0, 1.0).astype(f),
            "drop_need": need,
            "drop_mask": dmask,
            "sampling_set_size": np.array([min(1.0, ss.size / cap)], dtype=f),
            "cycle": np.array([evo.cycle / self.n_cycles], dtype=f),
            "metric": np.array([np.clip(self._observed, 0.0, 1.0)], dtype=f),
        }

    def _info(self, gain: float, cost: float) -> dict[str, Any]:
        evo, last = self._sc.evolution, self._last
        assert self._seed is not None  # reset() chose the scenario
        info: dict[str, Any] = dict(_metrics.summary(self._metrics))
        info.update({
            "sampling_set_size": int(evo.sampling_set.size),
            "budget": -1 if self.budget is None else int(self.budget),
            "cycle": int(evo.cycle),
            "scenario_seed": int(self._seed),
        })
        info.update(self._step_info(last, gain, cost))
        info[f"observed_{self.reward_name}"] = float(self._observed)
        return info


def _defaults(fn: Any) -> dict[str, Any]:
    return {k: p.default for k, p in inspect.signature(fn).parameters.items() if p.default is not inspect.Parameter.empty}


#: the name checkpoints written before the env base pickled this module's step records under
_StepRecord = PickledStepRecord
