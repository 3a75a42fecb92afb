"""Scenario benchmark: does the world pose the problem the paper's method solves?

    python scripts/bench.py scenario --preset small --seeds 5 --out scenario.json

For each training seed (``--seeds 5``: 0-4; never the held-out 1000+ range) the scenario is built
in a fresh cache (``cold_build_s``: median seconds per scenario, rendering to FAB-MAP arrays) and
FAB-MAP loop closure on the route is scored (``LoopClosureMetrics.summary()["tolerant_average_precision"]``,
in points) with three sampling sets:

- *oracle*: ``--size`` repository images drawn from the styles the route visits only;
- *random*: ``--size`` images drawn uniformly from the whole repository;
- *whole*: every repository image.

Oracle and random are averaged over ``--repeats`` draws. ``oracle_minus_random`` and
``oracle_minus_whole`` are paired over seeds: ``mean`` and a 95 % bootstrap interval
(``scipy.stats.bootstrap``, BCa) in AP points. Criterion (fixed before tuning): the oracle leads the
random set by at least 5 points with the interval excluding 0 (``targets``).
Keys: ``styles``, ``style_names``, ``cold_build_s``, ``oracle_minus_random``, ``oracle_minus_whole``,
``metric``, ``seeds``, ``per_seed``, ``targets``.
"""

from __future__ import annotations

import argparse
import logging
import statistics
import tempfile
import time

import numpy as np

log = logging.getLogger("bench.scenario")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--preset", default="small", help="paper | small | tiny")
    parser.add_argument("--seeds", default="5", help="number of training seeds from 0 (e.g. 5), or a range 'A-B'")
    parser.add_argument("--size", type=int, default=100, help="images in the oracle and random sets")
    parser.add_argument("--repeats", type=int, default=20, help="draws of the oracle and random sets per seed")
    parser.add_argument("--layout", default=None, help="world layout override (towns | legacy)")
    parser.add_argument("--warm", action="store_true", help="use --cache-dir (or the default cache) instead of a "
                        "fresh cache per scenario; cold_build_s is then not a cold time")


def _seeds(spec: str) -> list[int]:
    if "-" in spec:
        a, b = spec.split("-", 1)
        seeds = list(range(int(a), int(b) + 1))
    else:
        seeds = list(range(int(spec)))
    if any(s >= 1000 for s in seeds):
        raise SystemExit("--seeds: the held-out range (1000+) is never used for tuning the world")
    return seeds


def metric_of(metrics) -> tuple[float, str]:
    """The headline metric in points: tolerant AP (contract C1), or strict AP before it lands."""
    if hasattr(metrics, "summary"):
        summary = metrics.summary()
        if "tolerant_average_precision" in summary:
            return 100.0 * float(summary["tolerant_average_precision"]), "tolerant_average_precision"
        return 100.0 * float(summary["average_precision"]), "average_precision"
    return 100.0 * float(metrics.average_precision), "average_precision"


def paired(diffs: list[float], seed: int = 0) -> dict[str, float]:
    """Mean and 95 % BCa bootstrap interval of paired per-seed differences."""
    from scipy import stats

    d = np.asarray(diffs, np.float64)
    out = {"mean": round(float(d.mean()), 3), "n": int(len(d))}
    if len(d) < 2 or np.ptp(d) == 0:
        out.update(ci_low=out["mean"], ci_high=out["mean"])
        return out
    res = stats.bootstrap((d,), np.mean, confidence_level=0.95, n_resamples=9999, method="BCa",
                          random_state=np.random.default_rng(seed))
    lo, hi = float(res.confidence_interval.low), float(res.confidence_interval.high)
    if not (np.isfinite(lo) and np.isfinite(hi)):  # degenerate BCa: the percentile interval
        res = stats.bootstrap((d,), np.mean, confidence_level=0.95, n_resamples=9999, method="percentile",
                              random_state=np.random.default_rng(seed))
        lo, hi = float(res.confidence_interval.low), float(res.confidence_interval.high)
    out.update(ci_low=round(lo, 3), ci_high=round(hi, 3))
    return out


def run(args: argparse.Namespace) -> dict:
    import selfhelp_env  # noqa: F401
    from selfhelp_env.cache import Cache
    from selfhelp_env.scenario import Scenario, ScenarioConfig
    from selfhelp_env.world.imageset import style_table

    seeds = _seeds(str(args.seeds))
    overrides = {} if args.layout is None else {"layout": args.layout}
    per_seed, builds, metric = [], [], None
    table = None
    for seed in seeds:
        cfg = ScenarioConfig.from_preset(args.preset, seed=seed, **overrides)
        table = style_table(cfg.world)
        with tempfile.TemporaryDirectory(prefix="bench-scenario-") as tmp:
            cache = Cache(args.cache_dir) if args.warm else Cache(tmp)
            t = time.perf_counter()
            scn = Scenario.build(cfg, cache=cache)
            builds.append(time.perf_counter() - t)
        evo = scn.evolution(rng=seed)
        route_styles = sorted(set(np.asarray(scn.route.styles).tolist()))
        repo_styles = np.asarray(scn.repository.styles)
        pool = np.flatnonzero(np.isin(repo_styles, route_styles))
        D = len(repo_styles)
        if len(pool) == 0:
            raise SystemExit(f"seed {seed}: the repository has no image of the route's styles {route_styles}")
        k = int(min(args.size, len(pool)))
        rng = np.random.default_rng([seed, 77])

        def score(idx):
            nonlocal metric
            value, metric = metric_of(evo.evaluate_sampling_set(np.sort(idx)))
            return value

        oracle = [score(rng.choice(pool, k, replace=False)) for _ in range(args.repeats if k < len(pool) else 1)]
        random = [score(rng.choice(D, k, replace=False)) for _ in range(args.repeats)]
        whole = score(np.arange(D))
        u, c = np.unique(repo_styles, return_counts=True)
        row = {"seed": seed, "build_s": round(builds[-1], 2), "oracle": round(float(np.mean(oracle)), 3),
               "random": round(float(np.mean(random)), 3), "whole": round(whole, 3), "set_size": k,
               "oracle_pool": int(len(pool)), "route_styles": route_styles,
               "repository_styles": {str(a): int(b) for a, b in zip(u, c)},
               "route_gt_pairs": int(len(scn.route.gt_pairs)), "route_tolerant_pairs": int(len(scn.route.tolerant_pairs))}
        per_seed.append(row)
        log.info("seed %d: %s", seed, row)
    omr = paired([r["oracle"] - r["random"] for r in per_seed])
    omw = paired([r["oracle"] - r["whole"] for r in per_seed])
    names = list(table.names) if table is not None else []
    return {
        "preset": args.preset, "seeds": seeds, "metric": metric, "size": args.size, "repeats": args.repeats,
        "layout": args.layout or "towns", "styles": len(names), "style_names": names,
        "cold_build_s": round(statistics.median(builds), 2), "cold": not args.warm,
        "oracle_minus_random": omr, "oracle_minus_whole": omw, "per_seed": per_seed,
        "targets": {"styles>=6": len(names) >= 6,
                    "oracle_minus_random>=5 and ci_low>0": bool(omr["mean"] >= 5 and omr["ci_low"] > 0)},
    }
