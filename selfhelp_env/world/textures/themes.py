"""The first generation of texture generators: one per surface kind of the first world's themes
(``THEMES``: brick, modern, medieval, plaster, shops, park, plaza; the legacy world's pool,
:mod:`selfhelp_env.world.legacy.textures`), reused by the town styles and district kinds: masonry,
windows, facades of 2 bays x 2 storeys, ground floors of 2 bays x 1 storey, street furniture,
vehicles, vegetation and ground.

Texture character is chosen for the bag-of-words stages: brick, medieval stone and foliage are
irregular, granular, earthy (many small blob-like keypoints); modern glass/steel, shop fascias,
road signs and cars are regular, saturated, straight-edged and lettered."""

from __future__ import annotations

import math

import cv2
import numpy as np

from selfhelp_env.world.textures.drawing import (
    _SHOP_PREFIX,
    _SHOP_WORDS,
    _STREET_WORDS,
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
