"""What the SamplingSet environments need from a scenario, loaded once per process.

A :class:`EnvBackend` is the read-only part of an episode: the :class:`EvolutionArrays` bundle that
drives Algorithm 1, the topic mixes of route and repository images (observations), the route's
images (rendering only) and the vocabulary size (to normalise perplexities). Two sources:

- ``"scenario"``: :meth:`selfhelp_env.scenario.Scenario.build` (everything cached on disk; the first
  call in a process loads or builds it, later calls reuse the in-memory copy).
- ``"synthetic"``: :meth:`EvolutionArrays.synthetic` with the preset's sizes plus seeded Dirichlet
  topic mixes. No rendering, no LDA: for tests, smoke runs and benchmarks of the env machinery.

``SamplingSet-v1`` takes a pool (:func:`get_pool`): ``"scenario"`` pools are
:class:`~selfhelp_env.scenario.ScenarioPool` entries (memory-mapped, no images), ``"folder"`` is
one scenario from the robot's own image folders (:func:`folder_backend`).

Backends are keyed by ``(source, preset, scenario_seed, cache root, world)`` in a process-level
dict, so environments created in spawned vector-env workers each load their own copy (from the
disk cache) instead of receiving it by pickle. ``world`` holds ``WorldConfig`` overrides: v0 and v1
run on the world they were measured on, :data:`EARLIER_WORLD` (world-v4, a repository per
scenario seed).
"""

from __future__ import annotations

import logging
import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from selfhelp_env import _config
from selfhelp_env.envs._common import synthetic_sizes
from selfhelp_env.envs._loading import ProcessCache, cache_root
from selfhelp_env.evolution import EvolutionArrays
from selfhelp_env.scenario import FOLDER_OVERRIDES, Scenario, ScenarioConfig, ScenarioPool, resolve_seeds
from selfhelp_env.topics.novelty import retrieval_distribution
from selfhelp_env.world import load_collections

log = logging.getLogger(__name__)

SOURCES = ("scenario", "synthetic")
#: sources of SamplingSet-v1 (``"folder"``: the robot's own images, see :func:`folder_backend`)
POOL_SOURCES = ("scenario", "synthetic", "folder")
#: The world of SamplingSet-v0 and -v1 (``WorldConfig`` overrides): world-v4, the world their
#: budgets, costs and results were measured on.
EARLIER_WORLD: dict[str, Any] = {"layout": "towns"}


def _world_items(world: dict[str, Any] | None) -> tuple[tuple[str, Any], ...]:
    return tuple(sorted((world or {}).items()))


def _world_overrides(world: dict[str, Any] | None) -> dict[str, Any]:
    """``ScenarioConfig.from_preset`` overrides of the ``WorldConfig`` overrides ``world``."""
    return {f"world__{k}": v for k, v in (world or {}).items()}


@dataclass(frozen=True, eq=False)
class EnvBackend:
    """Read-only arrays behind one environment (shared by every env of a process).

    Attributes:
        arrays: the Algorithm 1 bundle (route x repository log-perplexity and FAB-MAP likelihoods).
        route_theta: ``(N, T)`` topic mix of each route image.
        repo_theta: ``(D, T)`` topic mix of each repository image.
        vocab_size: vocabulary size ``V`` (chance perplexity), used to normalise perplexities.
        route_images: ``(N, H, W, 3)`` uint8 route images, or ``None`` (synthetic).
        label: human-readable origin, for logs and renders.
    """

    arrays: EvolutionArrays
    route_theta: np.ndarray
    repo_theta: np.ndarray
    vocab_size: int
    route_images: np.ndarray | None
    label: str

    @property
    def n_topics(self) -> int:
        return int(self.route_theta.shape[1])

    @property
    def n_route(self) -> int:
        return self.arrays.n_route

    @property
    def n_repository(self) -> int:
        return self.arrays.n_repository

    @property
    def max_section_size(self) -> int:
        return int(np.bincount(self.arrays.route_sections).max())


#: every backend of this process, keyed by ``(source, preset, seed, cache root, world)``, pool entries by
#: ``("pool", preset, seed, cache root, world)``, folder scenarios by ``("folder", preset, folders..., root, world)``
_CACHE: ProcessCache[tuple[Any, ...], EnvBackend] = ProcessCache()
_BACKENDS = _CACHE.items


def get_backend(
    source: str,
    preset: str,
    scenario_seed: int,
    cache_dir: str | os.PathLike[str] | None = None,
    progress: bool = False,
    world: dict[str, Any] | None = None,
) -> EnvBackend:
    """The process-wide backend for these arguments (built or loaded on first use); ``world``:
    ``WorldConfig`` overrides (e.g. :data:`EARLIER_WORLD`)."""
    _config.check_choice("source", source, SOURCES)
    _config.check_preset(preset)
    _config.check_int("scenario_seed", scenario_seed, 0)
    key = (source, preset, int(scenario_seed), cache_root(cache_dir) if source == "scenario" else None,
           _world_items(world))

    def make() -> EnvBackend:
        if source == "synthetic":
            return synthetic_backend(preset, scenario_seed, world)
        return scenario_backend(preset, scenario_seed, cache_dir, progress=progress, world=world)

    return _CACHE.get_or_make(key, make, exclusive=True)


def clear_backends() -> None:
    """Forget every in-memory backend of this process (the disk cache is untouched)."""
    _CACHE.clear()


def synthetic_backend(preset: str, scenario_seed: int, world: dict[str, Any] | None = None) -> EnvBackend:
    """A structured random backend with the preset's sizes (see the module docstring)."""
    n_route, n_repo, n_sections, n_topics, vocab = synthetic_sizes(preset, world)
    arrays = EvolutionArrays.synthetic(
        n_route=n_route, n_repository=n_repo, n_sections=n_sections, n_themes=4, seed=scenario_seed
    )
    rng = np.random.default_rng([scenario_seed, 7])
    repo_theta = rng.dirichlet(np.full(n_topics, 0.3), size=n_repo)
    # a route image's topic mix follows the repository images that explain it
    route_theta = retrieval_distribution(arrays.route_repo_log_perplexity, 3.0) @ repo_theta
    return EnvBackend(arrays, route_theta, repo_theta, vocab, None, f"synthetic/{preset}/seed{scenario_seed}")


def scenario_backend(
    preset: str, scenario_seed: int, cache_dir: str | os.PathLike[str] | None = None, progress: bool = False,
    world: dict[str, Any] | None = None,
) -> EnvBackend:
    """Load (or build, on a cold cache) the full simulated scenario and take what the env needs."""
    config = ScenarioConfig.from_preset(preset, seed=scenario_seed, **_world_overrides(world))
    log.info("loading scenario %s seed %d (building on a cold cache)", preset, scenario_seed)
    sc = Scenario.build(config, cache=cache_dir, progress=progress, college=False)  # the env never reads it
    return _from_scenario(sc, f"scenario/{preset}/seed{scenario_seed}")


def _vocab_size(sc: Any, route_theta: np.ndarray) -> int:
    for path in (("route_bags", "vocab_size"), ("repo_bags", "vocab_size")):
        obj = sc
        for name in path:
            obj = getattr(obj, name, None)
        if obj is not None:
            return int(obj)
    voc = getattr(sc, "vocabulary", None)
    cent = getattr(voc, "centroids", None)
    if cent is not None:
        return int(np.asarray(cent).shape[0])
    raise ValueError("cannot find the vocabulary size of the scenario (route_bags.vocab_size)")


# ----------------------------------------------------------------------------------------------
# pools (SamplingSet-v1)


def get_pool(
    source: str,
    preset: str,
    seeds: Any,
    cache_dir: str | os.PathLike[str] | None = None,
    progress: bool = False,
    folders: dict[str, Any] | None = None,
    world: dict[str, Any] | None = None,
) -> dict[int, EnvBackend]:
    """The backends of a scenario pool, ``{seed: backend}`` in the order of ``seeds``.

    ``seeds`` is anything :func:`selfhelp_env.scenario.resolve_seeds` takes (``"train"``,
    ``"heldout"``, ``"0-3"``, a sequence). ``source="folder"`` is a pool of one scenario (seed 0)
    made from image folders (``folders``: ``repository``, ``route``, optional ``college``).
    ``source="scenario"`` loads :class:`selfhelp_env.scenario.ScenarioPool` entries (memory-mapped
    from the cache; missing ones are built first); they hold no images (frames draw bars). Every
    backend is loaded once per process and shared.
    """
    _config.check_choice("source", source, POOL_SOURCES)
    if source == "folder":
        return {0: folder_backend(preset, cache_dir=cache_dir, progress=progress, world=world, **(folders or {}))}
    if folders:
        raise ValueError(f"repository/route/college folders are only read with source='folder', not source={source!r}")
    seeds = resolve_seeds(seeds)
    if source == "synthetic":
        return {s: get_backend(source, preset, s, world=world) for s in seeds}
    root = cache_root(cache_dir)

    def make_missing(missing: Sequence[int]) -> dict[int, EnvBackend]:
        pool = ScenarioPool(preset, list(missing), cache=cache_dir, progress=progress,  # builds what is missing
                             **_world_overrides(world))
        built: dict[int, EnvBackend] = {}
        for s in missing:
            e = pool.get(s)
            built[s] = EnvBackend(e.arrays, np.asarray(e.route_theta, dtype=np.float64),
                                  np.asarray(e.repo_theta, dtype=np.float64), int(e.vocab_size), None,
                                  f"pool/{preset}/seed{s}")
        return built

    return _CACHE.load({s: ("pool", preset, s, root, _world_items(world)) for s in seeds}, make_missing)


def folder_backend(
    preset: str,
    repository: Any = None,
    route: Any = None,
    college: Any = None,
    cache_dir: str | os.PathLike[str] | None = None,
    progress: bool = False,
    world: dict[str, Any] | None = None,
) -> EnvBackend:
    """A backend from the robot's own images (``source="folder"``; docs/REAL_IMAGES.md):
    ``repository`` and ``route`` (with its ground truth) are image folders or ready ``ImageSet`` objects, read by :func:`selfhelp_env.world.load_collections` at the
    preset's image size and route sections; everything after reading is
    :meth:`Scenario.from_images` (cached on disk by the images' content). Folders given by path
    are loaded once per process. Image folders keep the earlier world's sizes
    (:data:`selfhelp_env.scenario.FOLDER_OVERRIDES`)."""
    _config.check_preset(preset)
    if repository is None or route is None:
        raise ValueError("source='folder' needs repository=<folder> and route=<folder> (college=<folder> optional)")
    given = (repository, route, college)
    key = None
    if all(v is None or isinstance(v, (str, os.PathLike)) for v in given):
        key = ("folder", preset, *(None if v is None else os.path.abspath(os.fspath(v)) for v in given),
               cache_root(cache_dir), _world_items(world))
        hit = _CACHE.get(key)
        if hit is not None:
            return hit
    config = ScenarioConfig.from_preset(preset, seed=0, **{**FOLDER_OVERRIDES, **_world_overrides(world)})
    sets = load_collections(config.world, repository, route, college, progress=progress)
    sc = Scenario.from_images(config, sets["repository"], sets["route"], college=sets["college"], cache=cache_dir,
                              progress=progress)
    name = os.path.basename(os.fspath(route)) if isinstance(route, (str, os.PathLike)) else "route"
    hit = _from_scenario(sc, f"folder/{preset}/{name}")
    return hit if key is None else _CACHE.keep(key, hit)


def _from_scenario(sc: Any, label: str) -> EnvBackend:
    arrays = sc.evolution_arrays()
    route_theta = np.asarray(sc.route_theta, dtype=np.float64)
    repo_theta = np.asarray(sc.repo_theta, dtype=np.float64)
    images = getattr(getattr(sc, "route", None), "images", None)
    return EnvBackend(arrays, route_theta, repo_theta, _vocab_size(sc, route_theta),
                      None if images is None else np.asarray(images), label)
