"""Pool entries in the cache: their key, and a journey's entry loaded or built from the shared
repository (world v3). A scenario of its own world is built by :class:`~selfhelp_env.scenario.Scenario`;
:func:`selfhelp_env.scenario.pool.load_entry` picks the builder."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

from selfhelp_env import _config
from selfhelp_env.cache import Cache
from selfhelp_env.evolution import EvolutionArrays
from selfhelp_env.scenario.config import SCENARIO_VERSION, ScenarioConfig, world_sources
from selfhelp_env.scenario.entry import PoolEntry
from selfhelp_env.scenario.journey import build_journey, route_source
from selfhelp_env.scenario.repository import load_repository, repository_key

#: The cache kind of pool entries.
POOL_KIND = "scenario-pool"

__all__ = ["POOL_KIND", "cached_entry", "load_journey_entry", "pool_key"]


def pool_key(config: ScenarioConfig) -> str:
    """The cache key of a scenario's pool entry: the configs its arrays depend on (world, vision,
    topics, FAB-MAP; not the evolution settings, which only the loop reads), its worlds' own keys
    (world version) and the layout of :class:`EvolutionArrays` (a new field rebuilds old entries).
    A journey's key holds the shared repository's key and its route's part of the world config,
    so the repository's settings and the journey's are each in it once."""
    from selfhelp_env.vision.build import VERSION as VISION_VERSION  # OpenCV and faiss: loaded on use

    layout = [f.name for f in dataclasses.fields(EvolutionArrays)]
    if config.world.shared_repository:
        parts = {"route": config.world.part("route"), **{p: getattr(config, p) for p in ("vision", "topics", "fabmap")}}
        return _config.config_key(POOL_KIND, SCENARIO_VERSION, VISION_VERSION, repository_key(config),
                                  route_source(config), layout, parts)
    parts = {p: getattr(config, p) for p in ("world", "vision", "topics", "fabmap")}
    return _config.config_key(POOL_KIND, SCENARIO_VERSION, VISION_VERSION, world_sources(config), layout, parts)


def cached_entry(config: ScenarioConfig, cache: Cache, build: Callable[[], Any]) -> PoolEntry:
    """The pool entry of ``config`` from the cache (memory-mapped), made by ``build`` (its arrays)
    and stored first when missing."""
    arrays, meta = cache.get_or_build(POOL_KIND, pool_key(config), build, mmap=True)
    return PoolEntry.from_arrays(arrays, meta)


def load_journey_entry(config: ScenarioConfig, cache: Cache, progress: bool = False) -> PoolEntry:
    """A journey's pool entry, loaded or built; its repository must be in the cache already
    (``build_scenarios``, i.e. ``selfhelp build``, builds it first)."""
    def build():
        repository = load_repository(config, cache)
        if repository is None:
            raise RuntimeError(f"the repository of journey {config.seed} is not in {cache.root}; "
                               f"build_scenarios (selfhelp build) builds it first")
        return build_journey(config, repository, cache, progress=progress)[0].to_arrays()

    return cached_entry(config, cache, build)
