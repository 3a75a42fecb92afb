"""Pools of scenarios: their cache entries, memory-mapped, and the builder that makes missing ones
in spawned processes (``selfhelp build``)."""

from __future__ import annotations

import logging
import os
import time
from typing import Any

import numpy as np

from selfhelp_env import _config
from selfhelp_env._workers import TasksFailed, ray_instance, run_tasks
from selfhelp_env.cache import Cache, as_cache
from selfhelp_env.scenario.bundle import Scenario
from selfhelp_env.scenario.config import ScenarioConfig
from selfhelp_env.scenario.entry import PoolEntry
from selfhelp_env.scenario.entry_cache import POOL_KIND, cached_entry, load_journey_entry, pool_key
from selfhelp_env.scenario.repository import build_repository
from selfhelp_env.scenario.seeds import resolve_seeds, seed_text

log = logging.getLogger(__name__)

__all__ = ["ScenarioPool", "build_scenarios", "load_entry"]


def load_entry(config: ScenarioConfig, cache: Cache, progress: bool = False) -> PoolEntry:
    """Load or build one pool entry (stored memory-mappable). A journey needs its repository in
    the cache already (:func:`build_scenarios` builds it first)."""
    if config.world.shared_repository:
        return load_journey_entry(config, cache, progress)
    return cached_entry(config, cache, lambda: Scenario.build(config, cache=cache, progress=progress,
                                                               college=False).pool_entry().to_arrays())


def _build_seed(preset: str, seed: int, overrides: dict[str, Any], root: str) -> float:
    """Task: build one pool entry into the cache at ``root``; its seconds."""
    t = time.perf_counter()
    load_entry(ScenarioConfig.from_preset(preset, seed=seed, **overrides), Cache(root))
    return time.perf_counter() - t


def build_scenarios(preset: str, seeds: Any, workers: int = 2, cache: Cache | str | os.PathLike[str] | None = None,
                    progress: bool = True, *, ray: bool = False, address: str | None = None,
                    **overrides: Any) -> dict[int, float]:
    """Build the pool entries of ``seeds`` missing from the cache, ``workers`` at a time in
    spawned processes (``workers=1``: in this process; ``ray``/``address``: as Ray tasks, see
    :func:`selfhelp_env._workers.run_tasks`); each process uses ``cpus // workers`` BLAS, OpenMP
    and OpenCV threads. In the journeys world the shared repository is built first, once
    (:func:`~selfhelp_env.scenario.repository.build_repository`), then only the journeys.
    Returns the seconds each built seed took (absent: was already cached). Results do not depend
    on ``workers``. A seed that fails does not stop the others (each finished one is already
    stored); ``RuntimeError`` then names the failed seeds."""
    _config.check_preset(preset)
    seeds = resolve_seeds(seeds)
    workers = _config.check_int("workers", workers, 1, 64)
    cache = as_cache(cache)
    if not cache.enabled:
        raise ValueError(f"cache={cache!r} is disabled; build_scenarios stores its results in a cache")
    configs = {s: ScenarioConfig.from_preset(preset, seed=s, **overrides) for s in seeds}
    todo = [s for s in seeds if not cache.contains(POOL_KIND, pool_key(configs[s]))]
    if not todo:
        return {}
    with ray_instance(workers, address, enabled=bool(ray or address)):  # one instance for both steps
        if configs[todo[0]].world.shared_repository:
            build_repository(configs[todo[0]], cache, workers, ray=ray, address=address, progress=progress)
        try:
            seconds = run_tasks(_build_seed, [(preset, s, dict(overrides), str(cache.root)) for s in todo], workers,
                                ray=ray, address=address, desc=f"build {preset} scenarios" if progress else None)
        except TasksFailed as exc:
            failed = sorted(todo[i] for i in exc.failures)
            built = sorted(todo[i] for i in range(len(todo)) if i not in exc.failures)
            first = exc.failures[min(exc.failures)]
            raise RuntimeError(f"building {preset} scenarios failed for seeds {failed} (built {built}); "
                               f"first error: {type(first).__name__}: {first}") from first
    log.info("built %d %s scenarios with %d workers", len(todo), preset, workers)
    return dict(zip(todo, seconds, strict=True))


class ScenarioPool:
    """Scenarios of one preset for several seeds, memory-mapped from the cache (see
    :class:`ScenarioPool`). ``len(pool)``, ``pool.seeds``, ``seed in pool``, ``pool.get(seed)``."""

    def __init__(self, preset: str, seeds: Any, cache: Cache | str | os.PathLike[str] | None = None, workers: int = 1,
                 progress: bool = False, **overrides: Any) -> None:
        self.preset = _config.check_preset(preset)
        self.seeds = resolve_seeds(seeds)
        self.overrides = dict(overrides)
        self.cache = as_cache(cache)
        _config.check_int("workers", workers, 1, 64)
        configs = {s: ScenarioConfig.from_preset(preset, seed=s, **overrides) for s in self.seeds}
        if self.cache.enabled:
            build_scenarios(preset, self.seeds, workers=workers, cache=self.cache, progress=progress, **overrides)
        t = time.perf_counter()
        self._entries = {s: load_entry(configs[s], self.cache) for s in self.seeds}
        log.info("pool of %d %s scenarios loaded in %.2f s", len(self.seeds), preset, time.perf_counter() - t)

    def __len__(self) -> int:
        return len(self.seeds)

    def __contains__(self, seed: Any) -> bool:
        return seed in self._entries

    def __iter__(self):
        return iter(self.seeds)

    def __repr__(self) -> str:
        return f"ScenarioPool({self.preset!r}, seeds={seed_text(self.seeds)}, cache={self.cache.root})"

    def get(self, seed: int) -> PoolEntry:
        """The entry of scenario ``seed`` (``ValueError`` if it is not in the pool)."""
        entry = self._entries.get(seed) if isinstance(seed, (int, np.integer)) else None
        if entry is None:
            raise ValueError(f"seed={seed!r} is not in this pool; allowed: {seed_text(self.seeds)}")
        return entry
