"""The legacy world's layouts (``WorldConfig(layout="legacy")``, the first results): one theme of
:data:`~selfhelp_env.world.config.THEMES` per block, a repository and a college set of street
slots, and a route that explores new streets and comes back to drive earlier ones."""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from selfhelp_env.world.config import THEMES, WorldConfig
from selfhelp_env.world.grid import (
    WORLD_INDEX,
    Layout,
    districts,
    grid_for_slots,
    occluder_distance,
    sample_route,
    street_slots,
    tan_half,
    view_hits,
    wrap,
)

STREET_THEMES = ("brick", "modern", "plaster", "shops")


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
    dist = districts(n, 2, rng)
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
def view_themes(positions: np.ndarray, headings: np.ndarray, themes: np.ndarray, pitch: float, block: float,
                tan_half: float = 0.7) -> tuple[np.ndarray, np.ndarray]:
    """The theme of the first block the camera's central view ray meets (up to 80 m), and the
    distance of an occluding facade plane (``inf`` if the view is not filled by a street frontage:
    parks, plazas, views along streets, frontage ends)."""
    h = view_hits(positions, headings, themes.shape[0], pitch, block)
    theme = themes[h.block[:, 0], h.block[:, 1]]
    street = np.isin(theme, [THEMES.index(t) for t in STREET_THEMES] + [THEMES.index("medieval")])
    return theme, occluder_distance(h, street, block, tan_half)


# --------------------------------------------------------------------------- repository-style sets
def repository_layout(name: str, config: WorldConfig, seed: int, junctions: bool = False) -> Layout:
    """``urban`` or ``college``: ``n`` non-overlapping images ``repo_spacing`` apart, spread evenly
    over every street of the city, first visits only, one section."""
    n = config.n_images(name)
    pitch = config.block + config.street_width
    grid = grid_for_slots(n, pitch, config.street_width, config.repo_spacing, junctions)
    rng = np.random.default_rng([seed, 11, WORLD_INDEX[name]])
    themes = assign_themes(name, grid, rng)
    xy, yaw = street_slots(grid, pitch, config.street_width, config.repo_spacing, junctions)
    take = np.floor(np.linspace(0, len(xy), n, endpoint=False)).astype(np.int64)
    xy, yaw = xy[take], yaw[take]
    positions = np.concatenate([xy, np.full((n, 1), config.camera_height)], 1)
    img_themes, occ = view_themes(positions, yaw, themes, pitch, config.block, tan_half(config))
    return Layout(
        name=name, grid=grid, pitch=pitch, block=config.block, street_width=config.street_width, themes=themes,
        positions=positions, headings=wrap(yaw), passes=np.zeros(n, np.int64), sections=np.zeros(n, np.int64),
        image_themes=img_themes, light=np.zeros(n, np.int64), light_jitter=rng.uniform(-1, 1, n),
        occluder=occ, gt_pairs=np.zeros((0, 2), np.int64),
    )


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
    prev: dict[tuple, tuple | None] = {start: None}
    q = deque([(start, 0)])
    while q:
        e, depth = q.popleft()
        if e != start and e in targets:
            path = []
            while e != start:
                path.append(e)
                back = prev[e]
                assert back is not None  # only start has no predecessor
                e = back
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
        layout = sample_route(config, grid, pitch, themes, edges, rng)
        layout.image_themes, layout.occluder = view_themes(layout.positions, layout.headings, themes, pitch,
                                                           config.block, tan_half(config))
        revisit = np.zeros(n, bool)
        revisit[layout.gt_pairs[:, 0]] = True
        per_section = np.bincount(layout.sections[revisit], minlength=S)
        if S == 1 or (per_section[1:] > 0).all():
            return layout
    raise RuntimeError(f"could not build a citycentre route with a revisit in every section (n={n}, sections={S}, "
                       f"route_spacing={spacing}); use fewer sections or a larger route_spacing")


def make_layout(name: str, config: WorldConfig, seed: int) -> Layout:
    """The layout of world ``name`` (validated by the caller)."""
    if name == "citycentre":
        return route_layout(config, seed)
    return repository_layout(name, config, seed)
