"""The texture pool: the generators a texture table may name (:data:`GENERATORS`, every
generation's), how many instances a kind keeps, each kind's random stream, and the one pool builder
:func:`make_pool` (memoised per process, stored in the cache when one is given)."""

from __future__ import annotations

import functools
import json
import zlib
from collections.abc import Callable

import numpy as np

from selfhelp_env import _config
from selfhelp_env.world.textures.districts import facade, facade_ground, surface
from selfhelp_env.world.textures.themes import (
    asphalt,
    awning,
    bark,
    brick_facade,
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
    road_marking,
    road_sign,
    roof,
    shopfront,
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

GENERATORS: dict[str, Callable[..., np.ndarray]] = {
    "road": road,
    "brick_facade": brick_facade, "medieval_facade": medieval_facade, "plaster_facade": plaster_facade,
    "modern_facade": modern_facade, "ground_floor": ground_floor, "shopfront": shopfront, "fascia": fascia,
    "awning": awning, "road_sign": road_sign, "car_side": car_side, "car_end": car_end, "foliage": foliage, "hedge": hedge,
    "bark": bark, "flowers": flowers, "grass": grass, "asphalt": asphalt, "paving": paving, "roof": roof,
    "wood": wood, "marking": road_marking, "corrugated_facade": corrugated_facade,
    "warehouse_ground": warehouse_ground, "container_side": container_side, "house_facade": house_facade,
    "house_ground": house_ground, "timber_facade": timber_facade, "roof_tiles": roof_tiles, "metal": metal,
    "concrete": concrete, "facade": facade, "facade_ground": facade_ground, "surface": surface,
}
"""Texture generators a style table may name (``{"generator": name, "params": {...}}``)."""


def n_instances(count: int, share: float) -> int:
    """How many of a kind's ``count`` texture instances ``WorldConfig.texture_share`` keeps (the
    first ones): ``share`` of them, rounded, at least one."""
    return max(1, round(int(count) * float(share)))


def stream_tag(kind: str) -> int:
    """The default random-stream tag of a texture kind: the CRC-32 of its name (adding a kind leaves
    the others' pixels unchanged)."""
    return zlib.crc32(kind.encode())


@functools.lru_cache(maxsize=512)
def _kind_pool(seed: int, tag: int, gen: str, count: int, params: str) -> tuple[np.ndarray, ...]:
    fn = GENERATORS[gen]
    kw = json.loads(params)
    out = tuple(fn(np.random.default_rng([seed, tag, i]), **kw) for i in range(count))
    for img in out:
        img.setflags(write=False)
    return out


#: Version of the stored texture instances (kind ``textures`` of the cache); bump when a generator
#: changes its pixels.
TEXTURES_VERSION = "textures-1"


def _stored_kind_pool(cache, seed: int, tag: int, gen: str, count: int, params: str) -> tuple[np.ndarray, ...]:
    """:func:`_kind_pool` through the cache (one entry per kind, memory-mapped on load): a process
    that builds a scene loads the instances another process synthesised."""
    key = _config.config_key(TEXTURES_VERSION, int(seed), int(tag), gen, int(count), params)
    arrays, _ = cache.get_or_build(
        "textures", key, lambda: ({f"i{i}": img for i, img in enumerate(_kind_pool(seed, tag, gen, count, params))}, {}),
        mmap=True)
    return tuple(arrays[f"i{i}"] for i in range(count))


def make_pool(seed: int, recipes: tuple[tuple[str, str, int, str], ...],
              tags: dict[str, int] | None = None, cache=None) -> dict[str, list[np.ndarray]]:
    """The texture pool ``{kind: [instance images]}`` of ``recipes`` ``(kind, generator, count,
    params_json)``: instance ``i`` of a kind is drawn from its own stream ``[seed, tag, i]``, with
    ``tag`` from ``tags`` or :func:`stream_tag`. Memoised per kind and process, so worlds sharing
    a seed share the textures of the kinds they share, and stored in ``cache`` (a
    :class:`~selfhelp_env.cache.Cache`) when one is given; the images are read-only. A
    ``car_side`` kind is also cut once into the two boxes of a car, ``car_body`` and ``car_cabin``."""
    tags = tags or {}
    stored = cache is not None and getattr(cache, "enabled", False)
    pool: dict[str, list[np.ndarray]] = {}
    for kind, gen, count, params in recipes:
        args = (int(seed), int(tags.get(kind, stream_tag(kind))), gen, int(count), params)
        pool[kind] = list(_stored_kind_pool(cache, *args) if stored else _kind_pool(*args))
    if "car_side" in pool:  # cars are two boxes: lower body and cabin
        pool["car_body"] = [np.ascontiguousarray(c[58:192]) for c in pool["car_side"]]
        pool["car_cabin"] = [np.ascontiguousarray(c[6:64, 104:446]) for c in pool["car_side"]]
    return pool
