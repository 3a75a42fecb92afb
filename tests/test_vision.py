"""Tests of the vision stage on small synthetic OpenCV-drawn images (no world rendering)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from selfhelp_env.cache import Cache
from selfhelp_env.vision import (
    BagOfWords,
    VisionConfig,
    Vocabulary,
    bag_images,
    build_bags,
    build_features,
    build_vocabulary,
    extract_features,
    quantise_features,
    synthetic_images,
    tfidf,
    train_vocabulary,
    vocabulary_from_features,
)


@pytest.fixture(scope="module")
def images():
    return synthetic_images(24, 120, 160, seed=3)


@pytest.fixture(scope="module")
def cfg():
    return VisionConfig.from_preset("tiny")


@pytest.fixture(scope="module")
def features(images, cfg):
    return extract_features(images, cfg)


def test_presets_and_validation():
    assert VisionConfig.from_preset("paper").vocab_size == 11_000
    assert VisionConfig.from_preset("small").vocab_size == 2_000
    assert VisionConfig.from_preset("tiny").vocab_size == 200
    assert VisionConfig.from_preset("small", detector="orb").detector == "orb"
    with pytest.raises(ValueError, match="detector"):
        VisionConfig(detector="surf")
    with pytest.raises(ValueError, match="vocab_size"):
        VisionConfig(vocab_size=0)
    with pytest.raises(ValueError, match="kmeans_iter"):
        VisionConfig(kmeans_iter=0)
    with pytest.raises(ValueError, match="preprocess"):
        VisionConfig(preprocess="gamma")
    with pytest.raises(ValueError, match="bogus"):
        VisionConfig.from_preset("tiny", bogus=1)


def test_features_layout(features, images, cfg):
    assert features.n_images == len(images)
    assert features.raw.dtype == np.uint8 and features.raw.shape[1] == 128
    assert features.counts.sum() == features.n_descriptors > 20 * len(images)
    assert features.counts.max() <= cfg.max_keypoints
    x, y, size = features.keypoints.T
    assert np.all((x >= 0) & (x < 160) & (y >= 0) & (y < 120) & (size > 0))
    # the uint8 storage of SIFT values is lossless
    import cv2

    gray = cv2.cvtColor(images[0], cv2.COLOR_RGB2GRAY)
    _, d = cv2.SIFT_create(nfeatures=cfg.max_keypoints, contrastThreshold=cfg.sift_contrast_threshold).detectAndCompute(gray, None)
    raw0, _ = features.image(0)
    assert np.array_equal(raw0.astype(np.float32), d[: len(raw0)])


def test_parallel_extraction_is_identical(images, cfg, features):
    import cv2

    before = cv2.getNumThreads()
    try:
        cv2.setNumThreads(2)  # one image at a time, OpenCV parallel inside each image
        one = extract_features(images[:8], cfg, workers=1)
        par = extract_features(images[:8], cfg, workers=3)  # three images at once, OpenCV serial
        assert cv2.getNumThreads() == 2  # restored
        cv2.setNumThreads(1)
        serial = extract_features(images[:8], cfg, workers=1)
    finally:
        cv2.setNumThreads(before)
    for other in (par, serial):
        for name in ("raw", "keypoints", "offsets"):
            assert np.array_equal(getattr(other, name), getattr(one, name)), name
    assert np.array_equal(one.raw, features.raw[: features.offsets[8]])


def test_parallel_extraction_of_rendered_images_is_identical(tiny_scenario, cfg):
    route = tiny_scenario.route.images[:12]
    a, b = extract_features(route, cfg, workers=1), extract_features(route, cfg, workers=2)
    assert a.n_descriptors > 50 * len(route)
    for name in ("raw", "keypoints", "offsets"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_clahe_preprocessing_changes_keypoints_deterministically(images):
    cfg = VisionConfig.from_preset("tiny", preprocess="clahe")
    a = extract_features(images[:4], cfg)
    b = extract_features(images[:4], cfg, workers=2)
    plain = extract_features(images[:4], VisionConfig.from_preset("tiny"))
    assert np.array_equal(a.raw, b.raw) and a.n_descriptors > 0
    assert not (a.raw.shape == plain.raw.shape and np.array_equal(a.raw, plain.raw))


def test_same_seed_same_vocabulary_and_bags(images, cfg):
    a = build_vocabulary(images, cfg, cache=Cache(enabled=False))
    b = build_vocabulary(images, cfg, cache=Cache(enabled=False))
    assert a.size == 200 and a.centroids.shape == (200, 128)
    assert np.array_equal(a.centroids, b.centroids)
    other = build_vocabulary(images, VisionConfig.from_preset("tiny", seed=1), cache=Cache(enabled=False))
    assert not np.array_equal(a.centroids, other.centroids)
    bags_a = bag_images(images, a, cfg)
    bags_b = bag_images(images, b, cfg)
    assert bags_a == bags_b
    assert bags_a.counts.dtype == np.int32 and bags_a.shape == (len(images), 200)


def test_hnsw_training_deterministic_and_close_to_flat(features):
    x = features.descriptors(rootsift=True)
    h1 = train_vocabulary(x, 150, seed=5, n_iter=8, assign="hnsw")
    h2 = train_vocabulary(x, 150, seed=5, n_iter=8, assign="hnsw")
    flat = train_vocabulary(x, 150, seed=5, n_iter=8, assign="flat")
    assert np.array_equal(h1.centroids, h2.centroids)
    assert h1.meta["assign"] == "hnsw" and flat.meta["assign"] == "flat"

    def objective(v):
        _, d = v.quantise(x, return_distance=True)
        return float(d.astype(np.float64).mean())

    assert objective(h1) < 1.1 * objective(flat)


def _faiss_kmeans(x, k, seed, n_iter, index):
    """faiss' own Lloyd loop on one thread (the reference :func:`vocabulary.lloyd` must equal)."""
    import faiss

    from selfhelp_env.vision.vocabulary import faiss_threads

    cp = faiss.ClusteringParameters()
    cp.niter, cp.seed, cp.max_points_per_centroid, cp.min_points_per_centroid, cp.verbose = n_iter, seed, 1 << 30, 1, False
    clus = faiss.Clustering(x.shape[1], k, cp)
    with faiss_threads(1):
        clus.train(x, index)
    stats = clus.iteration_stats
    return (faiss.vector_to_array(clus.centroids).reshape(k, -1), stats.at(stats.size() - 1).obj,
            sum(stats.at(i).nsplit for i in range(stats.size())))


@pytest.mark.parametrize("duplicates", [False, True])
def test_lloyd_is_faiss_kmeans_bit_for_bit_on_any_thread_count(features, duplicates):
    import faiss

    from selfhelp_env.vision.vocabulary import HNSW_EF_CONSTRUCTION, HNSW_EF_SEARCH, HNSW_M, lloyd

    def hnsw(d):
        index = faiss.IndexHNSWFlat(d, HNSW_M)
        index.hnsw.efSearch, index.hnsw.efConstruction = HNSW_EF_SEARCH, HNSW_EF_CONSTRUCTION
        return index

    x = np.ascontiguousarray(features.descriptors(rootsift=True)[:6000])
    if duplicates:  # each descriptor five times: many clusters go empty and are split
        x = np.ascontiguousarray(np.repeat(x[:1200], 5, axis=0)[np.random.default_rng(0).permutation(6000)])
    want, obj, splits = _faiss_kmeans(x, 300, 11, 6, hnsw(x.shape[1]))
    assert splits > (20 if duplicates else 0)  # the split rule is exercised in both cases
    for threads in (1, 2):
        got, got_obj = lloyd(x, 300, 11, 6, hnsw(x.shape[1]), threads)
        assert np.array_equal(got, want) and got_obj == obj, threads
    assert np.array_equal(train_vocabulary(x, 300, seed=3, n_iter=6, assign="hnsw", threads=2).centroids,
                          train_vocabulary(x, 300, seed=3, n_iter=6, assign="hnsw", threads=1).centroids)


def test_blank_image_gives_empty_bag(images, cfg):
    vocab = vocabulary_from_features(extract_features(images, cfg), cfg)
    batch = images[:3].copy()
    batch[1] = 0  # blank
    flat_grey = np.full((1, 120, 160, 3), 128, np.uint8)
    bags = bag_images(np.concatenate([batch, flat_grey]), vocab, cfg)
    wpi = bags.words_per_image()
    assert wpi[1] == 0 and wpi[3] == 0
    assert wpi[0] > 0 and wpi[2] > 0
    assert bags.binary()[1].sum() == 0
    assert bags.tfidf()[1].nnz == 0
    only_blank = bag_images(np.zeros((2, 120, 160, 3), np.uint8), vocab, cfg)
    assert only_blank.counts.nnz == 0 and only_blank.shape == (2, 200)


def test_vocabulary_larger_than_descriptors_raises(features, cfg):
    x = features.descriptors()[:50]
    with pytest.raises(ValueError, match="size=51.*50"):
        train_vocabulary(x, 51, seed=0)
    assert train_vocabulary(x, 50, seed=0).size == 50
    with pytest.raises(ValueError, match="max_points"):
        train_vocabulary(x, 20, seed=0, max_points=10)
    sub = train_vocabulary(x, 20, seed=0, max_points=30)
    assert sub.meta["n_train"] == 30 and sub.meta["n_descriptors"] == 50
    too_big = VisionConfig.from_preset("tiny", vocab_size=features.n_descriptors + 1)
    with pytest.raises(ValueError, match="vocab_size"):
        vocabulary_from_features(features, too_big)
    with pytest.raises(ValueError, match="vocab_size"):
        build_vocabulary(np.zeros((3, 64, 64, 3), np.uint8), VisionConfig.from_preset("tiny"), cache=Cache(enabled=False))


@pytest.mark.parametrize("method", ["blas", "faiss"])
def test_quantise_is_nearest_centroid(features, cfg, method):
    vocab = vocabulary_from_features(features, cfg)
    x = features.descriptors(rootsift=True)
    ids, dist = vocab.quantise(x, return_distance=True, method=method)
    assert ids.dtype == np.int64 and ids.shape == (len(x),)
    c = vocab.centroids.astype(np.float64)
    xd = x.astype(np.float64)
    d2 = (xd**2).sum(1)[:, None] + (c**2).sum(1)[None, :] - 2 * xd @ c.T
    best = d2.min(axis=1)
    chosen = d2[np.arange(len(x)), ids]
    # the chosen word is the nearest one, up to float32 rounding of near-ties
    assert np.all(chosen <= best + 1e-4 * np.maximum(best, 1.0))
    assert np.mean(ids == d2.argmin(axis=1)) > 0.99
    np.testing.assert_allclose(dist, chosen, rtol=1e-3, atol=1e-2)
    # bags count exactly these words
    bags = quantise_features(features, vocab, method=method)
    rows = features.image_index
    expect = sp.coo_matrix((np.ones(len(ids)), (rows, ids)), shape=bags.shape).toarray()
    assert np.array_equal(bags.counts.toarray(), expect)
    # blocks: more descriptors than one BLAS block give the same answer as one by one
    many = np.repeat(x[:7], 5000, axis=0)
    assert np.array_equal(vocab.quantise(many, method=method), np.repeat(ids[:7], 5000))
    with pytest.raises(ValueError, match="method"):
        vocab.quantise(x, method="annoy")


def test_save_load_round_trip(tmp_path, features, cfg):
    vocab = vocabulary_from_features(features, cfg)
    bags = quantise_features(features, vocab)
    bags.save(tmp_path / "bags.npz")
    back = BagOfWords.load(tmp_path / "bags.npz")
    assert back == bags
    assert back.counts.dtype == np.int32 and back.vocab_size == bags.vocab_size
    assert np.array_equal(back.counts.toarray(), bags.counts.toarray())
    assert np.array_equal(back.keypoints, bags.keypoints) and np.array_equal(back.words, bags.words)
    plain = BagOfWords(bags.counts, bags.vocab_size)
    plain.save(tmp_path / "plain.npz")
    assert BagOfWords.load(tmp_path / "plain.npz") == plain and not BagOfWords.load(tmp_path / "plain.npz").has_occurrences
    vocab.save(tmp_path / "vocab.npz")
    v2 = Vocabulary.load(tmp_path / "vocab.npz")
    assert np.array_equal(v2.centroids, vocab.centroids) and v2.centroids.dtype == np.float32
    assert (v2.detector, v2.rootsift, v2.meta) == (vocab.detector, vocab.rootsift, vocab.meta)


def test_binary_tfidf_subset_and_patches(features, cfg):
    vocab = vocabulary_from_features(features, cfg)
    bags = quantise_features(features, vocab)
    binary = bags.binary()
    assert binary.dtype == np.uint8 and binary.shape == bags.shape
    assert np.array_equal(binary, (bags.counts.toarray() > 0).astype(np.uint8))
    t = tfidf(bags.counts)
    norms = np.sqrt(np.asarray(t.multiply(t).sum(axis=1)).ravel())
    np.testing.assert_allclose(norms[bags.words_per_image() > 0], 1.0)
    # hand-computed tf-idf of one image, and the tf weightings
    dense = bags.counts.toarray().astype(float)
    idf = np.log(len(dense) / np.maximum((dense > 0).sum(0), 1))
    for tf, f in (("raw", lambda n: n), ("log", lambda n: np.where(n > 0, 1 + np.log(np.maximum(n, 1)), 0)),
                  ("binary", lambda n: (n > 0).astype(float))):
        v = f(dense[4]) * idf
        np.testing.assert_allclose(tfidf(bags.counts, tf=tf)[4].toarray().ravel(), v / np.linalg.norm(v), atol=1e-12)
    with pytest.raises(ValueError, match="tf"):
        tfidf(bags.counts, tf="bm25")
    sub = bags.subset(np.array([5, 2]))
    assert np.array_equal(sub.counts.toarray(), bags.counts[[5, 2]].toarray())
    assert np.array_equal(sub.words, np.concatenate([bags.words[bags.offsets[5]:bags.offsets[6]],
                                                     bags.words[bags.offsets[2]:bags.offsets[3]]]))
    word = int(np.argmax(np.asarray(bags.counts.sum(axis=0)).ravel()))
    p = bags.patches(word)
    assert p.shape == (int(bags.counts[:, word].sum()), 4)
    img = p[:, 0].astype(int)
    assert np.all(bags.counts[img, word].toarray().ravel() > 0)
    # every patch is a keypoint of that image
    for i, x, y, s in p[:5]:
        _, kp = features.image(int(i))
        assert np.any(np.all(np.isclose(kp, [x, y, s]), axis=1))
    few = bags.patches(word, max_patches=3)
    assert len(few) == min(3, len(p)) and np.all(few[:, 3] >= np.sort(p[:, 3])[-len(few)] - 1e-6)
    with pytest.raises(ValueError, match="word"):
        bags.patches(vocab.size)


def test_orb_path(images):
    cfg = VisionConfig.from_preset("tiny", detector="orb", vocab_size=64)
    feats = extract_features(images, cfg)
    assert feats.raw.shape[1] == 32 and feats.n_descriptors > 64
    x = feats.descriptors()
    assert x.shape[1] == 256 and set(np.unique(x)) <= {0.0, 1.0}
    # squared L2 between unpacked bits is the Hamming distance
    ham = np.unpackbits(feats.raw[0] ^ feats.raw[1]).sum()
    assert ((x[0] - x[1]) ** 2).sum() == ham
    vocab = vocabulary_from_features(feats, cfg)
    assert vocab.detector == "orb" and vocab.centroids.shape == (64, 256)
    bags = bag_images(images, vocab, cfg)
    assert bags.shape == (len(images), 64) and bags.words_per_image().sum() == feats.n_descriptors
    blank = bag_images(np.zeros((1, 120, 160, 3), np.uint8), vocab, cfg)
    assert blank.counts.nnz == 0


def test_cached_builders(images, cfg, cache_dir):
    cache = Cache(cache_dir)
    v1 = build_vocabulary(images, cfg, cache)
    assert any((cache_dir / "vision-vocabulary").glob("*.json"))
    assert any((cache_dir / "vision-features").glob("*.json"))
    v2 = build_vocabulary(images, cfg, cache)
    assert np.array_equal(v1.centroids, v2.centroids) and v2.meta == v1.meta
    b1 = build_bags(images[:6], v1, cfg, cache)
    b2 = build_bags(images[:6], v1, cfg, cache)
    assert b1 == b2 and b1.n_images == 6
    # a different image set has a different identity
    b3 = build_bags(images[6:12], v1, cfg, cache)
    assert not np.array_equal(b3.counts.toarray(), b1.counts.toarray())
    assert len(list((cache_dir / "vision-bags").glob("*.json"))) == 2
    # a given source key is used instead of the pixel hash
    f = build_features(images[:2], cfg, cache, source_key="two-images")
    assert f.n_images == 2


def test_world_source_key_follows_the_world_version(monkeypatch):
    """Features and bags cached for one version of the world must not be reused for another."""
    from selfhelp_env.vision import world_source_key
    from selfhelp_env.world import WorldConfig, imageset

    for wc, version in ((WorldConfig.from_preset("tiny", layout="towns"), "EARLIER_WORLDS_VERSION"),
                        (WorldConfig.from_preset("tiny"), "JOURNEYS_VERSION")):
        before = world_source_key("citycentre", wc, 0)
        assert before == world_source_key("citycentre", wc, 0)
        assert before != world_source_key("citycentre", wc, 1)
        assert before != world_source_key("college", wc, 0)
        with monkeypatch.context() as m:
            m.setattr(imageset, version, getattr(imageset, version) + "-changed")
            assert world_source_key("citycentre", wc, 0) != before
