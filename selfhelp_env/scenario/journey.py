"""A journey of the journeys world (world v3): one scenario seed's route, drawn from the shared
repository (:mod:`selfhelp_env.scenario.repository`).

A journey's build is its route's render, features and bags (against the repository's
vocabulary), the fold-in of its topic proportions and the matrices of
:mod:`selfhelp_env.scenario.arrays`; the repository is only loaded. :func:`build_journey` returns
the journey's :class:`~selfhelp_env.scenario.entry.PoolEntry` and what a
:class:`~selfhelp_env.scenario.bundle.Scenario` also keeps (the route and its bags).
"""

from __future__ import annotations

import os
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from selfhelp_env.cache import Cache, as_cache
from selfhelp_env.evolution import EvolutionArrays
from selfhelp_env.fabmap import FabMap
from selfhelp_env.scenario.arrays import fabmap_arrays, topic_arrays
from selfhelp_env.scenario.config import ScenarioConfig
from selfhelp_env.scenario.entry import PoolEntry
from selfhelp_env.scenario.repository import Repository, repository_key
from selfhelp_env.world import ImageSet, render_world
from selfhelp_env.world.groundtruth import GroundTruthRule, check_loop_closures

if TYPE_CHECKING:
    from selfhelp_env.vision import BagOfWords

__all__ = ["build_journey", "journey_entry", "route_source"]


def route_source(config: ScenarioConfig) -> str:
    """The name of journey ``config.seed``'s route images in the vision cache keys."""
    from selfhelp_env.vision import world_source_key

    return world_source_key("citycentre", config.world, config.seed)


def build_journey(config: ScenarioConfig, repository: Repository, cache: Cache | str | os.PathLike[str] | None = None,
                  progress: bool = False, timings: dict[str, float] | None = None
                  ) -> tuple[PoolEntry, ImageSet, BagOfWords]:
    """Render (or load) journey ``config.seed`` and compute its arrays against ``repository``:
    ``(entry, route, route_bags)``. ``timings`` receives the seconds of each step."""
    from selfhelp_env.vision import build_bags  # OpenCV and faiss: loaded when a journey is built

    if not config.world.shared_repository:
        raise ValueError(f"layout={config.world.layout!r}: a journey belongs to layout='journeys'")
    if repository.key != repository_key(config):
        raise ValueError(f"repository {repository.key} was built for other settings than journey {config.seed}'s "
                         f"(its repository is {repository_key(config)})")
    cache = as_cache(cache)
    t0 = time.perf_counter()
    route = render_world("citycentre", config.world, config.seed, cache=cache, progress=progress)
    check_loop_closures(route.gt_pairs, f"journey {config.seed}", GroundTruthRule.from_world_config(config.world).describe(),
                        config.fabmap.exclude_window)
    t1 = time.perf_counter()
    route_bags = build_bags(route, repository.vocabulary, config.vision, cache, source_key=route_source(config),
                            progress=progress)
    t2 = time.perf_counter()
    topic_part = topic_arrays(repository.lda, repository.retrieval, route_bags.counts, repository.bags.counts,
                              config.topics)
    t3 = time.perf_counter()
    fab_part = fabmap_arrays(FabMap(repository.tree, config.fabmap), route_bags.counts, repository.bags.counts)
    t4 = time.perf_counter()
    if timings is not None:
        timings.update(route_s=t1 - t0, bags_s=t2 - t1, topics_s=t3 - t2, fabmap_s=t4 - t3, total_s=t4 - t0)
    return journey_entry(config, repository, route, route_bags, {**topic_part, **fab_part}), route, route_bags


def journey_entry(config: ScenarioConfig, repository: Repository, route: ImageSet, route_bags: BagOfWords,
                  arrays: dict[str, Any]) -> PoolEntry:
    """The pool entry of a journey from its route, bags and the arrays of
    :mod:`selfhelp_env.scenario.arrays`."""
    f64 = lambda a: np.asarray(a, dtype=np.float64)  # noqa: E731
    evo = EvolutionArrays(
        route_repo_log_perplexity=f64(arrays["route_repo_log_perplexity"]),
        route_repo_loglik=f64(arrays["route_repo_loglik"]),
        route_loc_loglik=f64(arrays["route_loc_loglik"]),
        route_sections=np.asarray(route.sections, np.int64),
        gt_pairs=np.asarray(route.gt_pairs, np.int64),
        exclude_window=int(config.fabmap.exclude_window),
        repo_route_log_perplexity=f64(arrays["repo_route_log_perplexity"]),
        route_lengths=route_bags.words_per_image(),
        tolerant_pairs=np.asarray(route.tolerant_pairs, np.int64),
    )
    labels = repository.labels
    return PoolEntry(seed=config.seed, arrays=evo, route_theta=f64(arrays["route_theta"]), repo_theta=repository.theta,
                     vocab_size=int(repository.vocabulary.size), route_styles=np.asarray(route.styles).astype(str),
                     repo_styles=np.asarray(labels["styles"]).astype(str), route_kinds=np.asarray(route.kinds).astype(str),
                     repo_kinds=np.asarray(labels["kinds"]).astype(str), repository=repository.key)
