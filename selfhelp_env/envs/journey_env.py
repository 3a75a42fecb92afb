"""``SelfHelp/SamplingSet-v2`` and ``-v3``: a robot on a journey keeps a compact on-board FAB-MAP
sampling set, scored online as it drives. One class, :class:`JourneyEnv`; the versions are its
registered keyword arguments (:data:`VERSION_KWARGS`)."""

from __future__ import annotations

import dataclasses
import inspect
import logging
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces

from selfhelp_env import ENV_IDS, _config
from selfhelp_env.envs import _metrics
from selfhelp_env.envs._base import INITIAL_SAMPLING_SET, SCENARIO_SEED, PickledStepRecord, SelfHelpEnv, StepRecord
from selfhelp_env.envs._common import check_action, cycle_sizes, index_list
from selfhelp_env.envs._journeys import JOURNEY_SOURCES, load_journeys
from selfhelp_env.evolution import EvolutionConfig, SamplingSetEvolution
from selfhelp_env.fabmap.evaluate import PRCurve, has_true_match, precision_recall

log = logging.getLogger(__name__)

ENV_ID_V2 = ENV_IDS["v2"]
ENV_ID_V3 = ENV_IDS["v3"]
#: each registered version's keyword arguments (the class defaults are the current version's)
VERSION_KWARGS: dict[str, dict[str, Any]] = {
    ENV_ID_V2: {"journeys": "recurring", "interval": None, "removal_memory": 1},
    ENV_ID_V3: {},
}
#: the registered ``max_episode_steps``: v2's journeys have at least 20 sections (section 0 is
#: driven at reset, so at most 19 more); v3's at most this many decisions (``n_steps`` may be
#: lower, never higher)
MAX_EPISODE_STEPS: dict[str, int] = {ENV_ID_V2: 19, ENV_ID_V3: 250}
ACTION_MODES = ("counts", "select")
JOURNEYS = ("recurring", "markov")
REWARDS = _metrics.FRACTION_KEYS
DEFAULT_REWARD = "tolerant_average_precision"
RENDER_MODES = ("rgb_array",)
#: rewards are in AP points: 100 x the metric (a fraction)
POINTS = 100.0
#: retrieval exponents an action may choose, as multiples of the base tau
TAU_FACTORS = (0.25, 0.5, 1.0, 2.0, 4.0)
#: the largest cost per image added, in AP points: one image may cost the whole range of the metric
MAX_SAMPLE_COST = 100.0
#: the budget's bounds, as shares of the repository (SamplingSet-v2's rule)
BUDGET_SHARE = (0.05, 0.10)
#: SamplingSet-v3's budget holds this many district kinds' worth of repository images
KINDS_PER_BUDGET = 1.5
#: upper bounds of the constructor's sizes, checked at ``make`` (the action space and the
#: observation hold vectors of these lengths)
LIMITS: dict[str, int] = {"budget": 1_000_000, "n_candidates": 1_000, "n_drop_slots": 100_000,
                          "max_samples": 10_000, "interval": 10_000, "removal_memory": 1_000_000,
                          "tau_levels": 16}
#: the largest retrieval exponent: tau times the largest factor (larger ones underflow every
#: retrieval weight but the best's)
MAX_TAU = 1_000.0


def budget_rule(oracle_sizes: Sequence[int], n_repository: int) -> int:
    """The on-board budget ``B`` of a preset (criterion fixed before it was measured).

    ``oracle_sizes`` holds, for every TRAINING journey, the number of repository images of the
    journey's own district kinds (``len(PoolEntry.oracle_indices())``): the images a sampling set
    made for that journey would draw on. ``B`` is their median, rounded to the nearest integer
    (halves up), then clipped to ``[ceil(5 %), floor(10 %)]`` of the repository (``BUDGET_SHARE``):
    enough room for one journey's kinds, compact against the repository.
    """
    sizes = np.asarray(oracle_sizes, dtype=np.float64)
    if sizes.ndim != 1 or sizes.size == 0:
        raise ValueError(f"oracle_sizes={oracle_sizes!r} must be a non-empty sequence of sizes")
    d = _config.check_int("n_repository", n_repository, 1)
    lo, hi = max(1, math.ceil(BUDGET_SHARE[0] * d)), max(1, math.floor(BUDGET_SHARE[1] * d))
    return int(min(max(math.floor(float(np.median(sizes)) + 0.5), lo), max(lo, hi)))


def oracle_sizes(repository_kinds: Any, journeys_kinds: Sequence[Sequence[str]]) -> list[int]:
    """:func:`budget_rule`'s ``oracle_sizes``: for each journey (its district kinds), the number of
    images of those kinds in a repository whose images have the kinds ``repository_kinds``."""
    kinds = np.asarray(repository_kinds).astype(str)
    return [int(np.isin(kinds, [str(k) for k in journey]).sum()) for journey in journeys_kinds]


def kinds_budget_rule(kind_sizes: Sequence[int]) -> int:
    """SamplingSet-v3's on-board budget ``B`` (criterion fixed before it was measured).

    ``kind_sizes`` holds the repository's images of each district kind a training journey may
    visit (the familiar kinds). ``B`` is :data:`KINDS_PER_BUDGET` (1.5) times the median over the
    kinds the repository holds (kinds with no image are left out: the ``tiny`` repository lacks
    most), rounded to the nearest integer (halves up), at least 1: room for one district kind and
    half of another, so the set must follow the district the robot is in."""
    sizes = np.asarray(kind_sizes, dtype=np.float64)
    if sizes.ndim != 1 or sizes.size == 0 or not np.all(np.isfinite(sizes)) or sizes.min() < 0 or sizes.max() <= 0:
        raise ValueError(f"kind_sizes={kind_sizes!r} must be a non-empty sequence of image counts, not all 0")
    return max(1, int(math.floor(KINDS_PER_BUDGET * float(np.median(sizes[sizes > 0])) + 0.5)))


#: Default on-board budget ``B`` per journeys, source and preset: SamplingSet-v2's (``recurring``)
#: by :func:`budget_rule` on the training journeys, SamplingSet-v3's (``markov``) by
#: :func:`kinds_budget_rule` on the repository (``python -m selfhelp_env.agents.budget --env v2`` /
#: ``--env v3``; the measurements and their commands are in ``results/env/budget_v2_*.json`` /
#: ``budget_v3_*.json``).
BUDGETS: dict[str, dict[str, dict[str, int]]] = {
    "recurring": {"scenario": {"tiny": 10, "small": 191, "paper": 270, "city": 1905},
                  "synthetic": {"tiny": 24, "small": 197, "paper": 277, "city": 1035}},
    "markov": {"scenario": {"tiny": 11, "small": 72, "paper": 105, "city": 714},
               "synthetic": {"tiny": 18, "small": 78, "paper": 108, "city": 165}},
}
#: SamplingSet-v3's default sample cost per image, in AP points (``markov`` journeys): refreshing a
#: whole set of ``B`` costs what a set tracking the district being driven gains over a random set
#: of ``B`` in one step, on the training journeys (``python -m selfhelp_env.agents.budget
#: --env v3 --what cost``; ``results/env/sample_cost_v3_*.json``). SamplingSet-v2's is ``1 / B``.
#: ``None``: not measured yet (the env then asks for ``sample_cost``).
SAMPLE_COSTS: dict[str, dict[str, float | None]] = {
    "scenario": {"tiny": 0.083871, "small": 0.017996, "paper": None, "city": None},
    "synthetic": {"tiny": 0.050727, "small": 0.006312, "paper": 0.001506, "city": None},
}


#: the observation keys ``observe_shifts=True`` adds: distances between topic mixes
SHIFT_KEYS = ("section_shift", "section_journey_gap", "section_set_gap")


def _flag(name: str, value: Any) -> bool:
    """A boolean argument given as a boolean (``1`` or ``"yes"`` are refused)."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name}={value!r} is not allowed; choose True or False")
    return bool(value)


@dataclass(frozen=True)
class JourneyConfig:
    """:class:`JourneyEnv`'s arguments, validated and resolved (the defaults filled in; no journey
    loaded): :meth:`from_arguments` raises ``ValueError`` naming a bad argument. What depends on
    the pool (``n_steps``' default, the repository bounds) is checked when the env attaches it."""

    preset: str
    scenario_seeds: tuple[int, ...]
    source: str
    build: bool
    cache_dir: str | None
    journeys: str
    interval: int | None
    max_steps: int  # the registered bound of the version (v2's without an interval, else v3's)
    n_steps: int | None  # as given (``None``: the most the pool allows)
    reward: str
    action_mode: str
    render_mode: str | None
    budget: int
    warm_start: int
    sample_cost: float
    length_scaled: bool
    temperature: float
    tau_factors: tuple[float, ...]
    base_tau_level: int
    removal: str
    removal_memory: int | None  # as given (``None``: the journey so far)
    evolution_config: EvolutionConfig
    k_novel: int
    n_samples: int
    n_candidates: int
    n_drop_slots: int
    max_samples: int
    observe_shifts: bool = False

    @classmethod
    def from_arguments(cls, *, preset: str, scenario_seeds: Any, source: str, build: bool,
                       cache_dir: str | os.PathLike[str] | None, journeys: str, interval: int | None,
                       n_steps: int | None, budget: int | None, warm_start: int | None, sample_cost: float | None,
                       reward: str, removal: str, removal_memory: int | None, temperature: float | None,
                       length_scaled: bool, tau_factors: Sequence[float], action_mode: str, n_candidates: int | None,
                       n_drop_slots: int | None, max_samples: int | None, render_mode: str | None,
                       observe_shifts: bool = False) -> JourneyConfig:
        """Validate and resolve :class:`JourneyEnv`'s constructor arguments (all of them, by name)."""
        from selfhelp_env.scenario import resolve_seeds

        preset = _config.check_preset(preset)
        source = _config.check_choice("source", source, JOURNEY_SOURCES)
        seeds = resolve_seeds(scenario_seeds, "scenario_seeds")
        build = _flag("build", build)
        cache_dir = None if cache_dir is None else os.fspath(cache_dir)
        journeys = _config.check_choice("journeys", journeys, JOURNEYS)
        interval = None if interval is None else _config.check_int("interval", interval, 1, LIMITS["interval"])
        max_steps = MAX_EPISODE_STEPS[ENV_ID_V2 if interval is None else ENV_ID_V3]
        n_steps = None if n_steps is None else _config.check_int("n_steps", n_steps, 1, max_steps)
        reward = _config.check_choice("reward", reward, REWARDS)
        action_mode = _config.check_choice("action_mode", action_mode, ACTION_MODES)
        if render_mode is not None:
            _config.check_choice("render_mode", render_mode, RENDER_MODES)
        budget = BUDGETS[journeys][source][preset] if budget is None else \
            _config.check_int("budget", budget, 1, LIMITS["budget"])
        warm_start = max(1, budget // 2) if warm_start is None else \
            _config.check_int("warm_start", warm_start, 1, budget)
        default_cost = 1.0 / budget if journeys == "recurring" else SAMPLE_COSTS[source][preset]
        if sample_cost is None and default_cost is None:
            raise ValueError(f"sample_cost=None: no default is measured for {source} {preset} markov "
                             "journeys; pass sample_cost (AP points per image, 0..100) or measure it with "
                             f"`python -m selfhelp_env.agents.budget --env v3 --what cost --preset {preset} "
                             f"--source {source}`")
        cost = float(default_cost) if sample_cost is None and default_cost is not None else \
            _config.check_float("sample_cost", sample_cost, 0.0, MAX_SAMPLE_COST)
        length_scaled = _flag("length_scaled", length_scaled)
        base = EvolutionConfig.from_preset(preset).temperature
        tau = (1.0 if length_scaled else base) if temperature is None else \
            _config.check_float("temperature", temperature, 0.0, MAX_TAU, lo_open=True)
        if isinstance(tau_factors, (str, bytes)) or not hasattr(tau_factors, "__len__"):
            raise ValueError(f"tau_factors={tau_factors!r} must be a sequence of positive numbers holding 1")
        if not 1 <= len(tau_factors) <= LIMITS["tau_levels"]:
            raise ValueError(f"tau_factors has {len(tau_factors)} levels; allowed: 1..{LIMITS['tau_levels']}")
        try:
            factors = tuple(_config.check_float("tau_factors entry", f, 0.0, MAX_TAU / tau, lo_open=True)
                            for f in tau_factors)
        except TypeError:
            raise ValueError(f"tau_factors={tau_factors!r} must be a sequence of positive numbers holding 1") from None
        if 1.0 not in factors or list(factors) != sorted(set(factors)):
            raise ValueError(f"tau_factors={tau_factors!r} must be increasing and hold 1 (the base tau); "
                             f"default {TAU_FACTORS}")
        memory = None if removal_memory is None else \
            _config.check_int("removal_memory", removal_memory, 1, LIMITS["removal_memory"])
        overrides = {"temperature": tau, "length_scaled": length_scaled, "budget": budget, "removal": removal,
                     "removal_memory": memory or 1}
        default_candidates = None if interval is None else min(interval, LIMITS["n_candidates"])
        if n_candidates is not None:
            _config.check_int("n_candidates", n_candidates, 1, LIMITS["n_candidates"])
        if max_samples is not None:
            _config.check_int("max_samples", max_samples, 0, LIMITS["max_samples"])
        (evolution_config, k_novel, n_samples, n_cand, _,
         max_s) = cycle_sizes(preset, overrides, default_candidates if n_candidates is None else n_candidates, None,
                              max_samples)
        default_slots = max(1, k_novel) if interval is None else budget
        slots = min(default_slots, LIMITS["n_drop_slots"]) if n_drop_slots is None else \
            _config.check_int("n_drop_slots", n_drop_slots, 1, LIMITS["n_drop_slots"])
        return cls(preset=preset, scenario_seeds=seeds, source=source, build=build, cache_dir=cache_dir,
                   journeys=journeys, interval=interval, max_steps=max_steps, n_steps=n_steps, reward=reward,
                   action_mode=action_mode, render_mode=render_mode, budget=budget, warm_start=warm_start,
                   sample_cost=cost, length_scaled=length_scaled, temperature=tau, tau_factors=factors,
                   base_tau_level=factors.index(1.0), removal=removal, removal_memory=memory,
                   evolution_config=evolution_config, k_novel=k_novel, n_samples=n_samples, n_candidates=n_cand,
                   n_drop_slots=slots, max_samples=max_s, observe_shifts=_flag("observe_shifts", observe_shifts))


@dataclass(eq=False)
class _Journey:
    """What the env keeps per journey (built once at construction, reused by every reset)."""

    entry: Any
    evolution: SamplingSetEvolution
    units: list[np.ndarray]  # the route images of each step (a section, or ``interval`` images)
    pairs: np.ndarray  # the reward metric's ground truth
    has_true: np.ndarray  # (N,) queries with a true earlier match outside the exclusion window
    lp_lo: float  # lowest log-perplexity of unit 0's images under the repository images
    lp_mid: float  # its median
    unit_kinds: np.ndarray  # (n_units,) the district kind most of each unit's images are of (privileged)


class JourneyEnv(SelfHelpEnv):
    r"""
    ## Description
    The robot of *Self Help* keeps a FAB-MAP *sampling set*, the images whose location models form
    the new-place term (Eq. 13), and improves it by querying the route images that perplex it most
    (Eq. 9, 10) in an off-board repository (Eq. 6, 7; Algorithm 1). Both versions pose the online
    problem of a robot on a journey; they differ in their registered keyword arguments
    (:data:`VERSION_KWARGS`):

    - **a journey per episode**: each `reset` draws a journey (a scenario seed) from the pool
      `scenario_seeds` (a split name such as `"train"`, `"heldout"` or `"unseen"`, a range `"0-3"` or
      a sequence); every journey of a pool draws on one shared repository. The observation carries
      no journey identity; `info["scenario_seed"]` and `info["district_kind"]` say which journey and
      district it was (for analysis, not for the agent).
      - **v3** (`journeys="markov"`): journeys through 2-6 district kinds (small), sections of
        20-60 images, the districts in the order of a seeded Markov chain (a new kind with
        probability 0.35, else a return), so neither the count nor the arrival of new kinds is a
        function of the step index (`selfhelp build --journeys markov` builds them).
      - **v2** (`journeys="recurring"`): four kinds, 20 equal sections, A B A C B ...
    - **decisions**: v3 acts every `interval` (10) images, whatever the section boundaries;
      v2 once per section (`interval=None`).
    - **online scoring**: every step the robot first changes its set, using what it has observed
      so far, then drives the next `interval` images (v2: section) with the set it holds then. Each
      of their queries is matched against the map so far (every earlier route image outside the
      exclusion window), with the new-place term of that set; they are scored once, never
      re-scored with a later set.
    - **a compact on-board budget** `B` (default `BUDGETS[journeys][source][preset]`): v3's holds
      one and a half district kinds' worth of repository images (:func:`kinds_budget_rule`: small
      72 of 2,000), so the set must follow the district the robot is in; v2's
      (:func:`budget_rule`) holds a journey's four kinds. Removal is part of the action.
    - **removal by need over the journey so far** (v3: `removal_memory=None`; v2 looks back one
      section): the fixed rule ranks the set by its share of the retrieval mass of every image
      driven so far; the agent's drops come first.
    - **a cost per image transferred** from the repository, kept or not: v3's default
      (`SAMPLE_COSTS`, by its rule) makes refreshing a whole set of `B` cost what a set tracking
      the district being driven gains over a random set in one step (small: 0.018 points per
      image); v2's is `1 / B`.
    - **control over composition**: which candidates to query, how many samples to draw from each
      query's retrieval multinomial (1, 2, 5, ... up to `S`), what to drop first, and tau.

    ## Action Space
    `action_mode="counts"` (default): `MultiDiscrete([N + 1, S + 1, K + 1, L])` with `N = n_candidates`,
    `S = max_samples`, `K = n_drop_slots`, `L = len(tau_factors)`.

    | Num | Action                                                                  | Min | Max |
    |-----|-------------------------------------------------------------------------|-----|-----|
    | 0   | number of the most novel candidates to query (most novel first)         | 0   | `N` |
    | 1   | samples drawn from each query's retrieval multinomial                   | 0   | `S` |
    | 2   | number of drop slots to drop (slots: the images the removal rule drops first) | 0 | `K` |
    | 3   | retrieval exponent: tau = `temperature * tau_factors[a]`                | 0   | `L - 1` |

    `action_mode="select"`: `MultiDiscrete([2] * N + [2] * K + [S + 1, L])`.

    | Num            | Action                                                       | Min | Max |
    |----------------|--------------------------------------------------------------|-----|-----|
    | 0 .. N-1       | 1 = query candidate `i` (candidates sorted most novel first) | 0   | 1   |
    | N .. N+K-1     | 1 = drop slot `j`                                            | 0   | 1   |
    | N+K            | samples drawn for each selected candidate                    | 0   | `S` |
    | N+K+1          | retrieval exponent level, as above                           | 0   | `L - 1` |

    Order within a step: the named drops leave the set, the queries draw their samples, the unique
    new draws enter (an image dropped in this step does not come back in it), then the fixed rule
    `removal` trims the set to `B` (it ranks the kept and the new images together). Drops that
    would empty the set keep its last named image. Padded candidates and slots (fewer real ones
    than `N`/`K`) and counts beyond the real ones are ignored (`info["ignored"]`);
    `action_masks()` gives sb3-contrib's flat mask (call `reset()` first). An action outside the
    action space raises `ValueError`.

    ## Observation Space
    A `Dict` of `float32` `Box` arrays in [0, 1] (`T` = topics of the pool's LDA model). A *step's
    images* are the `interval` images it drove (v2: its section); "section" in the keys means them:

    | Key                   | Shape  | Meaning |
    |-----------------------|--------|---------|
    | `candidate_novelty`   | `(N,)` | the last driven section's `N` most novel images (most novel first): their log-perplexity under the set, `(log P - l) / (2 (m - l))` clipped, `l` the lowest and `m` the median log-perplexity of section 0's images under the repository images (known at reset); padding 0 |
    | `candidate_mask`      | `(N,)` | 1 for a real candidate |
    | `drop_need`           | `(K,)` | need of the `K` slots (the set's images in the removal rule's order): the share of the last section's retrieval mass (Eq. 6, 7 restricted to the set, base tau) each one holds |
    | `drop_journey_need`   | `(K,)` | the same share over every section driven so far |
    | `drop_mask`           | `(K,)` | 1 for a real slot |
    | `section_topics`      | `(T,)` | mean topic mix of the last driven section |
    | `journey_topics`      | `(T,)` | mean topic mix of every image driven so far |
    | `sampling_set_topics` | `(T,)` | mean topic mix of the set |
    | `sampling_set_size`   | `(1,)` | `|SS| / B` |
    | `progress`            | `(1,)` | steps done / `n_steps` |
    | `section_metric`      | `(1,)` | the reward metric on the last driven section (as a fraction) |
    | `journey_metric`      | `(1,)` | the reward metric on every query driven so far |
    | `section_shift`       | `(1,)` | with `observe_shifts`: the total variation distance between `section_topics` and the section's before (0 at reset) |
    | `section_journey_gap` | `(1,)` | with `observe_shifts`: the same between `section_topics` and `journey_topics` |
    | `section_set_gap`     | `(1,)` | with `observe_shifts`: the same between `section_topics` and `sampling_set_topics` |

    Only what the robot has seen: the route images it has driven and its own set. Topic indices
    are those of the pool's LDA model (one shared repository: one model).

    ## Rewards
    `reward_t = 100 * M(images of step t | SS_t) - sample_cost * |added_t|` in AP points: `M` the metric
    `reward` (default the tolerant average precision) of the step's queries, each hypothesis its
    best earlier location ranked by its log posterior odds (Eq. 11-13) with the set `SS_t` held
    while driving it; recall over the section's queries with a true earlier match. A section with
    no such query scores 0 for every policy (`info["section_positives"] == 0`). `sample_cost` is
    paid per unique new image entering the set, even if the rule trims it again (v2's default
    `1 / B`: one budget's worth costs one AP point; v3's by its rule, above). `info` holds `journey_<reward>` (the metric over every query driven so far: at the end,
    the whole journey, section 0 included), `section_<reward>`, `reward_metric` and `reward_cost`
    (points), the queries, the images added, dropped (by the agent) and removed (by the rule), the
    tau used and the journey's seed.

    ## Starting State
    A journey drawn uniformly from the pool with the env's `np_random`; a warm-start set of
    `warm_start` (default `B // 2`) distinct repository images drawn uniformly with `np_random`;
    section 0 driven with it (scored into the journey metric, no reward). `options`:
    `scenario_seed` (pin a journey), `initial_sampling_set` (repository indices, at most `B`).

    ## Episode End
    Terminates after `n_steps` steps (sections 1..`n_steps` driven; default: 19 or fewer if a
    journey of the pool is shorter). No truncation: the registered `max_episode_steps` is
    `MAX_EPISODE_STEPS = 19`, and `n_steps` may not exceed it.

    ## Arguments

    | Argument         | Default                      | Meaning |
    |------------------|------------------------------|---------|
    | `preset`         | `"small"`                    | `"tiny"`, `"small"`, `"paper"` or `"city"` |
    | `scenario_seeds` | `"train"`                    | the journeys of the pool (split name, `"A-B"`, sequence) |
    | `source`         | `"scenario"`                 | `"scenario"` (cached pool entries) or `"synthetic"` (no rendering) |
    | `build`          | `False`                      | build missing pool entries here (progress bar) instead of raising |
    | `cache_dir`      | `None`                       | the artefact cache (`$SELFHELP_CACHE`, ...) |
    | `journeys`       | `"markov"` (v2: `"recurring"`) | how the pool's journeys move between districts |
    | `interval`       | `10` (v2: `None`)            | images per decision, 1..10,000 (`None`: one section per step) |
    | `n_steps`        | `None`                       | steps per episode (default the most the pool allows; at most 250, v2 19) |
    | `budget`         | `None`                       | `B`, 1..1,000,000 and at most the repository (default `BUDGETS[journeys][source][preset]`) |
    | `warm_start`     | `None`                       | images in the initial set, 1..`B` (default `B // 2`) |
    | `sample_cost`    | `None`                       | AP points per image transferred, 0..100 (default: v3 `SAMPLE_COSTS[source][preset]`, v2 `1 / B`) |
    | `reward`         | `"tolerant_average_precision"` | any fraction key of `LoopClosureMetrics.summary()` |
    | `removal`        | `"least_needed"`             | the fixed rule: `"least_needed"`, `"most_perplexing"`, `"oldest"` |
    | `removal_memory` | `None` (v2: `1`)             | steps the removal rule and `drop_need` look back on, 1..1,000,000 (`None`: the journey so far) |
    | `temperature`    | `None`                       | base tau, in (0, 1000] (default 10, the presets'; 1 with `length_scaled`) |
    | `length_scaled`  | `False`                      | multiply tau by the query's length `N_q` (`True` with tau 1: the literal Eq. 6) |
    | `tau_factors`    | `(0.25, 0.5, 1, 2, 4)`       | 1-16 increasing exponents holding 1, times the base tau, each product at most 1000 |
    | `action_mode`    | `"counts"`                   | `"counts"` or `"select"` |
    | `n_candidates`   | `None`                       | `N`, 1..1,000 (default v3 `interval`, v2 `2 k`, k = the preset's 25 most novel) |
    | `n_drop_slots`   | `None`                       | `K`, 1..100,000 (default v3 `B`, v2 `k`) |
    | `max_samples`    | `None`                       | `S`, 0..10,000 (default `2 n`, n = the preset's 50 samples) |
    | `render_mode`    | `None`                       | `"rgb_array"`: the images just driven, the set by district kind and the step rewards as a frame |
    | `observe_shifts` | `False`                      | add the three distances between topic mixes to the observation (a change of district shows in them) |

    Quick mode: `gym.make("SelfHelp/SamplingSet-v3", preset="tiny", source="synthetic")` runs a
    whole episode in about a second, with no cache.

    A missing pool is never built silently: `gym.make` raises `MissingPoolError` (a
    `FileNotFoundError`) naming the `selfhelp build --preset P --seeds S --cache-dir D` command, at
    once; `build=True` builds it instead. The pool is loaded at construction (memory-mapped), so a
    reset that switches journey only resets the running reductions. Start vector-env workers with
    `spawn`.

    ## Flattening (CleanRL, RLlib)
    Stable-baselines3 and sb3-contrib (PPO, RecurrentPPO with `MultiInputLstmPolicy`, MaskablePPO
    with `action_masks()`) take the `Dict` and `MultiDiscrete` spaces as they are. For libraries
    that want one `Box`, wrap with `gymnasium.wrappers.FlattenObservation` (the keys concatenated in
    sorted order). `MultiDiscrete` is a vector of categorical heads (CleanRL's
    `ppo_multidiscrete`, RLlib's default `MultiDiscrete` distribution); for a single `Discrete`
    head, enumerate the few actions you want. `action_masks()` is the concatenation of one boolean
    mask per head, in head order (RLlib's action-masking example takes it as an `action_mask` key
    of the observation).

    ## Version History
    * v3: journeys whose districts cannot be foreseen (a Markov chain, 2-6 kinds, sections of
      varying length), a decision every `interval` images, a budget of one and a half kinds by a
      rule, removal by need over the journey so far, a sample cost by a rule, `rgb_array` frames,
      upper bounds on every size argument. One class with v2 (`JourneyEnv`).
    * v2: journeys, online per-section scoring (reward in AP points), a compact budget by a
      criterion, warm start, drops in both modes, the retrieval exponent as an action,
      `length_scaled` (no `per_word`), a missing pool is an error, `max_episode_steps` registered.
    * v1: scenario pool per reset, default budget and cost per image, agent-chosen drops in
      `select` mode, observations limited to what the robot observed.
    * v0: one scenario per env, no default budget, whole-route metrics observed.
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 4}
    reset_options = (SCENARIO_SEED, INITIAL_SAMPLING_SET)
    unpickled = ("_pool", "_j", "_evo")
    step_unit = "steps"
    render_hint = "render_mode is None; make the env with render_mode='rgb_array' to render frames"
    observe_shifts = False  # an env pickled before the option existed observes no shifts

    def __init__(
        self,
        preset: str = "small",
        scenario_seeds: Any = "train",
        source: str = "scenario",
        build: bool = False,
        cache_dir: str | os.PathLike[str] | None = None,
        journeys: str = "markov",
        interval: int | None = 10,
        n_steps: int | None = None,
        budget: int | None = None,
        warm_start: int | None = None,
        sample_cost: float | None = None,
        reward: str = DEFAULT_REWARD,
        removal: str = "least_needed",
        removal_memory: int | None = None,
        temperature: float | None = None,
        length_scaled: bool = False,
        tau_factors: Sequence[float] = TAU_FACTORS,
        action_mode: str = "counts",
        n_candidates: int | None = None,
        n_drop_slots: int | None = None,
        max_samples: int | None = None,
        render_mode: str | None = None,
        observe_shifts: bool = False,
    ) -> None:
        super().__init__()
        self._configure(JourneyConfig.from_arguments(
            **{k: v for k, v in locals().items() if k not in ("self", "__class__")}))
        self._attach()
        T, N, K = self.n_topics, self.n_candidates, self.n_drop_slots
        box: Callable[[int], spaces.Box] = lambda n: spaces.Box(0.0, 1.0, (n,), np.float32)  # noqa: E731
        self.observation_space = spaces.Dict({
            "candidate_novelty": box(N), "candidate_mask": box(N),
            "drop_need": box(K), "drop_journey_need": box(K), "drop_mask": box(K),
            "section_topics": box(T), "journey_topics": box(T), "sampling_set_topics": box(T),
            "sampling_set_size": box(1), "progress": box(1), "section_metric": box(1), "journey_metric": box(1),
            **({key: box(1) for key in SHIFT_KEYS} if self.observe_shifts else {}),
        })
        L, S = len(self.tau_factors), self.max_samples
        nvec = [N + 1, S + 1, K + 1, L] if self.action_mode == "counts" else [2] * N + [2] * K + [S + 1, L]
        self.action_space = spaces.MultiDiscrete(np.array(nvec, dtype=np.int64))
        self._started = False
        self._frame_images: Any = None

    @classmethod
    def check_arguments(cls, **kwargs: Any) -> dict[str, Any]:
        """Validate constructor arguments without loading any journey (commands call this before
        any work). Raises ``ValueError`` naming the argument; returns the resolved settings that do
        not depend on the pool."""
        allowed = set(inspect.signature(cls.__init__).parameters) - {"self"}
        unknown = sorted(set(kwargs) - allowed)
        if unknown:
            raise ValueError(f"unknown SamplingSet argument(s) {unknown}; allowed: {', '.join(sorted(allowed))}")
        defaults = {k: p.default for k, p in inspect.signature(cls.__init__).parameters.items()
                    if p.default is not inspect.Parameter.empty}
        config = JourneyConfig.from_arguments(**{**defaults, **kwargs})
        names = ("preset", "source", "scenario_seeds", "journeys", "interval", "budget", "warm_start", "sample_cost",
                 "temperature", "k_novel", "n_samples", "n_candidates", "n_drop_slots", "max_samples")
        return {k: getattr(config, k) for k in names}

    def _configure(self, config: JourneyConfig) -> None:
        """Keep ``config`` (``self.config``) and its settings as the env's attributes."""
        self.config = config
        self.preset, self.source, self.scenario_seeds = config.preset, config.source, config.scenario_seeds
        self.build, self.cache_dir, self.journeys, self.interval = (config.build, config.cache_dir, config.journeys,
                                                                    config.interval)
        self._max_steps, self._n_steps_arg = config.max_steps, config.n_steps
        self.reward_name, self.action_mode, self.render_mode = config.reward, config.action_mode, config.render_mode
        self.budget, self.warm_start, self.sample_cost = config.budget, config.warm_start, config.sample_cost
        self.length_scaled, self.temperature = config.length_scaled, config.temperature
        self.tau_factors, self.base_tau_level = config.tau_factors, config.base_tau_level
        self._removal_memory_arg = config.removal_memory
        self.evolution_config, self.k_novel, self.n_samples = config.evolution_config, config.k_novel, config.n_samples
        self.n_candidates, self.n_drop_slots, self.max_samples = (config.n_candidates, config.n_drop_slots,
                                                                  config.max_samples)
        self.observe_shifts = config.observe_shifts

    def _attach(self) -> None:
        entries = load_journeys(self.source, self.preset, self.scenario_seeds, self.cache_dir, build=self.build,
                                journeys=self.journeys)
        shapes = {(e.arrays.n_repository, e.route_theta.shape[1]) for e in entries.values()}
        if len(shapes) != 1:
            raise ValueError(f"the journeys of scenario_seeds={self.scenario_seeds} differ in repository size or "
                             f"topics {sorted(shapes)}; a pool must share one repository")
        self.n_repository, self.n_topics = shapes.pop()
        if self.warm_start > self.n_repository or self.budget > self.n_repository:
            raise ValueError(f"budget={self.budget} / warm_start={self.warm_start} exceed the repository's "
                             f"{self.n_repository} images")
        units = {s: _route_units(e.arrays, self.interval) for s, e in entries.items()}
        shortest = min(u.max() + 1 for u in units.values())
        what = "sections" if self.interval is None else f"decision intervals of {self.interval} images"
        if shortest < 2:
            raise ValueError(f"a journey of scenario_seeds={self.scenario_seeds} has {shortest} {what}; "
                             "the env needs at least 2")
        most = min(self._max_steps, int(shortest) - 1)
        if self._n_steps_arg is not None and self._n_steps_arg > most:
            raise ValueError(f"n_steps={self._n_steps_arg} exceeds what the shortest journey allows "
                             f"({shortest} {what}); allowed: 1..{most}")
        if self._n_steps_arg is None and int(shortest) - 1 > self._max_steps:
            raise ValueError(f"interval={self.interval} gives {int(shortest) - 1} steps, more than the registered "
                             f"{self._max_steps}; choose a longer interval or n_steps <= {self._max_steps}")
        self.n_steps = most if self._n_steps_arg is None else self._n_steps_arg
        tolerant = self.reward_name.startswith("tolerant_")
        self._stat = self.reward_name.removeprefix("tolerant_")
        self._pool: dict[int, _Journey] = {}
        for s, e in entries.items():
            u = units[s]
            a = e.arrays if self.interval is None else dataclasses.replace(e.arrays, route_sections=u)
            n_units = int(u.max()) + 1
            memory = n_units if self._removal_memory_arg is None else self._removal_memory_arg
            config = dataclasses.replace(self.evolution_config, n_cycles=n_units, removal_memory=memory)
            pairs = a.tolerant_pairs if tolerant else a.gt_pairs
            idx = [np.flatnonzero(u == i) for i in range(n_units)]
            lp = a.route_repo_log_perplexity[idx[0]]  # known at reset: no look at the route ahead
            kinds = e.route_kinds if e.route_kinds is not None else e.route_styles
            unit_kinds = np.array([_majority(kinds[i]) for i in idx])
            self._pool[s] = _Journey(e, SamplingSetEvolution(a, config), idx, pairs,
                                     has_true_match(a.n_route, pairs, a.exclude_window),
                                     float(lp.min()), float(np.median(lp)), unit_kinds)

    def _restore(self, evolution_state: tuple[np.ndarray, int]) -> None:
        self._j = self._pool[self._seed]
        self._evo = self._j.evolution.clone()
        self._evo.set_state(*evolution_state)

    # -- the episode (SelfHelpEnv's reset and step) ------------------------------------------

    def _start(self, options: dict[str, Any]) -> None:
        s = self._pick_scenario(options)
        j = self._pool[s]
        initial = options.get(INITIAL_SAMPLING_SET)
        if initial is None:
            initial = self.np_random.choice(self.n_repository, size=self.warm_start, replace=False)
        else:
            initial = np.unique(self._initial_set(initial, self.n_repository, self.budget))
        self._seed, self._j = s, j
        self._evo = j.evolution  # each journey's own object, reset here; lookahead plays on clones
        self._evo.reset(initial=initial)
        n = j.entry.arrays.n_route
        self._t = 0
        self._score = np.zeros(n)
        self._driven = np.zeros(n, dtype=bool)
        self._last = StepRecord.empty()
        self._rewards: list[float] = []
        self._pending = 0
        self._drive(0)

    def _play(self, action: Any) -> tuple[float, float]:
        queries, drops, n_samples, level, ignored = self._decode(action)
        evo = self._evo
        if drops.size:
            evo.set_state(evo.sampling_set[~np.isin(evo.sampling_set, drops)], evo.cycle)
        tau = self.temperature * self.tau_factors[level]
        added = evo.improve(queries, n_samples, self.np_random, temperature=tau, exclude=drops)
        removed = evo.last_removed
        evo.advance()
        self._t += 1
        self._drive(self._t)
        cost = self.sample_cost * (added.size + self._pending)
        self._pending = 0
        gain = POINTS * self._section_value
        self._last = StepRecord(np.zeros(0, np.int64), queries, added, drops, removed, n_samples, ignored, tau)
        self._rewards = self._rewards + [float(gain - cost)]
        return gain, cost

    def _done(self) -> bool:
        return self._t >= self.n_steps

    def _length(self) -> int:
        return self.n_steps

    def _fork(self) -> Callable[[], None]:
        self._evo = self._evo.clone()
        self._score, self._driven = self._score.copy(), self._driven.copy()
        return lambda: None

    def render(self) -> np.ndarray | None:
        """``render_mode="rgb_array"``: the frame of the current state (:func:`_render.draw_journey_frame`):
        the images just driven (thumbnails when the journey's images are in the cache, else their
        novelty as bars), the set's make-up by district kind and the step rewards so far."""
        return super().render()

    def _frame(self) -> np.ndarray:
        if not self._started:
            raise RuntimeError("render() needs a state: call reset() first")
        from selfhelp_env.envs import _render

        j, evo = self._j, self._evo
        unit = j.units[self._t]
        kinds = j.entry.repo_kinds if j.entry.repo_kinds is not None else j.entry.repo_styles
        names, counts = np.unique(np.asarray(kinds)[evo.sampling_set], return_counts=True)
        record = _render.JourneyFrame(
            title=(f"journey {self._seed}  step {self._t}/{self.n_steps}  |SS|={evo.sampling_set.size}/{self.budget}  "
                   f"driving {j.unit_kinds[self._t]}"),
            images=self._unit_images(unit), novelty=self._novelty(evo.log_perplexity_to_sampling_set(unit)),
            set_kinds=tuple(str(n) for n in names), set_counts=tuple(int(c) for c in counts),
            current_kind=str(j.unit_kinds[self._t]), rewards=tuple(self._rewards))
        return _render.draw_journey_frame(record)

    def _unit_images(self, unit: np.ndarray) -> Any:
        """The route images of ``unit`` from the cache (``None`` for synthetic journeys or when
        they are not cached)."""
        if self.source != "scenario":
            return None
        if self._frame_images is None or self._frame_images[0] != self._seed:
            from selfhelp_env.envs._journeys import route_images

            self._frame_images = (self._seed, route_images(self.preset, self._seed, self.cache_dir, self.journeys))
        images = self._frame_images[1]
        return None if images is None else images[unit]

    # -- helpers for agents ----------------------------------------------------------------

    def action_masks(self) -> np.ndarray:
        """Flat boolean mask over every sub-action value, in head order (sb3-contrib
        ``MaskablePPO``). Needs a running episode: call ``reset()`` first."""
        if not self._started:
            raise RuntimeError("action_masks() needs a state: call reset() first")
        n_real, k_real = int(self._cand.size), int(self._slots.size)
        rest = np.ones(self.max_samples + 1 + len(self.tau_factors), dtype=bool)
        if self.action_mode == "counts":
            q = self._count_mask(self.n_candidates, n_real)
            d = self._count_mask(self.n_drop_slots, min(k_real, self._evo.sampling_set.size - 1))
            return np.concatenate([q, rest[: self.max_samples + 1], d, rest[self.max_samples + 1:]])
        return np.concatenate([self._select_mask(self.n_candidates, n_real),
                               self._select_mask(self.n_drop_slots, k_real), rest])

    def paper_action(self, k: int | None = None, n: int | None = None, n_drop: int = 0,
                     tau_level: int | None = None) -> np.ndarray:
        """The action "query the ``k`` most novel candidates, ``n`` samples each, drop the first
        ``n_drop`` slots, tau level ``tau_level``"; the defaults are Algorithm 1's (the preset's k
        and n, no drops, the base tau), each clipped to this action space."""
        k, n = self._paper_k_n(k, n)
        n_drop = _config.check_int("n_drop", n_drop, 0)
        level = self.base_tau_level if tau_level is None else \
            _config.check_int("tau_level", tau_level, 0, len(self.tau_factors) - 1)
        k, n_drop = min(k, self.n_candidates), min(n_drop, self.n_drop_slots)
        if self.action_mode == "counts":
            return np.array([k, n, n_drop, level], dtype=np.int64)
        N, K = self.n_candidates, self.n_drop_slots
        return self._selection(N + K + 2, [(0, k), (N, n_drop)], [n, level])

    def lookahead(self, actions: Any) -> float:
        """PRIVILEGED (references only): the summed reward that playing ``actions`` (one action, or
        a sequence played one per step; fewer if the episode ends first) would earn from now, with
        the same random draws the real steps will make; the env is left exactly as it was (the
        steps run on a copy of the state; the journey arrays are shared, not copied)."""
        self._check_running("lookahead()")
        return self._lookahead([actions] if np.ndim(actions) == 1 else list(actions))

    def set_sampling_set(self, sampling_set: Any) -> None:
        """PRIVILEGED (references only): replace the set by ``sampling_set`` (repository indices, at
        most ``B``) before the next step; the images that were not in the set are charged as
        transferred (``sample_cost`` each) in the next step's reward, whatever that step's action
        adds on top."""
        self._check_running("set_sampling_set()")
        new = np.unique(index_list("sampling_set", sampling_set, self.n_repository))
        if new.size > self.budget:
            raise ValueError(f"sampling_set has {new.size} images; the budget allows {self.budget}")
        self._pending += int(np.setdiff1d(new, self._evo.sampling_set).size)
        self._evo.set_state(new, self._evo.cycle)
        self._refresh()

    def unit_metric(self, unit: int, sampling_set: Any) -> float:
        """PRIVILEGED (references and measurements only): the reward metric (a fraction) that
        step ``unit``'s images would score if driven with ``sampling_set`` (repository indices)
        against the map of every earlier image; the env is left as it was. A query's score depends
        on the set it is matched with, not on how earlier images were scored."""
        if not self._started:
            raise RuntimeError("unit_metric() needs a journey: call reset() first")
        j = self._j
        t = _config.check_int("unit", unit, 0, len(j.units) - 1)
        evo = j.evolution.clone()
        evo.set_state(np.unique(index_list("sampling_set", sampling_set, self.n_repository)), min(t, evo.n_sections - 1))
        best, odds = evo.scores()
        mask = np.zeros(j.entry.arrays.n_route, dtype=bool)
        mask[j.units[t]] = True
        curve = precision_recall(odds, np.where(mask, best, -1), j.pairs, j.has_true & mask)
        return float(getattr(curve, self._stat))

    @property
    def unit_kinds(self) -> np.ndarray:
        """PRIVILEGED: the district kind most of each step's images are of (index 0: the images
        driven at reset), for the current journey."""
        if not self._started:
            raise RuntimeError("unit_kinds needs a journey: call reset() first")
        return self._j.unit_kinds.copy()

    @property
    def steps_left(self) -> int:
        """Steps until the episode ends."""
        return self.n_steps - self._t if self._started else self.n_steps

    @property
    def step_index(self) -> int:
        """Steps done in this episode (0 after reset)."""
        return self._t if self._started else 0

    @property
    def evolution(self) -> SamplingSetEvolution:
        """The current journey's Algorithm 1 state (read it; stepping it desynchronises the env)."""
        return self._evo

    @property
    def entry(self) -> Any:
        """The current journey's :class:`~selfhelp_env.scenario.PoolEntry` (privileged)."""
        return self._j.entry

    @property
    def scenario_seed(self) -> int | None:
        return self._seed if self._started else None

    # -- internals -------------------------------------------------------------------------

    def _curve(self, queries: np.ndarray) -> PRCurve:
        """The reward metric's PR curve over ``queries`` (a boolean mask) as they were driven."""
        j = self._j
        bm = np.where(queries, self._best_match, -1)
        return precision_recall(self._score, bm, j.pairs, j.has_true & queries)

    def _drive(self, t: int) -> None:
        """Drive section ``t`` with the current set: score its queries against the map so far."""
        sec = self._j.units[t]
        self._best_match, odds = self._evo.scores()
        self._score[sec] = odds[sec]
        self._driven[sec] = True
        mask = np.zeros_like(self._driven)
        mask[sec] = True
        section = self._curve(mask)
        self._section_value = float(getattr(section, self._stat))
        self._section_positives = int(section.n_positive)
        self._journey_value = float(getattr(self._curve(self._driven), self._stat))

    def _refresh(self) -> None:
        """Candidates (last driven section, most novel first) and drop slots (the rule's order)."""
        evo = self._evo
        self._cand, _ = evo.candidates(self.n_candidates)
        self._cand_lp = evo.log_perplexity_to_sampling_set(self._cand)
        ss = evo.sampling_set
        need = evo.need()
        order = evo.removal_order(need=need)
        journey = np.flatnonzero(self._driven)
        journey_need = need if np.array_equal(evo.recent_route(), journey) else evo.need(route=journey)
        self._slots = ss[order][: self.n_drop_slots]
        self._need = need[order][: self.n_drop_slots]
        self._journey_need = journey_need[order][: self.n_drop_slots]

    def _decode(self, action: Any) -> tuple[np.ndarray, np.ndarray, int, int, int]:
        a = check_action(action, self.action_space, self.action_mode)
        n_samples, level = int(a[-2]) if self.action_mode == "select" else int(a[1]), int(a[-1])
        if self.action_mode == "counts":
            (queries, ignored_q), (drops, ignored_d) = self._first(self._cand, int(a[0])), self._first(self._slots, int(a[2]))
        else:
            N, K = self.n_candidates, self.n_drop_slots
            (queries, ignored_q) = self._selected(self._cand, a[:N].astype(bool))
            (drops, ignored_d) = self._selected(self._slots, a[N: N + K].astype(bool))
        # the set may not become empty
        drops, ignored = self._keep_one(drops, ignored_q + ignored_d, int(self._evo.sampling_set.size))
        return queries, drops, n_samples, level, ignored

    def _novelty(self, lp: np.ndarray) -> np.ndarray:
        j = self._j
        result: np.ndarray = np.clip((lp - j.lp_lo) / (2.0 * max(j.lp_mid - j.lp_lo, 1e-9)), 0.0, 1.0)
        return result

    def _obs(self) -> dict[str, np.ndarray]:
        j, evo = self._j, self._evo
        e = j.entry
        N, K = self.n_candidates, self.n_drop_slots
        f = np.float32

        def padded(values: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray]:
            out, mask = np.zeros(size, f), np.zeros(size, f)
            out[: values.size], mask[: values.size] = np.clip(values, 0.0, 1.0), 1.0
            return out, mask

        nov, cmask = padded(self._novelty(self._cand_lp), N)
        need, dmask = padded(self._need, K)
        jneed, _ = padded(self._journey_need, K)
        topics: Callable[[np.ndarray], np.ndarray] = lambda th: np.clip(th.mean(axis=0), 0.0, 1.0).astype(f)  # noqa: E731
        scalar: Callable[[float], np.ndarray] = lambda v: np.array([np.clip(v, 0.0, 1.0)], dtype=f)  # noqa: E731
        obs = {
            "candidate_novelty": nov, "candidate_mask": cmask,
            "drop_need": need, "drop_journey_need": jneed, "drop_mask": dmask,
            "section_topics": topics(e.route_theta[j.units[self._t]]),
            "journey_topics": topics(e.route_theta[self._driven]),
            "sampling_set_topics": topics(e.repo_theta[evo.sampling_set]),
            "sampling_set_size": scalar(evo.sampling_set.size / self.budget),
            "progress": scalar(self._t / self.n_steps),
            "section_metric": scalar(self._section_value),
            "journey_metric": scalar(self._journey_value),
        }
        if self.observe_shifts:
            section = obs["section_topics"].astype(np.float64)
            before = topics(e.route_theta[j.units[self._t - 1]]) if self._t > 0 else obs["section_topics"]

            def distance(other: np.ndarray) -> np.ndarray:  # total variation between topic mixes
                return scalar(0.5 * float(np.abs(section - other.astype(np.float64)).sum()))

            obs.update(section_shift=distance(before), section_journey_gap=distance(obs["journey_topics"]),
                       section_set_gap=distance(obs["sampling_set_topics"]))
        return obs

    def _info(self, gain: float, cost: float) -> dict[str, Any]:
        info: dict[str, Any] = {
            f"journey_{self.reward_name}": self._journey_value,
            f"section_{self.reward_name}": self._section_value,
            "section": int(self._t),
            "section_positives": self._section_positives,
            "step": int(self._t),
            "sampling_set_size": int(self._evo.sampling_set.size),
            "budget": int(self.budget),
            "scenario_seed": int(self._seed),
            "district_kind": str(self._j.unit_kinds[self._t]),
        }
        info.update(self._step_info(self._last, gain, cost, temperature=True))
        return info


def _route_units(arrays: Any, interval: int | None) -> np.ndarray:
    """The step of each route image: its section (``interval=None``), or its position along the
    journey divided by ``interval`` (decision points that ignore section boundaries)."""
    if interval is None:
        return np.asarray(arrays.route_sections, dtype=np.int64)
    return np.arange(arrays.n_route, dtype=np.int64) // int(interval)


def _majority(values: np.ndarray) -> str:
    names, counts = np.unique(np.asarray(values).astype(str), return_counts=True)
    return str(names[int(np.argmax(counts))])


#: the name checkpoints written before the env base pickled this module's step records under
_StepRecord = PickledStepRecord
