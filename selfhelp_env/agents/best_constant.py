"""Tune the best constant ``(k, n)`` on training scenario seeds and save it with how it was chosen.

    python -m selfhelp_env.agents.best_constant --preset small --seeds 0-7 --out results/agents/best_constant_small.json

The search is :func:`selfhelp_env.agents.policies.tune_constant` on ``SamplingSet-v1`` with its
defaults otherwise; held-out seeds are refused.
"""

from __future__ import annotations

import argparse
import sys

from selfhelp_env import _config
from selfhelp_env.agents._cli import script_main
from selfhelp_env.agents.policies import save_constant, tune_constant


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--preset", default="small", choices=_config.PRESET_NAMES)
    parser.add_argument("--seeds", default="train", help="training scenario seeds (held-out seeds are refused)")
    parser.add_argument("--episodes", type=int, default=2, help="tuning episodes per scenario and grid point")
    parser.add_argument("--action-mode", default="counts", choices=("counts", "select"))
    parser.add_argument("--source", default="scenario", choices=("scenario", "synthetic"))
    parser.add_argument("--cache-dir", default=None)
    parser.add_argument("--out", required=True, help="JSON file to write")


def run(args: argparse.Namespace) -> int:
    _config.check_int("--episodes", args.episodes, 1)
    out = _config.check_output_file("--out", args.out, (".json",))
    if args.source == "scenario":
        _config.check_cache_dir("--cache-dir", args.cache_dir)
    kw = dict(preset=args.preset, action_mode=args.action_mode, source=args.source, cache_dir=args.cache_dir)
    choice = tune_constant(kw, args.seeds, args.episodes, progress=True)
    save_constant(choice, out)
    print(f"best constant k={choice.k} n={choice.n} (mean training return "
          f"{choice.grid_return[f'{choice.k},{choice.n}']:.4f}); wrote {out}")
    return 0


def main(argv: list[str] | None = None) -> int:
    return script_main(__doc__, add_arguments, run, argv)


if __name__ == "__main__":
    sys.exit(main())
