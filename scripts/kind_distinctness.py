"""How distinct are the district kinds of a style table to a bag of SIFT words?

For each kind, render repository images of towns of that kind only (two towns, i.e. two world
seeds, so buildings and texture instances differ), extract OpenCV SIFT on grayscale (RootSIFT),
learn a vocabulary by k-means on a sample of descriptors, bag each image (tf-idf, L2-normalised)
and report, with cosine similarity:

- nearest-neighbour kind accuracy, leave-one-image-out (``loo``) and across towns (``cross``:
  an image's neighbours are only the other town's images, so a neighbour never shows the same
  buildings): overall, per family, and the family accuracy;
- sibling confusion: among queries whose nearest neighbour is of their own family, the share of
  another kind (chance: ``(k - 1) / k`` for ``k`` kinds in the family), and the most confused
  sibling pairs;
- mean similarity within a kind, between sibling kinds and between families (across towns).

A design aid for the world (not FAB-MAP's precision).

    python scripts/kind_distinctness.py --table assets/districts.json --out results/tuning/kind_distinctness.json
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import selfhelp_env  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)

# isort: split

import cv2
import numpy as np

from district_sheet import kind_images  # scripts/ (the directory of this script)
from selfhelp_env.cache import Cache
from selfhelp_env.world.styles import load_table


def rootsift(images: np.ndarray, nfeatures: int) -> list[np.ndarray]:
    sift = cv2.SIFT.create(nfeatures=nfeatures)
    out = []
    for img in images:
        _, d = sift.detectAndCompute(cv2.cvtColor(img, cv2.COLOR_RGB2GRAY), None)
        d = np.zeros((0, 128), np.float32) if d is None else d.astype(np.float32)
        d /= np.maximum(d.sum(1, keepdims=True), 1e-7)
        out.append(np.sqrt(d))
    return out


def kmeans(x: np.ndarray, k: int, seed: int) -> np.ndarray:
    try:
        import faiss

        km = faiss.Kmeans(x.shape[1], k, niter=20, seed=seed, verbose=False)
        km.train(np.ascontiguousarray(x, np.float32))
        return np.asarray(km.centroids)
    except ImportError:
        crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 20, 1e-3)
        cv2.setRNGSeed(seed)
        return cv2.kmeans(x.astype(np.float32), k, None, crit, 1, cv2.KMEANS_PP_CENTERS)[2]


def bags(desc: list[np.ndarray], centroids: np.ndarray) -> np.ndarray:
    k = len(centroids)
    c2 = (centroids ** 2).sum(1)
    tf = np.zeros((len(desc), k), np.float64)
    for i, d in enumerate(desc):
        if len(d):
            words = np.argmin(c2[None, :] - 2 * d @ centroids.T, axis=1)
            tf[i] = np.bincount(words, minlength=k)
    df = (tf > 0).sum(0)
    idf = np.log(len(desc) / np.maximum(df, 1))
    x = tf / np.maximum(tf.sum(1, keepdims=True), 1) * idf
    return x / np.maximum(np.linalg.norm(x, axis=1, keepdims=True), 1e-12)


def evaluate(x: np.ndarray, kinds: np.ndarray, towns: np.ndarray, family: dict[str, str]) -> dict:
    names = sorted(set(kinds.tolist()), key=list(family).index)
    fam = np.array([family[k] for k in kinds])
    sim = x @ x.T
    out: dict = {}
    for mode in ("loo", "cross"):
        s = sim.copy()
        np.fill_diagonal(s, -np.inf)
        if mode == "cross":
            s[towns[:, None] == towns[None, :]] = -np.inf
        nn = np.argmax(s, axis=1)
        hit = kinds[nn] == kinds
        fam_hit = fam[nn] == fam
        per_family = {}
        for f in dict.fromkeys(fam.tolist()):
            q = fam == f
            in_fam = q & fam_hit
            n_sib = len({k for k in names if family[k] == f})
            per_family[f] = {"kind_accuracy": float(hit[q].mean()), "family_accuracy": float(fam_hit[q].mean()),
                             "sibling_confusion": float((~hit[in_fam]).mean()) if in_fam.any() else 0.0,
                             "sibling_chance": (n_sib - 1) / n_sib}
        per_kind = {k: float(hit[kinds == k].mean()) for k in names}
        confused = {}
        for k in names:
            got = kinds[nn[(kinds == k) & ~hit]]
            u, c = np.unique(got, return_counts=True)
            confused[k] = {str(a): int(b) for a, b in sorted(zip(u, c, strict=True), key=lambda t: -t[1])[:3]}
        conf: dict[str, float] = {}
        for i in np.flatnonzero(fam_hit & ~hit):
            a, b = sorted((kinds[i], kinds[nn[i]]))
            conf[f"{a}~{b}"] = conf.get(f"{a}~{b}", 0) + 1
        sizes = {k: int((kinds == k).sum()) for k in names}
        pairs = sorted(((p, c / (sizes[p.split("~")[0]] + sizes[p.split("~")[1]])) for p, c in conf.items()),
                       key=lambda t: -t[1])
        in_fam = fam_hit
        out[mode] = {"kind_accuracy": float(hit.mean()), "family_accuracy": float(fam_hit.mean()),
                     "sibling_confusion": float((~hit[in_fam]).mean()), "chance_kind": 1.0 / len(names),
                     "per_family": per_family, "per_kind": per_kind, "confused_with": confused,
                     "worst_sibling_pairs": [{"pair": p, "rate": round(r, 4)} for p, r in pairs[:10]]}
    cross = towns[:, None] != towns[None, :]
    same_k = kinds[:, None] == kinds[None, :]
    same_f = fam[:, None] == fam[None, :]
    def mean(mask):
        return float(sim[mask].mean()) if mask.any() else None

    s = {"within_kind": mean(cross & same_k), "between_siblings": mean(cross & same_f & ~same_k),
         "between_families": mean(cross & ~same_f)}
    s["within_over_between"] = s["within_kind"] / s["between_families"] if s["between_families"] else None
    s["within_over_siblings"] = s["within_kind"] / s["between_siblings"] if s["between_siblings"] else None
    out["similarity"] = s
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--table", default="assets/districts.json")
    ap.add_argument("--out", default="results/tuning/kind_distinctness.json")
    ap.add_argument("--kinds", default="", help="comma-separated kinds (default: all)")
    ap.add_argument("--per-town", type=int, default=12, help="images per kind and town")
    ap.add_argument("--seeds", default="0,1", help="two world seeds (the two towns)")
    ap.add_argument("--preset", default="small")
    ap.add_argument("--words", type=int, default=1000)
    ap.add_argument("--nfeatures", type=int, default=500)
    ap.add_argument("--sample", type=int, default=150_000, help="descriptors sampled for k-means")
    ap.add_argument("--cache", default="", help="world cache directory (default: no cache)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    table = load_table(args.table)
    names = [k for k in args.kinds.split(",") if k] or list(table.styles)
    seeds = [int(s) for s in args.seeds.split(",")]
    cache = Cache(args.cache) if args.cache else Cache(enabled=False)
    parts: list[np.ndarray] = []
    kind_of: list[str] = []
    town_of: list[int] = []
    for k in names:
        for t, seed in enumerate(seeds):
            imgs = kind_images(args.table, k, seed, args.per_town, cache, args.preset)
            parts.append(imgs)
            kind_of += [k] * len(imgs)
            town_of += [t] * len(imgs)
    images = np.concatenate(parts)
    kinds, towns = np.array(kind_of), np.array(town_of)
    t1 = time.perf_counter()
    desc = rootsift(images, args.nfeatures)
    allx = np.concatenate(desc)
    rng = np.random.default_rng(0)
    sample = allx[rng.choice(len(allx), min(args.sample, len(allx)), replace=False)]
    centroids = kmeans(sample, args.words, 0)
    x = bags(desc, centroids)
    t2 = time.perf_counter()
    res = evaluate(x, kinds, towns, {k: table.family(k) for k in names})
    res["setup"] = {"table": args.table, "kinds": len(names), "images": len(images), "per_town": args.per_town,
                    "seeds": seeds, "preset": args.preset, "words": args.words, "nfeatures": args.nfeatures,
                    "descriptors": len(allx), "features": "RootSIFT (OpenCV SIFT on grayscale)",
                    "similarity": "cosine of L2-normalised tf-idf bags", "render_s": round(t1 - t0, 1),
                    "features_s": round(t2 - t1, 1)}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(res, indent=1) + "\n")
    for mode in ("cross", "loo"):
        r = res[mode]
        print(f"{mode}: kind accuracy {r['kind_accuracy']:.3f} (chance {r['chance_kind']:.3f}), family accuracy "
              f"{r['family_accuracy']:.3f}, sibling confusion {r['sibling_confusion']:.3f}")
        for f, v in r["per_family"].items():
            print(f"  {f:10s} kind {v['kind_accuracy']:.3f} family {v['family_accuracy']:.3f} sibling confusion "
                  f"{v['sibling_confusion']:.3f} (chance {v['sibling_chance']:.3f})")
    print("worst sibling pairs (cross):", ", ".join(f"{p['pair']} {p['rate']:.3f}" for p in res["cross"]["worst_sibling_pairs"][:6]))
    print("per kind (cross):", ", ".join(f"{k} {v:.2f}" for k, v in res["cross"]["per_kind"].items()))
    weak = sorted(res["cross"]["per_kind"].items(), key=lambda t: t[1])[:8]
    print("weakest kinds (cross):", "; ".join(f"{k} {v:.2f} -> {res['cross']['confused_with'][k]}" for k, v in weak))
    print("similarity:", {k: None if v is None else round(v, 4) for k, v in res["similarity"].items()})
    print(args.out)


if __name__ == "__main__":
    main()
