"""Synthetic textured images drawn with OpenCV, for tests and benchmarks that must not depend on
the rendered world (shapes, lines, text and noise on a gradient background)."""

from __future__ import annotations

import cv2
import numpy as np

from selfhelp_env import _config

_LETTERS = np.array(list("ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789"))


def synthetic_images(n: int, height: int = 120, width: int = 160, seed: int = 0) -> np.ndarray:
    """``n`` seeded RGB images ``(n, height, width, 3)`` uint8 full of corners and blobs."""
    _config.check_int("n", n, 0)
    _config.check_int("height", height, 16)
    _config.check_int("width", width, 16)
    rng = np.random.default_rng(seed)
    out = np.empty((n, height, width, 3), np.uint8)
    gy, gx = np.mgrid[0:height, 0:width].astype(np.float32)
    for i in range(n):
        c0, c1 = rng.uniform(40, 215, 3), rng.uniform(40, 215, 3)
        t = (gx / width * rng.uniform(0.2, 1) + gy / height * rng.uniform(0, 0.8))[..., None]
        img = np.clip(c0 * (1 - t) + c1 * t, 0, 255).astype(np.uint8)
        img = np.ascontiguousarray(img)
        for _ in range(int(rng.integers(6, 16))):
            color = tuple(int(v) for v in rng.integers(0, 256, 3))
            kind = int(rng.integers(0, 4))
            x0, y0 = int(rng.integers(0, width)), int(rng.integers(0, height))
            if kind == 0:
                x1, y1 = int(rng.integers(0, width)), int(rng.integers(0, height))
                cv2.rectangle(img, (x0, y0), (x1, y1), color, -1 if rng.random() < 0.6 else 2)
            elif kind == 1:
                cv2.circle(img, (x0, y0), int(rng.integers(3, max(4, height // 4))), color, -1)
            elif kind == 2:
                pts = rng.integers(0, [width, height], size=(int(rng.integers(3, 6)), 2)).astype(np.int32)
                cv2.fillPoly(img, [pts], color)
            else:
                text = "".join(rng.choice(_LETTERS, int(rng.integers(2, 6))))
                cv2.putText(img, text, (x0, y0), cv2.FONT_HERSHEY_SIMPLEX, float(rng.uniform(0.3, 1.0)), color, 1)
        noise = rng.normal(0, 6, img.shape)
        out[i] = np.clip(img + noise, 0, 255).astype(np.uint8)
    return out
