"""The second generation of texture generators: what the town styles of the towns world
(``layout="towns"``, world-v4; ``assets/styles.json``) added to the first: corrugated sheds,
warehouses and containers, houses, timber framing, roof tiles, metal, concrete and road surfaces."""

from __future__ import annotations

import cv2
import numpy as np

from selfhelp_env.world.textures.drawing import (
    FACADE,
    GROUND_H,
    GROUND_W,
    _clip,
    _fit_text,
    _grain,
    _jitter,
    _noise,
    _rect,
    _shade,
)
from selfhelp_env.world.textures.themes import _door, brick_wall

# --------------------------------------------------------------------------- town styles (world v2)
_FIRM_WORDS = ("NORDLINE", "OCEANIC", "HARBOUR CO", "TRANSMAR", "BALTIC", "KESTREL", "ATLAS FREIGHT", "PORTLINE")


def _ribs(img, x0, x1, y0, y1, base, pitch: int = 12, depth: float = 0.35, vertical: bool = True) -> None:
    """Corrugation: a periodic light/dark profile across ``pitch`` px."""
    if vertical:
        xs = np.arange(int(x0), int(x1))
        prof = 1.0 - depth / 2 + depth * (0.5 + 0.5 * np.sin(2 * np.pi * xs / pitch))
        img[int(y0):int(y1), int(x0):int(x1)] = base[None, None, :] * prof[None, :, None]
    else:
        ys = np.arange(int(y0), int(y1))
        prof = 1.0 - depth / 2 + depth * (0.5 + 0.5 * np.sin(2 * np.pi * ys / pitch))
        img[int(y0):int(y1), int(x0):int(x1)] = base[None, None, :] * prof[:, None, None]


def _rust(rng, img, amount: float = 0.5) -> np.ndarray:
    h, w = img.shape[:2]
    streak = cv2.resize(rng.random((6, max(2, w // 10)), dtype=np.float32), (w, h), interpolation=cv2.INTER_LINEAR)
    field = np.clip((streak - (1.0 - 0.45 * amount)) * 4, 0, 1)[..., None]
    return img * (1 - field) + field * np.array([120, 70, 40], np.float32)


def corrugated_facade(rng: np.random.Generator, colour: str | None = None) -> np.ndarray:
    """Warehouse cladding: vertical corrugated sheets, rust streaks, a band of high strip
    windows, a painted company name band, downpipes."""
    s = FACADE
    palette = {"blue": (70, 95, 130), "green": (70, 110, 85), "red": (140, 55, 45), "white": (210, 212, 208),
               "grey": (130, 134, 138), "cream": (200, 190, 150)}
    base = _jitter(rng, palette[colour] if colour else palette[str(rng.choice(list(palette)))], 0.08)
    img = np.empty((s, s, 3), np.float32)
    _ribs(img, 0, s, 0, s, base, pitch=int(rng.choice([10, 14, 18])))
    for x in range(0, s, 128):  # sheet joints
        cv2.line(img, (x, 0), (x, s), tuple(float(c) for c in base * 0.5), 2)
    y = int(rng.integers(60, 140))  # strip windows
    for x in range(24, s - 40, int(rng.choice([64, 96]))):
        _rect(img, x, y, x + 44, y + 26, (60, 70, 75))
        _rect(img, x, y, x + 44, y + 26, (30, 30, 30), 2)
        cv2.line(img, (x + 22, y), (x + 22, y + 26), (30, 30, 30), 2)
    if rng.random() < 0.6:
        band = _jitter(rng, rng.choice([(240, 240, 235), (30, 30, 35), (200, 160, 30)]), 0.05)
        _rect(img, 20, s // 2 - 40, s - 20, s // 2 + 20, band)
        _fit_text(img, str(rng.choice(_FIRM_WORDS)), 30, s // 2 - 38, s - 30, s // 2 + 18,
                  (20, 20, 20) if band.mean() > 140 else (240, 240, 235), 3)
    x = int(rng.integers(10, 40))
    _rect(img, x, 0, x + 8, s, (60, 60, 65))
    img = _rust(rng, img, float(rng.uniform(0.2, 0.9)))
    img = _shade(img, _noise(rng, s, s, 96), 0.12)
    return _clip(_grain(rng, img, 3))


def warehouse_ground(rng: np.random.Generator) -> np.ndarray:
    """Warehouse ground floor: corrugated wall, a roller-shutter loading door with hazard-striped
    posts, a personnel door, a bay number."""
    w, h = GROUND_W, GROUND_H
    base = _jitter(rng, rng.choice([(80, 100, 130), (120, 124, 128), (150, 60, 50), (190, 190, 185)]), 0.08)
    img = np.empty((h, w, 3), np.float32)
    _ribs(img, 0, w, 0, h, base, pitch=14)
    x0 = int(rng.integers(40, 120))
    x1 = x0 + 230
    _rect(img, x0, 30, x1, h, (150, 152, 150))
    _ribs(img, x0 + 4, x1 - 4, 34, h, np.array([170, 172, 168], np.float32), pitch=9, depth=0.5, vertical=False)
    for px in (x0 - 14, x1):
        _rect(img, px, 30, px + 14, h, (30, 30, 30))
        for yy in range(30, h, 20):
            cv2.fillPoly(img, [np.array([(px, yy), (px + 14, yy + 10), (px + 14, yy + 18), (px, yy + 8)], np.int32)], (230, 190, 20))
    _rect(img, x0 + 80, 6, x0 + 150, 26, (240, 240, 235))
    _fit_text(img, str(int(rng.integers(1, 40))), x0 + 82, 6, x0 + 148, 26, (20, 20, 20), 2)
    dx = x1 + 40 if x1 + 110 < w else 10
    _rect(img, dx, 80, dx + 60, h, (50, 70, 110))
    return _clip(_grain(rng, _rust(rng, img, 0.4), 3))


def container_side(rng: np.random.Generator) -> np.ndarray:
    """A shipping container's side (12 m x 2.6 m): corrugated paint, a line name, corner castings."""
    w, h = 512, 128
    base = _jitter(rng, rng.choice([(170, 40, 35), (30, 80, 150), (40, 120, 70), (200, 130, 30), (120, 120, 125),
                                    (220, 220, 215), (110, 40, 90)]), 0.08)
    img = np.empty((h, w, 3), np.float32)
    _ribs(img, 0, w, 0, h, base, pitch=10, depth=0.45)
    for x in (0, w - 14):
        _rect(img, x, 0, x + 14, h, base * 0.6)
        _rect(img, x + 2, 2, x + 12, 14, (40, 40, 40))
        _rect(img, x + 2, h - 14, x + 12, h - 2, (40, 40, 40))
    _rect(img, 0, 0, w, 6, base * 0.55)
    _rect(img, 0, h - 6, w, h, base * 0.55)
    if rng.random() < 0.7:
        _fit_text(img, str(rng.choice(_FIRM_WORDS)), 80, 30, w - 80, 100, (245, 245, 240), 3)
    return _clip(_grain(rng, _rust(rng, img, float(rng.uniform(0.0, 0.6))), 3))


def _casement(img, rng, x0, y0, x1, y1, frame=(245, 245, 242)):
    """A uPVC casement window: white frame, two or three panes, a net curtain."""
    _rect(img, x0 - 4, y0 - 4, x1 + 4, y1 + 4, frame)
    n = int(rng.choice([2, 3]))
    pw = (x1 - x0) / n
    net = rng.random() < 0.6
    for i in range(n):
        a, b = x0 + i * pw + 3, x0 + (i + 1) * pw - 3
        c = _jitter(rng, (70, 85, 100), 0.2)
        _rect(img, a, y0 + 3, b, y1 - 3, c)
        if net:
            _rect(img, a, y0 + 3, b, y0 + (y1 - y0) * 0.6, (225, 225, 220))
            for xx in range(int(a) + 3, int(b), 6):
                cv2.line(img, (xx, int(y0 + 3)), (xx, int(y0 + (y1 - y0) * 0.6)), (200, 200, 195), 1)
    _rect(img, x0 - 8, y1 + 2, x1 + 8, y1 + 10, (215, 212, 205))  # sill


def house_facade(rng: np.random.Generator, wall: str | None = None) -> np.ndarray:
    """Suburban house upper floor: pebbledash, render, buff brick or tile hanging, with uPVC
    casement windows."""
    s = FACADE
    wall = wall or str(rng.choice(["pebbledash", "render", "buff", "tiles"]))
    if wall == "buff":
        img = brick_wall(rng, s, s, "yellow", "stretcher").astype(np.float32)
    elif wall == "tiles":  # hung clay tiles: small overlapping scallops
        base = _jitter(rng, (150, 75, 55), 0.1)
        img = np.empty((s, s, 3), np.float32)
        img[:] = base * 0.6
        for j in range(0, s, 12):
            for i in range(-10 + 10 * ((j // 12) % 2), s, 20):
                cv2.ellipse(img, (i + 10, j + 8), (10, 9), 0, 0, 180, tuple(float(c) for c in base * (0.8 + 0.4 * rng.random())), -1)
    else:
        base = _jitter(rng, rng.choice([(220, 215, 200), (235, 232, 222), (210, 200, 175), (200, 205, 200)]), 0.04)
        img = np.empty((s, s, 3), np.float32)
        img[:] = base
        img = _shade(img, _noise(rng, s, s, 2 if wall == "pebbledash" else 64, 2), 0.25 if wall == "pebbledash" else 0.06)
    bay = s // 2
    for j in range(2):
        for i in range(2):
            x0 = i * bay + bay * 0.2
            y0 = j * bay + bay * 0.3
            _casement(img, rng, x0, y0, x0 + bay * 0.6, y0 + bay * 0.4)
    return _clip(_grain(rng, img, 3))


def house_ground(rng: np.random.Generator) -> np.ndarray:
    """Suburban ground floor: a porch door, a wide window or a garage door."""
    h = GROUND_H
    img = house_facade(rng, str(rng.choice(["buff", "render", "pebbledash"])))[:h].astype(np.float32)
    img[:] = house_facade(rng, "buff")[:h] if rng.random() < 0.5 else img
    base = img.reshape(-1, 3).mean(0)
    img[:] = base * 0.15 + img * 0.85
    _door(img, rng, 60, 80, 130, h, surround=(240, 240, 236))
    if rng.random() < 0.45:  # garage
        gc = _jitter(rng, rng.choice([(235, 235, 230), (120, 40, 40), (60, 70, 60)]), 0.1)
        _rect(img, 250, 60, 480, h, gc)
        for yy in range(66, h, 16):
            cv2.line(img, (252, yy), (478, yy), tuple(float(c) for c in gc * 0.7), 2)
    else:
        _casement(img, rng, 240, 70, 460, 190)
    return _clip(img)


def timber_facade(rng: np.random.Generator) -> np.ndarray:
    """Market-town timber framing: white infill panels between black oak studs, braces and
    rails, small leaded casements."""
    s = FACADE
    infill = _jitter(rng, rng.choice([(236, 230, 210), (230, 222, 196), (240, 236, 226)]), 0.03)
    oak = _jitter(rng, rng.choice([(40, 32, 28), (70, 50, 35), (30, 30, 32)]), 0.1)
    img = np.empty((s, s, 3), np.float32)
    img[:] = infill
    img = _shade(img, _noise(rng, s, s, 48), 0.07)
    st = int(rng.choice([48, 64]))
    for x in range(0, s + 1, st):
        _rect(img, x - 6, 0, x + 6, s, oak)
    for y in (0, s // 2 - 6, s - 12):
        _rect(img, 0, y, s, y + 12, oak)
    for x in range(0, s, st * 2):  # braces
        for y0 in (0, s // 2):
            if rng.random() < 0.7:
                a, b = ((x, y0 + 8), (x + st, y0 + s // 2 - 8)) if rng.random() < 0.5 else ((x + st, y0 + 8), (x, y0 + s // 2 - 8))
                cv2.line(img, a, b, tuple(float(c) for c in oak), 9, cv2.LINE_AA)
    bay = s // 2
    for j in range(2):
        for i in range(2):
            x0, y0 = int(i * bay + bay * 0.28), int(j * bay + bay * 0.3)
            x1, y1 = int(x0 + bay * 0.44), int(y0 + bay * 0.36)
            _rect(img, x0 - 6, y0 - 6, x1 + 6, y1 + 6, oak)
            _rect(img, x0, y0, x1, y1, (70, 80, 85))
            for k in range(-8, 8):
                d = k * 9
                cv2.line(img, (x0 + d, y0), (x0 + d + (y1 - y0), y1), (150, 150, 140), 1)
            cv2.line(img, ((x0 + x1) // 2, y0), ((x0 + x1) // 2, y1), tuple(float(c) for c in oak), 4)
    return _clip(_grain(rng, img, 3))


def roof_tiles(rng: np.random.Generator, colour: str | None = None, s: int = 256) -> np.ndarray:
    """Pitched-roof covering: slate (grey-blue), clay pantiles (orange) or plain tiles (brown)."""
    pal = {"slate": (75, 80, 92), "clay": (170, 90, 55), "brown": (110, 70, 55), "green": (80, 110, 90)}
    base = _jitter(rng, pal[colour] if colour else pal[str(rng.choice(list(pal)))], 0.08)
    img = np.empty((s, s, 3), np.float32)
    img[:] = base * 0.5
    for j in range(0, s, 16):
        off = 12 * ((j // 16) % 2)
        for i in range(-24, s, 24):
            _rect(img, i + off + 1, j + 1, i + off + 23, j + 14, base * (0.8 + 0.35 * rng.random()))
    img = _shade(img, _noise(rng, s, s, 48), 0.15)
    return _clip(_grain(rng, img, 4))


def metal(rng: np.random.Generator, colour: str | None = None, s: int = 128) -> np.ndarray:
    """Painted steel (cranes, railings, fences, posts): a flat colour with streaks."""
    pal = {"yellow": (220, 170, 30), "grey": (110, 112, 115), "black": (35, 36, 38), "green": (40, 80, 55),
           "white": (225, 225, 222), "blue": (40, 70, 130), "red": (160, 40, 35)}
    base = _jitter(rng, pal[colour] if colour else pal[str(rng.choice(list(pal)))], 0.05)
    img = np.empty((s, s, 3), np.float32)
    img[:] = base
    img = _shade(img, _noise(rng, s, s, 16, 2), 0.12)
    return _clip(_grain(rng, img, 3))


def concrete(rng: np.random.Generator, s: int = 256) -> np.ndarray:
    """Concrete (quays, yards, plinths): grey with pores, stains and formwork joints."""
    g = float(rng.uniform(140, 175))
    img = np.full((s, s, 3), g, np.float32) * np.array([1.0, 0.99, 0.96], np.float32)
    img = _shade(img, _noise(rng, s, s, 64), 0.15)
    img = _shade(img, _noise(rng, s, s, 3, 1), 0.1)
    for y in range(0, s, 64):
        cv2.line(img, (0, y), (s, y), (g * 0.7,) * 3, 2)
    return _clip(_grain(rng, img, 6))


def road(rng: np.random.Generator, kind: str = "tarmac", s: int = 256) -> np.ndarray:
    """Carriageway surfaces of the town styles: smooth dark ``tarmac``, ``patched`` (worn, with
    repair patches and a drain), ``red`` chip-seal, ``cobbles`` (rounded setts in rows) and
    ``slabs`` (concrete quay slabs with joints and a rail track)."""
    if kind == "cobbles":  # low contrast: a road is not a source of strong features
        base = _jitter(rng, (120, 112, 104), 0.05)
        img = np.empty((s, s, 3), np.float32)
        img[:] = base * 0.85
        for j in range(0, s, 8):
            off = 4 * ((j // 8) % 2)
            for i in range(-8, s + 8, 8):
                cv2.ellipse(img, (i + off + 4, j + 4), (3, 3), 0, 0, 360, tuple(float(v) for v in base * (0.95 + 0.1 * rng.random())), -1, cv2.LINE_AA)
        return _clip(cv2.GaussianBlur(_shade(img, _noise(rng, s, s, 32), 0.1), (3, 3), 0.8))
    if kind == "slabs":
        g = float(rng.uniform(150, 170))
        img = np.full((s, s, 3), g, np.float32) * np.array([1.0, 0.98, 0.94], np.float32)
        img = _shade(img, _noise(rng, s, s, 48), 0.18)
        for k in range(0, s, 64):
            cv2.line(img, (k, 0), (k, s), (g * 0.6,) * 3, 2)
            cv2.line(img, (0, k), (s, k), (g * 0.6,) * 3, 2)
        for y in (100, 156):  # a rail track
            _rect(img, 0, y, s, y + 5, (80, 70, 60))
        for x in range(0, s, 20):
            _rect(img, x, 92, x + 8, 168, (90, 75, 60))
        return _clip(_grain(rng, img, 6))
    tone = {"tarmac": (58, 58, 62), "patched": (88, 86, 84), "red": (120, 62, 52)}[kind]
    img = np.empty((s, s, 3), np.float32)
    img[:] = _jitter(rng, tone, 0.05)
    img = _shade(img, _noise(rng, s, s, 64), 0.12)
    img = _grain(rng, img, 8)
    n = s * s // 40
    xs, ys = rng.integers(0, s, n), rng.integers(0, s, n)
    for x, y, k in zip(xs, ys, rng.random(n), strict=True):
        cv2.circle(img, (int(x), int(y)), 1, tuple(float(c) * (0.6 + 0.8 * k) for c in tone), -1)
    if kind == "patched":
        for _ in range(int(rng.integers(2, 5))):
            x, y = rng.integers(0, s - 60, 2)
            _rect(img, x, y, x + rng.integers(30, 90), y + rng.integers(20, 60), np.array(tone, np.float32) * 0.7)
        cv2.circle(img, (s // 2, s - 30), 14, (40, 40, 40), -1)
        for k in range(-10, 11, 5):
            cv2.line(img, (s // 2 - 12, s - 30 + k), (s // 2 + 12, s - 30 + k), (90, 90, 90), 2)
    return _clip(cv2.GaussianBlur(img, (3, 3), 0.6))
