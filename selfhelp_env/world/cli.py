"""``selfhelp sheet``: a labelled 4 x 4 contact sheet of 16 images spread along a world's route."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from selfhelp_env import _config


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from selfhelp_env.world.config import WORLD_NAMES

    parser.add_argument("--world", default="citycentre", help=f"world name: {', '.join(WORLD_NAMES)}")
    parser.add_argument("--preset", default="tiny", help=f"size preset: {', '.join(_config.PRESET_NAMES)}")
    parser.add_argument("--seed", type=int, default=0, help="world seed")
    parser.add_argument("--out", required=True, help="PNG file to write")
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


def run(args: argparse.Namespace) -> int:
    import cv2

    from selfhelp_env.cache import Cache
    from selfhelp_env.world import WorldConfig, check_world, render_world

    check_world(args.world, "--world")
    _config.check_preset(args.preset, "--preset")
    config = WorldConfig.from_preset(args.preset)
    cache = Cache(args.cache_dir, enabled=not args.no_cache)
    images = render_world(args.world, config, args.seed, cache=cache, progress=True)
    idx = sheet_indices(len(images))
    labels = []
    for i in idx:
        part = f"s{images.sections[i]}/p{images.passes[i]}" if args.world == "citycentre" else f"p{images.passes[i]}"
        labels.append(f"#{i} {images.themes[i]} {part}")
    sheet = contact_sheet(images.images[idx], labels)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(out), cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR)):
        raise ValueError(f"--out={args.out!r}: could not write the PNG")
    print(f"wrote {out} ({len(idx)} of {len(images)} {args.world} images, preset {args.preset}, seed {args.seed})")
    return 0
