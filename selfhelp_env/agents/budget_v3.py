"""Measure SamplingSet-v3's defaults by their rules, fixed before they were measured: the on-board
budget ``B`` (:func:`~selfhelp_env.envs.journey_env.kinds_budget_rule`, from the repository) and
the sample cost per image (refreshing a whole set of ``B`` costs what a set that tracks the
district being driven gains over a random set of ``B`` in one step, on the TRAINING journeys).

    python -m selfhelp_env.agents.budget_v3 --preset small --what budget --out results/env/budget_v3_small.json
    python -m selfhelp_env.agents.budget_v3 --preset small --what cost --cache-dir D --out results/env/sample_cost_v3_small.json
    python -m selfhelp_env.agents.budget_v3 --preset small --what plans --out results/env/journeys_v3_small_train_plans.json

``budget``: the repository images of every familiar district kind (the kinds training and held-out
journeys visit), from the world's layouts (nothing is rendered) or the synthetic repository.
``cost``: for every training journey and every step ``t >= 1`` (the images driven at reset are not
a step), the reward metric of step ``t``'s images driven with (a) ``B`` images drawn uniformly from
the repository images of the kind most of them are of (all of them, topped up uniformly from the
rest, when the kind has fewer) and (b) ``B`` images drawn uniformly from the repository; the cost
is the mean of ``100 (a - b)`` over every step of every journey, divided by ``B``. Draws come from
``numpy.random.default_rng([seed, journey])``.
"""

from __future__ import annotations

import argparse
import inspect
import sys
from typing import Any

import numpy as np

from selfhelp_env import ENV_IDS, _config
from selfhelp_env._io import write_json_atomic
from selfhelp_env.agents._cli import script_main
from selfhelp_env.agents.references import tracking_set
from selfhelp_env.scenario import training_seeds

ENV_ID = ENV_IDS["v3"]


def familiar_kind_sizes(preset: str, source: str = "layouts") -> dict[str, int]:
    """``{kind: repository images}`` of every familiar district kind of ``preset``'s repository:
    from the journeys world's layouts (``source="layouts"``, nothing rendered) or the synthetic
    repository (``"synthetic"``)."""
    if source == "synthetic":
        from selfhelp_env.envs._journeys import SYNTHETIC_WORLDS, _synthetic_repository

        kinds = _synthetic_repository(preset)["kinds"]
        n = SYNTHETIC_WORLDS[preset]["n_kinds"]
        familiar = n - max(1, n // 4)
        counts = np.bincount(kinds, minlength=n)
        return {f"kind{k}": int(counts[k]) for k in range(familiar)}
    from selfhelp_env.world import WorldConfig, shard_sizes
    from selfhelp_env.world.imageset import style_table
    from selfhelp_env.world.journeys import shard_layout

    world = WorldConfig.from_preset(preset)
    table = style_table(world)
    kinds = np.concatenate([shard_layout(world, table, s).image_styles for s in range(len(shard_sizes(world)))])
    return {k: int(np.sum(kinds == k)) for k in table.familiar}


def journey_plans(preset: str, seeds: Any = "train") -> dict[str, Any]:
    """The markov journeys' plans from the layouts (nothing rendered): per journey its number of
    district kinds, section lengths and the section at which each kind arrives first."""
    from selfhelp_env.scenario import ScenarioConfig, journey_overrides, resolve_seeds
    from selfhelp_env.world.imageset import style_table
    from selfhelp_env.world.journeys import journey_plan

    seeds = resolve_seeds(seeds, "--seeds")
    world = ScenarioConfig.from_preset(preset, **journey_overrides(preset, "markov")).world
    table = style_table(world)
    per: dict[int, dict[str, Any]] = {}
    for s in seeds:
        p = journey_plan(world, table, s)
        per[int(s)] = {"kinds": len(p.kinds), "sections": len(p.lengths), "lengths": list(p.lengths),
                       "first_section": [p.schedule.index(d) for d in range(len(p.kinds))]}
    second = sorted({v["first_section"][1] for v in per.values()})
    return {"preset": preset, "seeds": list(seeds), "journeys": per,
            "kinds_range": [min(v["kinds"] for v in per.values()), max(v["kinds"] for v in per.values())],
            "second_kind_first_sections": second}


def measure_budget(preset: str, source: str = "layouts") -> dict[str, Any]:
    from selfhelp_env.envs.journey_env import KINDS_PER_BUDGET, kinds_budget_rule

    sizes = familiar_kind_sizes(preset, source)
    held = [v for v in sizes.values() if v > 0]
    return {"preset": preset, "source": source, "kind_sizes": sizes, "median": float(np.median(held)) if held else 0.0,
            "kinds_per_budget": KINDS_PER_BUDGET, "budget": kinds_budget_rule(list(sizes.values())),
            "criterion": " ".join(inspect.cleandoc(kinds_budget_rule.__doc__ or "").split("\n\n")[1].split())}


def measure_cost(preset: str, seeds: Any = "train", source: str = "scenario", cache_dir: Any = None,
                 budget: int | None = None, seed: int = 0, progress: bool = False) -> dict[str, Any]:
    """The sample-cost rule's inputs and its cost per image (module docstring), on training journeys."""
    import gymnasium as gym
    from tqdm import tqdm

    import selfhelp_env  # noqa: F401  (registers the envs)

    seeds = training_seeds(seeds, "seeds", "seeds hold seeds", "the cost is measured on training journeys only")
    kw: dict[str, Any] = {"preset": preset, "source": source, "scenario_seeds": list(seeds), "cache_dir": cache_dir,
                          "sample_cost": 0.0}
    if budget is not None:
        kw["budget"] = budget
    env: Any = gym.make(ENV_ID, **kw).unwrapped  # a SelfHelp env (each version has its own attributes)
    B = int(env.budget)
    per_journey: dict[int, dict[str, float]] = {}
    gains: list[float] = []
    for s in tqdm(seeds, desc="sample cost", unit="journey", disable=not progress):
        env.reset(seed=seed, options={"scenario_seed": int(s)})
        rng = np.random.default_rng([int(seed), int(s)])
        kinds = np.asarray(env.entry.repo_kinds if env.entry.repo_kinds is not None else env.entry.repo_styles).astype(str)
        unit_kinds = env.unit_kinds
        g = []
        for t in range(1, env.n_steps + 1):
            tracked = env.unit_metric(t, tracking_set(kinds, str(unit_kinds[t]), B, rng))
            random = env.unit_metric(t, np.sort(rng.choice(kinds.size, size=B, replace=False)))
            g.append(100.0 * (tracked - random))
        gains.extend(g)
        per_journey[int(s)] = {"mean_gain_points": float(np.mean(g)), "steps": len(g)}
    gain = float(np.mean(gains))
    return {"preset": preset, "source": source, "seeds": list(seeds), "budget": B, "draw_seed": int(seed),
            "per_journey": per_journey, "mean_step_gain_points": gain, "sample_cost": max(0.0, gain / B),
            "criterion": " ".join(inspect.cleandoc(__doc__ or "").split("\n\n")[2].split())}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--preset", default="small", choices=_config.PRESET_NAMES, help="preset (default: small)")
    parser.add_argument("--what", default="budget", choices=("budget", "cost", "plans"),
                        help="which default, or the markov journeys' plans (default: budget)")
    parser.add_argument("--seeds", default="train", help="training journeys for the cost (default: train; other "
                        "seeds are refused)")
    parser.add_argument("--source", default=None, choices=("scenario", "synthetic", "layouts"),
                        help="budget: layouts or synthetic (default: layouts); cost: scenario or synthetic "
                             "(default: scenario)")
    parser.add_argument("--cache-dir", default=None, help="artefact cache (default: $SELFHELP_CACHE or the user cache)")
    parser.add_argument("--out", default=None, help="JSON file to write (default: print only)")


def run(args: argparse.Namespace) -> int:
    out = None if args.out is None else _config.check_output_file("--out", args.out, (".json",))
    if args.what == "plans":
        source = "layouts"
        res = journey_plans(args.preset, args.seeds)
        line = (f"{res['kinds_range'][0]}-{res['kinds_range'][1]} kinds per journey; the second kind first at sections "
                f"{res['second_kind_first_sections']}")
    elif args.what == "budget":
        source = _config.check_choice("--source", args.source or "layouts", ("layouts", "synthetic"))
        res = measure_budget(args.preset, source)
        line = f"B = {res['budget']} (median familiar-kind images {res['median']:.1f})"
    else:
        source = _config.check_choice("--source", args.source or "scenario", ("scenario", "synthetic"))
        if source == "scenario":
            _config.check_cache_dir("--cache-dir", args.cache_dir)
        res = measure_cost(args.preset, args.seeds, source, args.cache_dir, progress=True)
        line = (f"sample cost {res['sample_cost']:.5f} points per image (step gain {res['mean_step_gain_points']:.3f} "
                f"points over B = {res['budget']})")
    res["command"] = "python -m selfhelp_env.agents.budget_v3 " + " ".join(sys.argv[1:])
    if out is not None:
        write_json_atomic(out, res)
    print(f"{source}/{args.preset}: {line}{'' if out is None else f'; wrote {out}'}")
    return 0


def main(argv: list[str] | None = None) -> int:
    return script_main(__doc__, add_arguments, run, argv)


if __name__ == "__main__":
    raise SystemExit(main())
