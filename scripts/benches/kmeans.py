"""The repository vocabulary's k-means on 1 and on 2 faiss threads: how much faster, and the same
centroids?

    python scripts/bench.py kmeans --preset small --cache-dir D --out F.json

The training set is the preset's repository sample (``scenario.repository.vocabulary_descriptors``:
the shards' features from ``--cache-dir``, extracted into it if missing), trained as the build
trains it (``vision.build.vocabulary_from_descriptors``), ``--repeats`` times per thread count.
Keys: ``kmeans_s`` ``{"1": median, "2": median}`` and every run's seconds (``runs_s``),
``speedup_2_vs_1``, ``identical`` (every run's centroids equal, bit for bit), ``identical_to_cache``
(equal to the vocabulary in the cache; ``null`` when none is cached), ``vocab_size``,
``descriptors`` (the sample) and ``n_descriptors`` (what it is drawn from), ``assign``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--preset", default="small", help="whose repository sample and vocabulary settings (default small)")
    p.add_argument("--repeats", type=int, default=3, help="trainings per thread count (default 3)")


def run(args: argparse.Namespace) -> dict:
    from selfhelp_env.cache import as_cache
    from selfhelp_env.scenario import ScenarioConfig
    from selfhelp_env.scenario.repository import repository_vocabulary_key, vocabulary_descriptors
    from selfhelp_env.vision import Vocabulary
    from selfhelp_env.vision.build import vocabulary_from_descriptors
    from selfhelp_env.world.journeys import shard_sizes

    config = ScenarioConfig.from_preset(args.preset)
    cache = as_cache(args.cache_dir)
    n_shards = len(shard_sizes(config.world))
    sample, n_descriptors = vocabulary_descriptors(config, cache, n_shards)
    hit = cache.load("vision-vocabulary", repository_vocabulary_key(config, n_shards))
    cached = None if hit is None else Vocabulary.from_arrays(*hit).centroids
    runs: dict[str, list[float]] = {"1": [], "2": []}
    centroids = []
    for _ in range(args.repeats):
        for threads in (2, 1):  # alternating, so a change of load hits both counts alike
            t = time.perf_counter()
            vocab = vocabulary_from_descriptors(sample, config.vision, n_descriptors, threads=threads)
            runs[str(threads)].append(round(time.perf_counter() - t, 3))
            centroids.append(vocab.centroids)
    median = {k: statistics.median(v) for k, v in runs.items()}
    return {
        "preset": args.preset, "vocab_size": config.vision.vocab_size, "descriptors": int(len(sample)),
        "n_descriptors": n_descriptors, "assign": vocab.meta["assign"], "runs_s": runs, "kmeans_s": median,
        "speedup_2_vs_1": round(median["1"] / median["2"], 3),
        "identical": all(np.array_equal(c, centroids[0]) for c in centroids),
        "identical_to_cache": None if cached is None else bool(np.array_equal(cached, centroids[0])),
    }
