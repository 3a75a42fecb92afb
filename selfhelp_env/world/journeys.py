"""World v3 (``WorldConfig(layout="journeys")``): one shared repository of many district kinds, and
journeys through a few of them.

- **District kinds** are the rows of the district table (``assets/districts.json``: a style table
  whose rows name their ``family``, and whose ``unseen`` kinds only the unseen journeys visit).
- **The repository** (``urban``) is rendered in shards (:func:`shard_sizes`): shard ``s`` is a town
  of districts of 2 x 2 blocks, photographed every ``repo_spacing`` metres along every street,
  inside junctions only with ``junction_views``, at most ``shard_size`` images. District kinds are dealt out over the
  districts of all shards so that each kind's share of the images follows the repository weights
  (``WorldConfig.repository_weights``, default the table's). It depends on ``repository_seed``
  only: every journey draws from the same repository.
- **A journey** (``citycentre``; the scenario seed is the journey seed) visits
  ``journey_kinds`` kinds, one district each (:func:`journey_plan`): a town whose districts are
  strips :data:`DISTRICT_BLOCKS` blocks wide, side by side. Each of its ``n_sections`` sections is
  one drive (a day) in the district its schedule names; the schedule is drawn per seed, never
  names one district twice in a row and comes back to every district (A B A C B ...). The first
  drive in a district circles a block and re-drives its first street (loop closures within a
  section); a later drive there first re-drives streets of the earlier drives (loop closures across
  sections, in evening or overcast light, with other parked cars), then circles another block.
  Seeds in :data:`UNSEEN_SEEDS` visit only the table's unseen kinds, all other seeds only its
  familiar ones.
- **The college set** (the paper's Fig. 7) is one town of the table's ``college_weights`` kinds,
  also seeded by ``repository_seed``.

Textures are seeded by ``repository_seed`` alone (:func:`texture_seed`), so a kind's buildings are
made of the same materials in the repository and in every journey; layouts, tints and cars
differ.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from selfhelp_env.world import grid
from selfhelp_env.world.config import WorldConfig
from selfhelp_env.world.styled_blocks import TownLayout, block_types, finish_layout
from selfhelp_env.world.styles import StyleTable

#: Journey seeds that visit the table's unseen district kinds (the ``unseen`` split); every other
#: seed visits the familiar kinds.
UNSEEN_SEEDS = range(2000, 3000)

#: A journey district is a strip this many blocks wide (and as many tall) in the journey's town.
DISTRICT_BLOCKS = 3

__all__ = ["DISTRICT_BLOCKS", "MARKOV_LENGTHS", "MARKOV_P_NEW", "UNSEEN_SEEDS", "JourneyPlan", "college_layout", "journey_kind_pool", "journey_layout",
           "journey_plan", "shard_layout", "shard_sizes", "texture_seed"]


def texture_seed(config: WorldConfig) -> int:
    """The seed of every texture pool of the journeys world (repository, journeys, college)."""
    return int(config.repository_seed)


# --------------------------------------------------------------------------- the repository
def shard_sizes(config: WorldConfig) -> tuple[int, ...]:
    """Images of each repository shard: ``n_urban`` split into the fewest shards of at most
    ``shard_size`` images, as evenly as possible (the first shards one image larger)."""
    n, size = config.n_urban, config.shard_size
    count = -(-n // size)
    base, extra = divmod(n, count)
    return tuple(base + (1 if s < extra else 0) for s in range(count))


@dataclass(frozen=True)
class _Town:
    """Camera poses of one town and the district of every block (kinds not yet assigned)."""

    base: grid.Layout
    districts: np.ndarray  # (G+1, G+1) district index of every block, 0..n_districts-1
    seen: np.ndarray       # (n_districts,) images whose view ray first meets the district


def _slot_town(config: WorldConfig, n: int, rng: np.random.Generator, name: str) -> _Town:
    """``n`` camera slots spread evenly over every street (junctions only with
    ``junction_views``) of the smallest town that has them; districts of 2 x 2 blocks (single
    blocks in a town of fewer than 6 x 6)."""
    pitch = config.block + config.street_width
    junctions = config.junction_views
    nodes = grid.grid_for_slots(n, pitch, config.street_width, config.repo_spacing, junctions=junctions)
    xy, yaw = grid.street_slots(nodes, pitch, config.street_width, config.repo_spacing, junctions=junctions)
    take = np.floor(np.linspace(0, len(xy), n, endpoint=False)).astype(np.int64)
    xy, yaw = xy[take], yaw[take]
    positions = np.concatenate([xy, np.full((n, 1), config.camera_height)], 1)
    size = 2 if nodes + 1 >= 6 else 1
    ids, inv = np.unique(grid.districts(nodes + 1, size, rng), return_inverse=True)
    inv = inv.reshape(nodes + 1, nodes + 1)
    base = grid.Layout(
        name=name, grid=nodes, pitch=pitch, block=config.block, street_width=config.street_width,
        themes=np.zeros((nodes + 1, nodes + 1), np.int64), positions=positions, headings=grid.wrap(yaw),
        passes=np.zeros(n, np.int64), sections=np.zeros(n, np.int64), image_themes=np.zeros(n, np.int64),
        light=np.zeros(n, np.int64), light_jitter=rng.uniform(-1, 1, n), occluder=np.full(n, np.inf),
        gt_pairs=np.zeros((0, 2), np.int64))
    h = grid.view_hits(positions, base.headings, nodes + 1, pitch, config.block)
    seen = np.bincount(inv[h.block[:, 0], h.block[:, 1]], minlength=len(ids)).astype(np.float64)
    return _Town(base, inv, seen)


def _deal_kinds(towns: list[_Town], weights: dict[str, float], rng: np.random.Generator) -> list[np.ndarray]:
    """A kind for every district of ``towns``: districts in decreasing order of the images that see
    them (ties in random order) go to the kind furthest below its share of the images so far;
    districts no image sees get a kind drawn by the weights. Returns each town's (n_districts,)
    kind indices into ``weights``."""
    names = list(weights)
    share = np.array([weights[k] for k in names], np.float64)
    share /= share.sum()
    flat = [(t, d) for t, town in enumerate(towns) for d in range(len(town.seen))]
    seen = np.array([towns[t].seen[d] for t, d in flat])
    order = sorted(rng.permutation(len(flat)), key=lambda i: -seen[i])
    got = np.zeros(len(names))
    out = [np.empty(len(town.seen), np.int64) for town in towns]
    for i in order:
        t, d = flat[i]
        if seen[i] == 0:
            out[t][d] = int(rng.choice(len(names), p=share))
            continue
        k = int(np.argmax(share * (got.sum() + seen[i]) - got))
        out[t][d] = k
        got[k] += seen[i]
    return out


def _styled(config: WorldConfig, table: StyleTable, town: _Town, kinds: np.ndarray, names: list[str],
            rng: np.random.Generator) -> TownLayout:
    codes, types = block_types(table, kinds[town.districts], names, rng)
    return finish_layout(town.base, config, table, codes, types)


def _repository_weights(config: WorldConfig, table: StyleTable) -> dict[str, float]:
    weights = dict(config.repository_weights) if config.repository_weights else dict(table.repository_weights)
    return {k: w for k, w in weights.items() if w > 0}


_PLANS: dict[tuple, tuple] = {}


def _repository_plan(config: WorldConfig, table: StyleTable) -> tuple[tuple[_Town, ...], tuple[np.ndarray, ...]]:
    """Every shard's town and the kind of each of its districts (memoised per config and table)."""
    key = (config, table.digest)
    if key not in _PLANS:
        if len(_PLANS) >= 8:
            _PLANS.clear()
        _PLANS[key] = _deal_repository(config, table)
    return _PLANS[key]


def _deal_repository(config: WorldConfig, table: StyleTable) -> tuple[tuple[_Town, ...], tuple[np.ndarray, ...]]:
    sizes = shard_sizes(config)
    towns = [_slot_town(config, n, np.random.default_rng([config.repository_seed, 51, s]), "urban")
             for s, n in enumerate(sizes)]
    kinds = _deal_kinds(towns, _repository_weights(config, table), np.random.default_rng([config.repository_seed, 52]))
    return tuple(towns), tuple(kinds)


def shard_layout(config: WorldConfig, table: StyleTable, shard: int) -> TownLayout:
    """The layout of repository shard ``shard`` (``0 <= shard < len(shard_sizes(config))``); every
    shard's districts take part in the kind deal, so a shard's layout is the same whichever
    process computes it."""
    towns, kinds = _repository_plan(config, table)
    if not 0 <= shard < len(towns):
        raise ValueError(f"shard={shard!r} is not a shard of this repository; allowed: 0..{len(towns) - 1}")
    names = list(_repository_weights(config, table))
    return _styled(config, table, towns[shard], kinds[shard], names,
                   np.random.default_rng([config.repository_seed, 53, shard]))


def college_layout(config: WorldConfig, table: StyleTable) -> TownLayout:
    """The college set (Fig. 7): one town of ``n_college`` images of the table's college kinds."""
    weights = {k: w for k, w in table.college_weights.items() if w > 0}
    town = _slot_town(config, config.n_college, np.random.default_rng([config.repository_seed, 54]), "college")
    kinds = _deal_kinds([town], weights, np.random.default_rng([config.repository_seed, 55]))[0]
    return _styled(config, table, town, kinds, list(weights), np.random.default_rng([config.repository_seed, 56]))


# --------------------------------------------------------------------------- journeys
def journey_kind_pool(table: StyleTable, seed: int) -> tuple[str, ...]:
    """The district kinds journey ``seed`` may visit: the unseen kinds for seeds in
    :data:`UNSEEN_SEEDS`, the familiar kinds otherwise."""
    return table.unseen if int(seed) in UNSEEN_SEEDS else table.familiar


@dataclass(frozen=True)
class JourneyPlan:
    """A journey's district kinds (``kinds[d]`` is district ``d``'s), the district each section
    drives in (``schedule``, one entry per section) and each section's images (``lengths``)."""

    seed: int
    kinds: tuple[str, ...]
    schedule: tuple[int, ...]
    lengths: tuple[int, ...]


#: ``journey_schedule="markov"``: the chance that the next section drives a district not visited
#: yet (while one is left); otherwise it returns to a visited one other than the current
MARKOV_P_NEW = 0.35
#: ``journey_schedule="markov"``: section lengths are drawn uniformly from these multiples of the
#: mean section ``n_citycentre / n_sections``
MARKOV_LENGTHS = (0.5, 1.5)


def journey_plan(config: WorldConfig, table: StyleTable, seed: int) -> JourneyPlan:
    """Draw journey ``seed``'s kinds and schedule.

    ``journey_schedule="recurring"``: ``journey_kinds`` distinct kinds of its pool; section 0 in
    district 0, each next section in another district than the one before, drawn uniformly,
    until every district comes up at least twice (once when the sections are too few);
    ``n_sections`` sections of equal length (the remainder to the last ones).

    ``journey_schedule="markov"``: the number of kinds is drawn uniformly from
    ``2..journey_kinds_max`` (at most the pool's); section lengths uniformly from
    :data:`MARKOV_LENGTHS` times ``n_citycentre / n_sections`` until the route's images are used
    (a last remainder shorter than the shortest length joins the section before); the district
    sequence is a Markov chain: district 0 first, then with probability :data:`MARKOV_P_NEW` the
    next unvisited district (while one is left), else a visited one other than the current,
    uniformly (the current one again while it is the only one visited). Plans that do not visit every district are redrawn. So neither the number of kinds
    nor when a new one arrives is a function of the section index, and section boundaries fall
    at unforeseeable images."""
    pool = journey_kind_pool(table, seed)
    rng = np.random.default_rng([int(seed), 41])
    if config.journey_schedule == "markov":
        return _markov_plan(config, pool, int(seed), rng)
    m, sections = config.journey_kinds, config.n_sections
    _check_kinds(m, pool, table, seed)
    kinds = tuple(pool[int(i)] for i in rng.choice(len(pool), size=m, replace=False))
    need = 2 if sections >= 2 * m else (1 if sections >= m else 0)
    per = np.full(sections, config.n_citycentre // sections, np.int64)
    per[sections - (config.n_citycentre - per.sum()):] += 1
    for _ in range(1000):
        schedule = [0]
        for _ in range(sections - 1):
            others = [d for d in range(m) if d != schedule[-1]] or [0]
            schedule.append(int(others[int(rng.integers(len(others)))]))
        if min(np.bincount(schedule, minlength=m)) >= need:
            return JourneyPlan(int(seed), kinds, tuple(schedule), tuple(int(n) for n in per))
    raise RuntimeError(f"no schedule of {sections} sections visits each of {m} districts {need} times")


def _check_kinds(m: int, pool: tuple[str, ...], table: StyleTable, seed: int) -> None:
    if m > len(pool):
        raise ValueError(f"journey_kinds={m} exceeds the {len(pool)} district kinds journey seed {seed} may visit "
                         f"({'unseen' if int(seed) in UNSEEN_SEEDS else 'familiar'} kinds of {table.path}); "
                         f"allowed: 1..{len(pool)}")


def _markov_plan(config: WorldConfig, pool: tuple[str, ...], seed: int, rng: np.random.Generator) -> JourneyPlan:
    n = config.n_citycentre
    mean = n / config.n_sections
    lo, hi = (max(2, int(round(f * mean))) for f in MARKOV_LENGTHS)
    m = int(rng.integers(2, min(config.journey_kinds_max, len(pool)) + 1))
    kinds = tuple(pool[int(i)] for i in rng.choice(len(pool), size=m, replace=False))
    for _ in range(1000):
        lengths: list[int] = []
        while sum(lengths) < n:
            lengths.append(min(int(rng.integers(lo, hi + 1)), n - sum(lengths)))
        if len(lengths) > 1 and lengths[-1] < lo:
            last = lengths.pop()
            lengths[-1] += last
        schedule, visited = [0], 1
        for _ in range(len(lengths) - 1):
            others = [d for d in range(visited) if d != schedule[-1]] or [schedule[-1]]
            if visited < m and rng.random() < MARKOV_P_NEW:
                schedule.append(visited)
                visited += 1
            else:
                schedule.append(int(others[int(rng.integers(len(others)))]))
        if visited == m:
            return JourneyPlan(seed, kinds, tuple(schedule), tuple(lengths))
    raise RuntimeError(f"no Markov schedule of {n} images visits all {m} districts of journey seed {seed}")


def _corners(block: tuple[int, int]) -> list[tuple[int, int]]:
    """A block's corner nodes in counter-clockwise order, from its south-west corner."""
    bx, by = block
    return [(bx, by), (bx + 1, by), (bx + 1, by + 1), (bx, by + 1)]


def _block_loop(block: tuple[int, int], start: tuple[int, int]) -> list[tuple]:
    """The four edges around ``block`` counter-clockwise (the block always on the camera's side),
    starting at its corner ``start``."""
    corners = _corners(block)
    k = corners.index(start)
    ring = corners[k:] + corners[:k]
    return [(ring[i], ring[(i + 1) % 4]) for i in range(4)]


def _district_blocks(d: int) -> list[tuple[int, int]]:
    w = DISTRICT_BLOCKS
    return [(bx, by) for bx in range(w * d, w * d + w) for by in range(w)]


def _section_drive(d: int, n_edges: int, history: list[tuple], looped: set, rng: np.random.Generator) -> list[tuple]:
    """The edges of one drive in district ``d``: a revisit first re-drives two or three consecutive
    streets of an earlier drive there (``history``); then blocks are circled counter-clockwise from
    the node the drive is at, each loop followed by a re-drive of its first street, preferring
    blocks not circled before (``looped``)."""
    blocks = _district_blocks(d)
    edges: list[tuple] = []
    node = None
    if history:
        t = int(rng.integers(len(history)))
        edges.append(history[t])
        for _ in range(int(rng.integers(1, 3))):
            if t + 1 < len(history) and history[t + 1][0] == edges[-1][1]:
                t += 1
                edges.append(history[t])
        node = edges[-1][1]
    while len(edges) < n_edges:
        options = [b for b in blocks if node is None or node in _corners(b)]
        fresh = [b for b in options if b not in looped] or options
        block = fresh[int(rng.integers(len(fresh)))]
        start = node if node is not None else _corners(block)[int(rng.integers(4))]
        loop = _block_loop(block, start)
        looped.add(block)
        edges.extend(loop + loop[:1])
        node = loop[0][1]
    return edges[:n_edges]


def journey_layout(config: WorldConfig, table: StyleTable, seed: int) -> TownLayout:
    """The layout of journey ``seed`` (see the module docstring): ``n_citycentre`` images, one every
    ``route_spacing`` metres along each section's drive (none in junctions unless
    ``junction_views``), ``plan.lengths[t]`` in section ``t`` (:func:`journey_plan`)."""
    plan = journey_plan(config, table, seed)
    m, spacing = len(plan.kinds), config.route_spacing
    pitch = config.block + config.street_width
    nodes = DISTRICT_BLOCKS * m + 1
    rng = np.random.default_rng([int(seed), 42])
    per = np.asarray(plan.lengths, np.int64)
    history: dict[int, list[tuple]] = {d: [] for d in range(m)}
    looped: set = set()
    visits = np.zeros(m, np.int64)
    edge_pass: dict[tuple, int] = {}
    xy, heading, passes, sec, light = [], [], [], [], []
    # frames are taken along the drive every route_spacing metres; without junction views, not
    # within a junction (the camera would look down the cross street, a view of no district)
    margin = 0.0 if config.junction_views else config.street_width / 2 + 1.0
    usable = pitch - 2 * margin
    for t, d in enumerate(plan.schedule):
        n_edges = int(math.ceil((per[t] * spacing) / usable)) + 2
        drive = _section_drive(d, n_edges, history[d], looped, rng)
        history[d].extend(drive)
        section_light = 0 if visits[d] == 0 else int(rng.choice([1, 2]))  # a revisit day: evening or overcast
        visits[d] += 1
        drive_passes: list[int] = []
        for e in drive:
            drive_passes.append(edge_pass.get(e, 0))
            edge_pass[e] = drive_passes[-1] + 1
        p_edge = np.asarray(drive_passes)
        sign_lat = rng.choice([-1.0, 1.0], len(drive))
        sign_yaw = rng.choice([-1.0, 1.0], len(drive))
        s = spacing / 2 + spacing * np.arange(int(len(drive) * pitch / spacing))
        local = s - (s // pitch) * pitch
        s = s[(local >= margin) & (local <= pitch - margin)][: per[t]]
        k = np.minimum((s // pitch).astype(np.int64), len(drive) - 1)
        frac = (s - k * pitch) / pitch
        a = np.array([e[0] for e in drive], np.float64) * pitch
        b = np.array([e[1] for e in drive], np.float64) * pitch
        direction = b - a
        travel = np.arctan2(direction[:, 1], direction[:, 0])
        lat = np.where(p_edge > 0, sign_lat * config.revisit_lateral, 0.0)
        dyaw = np.where(p_edge > 0, sign_yaw * math.radians(config.revisit_yaw_deg), 0.0)
        left = travel[k] + math.pi / 2
        pos = a[k] + direction[k] * frac[:, None]
        pos += np.stack([np.cos(left), np.sin(left)], 1) * (grid.LANE + lat[k])[:, None]
        xy.append(pos)
        heading.append(grid.wrap(left + dyaw[k]))
        passes.append(p_edge[k])
        sec.append(np.full(per[t], t, np.int64))
        light.append(np.full(per[t], section_light, np.int64))
    positions = np.concatenate([np.concatenate(xy), np.full((config.n_citycentre, 1), config.camera_height)], 1)
    headings = np.concatenate(heading)
    n = config.n_citycentre
    base = grid.Layout(
        name="citycentre", grid=nodes, pitch=pitch, block=config.block, street_width=config.street_width,
        themes=np.zeros((nodes + 1, nodes + 1), np.int64), positions=positions, headings=headings,
        passes=np.concatenate(passes), sections=np.concatenate(sec), image_themes=np.zeros(n, np.int64),
        light=np.concatenate(light), light_jitter=rng.uniform(-1, 1, n), occluder=np.full(n, np.inf),
        gt_pairs=grid.ground_truth(positions, headings, config.gt_radius, config.gt_window))
    # every block takes the kind of its strip (the blocks outside the strips: the nearest strip's)
    strip = np.clip((np.arange(-1, nodes) // DISTRICT_BLOCKS), 0, m - 1)
    district_of_block = np.repeat(strip[:, None], nodes + 1, axis=1)
    names = list(dict.fromkeys(plan.kinds))
    kind_of_district = np.array([names.index(k) for k in plan.kinds], np.int64)
    codes, types = block_types(table, kind_of_district[district_of_block], names, np.random.default_rng([int(seed), 43]))
    return finish_layout(base, config, table, codes, types)
