"""The ``SamplingSet-v2`` leaderboard end to end: tune the references, read the step counts off
pilot learning curves, train every algorithm x seed, compare on the held-out splits.

    python -m selfhelp_env.agents.leaderboard_v2 --preset small --cache-dir CACHE \\
        --work WORK --out results/agents/compare_v2_small --workers 2 [--estimate]

Stages, each skipped when its result is in ``--work`` and was made with the same settings (so a
killed run restarts where it stopped):

1. **check**: every argument; the pools of the training journeys and of the compared splits must be
   built (a missing one is an error naming the ``selfhelp build`` command); a probe times the env
   on a training journey and the plan is printed with its estimated time (``--estimate`` stops
   here).
2. **tune**: the best constant and the best schedule on the TRAINING journeys
   (:func:`~selfhelp_env.agents.references.tune_constant`, :func:`~selfhelp_env.agents.references.tune_schedule`;
   ``<work>/best_constant.json``, ``best_schedule.json``).
3. **pilot**: each algorithm trained with ``--pilot-seeds`` for ``--pilot-timesteps`` steps with a
   learning curve (``<work>/pilot/``); its step count by the rule of
   :func:`selfhelp_env.agents.curves.step_counts` (``<work>/pilot_curves.json``).
4. **train**: every algorithm x ``--seeds`` at its step count, with learning curves and TensorBoard
   logs (``<work>/models/``, ``<work>/models/tb/``, ``<work>/learning_curves.json``).
5. **compare**: :func:`selfhelp_env.agents.compare.journeys.run_comparison` on ``--splits`` (finished
   episodes kept in ``<work>/episodes/``), writing ``<out>/compare.json`` (with a ``leaderboard``
   key: the command, the step counts, the stage times), ``compare.md``, the plots, and copies of the
   tuned references and of both learning-curve summaries.

Training runs and episodes run ``--workers`` at a time in spawned processes; tuning runs here.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import shlex
import shutil
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from selfhelp_env import _config
from selfhelp_env._io import write_json_atomic
from selfhelp_env._workers import run_tasks
from selfhelp_env.agents import curves, references
from selfhelp_env.agents._cli import parse_timesteps, script_main
from selfhelp_env.agents.compare import journeys as comparison
from selfhelp_env.agents.policies import TUNING_RESET_SEED
from selfhelp_env.agents.train import (
    ALGOS_V2,
    ALL_ALGOS,
    ENV_ID_V2,
    HYPERPARAMS,
    check_training_pool,
    model_stem,
    resolved_setting,
    train,
)
from selfhelp_env.envs._journeys import MissingPoolError
from selfhelp_env.scenario import resolve_seeds

#: the pilot's training steps per algorithm (the step counts are read off these curves)
PILOT_TIMESTEPS = {"ppo": 40_000, "a2c": 40_000, "maskable_ppo": 15_000, "recurrent_ppo": 30_000}
#: seconds per training step beyond the env's step (the learner's share), until the pilot measures
#: them: SB3 2.9 on one CPU thread, synthetic small, a shared 2-core machine
LEARN_S = {"ppo": 0.0066, "a2c": 0.0066, "maskable_ppo": 0.026, "recurrent_ppo": 0.020}
#: seconds per action of a learnt model in an evaluation episode (beyond the env's step)
PREDICT_S = 0.002
STAGES = ("tune", "pilot", "train", "compare")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    g = parser.add_argument_group("environment (the leaderboard is at the env's defaults)")
    g.add_argument("--preset", default="small", choices=_config.PRESET_NAMES, help="sizes (default small)")
    g.add_argument("--source", default="scenario", choices=("scenario", "synthetic"),
                   help="the built journeys or synthetic arrays (default scenario)")
    g.add_argument("--cache-dir", default=None, help="the cache holding the pools (default: $SELFHELP_CACHE, ...)")
    g.add_argument("--n-steps", type=int, default=None,
                   help="steps per episode (default: the env's); for smoke runs only: the result is then not at the defaults")
    parser.add_argument("--work", required=True, help="folder of the stages' results (a restart reads them back)")
    parser.add_argument("--out", required=True, help="folder for compare.json, compare.md, the plots and summaries")
    parser.add_argument("--train-pool", default="train", help="training journeys (default: the train split)")
    parser.add_argument("--splits", nargs="+", default=list(comparison.DEFAULT_SPLITS), metavar="SPLIT[=SEEDS]",
                        help="held-out splits compared, each reported on its own (default: heldout unseen)")
    parser.add_argument("--algo", nargs="+", default=list(ALGOS_V2), choices=ALL_ALGOS,
                        help=f"algorithms trained and compared (default {' '.join(ALGOS_V2)})")
    parser.add_argument("--seeds", default="0-4", help="training seeds of the compared models (default 0-4)")
    parser.add_argument("--pilot-seeds", default="0", help="training seeds of the pilot runs (default 0)")
    parser.add_argument("--pilot-timesteps", nargs="+", default=None, metavar="N|ALGO=N",
                        help="pilot steps: one count or one per algorithm (default: "
                             + " ".join(f"{a}={n}" for a, n in PILOT_TIMESTEPS.items() if a in ALGOS_V2) + ")")
    parser.add_argument("--pilot-evals", type=int, default=20, help="evaluations along a pilot curve (default 20)")
    parser.add_argument("--final-evals", type=int, default=10, help="evaluations along a final curve (default 10)")
    parser.add_argument("--eval-episodes", type=int, default=8, help="training episodes per evaluation (default 8)")
    parser.add_argument("--step-multiple", type=int, default=curves.STEP_MULTIPLE,
                        help=f"step counts are rounded up to a multiple of this (default {curves.STEP_MULTIPLE})")
    parser.add_argument("--tuning-episodes", type=int, default=2, help="episodes per training journey in tuning (default 2)")
    parser.add_argument("--schedule-passes", type=int, default=2, help="coordinate-ascent passes of the schedule (default 2)")
    parser.add_argument("--episodes", type=int, default=comparison.MIN_EPISODES, help=f"episodes per compared journey (default {comparison.MIN_EPISODES})")
    parser.add_argument("--random-runs", type=int, default=5, help="policy seeds of the random agent (default 5)")
    parser.add_argument("--reps", type=int, default=2000, help="bootstrap replications (default 2000)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the bootstrap (default 0)")
    parser.add_argument("--workers", type=int, default=2, help="spawned processes for training and episodes (default 2)")
    parser.add_argument("--estimate", action="store_true", help="print the plan and its estimated time, then stop")


def check_args(args: argparse.Namespace) -> dict[str, Any]:
    """Every argument, checked before any work: the resolved plan."""
    c: dict[str, Any] = {}
    if args.source == "scenario":
        _config.check_cache_dir("--cache-dir", args.cache_dir)
    kw: dict[str, Any] = {"preset": args.preset, "action_mode": "counts", "source": args.source,
                          "cache_dir": args.cache_dir}
    if args.n_steps is not None:
        kw["n_steps"] = _config.check_int("--n-steps", args.n_steps, 1)
    from selfhelp_env.envs.journey_env import VERSION_KWARGS, JourneyEnv

    JourneyEnv.check_arguments(**{**VERSION_KWARGS[ENV_ID_V2], **kw, "scenario_seeds": [0]})
    c["env_kwargs"] = kw
    try:
        c["train_pool"] = list(check_training_pool(args.train_pool))
    except ValueError as exc:
        raise ValueError(f"--train-pool: {exc}") from None
    c["splits"] = comparison.resolve_splits(args.splits)
    for flag, spec in (("--seeds", args.seeds), ("--pilot-seeds", args.pilot_seeds)):
        try:
            c[flag[2:].replace("-", "_")] = list(resolve_seeds(spec, flag))
        except ValueError as exc:
            raise ValueError(f"{flag}: {exc}") from None
    c["algos"] = list(dict.fromkeys(args.algo))
    items = args.pilot_timesteps or [f"{a}={PILOT_TIMESTEPS[a]}" for a in c["algos"]]
    c["pilot_timesteps"] = parse_timesteps(items, c["algos"], "--pilot-timesteps")
    for name, lo in (("pilot_evals", 1), ("final_evals", 1), ("eval_episodes", 1), ("step_multiple", 1),
                     ("tuning_episodes", 1), ("schedule_passes", 1), ("episodes", 1), ("random_runs", 1),
                     ("reps", 100), ("seed", 0), ("workers", 1)):
        c[name] = _config.check_int("--" + name.replace("_", "-"), getattr(args, name), lo)
    c["work"] = _config.check_output_dir("--work", args.work)
    c["out"] = _config.check_output_dir("--out", args.out)
    return c


def command_line(args: argparse.Namespace) -> str:
    """The command that runs this leaderboard with every option spelled out."""
    parts = ["python", "-m", "selfhelp_env.agents.leaderboard_v2"]
    for k, v in sorted(vars(args).items()):
        if callable(v) or k == "estimate" or v is None:
            continue
        flag = "--" + k.replace("_", "-")
        parts += [flag, *map(str, v)] if isinstance(v, list) else [flag, str(v)]
    return " ".join(shlex.quote(p) for p in parts)


# ----------------------------------------------------------------------------------------------
# the env probe and the estimate


def preflight(c: Mapping[str, Any]) -> dict[str, Any]:
    """Check that every pool is there (a ``ValueError`` naming the build command if not), resolve
    the env's settings and time, on the first training journey, a step of random actions and a
    lookahead step of a spread of the grid's actions."""
    kw = c["env_kwargs"]
    every = list(c["train_pool"]) + [s for v in c["splits"].values() for s in v]
    try:
        probe = gym.make(ENV_ID_V2, **{**kw, "scenario_seeds": every})
    except MissingPoolError as exc:
        raise ValueError(str(exc)) from None
    resolved = resolved_setting(probe)
    probe.close()
    env = gym.make(ENV_ID_V2, **{**kw, "scenario_seeds": c["train_pool"][:1]})
    u: Any = env.unwrapped  # a SelfHelp env (each version has its own attributes)
    rng = np.random.default_rng(0)
    env.reset(seed=TUNING_RESET_SEED)
    env.step(u.paper_action())  # compiles what the first step compiles
    t, n = time.perf_counter(), 0
    for e in range(2):
        env.reset(seed=TUNING_RESET_SEED + e)
        done = False
        while not done:
            done = env.step(rng.integers(0, u.action_space.nvec))[2]
            n += 1
    step_s = (time.perf_counter() - t) / n
    grid = references.action_grid(env)
    env.reset(seed=TUNING_RESET_SEED)
    sample = grid[:: max(1, len(grid) // 6)]  # a spread of the grid: cheap to dear actions
    t = time.perf_counter()
    for a in sample:
        u.lookahead([np.asarray(a)] * u.steps_left)
    look_s = (time.perf_counter() - t) / (len(sample) * u.n_steps)
    sizes = {"n_candidates": u.n_candidates, "n_drop_slots": u.n_drop_slots, "tau_levels": len(u.tau_factors)}
    env.close()
    return {"resolved": resolved, "grid": len(grid), "step_s": step_s, "look_s": look_s, **sizes}


def _makespan(durations: Sequence[float], workers: int) -> float:
    """Wall time of tasks of ``durations`` on ``workers`` (longest first, each to the freest worker)."""
    free = [0.0] * max(1, workers)
    for d in sorted(durations, reverse=True):
        free[int(np.argmin(free))] += d
    return max(free)


def _train_s(algo: str, steps: int, evals: int, c: Mapping[str, Any], p: Mapping[str, Any],
             rates: Mapping[str, float]) -> float:
    """Seconds of one training run: steps x (env step + the learner's share) plus its evaluations."""
    n = p["resolved"]["n_steps"]
    per = rates.get(algo, p["step_s"] + LEARN_S[algo])
    return steps * per + evals * c["eval_episodes"] * n * (p["step_s"] + PREDICT_S)


def episode_seconds(p: Mapping[str, Any]) -> dict[str, float]:
    """Seconds of one evaluation episode of each kind of run, from the probe's step and lookahead times."""
    n, g, s, look = p["resolved"]["n_steps"], p["grid"], p["step_s"], p["look_s"]
    tri = n * (n + 1) / 2
    return {
        "grid_oracle": (g + 2) * tri * look + n * s,  # every plan (grid, constant, schedule) to the end, each step
        "receding": g * sum(min(3, n - t) for t in range(n)) * look + n * s,
        "greedy": n * (2 + p["n_candidates"] + p["n_drop_slots"] + 3 + p["tau_levels"]) * look + n * s,
        "reference": n * s, "model": n * (s + PREDICT_S),
    }


def estimate(c: Mapping[str, Any], p: Mapping[str, Any], counts: Mapping[str, int] | None = None,
             rates: Mapping[str, float] | None = None) -> dict[str, float]:
    """Seconds per stage (see the module docstring) on ``c["workers"]`` workers; the final step
    counts are ``counts`` when known, else the rule's bound (1.25 x the pilot's)."""
    rates = rates or {}
    n, g, look, s = p["resolved"]["n_steps"], p["grid"], p["look_s"], p["step_s"]
    tri = n * (n + 1) / 2
    m = len(c["train_pool"]) * c["tuning_episodes"]
    tune = g * m * n * look + c["schedule_passes"] * ((g + 1) * m * tri * look + m * n * s)
    pilot = [_train_s(a, c["pilot_timesteps"][a], c["pilot_evals"], c, p, rates) for a in c["algos"]
             for _ in c["pilot_seeds"]]
    counts = counts or {a: int(np.ceil(curves.STEP_FACTOR * c["pilot_timesteps"][a])) for a in c["algos"]}
    final = [_train_s(a, counts[a], c["final_evals"], c, p, rates) for a in c["algos"] for _ in c["seeds"]]
    ep = episode_seconds(p)
    per_journey = [ep[k] * c["episodes"] for k in ("grid_oracle", "receding", "greedy")]
    per_journey += [ep["reference"] * c["episodes"]] * (4 + c["random_runs"])
    per_journey += [ep["model"] * c["episodes"]] * (len(c["algos"]) * len(c["seeds"]))
    journeys = sum(len(v) for v in c["splits"].values())
    return {"tune": tune, "pilot": _makespan(pilot, c["workers"]), "train": _makespan(final, c["workers"]),
            "compare": _makespan(per_journey * journeys, c["workers"])}


def _hms(seconds: float) -> str:
    s = int(round(seconds))
    return f"{s // 3600}h{s % 3600 // 60:02d}m{s % 60:02d}s"


# ----------------------------------------------------------------------------------------------
# stages


def _key(obj: Any) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _stages_file(work: Path) -> Path:
    return work / "stages.json"


def _done(work: Path, name: str, key: str) -> bool:
    try:
        return json.loads(_stages_file(work).read_text()).get(name, {}).get("key") == key
    except (OSError, ValueError, AttributeError):
        return False


def _mark(work: Path, name: str, key: str, **info: Any) -> None:
    try:
        known = json.loads(_stages_file(work).read_text())
    except (OSError, ValueError):
        known = {}
    known[name] = {"key": key, **info}
    write_json_atomic(_stages_file(work), known, default=str)


def tune(c: Mapping[str, Any], p: Mapping[str, Any]) -> tuple[references.Tuned, references.Tuned]:
    """The best constant and schedule (read back when tuned before with the same settings)."""
    work, kw = c["work"], c["env_kwargs"]
    base = {"env": {k: v for k, v in kw.items() if k != "cache_dir"}, "resolved": p["resolved"],
            "train_pool": c["train_pool"], "episodes": c["tuning_episodes"]}
    out = []
    for kind, key in (("constant", _key(base)), ("schedule", _key({**base, "passes": c["schedule_passes"]}))):
        path = work / f"best_{kind}.json"
        if path.is_file() and _done(work, f"best_{kind}", key):
            out.append(references.Tuned.load(path))
            print(f"best {kind}: tuned before ({path})")
            continue
        t = time.perf_counter()
        if kind == "constant":
            tuned = references.tune_constant(kw, c["train_pool"], c["tuning_episodes"], progress=True)
        else:
            tuned = references.tune_schedule(kw, c["train_pool"], c["tuning_episodes"], start=out[0].actions[0],
                                             passes=c["schedule_passes"], progress=True)
        tuned.save(path)
        _mark(work, f"best_{kind}", key, seconds=round(time.perf_counter() - t, 1))
        print(f"best {kind}: mean training return {tuned.mean_return:.2f} AP points ({time.perf_counter() - t:.0f} s)")
        out.append(tuned)
    return out[0], out[1]


def train_model(algo: str, env_kwargs: dict[str, Any], timesteps: int, seed: int, out: str, eval_freq: int,
                eval_episodes: int) -> dict[str, Any]:
    """One training run (a task of a spawned worker): :func:`selfhelp_env.agents.train.train` on v2."""
    _, meta = train(algo, env_kwargs, timesteps, seed, env_id=ENV_ID_V2, out=out, eval_freq=eval_freq,
                    eval_episodes=eval_episodes, progress=False)
    return {k: v for k, v in meta.items() if k != "train_returns"}


def _trained(folder: Path, algo: str, seed: int, timesteps: int, kw: Mapping[str, Any], eval_freq: int,
             eval_episodes: int) -> dict[str, Any] | None:
    """The metadata of a model trained before with exactly these settings, else None."""
    stem = model_stem(algo, seed)
    try:
        meta = json.loads((folder / f"{stem}.json").read_text())
    except (OSError, ValueError):
        return None
    same_env = {k: v for k, v in meta.get("env_kwargs", {}).items() if k not in ("cache_dir", "action_mode")} == \
        {k: v for k, v in kw.items() if k not in ("cache_dir", "action_mode")}
    ok = ((folder / f"{stem}.zip").is_file() and meta.get("env_id") == ENV_ID_V2 and same_env
          and meta.get("timesteps_requested") == timesteps and meta.get("eval", {}).get("freq") == eval_freq
          and meta.get("eval", {}).get("episodes") == eval_episodes and meta.get("hyperparams") == HYPERPARAMS[algo])
    return meta if ok else None


def train_all(c: Mapping[str, Any], folder: Path, steps: Mapping[str, int], seeds: Sequence[int], evals: int,
              label: str) -> dict[str, float]:
    """Every (algorithm, seed) run not trained before, ``workers`` at a time; returns the measured
    seconds per training step of each algorithm (wall time over steps, evaluations included)."""
    kw = {**c["env_kwargs"], "scenario_seeds": c["train_pool"]}
    todo, metas = [], []
    for a in c["algos"]:
        freq = max(1, steps[a] // evals)
        for s in seeds:
            m = _trained(folder, a, s, steps[a], kw, freq, c["eval_episodes"])
            if m is None:
                todo.append((a, kw, steps[a], s, str(folder), freq, c["eval_episodes"]))
            else:
                metas.append(m)
    print(f"{label}: {len(todo)} of {len(todo) + len(metas)} runs to train" + ("" if todo else " (all trained before)"))
    if todo:
        folder.mkdir(parents=True, exist_ok=True)
        todo.sort(key=lambda t: -t[2] * LEARN_S[t[0]])  # the longest first
        metas += run_tasks(train_model, todo, c["workers"], desc=label)
    rates: dict[str, list[float]] = {}
    for m in metas:
        rates.setdefault(m["algo"], []).append(m["wall_s"] / max(1, m["timesteps"]))
    return {a: float(np.median(v)) for a, v in rates.items()}


def run(args: argparse.Namespace) -> int:
    c = check_args(args)
    t0 = time.perf_counter()
    p = preflight(c)
    work, out = c["work"], c["out"]
    est = estimate(c, p)
    journeys = {k: len(v) for k, v in c["splits"].items()}
    print(f"SamplingSet-v2 leaderboard: {c['env_kwargs']['source']}/{c['env_kwargs']['preset']}, "
          f"{len(c['train_pool'])} training journeys, splits {journeys}, {c['episodes']} episodes each; "
          f"env step {1e3 * p['step_s']:.2f} ms, lookahead {1e3 * p['look_s']:.2f} ms per step, "
          f"{p['resolved']['n_steps']} steps, {p['grid']} grid actions; {c['workers']} worker(s)")
    for stage, sec in est.items():
        print(f"  {stage:8s} ~{_hms(sec)}")
    print(f"  total    ~{_hms(sum(est.values()))} (estimate; stages finished before are skipped)")
    if args.estimate:
        return 0
    work.mkdir(parents=True, exist_ok=True)
    times: dict[str, float] = {}

    t = time.perf_counter()
    constant, schedule = tune(c, p)
    times["tune"] = time.perf_counter() - t

    t = time.perf_counter()
    print(f"pilot: ~{_hms(est['pilot'])}")
    rates = train_all(c, work / "pilot", c["pilot_timesteps"], c["pilot_seeds"], c["pilot_evals"], "pilot")
    pilot = curves.summarise(work / "pilot")
    counts = curves.step_counts(pilot, multiple=c["step_multiple"])
    pilot["step_counts"], pilot["step_rule"] = counts, curves.step_rule(multiple=c["step_multiple"])
    missing = [a for a in c["algos"] if a not in counts]
    if missing:
        raise ValueError(f"the pilot gave no learning curve for {missing}")
    write_json_atomic(work / "pilot_curves.json", pilot)
    curves.plot(pilot, work / "pilot_curves.png")
    times["pilot"] = time.perf_counter() - t
    print(f"step counts ({pilot['step_rule']}): {counts}")

    t = time.perf_counter()
    est = estimate(c, p, counts, rates)
    print(f"train: ~{_hms(est['train'])}; compare: ~{_hms(est['compare'])}")
    train_all(c, work / "models", counts, c["seeds"], c["final_evals"], "train")
    final = curves.summarise(work / "models")
    write_json_atomic(work / "learning_curves.json", final)
    curves.plot(final, work / "learning_curves.png")
    times["train"] = time.perf_counter() - t

    t = time.perf_counter()
    result = comparison.run_comparison(c["env_kwargs"], c["splits"], constant, schedule, work / "models",
                                       c["episodes"], c["random_runs"], c["reps"], c["seed"], work / "episodes",
                                       c["workers"], progress=True)
    times["compare"] = time.perf_counter() - t
    out.mkdir(parents=True, exist_ok=True)
    for name in ("best_constant.json", "best_schedule.json", "pilot_curves.json", "learning_curves.json"):
        shutil.copyfile(work / name, out / name)
    result["leaderboard"] = {
        "command": command_line(args), "step_counts": counts, "step_rule": pilot["step_rule"],
        "pilot_timesteps": c["pilot_timesteps"], "pilot_seeds": c["pilot_seeds"], "seeds": c["seeds"],
        "algos": c["algos"], "files": ["best_constant.json", "best_schedule.json", "pilot_curves.json",
                                       "learning_curves.json"],
        "seconds": {k: round(v, 1) for k, v in times.items()}, "wall_s": round(time.perf_counter() - t0, 1),
        "probe": {"step_ms": round(1e3 * p["step_s"], 3), "lookahead_ms_per_step": round(1e3 * p["look_s"], 3)},
    }
    md, paths = comparison.write_outputs(result, out)
    print(md)
    print("wrote " + ", ".join(str(x) for x in paths) + f" in {_hms(time.perf_counter() - t0)}")
    return 0


def main(argv: list[str] | None = None) -> int:
    return script_main(__doc__, add_arguments, run, argv)


if __name__ == "__main__":
    sys.exit(main())
