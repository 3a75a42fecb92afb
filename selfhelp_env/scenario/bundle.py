"""The scenario bundle: everything a run of the paper's experiment needs, for one preset and seed
(see the package docstring of :mod:`selfhelp_env.scenario`)."""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from selfhelp_env import _config
from selfhelp_env.cache import Cache, as_cache
from selfhelp_env.evolution import EvolutionArrays, EvolutionConfig, SamplingSetEvolution
from selfhelp_env.fabmap import ChowLiuTree, FabMap
from selfhelp_env.scenario.arrays import fabmap_arrays, topic_arrays
from selfhelp_env.scenario.config import SCENARIO_VERSION, WORLD_ROLES, ScenarioConfig, world_sources
from selfhelp_env.scenario.entry import PoolEntry, image_styles
from selfhelp_env.scenario.entry_cache import load_journey_entry
from selfhelp_env.scenario.repository import build_repository, repository_key
from selfhelp_env.topics import LDA, RetrievalModel, fit_cached
from selfhelp_env.world import ImageSet, render_world
from selfhelp_env.world.groundtruth import GroundTruthRule, check_loop_closures

if TYPE_CHECKING:
    from selfhelp_env.vision import BagOfWords, Vocabulary

log = logging.getLogger(__name__)

__all__ = ["Scenario"]


@dataclass(eq=False)
class Scenario:
    """Everything a run needs, built by :meth:`build` or :meth:`from_images` (see the module
    docstring). ``college`` and ``college_bags`` are ``None`` when no college set was given;
    ``sources`` holds the cache names of the image sets by role; ``timings`` the wall seconds of
    each stage (``world``, ``vision``, ``topics``, ``fabmap``, ``total``) and the CPU seconds of
    this process, all threads (``world_cpu``, ...), for this build (cache hits are cheap); a
    journey of the shared repository (world v3) has ``repository`` (with ``repository_shards``,
    ``repository_lda``, ... when it was built here), ``journey``, ``college``, ``total`` and
    ``total_cpu``."""

    config: ScenarioConfig
    repository: ImageSet
    college: ImageSet | None
    route: ImageSet
    vocabulary: Vocabulary
    repo_bags: BagOfWords
    college_bags: BagOfWords | None
    route_bags: BagOfWords
    lda: LDA
    repo_theta: np.ndarray
    route_theta: np.ndarray
    retrieval: RetrievalModel
    tree: ChowLiuTree
    fabmap: FabMap
    route_repo_log_perplexity: np.ndarray
    repo_route_log_perplexity: np.ndarray
    route_repo_loglik: np.ndarray
    route_loc_loglik: np.ndarray
    sources: dict[str, str] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    cache: Cache | None = None

    # -- the evolution loop ----------------------------------------------------------------

    def evolution_arrays(self) -> EvolutionArrays:
        """The plain-array bundle Algorithm 1 runs on (the route's strict and tolerant
        ground-truth pairs). FAB-MAP settings the evolution cannot honour were already refused by
        ``ScenarioConfig`` (``FabmapConfig.check_evolution_settings``)."""
        return EvolutionArrays(
            route_repo_log_perplexity=self.route_repo_log_perplexity,
            route_repo_loglik=self.route_repo_loglik,
            route_loc_loglik=self.route_loc_loglik,
            route_sections=np.asarray(self.route.sections, dtype=np.int64),
            gt_pairs=np.asarray(self.route.gt_pairs, dtype=np.int64),
            exclude_window=int(self.config.fabmap.exclude_window),
            repo_route_log_perplexity=self.repo_route_log_perplexity,
            route_lengths=self.route_bags.words_per_image(),
            tolerant_pairs=np.asarray(self.route.tolerant_pairs, dtype=np.int64),  # ImageSet fills it
        )

    def evolution(self, config: EvolutionConfig | None = None, rng: np.random.Generator | int | None = None) -> SamplingSetEvolution:
        """A :class:`SamplingSetEvolution` on this scenario (config defaults to the scenario's)."""
        if getattr(self, "_arrays", None) is None:
            self._arrays = self.evolution_arrays()
        return SamplingSetEvolution(self._arrays, config or self.config.evolution, rng=rng)

    def pool_entry(self) -> PoolEntry:
        """What a :class:`~selfhelp_env.scenario.pool.ScenarioPool` keeps of this scenario (see :class:`PoolEntry`)."""
        return PoolEntry(
            seed=self.config.seed,
            arrays=self.evolution_arrays(),
            route_theta=self.route_theta,
            repo_theta=self.repo_theta,
            vocab_size=int(self.vocabulary.size),
            route_styles=image_styles(self.route),
            repo_styles=image_styles(self.repository),
            route_kinds=np.asarray(self.route.kinds).astype(str),
            repo_kinds=np.asarray(self.repository.kinds).astype(str),
            repository=repository_key(self.config) if self.config.world.shared_repository else "",
        )

    # -- building --------------------------------------------------------------------------

    @classmethod
    def build(cls, config: ScenarioConfig, cache: Cache | str | os.PathLike[str] | None = None, progress: bool = False,
              college: bool = True, workers: int = 1) -> Scenario:
        """Render the worlds (each cached) and :meth:`from_images` them. ``college=False`` skips
        the college set (only the paper's Fig. 7 uses it; pools do not). ``workers``: the spawned
        processes that build a shared repository's shards when it is not in the cache yet
        (:func:`build_repository`; its contents do not depend on them)."""
        if not isinstance(config, ScenarioConfig):
            raise ValueError(f"config={config!r} must be a ScenarioConfig")
        _config.check_choice("college", college, (True, False))
        workers = _config.check_int("workers", workers, 1, 1024)
        cache = as_cache(cache)
        if config.world.shared_repository:
            return cls._journey(config, cache, progress, college, workers)
        t, c = time.perf_counter(), time.process_time()
        names = [n for r, n in WORLD_ROLES.items() if college or r != "college"]
        worlds = {n: render_world(n, config.world, config.seed, cache=cache, progress=progress) for n in names}
        world_s, world_cpu = time.perf_counter() - t, time.process_time() - c
        scn = cls.from_images(config, worlds["urban"], worlds["citycentre"], college=worlds.get("college"),
                              cache=cache, progress=progress, source_keys=world_sources(config))
        scn.timings = {"world": world_s, "world_cpu": world_cpu, **scn.timings}
        scn.timings["total"] += world_s
        scn.timings["total_cpu"] += world_cpu
        return scn

    @classmethod
    def _journey(cls, config: ScenarioConfig, cache: Cache, progress: bool, college: bool, workers: int = 1) -> Scenario:
        """A journey of the shared repository (world v3): the repository built or loaded once, the
        journey's pool entry (its arrays), its route and bags from the cache."""
        from selfhelp_env import vision  # OpenCV and faiss: loaded when a scenario is built

        t, c = time.perf_counter(), time.process_time()
        built: dict[str, Any] = {}
        repository = build_repository(config, cache, workers, progress=progress, timings=built)
        t_repo = time.perf_counter()
        entry = load_journey_entry(config, cache, progress=progress)
        world = config.world
        sources = world_sources(config)
        route = render_world("citycentre", world, config.seed, cache=cache, progress=progress)
        route_bags = vision.build_bags(route, repository.vocabulary, config.vision, cache, source_key=sources["route"])
        t_journey = time.perf_counter()
        college_set = college_bags = None
        if college:
            college_set = render_world("college", world, world.repository_seed, cache=cache, progress=progress)
            college_bags = vision.build_bags(college_set, repository.vocabulary, config.vision, cache,
                                         source_key=sources["college"])
        arrays = entry.arrays
        assert arrays.repo_route_log_perplexity is not None  # a journey's entry has it (build_journey)
        wall, cpu = time.perf_counter() - t, time.process_time() - c
        # the phases of this build: the shared repository (built or loaded; the seconds of its build
        # phases when it was built here), the journey's entry, route and bags, the college set
        timings = {"repository": t_repo - t, "journey": t_journey - t_repo, "college": t + wall - t_journey,
                   **{f"repository_{k[:-2]}": float(v) for k, v in built.items()
                      if k.endswith("_s") and k != "total_s"},
                   "total": wall, "total_cpu": cpu}
        return cls(config=config, repository=repository.image_set(), college=college_set, route=route,
                   vocabulary=repository.vocabulary, repo_bags=repository.bags, college_bags=college_bags,
                   route_bags=route_bags, lda=repository.lda, repo_theta=repository.theta,
                   route_theta=np.asarray(entry.route_theta), retrieval=repository.retrieval, tree=repository.tree,
                   fabmap=FabMap(repository.tree, config.fabmap),
                   route_repo_log_perplexity=arrays.route_repo_log_perplexity,
                   repo_route_log_perplexity=arrays.repo_route_log_perplexity,
                   route_repo_loglik=arrays.route_repo_loglik, route_loc_loglik=arrays.route_loc_loglik,
                   sources=sources, timings=timings, cache=cache)

    @classmethod
    def from_images(
        cls,
        config: ScenarioConfig,
        repository: ImageSet,
        route: ImageSet,
        college: ImageSet | None = None,
        cache: Cache | str | os.PathLike[str] | None = None,
        progress: bool = False,
        source_keys: Mapping[str, str] | None = None,
    ) -> Scenario:
        """Everything after rendering: vocabulary, bags, topics, fold-in, perplexities, Chow-Liu
        tree and FAB-MAP matrices (each step cached) for given image sets.

        ``repository`` (topics, vocabulary and Chow-Liu tree are learnt on it), ``route`` (the
        observed images with ``sections`` and ``gt_pairs``) and the optional ``college`` set are
        :class:`~selfhelp_env.world.ImageSet` s (rendered or from a folder). ``source_keys`` maps
        ``"repository"``, ``"route"``, ``"college"`` to a string naming each set's images in the
        cache keys; a set without one is named by its ``cache_key`` attribute or else the SHA-256
        of its pixels (:func:`selfhelp_env.vision.images_key`), so different images never share
        cached features. Only ``config``'s vision, topics and FAB-MAP parts are used here.
        """
        from selfhelp_env import vision  # OpenCV and faiss: loaded when a scenario is built

        if not isinstance(config, ScenarioConfig):
            raise ValueError(f"config={config!r} must be a ScenarioConfig")
        sets = {"repository": repository, "route": route, "college": college}
        for role in ("repository", "route"):
            given = sets[role]
            if given is None or not len(given):
                raise ValueError(f"{role}={given!r} must be a non-empty image set")
        check_loop_closures(route.gt_pairs, f"route {route.name!r}", f"route.gt_pairs (its mask, or "
                            f"{GroundTruthRule.from_world_config(config.world).describe()})", config.fabmap.exclude_window)
        source_keys = dict(source_keys or {})
        unknown = sorted(set(source_keys) - set(WORLD_ROLES))
        if unknown:
            raise ValueError(f"source_keys has unknown roles {unknown}; allowed: {', '.join(WORLD_ROLES)}")
        sources = {role: vision.images_source(im, source_keys.get(role)) for role, im in sets.items() if im is not None}
        cache = as_cache(cache)
        vc, tc, fc = config.vision, config.topics, config.fabmap
        timings: dict[str, float] = {}
        t_all = time.perf_counter()

        def timed(name, fn):
            t, c = time.perf_counter(), time.process_time()
            out = fn()
            timings[name] = timings.get(name, 0.0) + time.perf_counter() - t
            timings[f"{name}_cpu"] = timings.get(f"{name}_cpu", 0.0) + time.process_time() - c
            return out

        # vocabulary learnt on the repository; bags of every set
        vocab = timed("vision", lambda: vision.build_vocabulary(repository, vc, cache, source_key=sources["repository"],
                                                                progress=progress))
        bags = {role: timed("vision", lambda im=im, role=role: vision.build_bags(im, vocab, vc, cache, source_key=sources[role],
                                                                                     progress=progress))
                for role, im in sets.items() if im is not None}
        repo_bags, route_bags = bags["repository"], bags["route"]
        # topic model on the repository (content-hashed cache), fold-in of the route, perplexities
        lda = timed("topics", lambda: fit_cached(repo_bags.counts, tc, cache, key_parts=("repository",), progress=progress))
        retrieval = RetrievalModel.from_lda(lda, repo_bags.counts, lam=tc.lam, mu=tc.mu)
        # the arrays depend on the repository and the route only (not on the college set)
        base_key = (SCENARIO_VERSION, {r: sources[r] for r in ("repository", "route")}, vc)
        key_topics = _config.config_key("scenario-topics", base_key, tc)

        def build_topic_arrays():
            return topic_arrays(lda, retrieval, route_bags.counts, repo_bags.counts, tc), {}

        topic_part, _ = timed("topics", lambda: cache.get_or_build("scenario-arrays", key_topics, build_topic_arrays))

        # FAB-MAP: Chow-Liu tree on the repository; likelihood matrices
        repo_bin, route_bin = repo_bags.binary(), route_bags.binary()
        tree = timed("fabmap", lambda: ChowLiuTree.fit_cached(
            repo_bin, None, cache, key_parts=("scenario-repository",)))
        fab = FabMap(tree, fc)
        key_fab = _config.config_key("scenario-fabmap", base_key, fc)

        def build_fab_arrays():
            return fabmap_arrays(fab, route_bin, repo_bin), {}

        fab_part, _ = timed("fabmap", lambda: cache.get_or_build("scenario-arrays", key_fab, build_fab_arrays))
        timings["total"] = time.perf_counter() - t_all
        timings["total_cpu"] = sum(v for k, v in timings.items() if k.endswith("_cpu"))
        log.info("scenario %s seed %d: %s", config.preset, config.seed,
                 ", ".join(f"{k} {v:.1f}s" for k, v in timings.items() if not k.endswith("_cpu")))
        f64 = lambda a: np.asarray(a, dtype=np.float64)  # noqa: E731
        return cls(
            config=config,
            repository=repository,
            college=college,
            route=route,
            vocabulary=vocab,
            repo_bags=repo_bags,
            college_bags=bags.get("college"),
            route_bags=route_bags,
            lda=lda,
            repo_theta=f64(lda.doc_topic_),
            route_theta=f64(topic_part["route_theta"]),
            retrieval=retrieval,
            tree=tree,
            route_repo_log_perplexity=f64(topic_part["route_repo_log_perplexity"]),
            repo_route_log_perplexity=f64(topic_part["repo_route_log_perplexity"]),
            route_repo_loglik=f64(fab_part["route_repo_loglik"]),
            route_loc_loglik=f64(fab_part["route_loc_loglik"]),
            fabmap=fab,
            sources=sources,
            timings=timings,
            cache=cache,
        )
