"""City layouts and routes: a grid of blocks separated by streets, a theme per block, camera poses.

Coordinates: street junctions (nodes) at ``(i * P, j * P)`` for ``i, j in 0..G-1`` with pitch
``P = block + street_width``; block ``(i, j)`` for ``i, j in -1..G-1`` is the square of side
``block`` centred at ``((i + 0.5) P, (j + 0.5) P)`` (an outer ring of blocks lines the outer
streets). The camera drives a lane ``LANE`` metres left of a street's centre line and looks left
(perpendicular to the motion), so it sees the frontage of the block on its left.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from selfhelp_env.world.config import STRICT_HEADING_DEG, THEMES, WorldConfig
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
    """A city: grid size, block themes and the camera poses of one world's images."""

    name: str
    grid: int                    # G nodes per side
    pitch: float                 # P
    block: float
    street_width: float
    themes: np.ndarray           # (G+1, G+1) int index into THEMES, block (i, j) at [i+1, j+1]
    positions: np.ndarray        # (N, 3)
    headings: np.ndarray         # (N,) view yaw
    passes: np.ndarray           # (N,)
    sections: np.ndarray         # (N,)
    image_themes: np.ndarray     # (N,) int index into THEMES
    light: np.ndarray            # (N,) int index into LIGHT_NAMES
    light_jitter: np.ndarray     # (N,) float in [-1, 1], small per-image variation of the light
    occluder: np.ndarray         # (N,) distance of a view-filling facade (inf: none); geoms beyond are hidden
    gt_pairs: np.ndarray         # (M, 2)

    def block_centre(self, i: int, j: int) -> tuple[float, float]:
        return ((i + 0.5) * self.pitch, (j + 0.5) * self.pitch)


# --------------------------------------------------------------------------- themes
def _districts(n: int, size: int, rng: np.random.Generator) -> np.ndarray:
    """District id of every block: squares of ``size`` x ``size`` blocks on a randomly offset grid."""
    ox, oy = rng.integers(0, size, 2)
    ii, jj = np.meshgrid(np.arange(n) + ox, np.arange(n) + oy, indexing="ij")
    di, dj = ii // size, jj // size
    return (di * (n // size + 2) + dj).astype(np.int64)


def _balanced(kinds: list[int], weights: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    """``count`` draws from ``kinds`` in proportion to ``weights`` by quota (no theme left out when
    ``count >= len(kinds)``), in random order."""
    w = np.asarray(weights, np.float64) / np.sum(weights)
    quota = np.floor(w * count).astype(np.int64)
    rest = count - quota.sum()
    if rest > 0:
        quota[rng.choice(len(kinds), size=rest, replace=False, p=w)] += 1
    return rng.permutation(np.repeat(np.asarray(kinds, np.int64), quota))


def assign_themes(name: str, grid: int, rng: np.random.Generator) -> np.ndarray:
    """Block themes: districts of 2 x 2 blocks of one street theme, themes balanced by quota over
    the districts; some blocks are parks and plazas. ``college``: medieval quads and parkland."""
    n = grid + 1
    idx = {t: THEMES.index(t) for t in THEMES}
    dist = _districts(n, 2, rng)
    ids, inv = np.unique(dist, return_inverse=True)
    if name == "college":
        kinds = _balanced([idx["medieval"], idx["park"]], np.array([0.58, 0.42]), len(ids), rng)
        return kinds[inv].reshape(n, n).astype(np.int64)
    if name == "urban":
        street_p = np.array([0.25, 0.25, 0.25, 0.25])
        p_park, p_plaza = 0.12, 0.06
    else:  # citycentre: more modern streets and shops (signs, cars)
        street_p = np.array([0.2, 0.32, 0.16, 0.32])
        p_park, p_plaza = 0.09, 0.08
    k_park = max(1, int(round(p_park * n * n)))
    k_plaza = max(1, int(round(p_plaza * n * n)))
    if name == "citycentre" and n <= 6:
        # a small city: its drive circles the inner blocks, so hand out the themes from the centre
        # outwards in full cycles (every street theme among the nearest blocks), a park and a plaza near the middle
        ii, jj = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
        r = np.hypot(ii - (n - 1) / 2, jj - (n - 1) / 2).ravel() + 0.01 * rng.random(n * n)
        order = np.argsort(r)
        cycles = np.concatenate([rng.permutation([idx[t] for t in STREET_THEMES]) for _ in range(n * n // 4 + 1)])
        themes = np.empty(n * n, np.int64)
        themes[order] = cycles[: n * n]
        near = order[: min(n * n, 12)]
        pick = rng.choice(near, size=2, replace=False)
        themes[pick[0]], themes[pick[1]] = idx["park"], idx["plaza"]
        rest = rng.permutation(order[12:])
        themes[rest[: max(0, k_park - 1)]] = idx["park"]
        themes[rest[max(0, k_park - 1): max(0, k_park - 1) + max(0, k_plaza - 1)]] = idx["plaza"]
        return themes.reshape(n, n)
    kinds = _balanced([idx[t] for t in STREET_THEMES], street_p, len(ids), rng)
    themes = kinds[inv].reshape(-1)
    cells = rng.permutation(n * n)
    themes[cells[:k_park]] = idx["park"]
    themes[cells[k_park:k_park + k_plaza]] = idx["plaza"]
    return themes.reshape(n, n).astype(np.int64)


# --------------------------------------------------------------------------- image themes (view ray)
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


def view_themes(positions: np.ndarray, headings: np.ndarray, themes: np.ndarray, pitch: float, block: float,
                tan_half: float = 0.7) -> tuple[np.ndarray, np.ndarray]:
    """The theme of the first block the camera's central view ray meets (up to 80 m), and the
    distance of an occluding facade plane (``inf`` if the view is not filled by a street frontage:
    parks, plazas, views along streets, frontage ends)."""
    h = view_hits(positions, headings, themes.shape[0], pitch, block)
    theme = themes[h.block[:, 0], h.block[:, 1]]
    street = np.isin(theme, [THEMES.index(t) for t in STREET_THEMES] + [THEMES.index("medieval")])
    return theme, occluder_distance(h, street, block, tan_half)


DEPTH_INSET = 8.0  # building depth (scene.DEPTH): corner buildings belong to the south/north frontages


# --------------------------------------------------------------------------- ground truth
def ground_truth(positions: np.ndarray, headings: np.ndarray, radius: float, window: int) -> np.ndarray:
    """The strict ground truth: :func:`~selfhelp_env.world.groundtruth.pose_pairs` within
    ``radius`` and 45 degrees of heading, more than ``window`` images apart."""
    return pose_pairs(positions, headings, radius, STRICT_HEADING_DEG, window)


# --------------------------------------------------------------------------- repository-style sets
def _street_slots(grid: int, pitch: float, street_width: float, spacing: float,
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


def _grid_for_slots(n: int, pitch: float, street_width: float, spacing: float, junctions: bool = False) -> int:
    g = 3
    while len(_street_slots(g, pitch, street_width, spacing, junctions)[0]) < n:
        g += 1
    return g


def repository_layout(name: str, config: WorldConfig, seed: int, junctions: bool = False) -> Layout:
    """``urban`` or ``college``: ``n`` non-overlapping images ``repo_spacing`` apart, spread evenly
    over every street of the city, first visits only, one section."""
    n = config.n_images(name)
    pitch = config.block + config.street_width
    grid = _grid_for_slots(n, pitch, config.street_width, config.repo_spacing, junctions)
    rng = np.random.default_rng([seed, 11, WORLD_INDEX[name]])
    themes = assign_themes(name, grid, rng)
    xy, yaw = _street_slots(grid, pitch, config.street_width, config.repo_spacing, junctions)
    take = np.floor(np.linspace(0, len(xy), n, endpoint=False)).astype(np.int64)
    xy, yaw = xy[take], yaw[take]
    positions = np.concatenate([xy, np.full((n, 1), config.camera_height)], 1)
    img_themes, occ = view_themes(positions, yaw, themes, pitch, config.block, _tan_half(config))
    return Layout(
        name=name, grid=grid, pitch=pitch, block=config.block, street_width=config.street_width, themes=themes,
        positions=positions, headings=_wrap(yaw), passes=np.zeros(n, np.int64), sections=np.zeros(n, np.int64),
        image_themes=img_themes, light=np.zeros(n, np.int64), light_jitter=rng.uniform(-1, 1, n),
        occluder=occ, gt_pairs=np.zeros((0, 2), np.int64),
    )


WORLD_INDEX = {"urban": 0, "college": 1, "citycentre": 2}


def _wrap(a: np.ndarray) -> np.ndarray:
    return np.mod(np.asarray(a, np.float64) + math.pi, 2 * math.pi) - math.pi


# --------------------------------------------------------------------------- the observed route
def _neighbours(node: tuple[int, int], grid: int) -> list[tuple[int, int]]:
    i, j = node
    out = [(i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)]
    return [(a, b) for a, b in out if 0 <= a < grid and 0 <= b < grid]


def _is_left(u: tuple, v: tuple, w: tuple) -> bool:
    """Whether going u -> v -> w turns left."""
    return (v[0] - u[0]) * (w[1] - v[1]) - (v[1] - u[1]) * (w[0] - v[0]) > 0


def _bfs_to_old(cur: tuple, targets: set, grid: int, rng: np.random.Generator, max_len: int) -> list | None:
    """Shortest list of directed edges continuing from edge ``cur`` (no U-turns) whose last edge is
    in ``targets``; ``None`` if none within ``max_len`` edges."""
    start = cur
    prev = {start: None}
    q = deque([(start, 0)])
    while q:
        e, depth = q.popleft()
        if e != start and e in targets:
            path = []
            while e != start:
                path.append(e)
                e = prev[e]
            return path[::-1]
        if depth >= max_len:
            continue
        u, v = e
        nbrs = [w for w in _neighbours(v, grid) if w != u]
        for k in rng.permutation(len(nbrs)):
            nxt = (v, nbrs[int(k)])
            if nxt not in prev:
                prev[nxt] = e
                q.append((nxt, depth + 1))
    return None


def _route_edges(grid: int, n_edges: int, n_sections: int, rng: np.random.Generator) -> list[tuple]:
    """Directed edges of a drive that explores new streets and, at least once a section, comes back
    to drive a street it drove before in the same direction (a loop closure)."""
    start = (int(rng.integers(1, grid - 1)), int(rng.integers(1, grid - 1)))
    nb = _neighbours(start, grid)
    route = [(start, nb[int(rng.integers(len(nb)))])]
    visited_und = {frozenset(route[0])}
    per_section = n_edges / n_sections
    last_revisit = 0
    while len(route) < n_edges:
        u, v = route[-1]
        due = len(route) - last_revisit >= max(1.0, 0.55 * per_section)
        if due and len(route) >= 4:
            old = set(route[: len(route) - 2])
            path = _bfs_to_old(route[-1], old, grid, rng, max_len=8)
            if path is not None:
                route.extend(path)
                # follow the earlier drive for a while after the first re-driven street
                t = route.index(path[-1])
                for _ in range(int(rng.integers(0, 3))):
                    if t + 1 < len(route) - len(path) and route[t + 1][0] == route[-1][1]:
                        t += 1
                        route.append(route[t])
                    else:
                        break
                visited_und.update(frozenset(e) for e in path)
                last_revisit = len(route)
                continue
        nbrs = [w for w in _neighbours(v, grid) if w != u]
        # prefer new streets; avoid left turns, which keep the (left-looking) camera on the same block
        weights = np.array([(6.0 if frozenset((v, w)) not in visited_und else 1.0) * (0.1 if _is_left(u, v, w) else 1.0)
                            for w in nbrs])
        w = nbrs[int(rng.choice(len(nbrs), p=weights / weights.sum()))]
        route.append((v, w))
        visited_und.add(frozenset((v, w)))
    return route


def route_layout(config: WorldConfig, seed: int) -> Layout:
    """``citycentre``: one image every ``route_spacing`` m along a drive that revisits streets,
    split into ``n_sections`` equal sections each (after the first) with at least one revisit."""
    n, S = config.n_citycentre, config.n_sections
    pitch = config.block + config.street_width
    spacing = config.route_spacing
    length_needed = n * spacing + spacing
    n_edges = int(math.ceil(length_needed / pitch)) + 1
    big = 3
    while 2 * big * (big - 1) < 1.2 * n_edges:
        big += 1
    big = min(big, 40)
    for attempt in range(64):
        # the largest city (most exploration) in which every section gets a revisit
        grid = max(3, big - attempt // 8)
        rng = np.random.default_rng([seed, 12, attempt])
        themes = assign_themes("citycentre", grid, rng)
        edges = _route_edges(grid, n_edges, S, rng)
        layout = _sample_route(config, grid, pitch, themes, edges, rng)
        revisit = np.zeros(n, bool)
        revisit[layout.gt_pairs[:, 0]] = True
        per_section = np.bincount(layout.sections[revisit], minlength=S)
        if S == 1 or (per_section[1:] > 0).all():
            return layout
    raise RuntimeError(f"could not build a citycentre route with a revisit in every section (n={n}, sections={S}, "
                       f"route_spacing={spacing}); use fewer sections or a larger route_spacing")


def _sample_route(config: WorldConfig, grid: int, pitch: float, themes: np.ndarray, edges: list, rng: np.random.Generator) -> Layout:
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
    heading = _wrap(left + dyaw[k])
    positions = np.concatenate([xy, np.full((n, 1), config.camera_height)], 1)
    passes = edge_pass[k]
    sections = np.minimum(np.arange(n) * S // n, S - 1).astype(np.int64)
    light = np.where(passes > 0, rev_light[k], 0).astype(np.int64)
    gt = ground_truth(positions, heading, config.gt_radius, config.gt_window)
    img_themes, occ = view_themes(positions, heading, themes, pitch, config.block, _tan_half(config))
    return Layout(
        name="citycentre", grid=grid, pitch=pitch, block=config.block, street_width=config.street_width, themes=themes,
        positions=positions, headings=heading, passes=passes, sections=sections,
        image_themes=img_themes, light=light, light_jitter=rng.uniform(-1, 1, n), occluder=occ, gt_pairs=gt,
    )


def _tan_half(config: WorldConfig) -> float:
    """tan of the half horizontal field of view."""
    return math.tan(math.radians(config.fovy) / 2) * config.width / config.height


def make_layout(name: str, config: WorldConfig, seed: int) -> Layout:
    """The layout of world ``name`` (validated by the caller)."""
    if name == "citycentre":
        return route_layout(config, seed)
    return repository_layout(name, config, seed)
