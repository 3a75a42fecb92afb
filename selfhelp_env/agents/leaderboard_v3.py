"""The ``SamplingSet-v3`` references, tuned on the training journeys, and their comparison on the
held-out splits (the leaderboard's learnt agents join through ``--models``).

    python -m selfhelp_env.agents.leaderboard_v3 tune --what constant --work WORK [--preset small --cache-dir C]
    python -m selfhelp_env.agents.leaderboard_v3 tune --what rebuild --work WORK
    python -m selfhelp_env.agents.leaderboard_v3 tune --what schedule --phases 4 8 16 --work WORK
    python -m selfhelp_env.agents.leaderboard_v3 compare --work WORK --out results/agents/compare_v3_small [--models DIR]

``--sample-cost 0`` (in every stage, with its own ``--work``) gives the references and criteria
without a transfer cost.

``tune`` writes ``<work>/best_constant.json`` (:func:`~selfhelp_env.agents.references.tune_constant`
over :func:`~selfhelp_env.agents.references.action_grid_v3`), ``<work>/rebuild.json``
(:func:`~selfhelp_env.agents.references.tune_rebuild`) and ``<work>/schedule_<P>.json`` for each
phase count (:func:`~selfhelp_env.agents.references.tune_phases` over the best constant and the
grid's next best :data:`SCHEDULE_GRID` - 1 constants); a finished file is not tuned again. The best
schedule is the finest phase count's, and ``<work>/schedule_refinement.json`` records each
count's training return and the relative change of the last refinement (the grid is fine enough
when it is under :data:`REFINEMENT_TOLERANCE`). ``compare`` runs
:func:`~selfhelp_env.agents.compare.journeys.compare_v3` on the tuned references (episodes kept in
``<work>/episodes``), as ``selfhelp compare --references WORK`` does.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path
from typing import Any

from selfhelp_env import ENV_IDS, _config
from selfhelp_env._io import write_json_atomic
from selfhelp_env.agents import references
from selfhelp_env.agents._cli import script_main
from selfhelp_env.agents.compare import journeys

ENV_ID_V3 = ENV_IDS["v3"]
#: constants the phase schedules choose from (the best constant and the next best of the grid)
SCHEDULE_GRID = 6
#: one more refinement of the phases changes the best schedule's training return by less than this
REFINEMENT_TOLERANCE = 0.01


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("stage", choices=("tune", "compare"), help="tune a reference, or compare every one")
    parser.add_argument("--what", default="constant", choices=("constant", "rebuild", "schedule"),
                        help="tune: which reference (default: constant)")
    parser.add_argument("--phases", type=int, nargs="+", default=[4, 8, 16],
                        help="tune --what schedule: phase counts, coarse to fine (default: 4 8 16)")
    parser.add_argument("--preset", default="small", choices=_config.PRESET_NAMES, help="preset (default: small)")
    parser.add_argument("--source", default="scenario", choices=("scenario", "synthetic"),
                        help="journeys (default: scenario)")
    parser.add_argument("--cache-dir", default=None, help="the cache holding the pools (default: $SELFHELP_CACHE, ...)")
    parser.add_argument("--sample-cost", type=float, default=None,
                        help="AP points per image transferred (default: the env's, "
                             "journey_env.SAMPLE_COSTS[source][preset]; 0 for the criteria without a cost)")
    parser.add_argument("--train-pool", default="train", help="training journeys (default: the train split)")
    parser.add_argument("--tuning-episodes", type=int, default=1, help="episodes per training journey (default: 1)")
    parser.add_argument("--splits", nargs="+", default=list(journeys.DEFAULT_SPLITS), metavar="SPLIT[=SEEDS]",
                        help="compare: held-out splits (default: heldout unseen)")
    parser.add_argument("--episodes", type=int, default=journeys.MIN_EPISODES,
                        help=f"compare: episodes per journey (default: {journeys.MIN_EPISODES})")
    parser.add_argument("--random-runs", type=int, default=5, help="compare: policy seeds of random (default: 5)")
    parser.add_argument("--models", default=None, help="compare: a folder of trained models (default: none)")
    parser.add_argument("--workers", type=int, default=2, help="compare: spawned processes (default: 2)")
    parser.add_argument("--work", required=True, help="folder of the tuned references and finished episodes")
    parser.add_argument("--out", default=None, help="compare: folder for compare.json, compare.md and the plots (default: none; compare needs it)")


def _env_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    kw: dict[str, Any] = {"preset": args.preset, "source": args.source}
    if args.source == "scenario":
        kw["cache_dir"] = str(_config.check_cache_dir("--cache-dir", args.cache_dir))
    if args.sample_cost is not None:
        kw["sample_cost"] = args.sample_cost  # the env checks its range
    return kw


def _command() -> str:
    return "python -m selfhelp_env.agents.leaderboard_v3 " + " ".join(sys.argv[1:])


def _save(tuned: references.Tuned, path: Path) -> None:
    dataclasses.replace(tuned, command=_command()).save(path)


def tune(args: argparse.Namespace, work: Path) -> None:
    kw = _env_kwargs(args)
    eps = _config.check_int("--tuning-episodes", args.tuning_episodes, 1)
    if args.what == "constant":
        path = work / "best_constant.json"
        if not path.is_file():
            _save(references.tune_constant(kw, args.train_pool, eps, progress=True, env_id=ENV_ID_V3), path)
        print(f"best constant: {references.Tuned.load(path).actions[0]} ({path})")
    elif args.what == "rebuild":
        path = work / "rebuild.json"
        if not path.is_file():
            _save(references.tune_rebuild(kw, args.train_pool, eps, progress=True, env_id=ENV_ID_V3), path)
        print(f"rebuild threshold: {references.Tuned.load(path).actions[0][0]} ({path})")
    else:
        const = references.Tuned.load(work / "best_constant.json")  # tune --what constant first
        ranked = sorted(const.grid_return, key=lambda a: -const.grid_return[a])
        grid = [tuple(int(x) for x in a.split(",")) for a in ranked[:SCHEDULE_GRID]]
        phases = [_config.check_int("--phases", p, 1, 1000) for p in args.phases]
        rows: list[dict[str, Any]] = []
        for p in phases:
            path = work / f"schedule_{p}.json"
            if not path.is_file():
                _save(references.tune_phases(kw, p, grid, args.train_pool, eps, start=grid[0], progress=True,
                                             env_id=ENV_ID_V3), path)
            t = references.Tuned.load(path)
            rows.append({"phases": p, "mean_training_return": t.mean_return, "file": str(path)})
            print(f"{p} phases: mean training return {t.mean_return:.2f}")
        for a, b in zip(rows, rows[1:], strict=False):
            b["relative_change"] = (b["mean_training_return"] - a["mean_training_return"]) / abs(a["mean_training_return"])
        last = rows[-1].get("relative_change")
        write_json_atomic(work / "schedule_refinement.json", {
            "rows": rows, "grid": [list(a) for a in grid], "tolerance": REFINEMENT_TOLERANCE,
            "fine_enough": None if last is None else bool(abs(last) < REFINEMENT_TOLERANCE),
            "best_schedule": rows[-1]["file"], "command": _command()})


def compare(args: argparse.Namespace, work: Path) -> None:
    out = _config.check_output_dir("--out", args.out) if args.out else None
    if out is None:
        raise ValueError("--out: compare needs an output folder")
    kw = _env_kwargs(args)
    result = journeys.compare_v3(kw, journeys.resolve_splits(args.splits), journeys.load_references_v3(work),
                                 models_dir=args.models, episodes=args.episodes, random_runs=args.random_runs,
                                 work_dir=work / "episodes", workers=args.workers, progress=True)
    result["command"] = _command()
    md, files = journeys.write_outputs(result, out)
    print(md)
    print("wrote " + ", ".join(map(str, files)))


def run(args: argparse.Namespace) -> int:
    work = Path(_config.check_output_dir("--work", args.work))
    work.mkdir(parents=True, exist_ok=True)
    (tune if args.stage == "tune" else compare)(args, work)
    return 0


def main(argv: list[str] | None = None) -> int:
    return script_main(__doc__, add_arguments, run, argv)


if __name__ == "__main__":
    raise SystemExit(main())
