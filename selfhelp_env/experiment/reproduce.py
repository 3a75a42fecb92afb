"""The whole experiment: build each seed's scenario, run Algorithm 1 and its controls, add random
repeats until the Monte Carlo error is small enough, summarise, draw, and write the files.

Two versions of Algorithm 1 run on every seed: as published (no budget) and, unless
``budget=None``, under the on-board budget ``B`` (SamplingSet-v2's budget of the preset by default,
``BUDGETS``; the removal rule is the evolution config's). Each is compared with a random set of its
final size, with random queries, with the whole repository and with an *oracle* set of its final
size (repository images of the route's own district kinds; all of them when there are fewer; no
oracle claims when the repository has no image of the route's kinds, e.g. image folders).

Randomness: everything of seed ``s`` flows from ``numpy.random.default_rng([s, stream, ...])``:
stream 0 the initial sampling set (shared by Algorithm 1 and its controls, so they are paired),
1 Algorithm 1's retrieval draws, 2 the random equal-size sets of the claims (one sub-stream per
repeat), 3 the random-queries runs (one per repeat), 5 the per-cycle random sets of the tables, 6
the oracle sets; under the budget: 7 Algorithm 1's draws, 8 its random sets, 9 its random queries,
10 its oracle sets; 11 its per-cycle random sets (the per-cycle figure, ``figdata.cycle_bands``).
"""

from __future__ import annotations

import dataclasses
import json
import logging
import os
import platform
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from selfhelp_env import _config
from selfhelp_env._io import write_bytes_atomic, write_json_atomic, write_text_atomic
from selfhelp_env._progress import progress_bar
from selfhelp_env._workers import peak_rss_mb
from selfhelp_env.cache import Cache, as_cache
from selfhelp_env.envs.journey_env import BUDGETS as JOURNEY_BUDGETS
from selfhelp_env.evolution import EvolutionArrays, EvolutionConfig, SamplingSetEvolution
from selfhelp_env.experiment import analysis, runs, size_sweep
from selfhelp_env.experiment.figdata import make_figures
from selfhelp_env.experiment.report import render_report
from selfhelp_env.scenario import FOLDER_OVERRIDES, Scenario, ScenarioConfig, resolve_seeds
from selfhelp_env.world import load_collections

log = logging.getLogger(__name__)

#: default and cap of the random repeats per seed (random sets and random-query runs)
RANDOM_REPEATS = 20
MAX_RANDOM_REPEATS = 640
#: random repeats of each secondary variant's equal-size control (fixed, not adaptive)
SECONDARY_REPEATS = 10
#: the retrieval exponent sweep: multiples of the preset's tau, plus the two literal readings
TAU_FACTORS = (0.25, 0.5, 1.0, 2.0, 4.0)
#: Wei & Croft's mixing weight (0 = pure topic model) and Dirichlet mass (their paper: 1000)
LAM_GRID = (0.0, 0.3, 0.5, 0.7, 0.9, 1.0)
MU_GRID = (10.0, 100.0, 400.0, 1000.0, 3000.0)
#: free space the output folder's file system must have before a run starts (results.json, the
#: report and the figures take a few MiB at most)
MIN_FREE_BYTES = 16 * 2**20
#: at most this many spawned processes build a shared repository that is not cached yet (each
#: takes about 1.3 GB on ``small``; the contents do not depend on the count)
MAX_REPOSITORY_WORKERS = 2
#: bytes held per repeat, seed and metric (final values; per-cycle values of random queries)
_BYTES_PER_VALUE = 8


@dataclass(frozen=True)
class Variant:
    """A secondary variant of Algorithm 1: EvolutionConfig overrides and/or other ``lam``/``mu``."""

    group: str
    label: str
    evolution: Mapping[str, Any] = field(default_factory=dict)
    lam: float | None = None
    mu: float | None = None


def secondary_variants(evolution: EvolutionConfig, topics: Any) -> list[Variant]:
    """The tau, lam and mu sweeps around the scenario's settings (secondary results)."""
    tau = evolution.temperature
    per = " x N_q" if evolution.length_scaled else ""
    out = [Variant("temperature", f"tau = {f * tau:g}{per}" + (" (preset)" if f == 1 else ""),
                   {"temperature": f * tau, "length_scaled": evolution.length_scaled}) for f in TAU_FACTORS]
    if evolution.length_scaled or tau != 1.0:
        out.append(Variant("temperature", "tau = 1 per word (1/perplexity)", {"temperature": 1.0, "length_scaled": False}))
    if not (evolution.length_scaled and tau == 1.0):
        out.append(Variant("temperature", "literal Eq. 6 (tau = N_q)", {"temperature": 1.0, "length_scaled": True}))
    out += [Variant("lam", f"lam = {v:g}" + (" (preset)" if v == topics.lam else ""), lam=v) for v in LAM_GRID]
    out += [Variant("mu", f"mu = {v:g}" + (" (preset)" if v == topics.mu else "")
                    + (" (Wei & Croft)" if v == 1000 else ""), mu=v) for v in MU_GRID]
    return out


def repository_workers() -> int:
    """The processes that build a shared repository not yet in the cache: one per CPU this process
    may use, at most :data:`MAX_REPOSITORY_WORKERS`."""
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return max(1, min(MAX_REPOSITORY_WORKERS, cpus))


def estimate_memory(n_seeds: int, max_repeats: int, n_cycles: int, n_metrics: int = len(runs.CLAIM_METRICS) + 1) -> int:
    """Bytes the repeat values take at the cap (random sets: final values; random queries: every cycle)."""
    return int(n_seeds * max_repeats * (n_cycles + 2) * n_metrics * _BYTES_PER_VALUE)


def available_memory() -> int:
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return 1 << 34


def check_repeats(random_repeats: Any, max_random_repeats: Any, n_seeds: int, n_cycles: int,
                  names: tuple[str, str] = ("random_repeats", "max_random_repeats")) -> tuple[int, int]:
    """Validate the repeat counts, refusing what cannot fit in memory (one-line ValueError naming
    ``names``, e.g. the CLI flags)."""
    a, b = names
    r = _config.check_int(a, random_repeats, 2)
    cap = _config.check_int(b, max_random_repeats, 2)
    if r > cap:
        raise ValueError(f"{a}={r} exceeds {b}={cap}; allowed: {a} <= {b}")
    need, have = estimate_memory(n_seeds, cap, n_cycles), available_memory()
    if need > have // 2:
        raise ValueError(f"{b}={cap} needs about {need / 2**30:.1f} GiB for {n_seeds} seeds; "
                         f"allowed: at most half the available memory ({have / 2**30:.1f} GiB)")
    return r, cap


# ----------------------------------------------------------------------------------------------
# one seed


@dataclass(eq=False)
class BudgetedRun:
    """Algorithm 1 under the on-board budget on one seed, with its controls (as in :class:`SeedRun`)."""

    budget: int
    evolved: runs.VariantRun
    random_set: np.ndarray       # (R, K)
    random_queries: np.ndarray   # (R, C, K)
    oracle_set: np.ndarray | None


@dataclass(eq=False)
class SeedRun:
    """Everything measured on one scenario seed (typed; ``keys`` index the last axis)."""

    seed: int
    keys: tuple[str, ...]
    arrays: EvolutionArrays
    ev: SamplingSetEvolution
    initial: np.ndarray
    evolved: runs.VariantRun
    random_set: np.ndarray          # (R, K) random sets of the final evolved size
    random_set_cycles: np.ndarray   # (R0, C, K) random sets of each cycle's size (tables)
    random_queries: np.ndarray      # (R, C, K)
    whole: dict[str, float]
    whole_curve: tuple[np.ndarray, np.ndarray]
    secondary: list[dict[str, Any]]
    info: dict[str, Any]
    seconds: float = 0.0
    oracle_pool: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))  # repository images of the route's kinds
    oracle_set: np.ndarray | None = None      # (R, K) oracle sets of the final evolved size
    budgeted: BudgetedRun | None = None       # Algorithm 1 under the budget and its controls

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able values: the run's info, Algorithm 1's run, the controls' final values."""
        out = {**self.info, "keys": list(self.keys), "evolved": self.evolved.to_dict(),
               "random_set": self.random_set.tolist(), "random_queries_final": self.random_queries[:, -1].tolist(),
               "whole_repository": dict(self.whole), "seconds": self.seconds}
        if self.oracle_set is not None:
            out["oracle_set"] = self.oracle_set.tolist()
        if self.budgeted is not None:
            b = self.budgeted
            out["budgeted"] = {"budget": b.budget, "evolved": b.evolved.to_dict(), "random_set": b.random_set.tolist(),
                               "random_queries_final": b.random_queries[:, -1].tolist(),
                               "oracle_set": None if b.oracle_set is None else b.oracle_set.tolist()}
        return out


def run_seed(scn: Any, seed: int, random_repeats: int, variants: Sequence[Variant] = (), progress: bool = False,
             budget: int | None = None) -> SeedRun:
    """Algorithm 1 (as published and, with ``budget``, under it), its controls and the secondary
    variants on one scenario."""
    t0 = time.perf_counter()
    cfg = scn.config.evolution
    arrays = runs.as_arrays(scn)
    ev = runs.evaluator(arrays)
    initial = np.random.default_rng([seed, 0]).integers(arrays.n_repository, size=1)
    evolved = runs.run_variant(arrays, cfg, "most_novel", np.random.default_rng([seed, 1]), initial, curves=True)
    keys = runs.metric_keys(evolved.metrics[0])
    reps = range(random_repeats)
    rs = runs.random_set_values(ev, [evolved.sizes[-1]], keys, seed, reps, stream=2)[:, 0, :]
    rs_cycles = runs.random_set_values(ev, evolved.sizes, keys, seed, reps, stream=5)
    rq = runs.random_query_values(arrays, cfg, keys, seed, reps, initial, stream=3)
    whole_m = runs.whole_repository(ev)
    whole = {**{k: float(v) for k, v in whole_m.summary().items()},
             runs.ROUTE_FIT: runs.route_fit(arrays, np.arange(arrays.n_repository))}
    pool = runs.oracle_pool(scn)
    oracle = runs.oracle_values(ev, pool, int(evolved.sizes[-1]), keys, seed, reps, stream=6)
    budgeted = None
    if budget is not None:
        bcfg = dataclasses.replace(cfg, budget=int(budget))
        brun = runs.run_variant(arrays, bcfg, "most_novel", np.random.default_rng([seed, 7]), initial)
        budgeted = BudgetedRun(
            int(budget), brun,
            runs.random_set_values(ev, [brun.sizes[-1]], keys, seed, reps, stream=8)[:, 0, :],
            runs.random_query_values(arrays, bcfg, keys, seed, reps, initial, stream=9),
            runs.oracle_values(ev, pool, int(brun.sizes[-1]), keys, seed, reps, stream=10))
    secondary = []
    for v in progress_bar(variants, progress, desc=f"seed {seed}: secondary", unit="variant", leave=False):
        arr = runs.variant_arrays(scn, arrays, v.lam, v.mu)
        vcfg = dataclasses.replace(cfg, **v.evolution)
        run = evolved if (arr is arrays and vcfg == cfg) else runs.run_variant(
            arr, vcfg, "most_novel", np.random.default_rng([seed, 1]), initial)
        vev = ev if arr is arrays else runs.evaluator(arr)
        vrs = runs.random_set_values(vev, [run.sizes[-1]], keys, seed, range(SECONDARY_REPEATS), stream=2)[:, 0, :]
        secondary.append({"final": run.vector(keys), "cycle1": run.vector(keys, 1), "sizes": run.sizes,
                          "headline": run.series(keys[0]), "random_set": vrs})
    tolerant = getattr(arrays, "tolerant_pairs", None)
    info = {
        "seed": int(seed),
        "n_repository": int(arrays.n_repository),
        "n_route": int(arrays.n_route),
        "n_gt_pairs": int(np.asarray(arrays.gt_pairs).shape[0]),
        "n_tolerant_pairs": int(np.asarray(arrays.gt_pairs if tolerant is None else tolerant).shape[0]),
        "n_queries_with_true_match": int(np.asarray(ev.has_true_match).sum()),
        "initial": initial.tolist(),
        "sizes": evolved.sizes.tolist(),
        "headline_per_cycle": evolved.series(keys[0]).tolist(),
        "final_sampling_set": evolved.sampling_sets[-1].tolist(),
        "queries": [q.tolist() for q in evolved.queries],
        "step_seconds_median": float(np.median(evolved.step_seconds)) if evolved.step_seconds else 0.0,
        "oracle_pool": int(pool.size),
        "route_kinds": sorted(set(np.asarray(getattr(getattr(scn, "route", None), "kinds", [])).astype(str).tolist())),
    }
    if budgeted is not None:
        info.update(budget=budgeted.budget, budgeted_sizes=budgeted.evolved.sizes.tolist(),
                    budgeted_headline_per_cycle=budgeted.evolved.series(keys[0]).tolist())
    return SeedRun(seed, keys, arrays, ev, initial, evolved, rs, rs_cycles, rq, whole, runs._curve(whole_m), secondary,
                   info, time.perf_counter() - t0, pool, oracle, budgeted)


# ----------------------------------------------------------------------------------------------
# across seeds


def _final(seed_runs: Sequence[SeedRun], k: int) -> np.ndarray:
    return np.array([s.evolved.vector(s.keys)[k] for s in seed_runs])


def _version_claims(out: dict, prefix: str, keys: Sequence[str], runs_: Sequence[runs.VariantRun],
                    random_set: Sequence[np.ndarray], random_queries: Sequence[np.ndarray],
                    whole: Sequence[dict[str, float]], oracle: Sequence[np.ndarray | None]) -> None:
    for k, key in enumerate(keys):
        if key == runs.ROUTE_FIT:
            continue
        ev = np.array([r.vector(keys)[k] for r in runs_])
        c1 = np.array([r.vector(keys, 1)[k] for r in runs_])
        out[f"{prefix}rise"][key] = analysis.claim(ev, c1)
        rs = [r[:, k] for r in random_set]
        out[f"{prefix}random_set"][key] = analysis.claim(ev, [r.mean() for r in rs], rs)
        rq = [r[:, -1, k] for r in random_queries]
        out[f"{prefix}random_queries"][key] = analysis.claim(ev, [r.mean() for r in rq], rq)
        out[f"{prefix}whole_repository"][key] = analysis.claim(ev, [w[key] for w in whole])
        if all(o is not None for o in oracle):
            os_ = [o[:, k] for o in oracle if o is not None]
            out[f"{prefix}oracle_set"][key] = analysis.claim(ev, [o.mean() for o in os_], os_)


def controls(seed_runs: Sequence[SeedRun]) -> dict[str, dict[str, dict[str, Any]]]:
    """``{claim: {metric: claim dict}}`` (see :mod:`.analysis`) over the seeds: the claims of
    Algorithm 1 as published, and (``budget_<claim>``) under the budget when every seed ran it.
    A claim without data (no oracle pool) is absent."""
    keys = seed_runs[0].keys
    names = list(analysis.CLAIMS) + (list(analysis.BUDGET_CLAIMS) if all(s.budgeted for s in seed_runs) else [])
    out: dict[str, dict[str, dict[str, Any]]] = {c: {} for c in names}
    whole = [s.whole for s in seed_runs]
    _version_claims(out, "", keys, [s.evolved for s in seed_runs], [s.random_set for s in seed_runs],
                    [s.random_queries for s in seed_runs], whole, [s.oracle_set for s in seed_runs])
    if all(s.budgeted for s in seed_runs):
        b = [s.budgeted for s in seed_runs if s.budgeted is not None]
        _version_claims(out, "budget_", keys, [x.evolved for x in b], [x.random_set for x in b],
                        [x.random_queries for x in b], whole, [x.oracle_set for x in b])
    return {c: v for c, v in out.items() if v}


def _more(s: SeedRun, name: str, add: range) -> None:
    """Append the repeats ``add`` of random control ``name`` to seed run ``s``."""
    b = s.budgeted
    if name == "random_set":
        s.random_set = np.concatenate([s.random_set, runs.random_set_values(
            s.ev, [s.evolved.sizes[-1]], s.keys, s.seed, add, stream=2)[:, 0, :]])
    elif name == "random_queries":
        s.random_queries = np.concatenate([s.random_queries, runs.random_query_values(
            s.arrays, s.evolved.config, s.keys, s.seed, add, s.initial, stream=3)])
    elif name == "oracle_set":
        s.oracle_set = np.concatenate([s.oracle_set, runs.oracle_values(
            s.ev, s.oracle_pool, int(s.evolved.sizes[-1]), s.keys, s.seed, add, stream=6)])
    elif name == "budget_random_set":
        assert b is not None  # budget_ controls exist when the seed ran under the budget
        b.random_set = np.concatenate([b.random_set, runs.random_set_values(
            s.ev, [b.evolved.sizes[-1]], s.keys, s.seed, add, stream=8)[:, 0, :]])
    elif name == "budget_random_queries":
        assert b is not None
        b.random_queries = np.concatenate([b.random_queries, runs.random_query_values(
            s.arrays, b.evolved.config, s.keys, s.seed, add, s.initial, stream=9)])
    else:  # budget_oracle_set
        assert b is not None
        b.oracle_set = np.concatenate([b.oracle_set, runs.oracle_values(
            s.ev, s.oracle_pool, int(b.evolved.sizes[-1]), s.keys, s.seed, add, stream=10)])


#: the random controls whose repeats :func:`add_repeats` may add (an oracle set is random only
#: when the oracle pool holds more images than the set)
RANDOM_CONTROLS = ("random_set", "random_queries", "oracle_set", "budget_random_set", "budget_random_queries",
                   "budget_oracle_set")


def add_repeats(seed_runs: Sequence[SeedRun], start: int, cap: int, progress: bool = False) -> dict[str, dict[str, Any]]:
    """Double the random repeats of each random control until its Monte Carlo error is under a
    third of every metric's interval half-width, or ``cap`` repeats. Returns what was done."""
    done: dict[str, dict[str, Any]] = {}
    for name in RANDOM_CONTROLS:
        if name not in controls(seed_runs):
            continue
        r = start
        while True:
            claims = controls(seed_runs)[name]
            failing = [k for k, c in claims.items() if analysis.mc_ok(c) is False]
            if not failing or r >= cap:
                break
            add = range(r, min(cap, 2 * r))
            for s in progress_bar(seed_runs, progress, desc=f"{name}: {add.stop} repeats", unit="seed", leave=False):
                _more(s, name, add)
            r = add.stop
        done[name] = {"repeats": int(r), "mc_below_third_of_half_width": not failing, "cap": int(cap),
                      "metrics_above": failing}
    return done


def per_cycle(seed_runs: Sequence[SeedRun]) -> dict[str, Any]:
    """Means over seeds, per cycle, of every metric: Algorithm 1, random sets of each cycle's
    size (the first repeats), random queries; sampling-set sizes."""
    keys = seed_runs[0].keys
    ev = np.array([[s.evolved.vector(keys, c) for c in range(len(s.evolved.metrics))] for s in seed_runs])
    rs = np.array([s.random_set_cycles.mean(0) for s in seed_runs])
    rq = np.array([s.random_queries.mean(0) for s in seed_runs])
    return {
        "cycles": list(range(ev.shape[1])),
        "sampling_set_size": np.mean([s.evolved.sizes for s in seed_runs], axis=0).tolist(),
        "evolved": {k: ev[:, :, i].mean(0).tolist() for i, k in enumerate(keys)},
        "evolved_sd": {k: ev[:, :, i].std(0).tolist() for i, k in enumerate(keys)},
        "random_set": {k: rs[:, :, i].mean(0).tolist() for i, k in enumerate(keys)},
        "random_queries": {k: rq[:, :, i].mean(0).tolist() for i, k in enumerate(keys)},
        "whole_repository": {k: float(np.mean([s.whole[k] for s in seed_runs])) for k in keys},
        **_budgeted_per_cycle(seed_runs, keys),
    }


def _budgeted_per_cycle(seed_runs: Sequence[SeedRun], keys: Sequence[str]) -> dict[str, Any]:
    """Means over seeds, per cycle, of Algorithm 1 under the budget and its sampling-set sizes."""
    budgeted = [s.budgeted for s in seed_runs if s.budgeted is not None]
    if len(budgeted) < len(seed_runs):
        return {}
    b = np.array([[r.evolved.vector(keys, c) for c in range(len(r.evolved.metrics))] for r in budgeted])
    return {"budgeted_sampling_set_size": np.mean([r.evolved.sizes for r in budgeted], axis=0).tolist(),
            "budgeted": {k: b[:, :, i].mean(0).tolist() for i, k in enumerate(keys)}}


def secondary_summary(seed_runs: Sequence[SeedRun], variants: Sequence[Variant]) -> list[dict[str, Any]]:
    """Per variant: mean final metrics and sizes, and evolved minus random equal-size set."""
    keys = seed_runs[0].keys
    out = []
    for i, v in enumerate(variants):
        recs = [s.secondary[i] for s in seed_runs]
        fin = np.array([r["final"] for r in recs])
        row = {"group": v.group, "label": v.label, "evolution": dict(v.evolution), "lam": v.lam, "mu": v.mu,
               "final": {k: float(fin[:, j].mean()) for j, k in enumerate(keys)},
               "cycle1": {k: float(np.mean([r["cycle1"][j] for r in recs])) for j, k in enumerate(keys)},
               "sizes": np.mean([r["sizes"] for r in recs], axis=0).tolist(),
               "headline_per_cycle": np.mean([r["headline"] for r in recs], axis=0).tolist(),
               "random_set": {}}
        for j, k in enumerate(keys):
            if k != runs.ROUTE_FIT:
                reps = [r["random_set"][:, j] for r in recs]
                row["random_set"][k] = analysis.claim(fin[:, j], [x.mean() for x in reps], reps)
        out.append(row)
    return out


# ----------------------------------------------------------------------------------------------
# the experiment


def resolve_budget(preset: str, budget: Any, arg: str = "budget") -> int | None:
    """The budget of the second version of Algorithm 1: an integer >= 1, ``"v2"`` (SamplingSet-v2's
    budget of ``preset``, ``journey_env.BUDGETS["recurring"]``) or ``None``/``"none"`` (no budgeted run)."""
    if budget is None or (isinstance(budget, str) and budget.strip().lower() == "none"):
        return None
    if isinstance(budget, str) and budget.strip().lower() == "v2":
        return int(JOURNEY_BUDGETS["recurring"]["scenario"][preset])
    if isinstance(budget, str):
        text = budget.strip()
        if not (text.isascii() and text.isdigit()):
            raise ValueError(f"{arg}={budget!r} is not a budget; allowed: an integer >= 1, 'v2' or 'none'")
        budget = int(text)
    return _config.check_int(arg, budget, 1)


def build_scenario(preset: str, seed: int, overrides: Mapping[str, Any] | None, cache: Cache,
                   progress: bool, image_sets: Mapping[str, Any] | None = None, college: bool = True,
                   workers: int = 1):
    """The scenario of one seed: the simulated worlds (``college=False``: without the college
    world, which only Fig. 7 uses; ``workers``: processes for a shared repository not yet built),
    or given image sets (``repository``, ``route``, ``college``; from :func:`load_folders`)."""
    cfg = ScenarioConfig.from_preset(preset, seed=seed, **(overrides or {}))
    if image_sets is None:
        return Scenario.build(cfg, cache=cache, progress=progress, college=college, workers=workers)
    return Scenario.from_images(cfg, image_sets["repository"], image_sets["route"], image_sets["college"],
                                cache=cache, progress=progress)


def load_folders(world_config: Any, folders: Mapping[str, str], progress: bool = False) -> dict[str, Any]:
    """The image sets of ``--repository``/``--route``/``--topics-set`` (loaded once for all seeds;
    the folder loader checks all three before decoding any image). The stages cache on the
    images' content, so a changed folder never reuses stale features."""
    return load_collections(world_config, folders["repository"], folders["route"], folders.get("topics_set"),
                            progress=progress, names=FOLDER_FLAGS)


#: the command-line flags of the image-folder roles (for messages)
FOLDER_FLAGS = {"repository": "--repository", "route": "--route", "college": "--topics-set"}


def check_folders(folders: Mapping[str, Any] | None) -> dict[str, str] | None:
    """Image-folder inputs: ``repository`` and ``route`` together, each an existing folder;
    ``topics_set`` optional. ``None`` or all empty: the simulated worlds."""
    if not folders or not any(folders.values()):
        return None
    unknown = sorted(set(folders) - {"repository", "route", "topics_set"})
    if unknown:
        raise ValueError(f"folders has unknown roles {unknown}; allowed: repository, route, topics_set")
    for role in ("repository", "route"):
        if not folders.get(role):
            raise ValueError(f"--{role} is missing: an image-folder run needs both --repository and --route")
    out = {}
    for role, path in folders.items():
        if path:
            p = Path(path).expanduser()
            if not p.is_dir():
                raise ValueError(f"--{role.replace('_', '-')}={str(path)!r} is not an existing folder")
            out[role] = str(p)
    repo, route = (os.path.realpath(out[r]) for r in ("repository", "route"))
    if repo == route:  # a symlink, a trailing slash or "./" give the same folder
        raise ValueError(f"--route={str(folders['route'])!r} is the same folder as --repository="
                         f"{str(folders['repository'])!r} ({repo!r}); allowed: two different folders (with one, every "
                         f"route image is also a repository image and finds itself)")
    return out


def shared_folders(folders: Mapping[str, str] | None) -> list[list[str]]:
    """The groups of image-folder roles (of :func:`check_folders`' result) that are one folder
    (after symlinks): only ``topics_set`` may share the repository's or the route's folder."""
    if not folders:
        return []
    groups: dict[str, list[str]] = {}
    for role, path in folders.items():
        groups.setdefault(os.path.realpath(path), []).append(role)
    return [roles for roles in groups.values() if len(roles) > 1]


def run_experiment(
    preset: str = "small",
    seeds: Any = (0,),
    out: str | os.PathLike = "results/small",
    cache: Cache | str | os.PathLike[str] | None = None,
    progress: bool = True,
    random_repeats: int = RANDOM_REPEATS,
    max_random_repeats: int = MAX_RANDOM_REPEATS,
    figures: bool = True,
    secondary: bool = True,
    overrides: Mapping[str, Any] | None = None,
    folders: Mapping[str, Any] | None = None,
    command: str | None = None,
    budget: Any = "v2",
    repository_sizes: Any = None,
) -> dict[str, Any]:
    """Run the experiment over ``seeds`` (anything :func:`selfhelp_env.scenario.resolve_seeds`
    takes) and write ``results.json`` (atomically), ``report.md`` and the figures into ``out``.
    ``budget`` is the on-board budget of the second version of Algorithm 1 (:func:`resolve_budget`:
    an integer, ``"v2"`` for SamplingSet-v2's budget of the preset, or ``None``).
    ``repository_sizes`` (at least two sizes, e.g. ``(2000, 5000, 20000)``) adds the repository-size
    sweep (:mod:`.size_sweep`) on every seed: ``results["repository_size_sweep"]``. Every argument
    and location is checked before any work; ``out`` is created only at the end."""
    _config.check_preset(preset)
    budget = resolve_budget(preset, budget)
    seeds = list(resolve_seeds(seeds))
    folders = check_folders(folders)
    if folders:  # image folders keep the earlier world's sizes and ground-truth rule
        overrides = {**FOLDER_OVERRIDES, **(overrides or {})}
    out = _config.check_free_space("out", _config.check_output_dir("out", out), MIN_FREE_BYTES)
    if not isinstance(cache, Cache):
        cache = as_cache(_config.check_cache_dir("cache", cache))
    cfg0 = ScenarioConfig.from_preset(preset, seed=seeds[0], **(overrides or {}))  # validates the overrides
    random_repeats, max_random_repeats = check_repeats(random_repeats, max_random_repeats, len(seeds),
                                                       cfg0.evolution.n_cycles)
    variants = secondary_variants(cfg0.evolution, cfg0.topics) if secondary else []
    sizes = size_sweep.check_sweep("repository_sizes", repository_sizes, cfg0.world, folders)
    sweep_kinds = size_sweep.training_kinds(cfg0.world) if sizes else None
    t_all = time.perf_counter()
    timings: dict[str, Any] = {"build": {}, "runs": {}, "peak_rss_mb": {}, **({"size_sweep": {}} if sizes else {})}
    sweep_points: list[list[size_sweep.SizePoint]] = []
    image_sets = None
    if folders:
        t = time.perf_counter()
        image_sets = load_folders(cfg0.world, folders, progress)
        timings["load_folders"] = time.perf_counter() - t
    seed_runs: list[SeedRun] = []
    first_scn = None
    for s in progress_bar(seeds, progress and len(seeds) > 1, desc="scenario seeds", unit="seed"):
        t = time.perf_counter()
        scn = build_scenario(preset, s, overrides, cache, progress, image_sets, college=figures and first_scn is None,
                             workers=repository_workers())
        timings["build"][str(s)] = {"seconds": time.perf_counter() - t, **{k: float(v) for k, v in scn.timings.items()}}
        seed_runs.append(run_seed(scn, s, random_repeats, variants, progress, budget=budget))
        timings["runs"][str(s)] = seed_runs[-1].seconds
        if sizes:
            t = time.perf_counter()
            assert sweep_kinds is not None  # set with the sizes
            sweep_points.append(size_sweep.sweep_scenario(scn, s, seed_runs[-1].keys, sizes, sweep_kinds,
                                                          random_repeats))
            timings["size_sweep"][str(s)] = time.perf_counter() - t
        # the peak so far after the journey's build and run: an upper bound of what it needed
        timings["peak_rss_mb"][str(s)] = {"self": peak_rss_mb(), "children": peak_rss_mb(children=True)}
        if first_scn is None:
            first_scn = scn
        else:
            del scn
    t = time.perf_counter()
    repeats = add_repeats(seed_runs, random_repeats, max_random_repeats, progress)
    timings["added_repeats"] = time.perf_counter() - t
    results: dict[str, Any] = {
        "command": command or f"run_experiment(preset={preset!r}, seeds={seeds!r})",
        "preset": preset,
        "seeds": seeds,
        "source": folders or "simulated worlds",
        "shared_folders": shared_folders(folders),
        "headline_metric": seed_runs[0].keys[0],
        "metrics": [k for k in seed_runs[0].keys if k != runs.ROUTE_FIT],
        "evidence": analysis.EVIDENCE,
        "interval": {"confidence": analysis.CONFIDENCE, "method": "scipy.stats.bootstrap, paired (one-sample) BCa",
                     "n_resamples": analysis.N_RESAMPLES, "min_seeds": analysis.MIN_SEEDS_FOR_INTERVAL},
        "claims_meaning": {**analysis.CLAIMS, **(analysis.BUDGET_CLAIMS if budget is not None else {})},
        "budget": budget,
        "min_effect": analysis.MIN_EFFECT,
        "claims": controls(seed_runs),
        "random_repeats": repeats,
        "per_cycle": per_cycle(seed_runs),
        "secondary": secondary_summary(seed_runs, variants),
        "secondary_repeats": SECONDARY_REPEATS,
        **({"repository_size_sweep": size_sweep.summarise(sweep_points, seed_runs[0].keys)} if sizes else {}),
        "per_seed": [s.info for s in seed_runs],
        "config": _config_summary(first_scn),
        "timings": timings,
        "machine": {"python": platform.python_version(), "cpus": os.cpu_count()},
    }
    pngs: dict[str, bytes] = {}
    if figures:
        t = time.perf_counter()
        results["figure_data"], pngs = make_figures(first_scn, seed_runs[0], results, cache, progress, seed_runs)
        timings["figures"] = time.perf_counter() - t
    results["figures"] = list(pngs)
    timings["total"] = time.perf_counter() - t_all
    write_outputs(out, results, pngs)
    return results


def write_outputs(out: Path, results: dict[str, Any], pngs: Mapping[str, bytes]) -> None:
    """Write a run's files into ``out``, each atomically: ``results.json`` first, then ``report.md``,
    then the figures (``pngs``: file name -> PNG bytes).

    When ``results.json`` is in place, the ``report.md`` and figures an earlier run left in
    ``out`` (those its ``results.json`` lists, and those of this run's names) are removed, so no
    file of another run stands beside this run's ``results.json``. A failed write (a full disk, a
    file-size limit) leaves no partial file. A figure that cannot be written does not stop the
    others; then ``results.json`` and ``report.md`` are written again, listing in ``figures`` only
    the figures written and in ``figures_not_written`` the others (name -> reason), and an
    ``OSError`` names the first file not written and what was written."""
    earlier = _earlier_figures(out)
    written: list[str] = []
    try:
        write_json_atomic(out / "results.json", results, indent=1, default=_json_default, end="")
        written.append("results.json")
        for name in ["report.md", *sorted(earlier | set(pngs))]:
            (out / name).unlink(missing_ok=True)
        write_text_atomic(out / "report.md", render_report(results))
        written.append("report.md")
    except OSError as exc:
        done = f"{', '.join(written)} written before it" if written else "nothing of this run written"
        raise OSError(exc.errno, f"{exc.strerror} ({done}; {len(pngs) + 2 - len(written)} files not written)",
                      exc.filename) from exc
    failed: dict[str, OSError] = {}
    for name, data in pngs.items():
        try:
            write_bytes_atomic(out / name, data)
            written.append(name)
        except OSError as exc:
            failed[name] = exc
    if not failed:
        return
    results["figures"] = [n for n in pngs if n not in failed]
    results["figures_not_written"] = {n: exc.strerror or str(exc) for n, exc in failed.items()}
    first = next(iter(failed.values()))
    try:  # the listing must not name figures that are not there
        write_json_atomic(out / "results.json", results, indent=1, default=_json_default, end="")
        write_text_atomic(out / "report.md", render_report(results))
        said = "results.json and report.md list them as not written"
    except OSError as exc:
        for name in ("results.json", "report.md"):  # an out-of-date listing is worse than none
            (out / name).unlink(missing_ok=True)
        said = f"results.json and report.md could not say so ({exc.strerror or exc}) and were removed"
    raise OSError(first.errno, f"{first.strerror or first} ({', '.join(written)} written; {len(failed)} figures "
                  f"not written: {', '.join(failed)}; {said})", first.filename) from first


def _earlier_figures(out: Path) -> set[str]:
    """The figure files an earlier run's ``results.json`` in ``out`` lists (plain file names)."""
    try:
        listed = json.loads((out / "results.json").read_text()).get("figures", [])
    except (OSError, ValueError, AttributeError):
        return set()
    return {n for n in listed if isinstance(n, str) and n == Path(n).name and n.endswith(".png")}


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"{type(o).__name__} is not JSON serialisable")


def _config_summary(scn) -> dict[str, Any]:
    c = scn.config
    return {p: dataclasses.asdict(getattr(c, p)) for p in ("world", "vision", "topics", "fabmap", "evolution")}
