"""The simulated camera world: towns of seven styles composed from the MJCF modules and style
table of ``assets/`` (:mod:`~selfhelp_env.world.styles`, :mod:`~selfhelp_env.world.towns`; the
single-generator world of the first results with ``WorldConfig(layout="legacy")``), procedural
seeded textures, a repository that mixes every style, a route through districts of scheduled
styles with revisits, a MuJoCo scene rendered off-screen by a side-facing camera, and the
resulting :class:`ImageSet` with poses, town styles and strict and tolerant loop-closure ground
truth (:mod:`~selfhelp_env.world.groundtruth`).

    from selfhelp_env.world import WorldConfig, render_world
    route = render_world("citycentre", WorldConfig.from_preset("tiny"), seed=0)
"""

from __future__ import annotations

from selfhelp_env.world.config import PRESETS, THEMES, WORLD_NAMES, WorldConfig, check_world
from selfhelp_env.world.imageset import WORLD_VERSION, ImageSet, build_world, render_world, world_key

__all__ = ["PRESETS", "THEMES", "WORLD_NAMES", "WORLD_VERSION", "ImageSet", "WorldConfig", "build_world",
           "check_world", "render_world", "world_key"]
