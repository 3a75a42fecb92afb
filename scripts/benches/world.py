"""World benchmark: compile and render the preset's worlds, against a bare MuJoCo renderer.

    python scripts/bench.py world --preset small --out world.json
    python scripts/bench.py world --preset paper --raw-poses 0 --out world_paper.json

For each world (default all three) the city is laid out and textured (``textures_s``), assembled
and compiled (``compile_s`` = ``scene_s``, the module stamping, + ``mjcf_compile_s``, MJCF
compilation of the placeholder model, geom arrays and texture upload), then every image is rendered
by the full pipeline (culling, light, camera pose; ``render_fps``). On ``--raw-poses`` evenly
spread poses of the same world, the same compiled model is drawn by a bare ``mujoco.Renderer``
with every geom visible (``raw_fps``) and by the pipeline, alternating in blocks so both see the
same machine load (``render_fps_same_poses``); ``render_fps_over_raw`` is their ratio. The
machine is shared: compare ratios, not absolute frame rates.

In the journeys world (``layout="journeys"``, every preset's default) the repository (``urban``)
is rendered in shards: each of its first ``--shards`` shards (default all) is one scene, reported
as ``urban/shard-K`` in ``worlds``; the raw comparison and the SIFT count use the first shard.

Top-level keys: ``images``, ``render_fps`` (all images of all worlds / their render time),
``raw_fps``, ``render_fps_same_poses``, ``render_fps_over_raw``, ``compile_s``, ``textures_s``,
``total_s`` (layout to last image, all worlds, no cache), ``peak_rss_mb``,
``sift_keypoints_median`` (OpenCV SIFT on a sample of images), ``worlds`` (per-world details).
"""

from __future__ import annotations

import argparse
import logging
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from benches._common import peak_rss_mb

log = logging.getLogger("bench.world")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--preset", default="small", help="paper | small | tiny | city (default small)")
    parser.add_argument("--seed", type=int, default=0, help="world seed")
    parser.add_argument("--worlds", default="urban,college,citycentre", help="comma-separated world names")
    parser.add_argument("--raw-poses", type=int, default=120, help="poses per world for the raw comparison (0: skip)")
    parser.add_argument("--block", type=int, default=10, help="frames per alternating block in the comparison")
    parser.add_argument("--sift-sample", type=int, default=48, help="images per world for the SIFT keypoint count (0: skip)")
    parser.add_argument("--width", type=int, default=None, help="override the image width")
    parser.add_argument("--height", type=int, default=None, help="override the image height")
    parser.add_argument("--layout", default=None, help="world layout: journeys (default) | towns | legacy")
    parser.add_argument("--shards", type=int, default=None,
                        help="journeys layout: render the repository's first N shards (default: all)")


def scenes(config, names: list[str], seed: int, shards: int | None) -> list[tuple[str, str, Callable[..., Any]]]:
    """``(label, world name, make)`` per scene to render; ``make(parts)`` returns ``(layout, spec)``.
    A journeys world's repository gives one scene per shard (its first ``shards``)."""
    from selfhelp_env.world import shard_sizes
    from selfhelp_env.world.imageset import make_shard_scene, make_world_scene

    out = []
    for name in names:
        if name == "urban" and config.shared_repository:
            n = len(shard_sizes(config))
            if shards is not None and not 1 <= shards <= n:
                raise ValueError(f"--shards={shards} is out of range; allowed: 1..{n} (the repository's shards)")
            for k in range(n if shards is None else shards):
                out.append((f"urban/shard-{k}", name, lambda parts, k=k: make_shard_scene(config, k, parts)))
        else:
            out.append((name, name, lambda parts, name=name: make_world_scene(name, config, seed, parts)))
    return out


def _bare_render(renderer, data, model, cam_id, opt, pos, heading, place) -> None:
    place(pos, heading)  # camera and sky backdrop pose into data (no culling, no light change)
    renderer.update_scene(data, camera=cam_id, scene_option=opt)
    renderer.render()


def run(args: argparse.Namespace) -> dict:
    import selfhelp_env  # noqa: F401  (sets MUJOCO_GL=egl before mujoco is imported)
    # isort: split
    import mujoco

    from selfhelp_env.world import WorldConfig, check_world, textures
    from selfhelp_env.world.imageset import image_labels, style_table
    from selfhelp_env.world.render import CityRenderer, compile_model

    overrides = {k: getattr(args, k) for k in ("width", "height", "layout") if getattr(args, k) is not None}
    config = WorldConfig.from_preset(args.preset, **overrides)
    names = [check_world(n.strip(), "--worlds") for n in args.worlds.split(",") if n.strip()]
    result: dict = {"preset": args.preset, "width": config.width, "height": config.height, "worlds": {}}
    tot_images, tot_render, tot_compile, tot_tex = 0, 0.0, 0.0, 0.0
    raw_frames, raw_time, same_frames, same_time = 0, 0.0, 0, 0.0
    keypoints: list[int] = []
    t_all = time.perf_counter()
    measured: set[str] = set()  # worlds whose first scene had the raw comparison and SIFT count
    for label, name, make in scenes(config, names, args.seed, args.shards):
        first = name not in measured
        measured.add(name)
        textures._kind_pool.cache_clear()
        style_table(config)  # the style table and its modules (loaded once per process)
        parts: dict = {}
        t0 = time.perf_counter()
        layout, spec = make(parts)  # layout, textures and scene
        model = compile_model(spec)
        t2 = time.perf_counter()
        t1 = t0 + parts["layout_s"] + parts["textures_s"]  # textures_s: layout + textures; compile_s: scene + MJCF
        n = len(layout.positions)
        r = CityRenderer(spec, config, model)
        t3 = time.perf_counter()
        visible = np.empty(n)
        images = np.empty((n, config.height, config.width, 3), np.uint8)
        for i in range(n):
            images[i] = r.render(layout.positions[i], float(layout.headings[i]), int(layout.light[i]),
                                 float(layout.light_jitter[i]), occluder=float(layout.occluder[i]),
                                 variant=int(layout.passes[i]))
            visible[i] = r.last_visible
        t4 = time.perf_counter()
        w = {"images": n, "ngeom": int(model.ngeom), "ntex": int(model.ntex), "nmat": int(model.nmat),
             "textures_s": round(t1 - t0, 3), "scene_s": round(parts["scene_s"], 3),
             "mjcf_compile_s": round(t2 - t1 - parts["scene_s"], 3), "compile_s": round(t2 - t1, 3), "context_s": round(t3 - t2, 3),
             "render_s": round(t4 - t3, 3), "render_fps": round(n / (t4 - t3), 2),
             "visible_geoms_median": float(np.median(visible))}
        tot_images += n
        tot_render += t4 - t3
        tot_compile += t2 - t1
        tot_tex += t1 - t0
        if args.raw_poses > 0 and first:
            # the same compiled city, a bare renderer, nothing culled, same poses, alternating blocks
            bare = mujoco.Renderer(model, config.height, config.width, max_geom=model.ngeom + 64)
            opt = mujoco.MjvOption()
            opt.geomgroup[:] = 1  # every group drawn: the pipeline's culling groups have no effect here
            idx = np.unique(np.linspace(0, n - 1, min(args.raw_poses, n)).round().astype(np.int64))
            fr, fc = [], []
            for b0 in range(0, len(idx), args.block):
                blk = idx[b0:b0 + args.block]
                t = time.perf_counter()
                for i in blk:
                    _bare_render(bare, r.data, model, r.cam_id, opt, layout.positions[i], float(layout.headings[i]), r.place_camera)
                dt_raw = time.perf_counter() - t
                t = time.perf_counter()
                for i in blk:
                    r.render(layout.positions[i], float(layout.headings[i]), int(layout.light[i]),
                             float(layout.light_jitter[i]), occluder=float(layout.occluder[i]), variant=int(layout.passes[i]))
                dt_cull = time.perf_counter() - t
                fr.append(len(blk) / dt_raw)
                fc.append(len(blk) / dt_cull)
                raw_frames += len(blk)
                raw_time += dt_raw
                same_frames += len(blk)
                same_time += dt_cull
            bare.close()
            w.update(raw_fps=round(statistics.median(fr), 2), render_fps_same_poses=round(statistics.median(fc), 2),
                     render_fps_over_raw=round(statistics.median(np.array(fc) / np.array(fr)), 3), raw_poses=int(len(idx)))
        r.close()
        if args.sift_sample > 0 and first:
            import cv2

            sift = cv2.SIFT.create()
            sample = np.unique(np.linspace(0, n - 1, min(args.sift_sample, n)).round().astype(np.int64))
            kp = [len(sift.detect(cv2.cvtColor(images[i], cv2.COLOR_RGB2GRAY), None)) for i in sample]
            keypoints.extend(kp)
            w["sift_keypoints_median"] = float(np.median(kp))
            w["sift_keypoints_min"] = int(np.min(kp))
        flat = images.reshape(n, -1)
        stats = np.array([(c.mean(1).min(), c.std(1).min()) for c in
                          (flat[k:k + 64].astype(np.float32) for k in range(0, n, 64))])  # chunked: no 8x copy
        w["image_mean_min"] = round(float(stats[:, 0].min()), 1)
        w["image_std_min"] = round(float(stats[:, 1].min()), 1)
        themes, styles = image_labels(layout)
        w["themes"] = {str(t): int(c) for t, c in zip(*np.unique(themes, return_counts=True), strict=True)}
        w["styles"] = {str(t): int(c) for t, c in zip(*np.unique(styles, return_counts=True), strict=True)}
        if name == "citycentre":
            w["gt_pairs"] = int(len(layout.gt_pairs))
            w["revisit_images"] = int(len(np.unique(layout.gt_pairs[:, 0]))) if len(layout.gt_pairs) else 0
            w["sections"] = int(config.n_sections)
        result["worlds"][label] = w
        log.info("%s: %s", label, w)
        del images
    total = time.perf_counter() - t_all
    result.update(
        images=tot_images,
        render_fps=round(tot_images / tot_render, 2),
        compile_s=round(tot_compile, 3),
        textures_s=round(tot_tex, 3),
        total_s=round(total, 2),
        peak_rss_mb=round(peak_rss_mb(), 1),
    )
    if raw_frames:
        result.update(raw_fps=round(raw_frames / raw_time, 2), render_fps_same_poses=round(same_frames / same_time, 2),
                      render_fps_over_raw=round((same_frames / same_time) / (raw_frames / raw_time), 3))
    if keypoints:
        result["sift_keypoints_median"] = float(np.median(keypoints))
    ratio = result.get("render_fps_over_raw")
    result["targets"] = {"render_fps_over_raw>=2.5": None if ratio is None else bool(ratio >= 2.5),
                         "render_fps>=80 (idle machine)": bool(result["render_fps"] >= 80),
                         "paper_three_worlds_total_s<180": (bool(total < 180) if args.preset == "paper" and len(names) == 3 else None)}
    return result
