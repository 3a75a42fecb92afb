"""Configuration of the vision stage: detector, vocabulary size, k-means settings."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from selfhelp_env import _config

DETECTORS = ("sift", "orb")
PREPROCESS = ("none", "clahe", "equalize")

#: Preset sizes (NOTES.md): vocabulary 11,000 / 2,000 / 200 words; ``city`` has the paper's.
PRESETS: dict[str, dict[str, Any]] = {
    "paper": dict(vocab_size=11_000, max_keypoints=500, kmeans_iter=12, kmeans_points_per_word=24),
    "small": dict(vocab_size=2_000, max_keypoints=500, kmeans_iter=15, kmeans_points_per_word=64),
    "tiny": dict(vocab_size=200, max_keypoints=200, kmeans_iter=15, kmeans_points_per_word=64),
    "city": dict(vocab_size=11_000, max_keypoints=500, kmeans_iter=12, kmeans_points_per_word=24),
}


@dataclass(frozen=True)
class VisionConfig:
    """Settings of keypoint detection, description and the visual vocabulary.

    Attributes
    ----------
    vocab_size:
        Number of visual words K (k-means centroids).
    detector:
        ``"sift"`` (default; 128-D descriptors, the free stand-in for the paper's SURF) or
        ``"orb"`` (256-bit binary descriptors, unpacked to 256 values in {0, 1} so that squared
        Euclidean distance equals Hamming distance and the same float k-means applies).
    max_keypoints:
        At most this many keypoints per image (the strongest by detector response).
    kmeans_iter:
        Lloyd iterations of k-means.
    kmeans_points_per_word:
        Training descriptors sub-sampled per word: k-means sees at most
        ``vocab_size * kmeans_points_per_word`` descriptors (uniformly drawn with ``seed``);
        0 means use every descriptor.
    kmeans_assign:
        ``"flat"`` exact nearest-centroid assignment during training (faiss ``IndexFlatL2``) or
        ``"hnsw"`` approximate assignment with a faiss HNSW graph over the centroids (much faster
        for thousands of words); ``"auto"`` uses HNSW from 1,000 words on. Quantisation after
        training is always exact.
    rootsift:
        Map SIFT descriptors to RootSIFT (L1-normalise, square root) before clustering and
        quantisation (Arandjelovic & Zisserman 2012); ignored for ORB.
    sift_contrast_threshold:
        OpenCV SIFT ``contrastThreshold`` (lower finds more keypoints in low-contrast renders).
    preprocess:
        Grey-level normalisation before detection: ``"none"``, ``"clahe"`` (contrast-limited
        adaptive histogram equalisation, clip 2, 8 x 8 tiles) or ``"equalize"`` (global
        histogram equalisation); both make words more stable under the revisits' other light.
    seed:
        Seed of the descriptor sub-sample and the k-means initialisation.
    """

    vocab_size: int = 2_000
    detector: str = "sift"
    max_keypoints: int = 500
    kmeans_iter: int = 15
    kmeans_points_per_word: int = 64
    kmeans_assign: str = "auto"
    rootsift: bool = True
    sift_contrast_threshold: float = 0.02
    preprocess: str = "none"
    seed: int = 0

    def __post_init__(self) -> None:
        _config.set_checked(
            self,
            vocab_size=_config.check_int("vocab_size", self.vocab_size, 2),
            detector=_config.check_choice("detector", self.detector, DETECTORS),
            max_keypoints=_config.check_int("max_keypoints", self.max_keypoints, 1),
            kmeans_iter=_config.check_int("kmeans_iter", self.kmeans_iter, 1, 1000),
            kmeans_points_per_word=_config.check_int("kmeans_points_per_word", self.kmeans_points_per_word, 0),
            kmeans_assign=_config.check_choice("kmeans_assign", self.kmeans_assign, ("auto", "flat", "hnsw")),
            rootsift=bool(_config.check_choice("rootsift", self.rootsift, (True, False))),
            sift_contrast_threshold=_config.check_float("sift_contrast_threshold", self.sift_contrast_threshold,
                                                        0.0, 1.0, lo_open=True),
            preprocess=_config.check_choice("preprocess", self.preprocess, PREPROCESS),
            seed=_config.check_int("seed", self.seed, 0),
        )

    @classmethod
    def from_preset(cls, preset: str, **overrides: Any) -> VisionConfig:
        """The preset's sizes (``"paper"``, ``"small"``, ``"tiny"``, ``"city"``) with ``overrides`` applied."""
        return _config.from_preset(cls, PRESETS, preset, overrides)

    @property
    def descriptor_dim(self) -> int:
        """Dimension of the float descriptors k-means sees (128 for SIFT, 256 for ORB)."""
        return 128 if self.detector == "sift" else 256

    def feature_part(self) -> dict[str, Any]:
        """The fields that determine keypoints and descriptors (for cache keys)."""
        return dict(detector=self.detector, max_keypoints=self.max_keypoints, preprocess=self.preprocess,
                    sift_contrast_threshold=self.sift_contrast_threshold if self.detector == "sift" else None)
