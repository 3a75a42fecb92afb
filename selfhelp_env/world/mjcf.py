"""What every city scene shares: the compiled-scene record (:class:`SceneSpec`), block frontages,
the sky and the MJCF of the model (:func:`model_xml`).

Textures are declared in MJCF as ``builtin="flat"`` of the right size and their pixels are
written into ``model.tex_data`` after compilation (no PNG decoding). Every facade-like surface
is a box whose local ``-y`` face looks at the street: MuJoCo maps 2-D textures unmirrored on that
face with the texture's first row at the top and its first column on the viewer's left.
Materials are ``(texture, texrepeat)`` pairs made on demand; instance variety comes from the
geom ``rgba`` tint (which modulates the texture). The city's geoms are placeholders in the MJCF,
written into the model arrays after compilation (:func:`selfhelp_env.world.render.compile_model`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from selfhelp_env.world.config import WorldConfig
from selfhelp_env.world.grid import Layout

PAVEMENT = 3.2
MAX_TEXTURES = 1000
MAX_MATERIALS = 1000
GEOM_TYPES = {"plane": 0, "sphere": 2, "ellipsoid": 4, "cylinder": 5, "box": 6}  # mjtGeom

@dataclass
class SceneSpec:
    """Everything needed to compile the model and cull its geoms."""

    xml: str              # assets, light, camera, sky backdrop and ``len(radii)`` placeholder geoms
    textures: list[tuple[str, np.ndarray, bool]]  # (name, image, is_cube) in texture id order
    geom_type: np.ndarray  # (G,) mjtGeom of the city geoms (model geoms 1..G; geom 0 is the backdrop)
    geom_size: np.ndarray  # (G, 3)
    geom_pos: np.ndarray   # (G, 3) centres
    geom_yaw: np.ndarray   # (G,)
    geom_material: list[str]
    geom_rgba: np.ndarray  # (G, 4)
    radii: np.ndarray      # (G,) bounding radii (inf: never culled)
    extent: float
    geom_mat: np.ndarray | None = None       # (G, 3, 3) full orientations (None: a yaw about z only)
    geom_passmask: np.ndarray | None = None  # (G,) bit p set: drawn on pass p % 8 (None: always drawn)


# --------------------------------------------------------------------------- block frontages
class Frontage:
    """A block side: ``origin`` at its midpoint on the frontage line, ``n`` outward (to the street),
    ``t`` along it to the viewer's right when looking at it from the street, ``half`` its half length."""

    def __init__(self, origin, n, half: float):
        self.o = np.asarray(origin, np.float64)
        self.n = np.asarray(n, np.float64)
        self.t = np.array([-self.n[1], self.n[0]])  # cross(-n, z): right when facing -n
        self.half = half
        self.yaw = math.atan2(self.t[1], self.t[0])

    def point(self, along: float, out: float, z: float) -> tuple[float, float, float]:
        p = self.o + self.t * along + self.n * out
        return (float(p[0]), float(p[1]), float(z))


def frontages(cx: float, cy: float, b: float) -> list[Frontage]:
    """South, north (own the corners), west and east (inset by the building depth)."""
    return [
        Frontage((cx, cy - b), (0, -1), b),
        Frontage((cx, cy + b), (0, 1), b),
        Frontage((cx - b, cy), (-1, 0), b),
        Frontage((cx + b, cy), (1, 0), b),
    ]


# --------------------------------------------------------------------------- the model
SKY = (0.78, 0.83, 0.89)  # fog and sky colour


def backdrop_distance(config: WorldConfig) -> float:
    """Distance of the sky backdrop (a camera-facing emissive box, cheaper than a skybox)."""
    return config.view_distance + 15.0

def _placeholders(n: int, base: int = 24) -> str:
    """MJCF for ``n`` placeholder box geoms as nested ``<replicate>`` blocks (one per base-``base``
    digit of ``n``): compiling 50,000 explicit or flat-replicated geoms takes minutes, nested
    replicates seconds. The city's geoms are written into the model arrays after compilation."""
    parts, k = [], 0
    while n:
        d = n % base
        if d:
            x = '<geom type="box" size="1 1 1"/>'
            for _ in range(k):
                x = f'<replicate count="{base}" offset="0 0 0">{x}</replicate>'
            parts.append(f'<replicate count="{d}" offset="0 0 0">{x}</replicate>' if d > 1 else x)
        n //= base
        k += 1
    return "".join(parts)


def model_xml(textures: list[tuple[str, np.ndarray, bool]], materials: dict[tuple, str], n_geoms: int,
              config: WorldConfig, layout: Layout, extent: float) -> str:
    """The MJCF of a city: ``textures`` ``(name, image, is_cube)`` declared flat at their sizes
    (pixels are written after compilation), ``materials`` ``{(texture, rx, ry, specular,
    uniform): name}``, the sun, the camera, the sky backdrop and ``n_geoms`` placeholder geoms."""
    texs = []
    for name, img, cube in textures:
        h, w = img.shape[:2]
        if cube:
            texs.append(f'<texture name="{name}" type="cube" builtin="flat" width="{w}" height="{h}" rgb1="1 1 1"/>')
        else:
            texs.append(f'<texture name="{name}" type="2d" builtin="flat" width="{w}" height="{h}" rgb1="1 1 1"/>')
    mats = []
    for (tname, rx, ry, spec, uniform), mname in materials.items():
        mats.append(f'<material name="{mname}" texture="{tname}" texrepeat="{rx:.4g} {ry:.4g}" '
                    f'texuniform="{"true" if uniform else "false"}" specular="{spec:.2f}" shininess="0.3" reflectance="0"/>')
    vd = config.view_distance
    E = extent
    bd_dist = backdrop_distance(config)
    half_h = math.atan(math.tan(math.radians(config.fovy) / 2) * config.width / config.height)
    bw = bd_dist * math.tan(half_h) * 1.4 + 2.0
    bh = bd_dist * math.tan(math.radians(config.fovy) / 2) * 1.4 + 2.0
    centre = ((layout.grid - 1) * layout.pitch / 2, (layout.grid - 1) * layout.pitch / 2, 5.0)
    return f"""<mujoco model="selfhelp-{layout.name}">
  <compiler angle="radian"/>
  <option timestep="0.01"/>
  <statistic extent="{E:.3f}" center="{centre[0]:.2f} {centre[1]:.2f} {centre[2]:.2f}"/>
  <visual>
    <global offwidth="{max(config.width, 64)}" offheight="{max(config.height, 48)}" fovy="{config.fovy}"/>
    <quality shadowsize="0" offsamples="0" numslices="12" numstacks="8"/>
    <map znear="{0.15 / E:.6f}" zfar="{(vd + 40.0) / E:.6f}" fogstart="{0.55 * vd / E:.6f}" fogend="{1.0 * vd / E:.6f}"/>
    <rgba fog="{SKY[0]} {SKY[1]} {SKY[2]} 1" haze="{SKY[0]} {SKY[1]} {SKY[2]} 1"/>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.2 0.2 0.2" specular="0 0 0"/>
  </visual>
  <asset>
    {chr(10).join("    " + t for t in texs)}
    {chr(10).join("    " + m for m in mats)}
    <material name="sky" rgba="{SKY[0]} {SKY[1]} {SKY[2]} 1" emission="1" specular="0"/>
  </asset>
  <default><geom contype="0" conaffinity="0" group="0"/></default>
  <worldbody>
    <light name="sun" directional="true" castshadow="false" pos="0 0 100" dir="0.3 0.4 -0.8" diffuse="0.8 0.8 0.8" ambient="0.3 0.3 0.3" specular="0.1 0.1 0.1"/>
    <camera name="eye" pos="0 0 1.6" fovy="{config.fovy}"/>
    <geom name="backdrop" type="box" size="{bw:.2f} 0.05 {bh:.2f}" pos="0 0 -50" material="sky"/>
    {_placeholders(n_geoms)}
  </worldbody>
</mujoco>
"""
