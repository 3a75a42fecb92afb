"""FAB-MAP sampling-set evolution (the paper's Algorithm 1, Sec. V-C) as a reusable object.

The loop works on *plain arrays* (an :class:`EvolutionArrays` bundle), so it runs on any
repository and any observed route, synthetic or rendered. :class:`selfhelp_env.scenario.Scenario`
builds the bundle from the simulated worlds (``Scenario.evolution_arrays()``); tests and other
policies can build one directly.

The arrays (``N`` route images, ``D`` repository images):

========================== =========== ============================================================
field                      shape       meaning
========================== =========== ============================================================
route_repo_log_perplexity  (N, D)      ``-log P(d_q | d_j) / N_q`` (Eq. 6, 7 in log space): topic-model
                                       log-perplexity of route image q under repository image j
route_repo_loglik          (N, D)      FAB-MAP ``log p(Z_q | L_j)``: route image q against a location
                                       model made from repository image j (the per-sample terms of the
                                       sampled new-place term, Eq. 13)
route_loc_loglik           (N, N)      FAB-MAP ``log p(Z_i | L_j)`` of route image i against the location
                                       of route image j; only ``j < i - exclude_window`` is used
route_sections             (N,)        route section (0..S-1) of each route image: the improvement
                                       cycles observe them in order
gt_pairs                   (M, 2)      strict ground truth ``(i, j)``, ``i > j``: route images of the same place
exclude_window             int         FAB-MAP ignores the ``exclude_window`` images just before a query
repo_route_log_perplexity  (D, N) opt. ``-log P(d_j | d_q) / N_j``: repository image j under route image q
                                       (needed only by the ``"most_perplexing"`` removal rule)
route_lengths              (N,) opt.   words per route image ``N_q`` (needed only by ``length_scaled``)
tolerant_pairs             (M', 2) opt. tolerant ground truth (default: ``gt_pairs``)
========================== =========== ============================================================

Algorithm 1 (one cycle ``t``, :meth:`SamplingSetEvolution.step`):

1. *Operate*: observe route section ``t`` (``Obs[t]``).
2. *Introspect*: redundancy ``R(d_i | SS) = max_{j in SS} -Perplexity(d_i | d_j)`` (Eq. 8, 9) of
   every observed image; the ``k`` least redundant are the most novel (Eq. 10).
3. *Retrieve*: for each novel image q draw ``n`` samples from the multinomial over the whole
   repository ``p_j ∝ P(d_q | d_j)^(tau / N_q) = exp(-tau * log_perplexity[q, j])``
   (:func:`selfhelp_env.topics.novelty.draw_retrievals`; tau = ``temperature``, calibrated in
   ``scripts/calibrate_retrieval.py``; ``length_scaled`` multiplies tau by ``N_q``, the literal
   Eq. 6 at tau = 1).
4. *Improve*: ``SS <- SS ∪ unique(samples)`` (new images appended in order of first draw). Under a
   ``budget`` the rule ``removal`` ranks ``SS ∪ new`` and drops the first until ``|SS| <= budget``
   (the paper's future-work remark); the newly drawn ones can be dropped too.
5. *Evaluate*: FAB-MAP over the whole route with the new sampling set -> loop-closure metrics
   (:func:`selfhelp_env.fabmap.evaluate_loop_closures`, strict and tolerant ground truth).

Cost: the FAB-MAP map part (every route image against earlier route locations) does not depend on
the sampling set and is reduced once at construction (:func:`selfhelp_env.fabmap.reduce_map`). The
sampling set enters only through the new-place term ``log mean_{s in SS} p(Z_q | L_s)``, kept as a
running ``logsumexp`` over the selected columns of ``route_repo_loglik``; each hypothesis is ranked
by its log posterior odds (:func:`selfhelp_env.fabmap.best_log_odds`). A cycle is therefore a
handful of ``(N,)``/``(k, D)`` vector operations. The science lives in the stages (``topics/`` for
redundancy and retrieval, ``fabmap/`` for the posterior and the scoring); this module is only
Algorithm 1's bookkeeping.

Public API::

    EvolutionConfig.from_preset("small", budget=100)        # k_novel, n_samples, n_cycles, ...
    arrays = EvolutionArrays(route_repo_log_perplexity=..., route_repo_loglik=..., ...)
    evo = SamplingSetEvolution(arrays, config)
    evo.reset(rng)                      # SS = one random repository image; cycle = 0
    res = evo.step(rng=rng)             # one whole cycle with the paper's policy -> CycleResult
    res = evo.step(k=3, n=20, rng=rng, queries=None)   # other k, n or an explicit query choice
    evo.observe()                       # the next section's images and their R (Eq. 9)
    evo.candidates(k)                   # current section's k most novel images and their R
    evo.improve(queries, n_samples, rng)  # retrieve + augment (+ budget removal) only
    evo.improve(queries, n, rng, temperature=5.0, exclude=dropped)   # another tau; keep some out
    evo.advance()                       # one more section observed, the set unchanged (online runs)
    evo.clone()                         # a copy of the state sharing the arrays (lookahead)
    evo.evaluate()                      # LoopClosureMetrics of the current sampling set
    evo.evaluate_sampling_set(indices)  # LoopClosureMetrics of any sampling set (controls)
    evo.scores()                        # (best_match, log posterior odds) per route image
    evo.removal_order(), evo.need()     # the budget rule's drop order and each image's need
"""

from __future__ import annotations

import copy
import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any, ClassVar

import numpy as np

from selfhelp_env import _config
from selfhelp_env.fabmap.evaluate import LoopClosureMetrics, evaluate_loop_closures, has_true_match
from selfhelp_env.fabmap.posterior import MapReduction, best_log_odds, logsumexp_rows, reduce_map
from selfhelp_env.topics.novelty import (
    draw_retrievals,
    most_novel,
    redundancy_from_min_log_perplexity,
    retrieval_distribution,
)

log = logging.getLogger(__name__)

REMOVAL_RULES = ("least_needed", "most_perplexing", "oldest")

#: Largest accepted ``EvolutionConfig.temperature``: the topic stage's log perplexities are at most
#: -log(1e-300) ~ 691 per word (its probability floor), so tau * log perplexity stays below the
#: float64 maximum (1.8e308). A bundle whose products still overflow (tau * N_q with
#: ``length_scaled``, or other arrays) is refused by :class:`SamplingSetEvolution`, naming the field.
MAX_TEMPERATURE = 1e305

#: The presets' retrieval exponent tau (``EvolutionConfig.temperature``, ``length_scaled=False``),
#: from the precision-free calibration ``scripts/calibrate_retrieval.py`` (criterion in its
#: docstring; result in ``results/calibration/retrieval.json``).
RETRIEVAL_TEMPERATURE = 10.0

__all__ = [
    "REMOVAL_RULES",
    "MAX_TEMPERATURE",
    "RETRIEVAL_TEMPERATURE",
    "EvolutionConfig",
    "EvolutionArrays",
    "CycleResult",
    "SamplingSetEvolution",
]


# ----------------------------------------------------------------------------------------------
# configuration


@dataclass(frozen=True)
class EvolutionConfig:
    """Parameters of Algorithm 1. The defaults equal the ``small`` preset
    (``EvolutionConfig() == EvolutionConfig.from_preset("small")``).

    Attributes:
        k_novel: most novel images queried per cycle (paper: 25).
        n_samples: draws from the retrieval multinomial per novel image (paper: 50).
        n_cycles: improvement cycles = route sections observed in order (paper: 10).
        temperature: tau, the exponent of the length-normalised likelihood in the retrieval
            multinomial, ``p_j ∝ P(d_q|d_j)^(tau/N_q) = Perplexity(d_q|d_j)^-tau``; 1 gives
            ``1/perplexity`` weights. Presets: :data:`RETRIEVAL_TEMPERATURE` (calibrated without
            precision, see docs/EQUATIONS.md). Must be in (0, :data:`MAX_TEMPERATURE`].
        length_scaled: multiply the temperature by the query's length ``N_q`` (needs
            ``arrays.route_lengths``): with ``temperature=1`` this is the literal Eq. 6 product
            ``p_j ∝ P(d_q|d_j)``, a near-delta over the repository.
        budget: maximum sampling-set size, or ``None`` (unbounded, the paper's setting).
        removal: rule that drops images when the budget is exceeded: ``"least_needed"`` (the images
            that explain the fewest of the recent observations: soft responsibility of each SS image
            for each recent observation under the retrieval weights), ``"most_perplexing"`` (the
            paper's suggestion: SS images with the highest perplexity given the recent observations;
            needs ``repo_route_log_perplexity``), ``"oldest"`` (first in, first out).
        removal_memory: how many of the most recent sections count as "recent observations".
    """

    k_novel: int = 25
    n_samples: int = 50
    n_cycles: int = 10
    temperature: float = RETRIEVAL_TEMPERATURE
    length_scaled: bool = False
    budget: int | None = None
    removal: str = "least_needed"
    removal_memory: int = 1

    PRESETS: ClassVar[dict[str, dict[str, Any]]] = {
        # Retrieval exponent tau = RETRIEVAL_TEMPERATURE (length_scaled=False), chosen by
        # scripts/calibrate_retrieval.py before any precision was looked at: the tau of a log grid
        # 1..1000 that maximises the spread (IQR) over route images of the expected number of
        # distinct images among 50 draws (small, training seeds 0-4; results/calibration/retrieval.json).
        # The literal Eq. 6 (length_scaled=True, tau=1) gives ~1 distinct image per query and
        # 1/perplexity (tau=1) ~47 of 50 for every query; both stay reachable as overrides.
        "paper": {"k_novel": 25, "n_samples": 50, "n_cycles": 10, "temperature": RETRIEVAL_TEMPERATURE, "length_scaled": False},
        "small": {"k_novel": 25, "n_samples": 50, "n_cycles": 10, "temperature": RETRIEVAL_TEMPERATURE, "length_scaled": False},
        "tiny": {"k_novel": 5, "n_samples": 10, "n_cycles": 3, "temperature": RETRIEVAL_TEMPERATURE, "length_scaled": False},
        "city": {"k_novel": 25, "n_samples": 50, "n_cycles": 10, "temperature": RETRIEVAL_TEMPERATURE, "length_scaled": False},
    }

    def __post_init__(self) -> None:
        _config.set_checked(
            self,
            k_novel=_config.check_int("k_novel", self.k_novel, 0),
            n_samples=_config.check_int("n_samples", self.n_samples, 0),
            n_cycles=_config.check_int("n_cycles", self.n_cycles, 1),
            temperature=_config.check_float("temperature", self.temperature, 0.0, MAX_TEMPERATURE, lo_open=True),
            length_scaled=bool(_config.check_choice("length_scaled", self.length_scaled, (True, False))),
            budget=None if self.budget is None else _config.check_int("budget", self.budget, 1),
            removal=_config.check_choice("removal", self.removal, REMOVAL_RULES),
            removal_memory=_config.check_int("removal_memory", self.removal_memory, 1),
        )

    @classmethod
    def from_preset(cls, preset: str, **overrides: Any) -> EvolutionConfig:
        return _config.from_preset(cls, cls.PRESETS, preset, overrides)


# module-level table, as every stage has one
PRESETS = EvolutionConfig.PRESETS


# ----------------------------------------------------------------------------------------------
# the arrays bundle


def _as_pairs(name: str, pairs: Any, n: int) -> np.ndarray:
    gt = np.asarray(pairs)
    if gt.size == 0:
        gt = np.zeros((0, 2), dtype=np.int64)
    if gt.ndim != 2 or gt.shape[1] != 2 or not np.issubdtype(gt.dtype, np.integer):
        raise ValueError(f"{name} has shape {gt.shape} dtype {gt.dtype}; expected (M, 2) integers")
    gt = gt.astype(np.int64)
    if gt.size and (gt.min() < 0 or gt.max() >= n or np.any(gt[:, 0] <= gt[:, 1])):
        raise ValueError(f"{name} must hold route indices (i, j) with {n} > i > j >= 0")
    gt.setflags(write=False)
    return gt


def _as_float_matrix(name: str, a: Any, shape: tuple[int | None, int | None], allow_neg_inf: bool) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=np.float64)
    if a.ndim != 2 or any(s is not None and s != d for s, d in zip(shape, a.shape, strict=True)):
        want = " x ".join("?" if s is None else str(s) for s in shape)
        raise ValueError(f"{name} has shape {a.shape}; expected a 2-d array of shape {want}")
    bad = np.isnan(a) | (a == np.inf)
    if not allow_neg_inf:
        bad |= ~np.isfinite(a)
    if bad.any():
        raise ValueError(
            f"{name} has {int(bad.sum())} non-finite entries; allowed: finite values"
            + (" or -inf" if allow_neg_inf else "")
        )
    a.setflags(write=False)
    result: np.ndarray = a
    return result


@dataclass(frozen=True, eq=False)
class EvolutionArrays:
    """Everything Algorithm 1 needs, as plain arrays (see the module docstring for the table).

    Validated on construction (shapes, dtypes, finiteness); arrays are stored read-only.
    """

    route_repo_log_perplexity: np.ndarray
    route_repo_loglik: np.ndarray
    route_loc_loglik: np.ndarray
    route_sections: np.ndarray
    gt_pairs: np.ndarray
    exclude_window: int = 0
    repo_route_log_perplexity: np.ndarray | None = None
    route_lengths: np.ndarray | None = None
    tolerant_pairs: np.ndarray | None = None

    def __post_init__(self) -> None:
        lp = _as_float_matrix("route_repo_log_perplexity", self.route_repo_log_perplexity, (None, None), False)
        n, d = lp.shape
        if n < 1 or d < 1:
            raise ValueError(f"route_repo_log_perplexity has shape {lp.shape}; need at least one route and one repository image")
        object.__setattr__(self, "route_repo_log_perplexity", lp)
        object.__setattr__(
            self, "route_repo_loglik", _as_float_matrix("route_repo_loglik", self.route_repo_loglik, (n, d), True)
        )
        object.__setattr__(
            self, "route_loc_loglik", _as_float_matrix("route_loc_loglik", self.route_loc_loglik, (n, n), True)
        )
        sec = np.asarray(self.route_sections)
        if sec.shape != (n,) or not np.issubdtype(sec.dtype, np.integer):
            raise ValueError(f"route_sections has shape {sec.shape} dtype {sec.dtype}; expected ({n},) integers")
        sec = sec.astype(np.int64)
        if sec.min() < 0 or np.any(np.diff(sec) < 0):
            raise ValueError("route_sections must be non-negative and non-decreasing along the route")
        sec.setflags(write=False)
        object.__setattr__(self, "route_sections", sec)
        object.__setattr__(self, "gt_pairs", _as_pairs("gt_pairs", self.gt_pairs, n))
        object.__setattr__(self, "tolerant_pairs", self.gt_pairs if self.tolerant_pairs is None
                           else _as_pairs("tolerant_pairs", self.tolerant_pairs, n))
        object.__setattr__(self, "exclude_window", _config.check_int("exclude_window", self.exclude_window, 0))
        if self.repo_route_log_perplexity is not None:
            object.__setattr__(
                self,
                "repo_route_log_perplexity",
                _as_float_matrix("repo_route_log_perplexity", self.repo_route_log_perplexity, (d, n), False),
            )
        if self.route_lengths is not None:
            ln = np.asarray(self.route_lengths)
            if ln.shape != (n,) or not np.issubdtype(ln.dtype, np.integer) or (ln.size and ln.min() < 0):
                raise ValueError(f"route_lengths has shape {ln.shape} dtype {ln.dtype}; expected ({n},) non-negative integers")
            ln = ln.astype(np.int64)
            ln.setflags(write=False)
            object.__setattr__(self, "route_lengths", ln)

    @cached_property
    def _by_repository(self) -> tuple[np.ndarray, np.ndarray]:
        """C-contiguous (D, N) copies of ``route_repo_log_perplexity`` and ``route_repo_loglik``:
        the loop gathers whole repository images, which is a row gather here (much faster than
        a column gather on the (N, D) layout). Built once per bundle, on first use."""
        return (np.ascontiguousarray(self.route_repo_log_perplexity.T),
                np.ascontiguousarray(self.route_repo_loglik.T))

    @cached_property
    def _map_reduction(self) -> MapReduction:
        """:func:`selfhelp_env.fabmap.reduce_map` of ``route_loc_loglik`` (independent of the
        sampling set; computed once per bundle, shared by every evolution on it)."""
        return reduce_map(self.route_loc_loglik, self.exclude_window)

    @cached_property
    def _max_abs_log_perplexity(self) -> float:
        return float(np.abs(self.route_repo_log_perplexity).max())

    @property
    def n_route(self) -> int:
        return int(self.route_repo_log_perplexity.shape[0])

    @property
    def n_repository(self) -> int:
        return int(self.route_repo_log_perplexity.shape[1])

    @property
    def n_sections(self) -> int:
        return int(self.route_sections.max()) + 1

    def to_dict(self) -> dict[str, np.ndarray]:
        """Arrays for ``Cache.save`` (scalars as 0-d arrays; the optional matrix only if present)."""
        assert self.tolerant_pairs is not None  # __post_init__ defaults it to gt_pairs
        out: dict[str, np.ndarray] = {
            "route_repo_log_perplexity": self.route_repo_log_perplexity,
            "route_repo_loglik": self.route_repo_loglik,
            "route_loc_loglik": self.route_loc_loglik,
            "route_sections": self.route_sections,
            "gt_pairs": self.gt_pairs,
            "tolerant_pairs": self.tolerant_pairs,
            "exclude_window": np.asarray(self.exclude_window, dtype=np.int64),
        }
        if self.repo_route_log_perplexity is not None:
            out["repo_route_log_perplexity"] = self.repo_route_log_perplexity
        if self.route_lengths is not None:
            out["route_lengths"] = self.route_lengths
        return out

    @classmethod
    def from_dict(cls, d: dict[str, np.ndarray]) -> EvolutionArrays:
        """Inverse of :meth:`to_dict` (an old bundle's ``smoothing`` entry is ignored: scoring
        ranks by log posterior odds, which smoothing does not change)."""
        return cls(
            route_repo_log_perplexity=d["route_repo_log_perplexity"],
            route_repo_loglik=d["route_repo_loglik"],
            route_loc_loglik=d["route_loc_loglik"],
            route_sections=d["route_sections"],
            gt_pairs=d["gt_pairs"],
            exclude_window=int(d["exclude_window"]),
            repo_route_log_perplexity=d.get("repo_route_log_perplexity"),
            route_lengths=d.get("route_lengths"),
            tolerant_pairs=d.get("tolerant_pairs"),
        )

    @classmethod
    def synthetic(
        cls,
        n_route: int = 60,
        n_repository: int = 80,
        n_sections: int = 3,
        n_themes: int = 4,
        seed: int = 0,
    ) -> EvolutionArrays:
        """A small random but structured bundle for tests and examples (no rendering needed).

        Repository and route images get a theme; images of the same theme explain each other
        (low perplexity, high FAB-MAP likelihood); the route revisits its first half.
        """
        _config.check_int("n_route", n_route, 2)
        _config.check_int("n_repository", n_repository, 1)
        _config.check_int("n_sections", n_sections, 1, n_route)
        rng = np.random.default_rng(seed)
        rt = rng.integers(0, n_themes, n_route)
        dt = rng.integers(0, n_themes, n_repository)
        same = rt[:, None] == dt[None, :]
        lp = 5.0 + rng.normal(0, 0.3, (n_route, n_repository)) - 1.5 * same
        ll_repo = -200.0 + rng.normal(0, 5, (n_route, n_repository)) + 20.0 * same
        half = n_route // 2
        place = np.concatenate([np.arange(half), np.arange(n_route - half)])
        rt[half:] = rt[: n_route - half]
        ll_loc = -200.0 + rng.normal(0, 5, (n_route, n_route)) + 10.0 * (rt[:, None] == rt[None, :])
        ll_loc += 14.0 * (place[:, None] == place[None, :])
        i = np.arange(n_route)
        pairs = np.stack(np.nonzero((place[:, None] == place[None, :]) & (i[:, None] > i[None, :] + 1)), 1)
        # tolerant: the revisit also matches the neighbours of its place
        near = np.abs(place[:, None] - place[None, :]) <= 1
        tol = np.stack(np.nonzero(near & (i[:, None] >= half) & (i[None, :] < half)), 1)
        tol = np.unique(np.concatenate([pairs, tol]), axis=0)
        sections = (np.arange(n_route) * n_sections) // n_route
        lengths = rng.integers(50, 150, n_route)
        return cls(lp, ll_repo, ll_loc, sections, pairs.astype(np.int64), exclude_window=1,
                   route_lengths=lengths, tolerant_pairs=tol.astype(np.int64))


# ----------------------------------------------------------------------------------------------
# results


@dataclass(frozen=True, eq=False)
class CycleResult:
    """What one call of :meth:`SamplingSetEvolution.step` did.

    ``cycle`` is the index of the section observed in this step (0-based); ``queries`` the route
    images queried and ``query_redundancy`` their redundancy against the sampling set *before*
    the step; ``added``/``removed`` repository indices; ``metrics`` after the step.
    """

    cycle: int
    queries: np.ndarray
    query_redundancy: np.ndarray
    added: np.ndarray
    removed: np.ndarray
    sampling_set_size: int
    metrics: LoopClosureMetrics
    seconds: float


# ----------------------------------------------------------------------------------------------
# Algorithm 1


def _check_indices(name: str, idx: Any, kind: str, n: int) -> np.ndarray:
    """``idx`` as int64 indices into ``n`` items of ``kind`` (route or repository), or a clear error."""
    a = np.asarray(idx)
    if a.size == 0:
        return np.zeros(0, dtype=np.int64)
    if a.ndim != 1 or not np.issubdtype(a.dtype, np.integer):
        raise ValueError(f"{name} must be a 1-d array of integer {kind} indices, got shape {a.shape} dtype {a.dtype}")
    if a.min() < 0 or a.max() >= n:
        raise ValueError(f"{name} holds {a.min()}..{a.max()}; allowed: {kind} indices 0..{n - 1}")
    return a.astype(np.int64)


class SamplingSetEvolution:
    """Algorithm 1 over an :class:`EvolutionArrays` bundle (see the module docstring).

    Construct, then :meth:`reset` (also done by the constructor when ``rng`` is given). State: the
    sampling set (repository indices in the order they were added), the cycle counter (how many
    sections have been observed) and running reductions over the sampling set's columns.
    """

    def __init__(
        self,
        arrays: EvolutionArrays,
        config: EvolutionConfig | None = None,
        rng: np.random.Generator | int | None = None,
    ) -> None:
        if not isinstance(arrays, EvolutionArrays):
            raise ValueError(f"arrays={type(arrays).__name__} must be an EvolutionArrays bundle")
        self.arrays = arrays
        self.config = config if config is not None else EvolutionConfig()
        if not isinstance(self.config, EvolutionConfig):
            raise ValueError(f"config={self.config!r} must be an EvolutionConfig")
        if self.config.n_cycles > arrays.n_sections:
            raise ValueError(
                f"n_cycles={self.config.n_cycles} exceeds the route's {arrays.n_sections} sections; "
                f"allowed: 1..{arrays.n_sections}"
            )
        if self.config.length_scaled and arrays.route_lengths is None:
            raise ValueError("length_scaled=True needs arrays.route_lengths (words per route image)")
        if self.config.removal == "most_perplexing" and self.config.budget is not None and arrays.repo_route_log_perplexity is None:
            raise ValueError("removal='most_perplexing' needs arrays.repo_route_log_perplexity; use 'least_needed' or 'oldest'")
        n = arrays.n_route
        self._check_temperature()
        self._sections = [np.nonzero(arrays.route_sections == s)[0] for s in range(arrays.n_sections)]
        # the map part of FAB-MAP does not depend on the sampling set: reduce it once
        self._map = arrays._map_reduction
        self._has_true = has_true_match(n, arrays.gt_pairs, arrays.exclude_window)
        self._ss: list[int] = []
        self.last_removed = np.zeros(0, dtype=np.int64)  # removed by the last improve()
        self._in_ss = np.zeros(arrays.n_repository, dtype=bool)
        self._cycle = 0
        self._min_lp = np.full(n, np.inf)  # min over SS of log-perplexity (-> redundancy)
        self._np_lse = np.full(n, -np.inf)  # logsumexp over SS of route_repo_loglik
        if rng is not None:
            self.reset(rng)

    # -- state -----------------------------------------------------------------------------

    def reset(self, rng: np.random.Generator | int | None = None,
              initial: Sequence[int] | np.ndarray | None = None) -> np.ndarray:
        """Start over: SS = one random repository image (or ``initial``), cycle 0. Returns the SS."""
        rng = np.random.default_rng(rng)
        if initial is None:
            initial = [int(rng.integers(self.arrays.n_repository))]
        idx = self._check_repo_indices("initial", initial)
        if idx.size == 0:
            raise ValueError("initial must hold at least one repository index")
        self._ss = []
        self._in_ss[:] = False
        self._cycle = 0
        self._set_sampling_set(list(dict.fromkeys(idx.tolist())))
        return self.sampling_set

    def get_state(self) -> tuple[np.ndarray, int]:
        """``(sampling set, cycle)``: everything that changes during a run (for pickling/restoring)."""
        return self.sampling_set, self._cycle

    def set_state(self, sampling_set: Sequence[int] | np.ndarray, cycle: int) -> None:
        """Restore a state from :meth:`get_state` (sampling set in order added, cycles observed)."""
        idx = self._check_repo_indices("sampling_set", sampling_set)
        if idx.size == 0 or np.unique(idx).size != idx.size:
            raise ValueError("sampling_set must hold at least one repository index and no duplicates")
        if self.config.budget is not None and idx.size > self.config.budget:
            raise ValueError(f"sampling_set has {idx.size} images; the budget allows {self.config.budget}")
        self._cycle = _config.check_int("cycle", cycle, 0, self.config.n_cycles)
        self._set_sampling_set(idx.tolist())
        self.last_removed = np.zeros(0, dtype=np.int64)

    def advance(self) -> None:
        """Count one more observed section without changing the sampling set (an online run
        improves the set from the sections seen so far, then drives the next one)."""
        if self.done:
            raise ValueError(f"all {self.config.n_cycles} cycles are done; call reset() to start over")
        self._cycle += 1

    def clone(self) -> SamplingSetEvolution:
        """An independent copy of the state (sampling set, cycle, running reductions) that shares
        the read-only arrays: a lookahead plays on the copy."""
        new = copy.copy(self)
        new._ss = list(self._ss)
        new._in_ss = self._in_ss.copy()
        new._min_lp, new._np_lse = self._min_lp.copy(), self._np_lse.copy()
        return new

    @property
    def sampling_set(self) -> np.ndarray:
        """Repository indices of the sampling set, in the order they were added (int64 copy)."""
        return np.asarray(self._ss, dtype=np.int64)

    @property
    def cycle(self) -> int:
        """Number of sections observed so far (the index of the next section to observe)."""
        return self._cycle

    @property
    def done(self) -> bool:
        return self._cycle >= self.config.n_cycles

    @property
    def n_sections(self) -> int:
        return self.arrays.n_sections

    @property
    def has_true_match(self) -> np.ndarray:
        """(N,) bool: route images with a ground-truth earlier match outside the exclusion window
        (the recall denominator)."""
        return self._has_true.copy()

    def section_indices(self, cycle: int | None = None) -> np.ndarray:
        """Route indices of section ``cycle`` (default: the section the next step observes)."""
        c = self._cycle if cycle is None else _config.check_int("cycle", cycle, 0, self.n_sections - 1)
        if c >= self.n_sections:
            raise ValueError(f"cycle={c} is past the last section {self.n_sections - 1}")
        return self._sections[c].copy()

    # -- introspection ---------------------------------------------------------------------

    def redundancy(self, route_idx: Sequence[int] | np.ndarray | None = None) -> np.ndarray:
        """``R(d_q | SS) = max_{j in SS} -Perplexity(d_q | d_j)`` (Eq. 9) of route images (all if None)."""
        m = self._min_lp if route_idx is None else self._min_lp[self._check_route_indices("route_idx", route_idx)]
        return redundancy_from_min_log_perplexity(m)

    def log_perplexity_to_sampling_set(self, route_idx: Sequence[int] | np.ndarray | None = None) -> np.ndarray:
        """``min_{j in SS} log Perplexity(d_q | d_j)`` (a finite, log-scale form of -R)."""
        return self._min_lp.copy() if route_idx is None else self._min_lp[self._check_route_indices("route_idx", route_idx)]

    def observe(self, section: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """All images of ``section`` (default: the next one) and their redundancy against the
        current sampling set (Eq. 9), in route order (docs/INTERFACES.md's ``observe``). Does not
        advance the cycle; :meth:`step` does."""
        sec = self.section_indices(section)
        return sec, self.redundancy(sec)

    def candidates(self, k: int | None = None, cycle: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The ``k`` most novel images (Eq. 10) of section ``cycle`` (default: the next one).

        Returns ``(route indices, redundancies)``, most novel first (ties: route order).
        """
        k = self.config.k_novel if k is None else _config.check_int("k", k, 0)
        sec = self.section_indices(cycle)
        r = self.redundancy(sec)
        k = min(k, sec.size)
        order = most_novel(r, k) if k else np.zeros(0, dtype=np.int64)
        return sec[order], r[order]

    def new_place_loglik(self) -> np.ndarray:
        """``log mean_{s in SS} p(Z_q | L_s)`` for every route image (Eq. 13's sampled term)."""
        result: np.ndarray = self._np_lse - np.log(len(self._ss))
        return result

    # -- retrieval and augmentation --------------------------------------------------------

    def retrieval_distribution(self, query_route_idx: Sequence[int] | np.ndarray) -> np.ndarray:
        """``(len(queries), D)`` rows of the retrieval multinomial over the repository."""
        q = self._check_route_indices("query_route_idx", query_route_idx)
        return retrieval_distribution(self.arrays.route_repo_log_perplexity[q], self._temperature(q))

    def _temperature(self, q: np.ndarray, tau: float | None = None) -> float | np.ndarray:
        tau = self.config.temperature if tau is None else tau
        if not self.config.length_scaled:
            return tau
        lengths = self.arrays.route_lengths
        assert lengths is not None  # __init__ refuses length_scaled without route_lengths
        result: np.ndarray = tau * np.maximum(lengths[q], 1).astype(np.float64)
        return result

    def _check_temperature(self, tau: float | None = None) -> None:
        """Refuse a temperature (default: the config's) whose products overflow (tau * N_q,
        tau * log perplexity)."""
        tau = self.config.temperature if tau is None else tau
        given = tau
        big = float(np.finfo(np.float64).max)
        if self.config.length_scaled:
            assert self.arrays.route_lengths is not None  # __init__ refuses length_scaled without route_lengths
            n_max = float(max(1, int(self.arrays.route_lengths.max())))
            if tau > big / n_max:
                raise ValueError(f"temperature={tau!r} times the longest route image's N_q={int(n_max)} overflows "
                                 f"to inf (length_scaled=True); allowed: temperature <= {big / n_max:.3g}")
            tau = tau * n_max
        lp_max = self.arrays._max_abs_log_perplexity
        if lp_max > 0 and tau > big / lp_max:
            raise ValueError(f"temperature={given!r} times the log perplexities (up to {lp_max:.4g}) "
                             f"overflows to inf; allowed: temperature * |log perplexity| <= {big:.3g}")

    def draw(self, query_route_idx: Sequence[int] | np.ndarray, n_samples: int, rng: np.random.Generator | int | None,
             temperature: float | None = None) -> np.ndarray:
        """``(len(queries), n_samples)`` repository indices drawn from each query's multinomial
        (always valid indices, :func:`selfhelp_env.topics.novelty.draw_retrievals`). ``temperature``
        replaces the config's tau for this draw (``length_scaled`` still multiplies it by N_q)."""
        n_samples = _config.check_int("n_samples", n_samples, 0)
        q = self._check_route_indices("query_route_idx", query_route_idx)
        if temperature is not None:
            temperature = _config.check_float("temperature", temperature, 0.0, MAX_TEMPERATURE, lo_open=True)
            self._check_temperature(temperature)
        if q.size == 0 or n_samples == 0:
            return np.zeros((q.size, n_samples), dtype=np.int64)
        return draw_retrievals(self.arrays.route_repo_log_perplexity[q], self._temperature(q, temperature),
                               n_samples, rng)

    def improve(
        self,
        query_route_idx: Sequence[int] | np.ndarray,
        n_samples: int,
        rng: np.random.Generator | int | None,
        temperature: float | None = None,
        exclude: Sequence[int] | np.ndarray | None = None,
    ) -> np.ndarray:
        """Retrieve ``n_samples`` per query and add the unique draws not yet in the SS (nor in
        ``exclude``, repository indices that must not enter in this call).

        Under a budget, then remove images by the configured rule until ``|SS| <= budget``
        (``last_removed`` holds them). Returns the added repository indices in order of first draw
        (some may have been removed again under a tight budget). ``temperature``: as in :meth:`draw`.
        """
        draws = self.draw(query_route_idx, n_samples, rng, temperature).ravel()
        self.last_removed = np.zeros(0, dtype=np.int64)
        if draws.size == 0:
            return np.zeros(0, dtype=np.int64)
        uniq, first = np.unique(draws, return_index=True)
        new = uniq[np.argsort(first, kind="stable")]
        new = new[~self._in_ss[new]].astype(np.int64)
        if exclude is not None:
            new = new[~np.isin(new, self._check_repo_indices("exclude", exclude))]
        budget = self.config.budget
        if budget is not None and len(self._ss) + new.size > budget:
            # the rule ranks SS ∪ new; only the kept images are reduced (never the dropped ones)
            cand = np.concatenate([np.asarray(self._ss, dtype=np.int64), new])
            keep = np.ones(cand.size, dtype=bool)
            keep[self.removal_order(cand)[: cand.size - budget]] = False
            self._set_sampling_set(cand[keep].tolist())
            self.last_removed = cand[~keep]
        elif new.size:
            self._add(new)
        result: np.ndarray = new
        return result

    # -- evaluation ------------------------------------------------------------------------

    def evaluate(self) -> LoopClosureMetrics:
        """FAB-MAP loop-closure metrics over the whole route with the current sampling set."""
        return self._metrics(self.new_place_loglik(), len(self._ss))

    def evaluate_sampling_set(self, indices: Sequence[int] | np.ndarray) -> LoopClosureMetrics:
        """Metrics of an arbitrary sampling set (controls: random set, whole repository)."""
        idx = np.unique(self._check_repo_indices("indices", indices))
        if idx.size == 0:
            raise ValueError("indices must hold at least one repository index")
        lse = logsumexp_rows(self.arrays._by_repository[1][idx], axis=0)
        return self._metrics(lse - np.log(idx.size), int(idx.size))

    def scores(self, new_place_loglik: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``(best_match, log_odds)`` per route image: its most likely allowed earlier location
        (-1: none) and the log posterior odds of that location against every other hypothesis
        (:func:`selfhelp_env.fabmap.best_log_odds`) with the current (or the given) new-place term."""
        npl = self.new_place_loglik() if new_place_loglik is None else new_place_loglik
        return self._map.best_match.copy(), best_log_odds(self._map, npl)

    def _metrics(self, npl: np.ndarray, size: int) -> LoopClosureMetrics:
        a = self.arrays
        return evaluate_loop_closures(best_log_odds(self._map, npl), self._map.best_match, a.gt_pairs,
                                      a.tolerant_pairs, a.exclude_window, size)

    # -- one whole cycle -------------------------------------------------------------------

    def step(
        self,
        k: int | None = None,
        n: int | None = None,
        rng: np.random.Generator | int | None = None,
        queries: Sequence[int] | np.ndarray | None = None,
    ) -> CycleResult:
        """One cycle of Algorithm 1: observe the next section, choose the ``k`` most novel (or use
        ``queries``, route indices, typically from that section), retrieve ``n`` samples each,
        augment, evaluate. ``k``/``n`` default to the config. Raises when all cycles are done."""
        t0 = time.perf_counter()
        if self.done:
            raise ValueError(f"all {self.config.n_cycles} cycles are done; call reset() to start over")
        n = self.config.n_samples if n is None else _config.check_int("n", n, 0)
        if queries is None:
            q, r = self.candidates(k)
        else:
            q = self._check_route_indices("queries", queries)
            r = self.redundancy(q)
        added = self.improve(q, n, rng)
        removed = self.last_removed
        cycle = self._cycle
        self._cycle += 1
        m = self.evaluate()
        res = CycleResult(cycle, q, r, added, removed, len(self._ss), m, time.perf_counter() - t0)
        log.debug("cycle %d: %d queries, +%d -%d -> |SS|=%d, max precision %.3f",
                  cycle, q.size, added.size, removed.size, len(self._ss), m.max_precision)
        return res

    def run(self, rng: np.random.Generator | int | None = None) -> list[CycleResult]:
        """Run the remaining cycles with the paper's policy (config k, n)."""
        rng = np.random.default_rng(rng)
        out = []
        while not self.done:
            out.append(self.step(rng=rng))
        return out

    # -- internals -------------------------------------------------------------------------

    def _check_route_indices(self, name: str, idx: Any) -> np.ndarray:
        return _check_indices(name, idx, "route", self.arrays.n_route)

    def _check_repo_indices(self, name: str, idx: Any) -> np.ndarray:
        return _check_indices(name, idx, "repository", self.arrays.n_repository)

    def _add(self, new: np.ndarray) -> None:
        self._ss.extend(int(j) for j in new)
        self._in_ss[new] = True
        lp, ll = self.arrays._by_repository
        self._min_lp = np.minimum(self._min_lp, lp[new].min(axis=0))
        self._np_lse = np.logaddexp(self._np_lse, logsumexp_rows(ll[new], axis=0))

    def _set_sampling_set(self, ss: list[int]) -> None:
        self._ss = list(ss)
        self._in_ss[:] = False
        idx = np.asarray(self._ss, dtype=np.int64)
        self._in_ss[idx] = True
        lp, ll = self.arrays._by_repository
        self._min_lp = lp[idx].min(axis=0)
        self._np_lse = logsumexp_rows(ll[idx], axis=0)

    def recent_route(self) -> np.ndarray:
        """Route indices of the recent observations the removal rules look at: the last
        ``removal_memory`` sections up to the one the current step observes."""
        last = min(self._cycle, self.n_sections - 1)  # the section observed by the current step
        first = max(0, last - self.config.removal_memory + 1)
        return np.concatenate(self._sections[first : last + 1])

    def need(self, candidates: Sequence[int] | np.ndarray | None = None,
             route: Sequence[int] | np.ndarray | None = None) -> np.ndarray:
        """Each candidate's need (default candidates: the sampling set): its mean retrieval
        probability, over the recent observations (or the route images ``route``), within the
        candidates (the retrieval multinomial restricted to them; sums to 1). Low = least needed."""
        cand = self.sampling_set if candidates is None else self._check_repo_indices("candidates", candidates)
        recent = self.recent_route() if route is None else self._check_route_indices("route", route)
        # gather whole repository rows of the (D, N) copy, then the route columns: the same values
        # as route_repo_log_perplexity[np.ix_(recent, cand)], in C order, without a scattered gather
        lp = np.ascontiguousarray(self.arrays._by_repository[0][cand][:, recent].T)
        result: np.ndarray = retrieval_distribution(lp, self._temperature(recent)).mean(axis=0)
        return result

    def removal_order(self, candidates: Sequence[int] | np.ndarray | None = None,
                      need: np.ndarray | None = None) -> np.ndarray:
        """Positions into ``candidates`` (default: the sampling set, in the order added) in the
        order the configured removal rule drops them in this cycle (first dropped first).
        ``need``: the candidates' :meth:`need`, when the caller has it already (used by the
        ``"least_needed"`` rule instead of computing it again)."""
        cand = self.sampling_set if candidates is None else self._check_repo_indices("candidates", candidates)
        if need is not None and self.config.removal == "least_needed":
            if np.shape(need) != cand.shape:
                raise ValueError(f"need has shape {np.shape(need)}; expected {cand.shape} (one per candidate)")
            return _lowest_first(np.asarray(need)).astype(np.int64)
        return _REMOVAL[self.config.removal](self, cand).astype(np.int64)


# ----------------------------------------------------------------------------------------------
# removal rules under a budget: (evolution, candidates in the order added) -> drop order (positions)


def _lowest_first(score: np.ndarray) -> np.ndarray:
    """Positions by increasing score; ties: oldest (lowest position) first."""
    return np.lexsort((np.arange(score.size), score))


def _drop_oldest(evo: SamplingSetEvolution, cand: np.ndarray) -> np.ndarray:
    """First in, first out."""
    return np.arange(cand.size)


def _drop_least_needed(evo: SamplingSetEvolution, cand: np.ndarray) -> np.ndarray:
    """The images that explain the fewest recent observations (:meth:`SamplingSetEvolution.need`)."""
    return _lowest_first(evo.need(cand))


def _drop_most_perplexing(evo: SamplingSetEvolution, cand: np.ndarray) -> np.ndarray:
    """The paper's suggestion: the images most perplexing given their best recent observation."""
    lp = evo.arrays.repo_route_log_perplexity[np.ix_(cand, evo.recent_route())].min(axis=1)  # type: ignore[index]
    return _lowest_first(-lp)


_REMOVAL = {"least_needed": _drop_least_needed, "most_perplexing": _drop_most_perplexing, "oldest": _drop_oldest}
assert tuple(sorted(_REMOVAL)) == tuple(sorted(REMOVAL_RULES))
