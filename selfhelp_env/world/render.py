"""Off-screen MuJoCo rendering of a compiled city from a side-facing camera, with distance and
view-cone culling by geom groups, per-image light, and a guard against rendering after ``fork``.

MuJoCo draws every enabled geom (it has no frustum culling); far geoms are hidden by moving them
to a disabled geom group before each frame (``model.geom_group`` is read by ``mjv_updateScene``).
The camera pose is written straight into ``data.cam_xpos`` / ``data.cam_xmat``: no ``mj_forward``
is needed per frame.
"""

from __future__ import annotations

import logging
import math
import os

from selfhelp_env import _gl

_gl.configure()  # the GL backend, before mujoco is imported

import mujoco  # noqa: E402
import numpy as np

from selfhelp_env.world.config import WorldConfig
from selfhelp_env.world.grid import LIGHT_NAMES, LIGHTS
from selfhelp_env.world.mjcf import SceneSpec, backdrop_distance

log = logging.getLogger(__name__)

VISIBLE_GROUP = 0
HIDDEN_GROUP = 5

def check_gl_process() -> None:
    """Raise ``RuntimeError`` if this process is a forked child of a process that had created a GL
    context (rendering here would hang Mesa llvmpipe/EGL forever); see :mod:`selfhelp_env._gl`."""
    _gl.check_fork()


def compile_model(spec: SceneSpec) -> mujoco.MjModel:
    """Compile the MJCF (assets and placeholder geoms), write the city's geoms into the model
    arrays (type, size, pose, material, tint: no XML parsing per geom) and the procedural texture
    pixels into ``model.tex_data``."""
    model = mujoco.MjModel.from_xml_string(spec.xml)
    n = len(spec.radii)
    if model.ngeom != n + 1:
        raise RuntimeError(f"model has {model.ngeom} geoms, the scene {n} + backdrop")
    sl = slice(1, n + 1)
    model.geom_type[sl] = spec.geom_type
    model.geom_size[sl] = spec.geom_size
    model.geom_pos[sl] = spec.geom_pos
    if spec.geom_mat is None:
        half = spec.geom_yaw / 2
        model.geom_quat[sl] = np.stack([np.cos(half), np.zeros_like(half), np.zeros_like(half), np.sin(half)], 1)
    else:
        quat = np.empty((n, 4))
        flat = np.ascontiguousarray(spec.geom_mat.reshape(n, 9))
        for k in range(n):
            mujoco.mju_mat2Quat(quat[k], flat[k])
        model.geom_quat[sl] = quat
    names = {}
    for name in set(spec.geom_material):
        names[name] = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_MATERIAL, name) if name else -1
    model.geom_matid[sl] = np.array([names[m] for m in spec.geom_material], np.int32)
    model.geom_rgba[sl] = spec.geom_rgba
    model.geom_rbound[sl] = np.where(np.isfinite(spec.radii), spec.radii, 0.0)
    model.geom_dataid[sl] = -1
    for name, img, cube in spec.textures:
        tid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TEXTURE, name)
        w, h, c = int(model.tex_width[tid]), int(model.tex_height[tid]), int(model.tex_nchannel[tid])
        adr = int(model.tex_adr[tid])
        if cube:
            face = img[: img.shape[1]] if img.shape[0] >= img.shape[1] else img
            data = np.tile(face[:w, :w], (h // w, 1, 1))
        else:
            data = img
        if data.shape[:2] != (h, w) or c != 3:
            raise RuntimeError(f"texture {name}: model has {w}x{h}x{c}, data {data.shape}")
        model.tex_data[adr:adr + w * h * 3] = np.ascontiguousarray(data, np.uint8).reshape(-1)
    return model


def camera_matrix(heading: float) -> np.ndarray:
    """Camera frame (x right, y up, z backwards) of a level camera looking along ``heading``."""
    f = np.array([math.cos(heading), math.sin(heading), 0.0])
    up = np.array([0.0, 0.0, 1.0])
    right = np.cross(f, up)
    return np.stack([right, up, -f], 1)


class CityRenderer:
    """Renders one compiled city. ``cull=False`` draws everything (the bare reference)."""

    def __init__(self, spec: SceneSpec, config: WorldConfig, model: mujoco.MjModel | None = None) -> None:
        self.config = config
        self.spec = spec
        self.model = model if model is not None else compile_model(spec)
        self.data = mujoco.MjData(self.model)
        mujoco.mj_kinematics(self.model, self.data)
        # the city's geoms are static world geoms: write their global poses once
        n = len(spec.radii)
        self.data.geom_xpos[1:n + 1] = spec.geom_pos
        if spec.geom_mat is None:
            c, s_ = np.cos(spec.geom_yaw), np.sin(spec.geom_yaw)
            z, o = np.zeros(n), np.ones(n)
            self.data.geom_xmat[1:n + 1] = np.stack([c, -s_, z, s_, c, z, z, z, o], 1)
        else:
            self.data.geom_xmat[1:n + 1] = spec.geom_mat.reshape(n, 9)
        # pass masks: geoms drawn only on some passes (parked cars); index 0 is the backdrop
        mask = np.full(n + 1, 0xFF, np.int64)
        if spec.geom_passmask is not None:
            mask[1:] = spec.geom_passmask
        self._passmask = mask
        self._varies = spec.geom_passmask is not None and bool(np.any(mask != 0xFF))
        self.cam_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, "eye")
        check_gl_process()
        try:
            self.renderer = mujoco.Renderer(self.model, config.height, config.width, max_geom=self.model.ngeom + 64)
        except mujoco.FatalError as exc:
            raise RuntimeError(
                f"could not create an off-screen OpenGL context ({exc}); MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}. "
                "Import selfhelp_env before mujoco (it sets MUJOCO_GL=egl), or set MUJOCO_GL=egl (or osmesa) "
                "in the environment.") from exc
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_FOG] = 1
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        self.opt_cull = mujoco.MjvOption()
        self.opt_cull.geomgroup[:] = 0
        self.opt_cull.geomgroup[VISIBLE_GROUP] = 1
        self.opt_all = mujoco.MjvOption()
        self.opt_all.geomgroup[:] = 1
        # geom centres from the model (world frame) and bounding radii of the spec
        self.backdrop = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, "backdrop")
        if self.model.ngeom != len(spec.radii) + 1 or self.backdrop != 0:
            raise RuntimeError("scene spec and model disagree on the geoms")
        self.centres = np.array(self.data.geom_xpos[:, :2])  # backdrop (0): radius inf, never culled
        self.radii = np.concatenate([[np.inf], np.asarray(spec.radii, np.float64)])
        self.backdrop_dist = backdrop_distance(config)
        self.always = ~np.isfinite(self.radii)
        self.radii = np.where(self.always, 0.0, self.radii)
        half_h = math.atan(math.tan(math.radians(config.fovy) / 2) * config.width / config.height)
        self.tan_half = math.tan(min(half_h + math.radians(4.0), math.radians(85.0)))
        self.last_visible = self.model.ngeom

    def close(self) -> None:
        if getattr(self, "renderer", None) is not None:
            self.renderer.close()
            self.renderer = None

    def __enter__(self) -> CityRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def set_light(self, light: int, jitter: float) -> None:
        (az, el), diffuse, ambient, head = LIGHTS[LIGHT_NAMES[int(light)]]
        az, el = math.radians(az + 8.0 * jitter), math.radians(el + 3.0 * jitter)
        scale = 1.0 + 0.05 * jitter
        d = -np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
        self.data.light_xdir[0] = d
        self.model.light_diffuse[0] = np.asarray(diffuse) * scale
        self.model.light_ambient[0] = ambient
        self.model.vis.headlight.diffuse[:] = head
        self.model.vis.headlight.ambient[:] = 0.5 * head

    def _build_index(self, cell: float = 32.0) -> None:
        """A coarse grid over geom centres, so a frame tests only the geoms of nearby cells.
        Geoms with a radius above ``cell`` (and never-culled ones) are tested every frame."""
        self._cell = cell
        big = (self.radii > cell) | self.always
        self._big = np.flatnonzero(big)
        small = np.flatnonzero(~big)
        ij = np.floor(self.centres[small] / cell).astype(np.int64)
        self._ij0 = ij.min(0) if len(ij) else np.zeros(2, np.int64)
        ij -= self._ij0
        self._shape = (ij.max(0) + 1) if len(ij) else np.ones(2, np.int64)
        key = ij[:, 0] * self._shape[1] + ij[:, 1]
        order = np.argsort(key, kind="stable")
        self._sorted = small[order]
        self._starts = np.searchsorted(key[order], np.arange(self._shape[0] * self._shape[1] + 1))
        self._visible = np.arange(self.model.ngeom)  # geoms currently in the visible group
        self.model.geom_group[:] = VISIBLE_GROUP

    def reset_culling(self) -> None:
        """Forget the culling state: every geom visible again (e.g. after editing ``geom_group``)."""
        self.model.geom_group[:] = VISIBLE_GROUP
        self._visible = np.arange(self.model.ngeom)

    def _candidates(self, position) -> np.ndarray:
        reach = self.config.view_distance + self._cell
        lo = np.floor((np.asarray(position[:2]) - reach) / self._cell).astype(np.int64) - self._ij0
        hi = np.floor((np.asarray(position[:2]) + reach) / self._cell).astype(np.int64) - self._ij0
        lo = np.maximum(lo, 0)
        hi = np.minimum(hi, self._shape - 1)
        parts = [self._big]
        for i in range(int(lo[0]), int(hi[0]) + 1):  # a few rows of cells
            a = self._starts[i * self._shape[1] + lo[1]]
            b = self._starts[i * self._shape[1] + hi[1] + 1]
            parts.append(self._sorted[a:b])
        return np.concatenate(parts)

    def cull(self, position: np.ndarray, heading: float, occluder: float = math.inf, variant: int = 0) -> int:
        """Hide geoms outside the view distance, behind or beside the camera, or wholly behind an
        occluding facade ``occluder`` metres ahead; returns the number of visible geoms. Only the
        geoms near the camera are tested, and only group changes are written to the model (call
        :meth:`reset_culling` after writing ``model.geom_group`` yourself)."""
        if not hasattr(self, "_sorted"):
            self._build_index()
        cand = self._candidates(position)
        f = np.array([math.cos(heading), math.sin(heading)])
        rel = self.centres[cand] - np.asarray(position[:2])
        fwd = rel @ f
        lat = np.abs(rel[:, 0] * f[1] - rel[:, 1] * f[0])
        r = self.radii[cand]
        dist2 = fwd * fwd + lat * lat
        reach = self.config.view_distance + r
        vis = (dist2 < reach * reach) & (fwd > -r) & (lat < (fwd + r) * self.tan_half + r) & (fwd - r < occluder)
        vis |= self.always[cand]
        if self._varies:
            vis &= ((self._passmask[cand] >> (int(variant) % 8)) & 1).astype(bool)
        now = cand[vis]
        groups = self.model.geom_group
        groups[self._visible] = HIDDEN_GROUP
        groups[now] = VISIBLE_GROUP
        self._visible = now
        self.last_visible = int(len(now))
        return self.last_visible

    def place_camera(self, position, heading: float) -> None:
        """Write the camera pose (and the sky backdrop in front of it) into ``data``."""
        mat = camera_matrix(heading)
        self.data.cam_xpos[self.cam_id] = position
        self.data.cam_xmat[self.cam_id] = mat.reshape(-1)
        f = np.array([math.cos(heading), math.sin(heading), 0.0])
        self.data.geom_xpos[self.backdrop] = np.asarray(position) + f * self.backdrop_dist
        # box frame: x right, y along the view, z up
        self.data.geom_xmat[self.backdrop] = np.stack([mat[:, 0], f, mat[:, 1]], 1).reshape(-1)

    def render(self, position, heading: float, light: int = 0, jitter: float = 0.0, cull: bool = True,
               occluder: float = math.inf, variant: int = 0) -> np.ndarray:
        """One RGB image (H, W, 3) uint8 from a camera at ``position`` looking along ``heading``;
        ``variant`` (the pass) selects the geoms of that pass (parked cars differ between passes)."""
        if self.renderer is None:
            raise RuntimeError("renderer is closed")
        check_gl_process()
        self.set_light(light, jitter)
        self.place_camera(position, heading)
        if cull:
            self.cull(np.asarray(position), heading, occluder, variant)
            opt = self.opt_cull
        else:
            opt = self.opt_all
        self.renderer.update_scene(self.data, camera=self.cam_id, scene_option=opt)
        return self.renderer.render()
