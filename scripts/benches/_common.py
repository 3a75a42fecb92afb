"""Small shared helpers for the benchmark stages."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from pathlib import Path

from selfhelp_env._workers import peak_rss_mb  # noqa: F401  (the stages' peak memory, from its one home)


def median_time(fn: Callable[[], object], repeats: int = 5, warmup: int = 1) -> float:
    """Median wall time of ``fn()`` in seconds over ``repeats`` runs after ``warmup`` runs."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def shard_floor(preset: str, overrides: dict, root: str | Path) -> dict:
    """Per-image floor seconds on shard 0 of the repository in the cache at ``root`` (which must hold
    it): a bare ``mujoco.Renderer`` plus OpenCV SIFT on its images (``per_image_s``) and the
    package's culling render loop plus SIFT (``per_image_culled_s``), by
    :func:`benches.scenario.scene_floor`, with its raw seconds."""
    import numpy as np

    from benches.scenario import scene_floor
    from selfhelp_env.scenario import ScenarioConfig
    from selfhelp_env.world import render_shard
    from selfhelp_env.world.imageset import make_shard_scene

    config = ScenarioConfig.from_preset(preset, **overrides)
    images = render_shard(config.world, 0, root, mmap=True).images
    floor = scene_floor(config, *make_shard_scene(config.world, 0, cache=None), np.asarray(images))
    return {"per_image_s": round((floor["bare_render_s"] + floor["sift_s"]) / len(images), 5),
            "per_image_culled_s": round((floor["culled_render_s"] + floor["sift_s"]) / len(images), 5),
            "images": len(images), **{k: round(float(v), 3) for k, v in floor.items()}}
