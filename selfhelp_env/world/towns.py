"""The towns world (``layout="towns"``; world v2 of the docs, its cache keys' version ``world-v4``):
towns of many styles, composed from the style table and MJCF modules of ``assets/``.

Layouts (the street grid, camera slots and drives of :mod:`~selfhelp_env.world.grid`; the repository's
camera slots are the legacy layout's):

- ``urban`` (the repository): a mixture of towns of every style, photographed every
  ``repo_spacing`` metres along every street, junctions included (a drive sees down cross streets
  too). The city is cut into districts of 2 x 2 blocks; districts get styles so that the images'
  style shares follow the repository weights (``WorldConfig.repository_weights``, default the
  table's).
- ``college`` (Fig. 7): the same, with the table's ``college_weights`` (medieval college and parkland).
- ``citycentre`` (the route): one town whose sections move through districts of the styles of the
  section schedule (``WorldConfig.route_schedule``, default the table's ``route_schedule``,
  stretched over the sections): a block takes the style of the section in which the drive first
  sees it. Revisits come in other light (evening, overcast) and see other parked cars.

Each block's type and the scene (:func:`~selfhelp_env.world.styled_blocks.build_scene`) come from
:mod:`~selfhelp_env.world.styled_blocks`, which the journeys world shares; this module re-exports
its names (``towns.build_scene``, ``towns.TownLayout``, ...).
"""

from __future__ import annotations

import math

import numpy as np

from selfhelp_env.world import grid
from selfhelp_env.world.config import WorldConfig
from selfhelp_env.world.legacy import layout as legacy_layout
from selfhelp_env.world.styled_blocks import (  # re-exported: the towns world's scene is the shared one
    ALL_PASSES,
    CUBE_KINDS,
    TownLayout,
    block_types,
    build_scene,
    finish_layout,
    layout_styles,
)
from selfhelp_env.world.styles import StyleTable

__all__ = ["ALL_PASSES", "CUBE_KINDS", "TownLayout", "block_types", "build_scene", "finish_layout", "layout_styles",
           "make_layout", "repository_layout", "route_layout", "route_styles", "tour_edges"]


# --------------------------------------------------------------------------- layouts
def _weights(config: WorldConfig, table: StyleTable, name: str) -> dict[str, float]:
    if name == "college":
        return dict(table.college_weights)
    return dict(config.repository_weights) if config.repository_weights else dict(table.repository_weights)


def route_styles(config: WorldConfig, table: StyleTable) -> tuple[str, ...]:
    """The style of each route section (the schedule stretched over ``n_sections``)."""
    sched = tuple(config.route_schedule) if config.route_schedule else table.route_schedule
    S, K = config.n_sections, len(sched)
    return tuple(sched[min(K - 1, s * K // S)] for s in range(S))


def repository_layout(name: str, config: WorldConfig, seed: int, table: StyleTable) -> TownLayout:
    """``urban`` or ``college``: the legacy camera slots over a city of styled districts."""
    # poses (its block themes are ignored); views down cross streets included, as a drive has them
    base = legacy_layout.repository_layout(name, config, seed, junctions=True)
    weights = {s: w for s, w in _weights(config, table, name).items() if w > 0}
    names = list(weights)
    rng = np.random.default_rng([seed, 13, grid.WORLD_INDEX[name]])
    n = base.grid + 1
    size = 2 if n >= 6 else 1  # towns of 2 x 2 blocks (a view down a street sees one style); blocks in a tiny city
    dist = grid.districts(n, size, rng)
    ids, inv = np.unique(dist, return_inverse=True)
    inv = inv.reshape(n, n)
    # the images' style shares follow the weights: districts in decreasing order of the images that
    # see them go to the style furthest below its share of the images so far
    h = grid.view_hits(base.positions, base.headings, n, base.pitch, base.block)
    seen = np.bincount(inv[h.block[:, 0], h.block[:, 1]], minlength=len(ids)).astype(np.float64)
    share = np.array([weights[s_] for s_ in names], np.float64)
    share /= share.sum()
    order = sorted(rng.permutation(len(ids)), key=lambda d: -seen[d])
    got = np.zeros(len(names))
    per_district = np.empty(len(ids), np.int64)
    for d in order:
        if seen[d] == 0:  # seen by no image: drawn by the weights
            per_district[d] = int(rng.choice(len(names), p=share))
            continue
        k = int(np.argmax(share * (got.sum() + seen[d]) - got))
        per_district[d] = k
        got[k] += seen[d]
    block_style = per_district[inv]
    codes, kinds = block_types(table, block_style, names, rng)
    return finish_layout(base, config, table, codes, kinds)


def tour_edges(n_edges: int, rng: np.random.Generator) -> tuple[list[tuple], int]:
    """The route's directed edges and grid size: a drive east along a spine street that, every one
    or two blocks, circles the block on its right (clockwise: the left-looking camera sees four
    other blocks) and re-drives one or two streets of the loop in the same direction (the loop
    closures), then moves on. The drive keeps reaching new blocks, so its sections move through
    districts; every district has revisits."""
    y = 1
    route: list[tuple] = []
    x = 0
    while len(route) < n_edges:
        for _ in range(int(rng.integers(1, 3))):  # transit along the spine
            route.append(((x, y), (x + 1, y)))
            x += 1
        p, r, d = (x, y), (0, -1), (1, 0)
        loop = [(p, (p[0] + r[0], p[1] + r[1])), ((p[0] + r[0], p[1] + r[1]), (p[0] + r[0] - d[0], p[1] + r[1] - d[1])),
                ((p[0] + r[0] - d[0], p[1] + r[1] - d[1]), (p[0] - d[0], p[1] - d[1])), ((p[0] - d[0], p[1] - d[1]), p)]
        route.extend(loop)  # the last loop edge re-drives the spine street just driven
        if rng.random() < 0.35:  # and, sometimes, the loop's first street again, then back to the spine
            route.append(loop[0])
            q = loop[0][1]
            route.extend([(q, (q[0] + 1, q[1])), ((q[0] + 1, q[1]), (x + 1, y))])
            x += 1
    n_nodes = x + 3
    return route, n_nodes


def route_layout(config: WorldConfig, seed: int, table: StyleTable) -> TownLayout:
    """``citycentre``: the :func:`tour_edges` drive (revisits in every district), its blocks styled
    by the section schedule: a block takes the style of the section in which the drive first sees
    it, blocks it never sees the style of the nearest seen block."""
    n = config.n_citycentre
    sec_styles = route_styles(config, table)
    names = list(dict.fromkeys(sec_styles))
    pitch = config.block + config.street_width
    n_edges = int(math.ceil((n * config.route_spacing + config.route_spacing) / pitch)) + 1
    rng = np.random.default_rng([seed, 12])
    edges, n_nodes = tour_edges(n_edges, rng)
    themes = np.zeros((n_nodes + 1, n_nodes + 1), np.int64)
    base = grid.sample_route(config, n_nodes, pitch, themes, edges, rng)
    h = grid.view_hits(base.positions, base.headings, n_nodes + 1, pitch, config.block)
    first = np.full((n_nodes + 1, n_nodes + 1), -1, np.int64)
    for i in np.flatnonzero(h.hit):
        bi, bj = h.block[i]
        if first[bi, bj] < 0:
            first[bi, bj] = base.sections[i]
    seen = np.argwhere(first >= 0)
    block_style = np.empty_like(first)
    for pos in np.ndindex(first.shape):
        sec = int(first[pos])
        if sec < 0:
            sec = int(first[tuple(seen[np.argmin(np.abs(seen - np.asarray(pos)).max(1))])]) if len(seen) else 0
        block_style[pos] = names.index(sec_styles[int(sec)])
    codes, kinds = block_types(table, block_style, names, np.random.default_rng([seed, 14]))
    return finish_layout(base, config, table, codes, kinds)


def make_layout(name: str, config: WorldConfig, seed: int, table: StyleTable) -> TownLayout:
    if name == "citycentre":
        return route_layout(config, seed, table)
    return repository_layout(name, config, seed, table)

