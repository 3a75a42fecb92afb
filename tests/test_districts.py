"""The district-kind table (assets/districts.json) and the composable texture generators it uses
(no rendering)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from selfhelp_env.world import textures
from selfhelp_env.world.styles import assets_dir, load_table

FAMILIES = ("business", "terraces", "college", "suburban", "docks", "market", "parkland")


@pytest.fixture(scope="module")
def table():
    return load_table(assets_dir() / "districts.json")


def _street_textures(style: dict, key: str) -> set[str]:
    return {k for b in style["blocks"] if b["type"] == "street" for k in b[key]}


def test_table_loads_with_families_and_unseen_kinds(table):
    assert len(table.styles) >= 35
    fams = {}
    for name in table.styles:
        fams.setdefault(table.family(name), []).append(name)
    assert set(fams) == set(FAMILIES)
    assert all(len(v) >= 5 for v in fams.values())
    assert all(len(name) <= 16 for name in table.styles)  # image style labels are <U16
    assert len(table.unseen) == 7 and sorted(table.family(u) for u in table.unseen) == sorted(FAMILIES)
    assert table.repository_weights == {name: 1.0 for name in table.styles}
    assert {table.family(s) for s in table.college_weights} == {"college", "parkland"}
    assert all(s in table.styles for s in table.route_schedule)


def test_no_two_kinds_share_a_facade_or_ground_texture(table):
    for key in ("facade", "ground"):
        seen: dict[str, str] = {}
        for name, style in table.styles.items():
            for kind in _street_textures(style, key):
                assert kind not in seen, f"{name} and {seen.get(kind)} share the {key} texture {kind}"
                seen[kind] = name
        assert len(seen) >= len(table.styles) - sum(
            1 for s in table.styles.values() if not any(b["type"] == "street" for b in s["blocks"]))


def test_shared_generic_kinds_stay_shared(table):
    recipes = [{r[0] for r in table.recipes([name])} for name in table.styles]
    common = set.intersection(*recipes)
    assert {"asphalt", "marking"} <= common
    assert sum("car_side" in r for r in recipes) > len(recipes) // 2


def _check(img, shape):
    assert img.shape == shape and img.dtype == np.uint8


@pytest.mark.parametrize("wall", sorted(textures.WALLS))
def test_facade_walls_deterministic(wall):
    a = textures.facade(np.random.default_rng(7), wall=wall, window="sash", lintel="keystone", string="floor")
    b = textures.facade(np.random.default_rng(7), wall=wall, window="sash", lintel="keystone", string="floor")
    _check(a, (textures.FACADE, textures.FACADE, 3))
    assert np.array_equal(a, b)
    assert not np.array_equal(a, textures.facade(np.random.default_rng(8), wall=wall, window="sash"))


def test_facade_windows_and_details():
    for window in [*textures.WINDOWS, "ribbon"]:
        img = textures.facade(np.random.default_rng(1), wall="render", window=window, per_bay=2, shutters=True,
                              balcony="rail", box=True, pilasters=12, quoins=True, sign=1.0, alt_window="loading")
        _check(img, (textures.FACADE, textures.FACADE, 3))
    for lintel in ("flat", "keystone", "soldier", "arch", "hood", "pediment", "cornice"):
        _check(textures.facade(np.random.default_rng(2), wall="brick", lintel=lintel, slab=True, fins=10),
               (textures.FACADE, textures.FACADE, 3))


def test_facade_ground_openings_deterministic():
    for name in textures.OPENINGS:
        kw = dict(wall="brick", layout=[name, "door"], fascia="shop", plinth=20, cornice=10)
        a = textures.facade_ground(np.random.default_rng(3), **kw)
        _check(a, (textures.GROUND_H, textures.GROUND_W, 3))
        assert np.array_equal(a, textures.facade_ground(np.random.default_rng(3), **kw))
    with pytest.raises(ValueError, match="opening"):
        textures.facade_ground(np.random.default_rng(0), layout=["moat"])
    with pytest.raises(ValueError, match="wall"):
        textures.facade(np.random.default_rng(0), wall="cheese")


@pytest.mark.parametrize("kind", ["slabs", "herringbone", "basket", "block", "setts", "stripes", "meadow", "pitch",
                                  "deck", "resin", "tactile", "mesh"])
def test_surface_deterministic(kind):
    a = textures.surface(np.random.default_rng(5), kind)
    _check(a, (256, 256, 3))
    assert np.array_equal(a, textures.surface(np.random.default_rng(5), kind))


def test_every_kind_texture_of_the_table_generates(table):
    """One instance of each kind's facade and ground texture (their parameters are valid)."""
    for style in table.styles.values():
        for kind in _street_textures(style, "facade") | _street_textures(style, "ground"):
            rec = table.textures[kind]
            img = textures.GENERATORS[rec["generator"]](np.random.default_rng(0), **rec.get("params", {}))
            assert img.ndim == 3 and img.shape[2] == 3 and img.dtype == np.uint8, kind


def test_table_is_json_with_the_schema_keys():
    raw = json.loads((assets_dir() / "districts.json").read_text())
    assert {"textures", "styles", "unseen", "repository_weights", "college_weights", "route_schedule"} <= set(raw)
    assert all("family" in s for s in raw["styles"].values())
