"""Sweeps as Ray tasks: scenario pool builds, experiment variants x scenario seeds, and agent
trainings x training seeds.

    selfhelp sweep build --preset small --seeds train --out results/sweeps/build-small
    selfhelp sweep experiment --preset small --seeds 0-3 --variants all --out results/sweeps/exp-small
    selfhelp sweep train --algo ppo a2c maskable_ppo --seeds 0-4 --pool train \
        --timesteps ppo=17000 a2c=12000 maskable_ppo=3000 --out models/small
    selfhelp sweep train --env v2 --seeds 0-4 --timesteps 20000 --eval-freq 1000 --eval-episodes 8 \
        --out models/v2-small     # v2's algorithms: ppo, maskable_ppo, recurrent_ppo

Every task is one call of the stage function that owns the work
(:func:`selfhelp_env.scenario.build_scenarios`, :func:`selfhelp_env.experiment.reproduce.run_seed`,
:func:`selfhelp_env.agents.train.train`); this module only schedules. Locally the
sweep starts Ray with this machine's cores (``--num-cpus`` to use fewer); ``--address`` joins an
existing cluster. Each task writes ``<out>/tasks/<task id>.json`` atomically when it finishes; a
restarted sweep reads them first and submits only the tasks without a valid result file, so a
finished task is never rerun. ``<out>/sweep.json`` lists every task with its status.

Ray workers are fresh processes (not forks of this one), so rendering a world inside a task is
safe. Every argument is validated before Ray starts or any task runs.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import logging
import os
import socket
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tqdm import tqdm

from selfhelp_env import _config
from selfhelp_env._io import write_json_atomic
from selfhelp_env.agents._cli import (
    POOL_ENVS,
    add_env_arguments,
    env_from_args,
    env_id_from_args,
    parse_kv,
    parse_timesteps,
)
from selfhelp_env.agents.train import (
    ALGOS,
    ALGOS_V2,
    ALL_ALGOS,
    ENV_ID_V1,
    ENV_ID_V2,
    check_hyperparams,
    check_training_pool,
    train,
)
from selfhelp_env.cache import as_cache
from selfhelp_env.experiment import reproduce
from selfhelp_env.scenario import ScenarioConfig, build_scenarios, resolve_seeds

log = logging.getLogger(__name__)

KINDS = ("build", "experiment", "train")
RESULT_VERSION = 1


@dataclass(frozen=True)
class Task:
    """One unit of work: ``kind`` and its JSON-able ``params`` (which alone define its identity).

    ``context`` (e.g. the cache directory) is passed to the task but is not part of its id: the
    same work done with another cache is the same result."""

    kind: str
    params: Mapping[str, Any]
    context: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        _config.check_choice("kind", self.kind, KINDS)

    @property
    def task_id(self) -> str:
        """A readable, stable id: ``<kind>-<short label>-<hash of kind and params>``."""
        blob = json.dumps({"kind": self.kind, "params": self.params}, sort_keys=True, default=str)
        digest = hashlib.sha256(blob.encode()).hexdigest()[:10]
        label = "-".join(str(self.params[k]) for k in ("preset", "algo", "variant", "seed") if k in self.params)
        label = "".join(c if c.isalnum() or c in "-_." else "_" for c in label)[:60]
        return f"{self.kind}-{label}-{digest}" if label else f"{self.kind}-{digest}"

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "params": dict(self.params), "context": dict(self.context), "id": self.task_id}


# ----------------------------------------------------------------------------------------------
# task bodies: each calls the stage that owns the work


def _run_build(params: Mapping[str, Any], context: Mapping[str, Any]) -> dict[str, Any]:
    build_scenarios(params["preset"], [int(params["seed"])], workers=1, cache=context.get("cache_dir"), progress=False)
    return {"preset": params["preset"], "seed": int(params["seed"])}


#: the experiment variant that is Algorithm 1 at the preset's settings (with its controls) alone
MAIN_VARIANT = "main"


def _variants(preset: str) -> dict[str, Any]:
    """The experiment's named variants at a preset's settings (``reproduce.secondary_variants``)."""
    cfg = ScenarioConfig.from_preset(preset, seed=0)
    return {v.label: v for v in reproduce.secondary_variants(cfg.evolution, cfg.topics)}


def _run_experiment(params: Mapping[str, Any], context: Mapping[str, Any]) -> dict[str, Any]:
    """One scenario seed of the experiment (Algorithm 1 and its controls, ``reproduce.run_seed``)
    with one secondary variant, or none for :data:`MAIN_VARIANT`."""
    preset, seed, label = params["preset"], int(params["seed"]), params["variant"]
    variants = [] if label == MAIN_VARIANT else [_variants(preset)[label]]
    scn = reproduce.build_scenario(preset, seed, None, as_cache(context.get("cache_dir")), False)
    return reproduce.run_seed(scn, seed, int(params["random_repeats"]), variants).to_dict()


def _run_train(params: Mapping[str, Any], context: Mapping[str, Any]) -> dict[str, Any]:
    env_kwargs = dict(params["env_kwargs"])
    if context.get("cache_dir") is not None:
        env_kwargs["cache_dir"] = context["cache_dir"]
    _, meta = train(params["algo"], env_kwargs, int(params["timesteps"]), int(params["seed"]),
                    env_id=params["env_id"], out=context["models_dir"], eval_freq=int(params.get("eval_freq", 0)),
                    eval_episodes=int(params.get("eval_episodes", 16)), progress=False,
                    hyperparams=dict(params.get("hyperparams", {})))
    return {k: v for k, v in meta.items() if k != "train_returns"}


_BODIES: dict[str, Callable[[Mapping[str, Any], Mapping[str, Any]], dict[str, Any]]] = {
    "build": _run_build, "experiment": _run_experiment, "train": _run_train,
}


def result_path(out: Path, task: Task) -> Path:
    return Path(out) / "tasks" / f"{task.task_id}.json"


def read_result(path: Path) -> dict[str, Any] | None:
    """A finished task's result file, or None if there is none or it is unreadable/incomplete
    (then the task runs again)."""
    try:
        data = json.loads(Path(path).read_text())
    except FileNotFoundError:
        return None
    except (OSError, ValueError) as exc:
        log.warning("result file %s is unreadable (%s); the task will run again", path, exc)
        return None
    if not isinstance(data, dict) or data.get("status") != "done" or data.get("version") != RESULT_VERSION:
        log.warning("result file %s is not a finished result; the task will run again", path)
        return None
    return data


def execute(task: dict[str, Any], out: str) -> dict[str, Any]:
    """Run one task (in a Ray worker or in-process) and write its result file atomically."""
    t0 = time.perf_counter()
    body = _BODIES[task["kind"]]
    result = body(task["params"], task["context"])
    record = {"version": RESULT_VERSION, "status": "done", "task": task, "result": result,
              "wall_s": round(time.perf_counter() - t0, 3), "host": socket.gethostname(), "pid": os.getpid(),
              "finished": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    write_json_atomic(Path(out) / "tasks" / f"{task['id']}.json", record, default=str)
    return record


def run_sweep(
    tasks: Sequence[Task],
    out: str | Path,
    *,
    address: str | None = None,
    num_cpus: int | None = None,
    cpus_per_task: float = 1.0,
    progress: bool = True,
) -> dict[str, Any]:
    """Run every task without a finished result file under ``out`` as a Ray task; returns (and
    writes to ``<out>/sweep.json``) the status of every task: ``done`` (now), ``skipped``
    (finished before) or ``failed`` (with the error; it runs again on the next start).

    ``address=None`` starts a local Ray with ``num_cpus`` CPUs (default: this machine's cores);
    otherwise joins the cluster at ``address`` (e.g. ``"auto"`` or ``"ray://host:10001"``).
    """
    out = Path(out)
    ids = [t.task_id for t in tasks]
    if len(set(ids)) != len(ids):
        raise ValueError("the sweep repeats a task (same kind and parameters); each task may appear once")
    status: dict[str, dict[str, Any]] = {}
    todo: list[Task] = []
    for t in tasks:
        if read_result(result_path(out, t)) is not None:
            status[t.task_id] = {"status": "skipped", "kind": t.kind, "params": dict(t.params)}
        else:
            todo.append(t)
    log.info("sweep: %d tasks, %d finished before, %d to run", len(tasks), len(tasks) - len(todo), len(todo))
    if todo:
        status.update(_run_on_ray(todo, out, address, num_cpus, cpus_per_task, progress))
    summary: dict[str, Any] = {
        "out": str(out), "n_tasks": len(tasks),
        "n_done": sum(s["status"] == "done" for s in status.values()),
        "n_skipped": sum(s["status"] == "skipped" for s in status.values()),
        "n_failed": sum(s["status"] == "failed" for s in status.values()),
        "tasks": {i: status[i] for i in ids},
    }
    _update_index(out, summary["tasks"])
    return summary


def _update_index(out: Path, tasks: Mapping[str, Any]) -> None:
    """``<out>/sweep.json``: the latest status of every task ever run into ``out`` (several sweeps,
    e.g. one per algorithm, may share an output directory)."""
    path = out / "sweep.json"
    try:
        known = json.loads(path.read_text()).get("tasks", {})
    except (OSError, ValueError, AttributeError):
        known = {}
    known.update(tasks)
    write_json_atomic(path, {"out": str(out), "n_tasks": len(known), "tasks": known,
                             "n_failed": sum(t.get("status") == "failed" for t in known.values())}, default=str)


def _run_on_ray(todo: list[Task], out: Path, address: str | None, num_cpus: int | None, cpus_per_task: float,
                progress: bool) -> dict[str, dict[str, Any]]:
    import ray

    started = False
    if not ray.is_initialized():
        env_vars = {k: os.environ[k] for k in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "SELFHELP_CACHE", "PYTHONPATH")
                    if k in os.environ}
        kw: dict[str, Any] = {"runtime_env": {"env_vars": env_vars}, "log_to_driver": False}
        if address is None:
            kw.update(num_cpus=num_cpus or os.cpu_count() or 1, include_dashboard=False)
        ray.init(address=address, **kw)
        started = True
    try:
        remote = ray.remote(num_cpus=cpus_per_task, max_retries=0)(execute)
        pending = {remote.remote(t.to_dict(), str(out)): t for t in todo}
        status: dict[str, dict[str, Any]] = {}
        bar = None
        if progress:
            bar = tqdm(total=len(todo), desc="sweep", unit="task")
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            for ref in ready:
                t = pending.pop(ref)
                try:
                    rec = ray.get(ref)
                    status[t.task_id] = {"status": "done", "kind": t.kind, "params": dict(t.params),
                                         "wall_s": rec["wall_s"]}
                except Exception as exc:  # a task's failure is recorded; the others go on
                    msg = str(exc).strip().splitlines()[-1] if str(exc).strip() else type(exc).__name__
                    log.error("task %s failed: %s", t.task_id, msg)
                    status[t.task_id] = {"status": "failed", "kind": t.kind, "params": dict(t.params), "error": msg}
                if bar is not None:
                    bar.update(1)
        if bar is not None:
            bar.close()
        return status
    finally:
        if started:
            ray.shutdown()


# ----------------------------------------------------------------------------------------------
# task lists


def build_tasks(preset: str, seeds: Any, cache_dir: str | None = None) -> list[Task]:
    """One scenario build per seed (``scenario.build_scenarios`` inside the task)."""
    _config.check_preset(preset)
    return [Task("build", {"preset": preset, "seed": s}, {"cache_dir": cache_dir}) for s in resolve_seeds(seeds)]


def experiment_tasks(preset: str, seeds: Any, variants: Sequence[str] | str = "all", random_repeats: int | None = None,
                     cache_dir: str | None = None) -> list[Task]:
    """One experiment run per (variant, scenario seed): ``"main"`` (Algorithm 1 and its controls)
    or a label of the experiment's secondary variants; ``"all"``: main and every variant."""
    _config.check_preset(preset)
    known = [MAIN_VARIANT, *_variants(preset)]
    names = known if variants == "all" else list(variants)
    for v in names:
        _config.check_choice("--variants", v, known)
    reps = _config.check_int("random_repeats", reproduce.RANDOM_REPEATS if random_repeats is None else random_repeats,
                             1, reproduce.MAX_RANDOM_REPEATS)
    return [Task("experiment", {"preset": preset, "seed": s, "variant": v, "random_repeats": reps},
                 {"cache_dir": cache_dir}) for v in names for s in resolve_seeds(seeds)]


def train_tasks(algos: Sequence[str], seeds: Any, env_kwargs: Mapping[str, Any], timesteps: int | Mapping[str, int],
                models_dir: str,
                eval_freq: int = 0, eval_episodes: int = 16, hyperparams: Mapping[str, Any] | None = None,
                cache_dir: str | None = None, env_id: str | None = None) -> list[Task]:
    """One training task per (algorithm, training seed), the longest first; models go to ``models_dir``.
    ``timesteps``: one count for every algorithm or ``{algo: count}``."""
    for a in algos:
        _config.check_choice("algo", a, ALL_ALGOS)
    steps = {a: _config.check_int(f"timesteps[{a}]", timesteps[a] if isinstance(timesteps, Mapping) else timesteps, 1)
             for a in algos}
    eval_freq = _config.check_int("eval_freq", eval_freq, 0)
    eval_episodes = _config.check_int("eval_episodes", eval_episodes, 1)
    ctx = {"cache_dir": cache_dir, "models_dir": str(models_dir)}
    return [Task("train", {"algo": a, "seed": s, "env_id": env_id or ENV_ID_V1, "env_kwargs": dict(env_kwargs),
                           "timesteps": steps[a],
                           "eval_freq": eval_freq, "eval_episodes": eval_episodes,
                           "hyperparams": dict(hyperparams or {})}, ctx)
            for a in sorted(algos, key=lambda a: -steps[a]) for s in resolve_seeds(seeds)]


# ----------------------------------------------------------------------------------------------
# command line


def add_arguments(parser: argparse.ArgumentParser) -> None:
    def common(p: argparse.ArgumentParser) -> None:
        g = p.add_argument_group("sweep")
        g.add_argument("--out", required=True, help="output directory (task results in <out>/tasks/, summary <out>/sweep.json)")
        g.add_argument("--address", default=None,
                       help="join an existing Ray cluster (e.g. 'auto' or 'ray://host:10001'); default: start a local one")
        g.add_argument("--num-cpus", type=int, default=None, help="CPUs of the local Ray (default: this machine's cores)")
        g.add_argument("--cpus-per-task", type=float, default=1.0, help="CPUs Ray reserves per task (default 1)")
        g.add_argument("--no-progress", action="store_true", help="no progress bar")

    sub = parser.add_subparsers(dest="sweep_kind", metavar="KIND")
    sub.required = True
    p = sub.add_parser("build", help="build (render and cache) a pool of scenarios, one task per seed")
    p.add_argument("--preset", default="small", choices=_config.PRESET_NAMES)
    p.add_argument("--seeds", default="train", help="scenario seeds: a split name, 'A-B' or '0,3,5' (default train)")
    p.add_argument("--cache-dir", default=None, help="cache to build into (default: $SELFHELP_CACHE or the user cache)")
    common(p)
    p = sub.add_parser("experiment", help="experiment variants x scenario seeds, one task per pair")
    p.add_argument("--preset", default="small", choices=_config.PRESET_NAMES)
    p.add_argument("--seeds", default="train", help="scenario seeds (default train)")
    p.add_argument("--variants", nargs="+", default=["all"],
                   help=f"'{MAIN_VARIANT}' (Algorithm 1 and its controls), labels of the experiment's secondary variants "
                        "(selfhelp_env.experiment.reproduce.secondary_variants), or 'all' (default)")
    p.add_argument("--random-repeats", type=int, default=None, help="random-control repeats per seed (default: reproduce's)")
    p.add_argument("--cache-dir", default=None)
    common(p)
    p = sub.add_parser("train", help="agent trainings x training seeds, one task per pair (models in <out>/models)")
    add_env_arguments(p, pool="train", envs=POOL_ENVS)
    p.add_argument("--algo", nargs="+", default=None, choices=ALL_ALGOS,
                   help=f"algorithms (default: v1 {' '.join(ALGOS)}; v2 {' '.join(ALGOS_V2)})")
    p.add_argument("--seeds", default="0-4", help="training seeds (default 0-4)")
    p.add_argument("--timesteps", nargs="+", default=["20000"], metavar="N|ALGO=N",
                   help="training steps: one count, or one per algorithm (ppo=17000 a2c=12000 ...)")
    p.add_argument("--eval-freq", type=int, default=0, help="learning-curve evaluation every N steps (0: none)")
    p.add_argument("--eval-episodes", type=int, default=16)
    p.add_argument("--hp", nargs="*", default=[], metavar="KEY=VALUE", help="hyper-parameter overrides")
    common(p)


def _timesteps(items: Sequence[str], algos: Sequence[str]) -> dict[str, int]:
    """``--timesteps``: ``["20000"]`` for every algorithm, or ``["ppo=17000", "a2c=12000", ...]``
    naming each of ``--algo`` (:func:`selfhelp_env.agents._cli.parse_timesteps`)."""
    return parse_timesteps(list(items), list(algos))


def tasks_from_args(args: argparse.Namespace) -> tuple[list[Task], Path]:
    """Validate every argument (before any work) and list the sweep's tasks."""
    out = _config.check_output_dir("--out", args.out)
    seeds = resolve_seeds(args.seeds, "--seeds")
    if args.address is not None and not str(args.address).strip():
        raise ValueError("--address='' is empty; give a Ray address such as 'auto' or 'ray://host:10001'")
    if args.num_cpus is not None:
        _config.check_int("--num-cpus", args.num_cpus, 1)
        if args.address is not None:
            raise ValueError("--num-cpus applies to a local Ray only; the cluster at --address has its own")
    _config.check_float("--cpus-per-task", args.cpus_per_task, 0.0, lo_open=True)
    if args.num_cpus is not None and args.cpus_per_task > args.num_cpus:
        raise ValueError(f"--cpus-per-task={args.cpus_per_task} exceeds --num-cpus={args.num_cpus}; no task could start")
    if args.sweep_kind == "train":
        v2 = env_id_from_args(args) == ENV_ID_V2
        args.algo = list(args.algo or (ALGOS_V2 if v2 else ALGOS))
        steps = _timesteps(args.timesteps, args.algo)
        _config.check_int("--eval-freq", args.eval_freq, 0)
        _config.check_int("--eval-episodes", args.eval_episodes, 1)
        env_id, kw = env_from_args(args)
        if v2:
            try:
                check_training_pool(kw["scenario_seeds"])
            except ValueError as exc:
                raise ValueError(f"--pool: {exc}") from None
        cache = kw.pop("cache_dir", None)
        cache = str(_config.check_cache_dir("--cache-dir", cache).resolve())
        hp = parse_kv(args.hp)
        for algo in args.algo:
            check_hyperparams(algo, hp)
        tasks = train_tasks(args.algo, seeds, kw, steps, str((out / "models").resolve()),
                            args.eval_freq, args.eval_episodes, hp, cache_dir=cache, env_id=env_id)
        return tasks, out
    cache = str(_config.check_cache_dir("--cache-dir", args.cache_dir).resolve())
    if args.sweep_kind == "build":
        return build_tasks(args.preset, seeds, cache), out
    variants = "all" if list(args.variants) == ["all"] else list(args.variants)
    if args.random_repeats is not None:
        _config.check_int("--random-repeats", args.random_repeats, 1, reproduce.MAX_RANDOM_REPEATS)
    return experiment_tasks(args.preset, seeds, variants, args.random_repeats, cache), out


def run(args: argparse.Namespace) -> int:
    tasks, out = tasks_from_args(args)
    summary = run_sweep(tasks, out, address=args.address, num_cpus=args.num_cpus,
                        cpus_per_task=args.cpus_per_task, progress=not args.no_progress)
    print(f"selfhelp sweep {args.sweep_kind}: {summary['n_tasks']} tasks: {summary['n_done']} done, "
          f"{summary['n_skipped']} finished before (skipped), {summary['n_failed']} failed; results in {out / 'tasks'}")
    for tid, s in summary["tasks"].items():
        if s["status"] == "failed":
            print(f"  failed {tid}: {s['error']}", file=sys.stderr)
    return 1 if summary["n_failed"] else 0
