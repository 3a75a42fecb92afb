"""Towns of styled blocks: what the towns world (:mod:`~selfhelp_env.world.towns`) and the
journeys world (:mod:`~selfhelp_env.world.journeys`) share.

- :class:`TownLayout`: a street-grid layout whose blocks have a style (a town style or a district
  kind of the style table) and a block type;
- the blocks' types (:func:`block_types`) and the image labels and occluders of a layout's poses
  (:func:`finish_layout`);
- the scene assembly (:func:`build_scene`).

Each block's type (``street`` with buildings, or ``open``: parks, plazas, quays, quads) is drawn
by the style's block probabilities. The scene is assembled by stamping module geoms (see
:mod:`selfhelp_env.world.styles`) into arrays that :func:`~selfhelp_env.world.render.compile_model`
writes into placeholder geoms.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from selfhelp_env.world import grid
from selfhelp_env.world.config import WorldConfig
from selfhelp_env.world.mjcf import GEOM_TYPES, MAX_MATERIALS, MAX_TEXTURES, PAVEMENT, SceneSpec, frontages, model_xml
from selfhelp_env.world.styles import SLOT_PREFIX, Module, StyleTable, rot_z

CUBE_KINDS = ("foliage", "bark", "hedge")  # textures mapped on ellipsoids and cylinders: cube maps
ALL_PASSES = 0xFF  # pass mask of geoms present on every pass (bit p: drawn on pass p % 8)


@dataclass
class TownLayout(grid.Layout):
    """A :class:`~selfhelp_env.world.grid.Layout` whose blocks have a style and a block type:
    ``themes[i, j]`` indexes ``block_types``, a list of ``(style, block index in the style)``."""

    block_types: list = field(default_factory=list)
    image_styles: np.ndarray = field(default_factory=lambda: np.zeros(0, "<U16"))
    image_theme_names: np.ndarray = field(default_factory=lambda: np.zeros(0, "<U16"))


# --------------------------------------------------------------------------- layouts
def block_types(table: StyleTable, block_style: np.ndarray, names: list[str], rng: np.random.Generator):
    """Draw each block's type from its style's block probabilities: ``(codes, types)``, ``codes``
    indexing ``types``, a list of ``(style, block index in the style)``."""
    kinds: list[tuple[str, int]] = []
    index: dict[tuple[str, int], int] = {}
    codes = np.empty(block_style.shape, np.int64)
    u = rng.random(block_style.shape)
    for pos in np.ndindex(block_style.shape):
        style = names[int(block_style[pos])]
        cum = np.cumsum([b["p"] for b in table.styles[style]["blocks"]])
        k = (style, int(min(np.searchsorted(cum, u[pos] * cum[-1], side="right"), len(cum) - 1)))
        if k not in index:
            index[k] = len(kinds)
            kinds.append(k)
        codes[pos] = index[k]
    return codes, kinds


def _text_dtype(names) -> str:
    """A unicode dtype wide enough for ``names``, at least 16 characters (the earlier worlds' width)."""
    return f"<U{max([16, *map(len, names)])}"


def finish_layout(layout: grid.Layout, config: WorldConfig, table: StyleTable, codes: np.ndarray, kinds: list) -> TownLayout:
    """Image styles, themes and occluders of a layout's poses, given its blocks (``codes`` into
    the block types ``kinds`` of :func:`block_types`)."""
    h = grid.view_hits(layout.positions, layout.headings, codes.shape[0], layout.pitch, layout.block)
    img_codes = codes[h.block[:, 0], h.block[:, 1]]
    fills = np.zeros(len(kinds), bool)
    behind = np.zeros(len(kinds))
    for k, (style, b) in enumerate(kinds):
        blk = table.styles[style]["blocks"][b]
        if blk["type"] == "street" and blk["gap"][1] == 0:  # a continuous frontage
            fills[k] = True
            behind[k] = float(blk["setback"][1]) + 0.8
    occ = grid.occluder_distance(h, fills[img_codes], layout.block, grid.tan_half(config), behind[img_codes])
    data = {k: getattr(layout, k) for k in grid.Layout.__dataclass_fields__}
    data.update(themes=codes, image_themes=img_codes, occluder=occ)
    names = [kinds[c][0] for c in img_codes]
    themes = [table.styles[kinds[c][0]]["blocks"][kinds[c][1]].get("theme", kinds[c][0]) for c in img_codes]
    styles = np.array(names, dtype=_text_dtype(names))
    theme_names = np.array(themes, dtype=_text_dtype(themes))
    return TownLayout(**data, block_types=kinds, image_styles=styles, image_theme_names=theme_names)


def layout_styles(layout: TownLayout) -> tuple[str, ...]:
    """The styles whose blocks appear in the layout (their textures go into the pool)."""
    return tuple(sorted({k[0] for k in layout.block_types}))


# --------------------------------------------------------------------------- scene assembly
class _Stamper:
    """Collects geoms and the textures/materials they use. Module instances are recorded (origin,
    yaw, stretch, scale, tint, pass mask, materials) and turned into geom arrays at the end, one
    vectorised transform per module."""

    def __init__(self, pool: dict[str, list[np.ndarray]], rng: np.random.Generator, coarse: int = 0) -> None:
        self.pool, self.rng, self.coarse = pool, rng, coarse
        self.tex_names: dict[tuple[str, int], str] = {}
        self.textures: list[tuple[str, np.ndarray, bool]] = []
        self.materials: dict[tuple, str] = {}
        self.boxes: list[tuple] = []  # (type, size, pos, yaw, material, rgba, mask, radius)
        self.instances: dict[str, tuple[Module, list]] = {}
        self.recent: dict[tuple, list] = {}  # street side -> texture instances of its last buildings

    def material(self, kind: str, index: int, repeat=(1.0, 1.0), uniform: bool = False) -> str:
        n = len(self.pool[kind])
        tname = f"t_{kind}_{index % n}"
        if (kind, index % n) not in self.tex_names:
            self.tex_names[(kind, index % n)] = tname
            self.textures.append((tname, self.pool[kind][index % n], kind in CUBE_KINDS))
        q = (lambda r: _q_coarse(r, self.coarse)) if self.coarse else _q
        rx, ry = (float(repeat[0]), float(repeat[1])) if uniform else (q(repeat[0]), q(repeat[1]))
        key = (tname, rx, ry, 0.1, uniform)
        if key not in self.materials:
            self.materials[key] = f"m{len(self.materials)}"
        return self.materials[key]

    def box(self, size, pos, yaw: float, material: str, rgba=(1.0, 1.0, 1.0, 1.0), gtype: str = "box",
            mask: int = ALL_PASSES, radius: float | None = None) -> None:
        self.boxes.append((GEOM_TYPES[gtype], size, pos, yaw, material, rgba, mask, radius))

    def stamp(self, m: Module, origin, yaw: float, slots: dict[str, str], kx: float = 1.0, scale: float = 1.0,
              tint=(1.0, 1.0, 1.0), mask: int = ALL_PASSES) -> None:
        """A module instance: its geoms stretched by ``kx`` along x, scaled by ``scale``, rotated
        by ``yaw`` about z and moved to ``origin``; textures drawn once per instance."""
        draw = int(self.rng.integers(1 << 20))
        sx = _stretch(m)[1]
        names = []
        for g, kind in enumerate(m.material):
            kind = slots.get(kind[len(SLOT_PREFIX):], kind) if kind.startswith(SLOT_PREFIX) else kind
            rx, ry = m.texrepeat[g]
            names.append(self.material(kind, draw, (rx * kx if sx[g] else rx, ry)))
        rec = (float(origin[0]), float(origin[1]), float(origin[2]), float(yaw), float(kx), float(scale),
               float(tint[0]), float(tint[1]), float(tint[2]), int(mask))
        self.instances.setdefault(m.name, (m, []))[1].append((rec, names))

    def arrays(self):
        """``(types, size, pos, mats, material names, rgba, mask, radius)`` of every geom (radius
        ``nan``: from the size)."""
        parts = []
        if self.boxes:
            t, size, pos, yaw, mat, rgba, mask, rad = zip(*self.boxes, strict=True)
            parts.append((np.array(t, np.int32), np.array(size, np.float64), np.array(pos, np.float64),
                          np.stack([rot_z(y) for y in yaw]), list(mat), np.array(rgba, np.float64), np.array(mask, np.int64),
                          np.array([np.nan if r is None else r for r in rad], np.float64)))
        for m, recs in self.instances.values():
            r = np.array([x[0] for x in recs], np.float64)  # (N, 10)
            n, k = len(r), len(m)
            c, s_ = np.cos(r[:, 3]), np.sin(r[:, 3])
            R = np.zeros((n, 3, 3))
            R[:, 0, 0], R[:, 0, 1], R[:, 1, 0], R[:, 1, 1], R[:, 2, 2] = c, -s_, s_, c, 1.0
            kx, sc = r[:, 4], r[:, 5]
            local = m.pos[None] * np.stack([kx * sc, sc, sc], 1)[:, None, :]
            pos = r[:, None, 0:3] + np.einsum("nij,nkj->nki", R, local)
            stretch = _stretch(m)[0]  # (K, 3) size axes that follow the x stretch
            size = m.size[None] * sc[:, None, None] * np.where(stretch[None], kx[:, None, None], 1.0)
            mats = np.einsum("nij,kjl->nkil", R, m.mat)
            rgba = m.rgba[None] * np.concatenate([r[:, 6:9], np.ones((n, 1))], 1)[:, None, :]
            parts.append((np.tile(m.type, n), size.reshape(-1, 3), pos.reshape(-1, 3), mats.reshape(-1, 3, 3),
                          [nm for x in recs for nm in x[1]], rgba.reshape(-1, 4), np.repeat(r[:, 9].astype(np.int64), k),
                          np.full(n * k, np.nan)))
        return tuple(np.concatenate([p[i] for p in parts]) if i != 4 else [x for p in parts for x in p[4]] for i in range(8))


_STRETCH: dict[int, tuple[Module, np.ndarray, np.ndarray]] = {}


def _stretch(m: Module) -> tuple[np.ndarray, np.ndarray]:
    """Which size axes of each geom follow a stretch along the module's x, and which geoms'
    textures repeat with it (their own x lies along the module's x). Memoised per module."""
    hit = _STRETCH.get(id(m))
    if hit is None or hit[0] is not m:
        along = np.abs(m.mat[:, 0, :]) > 0.999  # (K, 3): geom axis k lies along the module's x
        boxlike = np.isin(m.type, (4, 6))
        axes = boxlike[:, None] & along
        axes[:, 1] |= (m.type == 5) & along[:, 2]  # a cylinder lying along x: its half-length
        hit = _STRETCH[id(m)] = (m, axes, boxlike & along[:, 0])
    return hit[1], hit[2]


def _q(r: float) -> float:
    """Texture repeats on a coarse grid (fewer distinct materials): halves up to 4, then wholes."""
    r = max(float(r), 0.5)
    return round(r * 2) / 2 if r <= 4 else float(round(r))


def _q_coarse(r: float, level: int) -> float:
    """Texture repeats on a geometric grid of steps 2^(level/2) (level 1: sqrt 2, 2: 2, 3: 2 sqrt 2):
    for cities whose materials would exceed MuJoCo's limit (1,000) on a finer grid."""
    step = 0.5 * 2 ** (level - 1)
    return float(2.0 ** (step * round(math.log2(max(float(r), 0.5)) / step)))


def _radii(types: np.ndarray, size: np.ndarray) -> np.ndarray:
    box = np.sqrt((size ** 2).sum(1))
    cyl = np.hypot(size[:, 0], size[:, 1])
    return np.where(types == 6, box, np.where(types == 5, cyl, size.max(1)))


def _tint(rng: np.random.Generator, amount: float) -> tuple[float, float, float]:
    base = 1.0 - amount * rng.random()
    t = base - 0.5 * amount * rng.random(3)
    r, g, b = (float(v) for v in np.clip(t, 0.55, 1.0))
    return r, g, b


def _uses_along(stamper: _Stamper, table: StyleTable, uses, f, lo: float, hi: float, out: float, slots, tint_amount: float,
                rng: np.random.Generator, y_sign: float = 1.0, max_y: float | None = None) -> None:
    """Module uses spaced ``every`` metres along frontage ``f`` from ``lo`` to ``hi``, their
    origins ``out`` metres outside the frontage line (module +y: into the block)."""
    for use in uses:
        every = float(use.get("every", 1e9))
        y = float(use.get("y", 0.0))
        if max_y is not None and y > max_y:
            continue
        start = lo + float(use.get("at", every / 2))
        for a in np.arange(start, hi - 0.5, every) if every < 1e8 else [lo + float(use.get("at", (hi - lo) / 2))]:
            parked = bool(use.get("parked", False))
            p = float(use.get("p", 1.0))
            if parked:  # present on each pass with probability p: revisits see other cars
                mask = int(np.packbits(rng.random(8) < p, bitorder="little")[0])
                if mask == 0:
                    continue
            else:
                if rng.random() >= p:
                    continue
                mask = ALL_PASSES
            lo_s, hi_s = use.get("scale", (1.0, 1.0))
            stamper.stamp(table.modules[use["module"]], f.point(float(a), out - y, 0.0), f.yaw, slots,
                     scale=float(rng.uniform(lo_s, hi_s)), tint=_tint(rng, tint_amount), mask=mask)


def _street_block(stamper: _Stamper, table: StyleTable, style: dict, blk: dict, fronts, rng: np.random.Generator) -> None:
    slots0 = style.get("slots", {})
    tint_amount = float(style.get("tint", 0.15))
    bay, storey, depth = float(blk.get("bay", 3.5)), float(blk.get("storey", 3.5)), float(blk.get("depth", 8.0))
    inset = depth + float(blk["setback"][1])
    for k, f in enumerate(fronts):
        start = -f.half + (inset if k >= 2 else 0.0)
        end = f.half - (inset if k >= 2 else 0.0)
        x = start + float(rng.uniform(*blk["gap"])) / 2
        # texture instances of the last buildings along this side of the street (across blocks)
        line = float(f.o[1] if k < 2 else f.o[0])  # south/north frontages line an x street, west/east a y street
        recent = stamper.recent.setdefault((k, round(line, 1)), [])
        while x < end - 1.0:
            nb = int(rng.integers(int(blk["bays"][0]), int(blk["bays"][1]) + 1))
            w = min(nb * bay, end - x)
            if end - (x + w) < bay and blk["gap"][1] == 0:  # absorb a sliver into this building
                w = end - x
            if w < 0.6 * bay:
                break
            nb = max(1, int(round(w / bay)))
            ns = int(rng.integers(int(blk["storeys"][0]), int(blk["storeys"][1]) + 1))
            sb = float(rng.uniform(*blk["setback"]))
            a = x + w / 2
            facade = str(blk["facade"][int(rng.integers(len(blk["facade"])))])
            ground = str(blk["ground"][int(rng.integers(len(blk["ground"])))])
            tint = _tint(rng, tint_amount)
            rgba = (*tint, 1.0)
            draw = _fresh_draw(rng, recent, (len(stamper.pool[facade]), len(stamper.pool[ground])))
            stamper.box((w / 2, depth / 2, storey / 2), f.point(a, -depth / 2 - sb, storey / 2), f.yaw,
                   stamper.material(ground, draw, (nb * bay / 7.0, 1.0)), rgba)
            h = (ns - 1) * storey
            if h > 0:
                stamper.box((w / 2, depth / 2, h / 2), f.point(a, -depth / 2 - sb, storey + h / 2), f.yaw,
                       stamper.material(facade, draw, (nb * bay / 7.0, h / 7.0)), rgba)
            slots = {"facade": facade, "ground": ground, **slots0}
            eaves = storey + h
            for use in blk.get("roof", []):
                if rng.random() >= float(use.get("p", 1.0)):
                    continue
                m = table.modules[use["module"]]
                if "repeat" in use:
                    for ax in np.arange(-w / 2 + use["repeat"] / 2, w / 2, float(use["repeat"])):
                        stamper.stamp(m, f.point(a + float(ax), -sb, eaves), f.yaw, slots, tint=tint)
                else:
                    kx = w / 2 if use.get("scale_x") else 1.0
                    stamper.stamp(m, f.point(a + float(use.get("at", 0.0)) * (w / 7.0), -sb, eaves), f.yaw, slots,
                                  kx=kx, tint=tint)
            for use in blk.get("facade_modules", []):
                m = table.modules[use["module"]]
                if "repeat" in use:
                    for ax in np.arange(-w / 2 + 0.4, w / 2, float(use["repeat"])):
                        if rng.random() < float(use.get("p", 1.0)):
                            stamper.stamp(m, f.point(a + float(ax), -sb, 0.0), f.yaw, slots, tint=tint)
                elif rng.random() < float(use.get("p", 1.0)):
                    kx = w / 2 if use.get("scale_x") else 1.0
                    stamper.stamp(m, f.point(a + float(use.get("at", 0.0)), -sb, 0.0), f.yaw, slots, kx=kx, tint=tint)
            if blk.get("front"):
                _uses_along(stamper, table, blk["front"], f, x - float(blk["gap"][0]) / 2, x + w, 0.0, slots, tint_amount, rng,
                            max_y=max(sb - 0.8, 0.0))
            x += w + float(rng.uniform(*blk["gap"]))
        _kerb(stamper, table, style, blk, f, rng)


def _fresh_draw(rng: np.random.Generator, recent: list, sizes: tuple[int, int], memory: int = 8) -> int:
    """A texture draw whose facade and ground instances differ from the last ``memory`` buildings'
    along the street side, as far as the pools allow (a street is not a row of copies)."""
    for _ in range(16):
        draw = int(rng.integers(1 << 20))
        got = (draw % sizes[0], draw % sizes[1])
        if all(got[0] != r[0] and got[1] != r[1] for r in recent[-memory:]):
            break
    recent.append(got)
    return draw


def _kerb(stamper: _Stamper, table: StyleTable, style: dict, blk: dict, f, rng: np.random.Generator) -> None:
    slots = style.get("slots", {})
    _uses_along(stamper, table, blk.get("kerb", []), f, -f.half, f.half, PAVEMENT, slots, 0.1, rng)
    stamper.box((f.half, PAVEMENT / 2, 0.06), f.point(0.0, PAVEMENT / 2, 0.06), f.yaw,
           stamper.material(style["pavement"], int(rng.integers(1 << 20)), (f.half / 2, PAVEMENT / 2)))


def _open_block(stamper: _Stamper, table: StyleTable, style: dict, blk: dict, cx: float, cy: float, b: float, fronts,
                rng: np.random.Generator) -> None:
    slots = style.get("slots", {})
    tint_amount = float(style.get("tint", 0.15))
    stamper.box((b, b, 0.03), (cx, cy, 0.03), 0.0, stamper.material(blk["ground"], int(rng.integers(1 << 20)), (b / 3, b / 3)))
    centre = blk.get("centre", [])
    if centre:
        use = centre[int(rng.integers(len(centre)))]
        stamper.stamp(table.modules[use["module"]], (cx, cy, 0.0), float(rng.integers(4)) * math.pi / 2, slots)
    for use in blk.get("interior", []):
        e = float(use["every"])
        lo_s, hi_s = use.get("scale", (1.0, 1.0))
        for gx in np.arange(-b + 7.0, b - 6.0, e):
            for gy in np.arange(-b + 7.0, b - 6.0, e):
                if centre and math.hypot(gx, gy) < 8.0:
                    continue
                if rng.random() < float(use.get("p", 1.0)):
                    jx, jy = rng.uniform(-0.25 * e, 0.25 * e, 2)
                    stamper.stamp(table.modules[use["module"]], (cx + gx + jx, cy + gy + jy, 0.0),
                                  float(rng.integers(4)) * math.pi / 2, slots, scale=float(rng.uniform(lo_s, hi_s)),
                                  tint=_tint(rng, tint_amount))
    for f in fronts:
        _uses_along(stamper, table, blk.get("front", []), f, -f.half, f.half, 0.0, slots, tint_amount, rng)
        _kerb(stamper, table, style, blk, f, rng)


def build_scene(layout: TownLayout, config: WorldConfig, pool: dict[str, list[np.ndarray]], seed: int,
                table: StyleTable, coarse: int = 0) -> SceneSpec:
    """The geoms, textures and MJCF of a town layout (same :class:`SceneSpec` as the legacy scene).
    A city that needs more materials than MuJoCo allows is rebuilt (same draws) with texture
    repeats on a coarser grid (``coarse``; large cities such as the paper preset's repository)."""
    rng = np.random.default_rng([seed, 22])
    stamper = _Stamper(pool, rng, coarse)
    pitch, half_block, nodes = layout.pitch, layout.block / 2, layout.grid
    span = (nodes + 1) * pitch
    stamper.box((span, span, 40.0), ((nodes - 1) * pitch / 2, (nodes - 1) * pitch / 2, 0.0), 0.0,
                stamper.material("asphalt", 0, (0.25, 0.25), uniform=True), gtype="plane")
    # blocks no camera comes within sight of (the fog ends at view_distance) are left out
    cams = cKDTree(layout.positions[:, :2])
    reach = config.view_distance + layout.block * 0.75
    for i in range(-1, nodes):
        for j in range(-1, nodes):
            if not np.isfinite(cams.query(((i + 0.5) * pitch, (j + 0.5) * pitch), distance_upper_bound=reach)[0]):
                continue
            style_name, bi = layout.block_types[int(layout.themes[i + 1, j + 1])]
            style = table.styles[style_name]
            blk = style["blocks"][bi]
            cx, cy = (i + 0.5) * pitch, (j + 0.5) * pitch
            fronts = frontages(cx, cy, half_block)
            if "road" in style:  # the carriageway around the block, to the streets' centre lines
                stamper.box((pitch / 2, pitch / 2, 0.004), (cx, cy, 0.004), 0.0,
                            stamper.material(style["road"], 0, (pitch / 8, pitch / 8)))
            if blk["type"] == "street":
                _street_block(stamper, table, style, blk, fronts, rng)
            else:
                _open_block(stamper, table, style, blk, cx, cy, half_block, fronts, rng)
    marking = stamper.material("marking", 0)
    length = (nodes - 1) * pitch
    for line in range(nodes):  # centre lines spanning the city
        stamper.box((length / 2, 0.08, 0.005), (length / 2, line * pitch, 0.012), 0.0, marking, radius=math.inf)
        stamper.box((length / 2, 0.08, 0.005), (line * pitch, length / 2, 0.012), math.pi / 2, marking, radius=math.inf)
    if len(stamper.materials) > MAX_MATERIALS and coarse < 3:
        return build_scene(layout, config, pool, seed, table, coarse=coarse + 1)
    if len(stamper.textures) > MAX_TEXTURES - 2 or len(stamper.materials) > MAX_MATERIALS:
        raise RuntimeError(f"scene needs {len(stamper.textures)} textures / {len(stamper.materials)} materials; "
                           f"MuJoCo allows {MAX_TEXTURES}")
    types, size, pos, mats, names, rgba, mask, given = stamper.arrays()
    radii = np.where(np.isnan(given), _radii(types, size), given)
    radii[types == GEOM_TYPES["plane"]] = math.inf
    yaw = np.arctan2(mats[:, 1, 0], mats[:, 0, 0])
    spec = SceneSpec(xml="", textures=stamper.textures, geom_type=types, geom_size=size, geom_pos=pos, geom_yaw=yaw,
                     geom_material=names, geom_rgba=rgba, radii=radii, extent=float(span), geom_mat=mats, geom_passmask=mask)
    spec.xml = model_xml(stamper.textures, stamper.materials, len(types), config, layout, float(span))
    return spec
