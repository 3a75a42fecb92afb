"""Measure an environment's default budget and sample cost by their rules, fixed before they were
measured, on the TRAINING scenarios or journeys (``--env``, default the current env,
``selfhelp_env.CURRENT_ENV``). Each result file records the command that wrote it (``command``).

    python -m selfhelp_env.agents.budget --what budget --preset small --out results/env/budget_v3_small_layouts.json
    python -m selfhelp_env.agents.budget --what cost --preset small --cache-dir D --out results/env/sample_cost_v3_small.json
    python -m selfhelp_env.agents.budget --what plans --preset small --out results/env/journeys_v3_small_train_plans.json
    python -m selfhelp_env.agents.budget --env v2 --preset small --seeds train --out results/env/budget_v2_small.json
    python -m selfhelp_env.agents.budget --env v1 --preset small --seeds 0-7 --out results/env/budget_small.json

**SamplingSet-v3** (``journey_env.BUDGETS["markov"]``, ``journey_env.SAMPLE_COSTS``); the budget
``B`` is :func:`~selfhelp_env.envs.journey_env.kinds_budget_rule` of:

``budget``: the repository images of every familiar district kind (the kinds training and held-out
journeys visit), from the world's layouts (nothing is rendered) or the synthetic repository.
``cost``: for every training journey and every step ``t >= 1`` (the images driven at reset are not
a step), the reward metric of step ``t``'s images driven with (a) ``B`` images drawn uniformly from
the repository images of the kind most of them are of (all of them, topped up uniformly from the
rest, when the kind has fewer) and (b) ``B`` images drawn uniformly from the repository; the cost
is the mean of ``100 (a - b)`` over every step of every journey, divided by ``B``. Draws come from
``numpy.random.default_rng([seed, journey])``.

``plans``: the markov journeys' plans (their kinds, section lengths and when each kind arrives).

**SamplingSet-v2** (``journey_env.BUDGETS["recurring"]``): for every training journey the number of
repository images of its own district kinds (``len(PoolEntry.oracle_indices())``); ``B`` is their
median, rounded, clipped to 5-10 % of the repository
(:func:`~selfhelp_env.envs.journey_env.budget_rule`). The pool must be built (``selfhelp build``),
or ``--source layouts`` reads the world's layouts.

**SamplingSet-v1** (``envs.legacy.sampling_set_v1.BUDGETS`` and ``SAMPLE_COSTS``): the budget is an on-board
memory that holds enough images for the paper's policy to get most of what the whole repository can
give. For every training scenario and reset seed, run the paper policy WITHOUT a budget and record
the sampling-set size and the whole-route tolerant average precision after each cycle; ``AP_0`` is
the initial (one-image) value and ``AP_repo`` the value of the whole repository as the sampling
set. The run's size ``S90`` is the first size whose AP reaches ``AP_0 + 0.9 (AP_repo - AP_0)``, or
the run's final size if it never does (then the budget does not bind that run's paper policy). The
budget is the median ``S90`` over all runs, rounded up to a multiple of 5. The cost per added
image: run the paper policy again UNDER that budget without cost; the cost is half the median, over
runs, of its episode gain of tolerant AP per image added, ``0.5 * gain / added``. So the paper
policy pays about half of what it gains: adding images is worth it, but not blindly.

Held-out seeds are refused. The measurements run policies or read the training pools, so they live
with the agents, above the environments.
"""

from __future__ import annotations

import argparse
import inspect
import math
from typing import Any

import numpy as np

from selfhelp_env import CURRENT_ENV, ENV_IDS, _config
from selfhelp_env._io import write_json_atomic
from selfhelp_env._progress import progress_bar
from selfhelp_env.agents._cli import script_main
from selfhelp_env.scenario import SPLITS, resolve_seeds, training_seeds

#: the ``--env`` choices and, per env, what ``--what`` may measure (the first is the default)
WHAT = {"v1": ("budget",), "v2": ("budget",), "v3": ("budget", "cost", "plans")}
#: the ``--source`` choices per env and measurement (the first is the default)
SOURCES = {("v1", "budget"): ("scenario", "synthetic"), ("v2", "budget"): ("scenario", "synthetic", "layouts"),
           ("v3", "budget"): ("layouts", "synthetic"), ("v3", "cost"): ("scenario", "synthetic"),
           ("v3", "plans"): ("layouts",)}

# ----------------------------------------------------------------------------------------------
# SamplingSet-v1: the paper policy's S90 and its gain per image

V1_FRACTION = 0.9
V1_COST_SHARE = 0.5
V1_CRITERION = (
    "median over training scenarios x reset seeds of S90 = the first sampling-set size at which the "
    "unbounded paper policy's whole-route tolerant AP reaches AP_0 + 0.9 (AP_repo - AP_0) (its final "
    "size if never), rounded up to a multiple of 5; sample_cost = 0.5 x the median over runs of the paper "
    "policy's episode gain per image added under that budget"
)


def measure_budget_v1(preset: str, seeds: Any = "train", episodes: int = 2, source: str = "scenario",
                      cache_dir: Any = None, progress: bool = False) -> dict[str, Any]:
    """SamplingSet-v1's budget and cost by the criterion of the module docstring; returns every
    run's numbers and both values."""
    import gymnasium as gym

    import selfhelp_env  # noqa: F401  (registers the environments)
    from selfhelp_env.agents.policies import PaperPolicy

    seeds = resolve_seeds(seeds)
    leaked = sorted(set(seeds) & set(SPLITS["heldout"]))
    if leaked:
        raise ValueError(f"seeds hold held-out seeds {leaked}; the budget is measured on training seeds only")
    _config.check_int("episodes", episodes, 1)
    env = gym.make(ENV_IDS["v1"], preset=preset, scenario_seeds=list(seeds), budget=None,
                   sample_cost=0.0, source=source, cache_dir=cache_dir)
    u: Any = env.unwrapped  # a SelfHelp env (each version has its own attributes)
    policy = PaperPolicy(env)
    key = "tolerant_average_precision"
    runs = []
    it = [(s, e) for s in seeds for e in range(episodes)]
    for s, e in progress_bar(it, progress, desc="budget", unit="episode"):
        obs, info = env.reset(seed=e, options={"scenario_seed": int(s)})
        repo = u.evolution.evaluate_sampling_set(np.arange(u.backend.n_repository)).summary()[key]
        sizes, aps = [info["sampling_set_size"]], [info[key]]
        done = False
        while not done:
            obs, _, done, _, info = env.step(policy.predict(obs)[0])
            sizes.append(info["sampling_set_size"])
            aps.append(info[key])
        target = aps[0] + V1_FRACTION * (repo - aps[0])
        hit = [i for i, a in enumerate(aps) if a >= target] if repo > aps[0] else [0]
        s90 = sizes[hit[0]] if hit else sizes[-1]
        runs.append({"scenario_seed": int(s), "reset_seed": e, "ap_initial": aps[0], "ap_repository": float(repo),
                     "ap_final": aps[-1], "sizes": sizes, "ap": aps, "s90": int(s90), "reached": bool(hit),
                     "final_size": sizes[-1]})
    env.close()
    s90s = np.array([r["s90"] for r in runs], dtype=float)
    budget = int(5 * math.ceil(float(np.median(s90s)) / 5))
    benv = gym.make(ENV_IDS["v1"], preset=preset, scenario_seeds=list(seeds), budget=budget,
                    sample_cost=0.0, source=source, cache_dir=cache_dir)
    per_image = []
    for s, e in it:
        obs, info = benv.reset(seed=e, options={"scenario_seed": int(s)})
        ap0, added, done = info[key], 0, False
        while not done:
            obs, _, done, _, info = benv.step(policy.predict(obs)[0])
            added += info["n_added"]
        per_image.append((info[key] - ap0) / max(added, 1))
    benv.close()
    cost = V1_COST_SHARE * float(np.median(per_image))
    return {
        "preset": preset, "source": source, "seeds": list(seeds), "episodes": episodes, "criterion": V1_CRITERION,
        "budget": budget, "median_s90": float(np.median(s90s)),
        "sample_cost": max(cost, 0.0), "budgeted_gain_per_image": [float(g) for g in per_image],
        "median_final_size": float(np.median([r["final_size"] for r in runs])),
        "reached_fraction": float(np.mean([r["reached"] for r in runs])),
        "n_repository": int(u.backend.n_repository), "paper_action": u.paper_action().tolist(), "runs": runs,
    }


# ----------------------------------------------------------------------------------------------
# the journey envs: the journeys world's layouts, v2's budget rule, v3's budget and cost rules


def layout_kinds(preset: str) -> tuple[np.ndarray, Any, Any]:
    """``(kind of every repository image, world config, style table)`` of the journeys world of
    ``preset``, from the shards' layouts alone (nothing is rendered)."""
    from selfhelp_env.world import WorldConfig, shard_sizes
    from selfhelp_env.world.imageset import style_table
    from selfhelp_env.world.journeys import shard_layout

    world = WorldConfig.from_preset(preset)
    table = style_table(world)
    kinds = np.concatenate([shard_layout(world, table, s).image_styles for s in range(len(shard_sizes(world)))])
    return kinds, world, table


def layout_oracle_sizes(preset: str, seeds: tuple[int, ...]) -> tuple[dict[int, int], int]:
    """``({seed: repository images of the journey's own kinds}, repository size)`` of the journeys
    world from its layouts alone (the shards' camera poses and kinds, the journeys' plans): the
    numbers the built pool entries give, without rendering anything."""
    from selfhelp_env.envs.journey_env import oracle_sizes
    from selfhelp_env.world.journeys import journey_plan

    kinds, world, table = layout_kinds(preset)
    sizes = oracle_sizes(kinds, [journey_plan(world, table, s).kinds for s in seeds])
    return dict(zip(seeds, sizes, strict=True)), int(kinds.size)


def _rule_criterion(rule: Any) -> str:
    """The criterion a rule's docstring states (its second paragraph), on one line."""
    return " ".join(inspect.cleandoc(rule.__doc__ or "").split("\n\n")[1].split())


def measure_budget_v2(preset: str, seeds: Any = "train", source: str = "scenario", cache_dir: Any = None
                      ) -> dict[str, Any]:
    """SamplingSet-v2's rule inputs and its ``B`` on the journeys ``seeds`` (training seeds only);
    ``source`` ``"layouts"`` reads them from the world's layouts without a built pool."""
    from selfhelp_env.envs._journeys import load_journeys
    from selfhelp_env.envs.journey_env import BUDGET_SHARE, budget_rule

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
            "criterion": _rule_criterion(budget_rule)}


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
    kinds, _, table = layout_kinds(preset)
    return {k: int(np.sum(kinds == k)) for k in table.familiar}


def journey_plans_v3(preset: str, seeds: Any = "train") -> dict[str, Any]:
    """The markov journeys' plans from the layouts (nothing rendered): per journey its number of
    district kinds, section lengths and the section at which each kind arrives first."""
    from selfhelp_env.scenario import ScenarioConfig, journey_overrides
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


def measure_budget_v3(preset: str, source: str = "layouts") -> dict[str, Any]:
    """SamplingSet-v3's rule inputs and its ``B`` (:func:`~selfhelp_env.envs.journey_env.kinds_budget_rule`)."""
    from selfhelp_env.envs.journey_env import KINDS_PER_BUDGET, kinds_budget_rule

    sizes = familiar_kind_sizes(preset, source)
    held = [v for v in sizes.values() if v > 0]
    return {"preset": preset, "source": source, "kind_sizes": sizes, "median": float(np.median(held)) if held else 0.0,
            "kinds_per_budget": KINDS_PER_BUDGET, "budget": kinds_budget_rule(list(sizes.values())),
            "criterion": _rule_criterion(kinds_budget_rule)}


#: the rules of SamplingSet-v3's budget and sample cost (their paragraph of the module docstring), on one line
V3_COST_CRITERION = next(" ".join(p.split()) for p in inspect.cleandoc(__doc__ or "").split("\n\n")
                         if p.startswith("``budget``:"))


def measure_cost_v3(preset: str, seeds: Any = "train", source: str = "scenario", cache_dir: Any = None,
                    budget: int | None = None, seed: int = 0, progress: bool = False) -> dict[str, Any]:
    """SamplingSet-v3's sample-cost rule inputs and its cost per image (module docstring), on training journeys."""
    import gymnasium as gym

    import selfhelp_env  # noqa: F401  (registers the envs)
    from selfhelp_env.agents.references import tracking_set

    seeds = training_seeds(seeds, "seeds", "seeds hold seeds", "the cost is measured on training journeys only")
    kw: dict[str, Any] = {"preset": preset, "source": source, "scenario_seeds": list(seeds), "cache_dir": cache_dir,
                          "sample_cost": 0.0}
    if budget is not None:
        kw["budget"] = budget
    env: Any = gym.make(ENV_IDS["v3"], **kw).unwrapped  # a SelfHelp env (each version has its own attributes)
    B = int(env.budget)
    per_journey: dict[int, dict[str, float]] = {}
    gains: list[float] = []
    for s in progress_bar(seeds, progress, desc="sample cost", unit="journey"):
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
            "criterion": V3_COST_CRITERION}


# ----------------------------------------------------------------------------------------------
# the command


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--env", default=CURRENT_ENV, choices=tuple(WHAT),
                        help=f"SamplingSet version whose defaults are measured (default {CURRENT_ENV})")
    parser.add_argument("--what", default="budget", choices=("budget", "cost", "plans"),
                        help="v3: the budget, the sample cost, or the markov journeys' plans; v1 measures budget and "
                             "cost together, v2 the budget (default budget)")
    parser.add_argument("--preset", default="small", choices=_config.PRESET_NAMES, help="preset (default small)")
    parser.add_argument("--seeds", default="train",
                        help="training scenarios or journeys (default train; held-out seeds are refused)")
    parser.add_argument("--episodes", type=int, default=2,
                        help="v1: episodes (reset seeds 0..E-1) per training scenario (default 2)")
    parser.add_argument("--source", default=None, choices=("scenario", "synthetic", "layouts"),
                        help="where the measurement reads the world (default: v1, v2 and v3's cost scenario; "
                             "v3's budget and plans layouts, the journeys world's layouts, nothing rendered)")
    parser.add_argument("--cache-dir", default=None,
                        help="artefact cache (default: $SELFHELP_CACHE or the user cache)")
    parser.add_argument("--out", default=None, help="JSON file to write (default: none, print only)")


def _command(args: argparse.Namespace) -> str:
    """The command that measures ``args`` again (every option given or defaulted, by its flag)."""
    skip = {"episodes"} if args.env != "v1" else set()
    skip |= {"what"} if args.env != "v3" else set()
    parts = [f"--{k.replace('_', '-')} {v}" for k, v in vars(args).items()
             if v is not None and not callable(v) and k not in skip]
    return "python -m selfhelp_env.agents.budget " + " ".join(parts)


def run(args: argparse.Namespace) -> int:
    what = _config.check_choice("--what", args.what, WHAT[args.env])
    source = _config.check_choice("--source", args.source or SOURCES[args.env, what][0], SOURCES[args.env, what])
    args.source = source
    episodes = _config.check_int("--episodes", args.episodes, 1)
    out = None if args.out is None else _config.check_output_file("--out", args.out, (".json",))
    if source == "scenario":
        _config.check_cache_dir("--cache-dir", args.cache_dir)
    if args.env == "v1":
        res = measure_budget_v1(args.preset, args.seeds, episodes, source, args.cache_dir, progress=True)
        line = (f"budget {res['budget']}, sample_cost {res['sample_cost']:.3g} (median S90 {res['median_s90']:.0f}, "
                f"median unbounded final size {res['median_final_size']:.0f} of {res['n_repository']}, target reached "
                f"in {100 * res['reached_fraction']:.0f} % of runs)")
    elif args.env == "v2":
        res = measure_budget_v2(args.preset, args.seeds, source, args.cache_dir)
        line = f"B = {res['budget']} (median journey-kind images {res['median']:.1f} of {res['n_repository']})"
    elif what == "plans":
        res = journey_plans_v3(args.preset, args.seeds)
        line = (f"{res['kinds_range'][0]}-{res['kinds_range'][1]} kinds per journey; the second kind first at sections "
                f"{res['second_kind_first_sections']}")
    elif what == "budget":
        res = measure_budget_v3(args.preset, source)
        line = f"B = {res['budget']} (median familiar-kind images {res['median']:.1f})"
    else:
        res = measure_cost_v3(args.preset, args.seeds, source, args.cache_dir, progress=True)
        line = (f"sample cost {res['sample_cost']:.5f} points per image (step gain {res['mean_step_gain_points']:.3f} "
                f"points over B = {res['budget']})")
    res["command"] = _command(args)
    if out is not None:
        write_json_atomic(out, res)
    print(f"{args.env} {source}/{args.preset}: {line}{'' if out is None else f'; wrote {out}'}")
    return 0


def main(argv: list[str] | None = None) -> int:
    return script_main(__doc__, add_arguments, run, argv)


if __name__ == "__main__":
    raise SystemExit(main())
