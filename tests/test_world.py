"""Tests of the simulated camera world (tiny preset only): the journeys world (world v3, the default)
and the earlier worlds (``layout="towns"``, world-v4, and ``layout="legacy"``)."""

from __future__ import annotations

import math
import multiprocessing
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from selfhelp_env.cache import Cache
from selfhelp_env.world import (
    THEMES,
    WORLD_NAMES,
    ImageSet,
    WorldConfig,
    build_world,
    render_shard,
    render_world,
    styled_blocks,
    towns,
)
from selfhelp_env.world.grid import ground_truth
from selfhelp_env.world.groundtruth import pose_pairs
from selfhelp_env.world.styles import load_table


@pytest.fixture(scope="module")
def tiny() -> WorldConfig:
    return WorldConfig.from_preset("tiny")


@pytest.fixture(scope="module")
def tiny_towns() -> WorldConfig:
    return WorldConfig.from_preset("tiny", layout="towns")


@pytest.fixture(scope="module")
def route_cache(tiny_scenario, tiny_cache):
    return tiny_cache  # the session cache, where the tiny scenario fixture rendered the same worlds


@pytest.fixture(scope="module")
def route(tiny, route_cache) -> ImageSet:
    return render_world("citycentre", tiny, 0, cache=Cache(route_cache))


@pytest.fixture(scope="module")
def worlds(tiny, route_cache) -> dict:
    """The first repository shard and the college set of the tiny journeys world."""
    return {"urban": render_shard(tiny, 0, cache=Cache(route_cache)), "college": render_world("college", tiny, 0, cache=Cache(route_cache))}


@pytest.fixture(scope="module")
def legacy() -> WorldConfig:
    return WorldConfig.from_preset("tiny", layout="legacy", n_urban=24, n_college=12)


@pytest.fixture(scope="module")
def stats_sets(legacy) -> dict:
    """The legacy (single-generator) repository and college sets, with their build statistics."""
    out = {}
    for name in ("urban", "college"):
        stats: dict = {}
        out[name] = (build_world(name, legacy, 0, stats=stats), stats)
    return out


def test_imageset_contract(route, tiny):
    n = tiny.n_citycentre
    assert len(route) == n
    assert route.name == "citycentre"
    assert route.images.shape == (n, tiny.height, tiny.width, 3) and route.images.dtype == np.uint8
    assert route.positions.shape == (n, 3) and route.positions.dtype == np.float64
    assert np.allclose(route.positions[:, 2], tiny.camera_height)
    assert route.headings.shape == (n,) and np.all(np.abs(route.headings) <= math.pi + 1e-9)
    assert np.array_equal(route.ids, np.arange(n))
    assert route.passes.dtype == np.int64 and route.passes.min() == 0 and route.passes.max() >= 1
    assert route.sections.min() == 0 and route.sections.max() == tiny.n_sections - 1
    assert np.all(np.diff(route.sections) >= 0)
    table = load_table(layout="journeys")
    assert set(route.kinds) <= set(table.names) and len(set(route.kinds)) == tiny.journey_kinds
    assert set(route.styles) == {table.family(k) for k in route.kinds}
    assert route.gt_pairs.ndim == 2 and route.gt_pairs.shape[1] == 2 and route.gt_pairs.dtype == np.int64
    assert len(route.gt_pairs) > 0


def test_same_seed_bit_identical(route, tiny):
    again = build_world("citycentre", tiny, 0)
    assert np.array_equal(again.tolerant_pairs, route.tolerant_pairs) and np.array_equal(again.styles, route.styles)
    assert np.array_equal(again.images, route.images)
    assert np.array_equal(again.positions, route.positions)
    assert np.array_equal(again.gt_pairs, route.gt_pairs)


def test_other_seed_other_city(route, tiny):
    other = render_world("citycentre", tiny, 1, cache=Cache(enabled=False))
    assert not np.allclose(other.positions, route.positions)
    diff = np.abs(other.images.astype(np.int16) - route.images.astype(np.int16)).mean()
    assert diff > 10.0


def test_ground_truth_pairs(route, tiny):
    i, j = route.gt_pairs[:, 0], route.gt_pairs[:, 1]
    assert np.all(i > j)
    assert np.all(i - j > tiny.gt_window), "consecutive frames are not loop closures"
    dist = np.linalg.norm(route.positions[i] - route.positions[j], axis=1)
    assert np.all(dist < tiny.gt_radius)
    assert np.all(np.cos(route.headings[i] - route.headings[j]) > math.cos(math.radians(45)))
    assert np.all(route.passes[i] >= 1)
    # complete: every same-side pair within the radius and outside the window is listed
    n = len(route)
    ii, jj = np.tril_indices(n, -1)
    d = np.linalg.norm(route.positions[ii] - route.positions[jj], axis=1)
    same = np.cos(route.headings[ii] - route.headings[jj]) > math.cos(math.radians(45))
    expect = (d < tiny.gt_radius) & same & (ii - jj > tiny.gt_window)
    assert int(expect.sum()) == len(route.gt_pairs)


def test_journey_loop_closures_within_and_across_sections(route, tiny):
    # every district of the journey and every section has queries with a (tolerant) true match;
    # some true matches are in the same section, some in an earlier one
    has = np.zeros(len(route), bool)
    has[route.tolerant_pairs[:, 0]] = True
    assert np.all(np.bincount(route.sections[has], minlength=tiny.n_sections) > 0)
    assert set(route.kinds[route.tolerant_pairs[:, 0]].tolist()) == set(route.kinds.tolist())
    i, j = route.tolerant_pairs[:, 0], route.tolerant_pairs[:, 1]
    assert np.any(route.sections[i] == route.sections[j]) and np.any(route.sections[i] > route.sections[j])
    # revisits are offset: not pixel copies of the first visit; later days in other light
    a, b = route.gt_pairs[0]
    assert np.linalg.norm(route.positions[a, :2] - route.positions[b, :2]) > 0.0
    assert not np.array_equal(route.images[a], route.images[b])
    from selfhelp_env.world.journeys import journey_layout, journey_plan

    table = load_table(layout="journeys")
    lay = journey_layout(tiny, table, 0)
    plan = journey_plan(tiny, table, 0)
    first = {d: plan.schedule.index(d) for d in set(plan.schedule)}
    for t, d in enumerate(plan.schedule):
        day = lay.light[lay.sections == t]
        assert np.all(day == day[0]) and (day[0] == 0) == (t == first[d])


def test_revisits_in_every_district_of_the_towns_route(tiny_towns):
    # world v2: the drive circles a block and re-drives a street of it every one or two blocks, so
    # every scheduled style's district (not every section) has loop closures
    route = build_world("citycentre", tiny_towns, 0)
    sched = towns.route_styles(tiny_towns, load_table())
    revisit_styles = set(route.styles[route.gt_pairs[:, 0]].tolist())
    assert len(revisit_styles) >= 2 and revisit_styles <= set(sched)
    assert route.passes.max() >= 1
    i, j = route.gt_pairs[0]
    assert np.linalg.norm(route.positions[i, :2] - route.positions[j, :2]) > 0.0
    assert not np.array_equal(route.images[i], route.images[j])


def test_ground_truth_helper_excludes_other_side_and_window():
    pos = np.array([[0.0, 0, 1.6], [0.5, 0, 1.6], [0.2, 0, 1.6], [0.1, 0, 1.6], [9.0, 0, 1.6]])
    head = np.array([0.0, 0.0, math.pi, 0.1, 0.0])
    gt = ground_truth(pos, head, radius=1.0, window=1)
    # (1,0) consecutive, (2,*) other side, (3,0) ok, (3,1) ok, (3,2) other side, 4 far away
    assert gt.tolist() == [[3, 0], [3, 1]]


def test_pose_pairs_heading_tolerance_and_window():
    pos = np.array([[0.0, 0, 1.6], [0.5, 0, 1.6], [0.2, 0, 1.6], [0.1, 0, 1.6], [9.0, 0, 1.6]])
    head = np.array([0.0, 0.0, math.radians(50.0), 0.1, 0.0])
    assert pose_pairs(pos, head, 1.0, 45.0, window=1).tolist() == [[3, 0], [3, 1]]
    # a wider heading tolerance takes the 50-degree view in; window 0 takes the consecutive pair
    assert pose_pairs(pos, head, 1.0, 60.0, window=1).tolist() == [[2, 0], [3, 0], [3, 1]]
    assert [1, 0] in pose_pairs(pos, head, 1.0, 45.0, window=0).tolist()
    assert pose_pairs(pos, head, 10.0, 45.0).shape == (7, 2)  # the 6 pairs of views 0, 1, 3, 4 and (3, 2): 44.3 deg
    with pytest.raises(ValueError, match="radius="):
        pose_pairs(pos, head, 0.0)
    with pytest.raises(ValueError, match="max_heading_deg="):
        pose_pairs(pos, head, 1.0, 200.0)


def test_tolerant_ground_truth_contains_the_strict_one(route, tiny):
    strict = {tuple(p) for p in route.gt_pairs.tolist()}
    tolerant = {tuple(p) for p in route.tolerant_pairs.tolist()}
    assert strict < tolerant, "the tolerant ground truth must add the neighbours of true revisits"
    assert tiny.gt_tolerance_radius >= tiny.gt_radius + tiny.route_spacing + tiny.revisit_lateral
    expect = pose_pairs(route.positions, route.headings, tiny.gt_tolerance_radius, tiny.gt_tolerance_deg, tiny.gt_window)
    assert np.array_equal(route.tolerant_pairs, expect)
    assert route.styles.shape == (len(route),) and route.styles.dtype.kind == "U"
    with pytest.raises(ValueError, match="gt_tolerance_radius="):
        WorldConfig.from_preset("tiny", gt_tolerance_radius=1.0)


@pytest.mark.xdist_group("legacy_worlds")  # one worker builds stats_sets
def test_nothing_black_or_flat(route, worlds, stats_sets):
    for s in [route, *worlds.values()] + [v[0] for v in stats_sets.values()]:
        mean = s.images.reshape(len(s), -1).mean(1)
        std = s.images.reshape(len(s), -1).std(1)
        assert mean.min() > 40, f"{s.name}: a dark image (mean {mean.min():.1f})"
        assert std.min() > 15, f"{s.name}: a flat image (std {std.min():.1f})"
        black = (s.images.max(axis=3) < 10).reshape(len(s), -1).mean(1)
        assert black.max() < 0.2, f"{s.name}: an image with {black.max():.0%} black pixels"


@pytest.mark.xdist_group("legacy_worlds")  # one worker builds stats_sets
def test_legacy_world_themes(stats_sets, legacy):
    urban, college = stats_sets["urban"][0], stats_sets["college"][0]
    assert set(college.themes) <= {"medieval", "park"} and {"medieval", "park"} <= set(college.themes)
    assert "medieval" not in set(urban.themes)
    assert len(set(urban.themes) & {"brick", "modern", "plaster", "shops"}) >= 2
    from selfhelp_env.world.legacy.layout import make_layout

    blocks = {THEMES[t] for t in np.unique(make_layout("urban", WorldConfig.from_preset("tiny", layout="legacy"), 0).themes)}
    assert blocks == {"brick", "modern", "plaster", "shops", "park", "plaza"}
    assert np.array_equal(urban.styles, urban.themes)  # legacy: the styles are the themes
    for s in (urban, college):
        assert len(s.gt_pairs) == 0 and np.all(s.sections == 0) and np.all(s.passes == 0)
    # repository images 10 m apart along the streets: no two closer than the spacing
    d = np.linalg.norm(urban.positions[:, None, :2] - urban.positions[None, :, :2], axis=2)
    np.fill_diagonal(d, np.inf)
    assert d.min() >= 0.99 * legacy.repo_spacing
    # the legacy world has its own cache key (and is what the first results were rendered from)
    from selfhelp_env.world import world_key

    assert world_key("urban", legacy, 0) != world_key("urban", WorldConfig.from_preset("tiny", layout="towns", n_urban=24,
                                                                                   n_college=12), 0)


@pytest.mark.xdist_group("legacy_worlds")  # one worker builds stats_sets
def test_model_limits(stats_sets):
    for _, stats in stats_sets.values():
        assert stats["ntex"] < 1000 and stats["nmat"] < 1000
        assert stats["ngeom"] > 100


def test_cache_round_trip(tiny, tmp_path, monkeypatch):
    cache = Cache(tmp_path)
    first = render_world("college", tiny.__class__.from_preset("tiny", n_college=3), 0, cache=cache)
    import selfhelp_env.world.imageset as imageset

    def boom(*a, **k):
        raise AssertionError("rendered again instead of loading the cache")

    monkeypatch.setattr(imageset, "build_world", boom)
    second = render_world("college", tiny.__class__.from_preset("tiny", n_college=3), 0, cache=cache)
    for field in ("images", "positions", "headings", "ids", "passes", "sections", "themes", "gt_pairs", "tolerant_pairs", "styles"):
        a, b = getattr(first, field), getattr(second, field)
        assert a.dtype == b.dtype and np.array_equal(a, b), field
    assert second.themes.dtype.kind == "U"


@pytest.mark.parametrize(
    "call, arg",
    [
        (lambda c: render_world("mars", c, 0), "name"),
        (lambda c: WorldConfig.from_preset("huge"), "preset"),
        (lambda c: WorldConfig.from_preset("tiny", width=8), "width"),
        (lambda c: WorldConfig.from_preset("tiny", height=0), "height"),
        (lambda c: WorldConfig.from_preset("tiny", width=160.5), "width"),
        (lambda c: WorldConfig.from_preset("tiny", n_citycentre=3), "n_citycentre"),
        (lambda c: render_world("citycentre", c, -1), "seed"),
        (lambda c: render_world("urban", c, 0), "urban"),  # the journeys world's repository is sharded
        (lambda c: render_shard(c, 2), "shard"),
        (lambda c: WorldConfig.from_preset("tiny", journey_kinds=0), "journey_kinds"),
        (lambda c: WorldConfig.from_preset("tiny", shard_size=4), "shard_size"),
    ],
)
def test_bad_arguments_raise_value_error(tiny, call, arg):
    with pytest.raises(ValueError, match=rf"\b{arg}=|{arg}'s repository|world's repository"):
        call(tiny)


def test_spawn_worker_renders(route, tiny):
    small = WorldConfig.from_preset("tiny", n_college=3)
    here = render_world("college", small, 0, cache=Cache(enabled=False))
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(1) as pool:
        out = pool.apply(render_world, ("college", small, 0), {"cache": Cache(enabled=False)})
    assert out.images.shape == (3, small.height, small.width, 3)
    assert out.images.std() > 15
    assert np.array_equal(out.images, here.images)  # the same pixels in another process


FORK_SCRIPT = textwrap.dedent(
    """
    import os, sys
    from selfhelp_env.cache import Cache
    from selfhelp_env.world import WorldConfig, render_world
    cfg = WorldConfig.from_preset("tiny", n_college=2, width=64, height=48)
    render_world("college", cfg, 0, cache=Cache(enabled=False))   # creates a GL context here
    pid = os.fork()
    if pid == 0:
        try:
            render_world("college", cfg, 1, cache=Cache(enabled=False))
        except RuntimeError as exc:
            ok = "spawn" in str(exc) and "fork" in str(exc)
            os._exit(0 if ok else 3)
        os._exit(4)  # rendered without an error: not expected
    _, status = os.waitpid(pid, 0)
    sys.exit(os.waitstatus_to_exitcode(status))
    """
)


def test_fork_after_render_raises_instead_of_hanging():
    try:
        proc = subprocess.run([sys.executable, "-c", FORK_SCRIPT], capture_output=True, text=True, timeout=120)
    except subprocess.TimeoutExpired:
        pytest.fail("rendering after fork hung instead of raising")
    assert proc.returncode == 0, proc.stderr[-2000:]


def test_sheet_cli(tmp_path, route, worlds, route_cache):
    import cv2

    from selfhelp_env.cli import main

    out = tmp_path / "sheet.png"
    assert main(["sheet", "--world", "citycentre", "--preset", "tiny", "--seed", "0", "--out", str(out),
                 "--cache-dir", str(route_cache)]) == 0  # the route fixture's cache: no re-render
    img = cv2.imread(str(out))
    assert img is not None and img.shape[0] > 4 * 120 and img.shape[1] > 4 * 160
    assert main(["sheet", "--world", "nowhere", "--out", str(out)]) == 2
    per = tmp_path / "styles.png"
    assert main(["sheet", "--world", "urban", "--preset", "tiny", "--per-style", "--out", str(per),
                 "--cache-dir", str(route_cache)]) == 0  # shard 0 of the repository, a row per district kind
    img = cv2.imread(str(per))
    assert img.shape[0] > len(set(worlds["urban"].kinds)) * 120
    assert main(["sheet", "--world", "urban", "--shard", "9", "--preset", "tiny", "--out", str(per), "--no-cache"]) == 2


def test_sheet_refuses_an_unknown_extension_before_rendering(tmp_path, capsys, monkeypatch):
    import selfhelp_env.world.imageset as imageset
    from selfhelp_env.cli import main

    monkeypatch.setattr(imageset, "build_world", lambda *a, **k: pytest.fail("rendered before checking --out"))
    assert main(["sheet", "--out", str(tmp_path / "x.txt"), "--no-cache"]) == 2
    err = capsys.readouterr().err
    assert "--out=" in err and ".png" in err and ".jpg" in err


def test_world_names():
    assert WORLD_NAMES == ("urban", "college", "citycentre")
    assert THEMES == ("brick", "modern", "medieval", "plaster", "shops", "park", "plaza")


# --------------------------------------------------------------------------- world v2: towns of many styles
def test_style_table_has_distinct_styles():
    table = load_table()
    assert len(table.names) >= 6
    parts = {}
    for name, style in table.styles.items():
        mods = {u["module"] for b in style["blocks"] for k in ("roof", "facade_modules", "front", "kerb", "interior", "centre")
                for u in b.get(k, [])}
        facades = {kind for b in style["blocks"] if b["type"] == "street" for kind in b["facade"] + b["ground"]}
        parts[name] = (frozenset(mods), frozenset(facades))
    for a in parts:
        for b in parts:
            if a < b:
                assert parts[a][0] != parts[b][0], f"styles {a} and {b} use the same modules"
                assert parts[a][1] != parts[b][1] or not parts[a][1], f"styles {a} and {b} use the same facades"
    # every module is a compiled MJCF with geoms and texture-kind materials
    assert all(len(m) > 0 for m in table.modules.values())
    gable = table.modules["roof_gable"]
    assert np.allclose(np.abs(gable.mat[0, 1:, 1]), [math.cos(math.radians(36.87)), math.sin(math.radians(36.87))], atol=1e-3)


def test_repository_style_mixture_follows_the_weights():
    table = load_table()
    cfg = WorldConfig.from_preset("small", layout="towns")
    lay = towns.make_layout("urban", cfg, 0, table)
    w = np.array([table.repository_weights[s] for s in table.names])
    share = np.array([(lay.image_styles == s).mean() for s in table.names])
    assert np.all(np.abs(share - w / w.sum()) < 0.03), dict(zip(table.names, share.round(3), strict=True))
    route = set(towns.route_styles(cfg, table))
    assert np.isin(lay.image_styles, list(route)).mean() < 0.5  # the route's styles are a minority
    other = WorldConfig.from_preset("small", layout="towns", repository_weights={"docks": 3.0, "business": 1.0})
    lay2 = towns.make_layout("urban", other, 0, table)
    assert set(lay2.image_styles) == {"docks", "business"}
    assert abs((lay2.image_styles == "docks").mean() - 0.75) < 0.03


def test_route_sections_follow_the_schedule():
    table = load_table()
    cfg = WorldConfig.from_preset("small", layout="towns", route_schedule=("suburban", "docks"))
    lay = towns.make_layout("citycentre", cfg, 0, table)
    sched = towns.route_styles(cfg, table)
    assert sched == ("suburban",) * 5 + ("docks",) * 5
    on = np.array([lay.image_styles[i] == sched[lay.sections[i]] for i in range(len(lay.sections))])
    assert on.mean() > 0.6
    assert np.all(lay.image_styles[lay.sections == 0] == "suburban")
    assert (lay.image_styles[lay.sections == cfg.n_sections - 1] == "docks").mean() > 0.5
    for style in ("suburban", "docks"):  # every district has loop closures
        assert np.any(lay.image_styles[lay.gt_pairs[:, 0]] == style)
    with pytest.raises(ValueError, match="route_schedule="):
        render_world("citycentre", WorldConfig.from_preset("tiny", layout="towns", route_schedule=("atlantis",)), 0,
                     cache=Cache(enabled=False))


def test_revisits_see_other_parked_cars(tiny):
    from selfhelp_env.world.imageset import make_world_scene

    _, spec = make_world_scene("citycentre", tiny, 0)
    masks = spec.geom_passmask
    cars = masks != towns.ALL_PASSES
    assert cars.any() and np.any(masks[cars] & 1) and np.any((masks[cars] & 1) == 0)
    assert np.any(((masks[cars] >> 1) & 1) != (masks[cars] & 1))  # pass 1 differs from pass 0


TOY_MODULE = """<mujoco model="toy_tower">
  <asset><material name="slot_trim"/></asset>
  <worldbody><body pos="0 0 0"><geom type="box" size="1.2 1.2 4" pos="0 2 4" rgba="1 0 0 1" material="slot_trim"/></body></worldbody>
</mujoco>"""


def test_a_new_style_is_asset_files_only(tmp_path):
    import json

    src = load_table().path
    table = json.loads(src.read_text())
    (tmp_path / "modules").mkdir()
    (tmp_path / "modules" / "toy_tower.xml").write_text(TOY_MODULE)
    table["styles"] = {"toyland": {
        "label": "a toy town", "slots": {"trim": "lantern"}, "pavement": "paving",
        "blocks": [{"type": "open", "p": 1.0, "theme": "toys", "ground": "grass",
                    "interior": [{"module": "toy_tower", "every": 6.0, "p": 1.0}],
                    "front": [{"module": "toy_tower", "every": 4.0, "p": 1.0, "y": 2.0}], "kerb": []}]}}
    table["repository_weights"] = {"toyland": 1.0}
    table["college_weights"] = {"toyland": 1.0}
    table["route_schedule"] = ["toyland"]
    path = tmp_path / "styles.json"
    path.write_text(json.dumps(table))
    cfg = WorldConfig.from_preset("tiny", layout="towns", style_table=str(path), n_urban=6, width=96, height=72)
    s = render_world("urban", cfg, 0, cache=Cache(enabled=False))
    assert set(s.styles) == {"toyland"} and set(s.themes) == {"toys"}
    red = (s.images[..., 0] > 150) & (s.images[..., 1] < 60) & (s.images[..., 2] < 60)
    assert red.mean(axis=(1, 2)).max() > 0.05, "the new module's red towers are not in the images"
    bad = dict(table, route_schedule=["nowhere"])
    path.write_text(json.dumps(bad))
    with pytest.raises(ValueError, match="route_schedule"):
        render_world("urban", cfg, 0, cache=Cache(enabled=False))


def test_mujoco_gl_empty_counts_as_unset():
    env = dict(os.environ, MUJOCO_GL="", PYOPENGL_PLATFORM="")
    out = subprocess.run([sys.executable, "-c", "import os, selfhelp_env; print(os.environ['MUJOCO_GL'], os.environ['PYOPENGL_PLATFORM'])"],
                         capture_output=True, text=True, env=env, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split() == ["egl", "egl"]


USER_CONTEXT_FORK = textwrap.dedent(
    """
    import os, sys
    IMPORT_FIRST = sys.argv[1] == "1"
    os.environ["MUJOCO_GL"] = "egl"; os.environ["PYOPENGL_PLATFORM"] = "egl"
    if IMPORT_FIRST:
        import selfhelp_env
    import mujoco
    m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size="1"/></worldbody></mujoco>')
    r = mujoco.Renderer(m, 32, 32); r.render(); r.close()   # the user's own context, not the package's
    pid = os.fork()
    if pid == 0:
        from selfhelp_env.cache import Cache
        from selfhelp_env.world import WorldConfig, render_world
        try:
            render_world("college", WorldConfig.from_preset("tiny", n_college=2, width=64, height=48), 1, cache=Cache(enabled=False))
        except RuntimeError as exc:
            os._exit(0 if "spawn" in str(exc) and "fork" in str(exc) else 3)
        os._exit(4)
    _, status = os.waitpid(pid, 0)
    sys.exit(os.waitstatus_to_exitcode(status))
    """
)


@pytest.mark.parametrize("import_first", ["1", "0"])
def test_fork_after_a_user_gl_context_raises(import_first):
    try:
        proc = subprocess.run([sys.executable, "-c", USER_CONTEXT_FORK, import_first], capture_output=True, text=True, timeout=120)
    except subprocess.TimeoutExpired:
        pytest.fail("rendering after fork (user's context) hung instead of raising")
    assert proc.returncode == 0, proc.stderr[-2000:]


def test_coarse_texture_repeats_keep_big_cities_under_the_material_limit():
    # the paper preset's repository needs more than MuJoCo's 1,000 materials on the fine repeat
    # grid; build_scene retries on coarser geometric grids (same draws)
    assert np.allclose([styled_blocks._q_coarse(r, 1) for r in (0.5, 1.0, 1.3, 3.0, 11.0)], [0.5, 1.0, 2 ** 0.5, 2 ** 1.5, 2 ** 3.5])
    assert [styled_blocks._q_coarse(r, 2) for r in (0.7, 3.0, 11.0)] == [0.5, 4.0, 8.0]
    assert len({styled_blocks._q_coarse(r, 3) for r in np.linspace(0.5, 30, 200)}) <= 4


def test_the_split_modules_keep_every_import_path():
    """world/ is split by world (towns.py, journeys.py and the shared styled_blocks.py) and the
    textures by generation (world/textures/): the old names are the same objects, and the earlier
    worlds' cache-key version keeps its string."""
    from selfhelp_env import world
    from selfhelp_env.world import imageset, journeys, textures
    from selfhelp_env.world.textures import GENERATORS, districts, drawing, pool, themes
    from selfhelp_env.world.textures import towns as town_textures

    for name in ("TownLayout", "block_types", "finish_layout", "layout_styles", "build_scene", "ALL_PASSES", "CUBE_KINDS"):
        assert getattr(towns, name) is getattr(styled_blocks, name)
    assert journeys.TownLayout is styled_blocks.TownLayout
    assert GENERATORS is pool.GENERATORS and textures.make_pool is pool.make_pool and textures._kind_pool is pool._kind_pool
    assert textures.facade is districts.facade and textures.brick_facade is themes.brick_facade
    assert textures.metal is town_textures.metal and textures.FACADE == drawing.FACADE == 512
    defined = {id(v) for m in (themes, town_textures, districts) for v in vars(m).values() if callable(v)}
    assert all(id(fn) in defined for fn in GENERATORS.values())
    assert world.WORLD_VERSION == world.EARLIER_WORLDS_VERSION == imageset.WORLD_VERSION == "world-v4"
    assert textures.TEXTURES_VERSION == "textures-1"


def test_texture_share_keeps_the_first_instances_and_is_checked():
    from selfhelp_env.world import textures
    from selfhelp_env.world.imageset import texture_pool
    from selfhelp_env.world.legacy.textures import legacy_pool

    table = load_table()
    full = {r[0]: r for r in table.recipes(table.names)}
    assert all(textures.n_instances(r[2], 0.25) == max(1, round(r[2] * 0.25)) for r in full.values())
    assert full["ribbon"][2] == 6 and textures.n_instances(6, 0.25) == 2
    few = texture_pool("urban", 5, (full["ribbon"],), share=0.25)["ribbon"]
    many = texture_pool("urban", 5, (full["ribbon"],))["ribbon"]
    assert len(few) == 2 and len(many) == 6
    assert all(np.array_equal(a, b) for a, b in zip(few, many, strict=False))  # the same first instances
    assert not np.array_equal(many[0], many[1])
    legacy_few = legacy_pool(3, ("car_side",), share=0.25)["car_side"]
    legacy_all = legacy_pool(3, ("car_side",))["car_side"]
    assert 1 <= len(legacy_few) < len(legacy_all)
    assert all(np.array_equal(a, b) for a, b in zip(legacy_few, legacy_all, strict=False))
    assert WorldConfig.from_preset("tiny").texture_share == 0.25 and WorldConfig().texture_share == 1.0
    assert WorldConfig.from_preset("tiny", layout="towns").texture_share == 0.25
    for bad in (0, 0.0, 1.5, -1.0, "0.5"):
        with pytest.raises(ValueError, match="texture_share"):
            WorldConfig(texture_share=bad)
