"""Main-job benchmark: README's main job, cold, with its phases and the same run's per-image floor.

    python scripts/bench.py main --out results/bench/main_small.json          # preset small
    python scripts/bench.py main --preset tiny --out /tmp/main_tiny.json      # a quick check

Runs ``selfhelp reproduce --preset PRESET --seed 0 --out DIR`` (README's main job on ``small``) as
a separate process, in a fresh temporary cache (``--cache-dir`` and ``SELFHELP_CACHE`` both point
at it; numba's compiled kernels are the installed package's, as for a user's second run), and
then, in this process, the per-image floor on shard 0 of the repository the job built
(:func:`benches._common.shard_floor`, as ``bench.py repository --floor``). Keys:

- ``command``: the bench's own command line; ``job_command``: the timed command;
- ``total_s``: the job's wall seconds, process start to exit; ``cpu_s``: its CPU seconds (user +
  system, its spawned workers included); ``peak_rss_mb``: the largest peak RSS of the job's
  processes (the job's own ``repository_peak_rss_mb`` is not reported separately);
- ``phases`` (seconds, from the job's ``results.json`` ``timings``): ``repository`` (the shared
  repository built: shards, vocabulary, bags, LDA, tree), ``journey`` (the journey's entry: route,
  its bags, topic and FAB-MAP arrays), ``college`` (the college set, which only Fig. 7 uses),
  ``experiment`` (Algorithm 1 and its controls on every seed, and the added repeats),
  ``figures`` and ``other`` (the rest: start-up, imports, the summary and writing the files).
  They add up to ``total_s``; ``repository_phases`` splits the repository (``startup``,
  ``shards``, ``vocabulary``, ``bags``, ``lda``, ``tree``) and ``figure_steps`` the figures;
- ``floor``: the per-image floor (``per_image_s``: a bare renderer plus SIFT; ``per_image_culled_s``:
  the package's culling render loop plus SIFT) and ``floor_s``, the floor of every image the job
  rendered (repository, route, college) at ``per_image_culled_s``; ``render_images``: how many;
- ``target_s`` (150), ``within_target``, ``over_target_s`` and ``bound``: the largest phase, its
  seconds and share of the total, and by how much cutting it alone would have to shrink it to reach
  the target;
- ``repository_workers``: the processes the job built the repository's shards with
  (``reproduce.repository_workers``); ``results_sha256``: the job's ``results.json`` without its
  seconds and command (:func:`results_digest`), ``cache_sha256``: the checksums of every cache entry
  it wrote; equal digests, equal results (compare two runs, e.g. before and after a speed change);
- ``load``: the 1-minute load average before and after, and ``other_cpu_s`` / ``other_cores``, the
  CPU seconds other processes used during the job (from ``/proc/stat``, minus the job's), so
  ``idle`` says whether the machine was idle (other processes under 0.2 cores on average).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import resource
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

#: the target for the cold main job on two idle cores (seconds)
TARGET_S = 150.0
#: other processes' mean cores below which the machine counts as idle during the job
IDLE_OTHER_CORES = 0.2
#: the phases, in the job's order (``other`` is what they leave of the total)
PHASES = ("repository", "journey", "college", "experiment", "figures", "other")
PRESETS = ("small", "tiny")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--preset", default="small", choices=PRESETS,
                   help="the job's preset (default small, README's main job; tiny: a quick check)")
    p.add_argument("--seed", type=int, default=0, help="the job's --seed (default 0, as README)")
    p.add_argument("--no-floor", action="store_true", help="skip the per-image floor")
    p.add_argument("--keep", action="store_true", help="keep the job's cache and output folder")


def _machine_busy_s() -> float | None:
    """Busy CPU seconds of the whole machine since boot (``/proc/stat``), or None off Linux."""
    try:
        with open("/proc/stat") as f:
            fields = [int(x) for x in f.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    idle = fields[3] + (fields[4] if len(fields) > 4 else 0)  # idle + iowait
    return (sum(fields[:8]) - idle) / os.sysconf("SC_CLK_TCK")


def _children_usage() -> tuple[float, float]:
    """(CPU seconds, largest peak RSS in MiB) of this process's waited-for children so far."""
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime, ru.ru_maxrss / 1024.0


def job_command(preset: str, seed: int, out: Path, cache: Path) -> list[str]:
    """The timed command: README's main job with ``--cache-dir``; ``selfhelp`` beside this Python."""
    exe = Path(sys.executable).with_name("selfhelp")
    head = [str(exe)] if exe.exists() else [sys.executable, "-m", "selfhelp_env.cli"]
    return [*head, "reproduce", "--preset", preset, "--seed", str(seed), "--out", str(out), "--cache-dir", str(cache)]


def run_job(command: Sequence[str], cache: Path, out: Path) -> dict[str, Any]:
    """Run ``command`` (which writes ``out/results.json``) with ``SELFHELP_CACHE=cache``: its wall
    and CPU seconds, the largest peak RSS of its processes, the machine's other load meanwhile,
    and the ``timings`` and ``figure_data`` of its ``results.json``."""
    env = {**os.environ, "SELFHELP_CACHE": str(cache)}
    cpu0, _ = _children_usage()
    busy0, load0 = _machine_busy_s(), os.getloadavg()[0]
    t = time.perf_counter()
    proc = subprocess.run(list(command), env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    wall = time.perf_counter() - t
    busy1, load1 = _machine_busy_s(), os.getloadavg()[0]
    cpu1, rss = _children_usage()
    if proc.returncode != 0:
        tail = "\n".join(proc.stdout.splitlines()[-20:])
        raise SystemExit(f"{shlex.join(command)} failed (exit {proc.returncode}):\n{tail}")
    results = json.loads((out / "results.json").read_text())
    from selfhelp_env.cache import Cache

    cpu = cpu1 - cpu0
    other = None if busy0 is None or busy1 is None else max(0.0, busy1 - busy0 - cpu)
    return {"wall_s": wall, "cpu_s": cpu, "peak_rss_mb": rss, "timings": results["timings"],
            "results_sha256": results_digest(results),
            "cache_sha256": hashlib.sha256(json.dumps(sorted(Cache(cache).digests().items()) if cache.exists() else [],
                                                      default=str).encode()).hexdigest(),
            "figure_data": results.get("figure_data", {}), "results_command": results.get("command"),
            "load": {"loadavg_1min_before": round(load0, 2), "loadavg_1min_after": round(load1, 2),
                     "other_cpu_s": None if other is None else round(other, 1),
                     "other_cores": None if other is None else round(other / wall, 2)}}


#: the keys of a results.json that hold seconds (they differ between runs of the same job)
TIMING_KEYS = ("timings", "step_seconds_median", "seconds")


def results_digest(results: dict[str, Any]) -> str:
    """SHA-256 of a ``results.json`` without its seconds (:data:`TIMING_KEYS`, at any depth) and
    its ``command`` (which names the temporary folders): equal for runs with the same results."""
    def strip(x):
        if isinstance(x, dict):
            return {k: strip(v) for k, v in x.items() if k not in TIMING_KEYS and k != "command"}
        if isinstance(x, list):
            return [strip(v) for v in x]
        return x

    return hashlib.sha256(json.dumps(strip(results), sort_keys=True).encode()).hexdigest()


def phases_of(timings: dict[str, Any], total_s: float) -> tuple[dict[str, float], dict[str, float]]:
    """The job's phases (:data:`PHASES`, seconds, adding up to ``total_s``) and the repository's
    build phases, from a ``results.json``'s ``timings`` (``reproduce.run_experiment``)."""
    builds = list(timings["build"].values())
    part = {name: sum(float(b.get(name, 0.0)) for b in builds) for name in ("repository", "journey", "college")}
    phases = {**part,
              "experiment": sum(float(v) for v in timings["runs"].values()) + float(timings.get("added_repeats", 0.0)),
              "figures": float(timings.get("figures", 0.0))}
    phases["other"] = total_s - sum(phases.values())
    repo = {k[len("repository_"):]: sum(float(b.get(k, 0.0)) for b in builds)
            for k in sorted({k for b in builds for k in b if k.startswith("repository_") and not k.endswith("_cpu")})}
    return phases, repo


def summarise(job: dict[str, Any], floor: dict[str, Any] | None, n_images: dict[str, int], preset: str,
              command: str, job_cmd: Sequence[str]) -> dict[str, Any]:
    """The JSON of the stage from one job (:func:`run_job`) and its floor (see the module docstring)."""
    total = float(job["wall_s"])
    phases, repo = phases_of(job["timings"], total)
    reported = {p: round(phases[p], 2) for p in PHASES}
    # the bound is the largest phase as the file reports it (to 0.01 s; ties: the first in PHASES)
    big = max((p for p in PHASES if p != "other"), key=lambda p: reported[p])
    over = total - TARGET_S
    out: dict[str, Any] = {
        "command": command,
        "job_command": shlex.join(job_cmd),
        "preset": preset,
        "total_s": round(total, 2),
        "cpu_s": round(float(job["cpu_s"]), 1),
        "peak_rss_mb": round(float(job["peak_rss_mb"]), 1),
        "phases": reported,
        "repository_phases": {k: round(v, 2) for k, v in repo.items()},
        "figure_steps": {k: round(float(v), 2) for k, v in job["figure_data"].get("seconds", {}).items()},
        "render_images": dict(n_images),
        "target_s": TARGET_S,
        "within_target": total <= TARGET_S,
        "over_target_s": round(max(0.0, over), 2),
        "bound": {"phase": big, "seconds": round(phases[big], 2), "share": round(phases[big] / total, 3),
                  "cut_needed_s": round(max(0.0, over), 2),
                  "cut_needed_share_of_phase": round(max(0.0, over) / phases[big], 3) if phases[big] > 0 else None},
        "load": {**job["load"]},
        "floor": None,
        "repository_workers": job.get("repository_workers"),
        "results_sha256": job.get("results_sha256"),
        "cache_sha256": job.get("cache_sha256"),
    }
    other = job["load"].get("other_cores")
    out["load"]["idle"] = None if other is None else bool(other < IDLE_OTHER_CORES)
    if out["load"]["idle"] is False:
        out["load"]["note"] = (f"not idle: other processes used {other:.2f} cores on average during the job "
                               f"(the machine is shared); the times are upper bounds of an idle run")
    if floor is not None:
        per = float(floor["per_image_culled_s"])
        floor_s = {"repository": per * n_images["repository"], "journey": per * n_images["route"],
                   "college": per * n_images["college"]}
        out["floor"] = {**floor, "floor_s": {k: round(v, 2) for k, v in floor_s.items()},
                        "floor_total_s": round(sum(floor_s.values()), 2),
                        "phase_over_floor": {k: round(phases[k] / v, 3) for k, v in floor_s.items() if v > 0}}
    return out


def run(args: argparse.Namespace) -> dict:
    from selfhelp_env.experiment.reproduce import repository_workers
    from selfhelp_env.scenario import ScenarioConfig

    command = shlex.join(["python", "scripts/bench.py", "main", *sys.argv[2:]]) if sys.argv[1:2] == ["main"] else \
        f"python scripts/bench.py main --preset {args.preset} --out {args.out}"
    world = ScenarioConfig.from_preset(args.preset, seed=args.seed).world
    n_images = {"repository": world.n_urban, "route": world.n_citycentre, "college": world.n_college}
    base = Path(tempfile.mkdtemp(prefix="bench-main-", dir=args.cache_dir))
    cache, out = base / "cache", base / "out"
    try:
        cmd = job_command(args.preset, args.seed, out, cache)
        job = run_job(cmd, cache, out)
        job["repository_workers"] = repository_workers()
        floor = None if args.no_floor else _floor(args.preset, cache)
    finally:
        if not args.keep:
            shutil.rmtree(base, ignore_errors=True)
    result = summarise(job, floor, n_images, args.preset, command, cmd)
    result["kept"] = str(base) if args.keep else None
    return result


def _floor(preset: str, cache: Path) -> dict:
    from benches._common import shard_floor

    return shard_floor(preset, {}, cache)
