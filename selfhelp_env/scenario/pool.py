"""Pools of scenarios: their cache entries, memory-mapped, and the builder that makes missing ones
in spawned processes (``selfhelp build``)."""

from __future__ import annotations

import dataclasses
import logging
import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from selfhelp_env import _config
from selfhelp_env.cache import Cache, as_cache
from selfhelp_env.evolution import EvolutionArrays
from selfhelp_env.scenario.bundle import Scenario
from selfhelp_env.scenario.config import SCENARIO_VERSION, ScenarioConfig, world_sources
from selfhelp_env.scenario.entry import PoolEntry
from selfhelp_env.scenario.seeds import resolve_seeds, seed_text

log = logging.getLogger(__name__)

#: The cache kind of pool entries.
POOL_KIND = "scenario-pool"

__all__ = ["POOL_KIND", "ScenarioPool", "build_scenarios", "pool_key"]


def pool_key(config: ScenarioConfig) -> str:
    """The cache key of a scenario's pool entry: the configs its arrays depend on (world, vision,
    topics, FAB-MAP; not the evolution settings, which only the loop reads), its worlds' own keys
    (world version) and the layout of :class:`EvolutionArrays` (a new field rebuilds old entries)."""
    from selfhelp_env.vision.build import VERSION as VISION_VERSION  # OpenCV and faiss: loaded on use

    layout = [f.name for f in dataclasses.fields(EvolutionArrays)]
    parts = {p: getattr(config, p) for p in ("world", "vision", "topics", "fabmap")}
    return _config.config_key(POOL_KIND, SCENARIO_VERSION, VISION_VERSION, world_sources(config), layout, parts)


def _build_entry(config: ScenarioConfig, cache: Cache, progress: bool = False) -> PoolEntry:
    """Load or build one pool entry (stored memory-mappable)."""
    def build():
        return Scenario.build(config, cache=cache, progress=progress, college=False).pool_entry().to_arrays()

    arrays, meta = cache.get_or_build(POOL_KIND, pool_key(config), build, mmap=True)
    return PoolEntry.from_arrays(arrays, meta)


def _pool_worker_init(threads: int) -> None:
    """Thread counts of a spawned builder (BLAS and OpenMP come from the inherited environment)."""
    import cv2
    import faiss

    cv2.setNumThreads(threads)
    faiss.omp_set_num_threads(threads)


def _pool_worker_build(preset: str, seed: int, overrides: dict[str, Any], root: str) -> tuple[int, float]:
    t = time.perf_counter()
    _build_entry(ScenarioConfig.from_preset(preset, seed=seed, **overrides), Cache(root))
    return seed, time.perf_counter() - t


#: thread-count variables a spawned builder inherits (set only when the caller has not set them)
_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")


def build_scenarios(preset: str, seeds: Any, workers: int = 2, cache: Cache | str | None = None,
                    progress: bool = True, **overrides: Any) -> dict[int, float]:
    """Build the pool entries of ``seeds`` missing from the cache, ``workers`` at a time in
    spawned processes (``workers=1``: in this process); each process uses ``cpus // workers``
    BLAS, OpenMP and OpenCV threads. Returns the seconds each built seed took (absent: was
    already cached). Results do not depend on ``workers``. A seed that fails does not stop the
    others (each finished one is already stored); ``RuntimeError`` then names the failed seeds."""
    _config.check_preset(preset)
    seeds = resolve_seeds(seeds)
    workers = _config.check_int("workers", workers, 1, 64)
    cache = as_cache(cache)
    if not cache.enabled:
        raise ValueError(f"cache={cache!r} is disabled; build_scenarios stores its results in a cache")
    configs = {s: ScenarioConfig.from_preset(preset, seed=s, **overrides) for s in seeds}
    todo = [s for s in seeds if not cache.contains(POOL_KIND, pool_key(configs[s]))]
    done: dict[int, float] = {}
    failed: dict[int, BaseException] = {}
    if not todo:
        return done
    bar = None
    if progress:
        bar = tqdm(total=len(todo), desc=f"build {preset} scenarios", unit="scenario")
    if workers == 1:
        for s in todo:
            t = time.perf_counter()
            try:
                _build_entry(configs[s], cache)
                done[s] = time.perf_counter() - t
            except Exception as exc:
                failed[s] = exc
                log.error("building %s scenario seed %d failed: %s: %s", preset, s, type(exc).__name__, exc)
            if bar is not None:
                bar.update(1)
    else:
        n = min(workers, len(todo))
        threads = max(1, (os.cpu_count() or 1) // n)
        saved = {v: os.environ.get(v) for v in _THREAD_VARS}
        for v in _THREAD_VARS:
            os.environ.setdefault(v, str(threads))
        try:
            with ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("spawn"),
                                     initializer=_pool_worker_init, initargs=(threads,)) as ex:
                futures = {ex.submit(_pool_worker_build, preset, s, dict(overrides), str(cache.root)): s for s in todo}
                for fut in as_completed(futures):
                    try:
                        done[futures[fut]] = fut.result()[1]
                    except Exception as exc:  # keep building the others; report every failure at the end
                        failed[futures[fut]] = exc
                        log.error("building %s scenario seed %d failed: %s: %s", preset, futures[fut],
                                  type(exc).__name__, exc)
                    if bar is not None:
                        bar.update(1)
        finally:
            for v, old in saved.items():
                if old is None:
                    os.environ.pop(v, None)
        log.info("built %d %s scenarios with %d workers (%d threads each)", len(done), preset, n, threads)
    if bar is not None:
        bar.close()
    if failed:
        first = next(iter(failed.values()))
        raise RuntimeError(f"building {preset} scenarios failed for seeds {sorted(failed)} (built {sorted(done)}); "
                           f"first error: {type(first).__name__}: {first}") from first
    return done


class ScenarioPool:
    """Scenarios of one preset for several seeds, memory-mapped from the cache (see
    :meth:`Scenario.pool`). ``len(pool)``, ``pool.seeds``, ``seed in pool``, ``pool.get(seed)``."""

    def __init__(self, preset: str, seeds: Any, cache: Cache | str | None = None, workers: int = 1,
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
        self._entries = {s: _build_entry(configs[s], self.cache) for s in self.seeds}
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
