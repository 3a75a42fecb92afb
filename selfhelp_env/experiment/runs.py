"""Running Algorithm 1 and its controls on one scenario's arrays.

Everything here works on an :class:`~selfhelp_env.evolution.EvolutionArrays` bundle (or a
:class:`~selfhelp_env.scenario.Scenario`, whose arrays are taken), so the same code serves the
simulated worlds and image folders:

- :func:`run_variant` runs one variant of Algorithm 1 over every cycle: ``query_rule="most_novel"``
  is the paper's policy (the ``k`` most novel images of each section), ``"random"`` the
  random-queries control (``k`` random images of the section: does introspection matter, or only
  retrieval?). Returns a typed :class:`VariantRun`.
- :func:`random_set_values` evaluates the random equal-size set control: uniformly random
  repository subsets of given sizes, one independent stream per repeat.
- :func:`whole_repository` evaluates every repository image as the sampling set.
- :func:`oracle_values` evaluates the oracle-set control: sets drawn from the repository images
  of the route's own district kinds (:func:`oracle_pool`).
- :func:`variant_arrays` recomputes the retrieval log-perplexity for other Wei & Croft ``lam`` /
  ``mu`` (the scenario's topic model, repository topic proportions and counts).

Metrics are the keys of :meth:`LoopClosureMetrics.summary` listed in :data:`CLAIM_METRICS` (the
headline, ``HEADLINE_METRIC``, first), plus ``route_log_perplexity``: the mean over route images of
the minimum over the sampling set of ``log Perplexity(d_q | d_j)`` (lower = the set explains the
route better; the quantity introspection targets; descriptive only).
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from selfhelp_env import _config
from selfhelp_env.evolution import EvolutionArrays, EvolutionConfig, SamplingSetEvolution
from selfhelp_env.fabmap.evaluate import HEADLINE_METRIC
from selfhelp_env.topics import RetrievalModel

log = logging.getLogger(__name__)

QUERY_RULES = ("most_novel", "random")

#: the metrics every claim is tested on, headline first (keys of ``LoopClosureMetrics.summary()``)
CLAIM_METRICS: tuple[str, ...] = tuple(dict.fromkeys((
    HEADLINE_METRIC,
    "tolerant_max_precision", "tolerant_average_precision", "tolerant_recall_at_100", "tolerant_recall_at_99",
    "max_precision", "average_precision", "recall_at_100", "recall_at_99",
)))
#: descriptive extra metric (not a claim): how well the sampling set explains the route
ROUTE_FIT = "route_log_perplexity"


def as_arrays(source: Any) -> EvolutionArrays:
    """The arrays of a scenario (anything with ``evolution_arrays()``) or the bundle itself."""
    if isinstance(source, EvolutionArrays):
        return source
    if hasattr(source, "evolution_arrays"):
        return source.evolution_arrays()
    raise ValueError(f"source={type(source).__name__} must be an EvolutionArrays bundle or a Scenario")


def metric_keys(summary: Mapping[str, float]) -> tuple[str, ...]:
    """The claim metrics this scoring provides (in :data:`CLAIM_METRICS` order) plus the route fit."""
    return tuple(k for k in CLAIM_METRICS if k in summary) + (ROUTE_FIT,)


def route_fit(arrays: EvolutionArrays, sampling_set: np.ndarray) -> float:
    """Mean over route images of min over the sampling set of the retrieval log-perplexity."""
    return float(arrays.route_repo_log_perplexity[:, np.asarray(sampling_set)].min(axis=1).mean())


def _curve(m) -> tuple[np.ndarray, np.ndarray]:
    """(recall, precision) of the headline ground truth (tolerant when the scoring has it)."""
    c = m.tolerant if HEADLINE_METRIC.startswith("tolerant_") and hasattr(m, "tolerant") else m
    return np.asarray(c.recall, dtype=float), np.asarray(c.precision, dtype=float)


def _record(arrays: EvolutionArrays, m, ss: np.ndarray) -> dict[str, float]:
    return {**{k: float(v) for k, v in m.summary().items()}, ROUTE_FIT: route_fit(arrays, ss)}


@dataclass(frozen=True, eq=False)
class VariantRun:
    """One run of Algorithm 1 over all cycles (cycle 0 = the initial sampling set).

    ``metrics[c]`` is the metric dict after cycle ``c`` (``summary()`` keys plus ``route_log_perplexity``);
    ``sampling_sets[c]`` the set after cycle ``c``; ``queries[c - 1]`` the route images queried in
    cycle ``c``; ``curves[c]`` the headline PR curve ``(recall, precision)`` (only when asked for)."""

    query_rule: str
    config: EvolutionConfig
    metrics: tuple[dict[str, float], ...]
    sampling_sets: tuple[np.ndarray, ...]
    queries: tuple[np.ndarray, ...]
    step_seconds: tuple[float, ...]
    curves: tuple[tuple[np.ndarray, np.ndarray], ...] = ()

    @property
    def sizes(self) -> np.ndarray:
        return np.array([s.size for s in self.sampling_sets], dtype=np.int64)

    def series(self, key: str) -> np.ndarray:
        """``key`` after each cycle, ``(n_cycles + 1,)``."""
        return np.array([m[key] for m in self.metrics], dtype=float)

    def final(self, key: str) -> float:
        return float(self.metrics[-1][key])

    def vector(self, keys: Sequence[str], cycle: int = -1) -> np.ndarray:
        return np.array([self.metrics[cycle][k] for k in keys], dtype=float)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able values (no PR curves)."""
        return {"query_rule": self.query_rule, "config": dataclasses.asdict(self.config),
                "metrics": [dict(m) for m in self.metrics], "sizes": self.sizes.tolist(),
                "sampling_set": self.sampling_sets[-1].tolist(), "queries": [q.tolist() for q in self.queries],
                "step_seconds": list(self.step_seconds)}


def run_variant(
    source: Any,
    config: EvolutionConfig,
    query_rule: str = "most_novel",
    rng: np.random.Generator | int | Sequence[int] | None = None,
    initial: Sequence[int] | np.ndarray | None = None,
    curves: bool = False,
) -> VariantRun:
    """Algorithm 1 over every cycle of ``config`` with the queries chosen by ``query_rule``.

    ``initial`` is the starting sampling set (default: one repository image drawn from ``rng``);
    the controls of one seed share it. ``rng`` drives the query choice (``"random"``) and the
    retrieval draws."""
    arrays = as_arrays(source)
    _config.check_choice("query_rule", query_rule, QUERY_RULES)
    rng = np.random.default_rng(rng)
    evo = SamplingSetEvolution(arrays, config)
    evo.reset(rng, initial=initial)
    m = evo.evaluate()
    mets, sets, qs, secs = [_record(arrays, m, evo.sampling_set)], [evo.sampling_set], [], []
    crv = [_curve(m)] if curves else []
    while not evo.done:
        q = None
        if query_rule == "random":
            sec = evo.section_indices()
            q = rng.choice(sec, size=min(config.k_novel, sec.size), replace=False)
        r = evo.step(rng=rng, queries=q)
        ss = evo.sampling_set
        mets.append(_record(arrays, r.metrics, ss))
        sets.append(ss)
        qs.append(np.asarray(r.queries, dtype=np.int64))
        secs.append(float(r.seconds))
        if curves:
            crv.append(_curve(r.metrics))
    return VariantRun(query_rule, config, tuple(mets), tuple(sets), tuple(qs), tuple(secs), tuple(crv))


def evaluator(source: Any) -> SamplingSetEvolution:
    """A :class:`SamplingSetEvolution` used only to evaluate given sampling sets (controls)."""
    arrays = as_arrays(source)
    return SamplingSetEvolution(arrays, EvolutionConfig(n_cycles=1))


def random_set_values(
    ev: SamplingSetEvolution,
    sizes: Sequence[int] | np.ndarray,
    keys: Sequence[str],
    seed: int,
    repeats: Sequence[int],
    stream: int = 2,
) -> np.ndarray:
    """The random equal-size set control: ``(len(repeats), len(sizes), len(keys))`` metrics of
    uniformly random repository subsets. Repeat ``r`` draws its sets of every size from its own
    stream ``default_rng([seed, stream, r])``, so adding repeats later never changes earlier ones."""
    arrays = ev.arrays
    D = arrays.n_repository
    out = np.empty((len(repeats), len(sizes), len(keys)), dtype=float)
    for i, r in enumerate(repeats):
        g = np.random.default_rng([int(seed), int(stream), int(r)])
        for j, size in enumerate(sizes):
            idx = g.choice(D, size=int(size), replace=False)
            rec = _record(arrays, ev.evaluate_sampling_set(idx), idx)
            out[i, j] = [rec[k] for k in keys]
    return out


def random_query_values(
    source: Any,
    config: EvolutionConfig,
    keys: Sequence[str],
    seed: int,
    repeats: Sequence[int],
    initial: Sequence[int] | np.ndarray,
    stream: int = 3,
) -> np.ndarray:
    """The random-queries control: ``(len(repeats), n_cycles + 1, len(keys))``, repeat ``r`` a whole
    :func:`run_variant` with ``query_rule="random"`` on stream ``default_rng([seed, stream, r])``."""
    arrays = as_arrays(source)
    out = np.empty((len(repeats), config.n_cycles + 1, len(keys)), dtype=float)
    for i, r in enumerate(repeats):  # one run at a time: memory is the output array
        run = run_variant(arrays, config, "random", np.random.default_rng([int(seed), int(stream), int(r)]), initial)
        out[i] = [run.vector(keys, c) for c in range(len(run.metrics))]
    return out


def oracle_pool(scn: Any) -> np.ndarray:
    """Repository images of the route's own district kinds (ascending; empty when the scenario has
    no kinds in common, e.g. image folders)."""
    route = getattr(scn, "route", None)
    repo = getattr(scn, "repository", None)
    if route is None or repo is None:
        return np.zeros(0, np.int64)
    return np.flatnonzero(np.isin(np.asarray(repo.kinds).astype(str), np.asarray(route.kinds).astype(str))).astype(np.int64)


def oracle_values(ev: SamplingSetEvolution, pool: np.ndarray, size: int, keys: Sequence[str], seed: int,
                  repeats: Sequence[int], stream: int = 6) -> np.ndarray | None:
    """The oracle-set control: ``(len(repeats), len(keys))`` metrics of ``size`` images drawn from
    ``pool`` (repeat ``r`` from ``default_rng([seed, stream, r])``; the whole pool, once, when it
    holds at most ``size`` images); ``None`` for an empty pool."""
    if pool.size == 0:
        return None
    k = int(min(size, pool.size))
    reps = repeats if k < pool.size else range(1)
    out = np.empty((len(reps), len(keys)), dtype=float)
    for i, r in enumerate(reps):
        idx = np.sort(np.random.default_rng([int(seed), int(stream), int(r)]).choice(pool, size=k, replace=False))
        rec = _record(ev.arrays, ev.evaluate_sampling_set(idx), idx)
        out[i] = [rec[key] for key in keys]
    return out


def whole_repository(ev: SamplingSetEvolution):
    """Metrics (``LoopClosureMetrics``) with every repository image in the sampling set."""
    return ev.evaluate_sampling_set(np.arange(ev.arrays.n_repository))


def variant_arrays(scenario: Any, arrays: EvolutionArrays, lam: float | None = None, mu: float | None = None) -> EvolutionArrays:
    """``arrays`` with the route x repository retrieval log-perplexity recomputed for other Wei &
    Croft ``lam``/``mu`` (defaults: the scenario's), from the scenario's topic model, repository
    topic proportions and counts (the one retrieval implementation, ``topics.RetrievalModel``)."""
    tc = scenario.config.topics
    lam = tc.lam if lam is None else lam
    mu = tc.mu if mu is None else mu
    if lam == tc.lam and mu == tc.mu:
        return arrays
    model = RetrievalModel(scenario.lda.topic_word_, scenario.repo_theta, scenario.repo_bags.counts, lam=lam, mu=mu)
    return dataclasses.replace(arrays, route_repo_log_perplexity=model.log_perplexity(scenario.route_bags.counts))
