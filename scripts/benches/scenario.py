"""Scenario benchmark: does the world pose the problem the paper's method solves, and what does it
cost to build?

    python scripts/bench.py scenario --preset small --out scenario.json               # the journeys world
    python scripts/bench.py scenario --preset small --seeds 1000-1009 --confirm --out F.json
    python scripts/bench.py scenario --preset small --layout towns --seeds 5 --out F.json   # world-v4

**The journeys world** (the default, world v3). In a fresh cache: the shared repository is built
cold (``repository_build_s``: wall seconds with ``--workers`` spawned processes); then each journey
of ``--seeds`` (default ``5``: training journeys 0-4; held-out ``1000+`` and unseen ``2000+`` only
with ``--confirm``, a confirmation run of a fixed world) is built cold in this process, one after
another (``journey_build_s``: their median; route render, features and bags, fold-in and the
matrices). The **floor** of a journey is the same scene compiled and drawn by a bare
``mujoco.Renderer`` (every geom, no culling) at the journey's poses, plus OpenCV SIFT on the same
images with the same threads: ``floor_ratio`` is the median over journeys of (journey build
seconds per image) / (floor seconds per image). ``floor_ratio_culled`` uses the package's own
culling render loop instead of the bare renderer (a stricter floor when culling beats the bare
renderer). Sampling sets of ``--size`` images (default: SamplingSet-v2's budget B, else 150) are
scored by tolerant AP (points): the *oracle* (repository images of the journey's own district
kinds only), a uniformly *random* set, and the *whole* repository; ``oracle_minus_random`` and
``oracle_minus_whole`` are paired over journeys (mean, 95 % BCa interval). ``route_style_share``
is the share of the repository that a journey's kinds make up (mean and max over journeys).
Criterion (fixed before any result): the oracle leads the random set by at least 5
points with the interval excluding 0, on at least 10 held-out journeys.

**The earlier worlds** (``--layout towns`` or ``legacy``) keep the keys below (every scenario seed
renders its own repository).

For each training seed (``--seeds 5``: 0-4; the held-out 1000+ range only with ``--confirm``, a
confirmation run of a world already fixed, never for tuning) the scenario is built cold and FAB-MAP
loop closure on the route is scored (``LoopClosureMetrics.summary()["tolerant_average_precision"]``,
in points) with three sampling sets:

- *oracle*: ``--size`` repository images drawn from the styles the route visits only;
- *random*: ``--size`` images drawn uniformly from the whole repository;
- *whole*: every repository image.

Cold builds (rendering to FAB-MAP arrays, without the college set that only Fig. 7 uses): with
``--workers 1`` each seed in its own fresh cache, one after another (``cold_build_s``: the median
seconds per scenario); with ``--workers 2`` (the default) all seeds in one fresh cache by
:func:`selfhelp_env.scenario.build_scenarios` in spawned workers, as ``selfhelp build`` does
(``cold_build_s``: the pool's wall time per scenario, what a user building a pool waits per
scenario; ``build_s`` per seed is then one worker's time). ``cold_build_cpu_s``: CPU seconds
per scenario summed over the processes.

Oracle and random are averaged over ``--repeats`` draws. ``oracle_minus_random`` and
``oracle_minus_whole`` are paired over seeds: ``mean`` and a 95 % bootstrap interval
(``scipy.stats.bootstrap``, BCa) in AP points. Criterion (fixed before tuning): the oracle leads the
random set by at least 5 points with the interval excluding 0 (``targets``).
Keys: ``styles``, ``style_names``, ``cold_build_s``, ``cold_build_cpu_s``, ``build_workers``,
``oracle_minus_random``, ``oracle_minus_whole``, ``metric``, ``seeds``, ``split``, ``per_seed``,
``targets``.
"""

from __future__ import annotations

import argparse
import logging
import statistics
import tempfile
import time
from typing import Any

import numpy as np

log = logging.getLogger("bench.scenario")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--preset", default="small", help="paper | small | tiny")
    parser.add_argument("--seeds", default="5", help="number of training seeds from 0 (e.g. 5), or a range 'A-B'")
    parser.add_argument("--size", type=int, default=None, help="images in the oracle and random sets (default: the "
                        "journeys world: SamplingSet-v2's budget B; the earlier worlds: 100)")
    parser.add_argument("--repeats", type=int, default=20, help="draws of the oracle and random sets per seed")
    parser.add_argument("--layout", default=None, help="world layout: journeys (default) | towns | legacy")
    parser.add_argument("--warm", action="store_true", help="use --cache-dir (or the default cache) instead of a "
                        "fresh cache; cold_build_s is then not a cold time")
    parser.add_argument("--workers", type=int, default=2, help="build processes (1: one seed after another, each in "
                        "its own fresh cache; 2: one pool build, as `selfhelp build --workers 2`)")
    parser.add_argument("--confirm", action="store_true", help="allow held-out seeds (1000+): a confirmation run of "
                        "a fixed world, never used for tuning")


def _seeds(spec: str, confirm: bool = False) -> list[int]:
    if "-" in spec:
        a, b = spec.split("-", 1)
        seeds = list(range(int(a), int(b) + 1))
    else:
        seeds = list(range(int(spec)))
    if any(s >= 1000 for s in seeds) and not confirm:
        raise SystemExit(f"--seeds={spec}: the held-out range (1000+) is never used for tuning the world; "
                         "pass --confirm for a confirmation run of a fixed world")
    return seeds


def _cold_builds(args, seeds: list[int], overrides: dict, caches: dict) -> tuple[dict[int, float], float, float]:
    """Build ``seeds`` into ``caches[seed]``: ``(seconds per seed, wall and CPU seconds per scenario)``."""
    import resource

    from selfhelp_env.scenario import Scenario, ScenarioConfig, build_scenarios

    def cpu() -> float:
        r = [resource.getrusage(w) for w in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN)]
        return sum(x.ru_utime + x.ru_stime for x in r)

    c0, t0 = cpu(), time.perf_counter()
    if args.workers > 1:  # one pool build, all seeds in one cache
        per = build_scenarios(args.preset, seeds, workers=args.workers, cache=caches[seeds[0]], progress=False, **overrides)
        wall = (time.perf_counter() - t0) / len(seeds)
    else:
        per = {}
        for seed in seeds:
            t = time.perf_counter()
            Scenario.build(ScenarioConfig.from_preset(args.preset, seed=seed, **overrides), cache=caches[seed], college=False)
            per[seed] = time.perf_counter() - t
        wall = statistics.median(per.values())
    return per, wall, (cpu() - c0) / len(seeds)


def metric_of(metrics) -> tuple[float, str]:
    """The headline metric in points: tolerant AP, or strict AP for metrics without a tolerant one."""
    if hasattr(metrics, "summary"):
        summary = metrics.summary()
        if "tolerant_average_precision" in summary:
            return 100.0 * float(summary["tolerant_average_precision"]), "tolerant_average_precision"
        return 100.0 * float(summary["average_precision"]), "average_precision"
    return 100.0 * float(metrics.average_precision), "average_precision"


def score_sets(scn, seed: int, size: int, repeats: int) -> dict:
    """Tolerant AP (points) of the route with the *oracle* (``size`` repository images of the route's
    styles only), *random* (``size`` images of the whole repository) and *whole* sampling sets:
    ``{"oracle": [...], "random": [...], "whole": x, "k", "pool", "other", "route_styles", "metric",
    "ap", "rng"}``, ``repeats`` draws each (one oracle draw if its pool has only ``size`` images),
    drawn by ``rng = default_rng([seed, 77])`` (returned, with ``ap(indices)``, for further draws)."""
    evo = scn.evolution(rng=seed)
    route_styles = sorted(set(np.asarray(scn.route.styles).tolist()))
    repo_styles = np.asarray(scn.repository.styles)
    inside = np.isin(repo_styles, route_styles)
    pool, other, D = np.flatnonzero(inside), np.flatnonzero(~inside), len(repo_styles)
    if len(pool) == 0:
        raise SystemExit(f"seed {seed}: the repository has no image of the route's styles {route_styles}")
    k = int(min(size, len(pool)))
    rng = np.random.default_rng([seed, 77])
    metric = None

    def ap(idx) -> float:
        nonlocal metric
        value, metric = metric_of(evo.evaluate_sampling_set(np.sort(idx)))
        return value

    oracle = [ap(rng.choice(pool, k, replace=False)) for _ in range(repeats if k < len(pool) else 1)]
    random = [ap(rng.choice(D, k, replace=False)) for _ in range(repeats)]
    whole = ap(np.arange(D))
    return {"oracle": oracle, "random": random, "whole": whole, "k": k, "pool": pool, "other": other,
            "route_styles": route_styles, "metric": metric, "ap": ap, "rng": rng}


def paired(diffs: list[float], seed: int = 0) -> dict[str, Any]:
    """Mean and 95 % bootstrap interval (BCa; the experiment's
    :func:`~selfhelp_env.experiment.analysis.bootstrap_interval`) of paired per-seed differences;
    with too few seeds for an interval, ``ci_low`` and ``ci_high`` are ``None``."""
    from selfhelp_env.experiment.analysis import bootstrap_interval

    d = np.asarray(diffs, np.float64)
    lo, hi, _ = bootstrap_interval(d, seed)
    r = lambda x: None if x is None else round(x, 3)  # noqa: E731
    return {"mean": round(float(d.mean()), 3), "n": int(len(d)), "ci_low": r(lo), "ci_high": r(hi)}


def run(args: argparse.Namespace) -> dict:
    from selfhelp_env.world import WorldConfig

    layout = WorldConfig.from_preset(args.preset, **({} if args.layout is None else {"layout": args.layout})).layout
    if layout == "journeys":
        return run_journeys(args)
    if args.size is None:
        args.size = 100
    return run_scenarios(args)


def run_scenarios(args: argparse.Namespace) -> dict:
    import selfhelp_env  # noqa: F401
    from selfhelp_env.cache import Cache
    from selfhelp_env.scenario import Scenario, ScenarioConfig
    from selfhelp_env.world.imageset import style_table

    seeds = _seeds(str(args.seeds), args.confirm)
    if not 1 <= args.workers <= 64:
        raise SystemExit(f"--workers={args.workers}: must be 1-64")
    overrides = {} if args.layout is None else {"layout": args.layout}
    per_seed, metric = [], None
    table = None
    with tempfile.TemporaryDirectory(prefix="bench-scenario-") as tmp:
        if args.warm:
            caches = dict.fromkeys(seeds, Cache(args.cache_dir))
        elif args.workers > 1:
            caches = dict.fromkeys(seeds, Cache(tmp))
        else:  # a fresh cache per seed
            caches = {s: Cache(f"{tmp}/{s}") for s in seeds}
        builds, cold_s, cold_cpu = _cold_builds(args, seeds, overrides, caches)
        for seed in seeds:
            scn = Scenario.build(ScenarioConfig.from_preset(args.preset, seed=seed, **overrides), cache=caches[seed], college=False)
            table = style_table(scn.config.world)
            sc = score_sets(scn, seed, args.size, args.repeats)
            oracle, random, whole, k, pool, metric = sc["oracle"], sc["random"], sc["whole"], sc["k"], sc["pool"], sc["metric"]
            route_styles, repo_styles = sc["route_styles"], np.asarray(scn.repository.styles)
            u, c = np.unique(repo_styles, return_counts=True)
            assert scn.route.tolerant_pairs is not None  # ImageSet.__post_init__ sets it
            row = {"seed": seed, "build_s": round(builds.get(seed, float("nan")), 2), "oracle": round(float(np.mean(oracle)), 3),
                   "random": round(float(np.mean(random)), 3), "whole": round(whole, 3), "set_size": k,
                   "oracle_pool": int(len(pool)), "route_styles": route_styles,
                   "repository_styles": {str(a): int(b) for a, b in zip(u, c, strict=True)},
                   "route_gt_pairs": int(len(scn.route.gt_pairs)), "route_tolerant_pairs": int(len(scn.route.tolerant_pairs))}
            per_seed.append(row)
            log.info("seed %d: %s", seed, row)
    omr = paired([r["oracle"] - r["random"] for r in per_seed])
    omw = paired([r["oracle"] - r["whole"] for r in per_seed])
    names = list(table.names) if table is not None else []
    return {
        "preset": args.preset, "seeds": seeds, "metric": metric, "size": args.size, "repeats": args.repeats,
        "layout": args.layout or "towns", "styles": len(names), "style_names": names,
        "cold_build_s": round(cold_s, 2), "cold_build_cpu_s": round(cold_cpu, 2), "build_workers": args.workers,
        "cold": not args.warm, "split": "heldout" if any(s >= 1000 for s in seeds) else "train",
        "oracle_minus_random": omr, "oracle_minus_whole": omw, "per_seed": per_seed,
        "targets": {"styles>=6": len(names) >= 6,
                    "oracle_minus_random>=5 and ci_low>0": bool(omr["mean"] >= 5 and (omr["ci_low"] or 0) > 0)},
    }


# ----------------------------------------------------------------------------------------- journeys
def _journey_seeds(spec: str, confirm: bool) -> list[int]:
    from selfhelp_env.scenario import SPLITS, resolve_seeds

    seeds = list(range(int(spec))) if spec.isdigit() else list(resolve_seeds(spec, "--seeds"))
    if any(s not in SPLITS["train"] and s >= 1000 for s in seeds) and not confirm:
        raise SystemExit(f"--seeds={spec}: held-out and unseen journeys (1000+) are never used for tuning the world; "
                         "pass --confirm for a confirmation run of a fixed world")
    return seeds


def scene_floor(config, layout, spec, images: np.ndarray) -> dict[str, float]:
    """Seconds to draw a scene's poses (``layout``, ``spec``: a journey's or a repository shard's)
    with a bare renderer and with the package's culling loop, and to run OpenCV SIFT on its
    ``images`` with the pipeline's threads."""
    import os
    from concurrent.futures import ThreadPoolExecutor

    import cv2
    import mujoco

    from selfhelp_env.world.render import CityRenderer, compile_model

    model = compile_model(spec)
    w = config.world
    with CityRenderer(spec, w, model) as r:
        bare = mujoco.Renderer(model, w.height, w.width, max_geom=model.ngeom + 64)
        opt = mujoco.MjvOption()
        opt.geomgroup[:] = 1
        t = time.perf_counter()
        for i in range(len(layout.positions)):
            r.place_camera(layout.positions[i], float(layout.headings[i]))
            bare.update_scene(r.data, camera=r.cam_id, scene_option=opt)
            bare.render()
        bare_s = time.perf_counter() - t
        bare.close()
        t = time.perf_counter()
        for i in range(len(layout.positions)):
            r.render(layout.positions[i], float(layout.headings[i]), int(layout.light[i]), float(layout.light_jitter[i]),
                     occluder=float(layout.occluder[i]), variant=int(layout.passes[i]))
        culled_s = time.perf_counter() - t
    threads = max(1, min(cv2.getNumThreads(), os.cpu_count() or 1))
    saved = cv2.getNumThreads()
    cv2.setNumThreads(1)
    local = __import__("threading").local()

    def sift(img):
        if not hasattr(local, "sift"):
            local.sift = cv2.SIFT_create(nfeatures=config.vision.max_keypoints)
        return local.sift.detectAndCompute(cv2.cvtColor(img, cv2.COLOR_RGB2GRAY), None)

    t = time.perf_counter()
    with ThreadPoolExecutor(threads) as ex:
        list(ex.map(sift, images))
    sift_s = time.perf_counter() - t
    cv2.setNumThreads(saved)
    return {"bare_render_s": bare_s, "culled_render_s": culled_s, "sift_s": sift_s, "sift_threads": threads}


def score_journey(entry, config, size: int, repeats: int) -> dict:
    """Tolerant AP (points) of a journey's loop closures with the *oracle* (``size`` repository
    images of the journey's own district kinds), *random* (``size`` of the whole repository) and
    *whole* sampling sets, ``repeats`` draws each (one oracle draw when its pool has only ``size``
    images), drawn by ``default_rng([seed, 77])``: ``{"oracle", "random", "whole", "k", "pool", "metric"}``."""
    from selfhelp_env.evolution import SamplingSetEvolution

    evo = SamplingSetEvolution(entry.arrays, config.evolution, rng=entry.seed)
    rng = np.random.default_rng([entry.seed, 77])
    d = entry.arrays.n_repository
    metric = None

    def ap(idx) -> float:
        nonlocal metric
        value, metric = metric_of(evo.evaluate_sampling_set(np.sort(idx)))
        return value

    pool = entry.oracle_indices()
    k = int(min(size, len(pool)))
    oracle = [ap(rng.choice(pool, k, replace=False)) for _ in range(repeats if k < len(pool) else 1)]
    random = [ap(rng.choice(d, k, replace=False)) for _ in range(repeats)]
    return {"oracle": oracle, "random": random, "whole": ap(np.arange(d)), "k": k, "pool": pool, "metric": metric}


def run_journeys(args: argparse.Namespace) -> dict:
    import selfhelp_env  # noqa: F401
    from selfhelp_env.cache import Cache
    from selfhelp_env.scenario import ScenarioConfig
    from selfhelp_env.scenario.journey import build_journey
    from selfhelp_env.scenario.repository import build_repository
    from selfhelp_env.world.imageset import make_world_scene

    seeds = _journey_seeds(str(args.seeds), args.confirm)
    if not 1 <= args.workers <= 64:
        raise SystemExit(f"--workers={args.workers}: must be 1-64")
    overrides = {} if args.layout is None else {"layout": args.layout}
    size = args.size
    if size is None:
        from selfhelp_env.envs.journey_env import BUDGETS

        size = int(BUDGETS["recurring"]["scenario"][args.preset])
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench-journeys-") as tmp:
        cache = Cache(args.cache_dir if args.warm else tmp)
        cfg0 = ScenarioConfig.from_preset(args.preset, seed=seeds[0], **overrides)
        phases: dict = {}
        t = time.perf_counter()
        repository = build_repository(cfg0, cache, args.workers, timings=phases)
        repository_s = time.perf_counter() - t
        d = repository.n_images
        for seed in seeds:
            cfg = ScenarioConfig.from_preset(args.preset, seed=seed, **overrides)
            steps: dict = {}
            entry, route, _ = build_journey(cfg, repository, cache, timings=steps)
            floor = scene_floor(cfg, *make_world_scene("citycentre", cfg.world, seed, cache=cache), route.images)
            n = len(route)
            assert route.tolerant_pairs is not None  # ImageSet.__post_init__ sets it
            per_image = steps["total_s"] / n
            floor_bare = (floor["bare_render_s"] + floor["sift_s"]) / n
            floor_culled = (floor["culled_render_s"] + floor["sift_s"]) / n
            sc = score_journey(entry, cfg, size, args.repeats)
            oracle, random, whole, k, pool, metric = sc["oracle"], sc["random"], sc["whole"], sc["k"], sc["pool"], sc["metric"]
            row = {"seed": seed, "kinds": list(entry.journey_kinds), "oracle_pool": int(len(pool)), "set_size": k,
                   "kinds_share": round(len(pool) / d, 4), "oracle": round(float(np.mean(oracle)), 3),
                   "random": round(float(np.mean(random)), 3), "whole": round(whole, 3),
                   "journey_build_s": round(steps["total_s"], 2), "steps_s": {k_: round(v, 2) for k_, v in steps.items()},
                   "floor_s": {k_: round(float(v), 2) for k_, v in floor.items()}, "images": n,
                   "floor_ratio": round(per_image / floor_bare, 3), "floor_ratio_culled": round(per_image / floor_culled, 3),
                   "route_gt_pairs": int(len(route.gt_pairs)), "route_tolerant_pairs": int(len(route.tolerant_pairs))}
            rows.append(row)
            log.info("journey %d: %s", seed, row)
    omr = paired([r["oracle"] - r["random"] for r in rows])
    omw = paired([r["oracle"] - r["whole"] for r in rows])
    share = [r["kinds_share"] for r in rows]
    split = "train" if all(s < 1000 for s in seeds) else ("unseen" if all(s >= 2000 for s in seeds) else "heldout")
    return {
        "preset": args.preset, "layout": "journeys", "seeds": seeds, "split": split, "metric": metric, "size": size,
        "repeats": args.repeats, "repository_images": d, "district_kinds": len(set(repository.labels["kinds"].tolist())),
        "repository_build_s": round(repository_s, 2), "repository_phases_s": {k: round(v, 2) for k, v in phases.items()
                                                                             if isinstance(v, float)},
        "build_workers": args.workers, "cold": not args.warm,
        "journey_build_s": round(statistics.median(r["journey_build_s"] for r in rows), 2),
        "floor_ratio": round(statistics.median(r["floor_ratio"] for r in rows), 3),
        "floor_ratio_culled": round(statistics.median(r["floor_ratio_culled"] for r in rows), 3),
        "route_style_share": {"mean": round(float(np.mean(share)), 4), "max": round(float(np.max(share)), 4)},
        "oracle_minus_random": omr, "oracle_minus_whole": omw, "per_journey": rows,
        "targets": {"oracle_minus_random>=5 and ci_low>0": bool(omr["mean"] >= 5 and (omr["ci_low"] or 0) > 0),
                    "repository_build_s<=300": bool(repository_s <= 300),
                    "journey_build_s<=60": bool(statistics.median(r["journey_build_s"] for r in rows) <= 60),
                    "floor_ratio<=1.5": bool(statistics.median(r["floor_ratio"] for r in rows) <= 1.5),
                    "route_style_share<=0.10": bool(max(share) <= 0.10)},
    }
