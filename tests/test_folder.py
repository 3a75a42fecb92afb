"""Image folders (``selfhelp_env.world.folder``): a collection written in exactly the Oxford City
Centre / New College format (and in our images + poses.csv format) from the test run's ``tiny``
route, read back with ``ImageSet.from_folder``; and every bad input, on small synthetic folders
(nothing downloads, nothing renders again).

The written Oxford collection: ``Images/0001.jpg ...`` with left and right cameras interleaved
(left = the simulated route image, right = its mirror image, both at the same pose), a GPS text
file with one (x, y) per file, and an N x N ground-truth mask over the files, lower-triangular as
in the Oxford ``.mat`` files, and symmetric as text.
"""

from __future__ import annotations

import os
import re
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest

cv2 = pytest.importorskip("cv2")
scipy_io = pytest.importorskip("scipy.io")

from selfhelp_env import cli  # noqa: E402
from selfhelp_env.vision import synthetic_images  # noqa: E402
from selfhelp_env.world import ImageSet, WorldConfig, load_collections  # noqa: E402
from selfhelp_env.world import folder as fd  # noqa: E402
from selfhelp_env.world.groundtruth import GroundTruthRule, pose_pairs  # noqa: E402

# JPEG tolerance, fixed before looking at any result: cv2 writes quality 95, which gives 38-45 dB
# on natural images; 30 dB per image is a floor that a JPEG of the right image passes and any
# other image of the route fails (two different frames are ~10-20 dB apart).
MIN_PSNR_DB = 30.0


def _write_image(path, rgb):
    assert cv2.imwrite(str(path), cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2BGR))


def _psnr(a, b):
    mse = np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2, axis=(1, 2, 3))
    return 10 * np.log10(255.0 ** 2 / np.maximum(mse, 1e-12))


def _file_mask(gt_pairs, n_route):
    """The mask over the interleaved files: left (2i, 2j) and right (2i+1, 2j+1) for each pair."""
    m = np.zeros((2 * n_route, 2 * n_route), np.uint8)
    for i, j in gt_pairs:
        m[2 * i, 2 * j] = m[2 * i + 1, 2 * j + 1] = 1
    return m  # lower-triangular, as the Oxford masks


@pytest.fixture(scope="module")
def collection(tiny_scenario, tmp_path_factory):
    """Folders written from the tiny route: ``cc`` (Oxford, .mat mask), ``nc`` (Oxford, text mask
    and .csv GPS, images in ``cc/Images``), ``ours`` (img1.jpg ... + poses.csv)."""
    route = tiny_scenario.route
    n = len(route)
    root = tmp_path_factory.mktemp("collections")
    cc, nc, ours = root / "CityCentre", root / "NewCollege", root / "ours"
    for d in (cc / "Images", nc, ours):
        d.mkdir(parents=True)
    for k in range(n):
        _write_image(cc / "Images" / f"{2 * k + 1:04d}.jpg", route.images[k])
        _write_image(cc / "Images" / f"{2 * k + 2:04d}.jpg", route.images[k][:, ::-1])
        _write_image(ours / f"img{k + 1}.jpg", route.images[k])
    xy = np.repeat(route.positions[:, :2], 2, axis=0)
    mask = _file_mask(route.gt_pairs, n)
    np.savetxt(cc / "ImageCollectionCoordinates.txt", xy, fmt="%.17g")
    scipy_io.savemat(cc / "CityCentreGroundTruth.mat", {"truth": mask})
    np.savetxt(nc / "NewCollegeGPS.csv", xy, fmt="%.17g", delimiter=",")
    np.savetxt(nc / "NewCollegeGroundTruth.txt", np.maximum(mask, mask.T), fmt="%d")
    with open(ours / "poses.csv", "w") as f:
        f.write("file,x,y,yaw\n")
        for k in range(n):
            x, y = (float(v) for v in route.positions[k, :2])
            f.write(f"img{k + 1}.jpg,{x!r},{y!r},{float(route.headings[k])!r}\n")
    return {"cc": cc, "nc": nc, "ours": ours, "route": route, "config": tiny_scenario.config.world}


def _load(path, config, **kw):
    kw.setdefault("n_sections", config.n_sections)
    return ImageSet.from_folder(path, config=config, **kw)


# ---------------------------------------------------------------------------------------------
# the folder path gives the simulator's ground truth and (within JPEG noise) its images


def test_oxford_left_camera_is_the_simulated_route(collection):
    route, wc = collection["route"], collection["config"]
    s = _load(collection["cc"], wc, cameras="left")
    assert len(s) == len(route) and s.images.shape == route.images.shape and s.images.dtype == np.uint8
    np.testing.assert_array_equal(s.gt_pairs, route.gt_pairs)
    np.testing.assert_array_equal(s.tolerant_pairs, s.gt_pairs)   # a mask is already tolerant
    np.testing.assert_array_equal(s.positions[:, :2], route.positions[:, :2])
    assert (s.positions[:, 2] == 0).all() and (s.headings == 0).all() and (s.passes == 0).all()
    np.testing.assert_array_equal(s.sections, route.sections)
    np.testing.assert_array_equal(s.ids, np.arange(len(route)))
    assert set(s.themes) == {"unknown"} and set(s.styles) == {"unknown"} and s.name == "CityCentre"
    psnr = _psnr(s.images, route.images)
    assert psnr.min() >= MIN_PSNR_DB, psnr.min()
    assert _psnr(s.images[1:], route.images[:-1]).max() < MIN_PSNR_DB  # the floor tells frames apart


@pytest.mark.parametrize("cameras", ["left", "right", "pair"])
def test_text_mask_and_csv_gps_equal_the_mat_files(collection, cameras):
    wc = collection["config"]
    a = _load(collection["cc"], wc, cameras=cameras)
    b = _load(collection["nc"], wc, cameras=cameras, images=collection["cc"] / "Images")
    np.testing.assert_array_equal(a.gt_pairs, collection["route"].gt_pairs)
    np.testing.assert_array_equal(a.gt_pairs, b.gt_pairs)
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.images, b.images)


def test_right_camera_and_pairs(collection):
    route, wc = collection["route"], collection["config"]
    right = _load(collection["cc"], wc, cameras="right")
    assert _psnr(right.images, route.images[:, :, ::-1]).min() >= MIN_PSNR_DB
    pair = _load(collection["cc"], wc, cameras="pair")
    h, w = route.images.shape[1:3]
    assert pair.images.shape == (len(route), h, 2 * w, 3)
    assert _psnr(pair.images[:, :, :w], route.images).min() >= MIN_PSNR_DB
    assert _psnr(pair.images[:, :, w:], route.images[:, :, ::-1]).min() >= MIN_PSNR_DB
    np.testing.assert_array_equal(pair.gt_pairs, route.gt_pairs)
    # the first file a right image: pairs still come out left | right
    swapped = _load(collection["cc"], wc, cameras="pair", first_camera="right", n_sections=1)
    assert _psnr(swapped.images[:, :, :w], route.images[:, :, ::-1]).min() >= MIN_PSNR_DB


def test_both_cameras_keep_every_file(collection):
    route, wc = collection["route"], collection["config"]
    s = _load(collection["cc"], wc)
    assert len(s) == 2 * len(route)
    g = route.gt_pairs
    want = np.concatenate([2 * g, 2 * g + 1])
    np.testing.assert_array_equal(s.gt_pairs, want[np.lexsort((want[:, 1], want[:, 0]))])
    # a mask over the kept images (not the files) is taken as is
    kept = fd.prepare_folder(collection["cc"], config=wc, cameras="left",
                             ground_truth=_file_mask(g, len(route))[::2, ::2])
    np.testing.assert_array_equal(kept.fields["gt_pairs"], g)


def test_poses_layout_gives_the_simulators_strict_and_tolerant_ground_truth(collection):
    route, wc = collection["route"], collection["config"]
    s = _load(collection["ours"], wc)   # img1 ... img60: natural order, img10 after img9
    assert len(route.gt_pairs) > 0 and len(route.tolerant_pairs) > len(route.gt_pairs)
    np.testing.assert_array_equal(s.gt_pairs, route.gt_pairs)
    np.testing.assert_array_equal(s.tolerant_pairs, route.tolerant_pairs)
    np.testing.assert_array_equal(s.headings, route.headings)
    assert _psnr(s.images, route.images).min() >= MIN_PSNR_DB


def test_pipeline_results_agree_within_jpeg_noise(collection, tiny_scenario, tiny_cache):
    """Criterion fixed before looking: the folder route (JPEG) through Scenario.from_images with
    the simulated repository gives, with the whole repository as the sampling set, FAB-MAP
    average precision (strict and tolerant) within 0.15 of the simulator path (tiny has ~15-30
    true loop closures, so one rank swap moves AP by ~0.05: allow about two swaps), and bags of
    words whose per-image cosine similarity has median >= 0.8. (World v2's tiny route has only
    ~8 strict pairs, so the AP bound is a weak check; the bags and the PSNR are the strong ones.)"""
    from selfhelp_env.scenario import Scenario

    route = _load(collection["ours"], collection["config"])
    scn = Scenario.from_images(tiny_scenario.config, tiny_scenario.repository, route, cache=tiny_cache)
    a = tiny_scenario.route_bags.counts.toarray().astype(np.float64)
    b = scn.route_bags.counts.toarray().astype(np.float64)
    cos = (a * b).sum(1) / np.maximum(np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1), 1e-12)
    assert np.median(cos) >= 0.8, np.median(cos)
    whole = np.arange(len(tiny_scenario.repository))
    sim = tiny_scenario.evolution(rng=0).evaluate_sampling_set(whole).summary()
    got = scn.evolution(rng=0).evaluate_sampling_set(whole).summary()
    for key in ("average_precision", "tolerant_average_precision"):
        assert abs(got[key] - sim[key]) <= 0.15, (key, got[key], sim[key])


def test_folders_are_cached_by_content(collection, tiny_scenario, tiny_cache, tmp_path):
    """A folder read again reuses every cached artefact; a changed image is a new entry."""
    from selfhelp_env.scenario import Scenario

    # a copy of the session cache (without in-flight temporaries): another xdist worker may write
    # to the session cache while this test lists its files
    cache = tmp_path / "cache"
    shutil.copytree(tiny_cache, cache, ignore=shutil.ignore_patterns(".*"))
    wc = collection["config"]

    def entries():
        return sorted(str(p.relative_to(cache)) for p in cache.rglob("*") if p.is_file())

    def build(route):
        Scenario.from_images(tiny_scenario.config, tiny_scenario.repository, route, cache=cache)

    build(_load(collection["ours"], wc))
    first = entries()
    build(_load(collection["ours"], wc))
    assert entries() == first
    changed = tmp_path / "changed"
    changed.mkdir()
    for f in collection["ours"].iterdir():
        (changed / f.name).write_bytes(f.read_bytes())
    _write_image(changed / "img7.jpg", collection["route"].images[6][::-1])
    build(_load(changed, wc))
    assert set(entries()) > set(first)


# ---------------------------------------------------------------------------------------------
# small pieces


def test_ground_truth_rule_is_the_worlds_pose_rule():
    wc = WorldConfig.from_preset("tiny")
    rng = np.random.default_rng(0)
    pos, head = rng.uniform(0, 30, (200, 3)), rng.uniform(-np.pi, np.pi, 200)
    strict, tolerant = GroundTruthRule.from_world_config(wc).pairs(pos, head)
    np.testing.assert_array_equal(strict, pose_pairs(pos, head, wc.gt_radius, 45.0, wc.gt_window))
    np.testing.assert_array_equal(tolerant, pose_pairs(pos, head, wc.gt_tolerance_radius, wc.gt_tolerance_deg,
                                                       wc.gt_window))
    assert len(strict) and len(tolerant) > len(strict)
    rule = GroundTruthRule.from_world_config(wc, radius=5.0, window=None)  # None keeps the config's value
    assert (rule.radius, rule.window, rule.tolerance_radius) == (5.0, wc.gt_window, wc.gt_tolerance_radius)
    assert GroundTruthRule(2.0).tolerance_radius == 2.0 and GroundTruthRule(2.0).tolerance_deg == 45.0
    with pytest.raises(ValueError, match=r"gt_tolerance_radius=4\.0 .*\[5\.0, "):
        GroundTruthRule(5.0, tolerance_radius=4.0)
    with pytest.raises(ValueError, match="unknown GroundTruthRule field.*gt_radius"):
        GroundTruthRule.from_world_config(wc, gt_radius=1.0)
    with pytest.raises(ValueError, match="gt_radius="):   # through the folder reader, named as its argument
        fd.prepare_folder("/nonexistent", gt_radius=-1.0)


def test_hidden_files_are_not_images(tmp_path):
    d = _synthetic(tmp_path)
    (d / "._000.jpg").write_bytes(b"macOS resource fork")
    assert len(ImageSet.from_folder(d, size=(64, 48))) == 12


def test_natural_order_and_mask_pairs():
    names = ["img10.jpg", "img9.jpg", "img1.jpg", "IMG2.png"]
    assert sorted(names, key=fd.natural_key) == ["img1.jpg", "IMG2.png", "img9.jpg", "img10.jpg"]
    m = np.zeros((6, 6))
    m[4, 1] = m[5, 4] = 1
    np.testing.assert_array_equal(fd.mask_pairs(m), [[4, 1], [5, 4]])
    np.testing.assert_array_equal(fd.mask_pairs(m.T), [[4, 1], [5, 4]])      # upper triangle alone
    np.testing.assert_array_equal(fd.mask_pairs(m, window=1), [[4, 1]])      # exclusion window
    np.testing.assert_array_equal(fd.dilate_pairs([[4, 1]], 6, 1),
                                  [[3, 0], [3, 1], [3, 2], [4, 0], [4, 1], [4, 2], [5, 0], [5, 1], [5, 2]])


def _synthetic(tmp_path, n=12, name="set", mask=None, gps=None):
    d = tmp_path / name
    d.mkdir()
    for k, im in enumerate(synthetic_images(n, 48, 64, seed=1)):
        _write_image(d / f"{k:03d}.jpg", im)
    if mask is not None:
        np.savetxt(d / "GroundTruth.txt", mask, fmt="%g")
    if gps is not None:
        np.savetxt(d / "GPS.txt", gps, fmt="%g")
    return d


def _pairs_mask(n, pairs):
    m = np.zeros((n, n))
    for i, j in pairs:
        m[i, j] = 1
    return m


def test_asymmetric_mask_union_warns_or_refuses(tmp_path):
    m = _pairs_mask(12, [(8, 2), (9, 3)])
    m[5, 10] = 1   # one pair in the upper triangle only, while the lower one has others
    d = _synthetic(tmp_path, mask=m)
    with pytest.warns(UserWarning, match="not symmetric"):
        s = ImageSet.from_folder(d, size=(64, 48))
    np.testing.assert_array_equal(s.gt_pairs, [[8, 2], [9, 3], [10, 5]])
    with pytest.raises(ValueError, match=r"GroundTruth.txt.*not symmetric.*asymmetric='union'"):
        ImageSet.from_folder(d, size=(64, 48), asymmetric="refuse")
    with warnings.catch_warnings():   # a symmetric mask gives no warning
        warnings.simplefilter("error")
        ImageSet.from_folder(d, size=(64, 48), ground_truth=np.maximum(m, m.T))


def test_aspect_crop_and_stretch(tmp_path):
    d = tmp_path / "wide"
    d.mkdir()
    img = np.zeros((40, 120, 3), np.uint8)
    img[:, :40] = (255, 0, 0)    # red left third, green middle, blue right
    img[:, 40:80] = (0, 255, 0)
    img[:, 80:] = (0, 0, 255)
    for k in range(2):
        _write_image(d / f"{k}.png", img)  # PNG: lossless
    crop = ImageSet.from_folder(d, size=(40, 40)).images[0]
    stretch = ImageSet.from_folder(d, size=(40, 40), aspect="stretch").images[0]
    assert crop[:, 5:35, 1].min() > 200            # centre crop: green only
    assert stretch[:, :10, 0].min() > 200 and stretch[:, 30:, 2].min() > 200   # every colour, squeezed


# ---------------------------------------------------------------------------------------------
# bad inputs: each names the file, the value and what is allowed; nothing is written


BAD = {
    "missing folder": (lambda t: (t / "nope", {}), r"nope.*is not a folder"),
    "a file": (lambda t: (_touch(t / "f.jpg"), {}), r"f\.jpg.*is not a folder"),
    "empty folder": (lambda t: (_mkdir(t / "empty"), {}), r"empty: no images found; allowed: \.jpg"),
    "corrupt image": (lambda t: (_garbage(_synthetic(t), "005.jpg", b"not a jpeg" * 20), {}),
                      r"005\.jpg: image is not a decodable JPEG/PNG"),
    "empty image": (lambda t: (_garbage(_synthetic(t), "003.jpg", b""), {}), r"003\.jpg: image is empty"),
    "mask not square": (lambda t: (_synthetic(t, mask=np.zeros((12, 11))), {}), r"GroundTruth\.txt.*12 x 11, not square"),
    "mask size": (lambda t: (_synthetic(t, mask=np.zeros((10, 10))), {}),
                  r"GroundTruth\.txt.*10 x 10 but there are 12 images; allowed: 12 x 12"),
    "mask size, one camera": (lambda t: (_synthetic(t, mask=np.zeros((10, 10))), {"cameras": "left"}),
                              r"10 x 10 but there are 12 image files \(6 with cameras='left'\); allowed: 12 x 12 or 6 x 6"),
    "mask non-binary": (lambda t: (_synthetic(t, mask=_pairs_mask(12, [(8, 2)]) * 2), {}),
                        r"GroundTruth\.txt.*value 2\.0 at \(8, 2\).*allowed: 0 and 1"),
    "mask NaN": (lambda t: (_synthetic(t, mask=np.where(np.eye(12) > 0, np.nan, 0)), {}), r"value nan at \(0, 0\)"),
    "mask in pairs non-binary": (lambda t: (_synthetic(t, mask=np.where(np.eye(12) > 0, 1.0, -1.0)), {"cameras": "pair"}),
                                 r"value -1\.0 at \(0, 1\).*allowed: 0 and 1"),
    "NaN coordinates": (lambda t: (_synthetic(t, gps=np.where(np.arange(24).reshape(12, 2) == 7, np.nan, 1.0)), {}),
                        r"GPS\.txt: coordinates of image 3 \(row 4\) are \(1\.0, nan\), not finite"),
    "coordinates count": (lambda t: (_synthetic(t, gps=np.ones((11, 2))), {}), r"GPS\.txt: 11 coordinates but 12 image files"),
    "coordinates columns": (lambda t: (_synthetic(t, gps=np.ones((12, 4))), {}), r"GPS\.txt.*4 columns; allowed: x y"),
    "too few per section": (lambda t: (_synthetic(t), {"n_sections": 7}),
                            r"12 images in n_sections=7 sections give fewer than 2 per section; allowed: at least 14 "
                            r"images \(from Python: n_sections <= 6\)"),
    "two ground truths": (lambda t: (_also(_synthetic(t, mask=np.zeros((12, 12))), "OtherGroundTruth.csv"), {}),
                          r"the GroundTruth files GroundTruth\.txt \(12, 12\) and OtherGroundTruth\.csv \(12, 12\) disagree"),
    "two GPS files": (lambda t: (_also(_synthetic(t, gps=np.ones((12, 2))), "ImageCollectionCoordinates.txt"), {}),
                      r"Coordinates/GPS files GPS\.txt \(12, 2\) and ImageCollectionCoordinates\.txt \(12, 2\) disagree"),
    "mat with two arrays": (lambda t: (_mat(_synthetic(t), {"a": np.zeros((12, 12)), "b": np.zeros((12, 12))}), {}),
                            r"GroundTruth\.mat: the ground-truth mask must be the one 2-D numeric variable.*a \(12, 12\), b"),
    "not a mat file": (lambda t: (_garbage(_synthetic(t), "GroundTruth.mat", b"garbage" * 10), {}),
                       r"GroundTruth\.mat: not a readable \.mat file"),
    "odd pairs": (lambda t: (_garbage(_synthetic(t), "zzz.jpg", None), {"cameras": "pair"}),
                  r"cameras='pair' needs an even number of images, found 13"),
    "no ground truth": (lambda t: (_synthetic(t), {"require_ground_truth": True}),
                        r"no ground truth: no file named \*GroundTruth\*.*no poses\.csv"),
    "poses missing a row": (lambda t: (_poses(_synthetic(t), 11), {}),
                            r"poses\.csv: poses and images differ: 1 images without a pose \['011\.jpg'\]"),
    "poses NaN": (lambda t: (_poses(_synthetic(t), 12, nan_row=4), {}),
                  r"poses\.csv, line 6: pose \(nan, 0\.0, 0\.0\) of '004\.jpg' is not finite"),
    "poses header": (lambda t: (_poses(_synthetic(t), 12, header="name,x,y,yaw"), {}),
                     r"poses\.csv: header.*allowed: columns file, x, y and yaw \(radians\) or yaw_deg"),
    "cameras option": (lambda t: (_synthetic(t), {"cameras": "middle"}), r"cameras='middle' is not allowed; choose one of 'both'"),
    "size option": (lambda t: (_synthetic(t), {"size": (8, 8)}), r"size width=8 is out of range"),
    "aspect option": (lambda t: (_synthetic(t), {"aspect": "fit"}), r"aspect='fit' is not allowed"),
    "ground_truth file": (lambda t: (_synthetic(t), {"ground_truth": t / "gt.mat"}), r"ground_truth=.*gt\.mat' is not a file"),
}


def _touch(p):
    p.write_bytes(b"x")
    return p


def _mkdir(p):
    p.mkdir()
    _touch(p / "notes.txt")
    return p


def _garbage(d, name, data):
    if data is None:
        _write_image(d / name, synthetic_images(1, 48, 64, seed=2)[0])
    else:
        (d / name).write_bytes(data)
    return d


def _also(d, name):
    """A second table beside the first, holding other numbers."""
    np.savetxt(d / name, np.eye(12) if "Ground" in name else 2 * np.ones((12, 2)))
    return d


def _mat(d, variables):
    scipy_io.savemat(d / "GroundTruth.mat", variables)
    return d


def _poses(d, rows, nan_row=None, header="file,x,y,yaw"):
    with open(d / "poses.csv", "w") as f:
        f.write(header + "\n")
        for k in range(rows):
            f.write(f"{k:03d}.jpg,{'nan' if k == nan_row else 0.0},0.0,0.0\n")
    return d


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_gives_a_clear_error(tmp_path, case):
    make, pattern = BAD[case]
    path, kw = make(tmp_path)
    before = sorted(os.walk(tmp_path))
    with pytest.raises(ValueError, match=pattern):
        ImageSet.from_folder(path, **{"size": (64, 48), **kw})
    assert sorted(os.walk(tmp_path)) == before   # nothing written


def test_collections_route_options(tmp_path):
    repo = _synthetic(tmp_path, name="repo")
    route = _synthetic(tmp_path, name="route", mask=_pairs_mask(12, [(8, 2)]))
    sets = load_collections(WorldConfig.from_preset("tiny", layout="towns"), repo, route, route_options={"cameras": "left"})
    assert len(sets["repository"]) == 12 and len(sets["route"]) == 6 and sets["college"] is None
    np.testing.assert_array_equal(sets["route"].gt_pairs, [[4, 1]])
    np.testing.assert_array_equal(np.bincount(sets["route"].sections), [2, 2, 2])   # tiny: 3 sections
    assert sets["route"].images.shape[1:] == (120, 160, 3)                          # the preset's size


def test_collections_are_all_checked_before_decoding(tmp_path, monkeypatch):
    good = _synthetic(tmp_path, name="repo")
    bad_route = _synthetic(tmp_path, name="route")   # no ground truth
    decoded = []
    monkeypatch.setattr(fd, "decode_images", lambda files, *a, **k: decoded.append(files) or None)
    with pytest.raises(ValueError, match="^route: .*no ground truth"):
        load_collections(WorldConfig.from_preset("tiny", layout="towns"), good, bad_route)
    with pytest.raises(ValueError, match="^college='/nonexistent' is not a folder"):
        load_collections(WorldConfig.from_preset("tiny", layout="towns"), good, _synthetic(tmp_path, name="r2", mask=_pairs_mask(12, [(8, 2)])),
                            "/nonexistent")
    assert decoded == []


# ---------------------------------------------------------------------------------------------
# the environment and the CLI on image folders


@pytest.fixture(scope="module")
def repository_folder(tiny_scenario, tmp_path_factory):
    """The tiny repository as a plain folder of JPEG files (no ground truth)."""
    d = tmp_path_factory.mktemp("repository") / "urban"
    d.mkdir()
    for k, im in enumerate(tiny_scenario.repository.images):
        _write_image(d / f"u{k}.jpg", im)
    return d


@pytest.fixture(scope="module")
def college_folder(tiny_scenario, tmp_path_factory):
    """The tiny college set as a folder of PNG files (Fig. 7's topic-training role)."""
    d = tmp_path_factory.mktemp("college") / "college"
    d.mkdir()
    for k, im in enumerate(tiny_scenario.college.images):
        _write_image(d / f"c{k}.png", im)
    return d


def test_environment_on_folders(collection, repository_folder, tiny_cache):
    import gymnasium as gym

    env = gym.make("SelfHelp/SamplingSet-v1", preset="tiny", source="folder", repository=str(repository_folder),
                   route=str(collection["cc"]), cache_dir=str(tiny_cache))
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    steps, terminated, truncated = 0, False, False
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert np.isfinite(reward) and env.observation_space.contains(obs)
        steps += 1
    # the route's sections: image folders keep the earlier world's sizes (FOLDER_OVERRIDES)
    assert steps == env.unwrapped.n_cycles == WorldConfig.from_preset("tiny", layout="towns").n_sections
    env.close()


def test_environment_refuses_a_bad_route_folder(repository_folder, tmp_path):
    import gymnasium as gym

    bad = _synthetic(tmp_path, mask=np.zeros((10, 10)))
    with pytest.raises(ValueError, match=r"GroundTruth\.txt.*10 x 10 but there are 12 images"):
        gym.make("SelfHelp/SamplingSet-v1", preset="tiny", source="folder", repository=str(repository_folder),
                 route=str(bad))


def _reproduce(args):
    from selfhelp_env.cli import main

    return main(["reproduce", "--preset", "tiny", "--seeds", "1", "--random-repeats", "2", "--no-secondary",
                 "--no-progress", *map(str, args)])


def test_reproduce_end_to_end_on_an_oxford_collection(collection, repository_folder, college_folder, tiny_cache,
                                                      tmp_path):
    import json

    out = tmp_path / "out"
    rc = _reproduce(["--repository", repository_folder, "--route", collection["cc"], "--topics-set", college_folder,
                     "--out", out, "--cache-dir", tiny_cache])
    assert rc == 0
    data = json.loads((out / "results.json").read_text())
    seed = data["per_seed"][0]
    route = collection["route"]
    assert seed["n_route"] == 2 * len(route)   # cameras="both": every file
    assert seed["n_repository"] == len(list(repository_folder.glob("*.jpg")))
    assert seed["n_gt_pairs"] == seed["n_tolerant_pairs"] == 2 * len(route.gt_pairs)   # the mask, both cameras
    assert data["per_cycle"]["cycles"] == list(range(WorldConfig.from_preset("tiny", layout="towns").n_sections + 1))
    assert data["source"]["route"] == str(collection["cc"]) and "--route" in data["command"]
    skipped = data["figure_data"].get("skipped", {})
    assert set(skipped) <= {"fig5"} and all("image folder" in why for why in skipped.values()), skipped
    assert (out / "report.md").stat().st_size > 500
    for name in ("fig3_gibbs_convergence.png", "fig4_model_selection.png", "fig6_retrieval.png", "fig7_novelty.png",
                 "fig8_pr_curves.png"):
        assert (out / name).stat().st_size > 1000, name


def test_reproduce_refuses_a_route_without_ground_truth(repository_folder, tiny_cache, tmp_path, capsys):
    import shutil

    out, route = tmp_path / "out", tmp_path / "route"
    shutil.copytree(repository_folder, route)  # a route folder of images without ground truth (not the same folder)
    rc = _reproduce(["--repository", repository_folder, "--route", route, "--out", out, "--cache-dir", tiny_cache])
    err = capsys.readouterr().err
    assert rc == 2 and "no ground truth" in err and str(route) in err and len(err.strip().splitlines()) == 1
    assert not out.exists()   # nothing half-written


# ----------------------------------------------------------------------------------------------
# no meaningless success: a route without a ground-truth loop closure is refused, one with few
# is warned about; image folders as the Oxford pages and spreadsheets give them; messages a CLI
# user can act on


def _image_folder(path: Path, n: int = 12, mask=None, poses=None) -> Path:
    """A folder of ``n`` synthetic JPEG images, with an optional GroundTruth mask or poses.csv rows
    ``(x, y, yaw)``."""
    import cv2

    from selfhelp_env.vision import synthetic_images

    path.mkdir(parents=True)
    for k, im in enumerate(synthetic_images(n, 48, 64, seed=1)):
        cv2.imwrite(str(path / f"{k:03d}.jpg"), im[:, :, ::-1])
    if mask is not None:
        np.savetxt(path / "CityGroundTruth.txt", mask, fmt="%g")
    if poses is not None:
        (path / "poses.csv").write_text("file,x,y,yaw\n" + "".join(
            f"{k:03d}.jpg,{x},{y},{yaw}\n" for k, (x, y, yaw) in enumerate(poses)))
    return path


def _straight_drive(n: int = 12, spacing: float = 20.0):
    return [(k * spacing, 0.0, 0.0) for k in range(n)]


@pytest.mark.parametrize("route, names", [
    ("mask", r"CityGroundTruth\.txt: no ground-truth loop closure: the mask's entries equal to 1"),
    ("poses", r"poses\.csv: no ground-truth loop closure: pairs of cameras closer than gt_radius=3 m"),
])
def test_reproduce_refuses_a_route_without_loop_closures(route, names, tmp_path, capsys):
    repo = _image_folder(tmp_path / "repo")
    kw = {"mask": np.zeros((12, 12))} if route == "mask" else {"poses": _straight_drive()}  # 20 m apart: none within 3 m
    bad = _image_folder(tmp_path / "route", **kw)
    out = tmp_path / "out"
    rc = cli.main(["reproduce", "--preset", "tiny", "--repository", str(repo), "--route", str(bad), "--out", str(out),
                   "--no-figures", "--no-secondary", "--no-progress", "--cache-dir", str(tmp_path / "cache")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1, err
    assert re.search(f"route: .*{names}.*every precision and recall would be 0 %", err[0]), err[0]
    assert not out.exists()


def test_a_route_with_few_loop_closures_is_scored_with_a_warning(tmp_path, caplog):
    from selfhelp_env.world import WorldConfig, load_collections
    from selfhelp_env.world.groundtruth import FEW_LOOP_CLOSURES

    poses = _straight_drive()
    poses[9] = (poses[2][0] + 1.0, 0.0, 0.0)  # image 9 revisits image 2: 1 m away, same heading
    sets = load_collections(WorldConfig.from_preset("tiny", layout="towns"), _image_folder(tmp_path / "repo"),
                            _image_folder(tmp_path / "route", poses=poses))
    assert sets["route"].gt_pairs.tolist() == [[9, 2]]
    assert "only 1 ground-truth loop closures" in caplog.text and f"fewer than {FEW_LOOP_CLOSURES}" in caplog.text


def test_a_mask_beside_poses_says_which_gives_the_ground_truth(tmp_path, caplog):
    from selfhelp_env.world import ImageSet

    mask = np.zeros((12, 12))
    mask[8, 2] = 1
    d = _image_folder(tmp_path / "route", mask=mask, poses=_straight_drive())
    s = ImageSet.from_folder(d, size=(64, 48), require_ground_truth=True)
    assert s.gt_pairs.tolist() == [[8, 2]] and s.positions[3, 0] == 60.0  # the mask's pairs, the poses' positions
    assert re.search(r"both the mask .*CityGroundTruth\.txt and poses\.csv: the ground truth comes from the mask",
                     caplog.text), caplog.text


def test_a_table_in_both_formats_is_read_once_when_they_agree(tmp_path):
    import scipy.io

    from selfhelp_env.world import ImageSet

    mask = np.zeros((12, 12))
    mask[8, 2] = mask[10, 3] = 1
    xy = np.column_stack([np.arange(12) * 1.5, np.arange(12) * -0.25])
    d = _image_folder(tmp_path / "CityCentre", mask=mask)
    scipy.io.savemat(d / "CityGroundTruth.mat", {"truth": mask})
    np.savetxt(d / "ImageCollectionCoordinates.txt", xy, fmt="%.6f")
    scipy.io.savemat(d / "ImageCollectionCoordinates.mat", {"gps": xy.T})  # 2 x N, as a .mat may hold it
    s = ImageSet.from_folder(d, size=(64, 48))
    assert s.gt_pairs.tolist() == [[8, 2], [10, 3]] and np.allclose(s.positions[:, :2], xy)
    np.savetxt(d / "CityGroundTruth.txt", np.eye(12), fmt="%g")  # now they disagree
    with pytest.raises(ValueError, match=r"GroundTruth files CityGroundTruth\.mat \(12, 12\) and CityGroundTruth\.txt "
                                         r"\(12, 12\) disagree"):
        ImageSet.from_folder(d, size=(64, 48))


def test_a_poses_csv_with_a_byte_order_mark_is_read(tmp_path):
    from selfhelp_env.world import ImageSet

    poses = _straight_drive()
    poses[9] = (poses[2][0] + 1.0, 0.0, 0.0)
    d = _image_folder(tmp_path / "route", poses=poses)
    (d / "poses.csv").write_text("\ufeff" + (d / "poses.csv").read_text(), encoding="utf-8")
    assert ImageSet.from_folder(d, size=(64, 48)).gt_pairs.tolist() == [[9, 2]]


def test_a_broken_symlink_image_is_reported_before_decoding(tmp_path, monkeypatch):
    from selfhelp_env.world import ImageSet
    from selfhelp_env.world import folder as fd

    d = _image_folder(tmp_path / "repo")
    (d / "012.jpg").symlink_to(tmp_path / "gone.jpg")
    monkeypatch.setattr(fd, "decode_images", lambda *a, **k: pytest.fail("decoding started before the check"))
    with pytest.raises(ValueError, match=r"012\.jpg: a broken symbolic link \(to '.*gone\.jpg'\)"):
        ImageSet.from_folder(d, size=(64, 48))


def test_the_same_folder_as_repository_and_route_is_warned_about(tmp_path, caplog):
    from selfhelp_env.world import WorldConfig, load_collections

    mask = np.zeros((12, 12))
    mask[8, 2] = 1
    d = _image_folder(tmp_path / "both", mask=mask)
    load_collections(WorldConfig.from_preset("tiny", layout="towns"), d, tmp_path / "both" / ".." / "both")
    assert re.search(r"repository and route are the same folder .*both: its images play both roles", caplog.text)


@pytest.mark.parametrize("case, expected", [
    ("empty topics set", r"^--topics-set: .*no images found"),
    ("one-image repository", r"^--repository: .*repo: 1 image; allowed: at least 2 images$"),
    ("route without ground truth", r"^--route: .*no ground truth.*allowed: one of them in the folder \(from Python: "),
    ("two image sub-folders", r"^--repository: .*several sub-folders with images .*allowed: images at the top or in "
                              r"one sub-folder \(from Python: "),
])
def test_folder_errors_name_the_flag_and_suggest_what_the_cli_can_do(case, expected, tmp_path, capsys):
    mask = np.zeros((12, 12))
    mask[8, 2] = 1
    repo, route, topics = tmp_path / "repo", tmp_path / "route", tmp_path / "topics"
    _image_folder(repo, n=1 if case == "one-image repository" else 12)
    _image_folder(route, mask=None if case == "route without ground truth" else mask)
    topics.mkdir()
    if case != "empty topics set":
        _image_folder(topics / "a")
    if case == "two image sub-folders":
        for k in ("a", "b"):
            (repo / k).mkdir()
            for p in sorted(repo.glob("*.jpg")):
                (repo / k / p.name).write_bytes(p.read_bytes())
        for p in repo.glob("*.jpg"):
            p.unlink()
    rc = cli.main(["reproduce", "--preset", "tiny", "--repository", str(repo), "--route", str(route), "--topics-set",
                   str(topics), "--out", str(tmp_path / "out"), "--no-progress", "--cache-dir", str(tmp_path / "c")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1, err
    message = err[0].removeprefix("selfhelp reproduce: error: ")
    assert re.search(expected, message), message
    assert "college" not in message
    # a Python keyword is only ever suggested as such
    assert not re.search(r"\b(ground_truth|images|poses|coordinates|coordinate_columns|n_sections)=",
                         message.split("from Python")[0]), message


@pytest.mark.parametrize("path", [123, 1.5, ["a"]])
def test_prepare_folder_names_a_path_that_is_not_one(path):
    from selfhelp_env.world.folder import prepare_folder

    with pytest.raises(ValueError, match=r"^path=.* must be a folder path \(str or os\.PathLike\)"):
        prepare_folder(path)
