"""Tests of the simulated camera world (tiny preset only)."""

from __future__ import annotations

import math
import multiprocessing
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from selfhelp_env.cache import Cache
from selfhelp_env.world import THEMES, WORLD_NAMES, ImageSet, WorldConfig, build_world, render_world
from selfhelp_env.world.groundtruth import pose_pairs
from selfhelp_env.world.layout import ground_truth


@pytest.fixture(scope="module")
def tiny() -> WorldConfig:
    return WorldConfig.from_preset("tiny")


@pytest.fixture(scope="module")
def route_cache(tiny_cache):
    return tiny_cache  # the session cache: the tiny scenario fixture renders the same route


@pytest.fixture(scope="module")
def route(tiny, route_cache) -> ImageSet:
    return render_world("citycentre", tiny, 0, cache=Cache(route_cache))


@pytest.fixture(scope="module")
def stats_sets(tiny) -> dict:
    out = {}
    for name in ("urban", "college"):
        stats: dict = {}
        out[name] = (build_world(name, tiny, 0, stats=stats), stats)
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
    assert set(route.themes) <= set(THEMES)
    assert route.gt_pairs.ndim == 2 and route.gt_pairs.shape[1] == 2 and route.gt_pairs.dtype == np.int64
    assert len(route.gt_pairs) > 0


def test_same_seed_bit_identical(route, tiny):
    again = build_world("citycentre", tiny, 0)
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


def test_revisit_in_every_section_after_the_first(route, tiny):
    revisit_sections = set(route.sections[route.gt_pairs[:, 0]].tolist())
    assert set(range(1, tiny.n_sections)) <= revisit_sections
    # revisits are offset and in other light: not pixel copies of the first visit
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


def test_nothing_black_or_flat(route, stats_sets):
    for s in [route] + [v[0] for v in stats_sets.values()]:
        mean = s.images.reshape(len(s), -1).mean(1)
        std = s.images.reshape(len(s), -1).std(1)
        assert mean.min() > 40, f"{s.name}: a dark image (mean {mean.min():.1f})"
        assert std.min() > 15, f"{s.name}: a flat image (std {std.min():.1f})"
        black = (s.images.max(axis=3) < 10).reshape(len(s), -1).mean(1)
        assert black.max() < 0.2, f"{s.name}: an image with {black.max():.0%} black pixels"


def test_world_themes(route, stats_sets):
    urban, college = stats_sets["urban"][0], stats_sets["college"][0]
    assert set(college.themes) <= {"medieval", "park"} and {"medieval", "park"} <= set(college.themes)
    assert "medieval" not in set(urban.themes)
    assert len(set(urban.themes) & {"brick", "modern", "plaster", "shops"}) >= 2
    from selfhelp_env.world.layout import make_layout

    blocks = {THEMES[t] for t in np.unique(make_layout("urban", WorldConfig.from_preset("tiny"), 0).themes)}
    assert blocks == {"brick", "modern", "plaster", "shops", "park", "plaza"}
    assert set(route.themes) & {"modern", "shops"}
    for s in (urban, college):
        assert len(s.gt_pairs) == 0 and np.all(s.sections == 0) and np.all(s.passes == 0)
    # repository images 10 m apart along the streets: no two closer than the spacing
    d = np.linalg.norm(urban.positions[:, None, :2] - urban.positions[None, :, :2], axis=2)
    np.fill_diagonal(d, np.inf)
    assert d.min() >= 0.99 * WorldConfig.from_preset("tiny").repo_spacing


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
        (lambda c: render_world("urban", c, -1), "seed"),
    ],
)
def test_bad_arguments_raise_value_error(tiny, call, arg):
    with pytest.raises(ValueError, match=rf"\b{arg}="):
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


def test_sheet_cli(tmp_path, route, route_cache):
    import cv2

    from selfhelp_env.cli import main

    out = tmp_path / "sheet.png"
    assert main(["sheet", "--world", "citycentre", "--preset", "tiny", "--seed", "0", "--out", str(out),
                 "--cache-dir", str(route_cache)]) == 0  # the route fixture's cache: no re-render
    img = cv2.imread(str(out))
    assert img is not None and img.shape[0] > 4 * 120 and img.shape[1] > 4 * 160
    assert main(["sheet", "--world", "nowhere", "--out", str(out)]) == 2


def test_world_names():
    assert WORLD_NAMES == ("urban", "college", "citycentre")
    assert THEMES == ("brick", "modern", "medieval", "plaster", "shops", "park", "plaza")
