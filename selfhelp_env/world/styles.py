"""Town styles as data: the style table (``assets/styles.json``) and its MJCF module templates
(``assets/modules/<name>.xml``), loaded with MuJoCo's own model-editing API.

A *module* is a small MJCF model (a lamp post, a hedge, a gable roof, a bay window, a container
stack...). :func:`load_module` parses it with :class:`mujoco.MjSpec`, compiles it (so MJCF
defaults, ``euler``/``axisangle`` orientations, nested bodies and frames are resolved by MuJoCo
itself) and keeps its geoms as arrays in the module's own frame: ``x`` along the frontage (to the
viewer's right), ``y`` away from the street, ``z`` up. Material names are texture kinds of the
table's ``textures`` section; a name ``slot_<s>`` is resolved per style through the style's
``slots`` (``slot_facade``/``slot_ground`` default to the building's own textures).

The world stamps a module into the city by transforming these arrays (a rigid frame, an optional
stretch along ``x``, a uniform scale) into the scene's geom arrays: the same result as
``MjsFrame.attach_body`` of a fresh copy per instance (which moves the child body out of its spec,
so each attach needs its own parse, about 1.6 ms), at a few microseconds per instance, which keeps
the paper-scale city compiling in seconds (see :mod:`selfhelp_env.world.mjcf`, placeholders).

A new style is new asset files: a ``styles`` entry (and, if wanted, new modules and texture
kinds made by the generators of :data:`selfhelp_env.world.textures.GENERATORS`); no Python edits.
Point ``WorldConfig.style_table`` at another table to use it.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.resources
import json
import logging
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

log = logging.getLogger(__name__)

ASSETS_ENV = "SELFHELP_ASSETS"
BLOCK_TYPES = ("street", "open")
SLOT_PREFIX = "slot_"
GEOM_TYPES = {2: "sphere", 4: "ellipsoid", 5: "cylinder", 6: "box"}  # mjtGeom values a module may use


def assets_dir() -> Path:
    """The assets directory: ``$SELFHELP_ASSETS``; else the package data of an installed wheel
    (``selfhelp_env/assets/``, the source's top-level ``assets/`` mapped by ``pyproject.toml``);
    else ``assets/`` of the source checkout the package is imported from (also an editable install)."""
    env = os.environ.get(ASSETS_ENV)
    if env:
        return Path(env)
    packaged = Path(str(importlib.resources.files("selfhelp_env") / "assets"))
    return packaged if packaged.is_dir() else Path(__file__).resolve().parents[2] / "assets"


#: The default style table of each layout that reads one (world v3's district kinds, world v2's styles).
DEFAULT_TABLES = {"journeys": "districts.json", "towns": "styles.json"}


def default_table_path(layout: str = "towns") -> Path:
    """The packaged style table of ``layout`` (``"journeys"``: the district kinds; ``"towns"``: the styles)."""
    return assets_dir() / DEFAULT_TABLES[layout]


@dataclass(frozen=True)
class Module:
    """A module template's geoms in its own frame (see the module docstring)."""

    name: str
    type: np.ndarray      # (K,) mjtGeom
    size: np.ndarray      # (K, 3)
    pos: np.ndarray       # (K, 3)
    mat: np.ndarray       # (K, 3, 3) orientation (columns: the geom's axes in the module frame)
    rgba: np.ndarray      # (K, 4)
    material: tuple[str, ...]
    texrepeat: tuple[tuple[float, float], ...]

    def __len__(self) -> int:
        return int(len(self.type))


def load_module(path: str | Path) -> Module:
    """Parse and compile one MJCF module with :class:`mujoco.MjSpec`; ``ValueError`` naming the
    file if it cannot be read or uses what the world cannot draw (meshes, planes, no geoms)."""
    from selfhelp_env import _gl

    _gl.configure()
    import mujoco

    path = Path(path)
    try:
        spec = mujoco.MjSpec.from_file(str(path))
        model = spec.compile()
    except Exception as exc:  # mujoco raises ValueError / FatalError with the parser's message
        raise ValueError(f"module {path}: MuJoCo could not load it: {exc}") from exc
    if model.ngeom == 0:
        raise ValueError(f"module {path}: it has no geoms")
    bad = sorted({int(t) for t in model.geom_type} - set(GEOM_TYPES))
    if bad:
        raise ValueError(f"module {path}: geom types {bad} are not drawable here; allowed: {sorted(GEOM_TYPES.values())}")
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    materials, repeats = [], []
    for g in range(model.ngeom):
        mid = int(model.geom_matid[g])
        if mid < 0:
            raise ValueError(f"module {path}: geom {g} has no material (a material names a texture kind)")
        materials.append(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_MATERIAL, mid))
        repeats.append((float(model.mat_texrepeat[mid][0]), float(model.mat_texrepeat[mid][1])))
    rgba = np.array(model.geom_rgba, np.float64)
    default = np.all(np.isclose(rgba, [0.5, 0.5, 0.5, 1.0]), axis=1)  # MuJoCo's default geom colour: no tint
    rgba[default] = 1.0
    return Module(name=path.stem, type=np.array(model.geom_type, np.int32), size=np.array(model.geom_size, np.float64),
                  pos=np.array(data.geom_xpos, np.float64), mat=np.array(data.geom_xmat, np.float64).reshape(-1, 3, 3),
                  rgba=rgba, material=tuple(materials), texrepeat=tuple(repeats))


@dataclass(frozen=True)
class StyleTable:
    """A validated style table and its modules."""

    path: Path
    textures: dict[str, dict[str, Any]]
    styles: dict[str, dict[str, Any]]
    repository_weights: dict[str, float]
    college_weights: dict[str, float]
    route_schedule: tuple[str, ...]
    modules: dict[str, Module]
    digest: str  # content hash of the table and every module it uses (part of the world's cache key)
    families: dict[str, str] = field(default_factory=dict)  # style -> its family (default: itself)
    unseen: tuple[str, ...] = ()  # district kinds only journeys of the unseen split visit

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.styles)

    def family(self, style: str) -> str:
        """The family of a style (a district kind's parent style; a style without one is its own)."""
        return self.families.get(style, style)

    @property
    def familiar(self) -> tuple[str, ...]:
        """The styles that journeys of the training and held-out splits visit (all but ``unseen``)."""
        return tuple(s for s in self.styles if s not in self.unseen)

    def recipes(self, style_names) -> tuple[tuple[str, str, int, str], ...]:
        """Texture recipes ``(kind, generator, count, params_json)`` of every kind the styles use."""
        kinds = {"asphalt", "marking"}
        for s in style_names:
            kinds |= _style_kinds(self.styles[s], self.modules)
        if {"car_body", "car_cabin"} & kinds:
            kinds = (kinds - {"car_body", "car_cabin"}) | {"car_side"}
        return tuple((k, self.textures[k]["generator"], int(self.textures[k]["count"]),
                      json.dumps(self.textures[k].get("params", {}), sort_keys=True)) for k in sorted(kinds))

    def check_styles(self, arg: str, names) -> tuple[str, ...]:
        names = tuple(names)
        bad = [n for n in names if n not in self.styles]
        if bad:
            raise ValueError(f"{arg}={names!r}: unknown style(s) {bad}; allowed: {', '.join(self.styles)}")
        return names


def _uses(block: dict[str, Any]) -> list[dict[str, Any]]:
    out = []
    for key in ("roof", "facade_modules", "front", "kerb", "interior", "centre"):
        out.extend(block.get(key, []))
    return out


def _style_kinds(style: dict[str, Any], modules: dict[str, Module]) -> set[str]:
    kinds = {style["pavement"]} | set(style.get("slots", {}).values()) | ({style["road"]} if "road" in style else set())
    for block in style["blocks"]:
        if block["type"] == "street":
            kinds |= set(block["facade"]) | set(block["ground"])
        else:
            kinds.add(block["ground"])
        for use in _uses(block):
            for m in modules[use["module"]].material:
                if not m.startswith(SLOT_PREFIX):
                    kinds.add(m)
    return kinds


def _fail(path: Path, where: str, msg: str) -> None:
    raise ValueError(f"style table {path}: {where}: {msg}")


def _range(path, where, v, lo=0.0) -> tuple[float, float]:
    if not (isinstance(v, (list, tuple)) and len(v) == 2 and all(isinstance(x, (int, float)) for x in v) and lo <= v[0] <= v[1]):
        _fail(path, where, f"{v!r} must be a pair [lo, hi] with {lo} <= lo <= hi")
    return float(v[0]), float(v[1])


def _validate(path: Path, raw: dict[str, Any], modules: dict[str, Module]) -> None:
    from selfhelp_env.world.textures import GENERATORS

    for kind, rec in raw["textures"].items():
        if rec.get("generator") not in GENERATORS:
            _fail(path, f"textures.{kind}", f"generator {rec.get('generator')!r} is not one of {', '.join(sorted(GENERATORS))}")
        if not (isinstance(rec.get("count"), int) and rec["count"] >= 1):
            _fail(path, f"textures.{kind}", f"count {rec.get('count')!r} must be an integer >= 1")
    if not raw["styles"]:
        _fail(path, "styles", "no styles")
    known = set(raw["textures"]) | {"car_body", "car_cabin"}
    for name, style in raw["styles"].items():
        where = f"styles.{name}"
        for key in ("pavement", "blocks"):
            if key not in style:
                _fail(path, where, f"missing {key!r}")
        if not style["blocks"] or abs(sum(b.get("p", 0) for b in style["blocks"]) - 1.0) > 1e-6:
            _fail(path, where, "block probabilities p must sum to 1")
        for k, block in enumerate(style["blocks"]):
            bw = f"{where}.blocks[{k}]"
            if block.get("type") not in BLOCK_TYPES:
                _fail(path, bw, f"type {block.get('type')!r} is not one of {BLOCK_TYPES}")
            if block["type"] == "street":
                for key in ("storeys", "bays", "gap", "setback"):
                    _range(path, f"{bw}.{key}", block.get(key), 1.0 if key in ("storeys", "bays") else 0.0)
                if not block.get("facade") or not block.get("ground"):
                    _fail(path, bw, "a street block needs 'facade' and 'ground' texture kinds")
            for use in _uses(block):
                if use.get("module") not in modules:
                    _fail(path, bw, f"module {use.get('module')!r} is not in {path.parent / 'modules'}")
                if "scale" in use:
                    _range(path, f"{bw}.{use['module']}.scale", use["scale"], 0.05)
                for key in ("every", "repeat"):
                    if key in use and not (isinstance(use[key], (int, float)) and use[key] > 0.2):
                        _fail(path, f"{bw}.{use['module']}", f"{key}={use[key]!r} must be a number of metres > 0.2")
        slots = style.get("slots", {})
        for kind in _style_kinds(style, modules):
            if kind not in known:
                _fail(path, where, f"texture kind {kind!r} is not in 'textures'")
        for use in (u for b in style["blocks"] for u in _uses(b)):
            for m in modules[use["module"]].material:
                slot = m[len(SLOT_PREFIX):] if m.startswith(SLOT_PREFIX) else None
                if slot is not None and slot not in slots and slot not in ("facade", "ground"):
                    _fail(path, where, f"module {use['module']!r} uses {m!r} but the style has no slots.{slot}")
    for key in ("repository_weights", "college_weights"):
        for s, w in raw[key].items():
            if s not in raw["styles"] or not (isinstance(w, (int, float)) and w >= 0):
                _fail(path, f"{key}.{s}", f"must name a style with a weight >= 0, got {w!r}")
        if sum(raw[key].values()) <= 0:
            _fail(path, key, "weights must not all be 0")
    for s in raw["route_schedule"]:
        if s not in raw["styles"]:
            _fail(path, "route_schedule", f"unknown style {s!r}")
    for name, style in raw["styles"].items():
        if "family" in style and not (isinstance(style["family"], str) and style["family"]):
            _fail(path, f"styles.{name}.family", f"{style['family']!r} must be a non-empty string")
    unseen = raw.get("unseen", [])
    if not isinstance(unseen, list) or any(u not in raw["styles"] for u in unseen):
        _fail(path, "unseen", f"{unseen!r} must be a list of style names")
    if unseen and len(set(unseen)) == len(raw["styles"]):
        _fail(path, "unseen", "at least one style must stay familiar (visited by training journeys)")


def load_table(path: str | Path | None = None, layout: str = "towns") -> StyleTable:
    """The style table at ``path`` (default: ``layout``'s packaged table, :data:`DEFAULT_TABLES`),
    validated, with its modules loaded from ``modules/`` next to it. Memoised per (path, content)."""
    path = Path(path) if path else default_table_path(layout)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ValueError(f"style_table={str(path)!r}: cannot read it ({exc.strerror or exc})") from exc
    return _load_table(str(path), hashlib.sha256(text.encode()).hexdigest())


@functools.lru_cache(maxsize=8)
def _load_table(path_s: str, text_hash: str) -> StyleTable:
    path = Path(path_s)
    try:
        raw = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"style table {path}: not valid JSON ({exc})") from exc
    for key in ("textures", "styles", "repository_weights", "college_weights", "route_schedule"):
        if key not in raw:
            _fail(path, "top level", f"missing {key!r}")
    names = sorted({u["module"] for s in raw["styles"].values() for b in s.get("blocks", []) for u in _uses(b)
                    if isinstance(u, dict) and "module" in u})
    moddir = path.parent / "modules"
    modules, digest = {}, hashlib.sha256(text_hash.encode())
    for n in names:
        f = moddir / f"{n}.xml"
        if not f.is_file():
            _fail(path, "modules", f"module {n!r} has no file {f}")
        modules[n] = load_module(f)
        digest.update(n.encode() + f.read_bytes())
    _validate(path, raw, modules)
    return StyleTable(path=path, textures=raw["textures"], styles=raw["styles"],
                      repository_weights={k: float(v) for k, v in raw["repository_weights"].items()},
                      college_weights={k: float(v) for k, v in raw["college_weights"].items()},
                      route_schedule=tuple(raw["route_schedule"]), modules=modules, digest=digest.hexdigest()[:16],
                      families={k: str(v["family"]) for k, v in raw["styles"].items() if "family" in v},
                      unseen=tuple(raw.get("unseen", [])))


def rot_z(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
