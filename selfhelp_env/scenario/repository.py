"""The shared repository of the journeys world (world v3): built once per preset and repository
seed, in shards, and shared by every journey of every pool.

The build (:func:`build_repository`):

1. **Shards** (tasks, in parallel): shard ``s`` is rendered
   (:func:`selfhelp_env.world.render_shard`, ``world`` entry, memory-mappable) and its SIFT
   features extracted (``vision-features`` entry). Shards are a few hundred images each
   (``WorldConfig.shard_size``), so features are streamed shard by shard.
2. **Vocabulary**: k-means on a seeded sample of descriptors
   (:func:`selfhelp_env.vision.build.vocabulary_sample`; the rows are those the unsharded set would
   give), ``vision-vocabulary`` entry.
3. **Bags** (tasks, in parallel): each shard's features quantised against the vocabulary
   (``vision-bags`` entry per shard).
4. **Models**: LDA on the stacked counts (``lda``; a partitioned sampler, ``TopicConfig.partitions``,
   runs on ``workers`` threads), the retrieval model (recomputed from the LDA when first used:
   its dense ``(W, D)`` float64 matrix, 1.8 GB at ``city``, is the largest array of a repository
   in memory), the Chow-Liu tree on the binary bags (``chowliu``).
5. **The manifest** (kind ``repository``): every image's labels and poses; written last, so it
   marks a finished build.

Every step is a cache entry written atomically, so a killed build (``kill -9`` at any moment)
resumes from its finished entries: shards whose entries are stored are not submitted again. The
result does not depend on how many workers ran it or on whether they were spawned processes or Ray
tasks (:func:`selfhelp_env._workers.run_tasks`): the same cache entry digests
(:meth:`~selfhelp_env.cache.Cache.digests`). Only the vocabulary, LDA and tree phases are serial;
the features of one shard at a time and the stacked bags are what the building process holds.
"""

from __future__ import annotations

import functools
import logging
import os
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.sparse as sp

from selfhelp_env import _config
from selfhelp_env._workers import peak_rss_mb, ray_instance, run_tasks
from selfhelp_env.cache import Cache, as_cache
from selfhelp_env.fabmap import ChowLiuTree
from selfhelp_env.scenario.config import ScenarioConfig
from selfhelp_env.topics import LDA, RetrievalModel, fit_cached
from selfhelp_env.world import ImageSet, WorldConfig, render_shard, shard_key, shard_sizes

if TYPE_CHECKING:
    from selfhelp_env.vision import BagOfWords, VisionConfig, Vocabulary

log = logging.getLogger(__name__)

#: Version of the repository's build (its manifest and how the shards are combined).
REPOSITORY_VERSION = "repository-1"
#: The cache kind of the repository manifest.
REPOSITORY_KIND = "repository"
#: The labels and poses the manifest keeps of every repository image.
LABELS = ("kinds", "styles", "themes", "positions", "headings")

__all__ = ["LABELS", "REPOSITORY_KIND", "REPOSITORY_VERSION", "Repository", "ShardImages", "build_repository",
           "load_repository", "repository_key", "shard_plan", "shard_source"]


def _check(config: ScenarioConfig) -> ScenarioConfig:
    if not isinstance(config, ScenarioConfig):
        raise ValueError(f"config={config!r} must be a ScenarioConfig")
    if not config.world.shared_repository:
        raise ValueError(f"layout={config.world.layout!r} renders a repository per scenario seed; a shared "
                         f"repository belongs to layout='journeys'")
    return config


def shard_source(world: WorldConfig, shard: int) -> str:
    """The name of repository shard ``shard``'s images in the vision cache keys."""
    return _config.config_key("world-images", shard_key(world, shard))


def repository_key(config: ScenarioConfig) -> str:
    """The cache key of the repository of ``config``: its world part, style table, vision and
    topic settings (no journey setting enters)."""
    world = _check(config).world
    shards = [shard_source(world, s) for s in range(len(shard_sizes(world)))]
    return _config.config_key(REPOSITORY_KIND, REPOSITORY_VERSION, shards, config.vision, config.topics)


class ShardImages:
    """The repository's images, read shard by shard from the cache as memory maps when indexed:
    ``images[i]`` is one ``(H, W, 3)`` uint8 image, ``images[idx]`` for an index array stacks them;
    ``len`` and ``shape`` as of an array."""

    def __init__(self, world: WorldConfig, sizes: tuple[int, ...], cache: Cache) -> None:
        self._world, self._cache = world, cache
        self._offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        self._loaded: dict[int, np.ndarray] = {}
        self.shape = (int(self._offsets[-1]), world.height, world.width, 3)
        self.dtype = np.dtype(np.uint8)

    def __len__(self) -> int:
        return self.shape[0]

    def _shard(self, s: int) -> np.ndarray:
        if s not in self._loaded:
            self._loaded[s] = render_shard(self._world, s, self._cache, mmap=True).images
        return self._loaded[s]

    def __getitem__(self, index: Any) -> np.ndarray:
        if isinstance(index, (int, np.integer)):
            i = int(index) + (len(self) if int(index) < 0 else 0)
            if not 0 <= i < len(self):
                raise IndexError(f"image {index} of a repository of {len(self)} images")
            s = int(np.searchsorted(self._offsets, i, side="right") - 1)
            return self._shard(s)[i - self._offsets[s]]
        idx = np.arange(len(self))[index] if isinstance(index, slice) else np.asarray(index, np.int64).ravel()
        return np.stack([self[int(i)] for i in idx]) if len(idx) else np.zeros((0, *self.shape[1:]), np.uint8)

    def __array__(self, dtype=None, copy=None) -> np.ndarray:
        out = np.concatenate([self._shard(s) for s in range(len(self._offsets) - 1)])
        return out if dtype is None else out.astype(dtype)


@dataclass(frozen=True, eq=False)
class Repository:
    """The built repository (see the module docstring): ``labels`` holds the ``(D,)`` arrays of
    :data:`LABELS`; ``bags`` the stacked bags of words; ``lda``, ``retrieval`` and ``tree`` the
    models learnt on it (``retrieval`` is made when first used). ``images`` reads pixels from the
    shard entries on demand."""

    key: str
    config: ScenarioConfig
    shard_sizes: tuple[int, ...]
    labels: dict[str, np.ndarray]
    vocabulary: Vocabulary
    bags: BagOfWords
    lda: LDA
    tree: ChowLiuTree
    cache: Cache

    @functools.cached_property
    def retrieval(self) -> RetrievalModel:
        """The language-model retrieval of the repository images (Eq. 6), from the LDA."""
        topics = self.config.topics
        return RetrievalModel.from_lda(self.lda, self.bags.counts, lam=topics.lam, mu=topics.mu)

    @property
    def n_images(self) -> int:
        return int(sum(self.shard_sizes))

    @property
    def theta(self) -> np.ndarray:
        """``(D, T)`` topic proportions of the repository images."""
        return np.asarray(self.lda.doc_topic_, np.float64)

    @property
    def images(self) -> ShardImages:
        return ShardImages(self.config.world, self.shard_sizes, self.cache)

    def image_set(self) -> ImageSet:
        """The repository as an :class:`~selfhelp_env.world.ImageSet` (pixels read on demand)."""
        d = self.n_images
        # ShardImages reads pixels on demand: it indexes like the (N, H, W, 3) array ImageSet holds
        return ImageSet(name="urban", images=self.images, positions=self.labels["positions"],  # type: ignore[arg-type]
                        headings=self.labels["headings"], ids=np.arange(d, dtype=np.int64),
                        passes=np.zeros(d, np.int64), sections=np.zeros(d, np.int64), themes=self.labels["themes"],
                        gt_pairs=np.zeros((0, 2), np.int64), styles=self.labels["styles"], kinds=self.labels["kinds"])


# ---------------------------------------------------------------------------------- the tasks

def _shard_features(world: WorldConfig, vision: VisionConfig, shard: int, root: str) -> dict[str, float]:
    """Task: render shard ``shard`` and extract its features (both cached); its timings and the
    peak RSS of the process that ran it."""
    from selfhelp_env.vision import build_features  # OpenCV and faiss: loaded in the task

    cache = Cache(root)
    t0 = time.perf_counter()
    images = render_shard(world, shard, cache, mmap=True)
    t1 = time.perf_counter()
    build_features(images, vision, cache, source_key=shard_source(world, shard))
    return {"shard": shard, "images": len(images), "render_s": t1 - t0, "features_s": time.perf_counter() - t1,
            "peak_rss_mb": peak_rss_mb()}


def _shard_bags(world: WorldConfig, vision: VisionConfig, shard: int, root: str, vocabulary_key: str) -> dict[str, float]:
    """Task: the bags of words of shard ``shard`` against the cached vocabulary (cached); its
    seconds and the peak RSS of the process that ran it."""
    from selfhelp_env.vision import Vocabulary, build_bags  # OpenCV and faiss: loaded in the task

    cache = Cache(root)
    t0 = time.perf_counter()
    hit = cache.load("vision-vocabulary", vocabulary_key)
    if hit is None:  # (the parent runs the bags itself when its cache cannot store the vocabulary)
        raise RuntimeError(f"the repository vocabulary {vocabulary_key} is not in the cache {root}")
    vocabulary = Vocabulary.from_arrays(*hit)
    build_bags(render_shard(world, shard, cache, mmap=True), vocabulary, vision, cache,
               source_key=shard_source(world, shard))
    return {"shard": shard, "bags_s": time.perf_counter() - t0, "peak_rss_mb": peak_rss_mb()}


def repository_vocabulary_key(config: ScenarioConfig, n_shards: int) -> str:
    from selfhelp_env.vision.build import vocabulary_key

    sources = [shard_source(config.world, s) for s in range(n_shards)]
    return vocabulary_key(config.vision, _config.config_key("repository-images", sources))


def vocabulary_descriptors(config: ScenarioConfig, cache: Cache, n_shards: int) -> tuple[np.ndarray, int]:
    """``(sample, n_descriptors)``: the seeded sample of every shard's descriptors the vocabulary
    is trained on, taken in shard order (the shards' features from the cache, or extracted into
    it), and the number of descriptors it is drawn from."""
    from selfhelp_env.vision import build_features  # OpenCV and faiss: loaded on use
    from selfhelp_env.vision.build import vocabulary_sample

    world, vision = config.world, config.vision

    def features(s: int):
        return build_features(render_shard(world, s, cache, mmap=True), vision, cache, source_key=shard_source(world, s))

    counts = np.array([features(s).n_descriptors for s in range(n_shards)], np.int64)
    offsets = np.concatenate([[0], np.cumsum(counts)])
    rows = vocabulary_sample(int(offsets[-1]), vision)
    parts = []
    for s in range(n_shards):
        local = None if rows is None else rows[(rows >= offsets[s]) & (rows < offsets[s + 1])] - offsets[s]
        parts.append(features(s).descriptors(vision.rootsift and vision.detector == "sift", local))
    return np.concatenate(parts), int(offsets[-1])


def _vocabulary(config: ScenarioConfig, cache: Cache, n_shards: int, progress: bool) -> tuple[str, Vocabulary]:
    """The repository's vocabulary (cached): k-means on the seeded sample of every shard's
    descriptors, taken in shard order."""
    from selfhelp_env.vision import Vocabulary  # OpenCV and faiss: loaded on use
    from selfhelp_env.vision.build import vocabulary_from_descriptors

    vision = config.vision
    key = repository_vocabulary_key(config, n_shards)

    def build():
        sample, n_descriptors = vocabulary_descriptors(config, cache, n_shards)
        t = time.perf_counter()
        vocab = vocabulary_from_descriptors(sample, vision, n_descriptors)
        log.info("repository vocabulary: %d words from %d of %d descriptors in %.1f s", vision.vocab_size,
                 len(sample), n_descriptors, time.perf_counter() - t)
        return vocab.to_arrays()

    return key, Vocabulary.from_arrays(*cache.get_or_build("vision-vocabulary", key, build))


def _stacked_bags(bags: list[BagOfWords]) -> BagOfWords:
    from selfhelp_env.vision import BagOfWords

    # repository bags keep their keypoint occurrences (words, offsets)
    offsets = np.concatenate([[0], np.cumsum([len(b.words) for b in bags])]).astype(np.int64)  # type: ignore[arg-type]
    starts = np.concatenate([b.offsets[:-1] + offsets[k] for k, b in enumerate(bags)] + [offsets[-1:]])  # type: ignore[index]
    return BagOfWords(counts=sp.vstack([b.counts for b in bags], format="csr"), vocab_size=bags[0].vocab_size,
                      words=np.concatenate([b.words for b in bags]), keypoints=np.concatenate([b.keypoints for b in bags]),
                      offsets=starts)


# ---------------------------------------------------------------------------------- build and load
def shard_plan(config: ScenarioConfig, cache: Cache | str | os.PathLike[str] | None = None) -> dict[str, list[int]]:
    """The shards a build of ``config``'s repository still has to run, per task phase:
    ``{"features": [...], "bags": [...]}`` (``bags`` is every shard until the vocabulary is
    stored); a finished shard (its render and features, or its bags, stored) is left out."""
    from selfhelp_env.vision import Vocabulary  # OpenCV and faiss: loaded on use
    from selfhelp_env.vision.build import bags_key, features_key

    world, vision = _check(config).world, config.vision
    cache = as_cache(cache)
    shards = range(len(shard_sizes(world)))
    features = [s for s in shards if not (cache.contains("world", shard_key(world, s))
                                          and cache.contains("vision-features", features_key(vision, shard_source(world, s))))]
    hit = cache.load("vision-vocabulary", repository_vocabulary_key(config, len(shards)))
    if hit is None:
        return {"features": features, "bags": list(shards)}
    vocabulary = Vocabulary.from_arrays(*hit)
    bags = [s for s in shards if not cache.contains("vision-bags", bags_key(vision, vocabulary, shard_source(world, s)))]
    return {"features": features, "bags": bags}


def build_repository(config: ScenarioConfig, cache: Cache | str | os.PathLike[str] | None = None, workers: int = 1, *,
                     ray: bool = False, address: str | None = None, progress: bool = False,
                     timings: dict[str, Any] | None = None) -> Repository:
    """Build (or load) the shared repository of ``config`` (see the module docstring): shard tasks
    ``workers`` at a time in spawned processes, or as Ray tasks with ``ray``/``address``; the
    shards already stored (:func:`shard_plan`) are not run again. ``timings`` receives the seconds
    of each phase (``startup_s``: Ray's start), the shards each task phase ran (``features_run``,
    ``bags_run``), the tasks' reports (``shards``, ``bag_tasks``) and ``peak_rss_mb``, the largest
    peak RSS of this process and of the processes that ran tasks (Ray workers included)."""
    from selfhelp_env.vision import build_bags  # OpenCV and faiss: loaded on use
    from selfhelp_env.vision.build import bags_key

    _check(config)
    workers = _config.check_int("workers", workers, 1, 1024)
    cache = as_cache(cache)
    if not cache.enabled:
        raise ValueError(f"cache={cache!r} is disabled; the repository is built shard by shard into a cache")
    world, vision = config.world, config.vision
    sizes = shard_sizes(world)
    key = repository_key(config)
    timings = {} if timings is None else timings
    loaded = load_repository(config, cache)
    if loaded is not None:
        return loaded
    t0 = time.perf_counter()
    root = str(cache.root)
    todo = shard_plan(config, cache)["features"]
    # the tasks hand their results over through the cache; one that cannot store (read-only, full)
    # holds entries in this process's memory only: the work then runs here, in the steps below
    todo = todo if cache.writable else []
    with ray_instance(workers, address, enabled=bool(ray or address) and cache.writable):
        t_started = time.perf_counter()
        shards = run_tasks(_shard_features, [(world, vision, s, root) for s in todo], workers, ray=ray,
                           address=address, desc="repository shards" if progress else None)
        t1 = time.perf_counter()
        vocabulary_key, vocabulary = _vocabulary(config, cache, len(sizes), progress)
        t2 = time.perf_counter()
        bag_todo = shard_plan(config, cache)["bags"] if cache.writable else []
        bag_tasks = run_tasks(_shard_bags, [(world, vision, s, root, vocabulary_key) for s in bag_todo], workers,
                              ray=ray, address=address, desc="repository bags" if progress else None)
    t3 = time.perf_counter()
    images = [render_shard(world, s, cache, mmap=True) for s in range(len(sizes))]
    bags = _stacked_bags([build_bags(im, vocabulary, vision, cache, source_key=shard_source(world, s))
                          for s, im in enumerate(images)])
    fit_cached(bags.counts, config.topics, cache, key_parts=("repository",), progress=progress, threads=workers)
    t4 = time.perf_counter()
    ChowLiuTree.fit_cached(bags.counts, None, cache, key_parts=("repository",))
    t5 = time.perf_counter()
    labels = {name: np.concatenate([np.asarray(getattr(im, name)) for im in images]) for name in LABELS}
    meta = {"shard_sizes": list(sizes), "vocabulary": vocabulary_key, "version": REPOSITORY_VERSION,
            "bags": [bags_key(vision, vocabulary, shard_source(world, s)) for s in range(len(sizes))]}
    cache.save(REPOSITORY_KIND, key, {name: np.asarray(a) for name, a in labels.items()}, meta)
    timings.update(startup_s=t_started - t0, shards_s=t1 - t_started, vocabulary_s=t2 - t1, bags_s=t3 - t2,
                   lda_s=t4 - t3, tree_s=t5 - t4, total_s=time.perf_counter() - t0, shards=shards, bag_tasks=bag_tasks,
                   features_run=todo, bags_run=bag_todo,
                   peak_rss_mb=max([peak_rss_mb(), *(r["peak_rss_mb"] for r in shards + bag_tasks)]))
    log.info("repository %s: %d images in %d shards (%d rendered here, %d bagged), built in %.1f s", key, sum(sizes),
             len(sizes), len(todo), len(bag_todo), timings["total_s"])
    repository = load_repository(config, cache)
    assert repository is not None  # every part was just stored
    return repository


def load_repository(config: ScenarioConfig, cache: Cache | str | os.PathLike[str] | None = None) -> Repository | None:
    """The repository of ``config`` from the cache, or ``None`` if its build has not finished."""
    from selfhelp_env.vision import BagOfWords, Vocabulary  # OpenCV and faiss: loaded on use

    _check(config)
    cache = as_cache(cache)
    key = repository_key(config)
    hit = cache.load(REPOSITORY_KIND, key)
    if hit is None:
        return None
    labels, meta = hit
    vocab_hit = cache.load("vision-vocabulary", meta["vocabulary"])
    bag_hits = [cache.load("vision-bags", k) for k in meta["bags"]]
    if vocab_hit is None or any(b is None for b in bag_hits):
        log.warning("repository %s: a part of its build is missing from the cache; it is rebuilt", key)
        cache.remove(REPOSITORY_KIND, key)
        return None
    bags = _stacked_bags([BagOfWords.from_arrays(*b) for b in bag_hits if b is not None])
    lda = fit_cached(bags.counts, config.topics, cache, key_parts=("repository",))
    tree = ChowLiuTree.fit_cached(bags.counts, None, cache, key_parts=("repository",))
    return Repository(key=key, config=config, shard_sizes=tuple(int(n) for n in meta["shard_sizes"]),
                      labels={name: np.asarray(labels[name]) for name in LABELS},
                      vocabulary=Vocabulary.from_arrays(*vocab_hit), bags=bags, lda=lda, tree=tree, cache=cache)
