"""``SelfHelp/SamplingSet-v0``: choose which perplexing images to query and how many repository
samples to retrieve for each, one improvement cycle (route section) per step."""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces

from selfhelp_env import _config
from selfhelp_env.envs._base import INITIAL_SAMPLING_SET, SelfHelpEnv, StepRecord
from selfhelp_env.envs._common import check_action
from selfhelp_env.envs._metrics import pr_curve
from selfhelp_env.envs._render import RenderRecord, draw_frame
from selfhelp_env.envs.legacy._backend import EARLIER_WORLD, SOURCES, EnvBackend, get_backend
from selfhelp_env.envs.legacy._route_cycle import (
    RENDER_MODES,
    RouteCycleConfig,
    RouteCycleEnv,
    check_sample_cost,
)
from selfhelp_env.evolution import SamplingSetEvolution

log = logging.getLogger(__name__)

REWARDS = ("max_precision", "average_precision", "recall_at_100")
METRIC_NAMES = REWARDS  # order of obs["metrics"]


@dataclass(frozen=True)
class SamplingSetV0Config(RouteCycleConfig):
    """:class:`SamplingSetEnv`'s arguments, validated and resolved (no scenario loaded):
    :meth:`from_arguments` raises ``ValueError`` naming a bad argument; ``n_cycles`` is checked
    against the route's sections when the env loads its scenario."""

    scenario_seed: int
    sample_cost: float

    @classmethod
    def from_arguments(cls, *, preset: str, scenario_seed: int, sample_cost: float, source: str,
                       **shared: Any) -> SamplingSetV0Config:
        """Validate and resolve :class:`SamplingSetEnv`'s constructor arguments (all of them, by
        name; ``shared``: those :meth:`RouteCycleConfig.check` takes)."""
        preset = _config.check_preset(preset)
        seed = _config.check_int("scenario_seed", scenario_seed, 0)
        cost = check_sample_cost(sample_cost)
        return cls(**cls.check(preset=preset, rewards=REWARDS, source=source, sources=SOURCES, **shared),
                   scenario_seed=seed, sample_cost=cost)


class SamplingSetEnv(RouteCycleEnv, SelfHelpEnv):
    r"""
    ## Description
    The robot of *Self Help: Seeking Out Perplexing Images for Ever Improving Navigation* improves
    its own FAB-MAP loop-closure detection by growing the FAB-MAP *sampling set* (the images whose
    location models form the "new place" term, Eq. 13) from a large image repository. Algorithm 1 of
    the paper does it with a fixed policy: in each improvement cycle the robot observes one section
    of its route, finds the `k = 25` observed images that are least explained by the sampling set
    (lowest redundancy, Eq. 8-10: highest LDA topic perplexity), and for each draws `n = 50` samples
    from the language-model retrieval multinomial over the repository (Eq. 6, 7), adding the unique
    draws to the sampling set. After each cycle FAB-MAP is run over the whole route with the new
    sampling set and scored by precision-recall against ground-truth loop closures.

    This environment hands the choice to an agent: **one episode is a run of improvement cycles
    over one cached scenario** (simulated urban repository, observed City-Centre-like route, topic
    model, Chow-Liu tree and all likelihoods precomputed); **one step is one cycle**. The action
    says which of the current section's most novel images to query and how many samples to draw
    for each; the reward is the improvement of a loop-closure metric, minus an optional cost per
    image added to the sampling set. A step only touches `(N,)`-sized running reductions over the
    sampling set's columns, so it is cheap (milliseconds on the `small` preset).

    The paper's policy is the action "query the `k` most novel candidates with `n` samples each"
    (`agents/paper_policy.py`, `env.unwrapped.paper_action()`).

    ## Action Space
    `action_mode="counts"` (default): `MultiDiscrete([max_queries + 1, max_samples + 1])`.

    | Num | Action                                                                 | Min | Max           |
    |-----|------------------------------------------------------------------------|-----|---------------|
    | 0   | number of the most novel candidates to query (taken most novel first)  | 0   | `max_queries` |
    | 1   | number of samples drawn from each query's retrieval multinomial        | 0   | `max_samples` |

    `action_mode="select"`: `MultiDiscrete([2] * n_candidates + [max_samples + 1])`.

    | Num                | Action                                                            | Min | Max           |
    |--------------------|-------------------------------------------------------------------|-----|---------------|
    | 0 .. N-1           | 1 = query candidate `i` (candidates sorted most novel first)      | 0   | 1             |
    | N                  | number of samples drawn for each selected candidate               | 0   | `max_samples` |

    A query count above the number of candidates the section really has (sections smaller than
    `n_candidates`), and selections of such padded candidates, are ignored (`info["ignored"]`);
    `env.unwrapped.action_masks()` gives the flat boolean mask that sb3-contrib's `MaskablePPO`
    expects. Anything that is not an element of the action space (wrong shape, non-integers, out of
    range) raises `ValueError`. Querying nothing or drawing zero samples is a valid "wait" action.

    ## Observation Space
    A single-level `Dict` of `float32` `Box` arrays (`N = n_candidates`, `T` = LDA topics):

    | Key                   | Shape  | Min | Max | Meaning                                                                                   |
    |-----------------------|--------|-----|-----|-------------------------------------------------------------------------------------------|
    | `candidate_redundancy`| `(N,)` | -1  | 1   | redundancy `R(d_q \| SS)` (Eq. 9) of the current section's `N` most novel images, most novel first, on a log scale normalised per scenario: `(m - log Perplexity(d_q \| SS)) / (m - l)` with `l` the lowest and `m` the median route-repository log-perplexity of the scenario (1: explained as well as any route image can be, 0: as well as a median pair, clipped at -1); padding 0 |
    | `candidate_mask`      | `(N,)` | 0   | 1   | 1 for a real candidate, 0 for padding (section smaller than `N`) or after the last cycle  |
    | `section_topics`      | `(T,)` | 0   | 1   | mean LDA topic mix `θ` of the current section's images                                    |
    | `sampling_set_topics` | `(T,)` | 0   | 1   | mean topic mix of the sampling set                                                        |
    | `sampling_set_size`   | `(1,)` | 0   | 1   | sampling-set size / `budget` (or / repository size without a budget)                      |
    | `cycle`               | `(1,)` | 0   | 1   | cycles done / `n_cycles`                                                                  |
    | `metric`              | `(1,)` | 0   | 1   | current value of the reward metric                                                        |
    | `metrics`             | `(3,)` | 0   | 1   | current maximum precision, average precision, recall at 100 % precision                   |

    After the last cycle the candidate arrays and `section_topics` are zero.

    ## Rewards
    ***reward*** *=* *metric(SS after the cycle) - metric(SS before it) - sample_cost × (images added)*,
    where *metric* is `reward`: `"max_precision"` (the paper's number: highest precision at non-zero
    recall), `"average_precision"` (area under the PR step curve) or `"recall_at_100"` (highest recall
    at precision 1), all computed by FAB-MAP over the whole route. The undiscounted return is
    therefore the final metric minus the initial one minus the total sampling cost. `info` holds
    `reward_metric` and `reward_cost` (the two terms), every metric, `sampling_set_size`, and
    `queries` (route indices), `added`/`removed` (repository indices; these three as tuples of
    `int`, so vector envs can batch them), `n_queries`, `n_added`, `n_samples`, `cycle` and `ignored`.

    ## Starting State
    The sampling set is one repository image drawn uniformly with `self.np_random` (Algorithm 1,
    line 1); the cycle counter is 0, so the first observation shows route section 0. The scenario
    itself (worlds, words, topics, likelihoods) is fixed by `scenario_seed`, not by the reset seed.

    ## Episode End
    ### Termination
    After `n_cycles` steps (every improvement cycle done).
    ### Truncation
    None (no time limit beyond `n_cycles`).

    ## Arguments
    ```python
    import gymnasium as gym
    import selfhelp_env
    env = gym.make("SelfHelp/SamplingSet-v0", preset="small", action_mode="select", sample_cost=1e-4)
    ```

    | Parameter       | Type            | Default            | Description |
    |-----------------|-----------------|--------------------|-------------|
    | `preset`        | **str**         | `"small"`          | scenario sizes: `"paper"`, `"small"`, `"tiny"` (NOTES.md) |
    | `scenario_seed` | **int**         | `0`                | seed of the simulated scenario (worlds, vocabulary, topics); hold seeds out for evaluation |
    | `n_cycles`      | **int \| None** | `None`             | improvement cycles per episode; `None`: the preset's (10; `tiny`: 3); at most the number of route sections |
    | `reward`        | **str**         | `"max_precision"`  | metric whose improvement is rewarded: `"max_precision"`, `"average_precision"`, `"recall_at_100"` |
    | `sample_cost`   | **float**       | `0.0`              | cost per image added to the sampling set, in [0, 1] |
    | `budget`        | **int \| None** | `None`             | maximum sampling-set size; above it images are removed by `removal` (the paper: unbounded) |
    | `removal`       | **str**         | `"least_needed"`   | removal rule under a budget (`selfhelp_env.evolution.REMOVAL_RULES`) |
    | `temperature`   | **float \| None** | `None`          | retrieval exponent tau: `p_j ∝ P(d_q \| d_j)^(tau / N_q)` = `Perplexity(d_q \| d_j)^-tau` (`None`: the preset's, tau = 10 with `length_scaled=False`; DESIGN.md, "The retrieval multinomial") |
    | `per_word`      | **bool**        | `False`            | force `length_scaled=False` (weights `Perplexity^-tau`); the presets already use it, so it matters only for a config with `length_scaled=True` (tau x `N_q`, the literal Eq. 6 product at tau = 1) |
    | `action_mode`   | **str**         | `"counts"`         | `"counts"` or `"select"` (see Action Space) |
    | `n_candidates`  | **int \| None** | `None`             | `N`, most novel images shown per section; `None`: `2 k` |
    | `max_queries`   | **int \| None** | `None`             | largest query count (`"counts"`); `None`: `N`; at most `N` |
    | `max_samples`   | **int \| None** | `None`             | largest sample count per query; `None`: `2 n` |
    | `render_mode`   | **str \| None** | `None`             | `"rgb_array"`: section images, chosen queries and PR curve as a `uint8` frame |
    | `cache_dir`     | **str \| None** | `None`             | artefact cache (default: `$SELFHELP_CACHE` or the user cache) |
    | `source`        | **str**         | `"scenario"`       | `"scenario"` (the simulated worlds) or `"synthetic"` (structured random arrays of the preset's sizes, for tests and smoke runs) |

    `k` and `n` are the preset's paper-policy values (`small`/`paper`: 25 and 50; `tiny`: 5 and 10).

    Each process loads the scenario once (from the disk cache; a cold cache builds it, which renders
    MuJoCo scenes) and shares it between its envs; pickling an env keeps only its episode state. Start
    vector-env workers with `spawn` or `forkserver`, never `fork` after rendering in the parent
    (Mesa hangs): `gym.make_vec(..., vectorization_mode="async", vector_kwargs={"context": "spawn"})`
    or `SubprocVecEnv(fns, start_method="spawn")`.

    ## Version History
    * v0: Initial version. Later fixes that keep its API: a non-integer `initial_sampling_set`
      (e.g. `[1.5]`) and a non-number `temperature` (e.g. `"2"`) raise `ValueError` naming them
      (they were truncated / failed at `step`), and so do a `sample_cost` above 1 and `options`
      that are not a dict; rendering draws a frozen record built by the env
      (`render_record()`). `SamplingSet-v1` is the version with scenario pools, a budget and drops.
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 2}
    reset_options = (INITIAL_SAMPLING_SET,)
    unpickled = ("_backend", "_evo")

    def __init__(
        self,
        preset: str = "small",
        scenario_seed: int = 0,
        n_cycles: int | None = None,
        reward: str = "max_precision",
        sample_cost: float = 0.0,
        budget: int | None = None,
        removal: str = "least_needed",
        temperature: float | None = None,
        per_word: bool = False,
        action_mode: str = "counts",
        n_candidates: int | None = None,
        max_queries: int | None = None,
        max_samples: int | None = None,
        render_mode: str | None = None,
        cache_dir: str | os.PathLike[str] | None = None,
        source: str = "scenario",
    ) -> None:
        super().__init__()
        config = SamplingSetV0Config.from_arguments(
            **{k: v for k, v in locals().items() if k not in ("self", "__class__")})
        self._keep_settings(config)
        self.scenario_seed, self.sample_cost = config.scenario_seed, config.sample_cost
        self.n_cycles, self.budget = config.evolution_config.n_cycles, config.evolution_config.budget

        self._attach()  # loads (or builds) the scenario once per process; validates n_cycles
        T = self._backend.n_topics
        N = self.n_candidates
        f32 = np.float32
        self.observation_space = spaces.Dict(
            {
                "candidate_redundancy": spaces.Box(-1.0, 1.0, (N,), f32),
                "candidate_mask": spaces.Box(0.0, 1.0, (N,), f32),
                "section_topics": spaces.Box(0.0, 1.0, (T,), f32),
                "sampling_set_topics": spaces.Box(0.0, 1.0, (T,), f32),
                "sampling_set_size": spaces.Box(0.0, 1.0, (1,), f32),
                "cycle": spaces.Box(0.0, 1.0, (1,), f32),
                "metric": spaces.Box(0.0, 1.0, (1,), f32),
                "metrics": spaces.Box(0.0, 1.0, (len(METRIC_NAMES),), f32),
            }
        )
        if self.action_mode == "counts":
            self.action_space = spaces.MultiDiscrete(np.array([self.max_queries + 1, self.max_samples + 1], dtype=np.int64))
        else:
            self.action_space = spaces.MultiDiscrete(np.array([2] * N + [self.max_samples + 1], dtype=np.int64))

        self._cand = np.zeros(0, dtype=np.int64)  # current candidates (route indices), most novel first
        self._cand_r = np.zeros(0)
        self._metrics = None
        self._initial_metrics = None
        self._last = StepRecord.empty()
        self._started = False

    # -- scenario attachment (not pickled) --------------------------------------------------

    def _attach(self) -> None:
        self._backend: EnvBackend = get_backend(self.source, self.preset, self.scenario_seed, self.cache_dir,
                                                world=EARLIER_WORLD)
        n_sec = self._backend.arrays.n_sections
        if self.n_cycles > n_sec:
            raise ValueError(
                f"n_cycles={self.n_cycles} exceeds the scenario's {n_sec} route sections; allowed: 1..{n_sec}"
            )
        self._evo = SamplingSetEvolution(self._backend.arrays, self.evolution_config)
        self._log_v = float(np.log(max(self._backend.vocab_size, 2)))
        lp = self._backend.arrays.route_repo_log_perplexity
        self._red_lo = float(lp.min())
        self._red_mid = float(np.median(lp))
        self._red_scale = max(self._red_mid - self._red_lo, 1e-9)

    def _restore(self, evolution_state: tuple[np.ndarray, int]) -> None:
        ss, cycle = evolution_state
        self._evo.reset(initial=ss)
        self._evo.set_state(ss, int(cycle))

    # -- the episode (SelfHelpEnv's reset and step) ------------------------------------------

    def _start(self, options: dict[str, Any]) -> None:
        initial = options.get(INITIAL_SAMPLING_SET)
        if initial is None:
            self._evo.reset(self.np_random)
        else:
            self._evo.reset(initial=self._initial_set(initial, self._backend.n_repository, None))
        self._metrics = self._evo.evaluate()
        self._initial_metrics = self._metrics
        self._last = StepRecord.empty(self._section_now())

    def _play(self, action: Any) -> tuple[float, float]:
        queries, n_samples, ignored = self._decode(action)
        before = self._metrics
        section = self._section_now()
        res = self._evo.step(n=n_samples, rng=self.np_random, queries=queries)
        self._metrics = res.metrics
        gain = float(self._metric_value(res.metrics) - self._metric_value(before))
        cost = float(self.sample_cost * res.added.size)
        self._last = StepRecord(section, queries, res.added, np.zeros(0, np.int64), res.removed, n_samples, ignored)
        return gain, cost

    def _done(self) -> bool:
        return bool(self._evo.done)

    def _length(self) -> int:
        return self.n_cycles

    def _frame(self) -> np.ndarray:
        return draw_frame(self.render_record())

    def render_record(self) -> RenderRecord:
        """The frozen record :func:`selfhelp_env.envs._render.draw_frame` draws (bars: the
        section's log-perplexity under the sampling set, 0 = lowest of the scenario, 0.5 = median)."""
        sec = self._last.section
        lp = self._evo.log_perplexity_to_sampling_set(sec) if sec.size else np.zeros(0)
        return RenderRecord.build(
            label=self._backend.label, cycle=self._evo.cycle, n_cycles=self.n_cycles,
            sampling_set_size=int(self._evo.sampling_set.size), budget=self.budget, section=sec,
            bar_values=np.clip((lp - self._red_lo) / (2.0 * self._red_scale), 0.0, 1.0), queries=self._last.queries,
            route_images=self._backend.route_images, initial=pr_curve(self._initial_metrics, tolerant=False),
            current=pr_curve(self._metrics, tolerant=False), metric_name=self.reward_name,
            metric=self._metric_value(self._metrics), bar_label="novelty",
        )

    # -- helpers for agents ----------------------------------------------------------------

    def action_masks(self) -> np.ndarray:
        """Flat boolean mask over every sub-action value (sb3-contrib ``MaskablePPO`` layout)."""
        n_real = int(self._cand.size)
        heads = (self._count_mask(self.max_queries, n_real) if self.action_mode == "counts"
                 else self._select_mask(self.n_candidates, n_real))
        return np.concatenate([heads, np.ones(self.max_samples + 1, dtype=bool)])

    def paper_action(self, k: int | None = None, n: int | None = None) -> np.ndarray:
        """The action of Algorithm 1's fixed policy: the ``k`` most novel, ``n`` samples each
        (default: the preset's k and n, clipped to this action space)."""
        k, n = self._paper_k_n(k, n)
        if self.action_mode == "counts":
            return np.array([min(k, self.max_queries), n], dtype=np.int64)
        return self._selection(self.n_candidates + 1, [(0, min(k, self.n_candidates))], [n])

    @property
    def evolution(self) -> SamplingSetEvolution:
        """The underlying Algorithm 1 object (read it; stepping it directly desynchronises the env)."""
        return self._evo

    @property
    def backend(self) -> EnvBackend:
        return self._backend

    # -- internals -------------------------------------------------------------------------

    def _metric_value(self, m: Any) -> float:
        return float(getattr(m, self.reward_name))

    def _section_now(self) -> np.ndarray:
        if self._evo.done or self._evo.cycle >= self._evo.n_sections:
            return np.zeros(0, dtype=np.int64)
        return self._evo.section_indices()

    def _refresh(self) -> None:
        if self._evo.done:
            self._cand = np.zeros(0, dtype=np.int64)
            self._cand_r = np.zeros(0)
            return
        self._cand, _ = self._evo.candidates(self.n_candidates)
        self._cand_r = self._evo.log_perplexity_to_sampling_set(self._cand)

    def _decode(self, action: Any) -> tuple[np.ndarray, int, int]:
        a = check_action(action, self.action_space, self.action_mode)
        if self.action_mode == "counts":
            queries, ignored = self._first(self._cand, int(a[0]))
        else:
            queries, ignored = self._selected(self._cand, a[:-1].astype(bool))
        return queries, int(a[-1]), ignored

    def _obs(self) -> dict[str, np.ndarray]:
        b = self._backend
        N = self.n_candidates
        red = np.zeros(N, dtype=np.float32)
        mask = np.zeros(N, dtype=np.float32)
        n = min(self._cand.size, N)
        if n:
            red[:n] = np.clip((self._red_mid - self._cand_r[:n]) / self._red_scale, -1.0, 1.0)
            mask[:n] = 1.0
        sec = self._section_now()
        sec_topics = b.route_theta[sec].mean(axis=0) if sec.size else np.zeros(b.n_topics)
        ss = self._evo.sampling_set
        ss_topics = b.repo_theta[ss].mean(axis=0)
        cap = self.budget if self.budget is not None else b.n_repository
        m = self._metrics
        metrics = np.array([getattr(m, k) for k in METRIC_NAMES], dtype=np.float64)
        return {
            "candidate_redundancy": red,
            "candidate_mask": mask,
            "section_topics": np.clip(sec_topics, 0.0, 1.0).astype(np.float32),
            "sampling_set_topics": np.clip(ss_topics, 0.0, 1.0).astype(np.float32),
            "sampling_set_size": np.array([min(1.0, ss.size / cap)], dtype=np.float32),
            "cycle": np.array([self._evo.cycle / self.n_cycles], dtype=np.float32),
            "metric": np.array([np.clip(self._metric_value(m), 0.0, 1.0)], dtype=np.float32),
            "metrics": np.clip(metrics, 0.0, 1.0).astype(np.float32),
        }

    def _info(self, gain: float, cost: float) -> dict[str, Any]:
        m = self._metrics
        info: dict[str, Any] = {
            "max_precision": float(m.max_precision),
            "average_precision": float(m.average_precision),
            "recall_at_100": float(m.recall_at_100),
            "sampling_set_size": int(self._evo.sampling_set.size),
            "cycle": int(self._evo.cycle),
        }
        info.update(self._step_info(self._last, gain, cost, dropped=False))
        return info
