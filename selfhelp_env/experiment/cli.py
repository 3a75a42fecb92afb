"""``selfhelp reproduce``: arguments and entry point."""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import os
import platform
import time
from pathlib import Path
from typing import Any

import numpy as np

from selfhelp_env import _config
from selfhelp_env.cache import Cache, as_cache

log = logging.getLogger(__name__)

from selfhelp_env.experiment.reproduce import run_experiment


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--preset", default="small", choices=_config.PRESET_NAMES, help="sizes of everything (default: small)")
    parser.add_argument("--seed", type=int, default=0, help="first scenario seed (default 0)")
    parser.add_argument("--seeds", type=int, default=1, help="number of scenario seeds, seed .. seed+N-1 (default 1)")
    parser.add_argument("--out", default=None, help="output directory (default: results/<preset>)")
    parser.add_argument("--cache-dir", default=None, help="cache directory (default: $SELFHELP_CACHE or ~/.cache/selfhelp-env)")
    parser.add_argument("--random-repeats", type=int, default=5, help="random equal-size sets per cycle (default 5)")
    parser.add_argument("--temperature", type=float, default=None,
                        help="retrieval exponent of the main policy (default: the preset's, 1)")
    parser.add_argument("--per-word", action="store_true",
                        help="main policy retrieves by Perplexity^-temperature (DESIGN.md's 1/perplexity reading) "
                             "instead of the presets' literal Eq. 6 product P(d_q|d_j)^temperature")
    parser.add_argument("--no-figures", action="store_true", help="skip the figures (tables only)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")


def run(args: argparse.Namespace) -> int:
    out = Path(args.out) if args.out else Path("results") / args.preset
    t = time.perf_counter()
    res = run_experiment(
        preset=args.preset,
        seed=args.seed,
        n_seeds=args.seeds,
        out=out,
        cache=args.cache_dir,
        progress=not args.no_progress,
        random_repeats=args.random_repeats,
        figures=not args.no_figures,
        overrides={
            **({} if args.temperature is None else {"evolution__temperature": args.temperature}),
            **({"evolution__length_scaled": False} if args.per_word else {}),
        } or None,
    )
    agg = res["aggregate"]
    print(f"selfhelp reproduce: preset {args.preset}, seeds {res['seeds']}, {time.perf_counter() - t:.1f} s")
    print(f"  max precision, first -> last cycle (mean over seeds): {agg['evolved_max_precision'][1]:.3f} -> "
          f"{agg['evolved_max_precision'][-1]:.3f}; random equal-size set at the end: {agg['random_max_precision'][-1]:.3f}; "
          f"whole repository: {agg['whole_max_precision']:.3f}")
    print(f"  wrote {out / 'report.md'}, {out / 'results.json'} and {len(res.get('figures', []))} figures")
    return 0
