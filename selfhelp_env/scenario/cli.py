"""``selfhelp build``: build a pool of scenarios into the cache, several at once in spawned processes
or as Ray tasks.

    selfhelp build --preset small --seeds train --workers 2 [--cache-dir D]
    selfhelp build --preset city --repository-only --ray            # shards as Ray tasks, local Ray
    selfhelp build --preset city --ray HEAD:6379 --cache-dir SHARED  # a cluster (`ray start --head` there)

``--seeds`` takes a split name (``train`` = 0-15, ``heldout`` = 1000-1015), a range ``A-B`` or a
comma list. In the journeys world the shared repository is built first, shard by shard
(:func:`~selfhelp_env.scenario.repository.build_repository`); a killed build resumes from its
finished shards. ``--ray`` runs the shard and journey tasks on Ray: a local instance with
``--workers`` CPUs (or the cluster ``$RAY_ADDRESS`` names, if set), or the cluster at ``ADDRESS``
(every node must reach ``--cache-dir``, e.g. a shared file system; an address where nothing
answers is refused at once); the results are the same bits either way. Scenarios already in the cache are
skipped; :class:`ScenarioPool` then loads them memory-mapped.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import sys
import time
from typing import Any

from selfhelp_env import _config
from selfhelp_env._workers import check_ray_address, ray_instance
from selfhelp_env.cache import Cache
from selfhelp_env.scenario.config import ScenarioConfig, journey_overrides
from selfhelp_env.scenario.pool import ScenarioPool, build_scenarios
from selfhelp_env.scenario.repository import build_repository
from selfhelp_env.scenario.seeds import resolve_seeds


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--preset", default="small", help=f"{' | '.join(_config.PRESET_NAMES)} (default: small)")
    parser.add_argument("--seeds", default="train", help="split name (train, heldout), A-B or a comma list (default: train)")
    parser.add_argument("--workers", type=int, default=2, help="tasks at once, each in its own process (with --ray and "
                        "no address: the local instance's CPUs); the LDA's threads (default: 2)")
    parser.add_argument("--ray", nargs="?", const="", default=None, metavar="ADDRESS",
                        help="run the tasks on Ray: a local instance, or the cluster at ADDRESS "
                             "(`ray start --head` there, workers joined with `ray start --address`)")
    parser.add_argument("--journeys", default="recurring", choices=("recurring", "markov"),
                        help="how journeys move between districts: recurring (SamplingSet-v2's pools) or markov "
                             "(SamplingSet-v3's: 2-6 kinds, sections of varying length, a Markov chain) "
                             "(default: recurring)")
    parser.add_argument("--repository-only", action="store_true",
                        help="build the shared repository of the journeys world, no journeys")
    parser.add_argument("--cache-dir", default=None, help="artefact cache (default: $SELFHELP_CACHE or the user cache)")


def _build_repository(config: ScenarioConfig, cache: Cache, workers: int, ray: dict) -> None:
    """Build (or find) the shared repository and say what it cost."""
    timings: dict = {}
    repository = build_repository(config, cache, workers, progress=True, timings=timings, **ray)
    if not timings:
        print(f"repository of {repository.n_images:,} images already in {cache.root}")
        return
    phases = ", ".join(f"{k[:-2]} {timings[k]:.1f} s" for k in ("shards_s", "vocabulary_s", "bags_s", "lda_s", "tree_s"))
    print(f"repository of {repository.n_images:,} images in {len(repository.shard_sizes)} shards built in "
          f"{timings['total_s']:.1f} s ({phases}; {len(timings['features_run'])} shards rendered in this run); "
          f"peak RSS {timings['peak_rss_mb']:,.0f} MiB in one process")


def run(args: argparse.Namespace) -> int:
    _config.check_preset(args.preset, "--preset")
    seeds = resolve_seeds(args.seeds, "--seeds")
    _config.check_int("--workers", args.workers, 1, max(1, os.cpu_count() or 1) * 4)
    if args.ray is not None and importlib.util.find_spec("ray") is None:
        raise ValueError("--ray: Ray is not installed; install the [dist] extra (pip install -e '.[dist]')")
    address = None
    if args.ray:
        address = check_ray_address("--ray", args.ray)
    elif args.ray is not None and os.environ.get("RAY_ADDRESS"):  # Ray's convention: --ray alone joins it
        address = check_ray_address("--ray given no address and RAY_ADDRESS", os.environ["RAY_ADDRESS"])
    config = ScenarioConfig.from_preset(args.preset, seed=seeds[0])
    if args.repository_only and not config.world.shared_repository:
        raise ValueError(f"--repository-only: preset {args.preset!r} has no shared repository")
    cache = Cache(_config.check_cache_dir("--cache-dir", args.cache_dir))
    ray: dict[str, Any] = {"ray": args.ray is not None, "address": address}
    if address and not args.ray:
        print(f"--ray: using the Ray cluster at RAY_ADDRESS={address} (unset RAY_ADDRESS for a local instance)")
    with ray_instance(args.workers, ray["address"], enabled=ray["ray"]):  # one Ray instance for both steps
        if config.world.shared_repository:
            _build_repository(config, cache, args.workers, ray)
            if not cache.writable:  # a build is for the cache: one that cannot store it is a failure
                print(f"selfhelp build: error: the cache {cache.root} cannot be written ({cache.write_error}); the "
                      f"repository was built in memory only and nothing of it is stored; free space there or give "
                      f"--cache-dir another folder", file=sys.stderr)
                return 1
            if args.repository_only:
                return 0
        t = time.perf_counter()
        try:
            built = build_scenarios(args.preset, seeds, workers=args.workers, cache=cache, progress=True, **ray,
                                    **journey_overrides(args.preset, args.journeys))
        except RuntimeError as exc:  # some seeds failed (the others are stored): say which, exit 1
            print(f"selfhelp build: {exc}", file=sys.stderr)
            return 1
        wall = time.perf_counter() - t
    t = time.perf_counter()
    pool = ScenarioPool(args.preset, seeds, cache=cache, **journey_overrides(args.preset, args.journeys))
    load = time.perf_counter() - t
    print(f"{args.preset}: {len(pool)} scenarios in {cache.root}: built {len(built)}, "
          f"{len(seeds) - len(built)} already cached")
    if built:
        per = sorted(built.values())
        print(f"built in {wall:.1f} s with {args.workers} workers ({wall / len(built):.1f} s per scenario; "
              f"median {per[len(per) // 2]:.1f} s in a worker)")
    print(f"pool loads in {load:.2f} s")
    return 0
