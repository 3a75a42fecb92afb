"""The legacy world's texture pool: its kinds as recipes of the shared generators
(:data:`selfhelp_env.world.textures.GENERATORS`), built by the one pool builder
:func:`selfhelp_env.world.textures.make_pool`. Each kind's stream tag is its index in
:data:`LEGACY_RECIPES`, which keeps the pixels of the first results."""

from __future__ import annotations

import json

import numpy as np

from selfhelp_env.world import textures

#: ``(kind, generator, instances, params)`` of the legacy pool, in stream-tag order.
LEGACY_RECIPES: tuple[tuple[str, str, int, dict], ...] = (
    ("facade_brick", "brick_facade", 6, {}),
    ("facade_medieval", "medieval_facade", 5, {}),
    ("facade_plaster", "plaster_facade", 5, {}),
    ("facade_modern", "modern_facade", 6, {}),
    ("ground_brick", "ground_floor", 4, {"theme": "brick"}),
    ("ground_medieval", "ground_floor", 3, {"theme": "medieval"}),
    ("ground_plaster", "ground_floor", 3, {"theme": "plaster"}),
    ("ground_modern", "ground_floor", 4, {"theme": "modern"}),
    ("ground_shops", "shopfront", 8, {}),
    ("fascia", "fascia", 14, {}),
    ("awning", "awning", 4, {}),
    ("road_sign", "road_sign", 10, {}),
    ("car_side", "car_side", 7, {}),
    ("car_end", "car_end", 1, {}),
    ("foliage", "foliage", 4, {}),
    ("hedge", "hedge", 2, {}),
    ("bark", "bark", 2, {}),
    ("flowers", "flowers", 2, {}),
    ("grass", "grass", 2, {}),
    ("asphalt", "asphalt", 1, {}),
    ("paving", "paving", 2, {"kind": "slabs"}),
    ("setts", "paving", 2, {"kind": "setts"}),
    ("gravel", "paving", 1, {"kind": "gravel"}),
    ("roof", "roof", 2, {}),
    ("wood", "wood", 1, {}),
    ("marking", "marking", 1, {}),
)
LEGACY_KINDS = tuple(r[0] for r in LEGACY_RECIPES)


def legacy_pool(seed: int, kinds: tuple[str, ...] | None = None, share: float = 1.0,
                cache=None) -> dict[str, list[np.ndarray]]:
    """The legacy pool (``kinds``: a subset, default all) with ``share`` of each kind's instances
    (:func:`~selfhelp_env.world.textures.n_instances`), stored in ``cache`` if given."""
    recipes = tuple((kind, gen, textures.n_instances(count, share), json.dumps(params, sort_keys=True))
                    for kind, gen, count, params in LEGACY_RECIPES if kinds is None or kind in kinds)
    return textures.make_pool(seed, recipes, tags={kind: i for i, kind in enumerate(LEGACY_KINDS)}, cache=cache)
