"""Measure the on-board budget ``B`` of ``SamplingSet-v2`` (``journey_env.BUDGETS["recurring"]``) by its rule,
:func:`~selfhelp_env.envs.journey_env.budget_rule`, on the TRAINING journeys.

    python -m selfhelp_env.agents.budget_v2 --preset small --seeds train --out results/env/budget_v2_small.json

For every training journey: the number of repository images of its own district kinds
(``len(PoolEntry.oracle_indices())``); ``B`` is their median, rounded, clipped to 5-10 % of the
repository. The pool must be built (``selfhelp build``); held-out and unseen seeds are refused. The
measurement is a command (it reads the training pool), so it lives with the agents' commands,
above the environments.
"""

from __future__ import annotations

import argparse
import inspect
import sys
from typing import Any

import numpy as np

from selfhelp_env import _config
from selfhelp_env._io import write_json_atomic
from selfhelp_env.agents._cli import script_main
from selfhelp_env.envs._journeys import load_journeys
from selfhelp_env.envs.journey_env import BUDGET_SHARE, budget_rule
from selfhelp_env.scenario import training_seeds


def layout_oracle_sizes(preset: str, seeds: tuple[int, ...]) -> tuple[dict[int, int], int]:
    """``({seed: repository images of the journey's own kinds}, repository size)`` of the journeys
    world from its layouts alone (the shards' camera poses and kinds, the journeys' plans): the
    numbers the built pool entries give, without rendering anything."""
    from selfhelp_env.world import WorldConfig, shard_sizes
    from selfhelp_env.world.imageset import style_table
    from selfhelp_env.world.journeys import journey_plan, shard_layout

    world = WorldConfig.from_preset(preset)
    table = style_table(world)
    kinds = np.concatenate([shard_layout(world, table, s).image_styles for s in range(len(shard_sizes(world)))])
    return ({s: int(np.isin(kinds, journey_plan(world, table, s).kinds).sum()) for s in seeds}, int(kinds.size))


def measure_budget(preset: str, seeds: Any = "train", source: str = "scenario", cache_dir: Any = None) -> dict[str, Any]:
    """The rule's inputs and its ``B`` on the journeys ``seeds`` (training seeds only); ``source``
    ``"layouts"`` reads them from the world's layouts without a built pool."""
    seeds = training_seeds(seeds, "seeds", "seeds hold seeds", "B is measured on training journeys only")
    if source == "layouts":
        sizes, d = layout_oracle_sizes(preset, seeds)
    else:
        entries = load_journeys(source, preset, seeds, cache_dir)
        sizes = {s: int(e.oracle_indices().size) for s, e in entries.items()}
        repos = {int(e.arrays.n_repository) for e in entries.values()}
        if len(repos) != 1:
            raise ValueError(f"the journeys have repositories of different sizes {sorted(repos)}")
        d = repos.pop()
    return {"preset": preset, "source": source, "seeds": list(seeds), "n_repository": d,
            "oracle_sizes": sizes, "median": float(np.median(list(sizes.values()))),
            "share_bounds": list(BUDGET_SHARE), "budget": budget_rule(list(sizes.values()), d),
            "criterion": " ".join(inspect.cleandoc(budget_rule.__doc__ or "").split("\n\n")[1].split())}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--preset", default="small", choices=_config.PRESET_NAMES)
    parser.add_argument("--seeds", default="train", help="training journeys (other seeds are refused)")
    parser.add_argument("--source", default="scenario", choices=("scenario", "synthetic", "layouts"),
                        help="'scenario' (the built pool), 'synthetic', or 'layouts' (the journeys world's layouts, "
                             "no pool needed)")
    parser.add_argument("--cache-dir", default=None)
    parser.add_argument("--out", default=None, help="JSON file to write (default: print only)")


def run(args: argparse.Namespace) -> int:
    out = None if args.out is None else _config.check_output_file("--out", args.out, (".json",))
    if args.source == "scenario":
        _config.check_cache_dir("--cache-dir", args.cache_dir)
    res = measure_budget(args.preset, args.seeds, args.source, args.cache_dir)
    res["command"] = "python -m selfhelp_env.agents.budget_v2 " + " ".join(sys.argv[1:])
    if out is not None:
        write_json_atomic(out, res)
    print(f"{args.source}/{args.preset}: B = {res['budget']} (median journey-kind images {res['median']:.1f} of "
          f"{res['n_repository']}){'' if out is None else f'; wrote {out}'}")
    return 0


def main(argv: list[str] | None = None) -> int:
    return script_main(__doc__, add_arguments, run, argv)


if __name__ == "__main__":
    raise SystemExit(main())
