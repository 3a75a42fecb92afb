"""Vision benchmark: features, vocabulary training, quantisation and a retrieval sanity check.

    python scripts/bench.py vision --preset small --out vision.json

Keys (timings are single runs on ``--threads`` faiss/OpenCV threads, default 1 = the one-core target):
- The world is the preset's (``--layout`` another): in the journeys world (the default) the urban
  repository is the concatenation of its shards (from the cache, or rendered into it) and the
  route is journey ``--seed``.
- ``descriptors``: SIFT descriptors of the urban repository (the vocabulary's training set);
  ``vocab_size``; ``kmeans_s`` (k-means on the preset's sub-sample); ``vocabulary_build_s``
  (feature extraction of the repository + k-means, from pixels); ``extract_images_per_s``.
- ``quantise_images_per_s``: citycentre images quantised per second given their descriptors
  (exact nearest word); ``bag_images_per_s``: from pixels (extraction + quantisation).
- ``words_per_image``: mean / median / min / max over citycentre (and ``urban_words_per_image``).
- ``revisit_top1``: fraction of citycentre revisit images (at least one ground-truth pair to an
  earlier image) whose most similar earlier image by tf-idf cosine, excluding the ``gt_window``
  images just before it, is a ground-truth match; ``revisit_top5`` likewise within the top 5.
  tf-idf uses ``--tf`` weighting (default ``log``: 1 + log n, damping repeated texture);
  ``revisit_top1_by_tf`` gives all four weightings (raw, log, sqrt, binary);
  ``revisit_top1_over_seeds``: values, mean and min over ``--revisit-seeds`` vocabulary seeds.
- ``quantise_images_per_s_faiss``: the same with faiss ``IndexFlatL2``; ``reference_sgemm_gflops``
  (start and ``_end``): numpy sgemm speed measured in this run, to compare runs on a busy machine.
- ``kmeans_5000_120k_s``: 5,000 words from 120,000 SIFT descriptors (the repository's, topped
  up from citycentre, then synthetic images if needed), with the preset's iterations and the default
  (HNSW) assignment; ``kmeans_5000_120k_objective`` its exact mean squared quantisation error;
  ``kmeans_5000_120k_flat5_s`` / ``_objective``: exact-assignment faiss k-means with 5
  iterations on the same data, the reference measured in the same run (``--no-reference`` skips it).
- Cold builds (``--cold-build``, or only them with ``--cold-only``): ``cold_build_world_s``,
  ``cold_build_vision_s``, ``cold_build_topics_s``, ``cold_build_fabmap_s`` and
  ``cold_build_total_s`` of one ``Scenario.build`` (seed ``--seed``) in a fresh temporary cache,
  in this process with all cores, and the same with ``_cpu_s``: CPU seconds of the process, all
  threads (on a busy machine the CPU seconds are the steadier number). ``--pool-seeds N`` also builds ``N`` more seeds cold with
  ``build_scenarios(workers=--pool-workers)`` (spawned processes, no college set):
  ``pool_build_s_per_scenario`` (wall / N), ``pool_build_cpu_s_per_scenario`` (the workers' CPU
  seconds / N), ``pool_build_worker_s`` (median in a worker), then
  ``pool_load_s`` (``ScenarioPool`` of them, warm) and ``pool_switch_ms`` (median time to set up
  Algorithm 1 on another seed's memory-mapped arrays and evaluate its initial sampling set, what
  an env reset does).
"""

from __future__ import annotations

import argparse
import logging
import time

import numpy as np

log = logging.getLogger("bench.vision")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--preset", default="small", help="paper | small | tiny | city (default small)")
    parser.add_argument("--layout", default=None, help="world layout: journeys (default) | towns | legacy")
    parser.add_argument("--seed", type=int, default=0, help="world seed")
    parser.add_argument("--threads", type=int, default=1, help="faiss and OpenCV threads (default 1)")
    parser.add_argument("--workers", type=int, default=None, help="feature-extraction threads (default: --threads)")
    parser.add_argument("--detector", default=None, help="override the detector (sift | orb)")
    parser.add_argument("--tf", default="log", help="tf weighting of revisit_top1: raw | log | sqrt | binary (default log)")
    parser.add_argument("--revisit-seeds", type=int, default=3,
                        help="also score revisit_top1 with vocabularies of this many seeds (default 3; 1 = only the preset's)")
    parser.add_argument("--no-reference", action="store_true", help="skip the exact k-means reference run")
    parser.add_argument("--no-120k", action="store_true", help="skip the 5,000-word / 120,000-descriptor timing")
    parser.add_argument("--cold-build", action="store_true", help="also time one cold Scenario.build per stage")
    parser.add_argument("--cold-only", action="store_true", help="only the cold-build (and pool) timings")
    parser.add_argument("--pool-seeds", type=int, default=0, help="with --cold-build: build this many more seeds as a pool")
    parser.add_argument("--pool-workers", type=int, default=2, help="spawned workers of the pool build (default 2)")
    parser.add_argument("--synthetic", action="store_true",
                        help="use synthetic OpenCV images instead of the rendered worlds (no revisit_top1)")


def _blas_threads(n: int | None) -> int | None:
    """Set numpy's OpenBLAS thread count (best effort, via ctypes); returns the previous count."""
    import ctypes
    import glob
    import os

    libs = glob.glob(os.path.join(os.path.dirname(np.__file__), os.pardir, "numpy.libs", "libscipy_openblas*.so"))
    if not libs:
        return None
    lib = ctypes.CDLL(libs[0])
    try:
        get, set_ = lib.scipy_openblas_get_num_threads64_, lib.scipy_openblas_set_num_threads64_
    except AttributeError:
        return None
    before = int(get())
    if n is not None:
        set_(ctypes.c_int(int(n)))
    return before


def _sgemm_gflops() -> float:
    """Reference speed of this machine right now: median single-call numpy sgemm GFLOP/s."""
    from benches._common import median_time

    rng = np.random.default_rng(0)
    a, b = rng.random((4096, 128), dtype=np.float32), rng.random((2000, 128), dtype=np.float32)
    return 2 * 4096 * 2000 * 128 / median_time(lambda: a @ b.T, repeats=7) / 1e9


def _stats(x: np.ndarray) -> dict:
    return {"mean": round(float(x.mean()), 2), "median": float(np.median(x)), "min": int(x.min()), "max": int(x.max())}


def revisit_scores(counts, gt_pairs: np.ndarray, window: int, tf: str = "raw") -> dict:
    """Top-1 / top-5 retrieval of an earlier ground-truth match by tf-idf cosine (see module doc)."""
    from selfhelp_env.vision import tfidf

    n = counts.shape[0]
    gt_pairs = np.asarray(gt_pairs, np.int64).reshape(-1, 2)
    gt_pairs = gt_pairs[gt_pairs[:, 0] - gt_pairs[:, 1] > window]
    if len(gt_pairs) == 0:
        return {"revisit_top1": None, "revisit_top5": None, "revisit_queries": 0}
    t = tfidf(counts, tf=tf)
    sim = (t @ t.T).toarray()
    i, j = np.indices((n, n))
    sim[j >= i - window] = -np.inf  # only earlier images outside the window
    gt = np.zeros((n, n), bool)
    gt[gt_pairs[:, 0], gt_pairs[:, 1]] = True
    queries = np.unique(gt_pairs[:, 0])
    s = sim[queries]
    top1 = s.argmax(axis=1)
    k = min(5, n)
    top5 = np.argsort(-s, axis=1, kind="stable")[:, :k]
    hit1 = gt[queries, top1]
    hit5 = gt[queries[:, None], top5].any(axis=1)
    return {"revisit_top1": round(float(hit1.mean()), 4), "revisit_top5": round(float(hit5.mean()), 4),
            "revisit_queries": int(len(queries)), "gt_pairs": int(len(gt_pairs)), "exclude_window": int(window)}


def cold_build(args: argparse.Namespace) -> dict:
    """Per-stage seconds of one cold scenario build, and optionally a cold pool build."""
    import statistics
    import tempfile

    from selfhelp_env.scenario import Scenario, ScenarioConfig, ScenarioPool, build_scenarios

    out: dict = {}
    with tempfile.TemporaryDirectory(prefix="bench-cold-") as root:
        scn = Scenario.build(ScenarioConfig.from_preset(args.preset, seed=args.seed), cache=root, progress=True)
        for stage in ("world", "vision", "topics", "fabmap", "total"):
            out[f"cold_build_{stage}_s"] = round(scn.timings.get(stage, 0.0), 2)
            out[f"cold_build_{stage}_cpu_s"] = round(scn.timings.get(f"{stage}_cpu", 0.0), 2)
        del scn
        if args.pool_seeds > 0:
            from selfhelp_env.evolution import SamplingSetEvolution

            seeds = [args.seed + 1 + i for i in range(args.pool_seeds)]
            import resource

            cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            t = time.perf_counter()
            per = build_scenarios(args.preset, seeds, workers=args.pool_workers, cache=root, progress=True)
            wall = time.perf_counter() - t
            cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu = (cpu1.ru_utime - cpu0.ru_utime) + (cpu1.ru_stime - cpu0.ru_stime)
            out.update(pool_build_workers=args.pool_workers, pool_build_seeds=len(seeds),
                       pool_build_s_per_scenario=round(wall / len(seeds), 2),
                       pool_build_cpu_s_per_scenario=round(cpu / len(seeds), 2),
                       pool_build_worker_s=round(statistics.median(per.values()), 2))
            t = time.perf_counter()
            pool = ScenarioPool(args.preset, seeds, cache=root)
            out["pool_load_s"] = round(time.perf_counter() - t, 3)
            cfg = ScenarioConfig.from_preset(args.preset).evolution
            times = []
            for i in range(max(10, 2 * len(seeds))):
                entry = pool.get(seeds[i % len(seeds)])
                t = time.perf_counter()
                SamplingSetEvolution(entry.arrays, cfg, rng=i).evaluate()
                times.append(time.perf_counter() - t)
            out["pool_switch_ms"] = round(1000 * statistics.median(times), 2)
    return out


def run(args: argparse.Namespace) -> dict:
    import cv2

    if args.cold_only:
        return {"preset": args.preset, "seed": args.seed, "reference_sgemm_gflops": round(_sgemm_gflops(), 1),
                **cold_build(args), "reference_sgemm_gflops_end": round(_sgemm_gflops(), 1)}

    from selfhelp_env.cache import Cache
    from selfhelp_env.vision import (
        VisionConfig,
        extract_features,
        faiss_threads,
        quantise_features,
        synthetic_images,
        train_vocabulary,
        vocabulary_from_features,
    )
    from selfhelp_env.vision.features import Features

    cache = Cache(args.cache_dir)
    overrides = {"detector": args.detector} if args.detector else {}
    cfg = VisionConfig.from_preset(args.preset, **overrides)
    cv2.setNumThreads(args.threads)
    out: dict = {"preset": args.preset, "seed": args.seed, "threads": args.threads,
                 "workers": args.workers or args.threads, "config": cfg.__dict__.copy()}

    if args.synthetic:
        h, w = (240, 320) if args.preset != "tiny" else (120, 160)
        n = {"paper": 2800, "small": 400, "tiny": 60}[args.preset]
        urban_px, city_px, gt_pairs, window = synthetic_images(n, h, w, 1), synthetic_images(n, h, w, 2), None, 0
        out["source"] = "synthetic"
    else:
        from selfhelp_env.world import WorldConfig, render_shard, render_world, shard_sizes

        wcfg = WorldConfig.from_preset(args.preset, **({"layout": args.layout} if args.layout else {}))
        t = time.perf_counter()
        if wcfg.shared_repository:  # the journeys world: the repository is its shards, in order
            urban_px = np.concatenate([render_shard(wcfg, k, cache=cache, progress=True).images
                                       for k in range(len(shard_sizes(wcfg)))])
        else:
            urban_px = render_world("urban", wcfg, args.seed, cache=cache, progress=True).images
        city = render_world("citycentre", wcfg, args.seed, cache=cache, progress=True)
        out["world_load_s"] = round(time.perf_counter() - t, 2)
        out["layout"] = wcfg.layout
        city_px = city.images
        gt_pairs, window = city.gt_pairs, int(getattr(wcfg, "gt_window", 0))
        out["source"] = "world"
    out["n_urban"], out["n_citycentre"] = int(len(urban_px)), int(len(city_px))

    blas_before = _blas_threads(args.threads)
    out["reference_sgemm_gflops"] = round(_sgemm_gflops(), 1)
    with faiss_threads(args.threads):
        # repository features and vocabulary, from pixels
        t = time.perf_counter()
        feats = extract_features(urban_px, cfg, progress=True, workers=args.workers or args.threads)
        t_extract = time.perf_counter() - t
        t = time.perf_counter()
        vocab = vocabulary_from_features(feats, cfg, threads=args.threads)
        kmeans_s = time.perf_counter() - t
        out.update(descriptors=feats.n_descriptors, vocab_size=vocab.size, kmeans_s=round(kmeans_s, 2),
                   kmeans_train_descriptors=vocab.meta["n_train"], kmeans_assign=vocab.meta["assign"],
                   vocabulary_build_s=round(t_extract + kmeans_s, 2),
                   extract_images_per_s=round(len(urban_px) / t_extract, 1),
                   urban_words_per_image=_stats(feats.counts))
        log.info("vocabulary: %d words in %.1f s (+ %.1f s features)", vocab.size, kmeans_s, t_extract)
        if not args.synthetic and not wcfg.shared_repository:  # leave the artefacts in the cache for later builds
            # (same keys as build_*; the journeys world's repository artefacts are per shard: not stored)
            from selfhelp_env.vision.build import features_key, vocabulary_key, world_source_key

            src = world_source_key("urban", wcfg, args.seed)
            if not cache.contains("vision-features", features_key(cfg, src)):
                cache.save("vision-features", features_key(cfg, src), *feats.to_arrays())
            if not cache.contains("vision-vocabulary", vocabulary_key(cfg, src)):
                cache.save("vision-vocabulary", vocabulary_key(cfg, src), *vocab.to_arrays())

        # citycentre bags
        t = time.perf_counter()
        city_feats = extract_features(city_px, cfg, progress=True, workers=args.workers or args.threads)
        t_city_extract = time.perf_counter() - t
        quantise_features(city_feats.head(10), vocab)  # warm-up
        work = city_feats.n_descriptors * vocab.size
        times = []
        for _ in range(3 if work < 2e9 else 1):
            t = time.perf_counter()
            bags = quantise_features(city_feats, vocab)
            times.append(time.perf_counter() - t)
        tq = float(np.median(times))
        wpi = bags.words_per_image()
        out.update(quantise_images_per_s=round(len(city_px) / tq, 1),
                   quantise_descriptors_per_s=round(city_feats.n_descriptors / tq, 1),
                   bag_images_per_s=round(len(city_px) / (t_city_extract + tq), 1),
                   words_per_image=_stats(wpi), distinct_words_per_image=_stats(np.diff(bags.counts.indptr)),
                   empty_images=int((wpi == 0).sum()))
        if not args.synthetic and not wcfg.shared_repository:
            from selfhelp_env.vision.build import bags_key

            src = world_source_key("citycentre", wcfg, args.seed)
            if not cache.contains("vision-features", features_key(cfg, src)):
                cache.save("vision-features", features_key(cfg, src), *city_feats.to_arrays())
            if not cache.contains("vision-bags", bags_key(cfg, vocab, src)):
                cache.save("vision-bags", bags_key(cfg, vocab, src), *bags.to_arrays())
        # faiss IndexFlatL2 on (up to) the first 200 images, against the BLAS path on the same images
        sub = city_feats.head(200)
        quantise_features(sub.head(10), vocab, method="faiss")
        rates = {}
        for method in ("blas", "faiss"):
            t = time.perf_counter()
            quantise_features(sub, vocab, method=method)
            rates[method] = sub.n_images / (time.perf_counter() - t)
        out["quantise_images_per_s_faiss"] = round(rates["faiss"], 1)
        out["quantise_blas_vs_faiss"] = round(rates["blas"] / rates["faiss"], 2)
        if gt_pairs is not None:
            out.update(revisit_scores(bags.counts, gt_pairs, window, args.tf))
            out["revisit_tf"] = args.tf
            out["revisit_top1_by_tf"] = {tf: revisit_scores(bags.counts, gt_pairs, window, tf)["revisit_top1"]
                                         for tf in ("raw", "log", "sqrt", "binary")}
            if args.revisit_seeds > 1:  # spread over vocabulary seeds (k-means is seeded)
                per_seed = {tf: [out["revisit_top1_by_tf"][tf]] for tf in ("raw", args.tf)}
                for s in range(1, args.revisit_seeds):
                    scfg = VisionConfig.from_preset(args.preset, **{**overrides, "seed": cfg.seed + s})
                    sb = quantise_features(city_feats, vocabulary_from_features(feats, scfg, threads=args.threads))
                    for tf in per_seed:
                        per_seed[tf].append(revisit_scores(sb.counts, gt_pairs, window, tf)["revisit_top1"])
                out["revisit_top1_over_seeds"] = {
                    tf: {"values": v, "mean": round(float(np.mean(v)), 4), "min": float(np.min(v))} for tf, v in per_seed.items()}

        # the one-core k-means target: 5,000 words from 120,000 SIFT descriptors
        if not args.no_120k and cfg.detector == "sift":
            need = 120_000
            pools = [feats, city_feats]
            have = sum(f.n_descriptors for f in pools)
            if have < need:
                extra = extract_features(synthetic_images(int((need - have) / 80) + 50, 240, 320, 7), cfg)
                pools.append(extra)
            raw = np.concatenate([f.raw for f in pools])
            rows = np.sort(np.random.default_rng(0).choice(len(raw), need, replace=False))
            x = Features("sift", raw[rows], np.zeros((need, 3), np.float32), np.array([0, need])).descriptors(cfg.rootsift)
            out["kmeans_120k_source"] = "world" if len(pools) == 2 else "world+synthetic"
            t = time.perf_counter()
            v5 = train_vocabulary(x, 5000, seed=0, n_iter=cfg.kmeans_iter, assign=cfg.kmeans_assign, threads=1)
            out["kmeans_5000_120k_s"] = round(time.perf_counter() - t, 2)
            out["kmeans_5000_120k_assign"] = v5.meta["assign"]
            out["kmeans_5000_120k_iter"] = cfg.kmeans_iter
            out["kmeans_5000_120k_objective"] = round(float(v5.quantise(x, return_distance=True)[1].astype(np.float64).mean()), 2)
            if not args.no_reference:
                t = time.perf_counter()
                ref = train_vocabulary(x, 5000, seed=0, n_iter=5, assign="flat", threads=1)
                out["kmeans_5000_120k_flat5_s"] = round(time.perf_counter() - t, 2)
                out["kmeans_5000_120k_flat5_objective"] = round(
                    float(ref.quantise(x, return_distance=True)[1].astype(np.float64).mean()), 2)
                out["kmeans_speedup_vs_flat5"] = round(out["kmeans_5000_120k_flat5_s"] / out["kmeans_5000_120k_s"], 2)
    _blas_threads(blas_before)
    if args.cold_build:
        out.update(cold_build(args))
    out["reference_sgemm_gflops_end"] = round(_sgemm_gflops(), 1)
    from benches._common import peak_rss_mb

    out["peak_rss_mb"] = round(peak_rss_mb(), 1)
    return out
