"""From images to words: quantising features into bags, and the cached builders for whole image
sets (features, a vocabulary learnt on one set, bags of words for any set).

Cache entries (``selfhelp_env.cache.Cache``) are keyed on the vision settings that matter for
the artefact and on the identity of the images: ``source_key`` when the caller knows it (e.g.
:func:`world_source_key` of world name, world config and seed), otherwise a SHA-256 of the
image pixels (:func:`images_key`). The builders follow the package's one cached-build order
(``fit_cached(data, config, cache=None, *, key_parts=(), progress=False)``): data (and a fitted
vocabulary for bags), config, cache, then keyword-only ``source_key`` and ``progress``.
"""

from __future__ import annotations

import hashlib
import logging
import os
from collections.abc import Iterable
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from selfhelp_env import _config
from selfhelp_env.cache import Cache, as_cache
from selfhelp_env.vision.bow import BagOfWords
from selfhelp_env.vision.config import VisionConfig
from selfhelp_env.vision.features import Features, extract_features, to_float
from selfhelp_env.vision.vocabulary import Vocabulary, train_vocabulary
from selfhelp_env.world import render_world, world_key

log = logging.getLogger(__name__)

#: Bump when an artefact's meaning changes, so stale cache entries are not reused.
VERSION = "vision-1"
QUANTISE_CHUNK = 1 << 16


# --------------------------------------------------------------------------------------------
# uncached building blocks
# --------------------------------------------------------------------------------------------
def vocabulary_sample(n_descriptors: int, config: VisionConfig) -> np.ndarray | None:
    """The sorted rows of ``n_descriptors`` (all images' descriptors, concatenated) that the
    vocabulary is learnt on: ``vocab_size * kmeans_points_per_word`` of them drawn uniformly with
    ``config.seed`` (``None``: all of them). A sharded image set draws the same rows from the same
    concatenation, so its vocabulary is the unsharded one."""
    if config.vocab_size > n_descriptors:
        raise ValueError(
            f"vocab_size={config.vocab_size} visual words is larger than the number of descriptors "
            f"({n_descriptors}); use a smaller vocabulary or more images"
        )
    limit = config.vocab_size * config.kmeans_points_per_word
    if limit and n_descriptors > limit:
        rng = np.random.default_rng([config.seed, 1])
        return np.sort(rng.choice(n_descriptors, size=limit, replace=False))
    return None


def vocabulary_from_descriptors(x: np.ndarray, config: VisionConfig, n_descriptors: int,
                                threads: int | None = None) -> Vocabulary:
    """Train ``config.vocab_size`` words on the float descriptors ``x`` (the rows of
    :func:`vocabulary_sample` of ``n_descriptors``)."""
    vocab = train_vocabulary(x, config.vocab_size, seed=config.seed, n_iter=config.kmeans_iter,
                             assign=config.kmeans_assign, threads=threads, detector=config.detector,
                             rootsift=config.rootsift and config.detector == "sift")
    vocab.meta["n_descriptors"] = int(n_descriptors)
    return vocab


def vocabulary_from_features(features: Features, config: VisionConfig, threads: int | None = None) -> Vocabulary:
    """Train ``config.vocab_size`` words on (a seeded sub-sample of) ``features``' descriptors.

    The sub-sample (:func:`vocabulary_sample`) is drawn from the stored uint8 descriptors before
    conversion to float, so memory stays small at paper scale.
    """
    if features.detector != config.detector:
        raise ValueError(f"features are {features.detector!r} but config.detector={config.detector!r}")
    n = features.n_descriptors
    try:
        rows = vocabulary_sample(n, config)
    except ValueError as exc:
        raise ValueError(f"{exc} (in {features.n_images} images)") from None
    x = features.descriptors(config.rootsift and config.detector == "sift", rows)
    return vocabulary_from_descriptors(x, config, n, threads=threads)


def quantise_features(features: Features, vocabulary: Vocabulary, keep_occurrences: bool = True,
                      progress: bool = False, method: str = "blas") -> BagOfWords:
    """Bags of words of ``features`` against ``vocabulary`` (exact nearest word), one row per image.

    With ``keep_occurrences`` the bags also keep every keypoint's word and ``(x, y, size)``
    (see :meth:`BagOfWords.patches`). ``method``: see :meth:`Vocabulary.quantise`.
    """
    if features.detector != vocabulary.detector:
        raise ValueError(f"features are {features.detector!r} but the vocabulary is for {vocabulary.detector!r}")
    n = features.n_descriptors
    words = np.empty(n, np.int64)
    starts: Iterable[int] = range(0, n, QUANTISE_CHUNK)
    if progress:
        starts = tqdm(starts, desc="quantise", unit="chunk")
    for a in starts:
        b = min(a + QUANTISE_CHUNK, n)
        words[a:b] = vocabulary.quantise(to_float(features.raw[a:b], vocabulary.detector, vocabulary.rootsift), method=method)
    return BagOfWords.from_words(words, features.offsets, vocabulary.size,
                                 features.keypoints if keep_occurrences else None)


def bag_images(images: Any, vocabulary: Vocabulary, config: VisionConfig, progress: bool = False,
               keep_occurrences: bool = True) -> BagOfWords:
    """Detect, describe and quantise ``images`` (``(N, H, W, 3)`` uint8 RGB or an ``ImageSet``)."""
    features = extract_features(_pixels(images), config, progress=progress)
    return quantise_features(features, vocabulary, keep_occurrences=keep_occurrences, progress=progress)


# --------------------------------------------------------------------------------------------
# identities and cached builders
# --------------------------------------------------------------------------------------------
def _pixels(images: Any) -> np.ndarray:
    return np.asarray(getattr(images, "images", images))


def images_key(images: Any) -> str:
    """SHA-256 (hex, 16 chars) of an image array's shape, dtype and pixels."""
    px = np.ascontiguousarray(_pixels(images))
    h = hashlib.sha256(f"{px.shape}|{px.dtype}".encode())
    h.update(px.data.cast("B"))
    return h.hexdigest()[:16]


def world_source_key(name: str, world_config: Any, seed: int) -> str:
    """Identity of a rendered world's images: the world's own cache key (world name, world config,
    seed and ``WORLD_VERSION``), so features and bags are rebuilt whenever the world changes."""
    return _config.config_key("world-images", world_key(name, world_config, int(seed)))


def images_source(images: Any, source_key: str | None = None) -> str:
    """The name of ``images`` in cache keys: ``source_key`` if given, else the images'
    ``cache_key`` attribute (e.g. a folder's content hash), else :func:`images_key`."""
    if source_key is not None:
        return str(source_key)
    key = getattr(images, "cache_key", None)
    return str(key) if isinstance(key, str) and key else images_key(images)


def vocabulary_fingerprint(vocabulary: Vocabulary) -> str:
    """SHA-256 (16 hex) of the vocabulary's centroids and descriptor conversion."""
    h = hashlib.sha256(f"{vocabulary.centroids.shape}|{vocabulary.detector}|{vocabulary.rootsift}".encode())
    h.update(vocabulary.centroids.data.cast("B"))
    return h.hexdigest()[:16]


def features_key(config: VisionConfig, source: str) -> str:
    return _config.config_key("features", VERSION, config.feature_part(), source)


def vocabulary_key(config: VisionConfig, source: str) -> str:
    return _config.config_key("vocabulary", VERSION, config, source)


def bags_key(config: VisionConfig, vocabulary: Vocabulary, source: str) -> str:
    return _config.config_key("bags", VERSION, config.feature_part(), vocabulary_fingerprint(vocabulary), source)


def build_features(images: Any, config: VisionConfig, cache: Cache | str | os.PathLike[str] | None = None, *,
                   source_key: str | None = None, progress: bool = False) -> Features:
    """Features of ``images`` (array or ``ImageSet``), cached under kind ``vision-features``."""
    cache = as_cache(cache)
    key = features_key(config, images_source(images, source_key))

    def build():
        f = extract_features(_pixels(images), config, progress=progress)
        return f.to_arrays()

    arrays, meta = cache.get_or_build("vision-features", key, build)
    return Features.from_arrays(arrays, meta)


def build_vocabulary(images: Any, config: VisionConfig, cache: Cache | str | os.PathLike[str] | None = None, *,
                     source_key: str | None = None, progress: bool = False,
                     threads: int | None = None) -> Vocabulary:
    """Vocabulary learnt on ``images`` (e.g. the urban repository), cached under ``vision-vocabulary``.

    Descriptors come from :func:`build_features` (also cached).
    """
    cache = as_cache(cache)
    source = images_source(images, source_key)
    key = vocabulary_key(config, source)

    def build():
        features = build_features(images, config, cache, source_key=source, progress=progress)
        return vocabulary_from_features(features, config, threads=threads).to_arrays()

    arrays, meta = cache.get_or_build("vision-vocabulary", key, build)
    return Vocabulary.from_arrays(arrays, meta)


def build_bags(images: Any, vocabulary: Vocabulary, config: VisionConfig, cache: Cache | str | os.PathLike[str] | None = None, *,
               source_key: str | None = None, progress: bool = False) -> BagOfWords:
    """Bags of words (with occurrences) of ``images`` against ``vocabulary``, cached under
    ``vision-bags``; features are cached too."""
    cache = as_cache(cache)
    source = images_source(images, source_key)
    key = bags_key(config, vocabulary, source)

    def build():
        features = build_features(images, config, cache, source_key=source, progress=progress)
        return quantise_features(features, vocabulary, keep_occurrences=True, progress=progress).to_arrays()

    return BagOfWords.from_arrays(*cache.get_or_build("vision-bags", key, build))


def build_world_words(name: str, world_config: Any, vision_config: VisionConfig, seed: int = 0,
                      vocab_world: str = "urban", cache: Cache | str | os.PathLike[str] | None = None,
                      progress: bool = False) -> tuple[Vocabulary, BagOfWords, Any]:
    """Render (or load) world ``name``, learn (or load) the vocabulary on world ``vocab_world``
    (same world config and seed) and return ``(vocabulary, bags, image_set)`` for ``name``."""
    cache = as_cache(cache)
    vocab_images = render_world(vocab_world, world_config, seed, cache=cache, progress=progress)
    vocab = build_vocabulary(vocab_images, vision_config, cache, source_key=world_source_key(vocab_world, world_config, seed),
                             progress=progress)
    images = vocab_images if name == vocab_world else render_world(name, world_config, seed, cache=cache, progress=progress)
    bags = build_bags(images, vocab, vision_config, cache, source_key=world_source_key(name, world_config, seed),
                      progress=progress)
    return vocab, bags, images
