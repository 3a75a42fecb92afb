"""Vision stage: OpenCV keypoints and descriptors (SIFT, or ORB), a visual vocabulary learnt by
faiss k-means, exact nearest-word quantisation and the :class:`BagOfWords` container (paper
Sec. III and VI; SIFT stands in for SURF, which is not in OpenCV's free build).

Typical use::

    cfg = VisionConfig.from_preset("small")
    vocab = build_vocabulary(urban, cfg)           # cached; urban is an ImageSet
    bags = build_bags(citycentre, vocab, cfg)      # cached; BagOfWords, one row per image
    bags.counts, bags.binary(), bags.patches(word)
"""

from selfhelp_env.vision.bow import BagOfWords, inverse_document_frequency, tfidf
from selfhelp_env.vision.build import (
    bag_images,
    build_bags,
    build_features,
    build_vocabulary,
    build_world_words,
    images_key,
    images_source,
    quantise_features,
    vocabulary_fingerprint,
    vocabulary_from_features,
    world_source_key,
)
from selfhelp_env.vision.config import DETECTORS, PRESETS, VisionConfig
from selfhelp_env.vision.features import Features, extract_features, to_float
from selfhelp_env.vision.synthetic import synthetic_images
from selfhelp_env.vision.vocabulary import Vocabulary, faiss_threads, train_vocabulary

__all__ = [
    "BagOfWords", "DETECTORS", "Features", "PRESETS", "VisionConfig", "Vocabulary",
    "bag_images", "build_bags", "build_features", "build_vocabulary", "build_world_words",
    "extract_features", "faiss_threads", "images_key", "images_source", "inverse_document_frequency",
    "quantise_features", "synthetic_images", "tfidf", "to_float", "train_vocabulary",
    "vocabulary_fingerprint", "vocabulary_from_features", "world_source_key",
]
