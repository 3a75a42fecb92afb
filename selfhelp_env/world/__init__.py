"""The simulated camera world: procedural textures, city layouts (streets of several themes,
parks, plazas, a medieval college), routes with revisits, a MuJoCo scene rendered off-screen by a
side-facing camera, and the resulting :class:`ImageSet` with poses and loop-closure ground truth.

    from selfhelp_env.world import WorldConfig, render_world
    route = render_world("citycentre", WorldConfig.from_preset("tiny"), seed=0)
"""

from __future__ import annotations

from selfhelp_env.world.config import PRESETS, THEMES, WORLD_NAMES, WorldConfig, check_world
from selfhelp_env.world.imageset import WORLD_VERSION, ImageSet, build_world, render_world, world_key

__all__ = ["PRESETS", "THEMES", "WORLD_NAMES", "WORLD_VERSION", "ImageSet", "WorldConfig", "build_world",
           "check_world", "render_world", "world_key"]
