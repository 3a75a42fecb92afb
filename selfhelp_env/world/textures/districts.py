"""The third generation of texture generators: the composable facades, ground floors and
surfaces of the journeys world's district kinds (``assets/districts.json``), each a recipe of data
(a wall kind, a window kind and the details around them) rather than a function per look."""

from __future__ import annotations

import math
from typing import Any

import cv2
import numpy as np

from selfhelp_env.world.textures.drawing import (
    _SHOP_WORDS,
    FACADE,
    GROUND_H,
    GROUND_W,
    _clip,
    _fit_text,
    _jitter,
    _noise,
    _rect,
    _shade,
)
from selfhelp_env.world.textures.themes import _door
from selfhelp_env.world.textures.towns import _FIRM_WORDS, _ribs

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
