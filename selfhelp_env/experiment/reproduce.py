"""The whole experiment: seeds, runs, aggregation, figures, files."""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import os
import platform
import time
from pathlib import Path
from typing import Any

import numpy as np

from selfhelp_env import _config
from selfhelp_env.cache import Cache, as_cache

log = logging.getLogger(__name__)

from selfhelp_env.experiment.analysis import aggregate
from selfhelp_env.experiment.figdata import make_figures
from selfhelp_env.experiment.report import render_report
from selfhelp_env.experiment.runs import _tqdm, run_seed


def run_experiment(
    preset: str = "small",
    seed: int = 0,
    n_seeds: int = 1,
    out: str | os.PathLike = "results/small",
    cache: Cache | str | None = None,
    progress: bool = True,
    random_repeats: int = 5,
    figures: bool = True,
    overrides: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Run the experiment and write ``results.json``, ``report.md`` and the figures into ``out``."""
    from selfhelp_env.scenario import Scenario, ScenarioConfig

    _config.check_preset(preset)
    _config.check_int("seed", seed, 0)
    _config.check_int("n_seeds", n_seeds, 1)
    _config.check_int("random_repeats", random_repeats, 1)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cache = as_cache(cache)
    t_all = time.perf_counter()
    timings: dict[str, Any] = {"build": {}, "evolution": {}}
    per_seed, first_scn = [], None
    seeds = list(range(seed, seed + n_seeds))
    for s in _tqdm(seeds, progress and n_seeds > 1, desc="scenario seeds", unit="seed"):
        t = time.perf_counter()
        scn = Scenario.build(ScenarioConfig.from_preset(preset, seed=s, **(overrides or {})), cache=cache, progress=progress)
        timings["build"][str(s)] = {"seconds": time.perf_counter() - t, **{k: float(v) for k, v in scn.timings.items()}}
        t = time.perf_counter()
        per_seed.append(run_seed(scn, s, random_repeats, progress))
        timings["evolution"][str(s)] = time.perf_counter() - t
        if first_scn is None:
            first_scn = scn
        else:
            del scn
    agg = aggregate(per_seed)
    fig_info: dict[str, Any] = {}
    fig_files: list[str] = []
    if figures:
        t = time.perf_counter()
        fig_info, fig_files = make_figures(first_scn, per_seed, agg, out, cache, progress)
        timings["figures"] = time.perf_counter() - t
    timings["total"] = time.perf_counter() - t_all
    results = {
        "preset": preset,
        "seeds": seeds,
        "config": _config_summary(first_scn),
        "aggregate": agg,
        "per_seed": [_public(s) for s in per_seed],
        "figures": fig_files,
        "figure_data": fig_info,
        "timings": timings,
        "machine": {"python": platform.python_version(), "cpus": os.cpu_count()},
    }
    (out / "results.json").write_text(json.dumps(results, indent=1, default=_json_default))
    (out / "report.md").write_text(render_report(results))
    return results


def _public(obj):
    """Drop private (``_``-prefixed) keys, recursively, before writing JSON."""
    if isinstance(obj, dict):
        return {k: _public(v) for k, v in obj.items() if not str(k).startswith("_")}
    if isinstance(obj, list):
        return [_public(v) for v in obj]
    return obj


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


def _config_summary(scn) -> dict[str, Any]:
    import dataclasses

    c = scn.config
    return {p: dataclasses.asdict(getattr(c, p)) for p in ("world", "vision", "topics", "fabmap", "evolution")}
