"""The legacy world's scene (``WorldConfig(layout="legacy")``): street frontages, parks, plazas and
college quads made of textured boxes, cylinders and ellipsoids from the legacy texture pool
(:mod:`selfhelp_env.world.legacy.textures`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from selfhelp_env.world.config import THEMES, WorldConfig
from selfhelp_env.world.grid import Layout
from selfhelp_env.world.mjcf import (
    GEOM_TYPES,
    MAX_MATERIALS,
    MAX_TEXTURES,
    PAVEMENT,
    Frontage,
    SceneSpec,
    frontages,
    model_xml,
)

BAY = 3.5
STOREY = 3.5
DEPTH = 8.0
CUBE_KINDS = ("foliage", "bark")


@dataclass
class _Builder:
    rng: np.random.Generator
    pool: dict[str, list[np.ndarray]]
    tex_names: dict[tuple[str, int], int] = field(default_factory=dict)
    textures: list[tuple[str, np.ndarray, bool]] = field(default_factory=list)
    materials: dict[tuple, str] = field(default_factory=dict)
    rows: list[tuple] = field(default_factory=list)  # (type, sx, sy, sz, x, y, z, yaw, material, r, g, b, a)
    radii: list[float] = field(default_factory=list)

    def texture(self, kind: str, index: int | None = None) -> tuple[str, int]:
        n = len(self.pool[kind])
        index = int(self.rng.integers(n)) if index is None else index % n
        key = (kind, index)
        if key not in self.tex_names:
            self.tex_names[key] = len(self.textures)
            self.textures.append((f"t_{kind}_{index}", self.pool[kind][index], kind in CUBE_KINDS))
        return f"t_{kind}_{index}", index

    def material(self, kind: str, repeat=(1.0, 1.0), index: int | None = None, specular: float = 0.1,
                 uniform: bool = False) -> str:
        tname, index = self.texture(kind, index)
        rx, ry = (round(float(repeat[0]) * 2) / 2, round(float(repeat[1]) * 2) / 2) if not uniform else repeat
        rx, ry = max(rx, 0.5) if not uniform else rx, max(ry, 0.5) if not uniform else ry
        key = (tname, rx, ry, specular, uniform)
        if key not in self.materials:
            name = f"m{len(self.materials)}"
            self.materials[key] = name
        return self.materials[key]

    def add(self, gtype: str, size, pos, yaw: float = 0.0, material: str | None = None, rgba=None,
            radius: float | None = None) -> None:
        """Queue a geom: ``size`` as in MJCF, ``pos`` its centre, rotated by ``yaw`` about z."""
        sx = float(size[0])
        sy = float(size[1]) if len(size) > 1 else 0.0
        sz = float(size[2]) if len(size) > 2 else 0.0
        c = rgba if rgba is not None else (1.0, 1.0, 1.0, 1.0)
        self.rows.append((GEOM_TYPES[gtype], sx, sy, sz, float(pos[0]), float(pos[1]), float(pos[2]), float(yaw),
                          material or "", float(c[0]), float(c[1]), float(c[2]), float(c[3]) if len(c) > 3 else 1.0))
        if radius is None:
            if gtype == "box":
                radius = math.sqrt(sx * sx + sy * sy + sz * sz)
            elif gtype == "cylinder":
                radius = math.hypot(sx, sy)
            elif gtype == "plane":
                radius = math.inf
            else:
                radius = max(sx, sy, sz)
        self.radii.append(float(radius))

    def tint(self, amount: float = 0.15) -> tuple[float, float, float]:
        base = 1.0 - amount * self.rng.random()
        t = base - 0.5 * amount * self.rng.random(3)
        r, g, b = (float(np.clip(v, 0.55, 1.0)) for v in t)
        return r, g, b


# --------------------------------------------------------------------------- modules
STOREYS = {"brick": (1, 4), "modern": (3, 6), "medieval": (1, 3), "plaster": (1, 3), "shops": (1, 3)}
UPPER_KIND = {"brick": "facade_brick", "modern": "facade_modern", "medieval": "facade_medieval",
              "plaster": "facade_plaster"}


def _street_block(bd: _Builder, theme: str, fronts: list[Frontage], college: bool) -> None:
    rng = bd.rng
    for k, f in enumerate(fronts):
        start = -f.half + (DEPTH if k >= 2 else 0.0)
        end = f.half - (DEPTH if k >= 2 else 0.0)
        x = start
        while x < end - 1.0:
            nb = int(rng.integers(2, 5))
            w = min(nb * BAY, end - x)
            if end - (x + w) < BAY:  # absorb a sliver into this building
                w = end - x
            nb = max(1, int(round(w / BAY)))
            _building(bd, theme, f, x + w / 2, w, nb, college)
            x += w
        if not college:
            _street_furniture(bd, theme, f)


def _building(bd: _Builder, theme: str, f: Frontage, along: float, w: float, nb: int, college: bool) -> None:
    rng = bd.rng
    lo, hi = STOREYS[theme]
    ns = int(rng.integers(lo, hi + 1))
    upper_theme = theme if theme != "shops" else str(rng.choice(["brick", "plaster", "modern", "brick"]))
    tint = bd.tint(0.25 if upper_theme in ("plaster", "modern") else 0.18)
    setback = float(rng.uniform(0.0, 0.35))
    depth = DEPTH
    # ground floor
    gkind = "ground_shops" if theme == "shops" else f"ground_{upper_theme}"
    gm = bd.material(gkind, (nb / 2, 1.0))
    bd.add("box", (w / 2, depth / 2, STOREY / 2), f.point(along, -depth / 2 - setback, STOREY / 2), f.yaw, gm,
           rgba=(*(bd.tint(0.12) if theme == "shops" else tint), 1))
    # upper storeys
    um = bd.material(UPPER_KIND[upper_theme], (nb / 2, ns / 2), specular=0.5 if upper_theme == "modern" else 0.1)
    h = ns * STOREY
    bd.add("box", (w / 2, depth / 2, h / 2), f.point(along, -depth / 2 - setback, STOREY + h / 2), f.yaw, um, rgba=(*tint, 1))
    # roof / parapet
    bd.add("box", (w / 2, 0.25, 0.3), f.point(along, -0.25 - setback + 0.1, STOREY + h + 0.3), f.yaw,
           bd.material("roof" if upper_theme != "modern" else "paving", (nb, 0.5)), rgba=(*tint, 1))
    if theme == "shops" or (theme == "modern" and rng.random() < 0.5):
        # fascia sign above the shop front
        fm = bd.material("fascia")
        bd.add("box", (w / 2 - 0.3, 0.08, 0.42), f.point(along, -setback + 0.08, STOREY - 0.45), f.yaw, fm)
        if theme == "shops" and rng.random() < 0.45:
            am = bd.material("awning", (max(1, nb), 1))
            bd.add("box", (w / 2 - 0.4, 0.55, 0.18), f.point(along, -setback + 0.6, STOREY - 1.05), f.yaw, am)
    if college and rng.random() < 0.5:
        # buttress
        bm = bd.material("facade_medieval", (0.5, ns / 2 + 0.5))
        bd.add("box", (0.35, 0.5, (STOREY + h) / 2 * 0.8), f.point(along - w / 2 + 0.35, 0.5 - setback, (STOREY + h) / 2 * 0.8), f.yaw, bm, rgba=(*tint, 1))


def _street_furniture(bd: _Builder, theme: str, f: Frontage) -> None:
    rng = bd.rng
    kerb = PAVEMENT
    # cars parked along the kerb
    p_car = {"modern": 0.3, "shops": 0.25, "brick": 0.15, "plaster": 0.12}.get(theme, 0.1)
    x = -f.half + 2.5
    while x < f.half - 2.5:
        if rng.random() < p_car:
            _car(bd, f, x + 2.1, kerb + 0.95)
            x += 5.2
        else:
            x += 3.0
    # road signs on poles at the kerb
    n_signs = int(rng.poisson({"modern": 1.3, "shops": 1.3, "brick": 0.6, "plaster": 0.5}.get(theme, 0.4)))
    for _ in range(n_signs):
        a = float(rng.uniform(-f.half + 3, f.half - 3))
        bd.add("cylinder", (0.05, 1.3), f.point(a, kerb - 0.4, 1.3), 0.0, bd.material("paving"), rgba=(0.4, 0.42, 0.45, 1))
        sm = bd.material("road_sign")
        sz = float(rng.uniform(0.32, 0.45))
        bd.add("box", (sz, 0.03, sz), f.point(a, kerb - 0.33, 2.3 + sz), f.yaw, sm)
    # lamp posts
    for a in np.arange(-f.half + 6, f.half - 3, 14.0):
        bd.add("cylinder", (0.07, 2.2), f.point(float(a), kerb - 0.3, 2.2), 0.0, bd.material("paving"), rgba=(0.15, 0.16, 0.18, 1))
        bd.add("box", (0.25, 0.4, 0.1), f.point(float(a), kerb - 0.6, 4.4), f.yaw, bd.material("paving"), rgba=(0.2, 0.2, 0.22, 1))
    # street trees in leafier districts
    if theme in ("brick", "plaster") and rng.random() < 0.35:
        for a in np.arange(-f.half + 4, f.half - 3, float(rng.uniform(7, 11))):
            _tree(bd, f.point(float(a), kerb - 1.0, 0.0), scale=0.7)
    # pavement
    bd.add("box", (f.half, kerb / 2, 0.06), f.point(0.0, kerb / 2, 0.06), f.yaw, bd.material("paving", (f.half / 2, kerb / 2)))


def _car(bd: _Builder, f: Frontage, along: float, out: float) -> None:
    """A parked car: body box (lower half of a car-side texture) and cabin box (upper half)."""
    i = int(bd.rng.integers(len(bd.pool["car_body"])))
    yaw = f.yaw
    bd.add("box", (2.1, 0.85, 0.42), f.point(along, out, 0.2 + 0.42), yaw, bd.material("car_body", index=i))
    bd.add("box", (1.35, 0.72, 0.3), f.point(along + 0.1, out, 1.04 + 0.3), yaw, bd.material("car_cabin", index=i))


def _tree(bd: _Builder, base, scale: float = 1.0) -> None:
    rng = bd.rng
    h = float(rng.uniform(2.2, 3.5)) * scale + 1.0
    r = float(rng.uniform(2.0, 3.4)) * scale
    bd.add("cylinder", (0.18 * scale + 0.08, h / 2), (base[0], base[1], h / 2), 0.0, bd.material("bark"))
    fm = bd.material("foliage")
    tint = bd.tint(0.25)
    bd.add("ellipsoid", (r, r, r * float(rng.uniform(0.8, 1.2))), (base[0], base[1], h + r * 0.75), 0.0, fm, rgba=(*tint, 1))
    for _ in range(int(rng.integers(1, 4))):  # lobes: an irregular crown outline
        a = float(rng.uniform(0, 2 * math.pi))
        rr = r * float(rng.uniform(0.45, 0.7))
        off = r * 0.7
        bd.add("ellipsoid", (rr, rr, rr * 0.9), (base[0] + off * math.cos(a), base[1] + off * math.sin(a),
               h + r * float(rng.uniform(0.3, 1.2))), 0.0, fm, rgba=(*(0.92 * np.asarray(tint)), 1))


def _park_block(bd: _Builder, cx: float, cy: float, b: float, fronts: list[Frontage], college: bool) -> None:
    rng = bd.rng
    bd.add("box", (b, b, 0.03), (cx, cy, 0.03), 0.0, bd.material("grass", (b / 3, b / 3)))
    for f in fronts:
        # hedge along the frontage with a gap (entrance)
        gap = float(rng.uniform(-f.half * 0.5, f.half * 0.5))
        hh = float(rng.uniform(0.8, 1.9))
        for a0, a1 in ((-f.half, gap - 1.5), (gap + 1.5, f.half)):
            if a1 - a0 > 1.0:
                bd.add("box", ((a1 - a0) / 2, 0.45, hh / 2), f.point((a0 + a1) / 2, -0.6, hh / 2), f.yaw,
                       bd.material("hedge", ((a1 - a0) / 2, max(0.5, hh / 2))), rgba=(*bd.tint(0.2), 1))
        # shrubs and flower beds in front of / behind the hedge, path and benches
        for a in rng.uniform(-f.half + 1, f.half - 1, int(rng.integers(2, 6))):
            r = float(rng.uniform(0.6, 1.3))
            bd.add("ellipsoid", (r, r, r * 0.8), f.point(float(a), -1.8 - r, r * 0.7 + hh * 0.3), 0.0,
                   bd.material("foliage"), rgba=(*bd.tint(0.3), 1))
        if rng.random() < 0.6:
            a = float(rng.uniform(-f.half + 4, f.half - 4))
            bd.add("box", (2.5, 0.8, 0.12), f.point(a, -3.2, 0.12), f.yaw, bd.material("flowers", (2, 1)))
        bd.add("box", (f.half - 1.5, 1.0, 0.04), f.point(0.0, -4.5, 0.04), f.yaw, bd.material("gravel", (f.half / 2, 1)))
        for _ in range(int(rng.integers(1, 3))):
            a = float(rng.uniform(-f.half + 3, f.half - 3))
            wm = bd.material("wood")
            bd.add("box", (0.9, 0.25, 0.04), f.point(a, -5.8, 0.45), f.yaw, wm)
            bd.add("box", (0.9, 0.04, 0.25), f.point(a, -6.05, 0.75), f.yaw, wm)
        if not college:
            # pavement and a lamp post
            bd.add("box", (f.half, PAVEMENT / 2, 0.06), f.point(0.0, PAVEMENT / 2, 0.06), f.yaw,
                   bd.material("paving", (f.half / 2, PAVEMENT / 2)))
            a = float(rng.uniform(-f.half + 3, f.half - 3))
            bd.add("cylinder", (0.07, 2.2), f.point(a, PAVEMENT - 0.3, 2.2), 0.0, bd.material("paving"), rgba=(0.15, 0.16, 0.18, 1))
        # a first row of trees close to the frontage
        for a in np.arange(-f.half + 3, f.half - 2, float(rng.uniform(6, 9))):
            if rng.random() < 0.8:
                _tree(bd, f.point(float(a + rng.uniform(-1, 1)), -float(rng.uniform(5.5, 8)), 0.0), scale=float(rng.uniform(0.9, 1.4)))
    # trees: a loose grid over the interior
    for gx in np.arange(-b + 12, b - 10, 8.0):
        for gy in np.arange(-b + 12, b - 10, 8.0):
            if rng.random() < 0.7:
                _tree(bd, (cx + gx + rng.uniform(-2, 2), cy + gy + rng.uniform(-2, 2), 0.0), scale=float(rng.uniform(1.0, 1.6)))


def _plaza_block(bd: _Builder, cx: float, cy: float, b: float, fronts: list[Frontage]) -> None:
    rng = bd.rng
    bd.add("box", (b + PAVEMENT, b + PAVEMENT, 0.05), (cx, cy, 0.05), 0.0, bd.material("setts", ((b + PAVEMENT) / 2, (b + PAVEMENT) / 2)))
    # monument or fountain in the centre
    sm = bd.material("facade_medieval", (0.5, 0.5))
    if rng.random() < 0.5:
        bd.add("box", (2.0, 2.0, 1.0), (cx, cy, 1.0), 0.0, sm)
        bd.add("cylinder", (0.6, 3.0), (cx, cy, 5.0), 0.0, sm)
        bd.add("ellipsoid", (0.8, 0.8, 1.2), (cx, cy, 9.0), 0.0, sm, rgba=(0.5, 0.55, 0.45, 1))
    else:
        bd.add("cylinder", (5.0, 0.4), (cx, cy, 0.4), 0.0, sm)
        bd.add("cylinder", (4.5, 0.05), (cx, cy, 0.78), 0.0, bd.material("paving"), rgba=(0.3, 0.45, 0.6, 1))
        bd.add("cylinder", (0.5, 1.5), (cx, cy, 1.5), 0.0, sm)
    for f in fronts:
        # bollards, benches, planters with trees, a kiosk, a sign board
        for a in np.arange(-f.half + 1.5, f.half, 3.0):
            bd.add("cylinder", (0.12, 0.45), f.point(float(a), 0.3, 0.45), 0.0, bd.material("paving"), rgba=(0.25, 0.25, 0.27, 1))
        for a in rng.uniform(-f.half + 3, f.half - 3, int(rng.integers(1, 3))):
            _tree(bd, f.point(float(a), -5.0, 0.0), scale=0.8)
            bd.add("box", (1.0, 1.0, 0.35), f.point(float(a), -5.0, 0.35), f.yaw, bd.material("facade_plaster", (0.5, 0.5)))
        if rng.random() < 0.5:
            a = float(rng.uniform(-f.half + 5, f.half - 5))
            bd.add("box", (1.6, 1.2, 1.3), f.point(a, -8.0, 1.3), f.yaw, bd.material("ground_shops", (0.5, 0.5)))
            bd.add("box", (1.8, 0.06, 0.3), f.point(a, -6.72, 2.75), f.yaw, bd.material("fascia"))
            bd.add("box", (1.8, 1.4, 0.08), f.point(a, -8.0, 2.68), f.yaw, bd.material("awning", (2, 1)))
        if rng.random() < 0.5:
            a = float(rng.uniform(-f.half + 3, f.half - 3))
            bd.add("cylinder", (0.06, 1.2), f.point(a, -1.0, 1.2), 0.0, bd.material("paving"), rgba=(0.3, 0.3, 0.32, 1))
            bd.add("box", (0.8, 0.04, 0.5), f.point(a, -0.96, 2.3), f.yaw, bd.material("road_sign"))


def build_scene(layout: Layout, config: WorldConfig, pool: dict[str, list[np.ndarray]], seed: int) -> SceneSpec:
    """The MJCF and textures of the city of ``layout``."""
    rng = np.random.default_rng([seed, 21])
    bd = _Builder(rng=rng, pool=pool)
    college = layout.name == "college"
    P, b = layout.pitch, layout.block / 2
    G = layout.grid
    ground_kind = "gravel" if college else "asphalt"
    ground_mat = bd.material(ground_kind, (0.25, 0.25), uniform=True)
    span = (G + 1) * P
    bd.add("plane", (span, span, 40.0), ((G - 1) * P / 2, (G - 1) * P / 2, 0.0), 0.0, ground_mat, radius=math.inf)
    for i in range(-1, G):
        for j in range(-1, G):
            theme = THEMES[int(layout.themes[i + 1, j + 1])]
            cx, cy = (i + 0.5) * P, (j + 0.5) * P
            fronts = frontages(cx, cy, b)
            if theme == "park":
                _park_block(bd, cx, cy, b, fronts, college)
            elif theme == "plaza":
                _plaza_block(bd, cx, cy, b, fronts)
            else:
                _street_block(bd, theme, fronts, college)
    if not college:  # centre-line dashes, one long box per street line
        mk = bd.material("marking", (1, 1))
        for line in range(G):
            for axis in (0, 1):
                L = (G - 1) * P
                pos = (L / 2, line * P, 0.012) if axis == 0 else (line * P, L / 2, 0.012)
                bd.add("box", (L / 2, 0.08, 0.005), pos, 0.0 if axis == 0 else math.pi / 2, mk, radius=math.inf)
    if len(bd.textures) > MAX_TEXTURES - 2 or len(bd.materials) > MAX_MATERIALS:
        raise RuntimeError(f"scene needs {len(bd.textures)} textures / {len(bd.materials)} materials; MuJoCo allows {MAX_TEXTURES}")
    extent = float(span)
    xml = model_xml(bd.textures, bd.materials, len(bd.rows), config, layout, extent)
    rows = bd.rows
    num = np.array([r[:8] for r in rows], np.float64)
    rgba = np.array([r[9:] for r in rows], np.float64)
    return SceneSpec(xml=xml, textures=bd.textures, geom_type=num[:, 0].astype(np.int32), geom_size=num[:, 1:4],
                     geom_pos=num[:, 4:7], geom_yaw=num[:, 7], geom_material=[r[8] for r in rows], geom_rgba=rgba,
                     radii=np.asarray(bd.radii), extent=extent)
