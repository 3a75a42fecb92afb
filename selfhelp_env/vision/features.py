"""Keypoints and descriptors with OpenCV (SIFT by default, ORB as an option).

Descriptors of all images are stored concatenated, with ``offsets`` marking where each image's
rows start, so a whole image set is three arrays whatever the number of keypoints per image.
Raw descriptors are kept as ``uint8`` without loss: OpenCV's SIFT descriptor values are integers
in 0..255 (stored in float32), ORB descriptors are 32 packed bytes. :meth:`Features.descriptors`
gives the float32 vectors k-means and quantisation work on (RootSIFT if configured; ORB bits
unpacked to 256 values in {0, 1}, so squared L2 distance is the Hamming distance).
"""

from __future__ import annotations

import logging
import os
import threading
from collections.abc import Iterable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np
from tqdm.auto import tqdm

from selfhelp_env import _config
from selfhelp_env.vision.config import VisionConfig

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Features:
    """Keypoints and descriptors of a sequence of images.

    Attributes
    ----------
    detector:
        ``"sift"`` or ``"orb"``.
    raw:
        ``(n, 128)`` uint8 SIFT values or ``(n, 32)`` uint8 packed ORB bits, all images' rows
        concatenated in image order.
    keypoints:
        ``(n, 3)`` float32 keypoint ``x, y`` (pixels, column and row) and ``size`` (diameter in
        pixels), row-aligned with ``raw``.
    offsets:
        ``(N + 1,)`` int64; image ``i`` owns rows ``offsets[i]:offsets[i+1]``.
    """

    detector: str
    raw: np.ndarray
    keypoints: np.ndarray
    offsets: np.ndarray

    def __post_init__(self) -> None:
        width = 128 if self.detector == "sift" else 32
        if self.raw.ndim != 2 or self.raw.shape[1] != width or self.raw.dtype != np.uint8:
            raise ValueError(f"raw descriptors must be (n, {width}) uint8 for {self.detector}, got {self.raw.shape} {self.raw.dtype}")
        if self.keypoints.shape != (self.raw.shape[0], 3):
            raise ValueError(f"keypoints must be ({self.raw.shape[0]}, 3), got {self.keypoints.shape}")
        if self.offsets.ndim != 1 or self.offsets[0] != 0 or self.offsets[-1] != self.raw.shape[0] or np.any(np.diff(self.offsets) < 0):
            raise ValueError("offsets must start at 0, end at the number of descriptors and not decrease")

    @property
    def n_images(self) -> int:
        return len(self.offsets) - 1

    def __len__(self) -> int:
        return self.n_images

    @property
    def n_descriptors(self) -> int:
        return int(self.raw.shape[0])

    @property
    def counts(self) -> np.ndarray:
        """``(N,)`` int64 number of keypoints per image."""
        return np.diff(self.offsets)

    @property
    def image_index(self) -> np.ndarray:
        """``(n,)`` int64 image of each descriptor row."""
        return np.repeat(np.arange(self.n_images, dtype=np.int64), self.counts)

    def descriptors(self, rootsift: bool = False, rows: np.ndarray | slice | None = None) -> np.ndarray:
        """Float32 descriptors (all rows, or ``rows``) as k-means and quantisation see them."""
        raw = self.raw if rows is None else self.raw[rows]
        return to_float(raw, self.detector, rootsift)

    def image(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Raw descriptors and keypoints of image ``i``."""
        a, b = int(self.offsets[i]), int(self.offsets[i + 1])
        return self.raw[a:b], self.keypoints[a:b]

    def head(self, m: int) -> Features:
        """The features of the first ``m`` images."""
        m = min(max(int(m), 0), self.n_images)
        end = int(self.offsets[m])
        return Features(self.detector, self.raw[:end], self.keypoints[:end], self.offsets[: m + 1].copy())

    def to_arrays(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """``(arrays, meta)`` (the package's one persistence protocol); :meth:`from_arrays` inverts it."""
        return ({"raw": self.raw, "keypoints": self.keypoints, "offsets": self.offsets},
                {"detector": self.detector, "n_images": self.n_images})

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> Features:
        return cls(meta["detector"], arrays["raw"], arrays["keypoints"], arrays["offsets"])


def to_float(raw: np.ndarray, detector: str, rootsift: bool = False) -> np.ndarray:
    """Convert stored uint8 descriptors to the float32 vectors used for clustering.

    SIFT: the values as float32, or RootSIFT (``sqrt(v / sum(v))`` scaled by 255 so the
    numbers stay in the SIFT range) when ``rootsift``. ORB: bits unpacked to ``{0, 1}``.
    """
    if detector == "orb":
        return np.unpackbits(raw, axis=1).astype(np.float32)
    x = raw.astype(np.float32)
    if rootsift and len(x):
        s = x.sum(axis=1, keepdims=True)
        np.divide(x, np.maximum(s, 1.0), out=x)
        np.sqrt(x, out=x)
        x *= 255.0
    return x


def make_detector(config: VisionConfig):
    """The OpenCV feature detector-descriptor of ``config``."""
    if config.detector == "sift":
        return cv2.SIFT.create(nfeatures=config.max_keypoints, contrastThreshold=config.sift_contrast_threshold)
    return cv2.ORB.create(nfeatures=config.max_keypoints)


def _gray(image: np.ndarray) -> np.ndarray:
    image = np.asarray(image)
    if image.dtype != np.uint8:
        raise ValueError(f"images must be uint8, got {image.dtype}")
    if image.ndim == 2:
        return np.ascontiguousarray(image)
    if image.ndim == 3 and image.shape[2] == 3:
        return cv2.cvtColor(np.ascontiguousarray(image), cv2.COLOR_RGB2GRAY)
    raise ValueError(f"an image must be (H, W) or (H, W, 3), got shape {image.shape}")


def detect(image: np.ndarray, config: VisionConfig, detector=None) -> tuple[np.ndarray, np.ndarray]:
    """Raw uint8 descriptors and ``(x, y, size)`` keypoints of one image (empty arrays if none)."""
    detector = detector if detector is not None else make_detector(config)
    gray = _gray(image)
    if config.preprocess == "clahe":
        gray = cv2.createCLAHE(clipLimit=2.0, tileGridSize=(8, 8)).apply(gray)
    elif config.preprocess == "equalize":
        gray = cv2.equalizeHist(gray)
    kps, desc = detector.detectAndCompute(gray, None)
    width = 128 if config.detector == "sift" else 32
    if desc is None or len(kps) == 0:
        return np.zeros((0, width), np.uint8), np.zeros((0, 3), np.float32)
    kp = np.array([(k.pt[0], k.pt[1], k.size, k.response) for k in kps], np.float32).reshape(-1, 4)
    if len(kp) > config.max_keypoints:  # SIFT may exceed nfeatures on response ties
        keep = np.sort(np.argsort(-kp[:, 3], kind="stable")[: config.max_keypoints])
        kp, desc = kp[keep], desc[keep]
    if config.detector == "sift":
        desc = np.clip(np.rint(desc), 0, 255).astype(np.uint8)
    else:
        desc = np.ascontiguousarray(desc, np.uint8)
    return desc, np.ascontiguousarray(kp[:, :3])


def extract_features(images: Iterable[np.ndarray] | np.ndarray, config: VisionConfig, progress: bool = False,
                     workers: int | None = None) -> Features:
    """Keypoints and descriptors of every image in ``images`` (``(N, H, W, 3)`` RGB or ``(N, H, W)``).

    Images without keypoints (e.g. blank) contribute no rows; their bag of words is empty.
    ``workers`` threads detect images in parallel, each with its own OpenCV detector (OpenCV
    releases the GIL); the default is OpenCV's own thread count (``cv2.getNumThreads()``: the
    number of CPUs, or what the caller set, e.g. 1 in each process of a parallel pool build).
    While the threads run, OpenCV's internal parallelism is set to one thread (one image per
    core is faster than several cores per image: less synchronisation) and restored after.
    Every image is processed independently, so the result does not depend on ``workers``.
    """
    if isinstance(images, np.ndarray) and (images.ndim not in (3, 4) or (images.ndim == 3 and images.shape[-1] == 3)):
        raise ValueError(f"images must be a batch (N, H, W) or (N, H, W, 3), got shape {images.shape}"
                         " (for one RGB image pass image[None])")
    cv_threads = cv2.getNumThreads()
    if workers is None:
        workers = max(1, min(cv_threads, os.cpu_count() or 1))
    _config.check_int("workers", workers, 1)
    seq = images if isinstance(images, np.ndarray) else list(images)
    bar = None
    if progress:
        bar = tqdm(total=len(seq), desc=f"{config.detector} features", unit="img")
    local = threading.local()

    def one(image):
        det = getattr(local, "detector", None)
        if det is None:
            det = local.detector = make_detector(config)
        out = detect(image, config, det)
        if bar is not None:
            bar.update(1)
        return out

    if workers == 1 or len(seq) < 2:
        results = [one(image) for image in seq]
    else:
        cv2.setNumThreads(1)
        try:
            with ThreadPoolExecutor(max_workers=workers) as pool:
                results = list(pool.map(one, seq))
        finally:
            cv2.setNumThreads(cv_threads)
    if bar is not None:
        bar.close()
    width = 128 if config.detector == "sift" else 32
    raw = np.concatenate([d for d, _ in results]) if results else np.zeros((0, width), np.uint8)
    keypoints = np.concatenate([k for _, k in results]) if results else np.zeros((0, 3), np.float32)
    offsets = np.zeros(len(results) + 1, np.int64)
    np.cumsum([len(d) for d, _ in results], out=offsets[1:])
    log.info("extracted %d %s descriptors from %d images (%d threads)", len(raw), config.detector, len(results), workers)
    return Features(config.detector, raw, keypoints, offsets)
