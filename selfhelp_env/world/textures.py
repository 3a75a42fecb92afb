"""Procedural, seeded textures (numpy + OpenCV drawing), one generator per surface kind.

Every generator takes a ``numpy.random.Generator`` and returns an ``(H, W, 3) uint8`` RGB image
whose row 0 is the top of the surface. Textures are built into *pools* (a few instances per
kind); per-instance variety in the city comes from drawing an instance from the pool and a
geom tint, which keeps a model far below MuJoCo's 1,000 textures / 1,000 materials.

Texture character is chosen for the bag-of-words stages: brick, medieval stone and foliage are
irregular, granular, earthy (many small blob-like keypoints); modern glass/steel, shop fascias,
road signs and cars are regular, saturated, straight-edged and lettered.

Facade textures span two bays by two storeys (7 m x 7 m at the default sizes); ground-floor
textures span two bays by one storey.
"""

from __future__ import annotations

import functools
import json
import math
import zlib
from collections.abc import Callable
from typing import Any

import cv2
import numpy as np

from selfhelp_env import _config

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


# --------------------------------------------------------------------------- masonry
BRICK_COLOURS = {
    "red": (150, 62, 45), "brown": (112, 66, 48), "yellow": (190, 160, 105),
    "dark": (90, 48, 40), "orange": (176, 92, 56), "grey": (120, 110, 104),
}


def brick_wall(rng: np.random.Generator, h: int, w: int, colour: str | None = None, bond: str | None = None,
               brick_px: tuple[int, int] = (30, 11)) -> np.ndarray:
    """A brick wall: stretcher, Flemish or English bond, mortar joints, per-brick colour variation."""
    colour = colour or rng.choice(list(BRICK_COLOURS))
    bond = bond or rng.choice(["stretcher", "flemish", "english"])
    base = np.asarray(BRICK_COLOURS[colour], np.float32)
    mortar = 0.55 * _jitter(rng, (185, 180, 168), 0.08) + 0.45 * base * 1.1
    bl, bh = brick_px
    joint = 2
    img: np.ndarray = np.empty((h, w, 3), np.float32)
    img[:] = mortar
    rows = h // (bh + joint) + 1
    for r in range(rows):
        y0 = r * (bh + joint)
        if bond == "stretcher":
            units = [bl] * (w // bl + 3)
            off = -(bl // 2) * (r % 2)
        elif bond == "flemish":  # alternating stretcher and header in every course
            units = [bl, bl // 2] * (w // (bl + bl // 2) + 3)
            off = -((bl + bl // 2) // 2) * (r % 2)
        else:  # english: alternate courses of stretchers and headers
            units = ([bl] if r % 2 == 0 else [bl // 2]) * (w // (bl // 2) + 3)
            off = -(bl // 4) * (r % 2)
        x = off
        for u in units:
            if x >= w:
                break
            u = int(u + rng.integers(-2, 3))
            c = base * (0.82 + 0.3 * rng.random()) + rng.normal(0, 5, 3)
            if rng.random() < 0.06:
                c = c * 0.6  # burnt brick
            img[y0:y0 + bh, max(0, x):max(0, x + u - joint)] = c
            x += u
    img = _shade(img, _noise(rng, h, w, 64), 0.14)
    img = _shade(img, _noise(rng, h, w, 4, 2), 0.08)
    img = cv2.GaussianBlur(img, (3, 3), 0.7)
    return _clip(_grain(rng, img, 4))


def stone_wall(rng: np.random.Generator, h: int, w: int, kind: str | None = None) -> np.ndarray:
    """Medieval stone: irregular ashlar courses or rubble, weathered honey/grey limestone."""
    kind = kind or rng.choice(["ashlar", "ashlar", "ashlar", "rubble"])
    base = _jitter(rng, rng.choice([(196, 174, 128), (170, 160, 140), (184, 160, 118), (150, 140, 128)]), 0.06)
    img = np.empty((h, w, 3), np.float32)
    img[:] = np.minimum(base * 1.1 + 12, 255)  # lime mortar joints, lighter than the stone (as brick mortar)
    if kind == "ashlar":
        y = 0
        while y < h:
            ch = int(rng.integers(13, 22))
            x = -int(rng.integers(0, 40))
            while x < w:
                cw = int(rng.integers(24, 52))
                c = base * (0.72 + 0.28 * rng.random())
                img[y + 2:y + ch, max(0, x + 2):max(0, x + cw)] = c
                x += cw
            y += ch
    else:
        n = int(h * w / 500)
        xs, ys = rng.integers(0, w, n), rng.integers(0, h, n)
        for x, y in zip(xs, ys, strict=True):
            ax, ay = int(rng.integers(8, 22)), int(rng.integers(6, 14))
            c = tuple(float(v) for v in base * (0.7 + 0.4 * rng.random()))
            cv2.ellipse(img, (int(x), int(y)), (ax, ay), float(rng.uniform(-20, 20)), 0, 360, c, -1, cv2.LINE_AA)
    img = _shade(img, _noise(rng, h, w, 96), 0.18)
    img = _shade(img, _noise(rng, h, w, 6, 3), 0.16)
    # lichen / weathering stains
    stain = _noise(rng, h, w, 32) > 0.68
    img[stain] *= np.array([0.92, 0.93, 0.87], np.float32)
    return _clip(_grain(rng, img, 7))


def plaster_wall(rng: np.random.Generator, h: int, w: int) -> np.ndarray:
    """Rendered (stucco) wall in a pastel colour with soft stains and hairline cracks."""
    base = _jitter(rng, rng.choice([(226, 214, 180), (214, 190, 170), (200, 214, 200), (230, 226, 214), (222, 196, 150)]), 0.05)
    img = np.empty((h, w, 3), np.float32)
    img[:] = base
    img = _shade(img, _noise(rng, h, w, 80), 0.08)
    img = _shade(img, _noise(rng, h, w, 3, 2), 0.05)
    for _ in range(int(rng.integers(3, 8))):
        x, y = int(rng.integers(0, w)), int(rng.integers(0, h))
        pts = [(x, y)]
        for _ in range(int(rng.integers(3, 7))):
            x += int(rng.integers(-12, 13)); y += int(rng.integers(4, 16))
            pts.append((x, y))
        cv2.polylines(img, [np.array(pts, np.int32)], False, tuple(float(c) for c in base * 0.7), 1, cv2.LINE_AA)
    return _clip(_grain(rng, img, 3))


# --------------------------------------------------------------------------- windows
def _sash_window(img, rng, x0, y0, x1, y1, frame=(235, 235, 230), lintel=None):
    glass = _jitter(rng, (60, 70, 80), 0.25)
    if lintel is not None:
        _rect(img, x0 - 6, y0 - 12, x1 + 6, y0, lintel)
        _rect(img, x0 - 4, y1, x1 + 4, y1 + 8, lintel)
    _rect(img, x0, y0, x1, y1, frame)
    ny, nx = 2, 2 if rng.random() < 0.5 else 3
    m = 5
    gw, gh = (x1 - x0 - m * (nx + 1)) / nx, (y1 - y0 - m * (ny * 2 + 1)) / (ny * 2)
    for j in range(ny * 2):
        for i in range(nx):
            gx, gy = x0 + m + i * (gw + m), y0 + m + j * (gh + m)
            c = glass * (0.7 + 0.6 * rng.random())
            _rect(img, gx, gy, gx + gw, gy + gh, c)
            cv2.line(img, (int(gx + 2), int(gy + gh - 3)), (int(gx + gw * 0.6), int(gy + 3)), tuple(float(v) for v in c * 1.4 + 20), 1)
    if rng.random() < 0.5:  # curtains
        cc = _jitter(rng, rng.choice([(180, 40, 40), (220, 210, 180), (60, 80, 140)]), 0.2)
        _rect(img, x0 + m, y0 + m, x0 + m + (x1 - x0) * 0.2, y1 - m, cc)


def _gothic_window(img, rng, x0, y0, x1, y1, stone):
    glass = _jitter(rng, (55, 60, 70), 0.2)
    cx, w = (x0 + x1) / 2, (x1 - x0)
    surround = tuple(float(c) for c in stone * 0.85)
    pts = [(x0 - 8, y1 + 6), (x0 - 8, y0 + w * 0.5), (cx, y0 - w * 0.45), (x1 + 8, y0 + w * 0.5), (x1 + 8, y1 + 6)]
    cv2.fillPoly(img, [np.array(pts, np.int32)], surround, cv2.LINE_AA)
    pts = [(x0, y1), (x0, y0 + w * 0.5), (cx, y0 - w * 0.3), (x1, y0 + w * 0.5), (x1, y1)]
    cv2.fillPoly(img, [np.array(pts, np.int32)], tuple(float(c) for c in glass), cv2.LINE_AA)
    # leaded lights: diamond lattice
    for k in range(-20, 20):
        d = k * 10
        cv2.line(img, (int(x0 + d), int(y0)), (int(x0 + d + (y1 - y0)), int(y1)), (120, 120, 110), 1, cv2.LINE_AA)
        cv2.line(img, (int(x1 - d), int(y0)), (int(x1 - d - (y1 - y0)), int(y1)), (120, 120, 110), 1, cv2.LINE_AA)
    # re-fill the outside of the arch (the lattice overdrew it) by redrawing the surround ring only
    mull = tuple(float(c) for c in stone * 0.95)
    cv2.line(img, (int(cx), int(y0 - w * 0.3)), (int(cx), int(y1)), mull, 5)
    cv2.line(img, (int(x0), int((y0 + y1) / 2 + 10)), (int(x1), int((y0 + y1) / 2 + 10)), mull, 5)
    _rect(img, x0 - 10, y1, x1 + 10, y1 + 10, mull)


def _door(img, rng, x0, y0, x1, y1, colour=None, surround=None):
    colour = _jitter(rng, colour if colour is not None else rng.choice([(30, 50, 90), (120, 20, 30), (20, 70, 40), (30, 30, 30), (140, 90, 40)]), 0.15)
    if surround is not None:
        _rect(img, x0 - 8, y0 - 10, x1 + 8, y1, surround)
    _rect(img, x0, y0, x1, y1, colour)
    w, h = x1 - x0, y1 - y0
    for j in range(3):
        for i in range(2):
            px0 = x0 + 6 + i * (w - 12) / 2
            py0 = y0 + 6 + j * (h - 12) / 3
            _rect(img, px0 + 3, py0 + 3, px0 + (w - 12) / 2 - 3, py0 + (h - 12) / 3 - 3, colour * 0.7, 2)
    cv2.circle(img, (int(x1 - 10), int(y0 + h * 0.55)), 4, (210, 180, 60), -1)


# --------------------------------------------------------------------------- facades (2 bays x 2 storeys)
def brick_facade(rng: np.random.Generator, colour: str | None = None, bond: str | None = None) -> np.ndarray:
    s = FACADE
    img = brick_wall(rng, s, s, colour, bond).astype(np.float32)
    frame = _jitter(rng, (236, 234, 228), 0.04)
    lintel = _jitter(rng, rng.choice([(200, 195, 185), (120, 50, 40), (170, 160, 150)]), 0.1)
    bay = s // 2
    arched = rng.random() < 0.5
    for j in range(2):
        for i in range(2):
            x0 = i * bay + bay * 0.32
            y0 = j * bay + bay * 0.26
            x1, y1 = x0 + bay * 0.36, y0 + bay * 0.52
            if arched:  # segmental brick arch over the window
                cv2.ellipse(img, (int((x0 + x1) / 2), int(y0)), (int((x1 - x0) / 2 + 8), 22), 0, 180, 360,
                            tuple(float(c) for c in lintel), -1, cv2.LINE_AA)
            _sash_window(img, rng, x0, y0, x1, y1, frame, None if arched else lintel)
    if rng.random() < 0.6:  # string course / drainpipe
        _rect(img, 0, s // 2 - 6, s, s // 2 + 2, lintel)
    if rng.random() < 0.5:
        x = int(rng.integers(8, 20))
        _rect(img, x, 0, x + 7, s, (50, 50, 55))
    return _clip(img)


def medieval_facade(rng: np.random.Generator) -> np.ndarray:
    s = FACADE
    stone = stone_wall(rng, s, s).astype(np.float32)
    base = stone.reshape(-1, 3).mean(0)
    img = stone.copy()
    bay = s // 2
    for j in range(2):
        for i in range(2):
            x0 = i * bay + bay * 0.3
            y0 = j * bay + bay * 0.3
            _gothic_window(img, rng, x0, y0, x0 + bay * 0.4, y0 + bay * 0.6, base)
    # buttress shadow between bays, string course, crenellation line at top
    for x in (0, bay):
        _rect(img, x, 0, x + 18, s, base * 0.7)
        _rect(img, x + 18, 0, x + 24, s, base * 0.5)
    _rect(img, 0, bay - 8, s, bay, base * 0.75)
    if rng.random() < 0.5:
        for k in range(0, s, 48):
            _rect(img, k, 0, k + 26, 16, base * 0.45)
    return _clip(_grain(rng, img, 3))


def plaster_facade(rng: np.random.Generator) -> np.ndarray:
    s = FACADE
    img = plaster_wall(rng, s, s).astype(np.float32)
    base = img.reshape(-1, 3).mean(0)
    shutter = _jitter(rng, rng.choice([(60, 100, 70), (70, 90, 130), (140, 70, 50), (200, 200, 190)]), 0.1)
    bay = s // 2
    for j in range(2):
        for i in range(2):
            x0 = i * bay + bay * 0.3
            y0 = j * bay + bay * 0.22
            x1, y1 = x0 + bay * 0.4, y0 + bay * 0.56
            _rect(img, x0 - 10, y0 - 10, x1 + 10, y1 + 10, base * 1.08)  # moulded surround
            _sash_window(img, rng, x0, y0, x1, y1, (245, 245, 240))
            if rng.random() < 0.7:  # shutters with louvres
                for sx in (x0 - 10 - bay * 0.16, x1 + 10):
                    _rect(img, sx, y0, sx + bay * 0.16, y1, shutter)
                    for yy in range(int(y0) + 4, int(y1), 7):
                        cv2.line(img, (int(sx + 2), yy), (int(sx + bay * 0.16 - 2), yy), tuple(float(c) for c in shutter * 0.6), 1)
    _rect(img, 0, bay - 10, s, bay - 2, base * 0.82)
    return _clip(img)


def modern_facade(rng: np.random.Generator, style: str | None = None) -> np.ndarray:
    """Glass curtain wall, steel panels or ribbon windows: a regular grid of mullions and transoms,
    reflections of the street opposite, office interiors, blinds."""
    s = FACADE
    kind = rng.choice(["curtain", "panel", "ribbon"])
    kind = kind if style is None else style
    glass = _jitter(rng, rng.choice([(70, 110, 140), (40, 70, 90), (100, 130, 120), (60, 80, 110)]), 0.15)
    steel = _jitter(rng, rng.choice([(190, 195, 200), (60, 62, 66), (150, 155, 160), (220, 222, 224)]), 0.05)
    img = np.empty((s, s, 3), np.float32)
    img[:] = steel
    # reflection of a skyline: blocky silhouettes, bright sky above, blurred
    refl: np.ndarray = np.full((s, s), 1.25, np.float32)
    x = 0
    while x < s:
        bw = int(rng.integers(30, 110))
        top = int(rng.integers(s // 5, int(s * 0.75)))
        refl[top:, x:x + bw] = 0.55 + 0.35 * rng.random()
        for wy in range(top + 8, s, 18):  # reflected windows
            refl[wy:wy + 7, x + 4:x + bw - 4:12] *= 0.7
        x += bw
    refl = cv2.GaussianBlur(refl, (0, 0), 2.0)
    nx = int(rng.choice([4, 6, 8]))
    ny = int(rng.choice([4, 6])) if kind != "ribbon" else 4
    cw, ch = s / nx, s / ny
    mull = 4 if kind == "curtain" else 8
    for j in range(ny):
        for i in range(nx):
            x0, y0 = i * cw + mull, j * ch + mull
            x1, y1 = (i + 1) * cw - mull, (j + 1) * ch - mull
            if kind == "ribbon" and j % 2 == 1:
                _rect(img, x0 - mull, y0 - mull, x1 + mull, y1 + mull, steel * (0.9 + 0.1 * rng.random()))
                continue
            if kind == "panel" and (i + j) % 3 == 0:
                _rect(img, x0, y0, x1, y1, steel * 0.85)
                for b in range(int(y0) + 6, int(y1), 10):  # ribbed cladding
                    cv2.line(img, (int(x0), b), (int(x1), b), tuple(float(c) for c in steel * 0.7), 1)
                continue
            sl = (slice(int(y0), int(y1)), slice(int(x0), int(x1)))
            cell = glass * (0.8 + 0.4 * rng.random())
            img[sl] = cell * refl[sl][..., None]
            u = rng.random()
            if u < 0.12:  # lit office: ceiling lights, desks, monitors, a plant
                ix0, ix1, iy0, iy1 = int(x0), int(x1), int(y0), int(y1)
                img[iy0:iy1, ix0:ix1] = img[iy0:iy1, ix0:ix1] * 0.4 + _jitter(rng, (200, 200, 190), 0.05) * 0.6
                for lx in range(ix0 + 6, ix1 - 10, 22):
                    _rect(img, lx, iy0 + 3, lx + 12, iy0 + 6, (250, 250, 240))
                dy = iy0 + int((iy1 - iy0) * 0.62)
                _rect(img, ix0, dy, ix1, dy + 4, (90, 80, 70))
                for mx in rng.uniform(ix0, max(ix0 + 1, ix1 - 14), int(rng.integers(1, 4))):
                    _rect(img, mx, dy - 14, mx + 12, dy - 2, (30, 30, 35))
                if rng.random() < 0.5:
                    px = int(rng.uniform(ix0 + 4, max(ix0 + 5, ix1 - 8)))
                    cv2.circle(img, (px, dy - 10), 7, (50, 110, 50), -1)
            elif u < 0.4:  # blinds
                lim = int(y0 + (y1 - y0) * rng.uniform(0.3, 0.9))
                img[int(y0):lim, int(x0):int(x1)] = _jitter(rng, (215, 212, 200), 0.05)
                for b in range(int(y0), lim, 4):
                    img[b, int(x0):int(x1)] *= 0.75
            if kind == "curtain":  # transom
                ty = int(y0 + (y1 - y0) * 0.72)
                cv2.line(img, (int(x0), ty), (int(x1), ty), tuple(float(c) for c in steel), 3)
    # bright mullion highlights and dark shadow lines: crisp, long straight edges
    hi = tuple(float(c) for c in np.minimum(steel * 1.3 + 30, 255))
    lo = tuple(float(c) for c in steel * 0.35)
    for i in range(nx + 1):
        x = int(i * cw)
        cv2.line(img, (x - 2, 0), (x - 2, s), hi, 2)
        cv2.line(img, (x + 2, 0), (x + 2, s), lo, 2)
    for j in range(ny + 1):
        y = int(j * ch)
        cv2.line(img, (0, y - 2), (s, y - 2), hi, 2)
        cv2.line(img, (0, y + 2), (s, y + 2), lo, 2)
    return _clip(img)


# --------------------------------------------------------------------------- ground floors (2 bays x 1 storey)
def ground_floor(rng: np.random.Generator, theme: str) -> np.ndarray:
    """Ground floor of a building in ``theme``: doors and windows in the theme's wall."""
    w, h = GROUND_W, GROUND_H
    if theme == "brick":
        img = brick_wall(rng, h, w).astype(np.float32)
        _door(img, rng, 70, 70, 150, h, surround=(225, 222, 215))
        _sash_window(img, rng, 320, 50, 430, 200, (236, 234, 228), (200, 195, 185))
    elif theme == "medieval":
        img = stone_wall(rng, h, w).astype(np.float32)
        base = img.reshape(-1, 3).mean(0)
        # pointed arch doorway
        pts = [(80, h), (80, 110), (130, 50), (180, 110), (180, h)]
        cv2.fillPoly(img, [np.array(pts, np.int32)], tuple(float(c) for c in base * 0.8))
        pts = [(92, h), (92, 115), (130, 65), (168, 115), (168, h)]
        cv2.fillPoly(img, [np.array(pts, np.int32)], (60, 40, 25))
        for x in range(100, 168, 12):
            cv2.line(img, (x, 90), (x, h), (35, 22, 14), 2)
        _gothic_window(img, rng, 330, 80, 420, 210, base)
    elif theme == "plaster":
        img = plaster_wall(rng, h, w).astype(np.float32)
        base = img.reshape(-1, 3).mean(0)
        _rect(img, 0, h - 40, w, h, base * 0.75)  # plinth
        _door(img, rng, 300, 70, 380, h, surround=base * 1.1)
        _sash_window(img, rng, 80, 60, 190, 190, (245, 245, 240))
    elif theme == "modern":
        img = _modern_lobby(rng)
    else:  # shops
        img = shopfront(rng)
    return _clip(img)


def _modern_lobby(rng: np.random.Generator) -> np.ndarray:
    """A glazed modern ground floor: a lit lobby behind full-height glass (reception, people,
    plants, posters), revolving door, a company sign and a bike rack."""
    w, h = GROUND_W, GROUND_H
    steel = _jitter(rng, rng.choice([(70, 72, 78), (180, 184, 190), (40, 42, 46)]), 0.05)
    img = np.empty((h, w, 3), np.float32)
    img[:] = _jitter(rng, (205, 205, 195), 0.05)  # lit interior
    _rect(img, 0, 0, w, 24, steel)
    x: float
    for x in range(0, w, 20):  # ceiling lights
        _rect(img, x + 4, 30, x + 14, 34, (250, 250, 240))
    _rect(img, 0, h - 70, w, h - 60, (150, 140, 130))  # desk line
    for _ in range(int(rng.integers(4, 9))):  # people: head and body
        x = float(rng.uniform(10, w - 20))
        c = rng.integers(20, 200, 3)
        _rect(img, x, h - 120, x + 16, h - 30, c)
        cv2.circle(img, (int(x + 8), h - 130), 8, (int(rng.integers(60, 200)), int(rng.integers(40, 150)), 90), -1)
    for x in rng.uniform(10, w - 30, int(rng.integers(1, 3))):  # plants
        cv2.circle(img, (int(x + 10), h - 60), 16, (40, 100, 40), -1)
        _rect(img, x, h - 50, x + 20, h - 24, (120, 90, 60))
    if rng.random() < 0.6:  # poster
        x = float(rng.uniform(20, w - 90))
        _rect(img, x, 60, x + 60, 140, rng.integers(40, 250, 3))
        _fit_text(img, str(rng.choice(["OPEN", "SALE", "NEW", "24/7"])), x + 4, 80, x + 56, 120, (255, 255, 255), 2)
    refl = cv2.GaussianBlur(rng.random((h, w), dtype=np.float32), (0, 0), 12)
    img *= (0.8 + 0.5 * (refl - refl.min()) / (np.ptp(refl) + 1e-6))[..., None]
    for x in range(0, w + 1, int(rng.choice([64, 128]))):  # mullions
        _rect(img, x - 4, 0, x + 4, h, steel)
    _rect(img, 0, h - 8, w, h, steel * 0.8)
    cx = int(rng.choice([128, 384]))  # revolving door
    cv2.circle(img, (cx, h - 60), 52, tuple(float(c) for c in steel), 4)
    cv2.line(img, (cx, h - 112), (cx, h - 8), tuple(float(c) for c in steel), 4)
    sign = _jitter(rng, rng.choice([(20, 60, 140), (200, 30, 40), (20, 20, 20), (240, 240, 240)]), 0.05)
    fg = (255, 255, 255) if sign.mean() < 140 else (20, 20, 20)
    _rect(img, 20, 2, 220, 22, sign)
    _fit_text(img, str(rng.choice(["NOVA HOUSE", "ATLAS", "ZENITH PLC", "UNITY TOWER", "APEX", "VERTEX", "ORBIT"])), 24, 2, 216, 22, fg, 2)
    return _clip(_grain(rng, img, 2))


def shopfront(rng: np.random.Generator) -> np.ndarray:
    """A shop ground floor: two display windows full of goods, a door, pilasters, a stall riser."""
    w, h = GROUND_W, GROUND_H
    frame = _jitter(rng, rng.choice([(30, 30, 35), (25, 60, 40), (110, 20, 30), (30, 40, 90), (230, 230, 225)]), 0.1)
    img = np.empty((h, w, 3), np.float32)
    img[:] = frame
    for bx in (0, w // 2):
        _rect(img, bx, 0, bx + 16, h, frame * 0.7)  # pilaster
        x0, x1 = bx + 26, bx + w // 2 - 10
        door = rng.random() < 0.5
        if door:
            _rect(img, x1 - 70, 30, x1, h, (60, 70, 80))
            _rect(img, x1 - 64, 36, x1 - 6, h - 6, (100, 120, 130))
            x1 -= 80
        _rect(img, x0, 30, x1, h - 50, (45, 55, 60))  # display window
        for _ in range(int(rng.integers(12, 26))):  # goods on shelves
            gx = rng.uniform(x0, x1 - 20)
            gy = rng.uniform(60, h - 70)
            gw, gh = rng.uniform(8, 30), rng.uniform(10, 40)
            c = rng.integers(30, 255, 3)
            _rect(img, gx, gy, gx + gw, gy + gh, c)
        for sy in (90, 150):
            _rect(img, x0, sy, x1, sy + 4, (200, 200, 200))
        cv2.line(img, (int(x0 + 10), 40), (int(x0 + 60), h - 60), (200, 210, 220), 2)  # glint
        _rect(img, x0, h - 50, x1, h, frame * 0.85)  # stall riser
        _rect(img, x0 + 8, h - 42, x1 - 8, h - 8, frame * 0.6, 2)
    return _clip(img)


def fascia(rng: np.random.Generator) -> np.ndarray:
    """A shop sign board: a saturated background, a name in large letters, a border."""
    w, h = 512, 96
    bg = _jitter(rng, rng.choice([(20, 30, 80), (150, 20, 30), (20, 90, 50), (20, 20, 20), (230, 200, 40), (240, 240, 235), (120, 30, 110)]), 0.1)
    fg = (250, 250, 245) if bg.mean() < 140 else (20, 20, 25)
    img = np.empty((h, w, 3), np.float32)
    img[:] = bg
    _rect(img, 4, 4, w - 5, h - 5, (215, 180, 60) if rng.random() < 0.5 else fg, 3)
    words = _SHOP_WORDS[int(rng.integers(len(_SHOP_WORDS)))]
    if rng.random() < 0.6:
        words = f"{_SHOP_PREFIX[int(rng.integers(len(_SHOP_PREFIX)))]} {words}"
    font = int(rng.choice([cv2.FONT_HERSHEY_DUPLEX, cv2.FONT_HERSHEY_TRIPLEX, cv2.FONT_HERSHEY_SIMPLEX]))
    _fit_text(img, words, 20, 8, w - 20, h - 8, fg, 3, font)
    return _clip(img)


def awning(rng: np.random.Generator) -> np.ndarray:
    w, h = 256, 64
    a, b = _jitter(rng, rng.choice([(180, 30, 40), (30, 90, 50), (30, 50, 120), (220, 160, 30)]), 0.1), np.array([240, 238, 230], np.float32)
    img = np.empty((h, w, 3), np.float32)
    for i in range(0, w, 32):
        img[:, i:i + 16] = a
        img[:, i + 16:i + 32] = b
    for i in range(0, w, 32):  # scalloped edge
        cv2.ellipse(img, (i + 8, h - 6), (8, 6), 0, 0, 180, (60, 60, 60), -1)
    return _clip(img)


# --------------------------------------------------------------------------- street furniture, vehicles
def road_sign(rng: np.random.Generator) -> np.ndarray:
    """A road sign plate: speed limit roundel, warning triangle, no entry, blue direction board, street name."""
    s = 256
    kind = rng.choice(["limit", "warning", "noentry", "direction", "name", "parking"])
    img = np.full((s, s, 3), 60, np.float32)
    c = (s // 2, s // 2)
    if kind == "limit":
        img[:] = (235, 235, 235)
        cv2.circle(img, c, 118, (200, 20, 25), 26, cv2.LINE_AA)
        _fit_text(img, str(int(rng.choice([20, 30, 40, 50]))), 60, 70, 196, 186, (10, 10, 10), 5, cv2.FONT_HERSHEY_DUPLEX)
    elif kind == "warning":
        img[:] = (235, 235, 235)
        pts = np.array([(128, 10), (246, 230), (10, 230)], np.int32)
        cv2.fillPoly(img, [pts], (200, 20, 25), cv2.LINE_AA)
        pts2 = np.array([(128, 60), (206, 204), (50, 204)], np.int32)
        cv2.fillPoly(img, [pts2], (240, 240, 240), cv2.LINE_AA)
        _fit_text(img, "!", 100, 100, 156, 200, (10, 10, 10), 6)
    elif kind == "noentry":
        img[:] = (235, 235, 235)
        cv2.circle(img, c, 120, (200, 20, 25), -1, cv2.LINE_AA)
        _rect(img, 40, 108, 216, 148, (250, 250, 250))
    elif kind == "parking":
        img[:] = (20, 60, 170)
        _rect(img, 8, 8, s - 9, s - 9, (250, 250, 250), 8)
        _fit_text(img, "P", 40, 20, 216, 236, (250, 250, 250), 8)
    elif kind == "direction":
        img[:] = (20, 70, 40) if rng.random() < 0.5 else (20, 60, 170)
        _rect(img, 6, 6, s - 7, s - 7, (250, 250, 250), 5)
        for y in (20, 100, 180):
            word = _STREET_WORDS[int(rng.integers(len(_STREET_WORDS)))].split()[0]
            _fit_text(img, word, 20, y, 200, y + 60, (250, 250, 250), 3)
            tip = 236
            cv2.arrowedLine(img, (206, y + 30), (tip, y + 30), (250, 250, 250), 5, tipLength=0.6)
    else:  # street name plate
        img[:] = (245, 245, 245)
        _rect(img, 6, 60, s - 7, s - 61, (10, 10, 10), 6)
        _fit_text(img, _STREET_WORDS[int(rng.integers(len(_STREET_WORDS)))], 16, 70, 240, 186, (10, 10, 10), 4)
        _fit_text(img, "W1", 100, 190, 156, 240, (200, 20, 25), 2)
    return _clip(img)


def car_side(rng: np.random.Generator) -> np.ndarray:
    """The side view of a car (fits a 4.2 m x 1.5 m box face): body, glasshouse, wheels, doors."""
    w, h = 512, 192
    body = _jitter(rng, rng.choice([(180, 20, 20), (20, 40, 120), (220, 220, 220), (30, 30, 30), (120, 120, 125), (200, 160, 20), (20, 100, 60)]), 0.1)
    img = np.empty((h, w, 3), np.float32)
    img[:] = (25, 25, 28)  # underside shadow / background between wheels
    # body and cabin
    cv2.fillPoly(img, [np.array([(0, 80), (30, 60), (490, 60), (512, 85), (512, 150), (0, 150)], np.int32)], tuple(float(c) for c in body), cv2.LINE_AA)
    cv2.fillPoly(img, [np.array([(110, 62), (170, 8), (380, 8), (440, 62)], np.int32)], tuple(float(c) for c in body * 0.92), cv2.LINE_AA)
    for x0, x1 in ((178, 268), (276, 372)):  # side windows
        cv2.fillPoly(img, [np.array([(x0, 58), (x0 + (15 if x0 < 200 else 0), 16), (x1 - (0 if x1 < 300 else 15), 16), (x1, 58)], np.int32)], (60, 75, 90), cv2.LINE_AA)
        cv2.line(img, (x0 + 10, 50), (x0 + 40, 22), (150, 170, 185), 2)
    for x in (272, 376):  # door shut lines and handles
        cv2.line(img, (x, 62), (x, 145), tuple(float(c) for c in body * 0.5), 2)
    for x in (230, 330):
        _rect(img, x, 76, x + 26, 82, (200, 200, 200))
    _rect(img, 0, 108, w, 112, tuple(float(c) for c in body * 0.7))  # swage line
    cv2.ellipse(img, (500, 95), (12, 10), 0, 0, 360, (240, 160, 40), -1)
    cv2.ellipse(img, (8, 95), (10, 10), 0, 0, 360, (180, 20, 20), -1)
    for cx in (100, 412):  # wheels: tyre, rim, spokes
        cv2.circle(img, (cx, 148), 44, (15, 15, 15), -1, cv2.LINE_AA)
        cv2.circle(img, (cx, 148), 28, (170, 172, 178), -1, cv2.LINE_AA)
        for a in range(0, 360, 72):
            ax, ay = cx + 24 * math.cos(math.radians(a)), 148 + 24 * math.sin(math.radians(a))
            cv2.line(img, (cx, 148), (int(ax), int(ay)), (90, 90, 95), 4)
        cv2.circle(img, (cx, 148), 8, (60, 60, 60), -1)
    _rect(img, 0, 186, w, h, (25, 25, 28))
    return _clip(_grain(rng, img, 2))


def car_end(rng: np.random.Generator) -> np.ndarray:
    w, h = 192, 192
    img = np.full((h, w, 3), 40, np.float32)
    _rect(img, 20, 30, 172, 80, (60, 75, 90))
    _rect(img, 40, 120, 152, 150, (230, 230, 225))
    _fit_text(img, "AB12 CDE", 44, 122, 150, 148, (10, 10, 10), 2)
    return _clip(img)


# --------------------------------------------------------------------------- vegetation, ground
def foliage(rng: np.random.Generator, s: int = 256) -> np.ndarray:
    """Leafy canopy: layered small leaves in greens over dark gaps."""
    base = _jitter(rng, rng.choice([(60, 100, 40), (80, 110, 50), (50, 85, 45), (100, 115, 45)]), 0.1)
    img = np.empty((s, s, 3), np.float32)
    img[:] = base * 0.22
    for layer in range(3):
        n = int(s * s / (70 - 15 * layer))
        xs, ys = rng.integers(0, s, n), rng.integers(0, s, n)
        shade = 0.55 + 0.45 * layer
        cols = np.minimum(base * (shade + 0.5 * rng.random((n, 1))), 255)
        ang = rng.uniform(0, 180, n)
        ax = rng.integers(4, 10, n)
        for x, y, c, a, r in zip(xs, ys, cols, ang, ax, strict=True):
            cv2.ellipse(img, (int(x), int(y)), (int(r), int(r) // 2 + 1), float(a), 0, 360, (float(c[0]), float(c[1]), float(c[2])), -1)
    img = _shade(img, _noise(rng, s, s, 48), 0.3)
    # dark gaps between leaf clusters
    gaps = _noise(rng, s, s, 12, 2) < 0.33
    img[gaps] *= 0.45
    return _clip(_grain(rng, img, 6))


def hedge(rng: np.random.Generator, s: int = 256) -> np.ndarray:
    img = foliage(rng, s).astype(np.float32)
    img = _shade(img, _noise(rng, s, s, 3, 1), 0.25)  # fine clipped twigs
    return _clip(img * 1.05)


def flowers(rng: np.random.Generator, s: int = 256) -> np.ndarray:
    """A flower bed: dark soil, green leaves, bright petals."""
    img = np.empty((s, s, 3), np.float32)
    img[:] = _jitter(rng, (70, 50, 35), 0.1)
    for col, n, r in (((50, 110, 40), s * s // 60, 5), (None, s * s // 90, 3)):
        xs, ys = rng.integers(0, s, n), rng.integers(0, s, n)
        palette = [(220, 40, 50), (240, 200, 40), (240, 240, 240), (150, 60, 170), (240, 120, 30)]
        pal = palette[int(rng.integers(len(palette)))], palette[int(rng.integers(len(palette)))]
        for x, y, k in zip(xs, ys, rng.random(n), strict=True):
            c = col if col is not None else pal[int(k * 2) % 2]
            cv2.circle(img, (int(x), int(y)), r, tuple(float(v) * (0.8 + 0.4 * k) for v in c), -1)
    return _clip(_grain(rng, img, 5))


def bark(rng: np.random.Generator, s: int = 128) -> np.ndarray:
    base = _jitter(rng, (95, 80, 65), 0.15)
    n = _noise(rng, s, s, 4, 2)
    streak = cv2.resize(rng.random((8, s), dtype=np.float32), (s, s), interpolation=cv2.INTER_LINEAR)
    img = base[None, None, :] * (0.5 + 0.5 * (0.6 * streak + 0.4 * n))[..., None]
    return _clip(_grain(rng, img, 6))


def grass(rng: np.random.Generator, s: int = 256) -> np.ndarray:
    base = _jitter(rng, (80, 125, 50), 0.1)
    img = np.empty((s, s, 3), np.float32)
    img[:] = base
    img = _shade(img, _noise(rng, s, s, 64), 0.2)
    n = s * s // 4
    xs, ys = rng.integers(0, s, n), rng.integers(0, s, n)
    dx = rng.integers(-2, 3, n)
    f = 0.5 + 0.9 * rng.random(n)
    for x, y, d, k in zip(xs, ys, dx, f, strict=True):
        cv2.line(img, (int(x), int(y)), (int(x + d), int(y - 5)), tuple(float(c) for c in base * k), 1)
    return _clip(_grain(rng, img, 6))


def asphalt(rng: np.random.Generator, s: int = 256) -> np.ndarray:
    g = 78 + 20 * rng.random()
    img: np.ndarray = np.full((s, s, 3), g, np.float32)
    img = _shade(img, _noise(rng, s, s, 64), 0.12)
    img = _grain(rng, img, 10)
    n = s * s // 30
    xs, ys = rng.integers(0, s, n), rng.integers(0, s, n)
    for x, y, k in zip(xs, ys, rng.random(n), strict=True):
        cv2.circle(img, (int(x), int(y)), 1 + int(k > 0.8), (g * (0.55 + 0.9 * k),) * 3, -1)
    img = cv2.GaussianBlur(img, (3, 3), 0.6)
    return _clip(img)


def paving(rng: np.random.Generator, kind: str | None = None, s: int = 256) -> np.ndarray:
    """Paving slabs, setts (cobbles) or gravel."""
    kind = kind or rng.choice(["slabs", "setts"])
    if kind == "gravel":
        base = _jitter(rng, (170, 160, 140), 0.05)
        img = np.empty((s, s, 3), np.float32)
        img[:] = base
        n = s * s // 12
        xs, ys = rng.integers(0, s, n), rng.integers(0, s, n)
        for x, y in zip(xs, ys, strict=True):
            cv2.circle(img, (int(x), int(y)), int(rng.integers(1, 3)), tuple(float(c) for c in base * (0.6 + 0.6 * rng.random())), -1)
        return _clip(_grain(rng, img, 6))
    base = _jitter(rng, rng.choice([(170, 165, 158), (150, 140, 130), (190, 180, 160)]), 0.05)
    img = np.empty((s, s, 3), np.float32)
    img[:] = base * 0.55
    step = 64 if kind == "slabs" else 21
    for j in range(0, s, step):
        off = (step // 2) * ((j // step) % 2)
        for i in range(-step, s + step, step):
            c = base * (0.8 + 0.3 * rng.random())
            x0 = i + off
            if kind == "slabs":
                _rect(img, x0 + 2, j + 2, x0 + step - 2, j + step - 2, c)
            else:
                cv2.ellipse(img, (int(x0 + step / 2), int(j + step / 2)), (step // 2 - 2, step // 2 - 3), 0, 0, 360, tuple(float(v) for v in c), -1, cv2.LINE_AA)
    img = _shade(img, _noise(rng, s, s, 32), 0.12)
    return _clip(_grain(rng, img, 6))


def roof(rng: np.random.Generator, s: int = 128) -> np.ndarray:
    base = _jitter(rng, rng.choice([(90, 60, 50), (70, 70, 80), (120, 70, 50)]), 0.1)
    img = np.empty((s, s, 3), np.float32)
    img[:] = base
    for j in range(0, s, 10):
        off = 8 * ((j // 10) % 2)
        for i in range(-16, s, 16):
            _rect(img, i + off + 1, j + 1, i + off + 15, j + 9, base * (0.8 + 0.4 * rng.random()))
    return _clip(img)


def wood(rng: np.random.Generator, s: int = 128) -> np.ndarray:
    base = _jitter(rng, (130, 90, 55), 0.1)
    img = np.empty((s, s, 3), np.float32)
    img[:] = base
    for j in range(0, s, 16):
        img[j:j + 14] = base * (0.8 + 0.4 * rng.random())
        img[j + 14:j + 16] = base * 0.4
    img = _shade(img, _noise(rng, s, s, 6, 2), 0.15)
    return _clip(img)


def road_marking(rng: np.random.Generator) -> np.ndarray:
    return np.full((16, 16, 3), 235, np.uint8)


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


# --------------------------------------------------------------------------- composable facades (district kinds)
# A district kind's facade is data: a wall kind, a window kind and the details around them (see
# :func:`facade`); a ground floor is a wall and a row of openings (see :func:`facade_ground`).
# Sizes are in texture pixels: a facade tile is 512 px for 7 m (73 px per metre) and holds
# ``cols`` bays by ``rows`` storeys.

PALETTE = {
    "white": (236, 234, 228), "cream": (226, 214, 180), "ivory": (232, 226, 208), "buff": (196, 170, 120),
    "honey": (196, 174, 128), "portland": (214, 210, 196), "grey": (150, 150, 148), "dark_grey": (80, 82, 86),
    "charcoal": (46, 48, 52), "black": (28, 28, 30), "red": (150, 62, 45), "brown": (112, 66, 48),
    "dark_brick": (90, 48, 40), "orange": (176, 92, 56), "yellow": (190, 160, 105), "blue_brick": (70, 70, 82),
    "pink": (214, 170, 160), "sage": (170, 190, 160), "sky": (150, 180, 205), "navy": (34, 48, 84),
    "green": (40, 90, 60), "teal": (40, 110, 120), "maroon": (110, 30, 36), "mustard": (200, 160, 50),
    "rust": (140, 70, 40), "sand": (206, 190, 150), "slate": (75, 80, 92), "terracotta": (180, 90, 60),
    "steel": (150, 155, 162), "silver": (200, 204, 208), "oak": (60, 45, 32), "timber": (150, 110, 70),
    "glass": (60, 75, 90), "glass_blue": (60, 95, 130), "glass_green": (80, 115, 110), "bronze": (90, 70, 50),
    "flint": (52, 54, 58), "chalk": (225, 222, 210), "lime": (220, 214, 196), "concrete": (158, 156, 150),
}


def _colour(rng: np.random.Generator, v, jitter: float = 0.06) -> np.ndarray:
    """A colour parameter: a :data:`PALETTE` name, an ``[r, g, b]`` list, or a list of these (one
    drawn); jittered by ``jitter``."""
    if isinstance(v, str):
        return _jitter(rng, PALETTE[v], jitter)
    if isinstance(v, (list, tuple)) and v and isinstance(v[0], (str, list, tuple)):
        return _colour(rng, v[int(rng.integers(len(v)))], jitter)
    return _jitter(rng, v, jitter)


def _choose(rng: np.random.Generator, v):
    """A categorical parameter: a value, or a list of values of which one is drawn."""
    if isinstance(v, (list, tuple)) and v and all(isinstance(x, str) for x in v):
        return str(v[int(rng.integers(len(v)))])
    return v


def _grain1(rng: np.random.Generator, img: np.ndarray, sigma: float) -> np.ndarray:
    """Grey film grain (one draw per pixel, shared by the channels)."""
    return img + rng.standard_normal(img.shape[:2] + (1,), dtype=np.float32) * np.float32(sigma)


def _mean(img: np.ndarray) -> np.ndarray:
    return img[::8, ::8].reshape(-1, 3).mean(0)


def _t(c) -> tuple:
    return tuple(float(x) for x in np.clip(c, 0, 255))


def _pair(v, default) -> tuple[float, float]:
    v = default if v is None else v
    return (float(v), float(v)) if isinstance(v, (int, float)) else (float(v[0]), float(v[1]))


# ---- walls: (rng, h, w, p) -> float32 image
def _wall_brick(rng, h, w, p):
    base = _colour(rng, p.get("colour", "red"))
    mortar = _colour(rng, p.get("mortar", [[190, 184, 170]]), 0.05)
    bl, bh = (int(v) for v in _pair(p.get("brick"), (30, 11)))
    joint = int(p.get("joint", 2))
    bond = _choose(rng, p.get("bond", "stretcher"))
    bands = p.get("bands")  # polychrome: {"every": courses, "colour": c, "height": courses}
    band_c = _colour(rng, bands.get("colour", "cream")) if bands else None
    diaper = _colour(rng, p["diaper"]) if p.get("diaper") else None
    burnt = float(p.get("burnt", 0.06))
    var = float(p.get("variation", 0.3))
    img = np.empty((h, w, 3), np.float32)
    img[:] = mortar
    course = bh + joint
    for r in range(h // course + 1):
        y0 = r * course
        if bond == "flemish":
            units, off = [bl, bl // 2], -((bl + bl // 2) // 2) * (r % 2)
        elif bond == "english":
            units, off = ([bl] if r % 2 == 0 else [bl // 2]), -(bl // 4) * (r % 2)
        elif bond == "header":
            units, off = [bl // 2], -(bl // 4) * (r % 2)
        elif bond == "stack":
            units, off = [bl], 0
        elif bond == "garden":  # three courses of stretchers, one of headers
            units, off = ([bl // 2] if r % 4 == 3 else [bl]), -(bl // 2) * (r % 2)
        else:
            units, off = [bl], -(bl // 2) * (r % 2)
        in_band = bands is not None and (r % int(bands.get("every", 8))) < int(bands.get("height", 2))
        n = w // max(1, min(units)) + 3
        widths = np.resize(np.asarray(units, np.int64), n) + rng.integers(-1, 2, n)
        starts = off + np.concatenate([[0], np.cumsum(widths)[:-1]])
        cols = (band_c if in_band else base)[None, :] * (1 - var / 2 + var * rng.random((n, 1))) + rng.normal(0, 4, (n, 3))
        if diaper is not None:
            period = int(p.get("diaper_period", 8))
            on = np.abs((starts // max(1, bl // 2) + 2 * period) % period - period // 2) == abs(r % period - period // 2)
            cols[on] = diaper[None, :] * (0.9 + 0.2 * rng.random((int(on.sum()), 1)))
        cols[rng.random(n) < burnt] *= 0.62
        for x, u, c in zip(starts.tolist(), widths.tolist(), cols, strict=True):
            if x >= w:
                break
            img[y0:y0 + bh, max(0, x):max(0, x + u - joint)] = c
    img = _shade(img, _noise(rng, h, w, 64), 0.12)
    return cv2.GaussianBlur(img, (3, 3), 0.6)


def _wall_ashlar(rng, h, w, p):
    base = _colour(rng, p.get("colour", "honey"))
    ch = int(p.get("course", 40))
    lo, hi = (int(v) for v in _pair(p.get("block"), (60, 110)))
    joint = int(p.get("joint", 2))
    rustic = bool(p.get("rustic", False))
    img = np.empty((h, w, 3), np.float32)
    img[:] = base * (0.55 if rustic else 0.82)
    y = 0
    while y < h:
        x = -int(rng.integers(0, hi))
        while x < w:
            bw = int(rng.integers(lo, hi + 1))
            c = base * (0.86 + 0.2 * rng.random())
            _rect(img, x + joint, y + joint, x + bw - 1, y + ch - 1, c)
            if rustic:  # chamfered edges: lit top, shaded bottom
                _rect(img, x + joint, y + joint, x + bw - 1, y + joint + 3, c * 1.18)
                _rect(img, x + joint, y + ch - 5, x + bw - 1, y + ch - 1, c * 0.7)
            x += bw
        y += ch
    img = _shade(img, _noise(rng, h, w, 96), 0.12)
    img = _shade(img, _noise(rng, h, w, 6, 2), 0.1)
    return img


def _wall_rubble(rng, h, w, p):
    base = _colour(rng, p.get("colour", "honey"))
    mortar = _colour(rng, p["mortar"], 0.04) if p.get("mortar") else base * 0.62
    lo, hi = _pair(p.get("stone"), (10, 24))
    img = np.empty((h, w, 3), np.float32)
    img[:] = mortar
    n = int(h * w / (math.pi * ((lo + hi) / 2) ** 2 * 0.62 * 0.55))
    xs, ys = rng.integers(0, w, n), rng.integers(0, h, n)
    ax = rng.uniform(lo, hi, n)
    ay = np.maximum(4, ax * rng.uniform(0.45, 0.8, n))
    ang = rng.uniform(-15, 15, n)
    shade = 0.65 + 0.45 * rng.random(n)
    edge = _t(mortar * 0.7)
    for x, y, a_, b_, t_, k in zip(xs.tolist(), ys.tolist(), ax.tolist(), ay.tolist(), ang.tolist(), shade.tolist(), strict=True):
        cv2.ellipse(img, (x, y), (int(a_), int(b_)), t_, 0, 360, _t(base * k), -1, cv2.LINE_AA)
        cv2.ellipse(img, (x, y), (int(a_), int(b_)), t_, 0, 360, edge, 1, cv2.LINE_AA)
    return _shade(img, _noise(rng, h, w, 80), 0.14)


def _wall_flint(rng, h, w, p):
    """Knapped flint nodules packed in lime mortar, laced with courses of brick."""
    mortar = _colour(rng, p.get("mortar", "lime"), 0.04)
    flint = _colour(rng, p.get("colour", "flint"), 0.1)
    img = np.empty((h, w, 3), np.float32)
    img[:] = mortar
    n = int(h * w / 70)
    xs, ys = rng.integers(0, w, n), rng.integers(0, h, n)
    rs = rng.integers(4, 8, n)
    squash = rng.uniform(0.6, 1.0, n)
    ang = rng.uniform(0, 180, n)
    shade = 0.6 + 0.9 * rng.random(n)
    for x, y, r, q, a_, k in zip(xs.tolist(), ys.tolist(), rs.tolist(), squash.tolist(), ang.tolist(), shade.tolist(), strict=True):
        cv2.ellipse(img, (x, y), (r, int(r * q)), a_, 0, 360, _t(flint * k), -1, cv2.LINE_AA)
    lace = p.get("lacing")  # brick lacing courses every N px
    if lace:
        brick = _wall_brick(rng, h, w, {"colour": p.get("brick_colour", "red"), "brick": [28, 10]})
        for y in range(int(lace) // 2, h, int(lace)):
            img[y:y + 36] = brick[y:y + 36]
    return _shade(img, _noise(rng, h, w, 64), 0.1)


def _wall_render(rng, h, w, p):
    base = _colour(rng, p.get("colour", "cream"), 0.05)
    img = np.empty((h, w, 3), np.float32)
    img[:] = base
    finish = _choose(rng, p.get("finish", "smooth"))
    if finish == "pebbledash":
        img = _shade(img, _noise(rng, h, w, 2, 2), 0.3)
    elif finish == "roughcast":
        img = _shade(img, _noise(rng, h, w, 4, 2), 0.18)
    else:
        img = _shade(img, _noise(rng, h, w, 3, 2), 0.04)
    img = _shade(img, _noise(rng, h, w, 80), 0.07)
    lines = p.get("lines")  # scored ashlar joints [block_w, course_h] px
    if lines:
        bw, bh = (int(v) for v in _pair(lines, 60))
        dark = _t(base * 0.7)
        for r, y in enumerate(range(0, h, bh)):
            cv2.line(img, (0, y), (w, y), dark, 2)
            for x in range(-(bw // 2) * (r % 2), w, bw):
                cv2.line(img, (x, y), (x, y + bh), dark, 1)
    groove = p.get("groove")  # rusticated stucco: deep horizontal channels every N px
    if groove:
        for y in range(int(groove) - 4, h, int(groove)):
            _rect(img, 0, y, w, y + 4, base * 0.55)
            _rect(img, 0, y + 4, w, y + 6, base * 1.08)
    return img


def _wall_tiles(rng, h, w, p):
    base = _colour(rng, p.get("colour", "terracotta"), 0.08)
    tw, th = (int(v) for v in _pair(p.get("tile"), (20, 12)))
    shape = _choose(rng, p.get("shape", "scallop"))
    img = np.empty((h, w, 3), np.float32)
    img[:] = base * 0.5
    for j, y in enumerate(range(-th, h, th)):
        for x in range(-tw + (tw // 2) * (j % 2), w, tw):
            c = _t(base * (0.78 + 0.4 * rng.random()))
            if shape == "scallop":
                cv2.ellipse(img, (x + tw // 2, y + th - 2), (tw // 2, th), 0, 0, 180, c, -1)
                _rect(img, x + 1, y, x + tw - 1, y + th - 2, c)
            elif shape == "diamond":
                pts = np.array([(x + tw // 2, y), (x + tw, y + th), (x + tw // 2, y + 2 * th), (x, y + th)], np.int32)
                cv2.fillPoly(img, [pts], c)
            else:
                _rect(img, x + 1, y + 1, x + tw - 1, y + th - 1, c)
    return _shade(img, _noise(rng, h, w, 64), 0.1)


def _wall_boards(rng, h, w, p):
    base = _colour(rng, p.get("colour", "white"), 0.04)
    pitch = int(p.get("pitch", 18))
    if _choose(rng, p.get("orient", "h")) == "v":  # board and batten
        img = np.empty((h, w, 3), np.float32)
        img[:] = base
        for x in range(0, w, pitch):
            _rect(img, x, 0, x + 5, h, base * 1.08)
            _rect(img, x + 5, 0, x + 7, h, base * 0.6)
    else:  # overlapping weatherboard: a shadow under each board's lap
        ys = np.arange(h) % pitch
        prof = 0.72 + 0.36 * (ys / pitch)
        prof[ys < 2] = 0.45
        img = base[None, None, :] * prof[:, None, None] * np.ones((1, w, 1), np.float32)
    return _shade(img.astype(np.float32), _noise(rng, h, w, 48), 0.06)


def _wall_ribs(rng, h, w, p):
    base = _colour(rng, p.get("colour", "steel"), 0.08)
    pitch = int(p.get("pitch", 14))
    profile = _choose(rng, p.get("profile", "sine"))
    vertical = _choose(rng, p.get("orient", "v")) == "v"
    t = (np.arange(w if vertical else h) % pitch / pitch).reshape((1, w) if vertical else (h, 1))
    if profile == "trapezoid":  # box-profile cladding: flat crowns, shaded webs
        prof = np.where(t < 0.35, 1.1, np.where(t < 0.5, 0.62, np.where(t < 0.85, 0.92, 0.75)))
    else:
        prof = 0.82 + 0.18 * np.sin(2 * np.pi * t)
    img = np.ascontiguousarray(np.broadcast_to(base * prof.astype(np.float32)[..., None], (h, w, 3)), np.float32)
    sheet = int(p.get("sheet", 0))  # end laps of the sheets, across the ribs
    for k in range(sheet, h if vertical else w, sheet) if sheet else ():
        cv2.line(img, (0, k) if vertical else (k, 0), (w, k) if vertical else (k, h), _t(base * 0.5), 2)
    return _shade(img, _noise(rng, h, w, 96), 0.08)


def _wall_panels(rng, h, w, p):
    base = _colour(rng, p.get("colour", "concrete"), 0.05)
    pw, ph = (int(v) for v in _pair(p.get("panel"), (128, 85)))
    joint = int(p.get("joint", 3))
    finish = _choose(rng, p.get("finish", "smooth"))
    img = np.empty((h, w, 3), np.float32)
    img[:] = base * 0.45
    stagger = bool(p.get("stagger", False))
    for j, y in enumerate(range(0, h, ph)):
        off = (pw // 2) * (j % 2) if stagger else 0
        for x in range(-off, w, pw):
            _rect(img, x + joint, y + joint, x + pw - 1, y + ph - 1, base * (0.9 + 0.16 * rng.random()))
    if finish == "board":  # board-marked concrete: timber grain of the formwork
        for y in range(0, h, int(p.get("board", 9))):
            cv2.line(img, (0, y), (w, y), _t(base * 0.8), 1)
        img = _shade(img, _noise(rng, h, w, 6, 2), 0.12)
    elif finish == "aggregate":
        img = _shade(img, _noise(rng, h, w, 2, 1), 0.3)
    elif finish == "metal":
        img = _shade(img, _noise(rng, h, w, 128, 1), 0.1)
    else:
        img = _shade(img, _noise(rng, h, w, 64), 0.08)
    return img


def _wall_timber(rng, h, w, p):
    infill = _colour(rng, p.get("infill", "ivory"), 0.03)
    oak = _colour(rng, p.get("colour", "oak"), 0.1)
    img = np.empty((h, w, 3), np.float32)
    img[:] = infill
    img = _shade(img, _noise(rng, h, w, 48), 0.06)
    pitch = int(p.get("pitch", 56))
    stud = int(p.get("stud", 12))
    for x in range(0, w + 1, pitch):
        _rect(img, x - stud // 2, 0, x + stud // 2, h, oak)
    rails = int(p.get("rails", 2))
    for k in range(rails + 1):
        y = int(k * h / max(rails, 1))
        _rect(img, 0, y - stud // 2, w, y + stud // 2, oak)
    if p.get("braces", True):
        for x in range(0, w, pitch * 2):
            for k in range(rails):
                y0, y1 = int(k * h / rails), int((k + 1) * h / rails)
                a, b = ((x, y0), (x + pitch, y1)) if (x // pitch + k) % 2 else ((x + pitch, y0), (x, y1))
                cv2.line(img, a, b, _t(oak), stud - 3, cv2.LINE_AA)
    return img


def _wall_glass(rng, h, w, p):
    """Reflective glass: a blurred skyline reflection (the windows are drawn over it)."""
    glass = _colour(rng, p.get("colour", "glass_blue"), 0.12)
    refl = np.full((h, w), 1.2, np.float32)
    x = 0
    while x < w:
        bw = int(rng.integers(30, 110))
        top = int(rng.integers(h // 5, int(h * 0.75)))
        refl[top:, x:x + bw] = 0.55 + 0.35 * rng.random()
        x += bw
    refl = cv2.GaussianBlur(refl, (0, 0), 3.0)
    return glass[None, None, :] * refl[..., None]


WALLS = {"brick": _wall_brick, "ashlar": _wall_ashlar, "rubble": _wall_rubble, "flint": _wall_flint,
         "render": _wall_render, "tiles": _wall_tiles, "boards": _wall_boards, "ribs": _wall_ribs,
         "panels": _wall_panels, "timber": _wall_timber, "glass": _wall_glass}
"""Wall kinds of :func:`facade` and :func:`facade_ground`."""


def _wall(rng, h, w, p):
    kind = _choose(rng, p.get("wall", "brick"))
    if kind not in WALLS:
        raise ValueError(f"wall={kind!r} is not one of {', '.join(WALLS)}")
    return WALLS[kind](rng, h, w, p).astype(np.float32)


# ---- windows: drawn in place into the box (x0, y0)-(x1, y1)
def _glass(img, rng, x0, y0, x1, y1, p):
    """A glazed pane: a dark glass tone, a reflection gradient, sometimes a lit room or a curtain."""
    g = _colour(rng, p.get("glass", "glass"), 0.25) * (0.7 + 0.5 * rng.random())
    x0, y0, x1, y1 = int(x0), int(y0), int(x1), int(y1)
    if x1 - x0 < 2 or y1 - y0 < 2:
        return
    ramp = np.linspace(1.25, 0.75, y1 - y0, dtype=np.float32)[:, None, None]
    img[y0:y1, x0:x1] = g * ramp
    u = rng.random()
    if u < float(p.get("lit", 0.08)):
        img[y0:y1, x0:x1] = _jitter(rng, (215, 200, 160), 0.08)
    elif u < float(p.get("lit", 0.08)) + float(p.get("curtain", 0.25)):
        cc = _colour(rng, p.get("curtain_colour", [[220, 210, 180], [180, 50, 50], [70, 90, 140], [230, 230, 225]]), 0.1)
        cw = (x1 - x0) * rng.uniform(0.15, 0.3)
        _rect(img, x0, y0, x0 + cw, y1, cc)
        _rect(img, x1 - cw, y0, x1, y1, cc)
    cv2.line(img, (x0 + 2, y1 - 3), (int(x0 + (x1 - x0) * 0.5), y0 + 2), _t(g * 1.6 + 25), 1)


def _bars(img, x0, y0, x1, y1, nx, ny, colour, t):
    for i in range(1, int(nx)):
        x = int(x0 + (x1 - x0) * i / nx)
        _rect(img, x - t // 2, y0, x + (t + 1) // 2, y1, colour)
    for j in range(1, int(ny)):
        y = int(y0 + (y1 - y0) * j / ny)
        _rect(img, x0, y - t // 2, x1, y + (t + 1) // 2, colour)


def _win_sash(img, rng, x0, y0, x1, y1, p):
    frame = _colour(rng, p.get("frame", "white"), 0.03)
    nx, ny = (int(v) for v in _pair(p.get("panes"), (2, 2)))
    _rect(img, x0, y0, x1, y1, frame)
    m = max(3, int((x1 - x0) * 0.06))
    mid = (y0 + y1) / 2
    for a, b in ((y0 + m, mid - m / 2), (mid + m / 2, y1 - m)):
        _glass(img, rng, x0 + m, a, x1 - m, b, p)
        _bars(img, int(x0 + m), int(a), int(x1 - m), int(b), nx, ny, frame, 2)


def _win_casement(img, rng, x0, y0, x1, y1, p):
    frame = _colour(rng, p.get("frame", "white"), 0.03)
    n = int(p.get("lights", 2))
    t = max(4, int((x1 - x0) * 0.05))
    _rect(img, x0, y0, x1, y1, frame)
    top = y0 + (y1 - y0) * float(p.get("transom", 0.3)) if p.get("transom", 0.3) else y0
    pw = (x1 - x0 - t) / n
    for i in range(n):
        a = x0 + t + i * pw
        if top > y0:
            _glass(img, rng, a, y0 + t, a + pw - t, top - t / 2, p)
        _glass(img, rng, a, top + t / 2, a + pw - t, y1 - t, p)


def _win_square(img, rng, x0, y0, x1, y1, p):
    frame = _colour(rng, p.get("frame", "charcoal"), 0.05)
    t = int(p.get("frame_px", 4))
    _rect(img, x0, y0, x1, y1, frame)
    _glass(img, rng, x0 + t, y0 + t, x1 - t, y1 - t, p)
    nx, ny = (int(v) for v in _pair(p.get("panes"), (1, 1)))
    _bars(img, int(x0 + t), int(y0 + t), int(x1 - t), int(y1 - t), nx, ny, frame, t)


def _arch_mask(h, w, pointed: bool, rise: float) -> np.ndarray:
    """Mask of an arch-headed opening (h, w): a round (or pointed) head ``rise`` of the height."""
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    r = w / 2
    hr = max(1.0, rise * h)
    cx = (w - 1) / 2
    if pointed:  # two arcs of radius w centred on the opposite springing points
        inside = ((xx - 0) ** 2 + ((yy - hr) * (w / hr)) ** 2 <= w * w) & ((xx - w) ** 2 + ((yy - hr) * (w / hr)) ** 2 <= w * w)
    else:
        inside = ((xx - cx) / r) ** 2 + ((yy - hr) / hr) ** 2 <= 1.0
    return inside | (yy >= hr)


def _arched_opening(img, x0, y0, x1, y1, p, pointed: bool, fill) -> None:
    """Draw ``fill`` (a function filling an image the opening's size) inside an arch-headed box."""
    x0, y0, x1, y1 = int(x0), int(y0), int(x1), int(y1)
    h, w = y1 - y0, x1 - x0
    if h < 4 or w < 4:
        return
    mask = _arch_mask(h, w, pointed, float(p.get("rise", 0.5 if pointed else w / 2 / h)))
    sub = img[y0:y1, x0:x1]
    layer = sub.copy()
    fill(layer)
    sub[mask] = layer[mask]


def _win_arched(img, rng, x0, y0, x1, y1, p, pointed=False):
    frame = _colour(rng, p.get("frame", "white"), 0.03)
    surround = p.get("surround_colour")
    if surround is not None:
        s = int(p.get("surround_px", 8))
        sc = _colour(rng, surround, 0.04)

        def paint(L):
            L[:] = sc
        _arched_opening(img, x0 - s, y0 - s, x1 + s, y1 + s // 2, p, pointed, paint)

    def fill(L):
        h, w = L.shape[:2]
        L[:] = frame
        m = max(3, int(w * 0.07))
        _glass(L, rng, m, m, w - m, h - m, p)
        nx, ny = (int(v) for v in _pair(p.get("panes"), (2, 3)))
        _bars(L, m, m, w - m, h - m, nx, ny, frame, 2)
        if p.get("tracery", pointed):
            cv2.line(L, (w // 2, 0), (w // 2, h), _t(frame), max(3, m))
            cv2.circle(L, (w // 2, int(h * 0.22)), max(3, w // 6), _t(frame), 2)
    _arched_opening(img, x0, y0, x1, y1, p, pointed, fill)


def _win_mullion(img, rng, x0, y0, x1, y1, p):
    """Stone-mullioned window: lights divided by stone mullions and a transom, leaded panes."""
    stone = _colour(rng, p.get("frame", "honey"), 0.05)
    n = int(p.get("lights", 3))
    t = max(6, int((x1 - x0) * 0.07))
    _rect(img, x0 - t, y0 - t, x1 + t, y1 + t, stone)
    ty = y0 + (y1 - y0) * float(p.get("transom", 0.4))
    pw = (x1 - x0 - (n - 1) * t) / n
    for i in range(n):
        a = x0 + i * (pw + t)
        for b0, b1 in ((y0, ty - t / 2), (ty + t / 2, y1)) if p.get("transom", 0.4) else ((y0, y1),):
            _glass(img, rng, a, b0, a + pw, b1, {**p, "curtain": 0.0})
            if p.get("leaded", True):
                _lattice(img, int(a), int(b0), int(a + pw), int(b1), 9)
    if p.get("hood", True):  # label moulding with drops
        _rect(img, x0 - 2 * t, y0 - 2 * t, x1 + 2 * t, y0 - t, stone * 0.9)
        _rect(img, x0 - 2 * t, y0 - 2 * t, x0 - t, y0 + t, stone * 0.9)
        _rect(img, x1 + t, y0 - 2 * t, x1 + 2 * t, y0 + t, stone * 0.9)


def _lattice(img, x0, y0, x1, y1, step: int, colour=(125, 125, 118)) -> None:
    if x1 - x0 < 2 or y1 - y0 < 2:
        return
    sub = img[y0:y1, x0:x1]
    h = y1 - y0
    for k in range(-h // step - 1, (x1 - x0) // step + 2):
        d = k * step
        cv2.line(sub, (d, 0), (d + h, h), colour, 1)
        cv2.line(sub, (d + h, 0), (d, h), colour, 1)


def _win_industrial(img, rng, x0, y0, x1, y1, p):
    """A steel-framed factory window: a fine grid of small panes, a few opened (lighter)."""
    frame = _colour(rng, p.get("frame", "charcoal"), 0.05)
    nx, ny = (int(v) for v in _pair(p.get("panes"), (5, 6)))
    _rect(img, x0 - 3, y0 - 3, x1 + 3, y1 + 3, frame)
    pw, ph = (x1 - x0) / nx, (y1 - y0) / ny
    g = _colour(rng, p.get("glass", "glass"), 0.15)
    for j in range(ny):
        for i in range(nx):
            c = g * (0.6 + 0.7 * rng.random())
            if rng.random() < 0.08:
                c = np.array([200, 205, 200], np.float32) * (0.8 + 0.2 * rng.random())
            _rect(img, x0 + i * pw + 2, y0 + j * ph + 2, x0 + (i + 1) * pw - 2, y0 + (j + 1) * ph - 2, c)


def _win_porthole(img, rng, x0, y0, x1, y1, p):
    frame = _colour(rng, p.get("frame", "white"), 0.03)
    cx, cy, r = int((x0 + x1) / 2), int((y0 + y1) / 2), int(min(x1 - x0, y1 - y0) / 2)
    cv2.circle(img, (cx, cy), r, _t(frame), -1, cv2.LINE_AA)
    cv2.circle(img, (cx, cy), int(r * 0.8), _t(_colour(rng, p.get("glass", "glass"), 0.2)), -1, cv2.LINE_AA)
    cv2.line(img, (cx - r, cy), (cx + r, cy), _t(frame), 3)
    cv2.line(img, (cx, cy - r), (cx, cy + r), _t(frame), 3)


def _win_loading(img, rng, x0, y0, x1, y1, p):
    """A warehouse loading door: vertical boards, strap hinges, a hoist beam above."""
    wood = _colour(rng, p.get("door_colour", [[90, 60, 40], [40, 70, 50], [110, 40, 35], [50, 60, 80]]), 0.1)
    _rect(img, x0 - 5, y0 - 5, x1 + 5, y1 + 3, wood * 0.5)
    for x in range(int(x0), int(x1), 9):
        _rect(img, x, y0, x + 8, y1, wood * (0.85 + 0.25 * rng.random()))
    for y in (y0 + (y1 - y0) * 0.2, y0 + (y1 - y0) * 0.75):
        _rect(img, x0, y, x1, y + 5, (35, 35, 35))
    cv2.line(img, (int(x0), int(y0)), (int(x1), int(y1)), _t(wood * 0.6), 4)
    cx = int((x0 + x1) / 2)
    _rect(img, cx - 5, y0 - 30, cx + 5, y0 - 6, (40, 40, 42))


def _win_blind(img, rng, x0, y0, x1, y1, p):
    """A blind recess in the wall (no glass): a shaded panel."""
    sub = img[int(y0):int(y1), int(x0):int(x1)]
    sub *= 0.72
    _rect(img, x0, y0, x1, y0 + 4, _mean(sub) * 0.6)


def _win_grid(img, rng, x0, y0, x1, y1, p):
    """Curtain-wall glazing filling the box: the reflective wall shows through, with office
    interiors and blinds in some panes and a transom."""
    x0, y0, x1, y1 = int(x0), int(y0), int(x1), int(y1)
    u = rng.random()
    if u < float(p.get("lit", 0.12)):
        img[y0:y1, x0:x1] = img[y0:y1, x0:x1] * 0.4 + _jitter(rng, (200, 200, 190), 0.05) * 0.6
        for lx in range(x0 + 6, x1 - 10, 22):
            _rect(img, lx, y0 + 3, lx + 12, y0 + 6, (250, 250, 240))
    elif u < float(p.get("lit", 0.12)) + float(p.get("blinds", 0.3)):
        lim = int(y0 + (y1 - y0) * rng.uniform(0.3, 0.9))
        img[y0:lim, x0:x1] = _jitter(rng, (215, 212, 200), 0.05)
        for b in range(y0, lim, 4):
            img[b, x0:x1] *= 0.75
    else:
        img[y0:y1, x0:x1] *= 0.85 + 0.3 * rng.random()
    if p.get("transom"):
        ty = int(y0 + (y1 - y0) * float(p["transom"]))
        _rect(img, x0, ty - 1, x1, ty + 2, _colour(rng, p.get("frame", "steel"), 0.03))


WINDOWS = {"sash": _win_sash, "casement": _win_casement, "square": _win_square, "arched": _win_arched,
           "gothic": lambda img, rng, x0, y0, x1, y1, p: _win_arched(img, rng, x0, y0, x1, y1, p, pointed=True),
           "mullion": _win_mullion, "industrial": _win_industrial, "porthole": _win_porthole,
           "loading": _win_loading, "blind": _win_blind, "grid": _win_grid, "none": lambda *a: None}
"""Window kinds of :func:`facade` (and of ``window`` openings of :func:`facade_ground`); the
facade-level kind ``ribbon`` draws a continuous band per storey instead."""


def _lintel(img, rng, x0, y0, x1, y1, p, wall_base):
    kind = _choose(rng, p.get("lintel", "none"))
    if kind == "none":
        return
    c = _colour(rng, p.get("lintel_colour", "portland"), 0.05)
    hgt = int(p.get("lintel_px", 14))
    if kind == "flat":
        _rect(img, x0 - 8, y0 - hgt, x1 + 8, y0, c)
    elif kind == "keystone":
        _rect(img, x0 - 8, y0 - hgt, x1 + 8, y0, c)
        cx = (x0 + x1) / 2
        cv2.fillPoly(img, [np.array([(cx - 9, y0 - hgt - 6), (cx + 9, y0 - hgt - 6), (cx + 6, y0), (cx - 6, y0)], np.int32)], _t(c * 1.05))
    elif kind == "soldier":  # a course of upright bricks
        for x in range(int(x0) - 6, int(x1) + 6, 7):
            _rect(img, x, y0 - hgt, x + 5, y0, wall_base * (0.75 + 0.3 * rng.random()))
    elif kind == "arch":  # segmental arch of voussoirs
        cx, rx = (x0 + x1) / 2, (x1 - x0) / 2 + 8
        cv2.ellipse(img, (int(cx), int(y0)), (int(rx), hgt + 6), 0, 180, 360, _t(c), -1, cv2.LINE_AA)
        for a in range(185, 360, 12):
            ca, sa = math.cos(math.radians(a)), math.sin(math.radians(a))
            cv2.line(img, (int(cx + ca * (rx - hgt)), int(y0 + sa * 6)), (int(cx + ca * rx), int(y0 + sa * (hgt + 6))), _t(c * 0.6), 1)
    elif kind == "hood":
        _rect(img, x0 - 10, y0 - hgt, x1 + 10, y0 - hgt + 7, c)
        _rect(img, x0 - 10, y0 - hgt, x0 - 4, y0 + 10, c)
        _rect(img, x1 + 4, y0 - hgt, x1 + 10, y0 + 10, c)
    elif kind == "pediment":
        cx = (x0 + x1) / 2
        _rect(img, x0 - 10, y0 - 8, x1 + 10, y0, c)
        cv2.fillPoly(img, [np.array([(x0 - 12, y0 - 8), (x1 + 12, y0 - 8), (cx, y0 - 8 - hgt * 1.6)], np.int32)], _t(c), cv2.LINE_AA)
        cv2.fillPoly(img, [np.array([(x0 - 2, y0 - 12), (x1 + 2, y0 - 12), (cx, y0 - 6 - hgt * 1.3)], np.int32)], _t(c * 0.85), cv2.LINE_AA)
    elif kind == "cornice":  # a bracketed cornice over the window
        _rect(img, x0 - 12, y0 - hgt, x1 + 12, y0 - hgt + 6, c)
        for x in (x0 - 10, x1 + 4):
            _rect(img, x, y0 - hgt + 6, x + 6, y0 + 4, c * 0.9)


def _details(img, rng, x0, y0, x1, y1, p):
    """The architrave and shutters of one window (drawn before it)."""
    if p.get("surround"):
        s = int(p["surround"])
        _rect(img, x0 - s, y0 - s, x1 + s, y1 + s, _colour(rng, p.get("surround_colour", "white"), 0.03))
    if p.get("shutters"):
        sc = _colour(rng, p.get("shutter_colour", [[60, 100, 70], [70, 90, 130], [140, 70, 50], [200, 200, 190]]), 0.1)
        sw = (x1 - x0) * 0.45
        for sx in (x0 - sw - 3, x1 + 3):
            _rect(img, sx, y0, sx + sw, y1, sc)
            for yy in range(int(y0) + 4, int(y1), 7):
                cv2.line(img, (int(sx + 2), yy), (int(sx + sw - 2), yy), _t(sc * 0.6), 1)


def _details_after(img, rng, x0, y0, x1, y1, p):
    """The sill, balconette and window box of one window (drawn after it)."""
    if p.get("sill", True):
        c = _colour(rng, p.get("sill_colour", p.get("lintel_colour", "portland")), 0.05)
        _rect(img, x0 - 6, y1, x1 + 6, y1 + 7, c)
        _rect(img, x0 - 6, y1 + 7, x1 + 6, y1 + 9, c * 0.5)
    bal = _choose(rng, p.get("balcony", "none"))
    if bal == "rail":  # balconette: railings across the lower third
        rc = _colour(rng, p.get("rail_colour", "black"), 0.05)
        yb = y1 - (y1 - y0) * 0.32
        _rect(img, x0 - 6, yb, x1 + 6, yb + 3, rc)
        for x in range(int(x0) - 4, int(x1) + 6, 7):
            _rect(img, x, yb, x + 2, y1 + 2, rc)
    if p.get("box"):  # window box with flowers
        _rect(img, x0 - 2, y1 - 2, x1 + 2, y1 + 12, (90, 60, 40))
        flowers = ((200, 40, 50), (240, 200, 40), (230, 230, 230), (60, 120, 50))
        for x in range(int(x0), int(x1), 5):
            c = flowers[int(rng.integers(len(flowers)))]
            cv2.circle(img, (x, int(y1 - 4 - 4 * rng.random())), 3, c, -1)


def _window(img, rng, kind, x0, y0, x1, y1, p, wall_base) -> None:
    """One window of ``kind`` with its surround, shutters, lintel, sill, balcony and window box."""
    _details(img, rng, x0, y0, x1, y1, p)
    _lintel(img, rng, x0, y0, x1, y1, p, wall_base)
    WINDOWS[kind](img, rng, x0, y0, x1, y1, p)
    _details_after(img, rng, x0, y0, x1, y1, p)


def _balcony_slab(img, rng, y, w, p):
    c = _colour(rng, p.get("slab_colour", "concrete"), 0.04)
    _rect(img, 0, y - 10, w, y + 2, c)
    rc = _colour(rng, p.get("rail_colour", "steel"), 0.05)
    _rect(img, 0, y - 40, w, y - 36, rc)
    if p.get("glass_rail"):
        img[int(y - 36):int(y - 10)] = img[int(y - 36):int(y - 10)] * 0.7 + _colour(rng, "glass_green", 0.05) * 0.3
    else:
        for x in range(0, w, 8):
            _rect(img, x, y - 36, x + 2, y - 10, rc)


def facade(rng: np.random.Generator, **p) -> np.ndarray:
    """A composable facade tile (512 px = 7 m; ``cols`` bays by ``rows`` storeys).

    Wall: ``wall`` (a kind of :data:`WALLS`) with its parameters: ``colour``; brick ``bond``
    (stretcher, flemish, english, header, stack, garden), ``brick`` [w, h] px, ``joint``,
    ``mortar``, polychrome ``bands`` {every, height, colour}, ``diaper`` colour; ashlar
    ``course`` px, ``block`` [lo, hi] px, ``rustic``; rubble ``stone`` [lo, hi] px; flint
    ``lacing`` px; render ``finish`` (smooth, pebbledash, roughcast), scored ``lines``,
    ``groove``; tiles ``tile`` [w, h], ``shape`` (scallop, square, diamond); boards ``pitch``,
    ``orient`` (h, v); ribs ``pitch``, ``profile`` (sine, trapezoid), ``orient``, ``sheet``;
    panels ``panel`` [w, h], ``finish`` (smooth, board, aggregate, metal), ``stagger``; timber
    ``pitch``, ``stud``, ``rails``, ``braces``, ``infill``.

    Windows: ``window`` (a kind of :data:`WINDOWS`, or ``ribbon``), ``per_bay`` windows per bay,
    ``win`` [width, height] as fractions of a window's slot and of the storey, ``win_top`` (top
    as a fraction of the storey), ``panes`` [nx, ny], ``frame``, ``glass``, ``lights``,
    ``transom``; ``lintel`` (none, flat, keystone, soldier, arch, hood, pediment, cornice),
    ``lintel_colour``, ``sill``, ``surround`` px, ``shutters``, ``balcony`` (none, rail),
    ``box`` (window boxes), ``stagger`` (windows shifted per storey), ``skip`` (share of windows
    left out), ``alt_window`` (another window kind for every ``alt_every``-th window, e.g.
    loading doors in a warehouse's window grid). Storey details: ``string`` (none, floor, sill: a band), ``string_colour``,
    ``slab`` (a balcony slab per storey), ``pilasters`` px, ``fins`` px (vertical fins between
    windows), ``quoins``, ``downpipe``, ``sign`` (probability of a painted name band).

    A list where a single word is expected draws one of its words per instance."""
    s = FACADE
    cols, rows = int(p.get("cols", 2)), int(p.get("rows", 2))
    img = _wall(rng, s, s, p)
    wall_base = _mean(img)
    bw, sh = s / cols, s / rows
    window = _choose(rng, p.get("window", "sash"))
    per = int(p.get("per_bay", 1))
    wf, hf = _pair(p.get("win"), (0.45, 0.5))
    top = float(p.get("win_top", (1 - hf) * 0.45))
    string = _choose(rng, p.get("string", "none"))
    sc = _colour(rng, p.get("string_colour", p.get("lintel_colour", "portland")), 0.04)
    if p.get("pilasters"):
        pw = int(p["pilasters"])
        pc = _colour(rng, p.get("pilaster_colour", p.get("lintel_colour", "portland")), 0.04)
        for i in range(cols + 1):
            x = int(i * bw)
            _rect(img, x - pw // 2, 0, x + pw // 2, s, pc)
            _rect(img, x + pw // 2 - 3, 0, x + pw // 2, s, pc * 0.7)
    for j in range(rows):
        y_floor = j * sh
        if string == "floor":
            _rect(img, 0, y_floor + sh - 12, s, y_floor + sh, sc)
            _rect(img, 0, y_floor + sh, s, y_floor + sh + 3, sc * 0.55)
        shift = rng.uniform(-0.5, 0.5) * bw / per if p.get("stagger") else 0.0
        wy0, wy1 = y_floor + top * sh, y_floor + (top + hf) * sh
        if window == "ribbon":
            rc = _colour(rng, p.get("frame", "charcoal"), 0.05)
            _rect(img, 0, wy0 - 4, s, wy1 + 4, rc)
            pitch = int(p.get("mullion_px", 64))
            for x in range(0, s, pitch):
                _glass(img, rng, x + 3, wy0, x + pitch - 3, wy1, p)
            if p.get("sill", True):
                _rect(img, 0, wy1 + 4, s, wy1 + 9, _colour(rng, p.get("sill_colour", "silver"), 0.03))
        else:
            for i in range(cols):
                for k in range(per):
                    if rng.random() < float(p.get("skip", 0.0)):
                        continue
                    slot = bw / per
                    cx = i * bw + (k + 0.5) * slot + shift
                    x0, x1 = cx - wf * slot / 2, cx + wf * slot / 2
                    kind = window
                    if p.get("alt_window") and (i * per + k) % int(p.get("alt_every", 2)) == 0:
                        kind = str(p["alt_window"])
                    _window(img, rng, kind, x0, wy0, x1, wy1, p, wall_base)
        if string == "sill":
            _rect(img, 0, wy1 + 2, s, wy1 + 10, sc)
        if p.get("slab"):
            _balcony_slab(img, rng, int(y_floor + sh), s, p)
    if p.get("fins"):  # full-height fins between the windows
        fw = int(p["fins"])
        fc = _colour(rng, p.get("fin_colour", "concrete"), 0.04)
        for i in range(cols * per):
            x = int((i + 1) * bw / per) % s
            _rect(img, x - fw // 2, 0, x + fw // 2, s, fc)
            _rect(img, x + fw // 2, 0, x + fw // 2 + 4, s, fc * 0.5)
    if p.get("quoins"):
        qc = _colour(rng, p.get("quoin_colour", p.get("lintel_colour", "portland")), 0.04)
        for k, y in enumerate(range(0, s, 32)):
            wq = 44 if k % 2 else 26
            _rect(img, 0, y + 1, wq, y + 30, qc)
    if p.get("downpipe"):
        x = int(rng.integers(6, 24))
        _rect(img, x, 0, x + 8, s, (45, 45, 50))
    if rng.random() < float(p.get("sign", 0.0)):
        band = _colour(rng, [[240, 240, 235], [30, 30, 35], [200, 160, 30], [30, 60, 120]], 0.05)
        y = int(sh * 0.08)
        _rect(img, 24, y, s - 24, y + 52, band)
        _fit_text(img, str(_FIRM_WORDS[int(rng.integers(len(_FIRM_WORDS)))]), 34, y + 2, s - 34, y + 50,
                  (20, 20, 20) if band.mean() > 140 else (240, 240, 235), 3)
    return _clip(_grain1(rng, img, float(p.get("grain", 3))))


# ---- ground-floor openings: drawn in place into the slot (x0, x1) of a 256 px high storey
def _g_door(img, rng, x0, x1, h, p):
    dw = min(x1 - x0 - 16, 86)
    cx = (x0 + x1) / 2
    a, b = cx - dw / 2, cx + dw / 2
    top = h * (1 - float(p.get("door_h", 0.68)))
    surround = _colour(rng, p.get("door_surround", "white"), 0.03) if p.get("door_surround", "white") else None
    if p.get("fanlight"):
        cv2.ellipse(img, (int(cx), int(top)), (int(dw / 2 + 8), int(dw / 2 + 8)), 0, 180, 360, _t(surround if surround is not None else (200, 200, 195)), -1, cv2.LINE_AA)
        cv2.ellipse(img, (int(cx), int(top)), (int(dw / 2 - 2), int(dw / 2 - 2)), 0, 180, 360, _t(_colour(rng, "glass", 0.2)), -1, cv2.LINE_AA)
        for ang in range(200, 360, 30):
            cv2.line(img, (int(cx), int(top)), (int(cx + math.cos(math.radians(ang)) * dw / 2), int(top + math.sin(math.radians(ang)) * dw / 2)), _t(surround if surround is not None else (220, 220, 220)), 2)
    colour = _colour(rng, p.get("door_colour", [[30, 50, 90], [120, 20, 30], [20, 70, 40], [30, 30, 30], [140, 90, 40]]), 0.12)
    _door(img, rng, a, top, b, h, colour=colour, surround=surround)


def _g_door_glazed(img, rng, x0, x1, h, p):
    dw = min(x1 - x0 - 16, 100)
    cx = (x0 + x1) / 2
    frame = _colour(rng, p.get("frame", "charcoal"), 0.05)
    top = h * 0.2
    _rect(img, cx - dw / 2 - 6, top - 6, cx + dw / 2 + 6, h, frame)
    for k in (0, 1):
        a = cx - dw / 2 + k * dw / 2
        _glass(img, rng, a + 4, top, a + dw / 2 - 4, h - 4, {**p, "lit": 0.5, "curtain": 0.0})
        _rect(img, a + dw / 4 - 2, top + 60, a + dw / 4 + 2, top + 110, (200, 200, 205))


def _g_window(img, rng, x0, x1, h, p):
    wf, hf = _pair(p.get("g_win"), (0.6, 0.55))
    w = (x1 - x0) * wf
    cx = (x0 + x1) / 2
    y0 = h * float(p.get("g_win_top", 0.18))
    y1 = y0 + h * hf
    kind = _choose(rng, p.get("window", "sash"))
    _window(img, rng, "square" if kind == "ribbon" else kind, cx - w / 2, y0, cx + w / 2, y1, p, _mean(img))


def _g_shop(img, rng, x0, x1, h, p):
    frame = _colour(rng, p.get("shop_colour", [[30, 30, 35], [25, 60, 40], [110, 20, 30], [30, 40, 90], [230, 230, 225]]), 0.1)
    riser = int(p.get("riser", 50))
    _rect(img, x0 + 4, 24, x1 - 4, h, frame)
    a, b = x0 + 14, x1 - 14
    _rect(img, a, 34, b, h - riser, (45, 55, 60))
    for _ in range(int(rng.integers(8, 18))):  # goods
        gx, gy = rng.uniform(a, max(a + 1, b - 20)), rng.uniform(60, h - riser - 20)
        _rect(img, gx, gy, gx + rng.uniform(8, 26), gy + rng.uniform(10, 36), rng.integers(30, 255, 3))
    for sy in (90, 150):
        if sy < h - riser:
            _rect(img, a, sy, b, sy + 4, (200, 200, 200))
    nb = int(p.get("shop_bars", 0))
    for i in range(1, nb + 1):
        x = a + (b - a) * i / (nb + 1)
        _rect(img, x - 3, 34, x + 3, h - riser, frame)
    cv2.line(img, (int(a + 10), 44), (int(a + 60), int(h - riser - 10)), (200, 210, 220), 2)
    _rect(img, a, h - riser + 8, b, h - 8, frame * 0.6, 2)


def _g_roller(img, rng, x0, x1, h, p):
    c = _colour(rng, p.get("roller_colour", [[150, 152, 150], [90, 100, 110], [170, 160, 130]]), 0.08)
    a, b, top = x0 + 10, x1 - 10, h * (1 - float(p.get("roller_h", 0.8)))
    _rect(img, a - 8, top - 14, b + 8, h, (40, 40, 42))
    _ribs(img, a, b, top, h, c, pitch=int(p.get("roller_pitch", 9)), depth=0.5, vertical=False)
    if p.get("hazard"):
        for px in (a - 8, b):
            for yy in range(int(top), h, 20):
                cv2.fillPoly(img, [np.array([(px, yy), (px + 8, yy + 10), (px + 8, yy + 18), (px, yy + 8)], np.int32)], (230, 190, 20))


def _g_garage(img, rng, x0, x1, h, p):
    c = _colour(rng, p.get("garage_colour", [[235, 235, 230], [120, 40, 40], [60, 70, 60], [160, 150, 130]]), 0.08)
    a, b, top = x0 + 12, x1 - 12, h * 0.3
    _rect(img, a - 6, top - 6, b + 6, h, _colour(rng, "white", 0.02))
    _rect(img, a, top, b, h, c)
    if _choose(rng, p.get("garage", "panels")) == "ribbed":
        for x in range(int(a), int(b), 10):
            cv2.line(img, (x, int(top)), (x, h), _t(c * 0.7), 2)
    else:
        for yy in range(int(top) + 8, h, 40):
            for xx in range(int(a) + 8, int(b) - 30, 44):
                _rect(img, xx, yy, xx + 36, yy + 30, c * 0.8, 2)


def _g_arch(img, rng, x0, x1, h, p):
    """An arcade arch: an open round (or pointed) arch, a dark loggia with a lit shop inside."""
    m = float(p.get("pier", 0.18)) * (x1 - x0)
    a, b, top = x0 + m / 2, x1 - m / 2, h * 0.08
    def fill(L):
        H, W = L.shape[:2]
        L[:] = (32, 30, 28)
        _rect(L, W * 0.15, H * 0.45, W * 0.85, H, _jitter(rng, (200, 190, 150), 0.1))
        _rect(L, W * 0.4, H * 0.6, W * 0.6, H, (50, 50, 55))
    _arched_opening(img, a, top, b, h, {"rise": float(p.get("rise", (b - a) / 2 / (h - top)))},
                    bool(p.get("pointed", False)), fill)


def _g_cartdoor(img, rng, x0, x1, h, p):
    """A tall arched cart door of vertical boards (warehouses, coach houses)."""
    wood = _colour(rng, p.get("door_colour", [[90, 60, 40], [40, 70, 50], [110, 40, 35], [50, 60, 80]]), 0.1)
    a, b, top = x0 + 14, x1 - 14, h * 0.1
    def fill(L):
        H, W = L.shape[:2]
        L[:] = wood * 0.5
        for x in range(0, W, 10):
            L[:, x:x + 9] = wood * (0.85 + 0.25 * rng.random())
        cv2.line(L, (W // 2, 0), (W // 2, H), _t(wood * 0.35), 3)
        for y in (int(H * 0.3), int(H * 0.75)):
            _rect(L, 0, y, W, y + 6, (30, 30, 30))
    _arched_opening(img, a, top, b, h, {"rise": float(p.get("rise", 0.25))}, False, fill)


def _g_dock(img, rng, x0, x1, h, p):
    """A loading dock: a raised bay with black rubber seals around a sectional door."""
    a, b = x0 + 12, x1 - 12
    c = _colour(rng, p.get("roller_colour", [[200, 200, 195], [90, 100, 110], [60, 90, 130]]), 0.06)
    _rect(img, a - 14, h * 0.12, b + 14, h * 0.8, (22, 22, 24))
    _rect(img, a, h * 0.2, b, h * 0.78, c)
    for yy in range(int(h * 0.2) + 30, int(h * 0.78), 30):
        cv2.line(img, (int(a), yy), (int(b), yy), _t(c * 0.6), 2)
    _rect(img, a - 20, h * 0.8, b + 20, h, (120, 120, 118))
    for x in (a - 4, b - 12):
        _rect(img, x, h * 0.8, x + 16, h * 0.92, (20, 20, 20))


def _g_glass(img, rng, x0, x1, h, p):
    """Full-height glazing into a lit lobby: mullions, people, a reception desk."""
    frame = _colour(rng, p.get("frame", "steel"), 0.05)
    a, b = int(x0), int(x1)
    img[16:h, a:b] = _jitter(rng, (200, 200, 190), 0.06)
    for _ in range(int(rng.integers(1, 4))):
        x = float(rng.uniform(a + 4, max(a + 5, b - 20)))
        _rect(img, x, h - 120, x + 16, h - 30, rng.integers(20, 200, 3))
        cv2.circle(img, (int(x + 8), h - 130), 8, (120, 90, 80), -1)
    _rect(img, a, h - 70, b, h - 60, (150, 140, 130))
    refl = cv2.GaussianBlur(rng.random((h - 16, b - a), dtype=np.float32), (0, 0), 10)
    img[16:h, a:b] *= (0.8 + 0.4 * (refl - refl.min()) / (np.ptp(refl) + 1e-6))[..., None]
    pitch = int(p.get("mullion_px", 64))
    for x in range(a, b + 1, pitch):
        _rect(img, x - 3, 16, x + 3, h, frame)
    _rect(img, a, 10, b, 18, frame)


def _g_column(img, rng, x0, x1, h, p):
    """A colonnade bay: a column in front of a shaded recess."""
    c = _colour(rng, p.get("column_colour", "portland"), 0.04)
    img[int(h * 0.12):h, int(x0):int(x1)] *= 0.35
    cx = (x0 + x1) / 2
    cw = (x1 - x0) * float(p.get("column_w", 0.22))
    _rect(img, cx - cw / 2, h * 0.12, cx + cw / 2, h, c)
    _rect(img, cx - cw / 2 + cw * 0.65, h * 0.12, cx + cw / 2, h, c * 0.75)
    _rect(img, cx - cw / 2 - 8, h * 0.12, cx + cw / 2 + 8, h * 0.12 + 12, c * 1.05)
    _rect(img, cx - cw / 2 - 6, h - 16, cx + cw / 2 + 6, h, c * 0.9)
    _rect(img, x0, h * 0.04, x1, h * 0.12, c)


def _g_vent(img, rng, x0, x1, h, p):
    a, b = (x0 + x1) / 2 - 40, (x0 + x1) / 2 + 40
    _rect(img, a, h * 0.3, b, h * 0.6, (60, 62, 64))
    for yy in range(int(h * 0.3) + 4, int(h * 0.6), 7):
        cv2.line(img, (int(a + 3), yy), (int(b - 3), yy), (140, 142, 145), 2)


def _g_notice(img, rng, x0, x1, h, p):
    a, b = x0 + 20, x1 - 20
    bg = _colour(rng, [[240, 240, 235], [30, 60, 120], [200, 40, 40], [240, 200, 40]], 0.05)
    _rect(img, a, h * 0.25, b, h * 0.7, bg)
    _fit_text(img, str(_SHOP_WORDS[int(rng.integers(len(_SHOP_WORDS)))]), a + 6, h * 0.3, b - 6, h * 0.65,
              (20, 20, 20) if bg.mean() > 140 else (240, 240, 235), 2)


OPENINGS = {"door": _g_door, "door_glazed": _g_door_glazed, "window": _g_window, "shop": _g_shop,
            "roller": _g_roller, "garage": _g_garage, "arch": _g_arch, "cartdoor": _g_cartdoor, "dock": _g_dock,
            "glass": _g_glass, "column": _g_column, "vent": _g_vent, "notice": _g_notice, "blank": lambda *a: None}
"""Openings of :func:`facade_ground` (one per slot of its ``layout``)."""


def facade_ground(rng: np.random.Generator, **p) -> np.ndarray:
    """A composable ground floor (512 x 256 px: 2 bays by one storey): a wall (the ``wall`` and
    wall parameters of :func:`facade`) and a row of openings, ``layout``: a list of names of
    :data:`OPENINGS`, each in an equal slot across the width (or a list of such lists, one drawn).
    Details: ``plinth`` px (a darker base band), ``fascia`` (a sign band at the top: ``shop``,
    ``firm`` or none; ``fascia_px``, ``fascia_colour``), ``cornice`` px (a band at the top);
    openings take the window parameters of :func:`facade` (``window``, ``g_win`` [w, h],
    ``g_win_top``, ``frame``, ``lintel``...), ``door_colour``, ``door_surround``, ``fanlight``,
    ``door_h``, ``shop_colour``, ``riser``, ``shop_bars``, ``roller_colour``, ``hazard``,
    ``garage``, ``pier``, ``pointed``, ``column_colour``."""
    w, h = GROUND_W, GROUND_H
    img = _wall(rng, h, w, p)
    layout = p.get("layout", ["door", "window"])
    if layout and isinstance(layout[0], (list, tuple)):
        layout = layout[int(rng.integers(len(layout)))]
    fas = _choose(rng, p.get("fascia", "none"))
    fh = int(p.get("fascia_px", 44)) if fas != "none" else 0
    n = len(layout)
    for k, name in enumerate(layout):
        if name not in OPENINGS:
            raise ValueError(f"opening {name!r} is not one of {', '.join(OPENINGS)}")
        sub = img[fh:]
        OPENINGS[name](sub, rng, k * w / n, (k + 1) * w / n, h - fh, p)
    if p.get("plinth"):
        pc = _colour(rng, p.get("plinth_colour", "dark_grey"), 0.05)
        ph = int(p["plinth"])
        base = img[h - ph:].copy()
        _rect(img, 0, h - ph, w, h, pc)
        keep = (base.mean(2) < 70)  # openings reaching the ground stay drawn over the plinth
        img[h - ph:][keep] = base[keep]
    if p.get("cornice"):
        cc = _colour(rng, p.get("cornice_colour", p.get("lintel_colour", "portland")), 0.04)
        _rect(img, 0, 0, w, int(p["cornice"]), cc)
        _rect(img, 0, int(p["cornice"]), w, int(p["cornice"]) + 3, cc * 0.5)
    if fas != "none":
        bg = _colour(rng, p.get("fascia_colour", [[20, 30, 80], [150, 20, 30], [20, 90, 50], [20, 20, 20], [230, 200, 40], [240, 240, 235]]), 0.08)
        fg = (250, 250, 245) if bg.mean() < 140 else (20, 20, 25)
        _rect(img, 0, 0, w, fh, bg)
        _rect(img, 3, 3, w - 4, fh - 4, fg, 2)
        words = _SHOP_WORDS if fas == "shop" else _FIRM_WORDS
        _fit_text(img, str(words[int(rng.integers(len(words)))]), 16, 4, w - 16, fh - 4, fg, 3)
    return _clip(_grain1(rng, img, float(p.get("grain", 3))))


# ---- ground surfaces (pavements, paths, lawns, yards)
def surface(rng: np.random.Generator, kind: str = "slabs", colour=None, unit: Any = None,  # px, or (w, h) px
            s: int = 256) -> np.ndarray:
    """A ground surface: ``slabs`` (``unit`` px), ``herringbone`` or ``basket`` brick paviors,
    ``block`` paviors, ``setts`` (granite rows), ``stripes`` (a mown lawn), ``meadow`` (rough
    grass with flowers), ``pitch`` (playing field with a white line), ``deck`` (timber boards),
    ``resin`` (resin-bound gravel), ``tactile`` (blister paving) or ``mesh`` (a weldmesh fence
    panel: a fine grid of wires over a dark ground)."""
    img = np.empty((s, s, 3), np.float32)
    if kind in ("stripes", "meadow", "pitch"):
        base = _colour(rng, colour or [[80, 125, 50]], 0.08)
        img[:] = base
        img = _shade(img, _noise(rng, s, s, 3, 2), 0.25 if kind == "meadow" else 0.12)
        if kind == "stripes":
            u = int(unit or 48)
            img[(np.arange(s) // u) % 2 == 1] *= 1.18
        elif kind == "meadow":
            n = s * s // 120
            for x, y, k in zip(rng.integers(0, s, n), rng.integers(0, s, n), rng.random(n), strict=True):
                c = (230, 220, 60) if k < 0.4 else (235, 235, 235) if k < 0.7 else (150, 80, 170)
                cv2.circle(img, (int(x), int(y)), 1, c, -1)
        else:
            _rect(img, 0, s // 2 - 4, s, s // 2 + 4, (235, 235, 230))
        return _clip(_grain1(rng, img, 5))
    base = _colour(rng, colour or {"herringbone": "red", "basket": "brown", "block": "grey", "deck": "timber",
                                   "resin": "sand", "tactile": "buff", "setts": "dark_grey",
                                   "mesh": "green"}.get(kind, "grey"), 0.05)
    img[:] = base * 0.55
    if kind in ("herringbone", "basket"):
        bl = int(unit or 24)
        bh = bl // 2
        if kind == "herringbone":
            for j in range(-2, s // bh + 2):
                for i in range(-2, s // bl + 3):
                    x, y = i * bl + j * bh, j * bh
                    c = base * (0.8 + 0.3 * rng.random())
                    if (i + j) % 2:
                        _rect(img, x + 1, y + 1, x + bl - 1, y + bh - 1, c)
                    else:
                        _rect(img, x + 1, y + 1, x + bh - 1, y + bl - 1, c)
        else:
            for j in range(0, s, bl):
                for i in range(0, s, bl):
                    for k in range(2):
                        c = base * (0.8 + 0.3 * rng.random())
                        if (i // bl + j // bl) % 2:
                            _rect(img, i + 1, j + k * bh + 1, i + bl - 1, j + (k + 1) * bh - 1, c)
                        else:
                            _rect(img, i + k * bh + 1, j + 1, i + (k + 1) * bh - 1, j + bl - 1, c)
    elif kind == "deck":
        u = int(unit or 20)
        for y in range(0, s, u):
            img[y:y + u - 2] = base * (0.8 + 0.35 * rng.random())
        img = _shade(img, _noise(rng, s, s, 4, 2), 0.15)
    elif kind == "resin":
        img[:] = base
        img = _shade(img, _noise(rng, s, s, 1, 2), 0.35)
    elif kind == "mesh":
        img[:] = base * 0.35
        u = int(unit or 10)
        for k in range(0, s, u):
            cv2.line(img, (k, 0), (k, s), _t(base), 1)
            cv2.line(img, (0, k * 2), (s, k * 2), _t(base), 1)
    elif kind == "tactile":
        img[:] = base
        for y in range(8, s, 16):
            for x in range(8, s, 16):
                cv2.circle(img, (x, y), 4, _t(base * 1.15), -1, cv2.LINE_AA)
                cv2.circle(img, (x + 1, y + 2), 4, _t(base * 0.7), 1, cv2.LINE_AA)
    else:  # slabs, block paviors, setts: rectangular units in a stretcher pattern
        uw, uh = (int(v) for v in _pair(unit, {"slabs": (64, 64), "block": (32, 16), "setts": (20, 14)}.get(kind, (64, 64))))
        for j, y in enumerate(range(0, s, uh)):
            off = (uw // 2) * (j % 2)
            for x in range(-off, s, uw):
                _rect(img, x + 2, y + 2, x + uw - 2, y + uh - 2, base * (0.82 + 0.25 * rng.random()))
    img = _shade(img, _noise(rng, s, s, 48), 0.1)
    return _clip(_grain1(rng, img, 5))


GENERATORS: dict[str, Callable[..., np.ndarray]] = {
    "road": road,
    "brick_facade": brick_facade, "medieval_facade": medieval_facade, "plaster_facade": plaster_facade,
    "modern_facade": modern_facade, "ground_floor": ground_floor, "shopfront": shopfront, "fascia": fascia,
    "awning": awning, "road_sign": road_sign, "car_side": car_side, "car_end": car_end, "foliage": foliage, "hedge": hedge,
    "bark": bark, "flowers": flowers, "grass": grass, "asphalt": asphalt, "paving": paving, "roof": roof,
    "wood": wood, "marking": road_marking, "corrugated_facade": corrugated_facade,
    "warehouse_ground": warehouse_ground, "container_side": container_side, "house_facade": house_facade,
    "house_ground": house_ground, "timber_facade": timber_facade, "roof_tiles": roof_tiles, "metal": metal,
    "concrete": concrete, "facade": facade, "facade_ground": facade_ground, "surface": surface,
}
"""Texture generators a style table may name (``{"generator": name, "params": {...}}``)."""


def n_instances(count: int, share: float) -> int:
    """How many of a kind's ``count`` texture instances ``WorldConfig.texture_share`` keeps (the
    first ones): ``share`` of them, rounded, at least one."""
    return max(1, round(int(count) * float(share)))


def stream_tag(kind: str) -> int:
    """The default random-stream tag of a texture kind: the CRC-32 of its name (adding a kind leaves
    the others' pixels unchanged)."""
    return zlib.crc32(kind.encode())


@functools.lru_cache(maxsize=512)
def _kind_pool(seed: int, tag: int, gen: str, count: int, params: str) -> tuple[np.ndarray, ...]:
    fn = GENERATORS[gen]
    kw = json.loads(params)
    out = tuple(fn(np.random.default_rng([seed, tag, i]), **kw) for i in range(count))
    for img in out:
        img.setflags(write=False)
    return out


#: Version of the stored texture instances (kind ``textures`` of the cache); bump when a generator
#: changes its pixels.
TEXTURES_VERSION = "textures-1"


def _stored_kind_pool(cache, seed: int, tag: int, gen: str, count: int, params: str) -> tuple[np.ndarray, ...]:
    """:func:`_kind_pool` through the cache (one entry per kind, memory-mapped on load): a process
    that builds a scene loads the instances another process synthesised."""
    key = _config.config_key(TEXTURES_VERSION, int(seed), int(tag), gen, int(count), params)
    arrays, _ = cache.get_or_build(
        "textures", key, lambda: ({f"i{i}": img for i, img in enumerate(_kind_pool(seed, tag, gen, count, params))}, {}),
        mmap=True)
    return tuple(arrays[f"i{i}"] for i in range(count))


def make_pool(seed: int, recipes: tuple[tuple[str, str, int, str], ...],
              tags: dict[str, int] | None = None, cache=None) -> dict[str, list[np.ndarray]]:
    """The texture pool ``{kind: [instance images]}`` of ``recipes`` ``(kind, generator, count,
    params_json)``: instance ``i`` of a kind is drawn from its own stream ``[seed, tag, i]``, with
    ``tag`` from ``tags`` or :func:`stream_tag`. Memoised per kind and process, so worlds sharing
    a seed share the textures of the kinds they share, and stored in ``cache`` (a
    :class:`~selfhelp_env.cache.Cache`) when one is given; the images are read-only. A
    ``car_side`` kind is also cut once into the two boxes of a car, ``car_body`` and ``car_cabin``."""
    tags = tags or {}
    stored = cache is not None and getattr(cache, "enabled", False)
    pool: dict[str, list[np.ndarray]] = {}
    for kind, gen, count, params in recipes:
        args = (int(seed), int(tags.get(kind, stream_tag(kind))), gen, int(count), params)
        pool[kind] = list(_stored_kind_pool(cache, *args) if stored else _kind_pool(*args))
    if "car_side" in pool:  # cars are two boxes: lower body and cabin
        pool["car_body"] = [np.ascontiguousarray(c[58:192]) for c in pool["car_side"]]
        pool["car_cabin"] = [np.ascontiguousarray(c[6:64, 104:446]) for c in pool["car_side"]]
    return pool
