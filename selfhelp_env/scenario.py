"""One cached bundle of everything a run of the paper's experiment needs.

:class:`Scenario` holds, for one preset and seed: the urban repository, the college set, the
citycentre route (sections and ground truth), the visual vocabulary (learnt on the repository),
the bags of words of all three sets, the LDA topic model learnt on the repository, the topic
proportions of repository and route images (route: fold-in, Eq. 5), the language-model retrieval
model on the repository (Eq. 6, 7), the Chow-Liu tree (learnt on the repository) and the FAB-MAP
likelihood matrices the evolution loop needs:

- ``route_repo_log_perplexity`` (N_route, D_repo): ``-log P(d_q | d_j) / N_q``
- ``repo_route_log_perplexity`` (D_repo, N_route): the reverse (repository image under a route
  image's document model, for the ``"most_perplexing"`` removal rule)
- ``route_repo_loglik`` (N_route, D_repo): FAB-MAP ``log p(Z_q | L_j)``, L_j made from repository j
- ``route_loc_loglik`` (N_route, N_route): FAB-MAP ``log p(Z_i | L_j)`` between route images

:meth:`Scenario.evolution_arrays` packs them into the plain-array bundle of
:mod:`selfhelp_env.evolution`; :meth:`Scenario.evolution` gives a ready
:class:`~selfhelp_env.evolution.SamplingSetEvolution`.

Caching: every artefact goes through one :class:`~selfhelp_env.cache.Cache`: rendered worlds
(kind ``world``), features, vocabulary and bags (``vision-*``), the topic model
(``topics.fit_cached``, kind ``lda``, keyed on the count matrix's content), the Chow-Liu tree
(``ChowLiuTree.fit_cached``, ``chowliu``), and this module's fold-in, perplexity and FAB-MAP
matrices (``scenario-arrays``, keyed on the world sources and the vision, topic and FAB-MAP
configs), so a second :meth:`Scenario.build` only loads arrays (about a second on ``small``).

:meth:`Scenario.build` renders the worlds and calls :meth:`Scenario.from_images`, which does
everything after rendering for any image sets (rendered worlds or folders of real images).

Pools: :meth:`Scenario.pool` gives a :class:`ScenarioPool` of many seeds, each a
:class:`PoolEntry` (Algorithm 1's arrays, topic proportions, styles) memory-mapped from a cache
entry of kind ``scenario-pool``; :func:`build_scenarios` builds missing entries in spawned
processes (``selfhelp build --preset small --seeds train --workers 2``). Seeds are named by
:data:`SPLITS` (``train`` 0-15 for tuning and training, ``heldout`` 1000-1015 for final
comparisons only) and parsed by :func:`resolve_seeds`.

Usage::

    cfg = ScenarioConfig.from_preset("small", seed=0)              # or overrides: vocab_size=500
    scn = Scenario.build(cfg, cache=None, progress=True)
    evo = scn.evolution(rng=0)                                      # Algorithm 1 on this scenario
    pool = Scenario.pool("small", "train", workers=2)              # 16 scenarios, built if missing
    entry = pool.get(3)                                             # PoolEntry; entry.arrays -> Algorithm 1
"""

from __future__ import annotations

import dataclasses
import logging
import time
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from selfhelp_env import _config
from selfhelp_env.cache import Cache, as_cache
from selfhelp_env.evolution import EvolutionArrays, EvolutionConfig, SamplingSetEvolution

log = logging.getLogger(__name__)

SCENARIO_VERSION = "2"

__all__ = ["SCENARIO_VERSION", "SPLITS", "WORLD_ROLES", "PoolEntry", "Scenario", "ScenarioConfig", "ScenarioPool",
           "build_scenarios", "pool_key", "resolve_seeds", "world_sources"]

#: Named scenario seed ranges: agents and settings are tuned on ``train`` only; ``heldout`` is for
#: the final comparisons and is never used for tuning.
SPLITS: dict[str, tuple[int, ...]] = {"train": tuple(range(0, 16)), "heldout": tuple(range(1000, 1016))}

#: The scenario's image sets (roles) and the simulated world that provides each.
WORLD_ROLES: dict[str, str] = {"repository": "urban", "route": "citycentre", "college": "college"}


def resolve_seeds(spec: Any, arg: str = "seeds") -> tuple[int, ...]:
    """Scenario seeds from a split name (``"train"``, ``"heldout"``), a range ``"A-B"`` (both
    ends included), a comma list ``"0,3,5"``, an int or a sequence of ints; order kept, no
    duplicates allowed. Errors name ``arg`` (e.g. ``"--seeds"``)."""
    if isinstance(spec, str):
        text = spec.strip()
        if text in SPLITS:
            return SPLITS[text]
        seeds: list[int] = []
        for part in text.split(","):
            part = part.strip()
            a, sep, b = part.partition("-")
            try:
                if sep:
                    lo, hi = int(a), int(b)
                    if hi < lo:
                        raise ValueError
                    seeds.extend(range(lo, hi + 1))
                else:
                    seeds.append(int(part))
            except ValueError:
                raise ValueError(
                    f"{arg}={spec!r} is not a seed spec; allowed: a split name ({', '.join(SPLITS)}), "
                    f"'A-B' with A <= B, a comma list '0,3,5', an int or a sequence of ints"
                ) from None
    elif isinstance(spec, (int, np.integer)) and not isinstance(spec, bool):
        seeds = [int(spec)]
    elif isinstance(spec, Sequence) or isinstance(spec, np.ndarray):
        seeds = list(spec)
    else:
        raise ValueError(f"{arg}={spec!r} must be a split name, 'A-B', an int or a sequence of ints")
    out = tuple(_config.check_int(f"{arg} entry", s, 0) for s in seeds)
    if not out:
        raise ValueError(f"{arg}={spec!r} gives no seeds")
    if len(set(out)) != len(out):
        raise ValueError(f"{arg}={spec!r} repeats a seed; each scenario seed may appear once")
    return out


# ----------------------------------------------------------------------------------------------
# configuration


_PARTS = ("world", "vision", "topics", "fabmap", "evolution")


def _part_classes() -> dict[str, type]:
    from selfhelp_env.fabmap import FabmapConfig
    from selfhelp_env.topics import TopicConfig
    from selfhelp_env.vision import VisionConfig
    from selfhelp_env.world import WorldConfig

    return {
        "world": WorldConfig,
        "vision": VisionConfig,
        "topics": TopicConfig,
        "fabmap": FabmapConfig,
        "evolution": EvolutionConfig,
    }


@dataclass(frozen=True)
class ScenarioConfig:
    """The configurations of every stage for one scenario, plus its seed.

    Build with :meth:`from_preset`; ``seed`` seeds the three worlds (the world stage mixes in each
    world's name) and, unless overridden, becomes ``vision.seed`` (vocabulary) and
    ``topics.seed`` (Gibbs chain and fold-in).
    """

    preset: str
    seed: int
    world: Any
    vision: Any
    topics: Any
    fabmap: Any
    evolution: EvolutionConfig

    def __post_init__(self) -> None:
        _config.set_checked(self, preset=_config.check_preset(self.preset), seed=_config.check_int("seed", self.seed, 0))
        classes = _part_classes()
        for name in _PARTS:
            if not isinstance(getattr(self, name), classes[name]):
                raise ValueError(f"{name}={getattr(self, name)!r} must be a {classes[name].__name__}")
        self.fabmap.check_evolution_settings()  # a FAB-MAP setting Algorithm 1 cannot honour fails here
        if self.evolution.n_cycles > self.world.n_sections:
            raise ValueError(
                f"n_cycles={self.evolution.n_cycles} exceeds the route's n_sections={self.world.n_sections}; "
                f"allowed: 1..{self.world.n_sections}"
            )

    @classmethod
    def from_preset(cls, preset: str, seed: int = 0, **overrides: Any) -> "ScenarioConfig":
        """Every stage's preset with ``overrides`` applied.

        An override is either a whole part (``world=WorldConfig(...)``), a field name that exactly
        one part has (``vocab_size=500``, ``k_novel=3``), or ``part__field`` for any field
        (``vision__seed=3``).
        """
        _config.check_preset(preset)
        classes = _part_classes()
        per_part: dict[str, dict[str, Any]] = {p: {} for p in _PARTS}
        whole: dict[str, Any] = {}
        fields = {p: {f.name for f in dataclasses.fields(c)} for p, c in classes.items()}
        for key, value in overrides.items():
            if key in _PARTS:
                whole[key] = value
            elif "__" in key:
                part, fname = key.split("__", 1)
                if part not in _PARTS or fname not in fields[part]:
                    raise ValueError(f"override {key}={value!r}: unknown part or field; parts: {', '.join(_PARTS)}")
                per_part[part][fname] = value
            else:
                owners = [p for p in _PARTS if key in fields[p]]
                if not owners:
                    raise ValueError(f"override {key}={value!r} is not a field of any stage config ({', '.join(_PARTS)})")
                if len(owners) > 1:
                    raise ValueError(
                        f"override {key}={value!r} is ambiguous (a field of {', '.join(owners)}); "
                        f"write it as {owners[0]}__{key}=..."
                    )
                per_part[owners[0]][key] = value
        # the scenario seed seeds the vocabulary and the Gibbs chain unless given explicitly
        per_part["vision"].setdefault("seed", int(seed))
        per_part["topics"].setdefault("seed", int(seed))
        parts = {}
        for p in _PARTS:
            if p in whole:
                if per_part[p]:
                    raise ValueError(f"override {p}= and {p} fields {sorted(per_part[p])} together; give one")
                parts[p] = whole[p]
            else:
                parts[p] = classes[p].from_preset(preset, **per_part[p])
        return cls(preset=preset, seed=int(seed), **parts)


def world_sources(config: ScenarioConfig) -> dict[str, str]:
    """The cache names of the rendered images of each role (the worlds' own cache keys)."""
    from selfhelp_env.vision import world_source_key

    return {role: world_source_key(name, config.world, config.seed) for role, name in WORLD_ROLES.items()}



# ----------------------------------------------------------------------------------------------
# the bundle


@dataclass(eq=False)
class Scenario:
    """Everything a run needs, built by :meth:`build` or :meth:`from_images` (see the module
    docstring). ``college`` and ``college_bags`` are ``None`` when no college set was given;
    ``sources`` holds the cache names of the image sets by role; ``timings`` the wall seconds of
    each stage (``world``, ``vision``, ``topics``, ``fabmap``, ``total``) and the CPU seconds of
    this process, all threads (``world_cpu``, ...), for this build (cache hits are cheap)."""

    config: ScenarioConfig
    repository: Any
    college: Any
    route: Any
    vocabulary: Any
    repo_bags: Any
    college_bags: Any
    route_bags: Any
    lda: Any
    repo_theta: np.ndarray
    route_theta: np.ndarray
    retrieval: Any
    tree: Any
    fabmap: Any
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

    def pool_entry(self) -> "PoolEntry":
        """What a :class:`ScenarioPool` keeps of this scenario (see :class:`PoolEntry`)."""
        return PoolEntry(
            seed=self.config.seed,
            arrays=self.evolution_arrays(),
            route_theta=self.route_theta,
            repo_theta=self.repo_theta,
            vocab_size=int(self.vocabulary.size),
            route_styles=_styles(self.route),
            repo_styles=_styles(self.repository),
        )

    @classmethod
    def pool(cls, preset: str, seeds: Any, cache: Cache | str | None = None, workers: int = 1,
             progress: bool = False, **overrides: Any) -> "ScenarioPool":
        """The scenarios of ``preset`` for ``seeds`` (see :func:`resolve_seeds`: ``"train"``,
        ``"0-15"``, ...), with ``overrides`` as in :meth:`ScenarioConfig.from_preset`, loaded
        memory-mapped from the cache; missing ones are built first by :func:`build_scenarios`
        with ``workers`` spawned processes."""
        return ScenarioPool(preset, seeds, cache=cache, workers=workers, progress=progress, **overrides)

    # -- building --------------------------------------------------------------------------

    @classmethod
    def build(cls, config: ScenarioConfig, cache: Cache | str | None = None, progress: bool = False,
              college: bool = True) -> "Scenario":
        """Render the worlds (each cached) and :meth:`from_images` them. ``college=False`` skips
        the college set (only the paper's Fig. 7 uses it; pools do not)."""
        from selfhelp_env import world as wd

        if not isinstance(config, ScenarioConfig):
            raise ValueError(f"config={config!r} must be a ScenarioConfig")
        _config.check_choice("college", college, (True, False))
        cache = as_cache(cache)
        t, c = time.perf_counter(), time.process_time()
        names = [n for r, n in WORLD_ROLES.items() if college or r != "college"]
        worlds = {n: wd.render_world(n, config.world, config.seed, cache=cache, progress=progress) for n in names}
        world_s, world_cpu = time.perf_counter() - t, time.process_time() - c
        scn = cls.from_images(config, worlds["urban"], worlds["citycentre"], college=worlds.get("college"),
                              cache=cache, progress=progress, source_keys=world_sources(config))
        scn.timings = {"world": world_s, "world_cpu": world_cpu, **scn.timings}
        scn.timings["total"] += world_s
        scn.timings["total_cpu"] += world_cpu
        return scn

    @classmethod
    def from_images(
        cls,
        config: ScenarioConfig,
        repository: Any,
        route: Any,
        college: Any = None,
        cache: Cache | str | None = None,
        progress: bool = False,
        source_keys: Mapping[str, str] | None = None,
    ) -> "Scenario":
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
        from selfhelp_env import fabmap as fm
        from selfhelp_env import topics as tp
        from selfhelp_env import vision as vs

        if not isinstance(config, ScenarioConfig):
            raise ValueError(f"config={config!r} must be a ScenarioConfig")
        sets = {"repository": repository, "route": route, "college": college}
        for role in ("repository", "route"):
            if sets[role] is None or not len(sets[role]):
                raise ValueError(f"{role}={sets[role]!r} must be a non-empty image set")
        source_keys = dict(source_keys or {})
        unknown = sorted(set(source_keys) - set(WORLD_ROLES))
        if unknown:
            raise ValueError(f"source_keys has unknown roles {unknown}; allowed: {', '.join(WORLD_ROLES)}")
        sources = {role: vs.images_source(im, source_keys.get(role)) for role, im in sets.items() if im is not None}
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
        vocab = timed("vision", lambda: vs.build_vocabulary(repository, vc, cache, source_key=sources["repository"],
                                                                progress=progress))
        bags = {role: timed("vision", lambda im=im, role=role: vs.build_bags(im, vocab, vc, cache, source_key=sources[role],
                                                                                     progress=progress))
                for role, im in sets.items() if im is not None}
        repo_bags, route_bags = bags["repository"], bags["route"]
        # topic model on the repository (content-hashed cache), fold-in of the route, perplexities
        lda = timed("topics", lambda: tp.fit_cached(repo_bags.counts, tc, cache, key_parts=("repository",), progress=progress))
        retrieval = tp.RetrievalModel.from_lda(lda, repo_bags.counts, lam=tc.lam, mu=tc.mu)
        # the arrays depend on the repository and the route only (not on the college set)
        base_key = (SCENARIO_VERSION, {r: sources[r] for r in ("repository", "route")}, vc)
        key_topics = _config.config_key("scenario-topics", base_key, tc)

        def build_topic_arrays():
            route_theta = lda.transform(route_bags.counts, n_iter=tc.fold_in_iter, seed=tc.seed)
            route_model = tp.RetrievalModel(lda.topic_word_, route_theta, route_bags.counts, lam=tc.lam, mu=tc.mu)
            return {
                "route_theta": route_theta,
                "route_repo_log_perplexity": retrieval.log_perplexity(route_bags.counts),
                "repo_route_log_perplexity": route_model.log_perplexity(repo_bags.counts),
            }, {}

        topic_arrays, _ = timed("topics", lambda: cache.get_or_build("scenario-arrays", key_topics, build_topic_arrays))

        # FAB-MAP: Chow-Liu tree on the repository; likelihood matrices
        repo_bin, route_bin = repo_bags.binary(), route_bags.binary()
        tree = timed("fabmap", lambda: fm.ChowLiuTree.fit_cached(
            repo_bin, None, cache, key_parts=("scenario-repository",)))
        fab = fm.FabMap(tree, fc)
        key_fab = _config.config_key("scenario-fabmap", base_key, fc)

        def build_fab_arrays():
            return {
                "route_repo_loglik": fab.loglik_matrix(route_bin, repo_bin),
                "route_loc_loglik": fab.loglik_matrix(route_bin, route_bin),
            }, {}

        fab_arrays, _ = timed("fabmap", lambda: cache.get_or_build("scenario-arrays", key_fab, build_fab_arrays))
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
            route_theta=f64(topic_arrays["route_theta"]),
            retrieval=retrieval,
            tree=tree,
            route_repo_log_perplexity=f64(topic_arrays["route_repo_log_perplexity"]),
            repo_route_log_perplexity=f64(topic_arrays["repo_route_log_perplexity"]),
            route_repo_loglik=f64(fab_arrays["route_repo_loglik"]),
            route_loc_loglik=f64(fab_arrays["route_loc_loglik"]),
            fabmap=fab,
            sources=sources,
            timings=timings,
            cache=cache,
        )


# ----------------------------------------------------------------------------------------------
# pools: many scenarios, as the arrays an environment draws from

POOL_KIND = "scenario-pool"


def _styles(images: Any) -> np.ndarray:
    styles = getattr(images, "styles", None)
    return np.asarray(images.themes if styles is None else styles).astype(str)


@dataclass(frozen=True, eq=False)
class PoolEntry:
    """One scenario of a pool: Algorithm 1's arrays plus what an agent may observe.

    ``arrays`` (:class:`~selfhelp_env.evolution.EvolutionArrays`), ``route_theta`` ``(N, T)`` and
    ``repo_theta`` ``(D, T)`` topic proportions, ``vocab_size``, and the town style of every route
    and repository image (``route_styles`` ``(N,)``, ``repo_styles`` ``(D,)`` str). Arrays loaded
    from a pool are read-only memory maps of the cache files.
    """

    seed: int
    arrays: EvolutionArrays
    route_theta: np.ndarray
    repo_theta: np.ndarray
    vocab_size: int
    route_styles: np.ndarray
    repo_styles: np.ndarray

    def __post_init__(self) -> None:
        n, d = self.arrays.route_repo_log_perplexity.shape
        if self.route_theta.ndim != 2 or self.route_theta.shape[0] != n or self.repo_theta.shape != (d, self.route_theta.shape[1]):
            raise ValueError(f"route_theta {self.route_theta.shape} and repo_theta {self.repo_theta.shape} do not fit "
                             f"{n} route and {d} repository images with one topic count")
        if self.route_styles.shape != (n,) or self.repo_styles.shape != (d,):
            raise ValueError(f"route_styles {self.route_styles.shape} / repo_styles {self.repo_styles.shape}: "
                             f"expected ({n},) and ({d},)")

    def to_arrays(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """``(arrays, meta)`` for the cache; :meth:`from_arrays` inverts it."""
        arrays = {"route_theta": self.route_theta, "repo_theta": self.repo_theta,
                  "route_styles": self.route_styles, "repo_styles": self.repo_styles}
        meta: dict[str, Any] = {"seed": int(self.seed), "vocab_size": int(self.vocab_size), "evolution": {}}
        for f in dataclasses.fields(EvolutionArrays):
            value = getattr(self.arrays, f.name)
            if isinstance(value, np.ndarray):
                arrays[f"evolution.{f.name}"] = value
            elif value is not None:
                meta["evolution"][f.name] = value
        return arrays, meta

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any]) -> "PoolEntry":
        evo = {name.split(".", 1)[1]: a for name, a in arrays.items() if name.startswith("evolution.")}
        return cls(
            seed=int(meta["seed"]),
            arrays=EvolutionArrays(**evo, **meta["evolution"]),
            route_theta=arrays["route_theta"],
            repo_theta=arrays["repo_theta"],
            vocab_size=int(meta["vocab_size"]),
            route_styles=arrays["route_styles"],
            repo_styles=arrays["repo_styles"],
        )


def pool_key(config: ScenarioConfig) -> str:
    """The cache key of a scenario's pool entry: the configs its arrays depend on (world, vision,
    topics, FAB-MAP; not the evolution settings, which only the loop reads), its worlds' own keys
    (world version) and the layout of :class:`EvolutionArrays` (a new field rebuilds old entries)."""
    from selfhelp_env.vision.build import VERSION as VISION_VERSION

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
    import os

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
        from tqdm.auto import tqdm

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
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed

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
        return f"ScenarioPool({self.preset!r}, seeds={_seed_text(self.seeds)}, cache={self.cache.root})"

    def get(self, seed: int) -> PoolEntry:
        """The entry of scenario ``seed`` (``ValueError`` if it is not in the pool)."""
        entry = self._entries.get(seed) if isinstance(seed, (int, np.integer)) else None
        if entry is None:
            raise ValueError(f"seed={seed!r} is not in this pool; allowed: {_seed_text(self.seeds)}")
        return entry


def _seed_text(seeds: tuple[int, ...]) -> str:
    if len(seeds) > 2 and seeds == tuple(range(seeds[0], seeds[-1] + 1)):
        return f"{seeds[0]}-{seeds[-1]}"
    return ", ".join(map(str, seeds))
