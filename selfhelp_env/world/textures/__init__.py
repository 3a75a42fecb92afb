"""Procedural, seeded textures (numpy + OpenCV drawing), one generator per surface kind.

Every generator takes a ``numpy.random.Generator`` and returns an ``(H, W, 3) uint8`` RGB image
whose row 0 is the top of the surface. Textures are built into *pools* (a few instances per
kind); per-instance variety in the city comes from drawing an instance from the pool and a
geom tint, which keeps a model far below MuJoCo's 1,000 textures / 1,000 materials.

Texture character is chosen for the bag-of-words stages: brick, medieval stone and foliage are
irregular, granular, earthy (many small blob-like keypoints); modern glass/steel, shop fascias,
road signs and cars are regular, saturated, straight-edged and lettered.

Facade textures span two bays by two storeys (7 m x 7 m at the default sizes); ground-floor
textures span two bays by one storey.

The generators come in three generations, one module each, and every world's texture table may
name any of them (:data:`GENERATORS`):

- :mod:`~selfhelp_env.world.textures.themes`: the first world's themed surfaces (the legacy
  world's pool), reused by the later worlds for vegetation, ground, furniture and cars;
- :mod:`~selfhelp_env.world.textures.towns`: what the town styles of the towns world
  (world-v4) added;
- :mod:`~selfhelp_env.world.textures.districts`: the composable facades, ground floors and
  surfaces of the journeys world's district kinds.

:mod:`~selfhelp_env.world.textures.drawing` holds what they share, and
:mod:`~selfhelp_env.world.textures.pool` the one pool builder. This package re-exports every
public name of them (``from selfhelp_env.world import textures; textures.facade(...)``).
"""

from __future__ import annotations

from selfhelp_env.world.textures.districts import OPENINGS, PALETTE, WALLS, WINDOWS, facade, facade_ground, surface
from selfhelp_env.world.textures.drawing import FACADE, GROUND_H, GROUND_W
from selfhelp_env.world.textures.pool import GENERATORS, TEXTURES_VERSION, make_pool, n_instances, stream_tag
from selfhelp_env.world.textures.pool import _kind_pool as _kind_pool
from selfhelp_env.world.textures.pool import _stored_kind_pool as _stored_kind_pool
from selfhelp_env.world.textures.themes import (
    BRICK_COLOURS,
    asphalt,
    awning,
    bark,
    brick_facade,
    brick_wall,
    car_end,
    car_side,
    fascia,
    flowers,
    foliage,
    grass,
    ground_floor,
    hedge,
    medieval_facade,
    modern_facade,
    paving,
    plaster_facade,
    plaster_wall,
    road_marking,
    road_sign,
    roof,
    shopfront,
    stone_wall,
    wood,
)
from selfhelp_env.world.textures.towns import (
    concrete,
    container_side,
    corrugated_facade,
    house_facade,
    house_ground,
    metal,
    road,
    roof_tiles,
    timber_facade,
    warehouse_ground,
)

__all__ = [
    # drawing: tile sizes
    "FACADE", "GROUND_H", "GROUND_W",
    # the first generation (the first world's themes)
    "BRICK_COLOURS", "asphalt", "awning", "bark", "brick_facade", "brick_wall", "car_end", "car_side", "fascia",
    "flowers", "foliage", "grass", "ground_floor", "hedge", "medieval_facade", "modern_facade", "paving",
    "plaster_facade", "plaster_wall", "road_marking", "road_sign", "roof", "shopfront", "stone_wall", "wood",
    # the second generation (the towns world's styles)
    "concrete", "container_side", "corrugated_facade", "house_facade", "house_ground", "metal", "road",
    "roof_tiles", "timber_facade", "warehouse_ground",
    # the third generation (the journeys world's district kinds)
    "OPENINGS", "PALETTE", "WALLS", "WINDOWS", "facade", "facade_ground", "surface",
    # the pool
    "GENERATORS", "TEXTURES_VERSION", "make_pool", "n_instances", "stream_tag",
]
