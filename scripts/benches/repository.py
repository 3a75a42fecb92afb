"""Repository benchmark: a cold sharded build of a preset's shared repository with 2 workers and
with 1 worker, in one run, each in a fresh cache and a fresh interpreter; are the contents
identical, and how much faster are two workers?

    python scripts/bench.py repository --preset small --ray --out F.json      # local Ray, 2 vs 1 CPUs
    python scripts/bench.py repository --preset small --out F.json            # spawned processes
    python scripts/bench.py repository --preset city --n-urban 2000 --out F.json   # a scaled-down city
    python scripts/bench.py repository --preset city --ray --runs 2 --floor --out F.json   # the city build

``--runs`` names the worker counts built (default ``2,1``). The 2-worker build runs first (a
numba compilation left for the first build slows it, not the 1-worker reference). Keys:

- ``speedup_2_vs_1``: wall seconds of the 1-worker build over the 2-worker build's;
- ``identical``: every cache entry's data checksum matches across the builds
  (:meth:`~selfhelp_env.cache.Cache.digests`; ``null`` with one build);
- ``peak_rss_mb``: the largest peak RSS of any process of any build (driver, spawned or Ray workers);
- ``runs``: per worker count, ``wall_s``, ``per_image_s`` (wall seconds per image), the phase seconds
  ``startup_s`` (Ray's start), ``shards_s``, ``vocabulary_s``, ``bags_s``, ``lda_s``, ``tree_s``,
  ``total_s``, and its ``peak_rss_mb``;
- ``amdahl`` (from the 1-worker run): ``parallel_s`` = shards + bags (the tasks), ``serial_s`` = the
  rest of the wall time (vocabulary k-means, LDA, tree, stacking, start-up), ``bound_2`` = the best
  speedup two workers could give, wall / (serial + parallel / 2);
- ``criterion``: speedup >= 1.7 with identical contents; ``speedup_2_vs_1``, ``amdahl`` and
  ``criterion`` are ``null`` unless both 1 and 2 are in ``--runs``;
- ``images``, ``shards``, ``entries``;
- with ``--journey-memory`` (no build): ``journey_arrays``, the seconds and the peak RSS of one
  journey's matrices (the retrieval model, ``scenario.arrays.topic_arrays`` and ``fabmap_arrays``) at
  the preset's sizes on synthetic counts, in a fresh process;
- with ``--floor``: ``floor`` (shard 0 drawn by a bare ``mujoco.Renderer`` plus OpenCV SIFT on its
  images in this run, the world-v3 floor of ``benches.scenario.scene_floor``: ``per_image_s``, and
  ``per_image_culled_s`` with the package's culling render loop) and ``floor_ratio`` /
  ``floor_ratio_culled`` per run (its ``per_image_s`` over the floor's).
"""

from __future__ import annotations

import argparse
import multiprocessing
import shutil
import tempfile
from pathlib import Path

import numpy as np

#: the criterion: two workers at least this much faster, with identical contents
TARGET_SPEEDUP = 1.7


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--preset", default="small")
    p.add_argument("--ray", action="store_true",
                   help="shards as Ray tasks on a local instance (default: spawned processes)")
    p.add_argument("--n-urban", type=int, default=None, help="override the repository's images (a scaled-down run)")
    p.add_argument("--shard-size", type=int, default=None, help="override the images per shard")
    p.add_argument("--lda-partitions", type=int, default=None, help="override TopicConfig.partitions (the preset's "
                   "contents change: a measurement of the partitioned sampler's share, not of the preset)")
    p.add_argument("--runs", default="2,1", help="worker counts to build with, in order (default 2,1; e.g. 2 for "
                   "one city build)")
    p.add_argument("--floor", action="store_true", help="also time the per-image floor on shard 0 (a bare renderer "
                   "and SIFT, benches.scenario.scene_floor)")
    p.add_argument("--journey-memory", action="store_true",
                   help="only time a journey's arrays at the preset's sizes on synthetic counts, no build")
    p.add_argument("--keep", action="store_true", help="keep the caches (under --cache-dir or a temporary folder)")


def _build(preset: str, overrides: dict, root: str, workers: int, ray: bool, queue) -> None:
    """One cold build in this (fresh) process; its timings go to ``queue``."""
    import time

    from selfhelp_env.scenario import ScenarioConfig
    from selfhelp_env.scenario.repository import build_repository

    cfg = ScenarioConfig.from_preset(preset, **overrides)
    timings: dict = {}
    t = time.perf_counter()
    repo = build_repository(cfg, root, workers, ray=ray, timings=timings)
    wall = time.perf_counter() - t
    keys = ("startup_s", "shards_s", "vocabulary_s", "bags_s", "lda_s", "tree_s", "total_s", "peak_rss_mb")
    queue.put({"wall_s": round(wall, 2), **{k: round(float(timings[k]), 2) for k in keys},
               "images": repo.n_images, "shards": len(repo.shard_sizes)})


def _run_fresh(args, overrides: dict, root: Path, workers: int) -> dict:
    ctx = multiprocessing.get_context("spawn")
    queue = ctx.Queue()
    proc = ctx.Process(target=_build, args=(args.preset, overrides, str(root), workers, args.ray, queue))
    proc.start()
    proc.join()
    if proc.exitcode != 0:
        raise SystemExit(f"the {workers}-worker build failed (exit code {proc.exitcode})")
    return queue.get(timeout=10)


def _floor(args, overrides: dict, root: Path) -> dict:
    """Per-image floor seconds on shard 0 of the cache at ``root`` (:func:`benches._common.shard_floor`)."""
    from benches._common import shard_floor

    return shard_floor(args.preset, overrides, root)


def _journey_arrays(preset: str, overrides: dict, queue) -> None:
    """A journey's matrices at the preset's sizes (repository D, route N, vocabulary W, topics T,
    the tokens per image of the city fraction) on synthetic counts, in this (fresh) process:
    seconds and peak RSS to ``queue``."""
    import resource
    import time

    import scipy.sparse as sp

    from selfhelp_env.fabmap import ChowLiuTree, FabMap
    from selfhelp_env.scenario import ScenarioConfig
    from selfhelp_env.scenario.arrays import fabmap_arrays, topic_arrays
    from selfhelp_env.topics import LDA, RetrievalModel

    cfg = ScenarioConfig.from_preset(preset, **overrides)
    d, n, w, t = cfg.world.n_urban, cfg.world.n_citycentre, cfg.vision.vocab_size, cfg.topics.n_topics
    rng = np.random.default_rng(0)

    def counts(rows: int) -> sp.csr_matrix:  # about 385 tokens an image, Zipf-like word frequencies
        words = np.minimum(rng.zipf(1.3, size=rows * 385) - 1, w - 1)
        return sp.csr_matrix((np.ones(words.size, np.int64), (np.repeat(np.arange(rows), 385), words)), shape=(rows, w))

    repo, route = counts(d), counts(n)
    lda = LDA(t, n_iter=1, seed=0)
    lda._set_counts(rng.integers(0, 50, (t, w)), rng.integers(0, 20, (d, t)))
    marginal = np.clip(np.asarray((repo > 0).mean(axis=0)).ravel(), 0.01, 0.99)
    tree = ChowLiuTree(np.concatenate([[0], rng.integers(0, np.arange(1, w))]), marginal, marginal, marginal)
    t0 = time.perf_counter()
    retrieval = RetrievalModel.from_lda(lda, repo, lam=cfg.topics.lam, mu=cfg.topics.mu)
    t1 = time.perf_counter()
    topic_arrays(lda, retrieval, route, repo, cfg.topics)
    t2 = time.perf_counter()
    fabmap_arrays(FabMap(tree, cfg.fabmap), route, repo)
    t3 = time.perf_counter()
    queue.put({"repository": d, "route": n, "words": w, "topics": t, "retrieval_s": round(t1 - t0, 2),
               "topic_arrays_s": round(t2 - t1, 2), "fabmap_arrays_s": round(t3 - t2, 2),
               "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, 1)})


def run(args: argparse.Namespace) -> dict:
    from selfhelp_env.cache import Cache

    if args.journey_memory:
        overrides = {} if args.n_urban is None else {"n_urban": args.n_urban}
        ctx = multiprocessing.get_context("spawn")
        queue = ctx.Queue()
        proc = ctx.Process(target=_journey_arrays, args=(args.preset, overrides, queue))
        proc.start()
        result = queue.get()
        proc.join()
        return {"preset": args.preset, "overrides": overrides, "journey_arrays": result}

    overrides = {k: v for k, v in (("n_urban", args.n_urban), ("shard_size", args.shard_size),
                                   ("partitions", args.lda_partitions)) if v is not None}
    counts = [int(w) for w in args.runs.split(",")]
    if not counts or len(set(counts)) != len(counts) or min(counts) < 1:
        raise SystemExit(f"--runs={args.runs!r}: distinct worker counts >= 1, e.g. 2,1")
    base = Path(tempfile.mkdtemp(prefix="bench-repository-", dir=args.cache_dir))
    try:
        runs = {w: _run_fresh(args, overrides, base / f"workers{w}", w) for w in counts}
        digests = {w: Cache(base / f"workers{w}").digests() for w in counts}
        floor = _floor(args, overrides, base / f"workers{counts[-1]}") if args.floor else None
    finally:
        if not args.keep:
            shutil.rmtree(base, ignore_errors=True)
    any_run = runs[counts[0]]
    for r in runs.values():
        r["per_image_s"] = round(r["wall_s"] / r["images"], 5)
    out = {
        "preset": args.preset, "overrides": overrides, "executor": "ray" if args.ray else "spawn",
        "images": any_run["images"], "shards": any_run["shards"], "entries": len(digests[counts[0]]),
        "runs": {str(w): r for w, r in sorted(runs.items())},
        "peak_rss_mb": max(r["peak_rss_mb"] for r in runs.values()),
        # null with one build: there is nothing to compare it with
        "identical": (bool(digests[counts[0]]) and all(d == digests[counts[0]] for d in digests.values()))
                     if len(digests) > 1 else None,
        "speedup_2_vs_1": None, "amdahl": None, "criterion": None, "floor": floor,
        "kept": str(base) if args.keep else None,
    }
    if floor is not None:
        for key, floor_key in (("floor_ratio", "per_image_s"), ("floor_ratio_culled", "per_image_culled_s")):
            out[key] = {str(w): round(r["per_image_s"] / floor[floor_key], 3) for w, r in runs.items()}
    if 1 in runs and 2 in runs:
        one = runs[1]
        speedup = one["wall_s"] / runs[2]["wall_s"]
        parallel = one["shards_s"] + one["bags_s"]
        serial = one["wall_s"] - parallel
        out.update(speedup_2_vs_1=round(speedup, 3),
                   amdahl={"parallel_s": round(parallel, 2), "serial_s": round(serial, 2),
                           "bound_2": round(one["wall_s"] / (serial + parallel / 2), 3)},
                   criterion={f"speedup_2_vs_1>={TARGET_SPEEDUP} and identical":
                              bool(speedup >= TARGET_SPEEDUP and out["identical"])})
    return out
