"""What every texture generation shares: the tile sizes, the words of signs and shop fascias, and
the drawing helpers (value noise, colour jitter, grain, shading, rectangles, fitted text)."""

from __future__ import annotations

import cv2
import numpy as np

FACADE = 512  # px for 2 bays x 2 storeys
GROUND_W, GROUND_H = 512, 256  # 2 bays x 1 storey

_SHOP_WORDS = (
    "BAKERY", "CAFE", "BOOKS", "PHARMACY", "FLORIST", "BUTCHER", "DELI", "TAILOR", "OPTICIAN",
    "NEWS", "SHOES", "GIFTS", "BANK", "PIZZA", "SUSHI", "SALON", "HARDWARE", "MARKET", "KEBAB",
    "TOYS", "MUSIC", "PHONES", "TRAVEL", "HOTEL", "BISTRO", "GALLERY", "JEWELLER", "FASHION",
)
_SHOP_PREFIX = ("THE", "CITY", "KING'S", "OLD", "NEW", "ROYAL", "CORNER", "HIGH ST", "STAR", "GOLDEN")
_STREET_WORDS = ("HIGH ST", "MARKET ST", "QUEEN ST", "PARK RD", "BROAD ST", "CASTLE ST", "STATION RD", "CORN ST")


# --------------------------------------------------------------------------- helpers
def _noise(rng: np.random.Generator, h: int, w: int, scale: int, octaves: int = 3) -> np.ndarray:
    """Value noise in [0, 1], (h, w) float32, with ``octaves`` octaves starting at cell ``scale`` px."""
    out = np.zeros((h, w), np.float32)
    amp, total = 1.0, 0.0
    s = max(1, scale)
    for _ in range(octaves):
        gh, gw = max(2, h // s + 2), max(2, w // s + 2)
        g = rng.random((gh, gw), dtype=np.float32)
        up = cv2.resize(g, (gw * s, gh * s), interpolation=cv2.INTER_LINEAR if s < 8 else cv2.INTER_CUBIC)[:h, :w]
        out += amp * up
        total += amp
        amp *= 0.5
        s = max(1, s // 2)
    out /= total
    return np.clip(out, 0.0, 1.0)


def _clip(img: np.ndarray) -> np.ndarray:
    return np.clip(img, 0, 255).astype(np.uint8)


def _jitter(rng: np.random.Generator, rgb, amount: float) -> np.ndarray:
    return np.clip(np.asarray(rgb, np.float32) * (1.0 + amount * (rng.random(3) - 0.5) * 2), 0, 255)


def _grain(rng: np.random.Generator, img: np.ndarray, sigma: float) -> np.ndarray:
    return img.astype(np.float32) + rng.standard_normal(img.shape, dtype=np.float32) * np.float32(sigma)


def _shade(img: np.ndarray, field: np.ndarray, strength: float) -> np.ndarray:
    return img.astype(np.float32) * (1.0 - strength + 2 * strength * field[..., None])


def _rect(img, x0, y0, x1, y1, color, thickness=-1):
    cv2.rectangle(img, (int(x0), int(y0)), (int(x1), int(y1)), tuple(float(c) for c in color), int(thickness))


def _fit_text(img, text, x0, y0, x1, y1, color, thick=2, font=cv2.FONT_HERSHEY_DUPLEX):
    """Draw ``text`` centred in the box, scaled to fit."""
    w, h = x1 - x0, y1 - y0
    (tw, th), base = cv2.getTextSize(text, font, 1.0, thick)
    scale = min(w * 0.9 / max(tw, 1), h * 0.7 / max(th + base, 1))
    (tw, th), base = cv2.getTextSize(text, font, scale, thick)
    org = (int(x0 + (w - tw) / 2), int(y0 + (h + th) / 2))
    mask = np.zeros(img.shape[:2], np.uint8)
    cv2.putText(mask, text, org, font, scale, 255, max(1, int(thick * scale)), cv2.LINE_AA)
    a = (mask.astype(np.float32) / 255.0)[..., None]
    img[:] = img * (1 - a) + np.asarray(color, np.float32) * a
