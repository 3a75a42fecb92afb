"""Render a contact sheet of the district kinds of a style table: one labelled row per kind, a few
repository images each (the towns world, one kind at a time).

    python scripts/district_sheet.py --table assets/districts.json --out docs/img/districts.png \
        --scale 0.35 --columns 2 --colours 256
"""

from __future__ import annotations

import argparse
from pathlib import Path

import selfhelp_env  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)

# isort: split

import cv2
import numpy as np

from selfhelp_env.cache import Cache
from selfhelp_env.world import WorldConfig, render_world
from selfhelp_env.world.styles import load_table


def kind_images(table_path: str, kind: str, seed: int, n: int, cache: Cache, preset: str = "small") -> np.ndarray:
    """``n`` repository images of a town of district kind ``kind`` only."""
    cfg = WorldConfig.from_preset(preset, style_table=str(Path(table_path).resolve()), repository_weights=((kind, 1.0),),
                                  route_schedule=(kind,), n_urban=n)
    return render_world("urban", cfg, seed=seed, cache=cache).images


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--table", default="assets/districts.json")
    ap.add_argument("--out", default="docs/img/districts.png")
    ap.add_argument("--kinds", default="", help="comma-separated kinds (default: all)")
    ap.add_argument("--per-kind", type=int, default=6)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--scale", type=float, default=0.5, help="image scale on the sheet")
    ap.add_argument("--columns", type=int, default=1, help="kinds side by side")
    ap.add_argument("--colours", type=int, default=0, help="palette size of the PNG (0: full colour)")
    ap.add_argument("--cache", default="", help="cache directory (default: no cache)")
    args = ap.parse_args(argv)
    table = load_table(args.table)
    kinds = [k for k in args.kinds.split(",") if k] or list(table.styles)
    cache = Cache(args.cache) if args.cache else Cache(enabled=False)
    rows = []
    for kind in kinds:
        imgs = kind_images(args.table, kind, args.seed, 24, cache)
        pick = imgs[np.linspace(0, len(imgs) - 1, args.per_kind).round().astype(int)]
        h, w = int(imgs.shape[1] * args.scale), int(imgs.shape[2] * args.scale)
        row = np.concatenate([cv2.resize(im, (w, h), interpolation=cv2.INTER_AREA) for im in pick], 1)
        label = np.full((h, 118, 3), 255, np.uint8)
        cv2.putText(label, kind, (4, h // 2 - 4), cv2.FONT_HERSHEY_SIMPLEX, 0.36, (0, 0, 0), 1, cv2.LINE_AA)
        cv2.putText(label, table.family(kind), (4, h // 2 + 14), cv2.FONT_HERSHEY_SIMPLEX, 0.33, (90, 90, 90), 1, cv2.LINE_AA)
        rows.append(np.concatenate([label, row], 1))
        print(kind, flush=True)
    per_col = -(-len(rows) // args.columns)
    blank = np.full_like(rows[0], 255)
    cols = [np.concatenate((rows[c * per_col:(c + 1) * per_col] + [blank] * per_col)[:per_col], 0) for c in range(args.columns)]
    gutter = np.full((cols[0].shape[0], 12, 3), 255, np.uint8)
    sheet = np.concatenate([x for c in cols for x in (c, gutter)][:-1], 1)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    if args.colours:
        from PIL import Image

        Image.fromarray(sheet).quantize(args.colours, method=Image.Quantize.MEDIANCUT).save(args.out, optimize=True)
    else:
        cv2.imwrite(args.out, cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_PNG_COMPRESSION, 9])
    print(args.out)


if __name__ == "__main__":
    main()
