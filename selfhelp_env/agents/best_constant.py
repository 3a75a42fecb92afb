"""Tune the best constant ``(k, n)`` on training scenario seeds and save it with how it was chosen.

    python -m selfhelp_env.agents.best_constant --preset small --seeds 0-7 --out results/agents/best_constant_small.json

The search is :func:`selfhelp_env.agents.policies.tune_constant` on ``SamplingSet-v1`` with its
defaults otherwise; held-out seeds are refused.
"""

from __future__ import annotations

import argparse
import sys

from selfhelp_env.agents._cli import add_measurement_arguments, check_measurement_args, script_main
from selfhelp_env.agents.policies import save_constant, tune_constant


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_measurement_arguments(parser, "tuning episodes per scenario and grid point")
    parser.add_argument("--action-mode", default="counts", choices=("counts", "select"),
                        help="the env's action mode the constant is tuned in (default counts)")


def run(args: argparse.Namespace) -> int:
    out = check_measurement_args(args)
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
