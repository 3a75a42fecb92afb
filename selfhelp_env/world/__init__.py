"""The simulated camera world: towns composed from the MJCF modules and style tables of
``assets/`` (:mod:`~selfhelp_env.world.styles`, :mod:`~selfhelp_env.world.styled_blocks`), procedural
seeded textures (:mod:`~selfhelp_env.world.textures`), a MuJoCo scene rendered off-screen by a
side-facing camera, and the resulting :class:`ImageSet` with poses, town styles, district kinds and
strict and tolerant loop-closure ground truth (:mod:`~selfhelp_env.world.groundtruth`).

Three worlds, one module (or package) each:

- world v3, the journeys world (``layout="journeys"``, the default; :mod:`~selfhelp_env.world.journeys`):
  one shared repository of many district kinds, rendered in shards, and journeys through a few of
  them (cache-key versions :data:`JOURNEYS_VERSION` and ``SHARD_VERSION``);
- world v2, the towns world (``layout="towns"``; :mod:`~selfhelp_env.world.towns`): a repository,
  a route and a college set of seven styles per scenario seed;
- the first results' single-generator world (``layout="legacy"``; :mod:`~selfhelp_env.world.legacy`).

The two earlier worlds' images are keyed by :data:`EARLIER_WORLDS_VERSION` (``"world-v4"``, first
named :data:`WORLD_VERSION`). The towns and journeys worlds share the styled blocks and their scene
(:mod:`~selfhelp_env.world.styled_blocks`) and the street grid (:mod:`~selfhelp_env.world.grid`).

    from selfhelp_env.world import WorldConfig, render_world
    route = render_world("citycentre", WorldConfig.from_preset("tiny"), seed=0)
"""

from __future__ import annotations

from selfhelp_env.world.config import PRESETS, THEMES, WORLD_NAMES, WorldConfig, check_world
from selfhelp_env.world.imageset import (
    EARLIER_WORLDS_VERSION,
    JOURNEYS_VERSION,
    WORLD_VERSION,
    ImageSet,
    build_shard,
    build_world,
    load_collections,
    render_shard,
    render_world,
    shard_key,
    world_key,
)
from selfhelp_env.world.journeys import shard_sizes

__all__ = ["EARLIER_WORLDS_VERSION", "JOURNEYS_VERSION", "PRESETS", "THEMES", "WORLD_NAMES", "WORLD_VERSION", "ImageSet", "WorldConfig",
           "build_shard", "build_world", "check_world", "load_collections", "render_shard", "render_world", "shard_key", "shard_sizes",
           "world_key"]
