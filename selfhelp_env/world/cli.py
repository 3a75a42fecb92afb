"""``selfhelp sheet``: a labelled 4 x 4 contact sheet of 16 images spread along a world's route,
or (``--per-style``) one row of images per district kind (town style) of the world (e.g. ``--world
urban``, which holds many). In the journeys world (the default ``--layout``) ``urban`` is one
repository shard (``--shard``) and ``--seed`` is the journey of ``citycentre``."""

from __future__ import annotations

import argparse

import numpy as np

from selfhelp_env import _config
from selfhelp_env._io import write_bytes_atomic
from selfhelp_env.cache import Cache
from selfhelp_env.world.config import LAYOUTS, WORLD_NAMES, WorldConfig, check_world
from selfhelp_env.world.imageset import render_shard, render_world
from selfhelp_env.world.journeys import shard_sizes

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")  # what OpenCV writes here


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--world", default="citycentre", help=f"world name: {', '.join(WORLD_NAMES)}")
    parser.add_argument("--preset", default="tiny", help=f"size preset: {', '.join(_config.PRESET_NAMES)}")
    parser.add_argument("--seed", type=int, default=0, help="world seed (the journeys world: the journey)")
    parser.add_argument("--layout", default="journeys", help="world layout: journeys (default), towns or legacy")
    parser.add_argument("--shard", type=int, default=0, help="the journeys world's repository shard shown for --world urban")
    parser.add_argument("--out", required=True, help=f"image file to write ({', '.join(IMAGE_SUFFIXES)})")
    parser.add_argument("--per-style", action="store_true", help="one row of --cols images per town style")
    parser.add_argument("--cols", type=int, default=4, help="images per row (1-12)")
    parser.add_argument("--cache-dir", default=None, help="artefact cache directory (default: the user cache)")
    parser.add_argument("--no-cache", action="store_true", help="render without reading or writing the cache")


def contact_sheet(images: np.ndarray, labels: list[str], cols: int = 4) -> np.ndarray:
    """Tile ``images`` (n, H, W, 3) into a grid with a label bar above each image; RGB uint8."""
    import cv2

    n, h, w, _ = images.shape
    bar = max(14, h // 10)
    rows = (n + cols - 1) // cols
    pad = 4
    sheet = np.full((rows * (h + bar + pad) + pad, cols * (w + pad) + pad, 3), 245, np.uint8)
    scale = bar / 30.0
    for k in range(n):
        r, c = divmod(k, cols)
        y, x = pad + r * (h + bar + pad), pad + c * (w + pad)
        sheet[y:y + bar, x:x + w] = 30
        cv2.putText(sheet, labels[k], (x + 3, y + bar - max(3, bar // 4)), cv2.FONT_HERSHEY_SIMPLEX, scale,
                    (255, 255, 255), 1, cv2.LINE_AA)
        sheet[y + bar:y + bar + h, x:x + w] = images[k]
    return sheet


def sheet_indices(n: int, k: int = 16) -> np.ndarray:
    """``k`` indices spread evenly along ``0..n-1``."""
    return np.unique(np.round(np.linspace(0, n - 1, min(k, n))).astype(np.int64))


def style_rows(styles: np.ndarray, cols: int) -> tuple[np.ndarray, list[str]]:
    """Up to ``cols`` image indices per style (spread over that style's images), styles in order of
    first appearance; ``(indices, labels)``."""
    idx, labels = [], []
    for style in dict.fromkeys(np.asarray(styles).tolist()):
        mine = np.flatnonzero(styles == style)
        pick = mine[sheet_indices(len(mine), cols)]
        idx.extend(pick.tolist() + [-1] * (cols - len(pick)))
        labels.extend([f"{style} #{i}" for i in pick] + [""] * (cols - len(pick)))
    return np.asarray(idx, np.int64), labels


def run(args: argparse.Namespace) -> int:
    import cv2

    check_world(args.world, "--world")
    _config.check_preset(args.preset, "--preset")
    layout = _config.check_choice("--layout", args.layout, LAYOUTS)
    cols = _config.check_int("--cols", args.cols, 1, 12)
    out = _config.check_output_file("--out", args.out, IMAGE_SUFFIXES)
    if not args.no_cache:
        _config.check_cache_dir("--cache-dir", args.cache_dir)
    config = WorldConfig.from_preset(args.preset, layout=layout)
    sharded = args.world == "urban" and config.shared_repository
    if sharded:
        _config.check_int("--shard", args.shard, 0, len(shard_sizes(config)) - 1)
    cache = Cache(args.cache_dir, enabled=not args.no_cache)
    if sharded:
        images = render_shard(config, args.shard, cache=cache, progress=True)
    else:
        images = render_world(args.world, config, args.seed, cache=cache, progress=True)
    assert images.kinds is not None  # ImageSet.__post_init__ sets it
    if args.per_style:
        idx, labels = style_rows(images.kinds, cols)
        tiles = np.where((idx >= 0)[:, None, None, None], images.images[np.maximum(idx, 0)], 245).astype(np.uint8)
        sheet = contact_sheet(tiles, labels, cols=cols)
        what = f"{len(set(images.kinds.tolist()))} district kinds"
    else:
        idx = sheet_indices(len(images), 4 * cols)
        labels = []
        for i in idx:
            part = f"s{images.sections[i]}/p{images.passes[i]}" if args.world == "citycentre" else f"p{images.passes[i]}"
            labels.append(f"#{i} {images.kinds[i]} {part}")
        sheet = contact_sheet(images.images[idx], labels, cols=cols)
        what = f"{len(idx)} of {len(images)} images"
    ok, data = cv2.imencode(out.suffix, cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR))
    if not ok:
        raise OSError(f"--out={args.out!r}: OpenCV could not encode the image")
    write_bytes_atomic(out, data.tobytes())
    print(f"wrote {out} ({what} of {args.world}, preset {args.preset}, seed {args.seed})")
    return 0
