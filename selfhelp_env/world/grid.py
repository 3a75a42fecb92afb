"""The street grid every layout shares: a grid of blocks separated by streets, camera slots along
the streets, drives along directed street edges, view rays, lights and the layout record.

Coordinates: street junctions (nodes) at ``(i * P, j * P)`` for ``i, j in 0..G-1`` with pitch
``P = block + street_width``; block ``(i, j)`` for ``i, j in -1..G-1`` is the square of side
``block`` centred at ``((i + 0.5) P, (j + 0.5) P)`` (an outer ring of blocks lines the outer
streets). The camera drives a lane ``LANE`` metres left of a street's centre line and looks left
(perpendicular to the motion), so it sees the frontage of the block on its left.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from selfhelp_env.world.config import STRICT_HEADING_DEG, WorldConfig
from selfhelp_env.world.groundtruth import pose_pairs

LANE = 0.0  # camera lane offset left of the street centre line (m)
STREET_THEMES = ("brick", "modern", "plaster", "shops")

# light conditions: (sun azimuth deg, sun elevation deg, diffuse rgb, ambient rgb, headlight)
LIGHTS = {
    "day": ((35.0, 55.0), (0.80, 0.78, 0.74), (0.36, 0.36, 0.38), 0.22),
    "evening": ((250.0, 14.0), (0.72, 0.50, 0.30), (0.30, 0.27, 0.30), 0.18),
    "overcast": ((120.0, 70.0), (0.38, 0.40, 0.44), (0.42, 0.43, 0.46), 0.20),
}
LIGHT_NAMES = tuple(LIGHTS)


@dataclass
class Layout:
    """A city: grid size, block codes and the camera poses of one world's images."""

    name: str
    grid: int                    # G nodes per side
    pitch: float                 # P
    block: float
    street_width: float
    themes: np.ndarray           # (G+1, G+1) int block code (the layout's kinds), block (i, j) at [i+1, j+1]
    positions: np.ndarray        # (N, 3)
    headings: np.ndarray         # (N,) view yaw
    passes: np.ndarray           # (N,)
    sections: np.ndarray         # (N,)
    image_themes: np.ndarray     # (N,) int block code of the block each image sees
    light: np.ndarray            # (N,) int index into LIGHT_NAMES
    light_jitter: np.ndarray     # (N,) float in [-1, 1], small per-image variation of the light
    occluder: np.ndarray         # (N,) distance of a view-filling facade (inf: none); geoms beyond are hidden
    gt_pairs: np.ndarray         # (M, 2)

    def block_centre(self, i: int, j: int) -> tuple[float, float]:
        return ((i + 0.5) * self.pitch, (j + 0.5) * self.pitch)


# --------------------------------------------------------------------------- districts
def districts(n: int, size: int, rng: np.random.Generator) -> np.ndarray:
    """District id of every block: squares of ``size`` x ``size`` blocks on a randomly offset grid."""
    ox, oy = rng.integers(0, size, 2)
    ii, jj = np.meshgrid(np.arange(n) + ox, np.arange(n) + oy, indexing="ij")
    di, dj = ii // size, jj // size
    return (di * (n // size + 2) + dj).astype(np.int64)


# --------------------------------------------------------------------------- view rays
@dataclass
class ViewHits:
    """Where each camera's central view ray (up to 80 m) first meets a block: ``block`` (N, 2)
    indices into a ``(G+1, G+1)`` block array, ``hit``, the distance ``dist``, whether it entered
    through a west/east frontage (``on_x_side``), the offset ``along`` that frontage and the cosine
    of the incidence angle (``normal_cos``)."""

    hit: np.ndarray
    block: np.ndarray
    dist: np.ndarray
    on_x_side: np.ndarray
    along: np.ndarray
    normal_cos: np.ndarray


def view_hits(positions: np.ndarray, headings: np.ndarray, n: int, pitch: float, block: float) -> ViewHits:
    """The first block each camera's central view ray meets in a city of ``n`` x ``n`` blocks."""
    d = np.arange(0.5, 80.0, 0.5)
    c, s_ = np.cos(headings)[:, None], np.sin(headings)[:, None]
    px = positions[:, None, 0] + c * d[None]
    py = positions[:, None, 1] + s_ * d[None]
    ci, cj = np.floor(px / pitch), np.floor(py / pitch)
    lx, ly = px - (ci + 0.5) * pitch, py - (cj + 0.5) * pitch
    b = block / 2
    inside = (np.abs(lx) < b) & (np.abs(ly) < b) & (ci >= -1) & (ci < n - 1) & (cj >= -1) & (cj < n - 1)
    hit = inside.any(1)
    first = np.where(hit, inside.argmax(1), 0)
    rows = np.arange(len(positions))
    ti = np.clip(ci[rows, first].astype(np.int64) + 1, 0, n - 1)
    tj = np.clip(cj[rows, first].astype(np.int64) + 1, 0, n - 1)
    hx, hy = lx[rows, first], ly[rows, first]
    on_x_side = np.abs(hx) > np.abs(hy)  # the ray entered through a west/east frontage
    return ViewHits(hit=hit, block=np.stack([ti, tj], 1), dist=d[first], on_x_side=on_x_side,
                    along=np.where(on_x_side, hy, hx), normal_cos=np.where(on_x_side, np.abs(c[:, 0]), np.abs(s_[:, 0])))


def occluder_distance(h: ViewHits, fills: np.ndarray, block: float, tan_half: float, behind: np.ndarray | float = 0.8) -> np.ndarray:
    """Distance of a facade plane that fills the view (``inf``: none): the ray meets a block whose
    frontage is continuous (``fills``) nearly head-on, far enough from the frontage's ends; geoms
    wholly beyond ``dist + behind`` are hidden."""
    b = block / 2
    margin = np.where(h.on_x_side, b - DEPTH_INSET, b)  # east/west runs are inset at the corners by the south/north buildings
    full = h.hit & fills & (h.normal_cos > 0.97) & (
        np.abs(h.along) + h.dist * tan_half * 1.15 + 1.0 < margin + np.where(h.on_x_side, DEPTH_INSET, 0.0))
    return np.where(full, h.dist + behind, np.inf)


DEPTH_INSET = 8.0  # building depth (scene.DEPTH): corner buildings belong to the south/north frontages


# --------------------------------------------------------------------------- ground truth
def ground_truth(positions: np.ndarray, headings: np.ndarray, radius: float, window: int) -> np.ndarray:
    """The strict ground truth: :func:`~selfhelp_env.world.groundtruth.pose_pairs` within
    ``radius`` and 45 degrees of heading, more than ``window`` images apart."""
    return pose_pairs(positions, headings, radius, STRICT_HEADING_DEG, window)


# --------------------------------------------------------------------------- camera slots and drives
def street_slots(grid: int, pitch: float, street_width: float, spacing: float,
                  junctions: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Camera poses every ``spacing`` m along every street line (rows then columns, alternating
    direction), skipping junctions: (positions (K, 3) without height, view yaw (K,))."""
    length = (grid - 1) * pitch
    s = np.arange(spacing / 2, length, spacing)
    local = s - np.round(s / pitch) * pitch
    if not junctions:  # skip the views down cross streets
        s = s[np.abs(local) > street_width / 2 + 1.0]
    pos, yaw = [], []
    for axis in (0, 1):
        for line in range(grid):
            forward = (line + axis) % 2 == 0
            along = s if forward else length - s
            travel = (0.0 if forward else math.pi) + (math.pi / 2 if axis == 1 else 0.0)
            left = travel + math.pi / 2
            off = np.array([math.cos(left), math.sin(left)]) * LANE
            if axis == 0:
                xy = np.stack([along, np.full_like(along, line * pitch)], 1)
            else:
                xy = np.stack([np.full_like(along, line * pitch), along], 1)
            pos.append(xy + off)
            yaw.append(np.full(len(along), left))
    return np.concatenate(pos), np.concatenate(yaw)


def grid_for_slots(n: int, pitch: float, street_width: float, spacing: float, junctions: bool = False) -> int:
    """The smallest city (nodes per side, at least 3) with ``n`` street slots."""
    g = 3
    while len(street_slots(g, pitch, street_width, spacing, junctions)[0]) < n:
        g += 1
    return g


WORLD_INDEX = {"urban": 0, "college": 1, "citycentre": 2}


def wrap(a: np.ndarray) -> np.ndarray:
    """Angles wrapped to [-pi, pi)."""
    return np.mod(np.asarray(a, np.float64) + math.pi, 2 * math.pi) - math.pi


def sample_route(config: WorldConfig, grid: int, pitch: float, themes: np.ndarray, edges: list,
                 rng: np.random.Generator) -> Layout:
    """Images every ``route_spacing`` m along the directed ``edges`` of a drive, split into
    ``n_sections`` equal sections. A traversal of an edge driven before is a revisit: pass > 0,
    ``revisit_lateral`` m and ``revisit_yaw_deg`` off the first pass, in evening or overcast
    light. Strict ground truth from the poses; ``image_themes`` zero and ``occluder`` infinite
    (the layout that calls this sets them)."""
    n, S = config.n_citycentre, config.n_sections
    spacing = config.route_spacing
    s = spacing / 2 + spacing * np.arange(n)
    k = np.minimum((s // pitch).astype(np.int64), len(edges) - 1)
    frac = (s - k * pitch) / pitch
    a = np.array([e[0] for e in edges], np.float64) * pitch
    b = np.array([e[1] for e in edges], np.float64) * pitch
    d = b - a
    travel = np.arctan2(d[:, 1], d[:, 0])
    # traversal pass: earlier traversals of the same directed edge
    seen: dict = {}
    edge_pass = np.zeros(len(edges), np.int64)
    for t, e in enumerate(edges):
        edge_pass[t] = seen.get(e, 0)
        seen[e] = edge_pass[t] + 1
    # per traversal: lateral and heading offsets and the light of revisits
    sign_lat = rng.choice([-1.0, 1.0], len(edges))
    sign_yaw = rng.choice([-1.0, 1.0], len(edges))
    rev_light = rng.choice([1, 2], len(edges))  # evening or overcast
    lat = np.where(edge_pass > 0, sign_lat * config.revisit_lateral, 0.0)
    dyaw = np.where(edge_pass > 0, sign_yaw * math.radians(config.revisit_yaw_deg), 0.0)
    left = travel[k] + math.pi / 2
    xy = a[k] + d[k] * frac[:, None]
    xy += np.stack([np.cos(left), np.sin(left)], 1) * (LANE + lat[k])[:, None]
    heading = wrap(left + dyaw[k])
    positions = np.concatenate([xy, np.full((n, 1), config.camera_height)], 1)
    passes = edge_pass[k]
    sections = np.minimum(np.arange(n) * S // n, S - 1).astype(np.int64)
    light = np.where(passes > 0, rev_light[k], 0).astype(np.int64)
    gt = ground_truth(positions, heading, config.gt_radius, config.gt_window)
    return Layout(
        name="citycentre", grid=grid, pitch=pitch, block=config.block, street_width=config.street_width, themes=themes,
        positions=positions, headings=heading, passes=passes, sections=sections,
        image_themes=np.zeros(n, np.int64), light=light, light_jitter=rng.uniform(-1, 1, n),
        occluder=np.full(n, np.inf), gt_pairs=gt,
    )


def tan_half(config: WorldConfig) -> float:
    """tan of the half horizontal field of view."""
    return math.tan(math.radians(config.fovy) / 2) * config.width / config.height
