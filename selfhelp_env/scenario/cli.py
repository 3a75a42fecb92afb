"""``selfhelp build``: build a pool of scenarios into the cache, several at once in spawned processes.

    selfhelp build --preset small --seeds train --workers 2 [--cache-dir D]

``--seeds`` takes a split name (``train`` = 0-15, ``heldout`` = 1000-1015), a range ``A-B`` or a
comma list. Scenarios already in the cache are skipped; :meth:`Scenario.pool` then loads them
memory-mapped.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from selfhelp_env import _config
from selfhelp_env.cache import Cache
from selfhelp_env.scenario.bundle import Scenario
from selfhelp_env.scenario.pool import build_scenarios
from selfhelp_env.scenario.seeds import resolve_seeds


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--preset", default="small", help="paper | small | tiny (default: small)")
    parser.add_argument("--seeds", default="train", help="split name (train, heldout), A-B or a comma list (default: train)")
    parser.add_argument("--workers", type=int, default=2, help="scenarios built at once, each in its own process (default: 2)")
    parser.add_argument("--cache-dir", default=None, help="artefact cache (default: $SELFHELP_CACHE or the user cache)")


def run(args: argparse.Namespace) -> int:
    _config.check_preset(args.preset, "--preset")
    seeds = resolve_seeds(args.seeds, "--seeds")
    _config.check_int("--workers", args.workers, 1, max(1, os.cpu_count() or 1) * 4)
    cache = Cache(_config.check_cache_dir("--cache-dir", args.cache_dir))
    t = time.perf_counter()
    try:
        built = build_scenarios(args.preset, seeds, workers=args.workers, cache=cache, progress=True)
    except RuntimeError as exc:  # some seeds failed (the others are stored): say which, exit 1
        print(f"selfhelp build: {exc}", file=sys.stderr)
        return 1
    wall = time.perf_counter() - t
    t = time.perf_counter()
    pool = Scenario.pool(args.preset, seeds, cache=cache)
    load = time.perf_counter() - t
    print(f"{args.preset}: {len(pool)} scenarios in {cache.root}: built {len(built)}, "
          f"{len(seeds) - len(built)} already cached")
    if built:
        per = sorted(built.values())
        print(f"built in {wall:.1f} s with {args.workers} workers ({wall / len(built):.1f} s per scenario; "
              f"median {per[len(per) // 2]:.1f} s in a worker)")
    print(f"pool loads in {load:.2f} s")
    return 0
