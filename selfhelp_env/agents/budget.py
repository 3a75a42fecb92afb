"""Measure the default sampling-set budget of ``SamplingSet-v1`` (``BUDGETS``) on the training pool.

    python -m selfhelp_env.agents.budget --preset small --seeds train --out results/env/budget_small.json

Criterion (fixed before the numbers were looked at): the budget is an on-board memory that holds
enough images for the paper's policy to get most of what the whole repository can give. For every
training scenario and reset seed, run the paper policy WITHOUT a budget and record the sampling-set
size and the whole-route tolerant average precision after each cycle; ``AP_0`` is the initial
(one-image) value and ``AP_repo`` the value of the whole repository as the sampling set. The run's
size ``S90`` is the first size whose AP reaches ``AP_0 + 0.9 (AP_repo - AP_0)``, or the run's final
size if it never does (then the budget does not bind that run's paper policy). The budget is the
median ``S90`` over all runs, rounded up to a multiple of 5.

The default cost per added image follows (criterion fixed with the budget's): run the paper policy
again UNDER that budget without cost; the cost is half the median, over runs, of its episode gain
of tolerant AP per image added, ``0.5 * gain / added``. So the paper policy pays about half of
what it gains: adding images is worth it, but not blindly (under a budget the fixed rule evicts,
and re-drawn images are paid again). Held-out seeds are refused.

The measured values are ``BUDGETS``, ``SAMPLE_COSTS`` and ``BUDGET_MEASUREMENT`` of
:mod:`selfhelp_env.envs.sampling_set_v1`; the measurement runs the paper's policy, so it lives with
the agents, above the environments.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

import gymnasium as gym
import numpy as np

import selfhelp_env  # noqa: F401  (registers the environments)
from selfhelp_env import _config
from selfhelp_env._io import write_json_atomic
from selfhelp_env._progress import progress_bar
from selfhelp_env.agents._cli import add_measurement_arguments, check_measurement_args, script_main
from selfhelp_env.agents.policies import PaperPolicy
from selfhelp_env.scenario import SPLITS, resolve_seeds

FRACTION = 0.9
CRITERION = (
    "median over training scenarios x reset seeds of S90 = the first sampling-set size at which the "
    "unbounded paper policy's whole-route tolerant AP reaches AP_0 + 0.9 (AP_repo - AP_0) (its final "
    "size if never), rounded up to a multiple of 5; sample_cost = 0.5 x the median over runs of the paper "
    "policy's episode gain per image added under that budget"
)
COST_SHARE = 0.5


def measure_budget(preset: str, seeds: Any = "train", episodes: int = 2, source: str = "scenario",
                   cache_dir: Any = None, progress: bool = False) -> dict[str, Any]:
    """Run the criterion of the module docstring; returns every run's numbers and the budget."""
    seeds = resolve_seeds(seeds)
    leaked = sorted(set(seeds) & set(SPLITS["heldout"]))
    if leaked:
        raise ValueError(f"seeds hold held-out seeds {leaked}; the budget is measured on training seeds only")
    _config.check_int("episodes", episodes, 1)
    env = gym.make("SelfHelp/SamplingSet-v1", preset=preset, scenario_seeds=list(seeds), budget=None,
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
        target = aps[0] + FRACTION * (repo - aps[0])
        hit = [i for i, a in enumerate(aps) if a >= target] if repo > aps[0] else [0]
        s90 = sizes[hit[0]] if hit else sizes[-1]
        runs.append({"scenario_seed": int(s), "reset_seed": e, "ap_initial": aps[0], "ap_repository": float(repo),
                     "ap_final": aps[-1], "sizes": sizes, "ap": aps, "s90": int(s90), "reached": bool(hit),
                     "final_size": sizes[-1]})
    env.close()
    s90 = np.array([r["s90"] for r in runs], dtype=float)
    budget = int(5 * math.ceil(float(np.median(s90)) / 5))
    benv = gym.make("SelfHelp/SamplingSet-v1", preset=preset, scenario_seeds=list(seeds), budget=budget,
                    sample_cost=0.0, source=source, cache_dir=cache_dir)
    per_image = []
    for s, e in [(s, e) for s in seeds for e in range(episodes)]:
        obs, info = benv.reset(seed=e, options={"scenario_seed": int(s)})
        ap0, added, done = info[key], 0, False
        while not done:
            obs, _, done, _, info = benv.step(policy.predict(obs)[0])
            added += info["n_added"]
        per_image.append((info[key] - ap0) / max(added, 1))
    benv.close()
    cost = COST_SHARE * float(np.median(per_image))
    return {
        "preset": preset, "source": source, "seeds": list(seeds), "episodes": episodes, "criterion": CRITERION,
        "budget": budget, "median_s90": float(np.median(s90)),
        "sample_cost": max(cost, 0.0), "budgeted_gain_per_image": [float(g) for g in per_image],
        "median_final_size": float(np.median([r["final_size"] for r in runs])),
        "reached_fraction": float(np.mean([r["reached"] for r in runs])),
        "n_repository": int(u.backend.n_repository), "paper_action": u.paper_action().tolist(), "runs": runs,
    }


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_measurement_arguments(parser, "episodes (reset seeds 0..E-1) per training scenario")


def run(args: argparse.Namespace) -> int:
    out = check_measurement_args(args)
    res = measure_budget(args.preset, args.seeds, args.episodes, args.source, args.cache_dir, progress=True)
    write_json_atomic(out, res)
    print(f"budget {res['budget']}, sample_cost {res['sample_cost']:.3g} (median S90 {res['median_s90']:.0f}, median unbounded final size "
          f"{res['median_final_size']:.0f} of {res['n_repository']}, target reached in "
          f"{100 * res['reached_fraction']:.0f} % of runs); wrote {out}")
    return 0


def main(argv: list[str] | None = None) -> int:
    return script_main(__doc__, add_arguments, run, argv)


if __name__ == "__main__":
    sys.exit(main())
