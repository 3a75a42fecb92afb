"""FAB-MAP benchmark: per-query localisation cost against maps of 100-2,000 locations
(vocabulary 1,000, ~44 words per image, 300 samples: the shape of the openFABMAP conformance
data), Chow-Liu learning at 11,000 words from 2,800 images (time and peak memory, in a fresh
process), the sampling-set update of the evolution loop (add 50 images to a 1,000-image
sampling set for a 2,474-image route) and the route x repository likelihood matrix.

All data are synthetic binary bags (seeded). openFABMAP's FAB-MAP 2.0 times were measured on one
core of this machine and are reported beside ours as ``openfabmap_ms_per_query_*``.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import statistics
import time

import numpy as np
import scipy.sparse as sp

from benches._common import median_time, peak_rss_mb

OPENFABMAP_MS = {100: 0.054, 500: 0.071, 1000: 0.092, 2000: 0.137}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--queries", type=int, default=1000, help="queries per map size")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--tree-words", type=int, default=11_000)
    parser.add_argument("--tree-images", type=int, default=2_800)
    parser.add_argument("--tree-words-per-image", type=int, default=300,
                        help="distinct words per image in the 11,000-word data (SIFT, <= 500 keypoints)")
    parser.add_argument("--route", type=int, default=2_474)
    parser.add_argument("--skip-tree", action="store_true", help="skip the 11,000-word tree")
    parser.add_argument("--seed", type=int, default=0)


def synthetic_bags(rng: np.random.Generator, n: int, v: int, words_per_image: float, n_themes: int = 50) -> sp.csr_matrix:
    """Binary bags with Zipf-like word frequencies and theme correlations (seeded)."""
    rank = rng.permutation(v)
    pop = 1.0 / (rank + 10.0) ** 0.8
    themes = rng.dirichlet(np.full(v, 0.05), size=n_themes) * 0.5 + pop / pop.sum() * 0.5
    img_theme = rng.integers(0, n_themes, size=n)
    rows, cols = [], []
    for t in range(n_themes):  # one vectorised draw per theme (not per image or word)
        idx = np.flatnonzero(img_theme == t)
        if idx.size == 0:
            continue
        p = np.minimum(themes[t] * words_per_image, 0.9)
        hit = rng.random((idx.size, v)) < p
        r, c = np.nonzero(hit)
        rows.append(idx[r])
        cols.append(c)
    r = np.concatenate(rows)
    c = np.concatenate(cols)
    return sp.csr_matrix((np.ones(r.size, np.int8), (r, c)), shape=(n, v))


def _vm_hwm_mb() -> float:
    """Peak resident memory of this process's address space (VmHWM), MiB. Unlike ru_maxrss it is
    not inherited from the parent across fork/exec, so it measures the spawned worker alone."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return float(line.split()[1]) / 1024.0
    except OSError:
        pass
    return peak_rss_mb()


def _tree_job(n_images: int, n_words: int, wpi: int, seed: int, out) -> None:
    from selfhelp_env.fabmap import ChowLiuTree

    rng = np.random.default_rng(seed)
    x = synthetic_bags(rng, n_images, n_words, wpi)
    base = _vm_hwm_mb()
    # compile on a small problem first so the timing is the learning itself
    ChowLiuTree.fit(x[:50, :200])
    t = time.perf_counter()
    tree = ChowLiuTree.fit(x)
    dt = time.perf_counter() - t
    out.put({"s": dt, "peak_mb": _vm_hwm_mb(), "data_peak_mb": base, "nnz_per_image": x.nnz / n_images,
             "total_mi": tree.total_mi})


def run(args: argparse.Namespace) -> dict:
    from selfhelp_env.fabmap import OPENFABMAP_SETTINGS, ChowLiuTree, FabMap, FabmapConfig, SampledNewPlace

    res: dict = {}
    rng = np.random.default_rng(args.seed)
    v = 1000
    train = synthetic_bags(rng, 300, v, 44)
    tree = ChowLiuTree.fit(train)
    cfg = FabmapConfig.from_preset("paper", **OPENFABMAP_SETTINGS)
    fm = FabMap(tree, cfg)
    queries = synthetic_bags(rng, args.queries, v, 44)
    res["words_per_image_1000"] = queries.nnz / queries.shape[0]
    fm.localize(queries[:5], train[:5], samples=train)  # compile
    for n in (100, 500, 1000, 2000):
        m = synthetic_bags(rng, n, v, 44)
        t = median_time(lambda: fm.localize(queries, m, samples=train), repeats=args.repeats)  # noqa: B023  (timed at once, in this iteration)
        ms = 1000 * t / queries.shape[0]
        res[f"ms_per_query_{n}"] = round(ms, 5)
        res[f"openfabmap_ms_per_query_{n}"] = OPENFABMAP_MS[n]
        res[f"ratio_vs_openfabmap_{n}"] = round(ms / OPENFABMAP_MS[n], 3)
        # same-run reference: FAB-MAP 1.0's O(Q L V) loop (openFABMAP FabMap1) on a few queries
        few = queries[:10]
        fm.loglik_matrix_dense(few[:1], m[:1])
        td = median_time(lambda: fm.loglik_matrix_dense(few, m), repeats=3, warmup=0)  # noqa: B023  (timed at once, in this iteration)
        res[f"fabmap1_dense_ms_per_query_{n}"] = round(1000 * td / few.shape[0], 4)
        res[f"speedup_vs_fabmap1_dense_{n}"] = round(td / few.shape[0] / (t / queries.shape[0]), 1)
        if n == 1000:
            one = queries[:1]
            t1 = median_time(lambda: fm.localize(one, m, samples=train), repeats=20)  # noqa: B023  (timed at once, in this iteration)
            res["ms_single_call_one_query_1000"] = round(1000 * t1, 4)
            mi, si = fm.index(m), fm.index(train)  # map and sampling set indexed once, as openFABMAP does
            t2 = median_time(lambda: fm.localize(one, mi, samples=si), repeats=20)  # noqa: B023  (timed at once, in this iteration)
            res["ms_single_call_one_query_1000_indexed"] = round(1000 * t2, 4)
            t3 = median_time(lambda: fm.localize(queries, mi, samples=si), repeats=args.repeats)  # noqa: B023  (timed at once, in this iteration)
            res["ms_per_query_1000_indexed"] = round(1000 * t3 / queries.shape[0], 5)

    # sampling-set update and route x repository matrix at the paper's shape
    v2 = 11_000
    wpi = args.tree_words_per_image
    route = synthetic_bags(rng, args.route, v2, wpi)
    repo = synthetic_bags(rng, 2800, v2, wpi)
    big_tree = ChowLiuTree.fit(repo[:400]) if args.skip_tree else None
    if big_tree is None:
        big_tree = ChowLiuTree.fit(repo)
    fm2 = FabMap(big_tree, FabmapConfig.from_preset("paper"))
    t = time.perf_counter()
    full = fm2.loglik_matrix(route, repo)
    res["route_repo_loglik_2474x2800_s"] = round(time.perf_counter() - t, 3)
    del full
    t = time.perf_counter()
    base = SampledNewPlace(fm2, route).add(repo[:1000])
    res["sampling_set_build1000_s"] = round(time.perf_counter() - t, 3)
    t = time.perf_counter()
    fm2.sequence(route, samples=repo[:1000])
    res["sequence_2474_with_1000_samples_s"] = round(time.perf_counter() - t, 3)
    new50 = repo[1000:1050]
    times = []
    for _ in range(args.repeats):
        c = base.copy()
        t = time.perf_counter()
        c.add(new50)
        _ = c.loglik
        times.append(time.perf_counter() - t)
    res["sampling_set_add50_s"] = round(statistics.median(times), 4)
    res["sampling_set_add50_words_per_image"] = round(route.nnz / route.shape[0], 1)

    if not args.skip_tree:
        ctx = mp.get_context("spawn")
        q = ctx.Queue()
        p = ctx.Process(target=_tree_job, args=(args.tree_images, args.tree_words, wpi, args.seed, q))
        p.start()
        r = None
        while r is None:
            try:
                r = q.get(timeout=5)
            except Exception:  # queue.Empty: is the worker still alive?
                if not p.is_alive():
                    raise RuntimeError(f"Chow-Liu benchmark worker died (exit code {p.exitcode})") from None
        p.join()
        res["chowliu_11000_s"] = round(r["s"], 3)
        res["chowliu_11000_peak_mb"] = round(r["peak_mb"], 1)
        res["chowliu_11000_process_before_fit_mb"] = round(r["data_peak_mb"], 1)
        res["chowliu_11000_words_per_image"] = round(r["nnz_per_image"], 1)
    res["targets"] = {"ms_per_query": "<= openfabmap_ms_per_query_*", "chowliu_11000_s": 60,
                      "chowliu_11000_peak_mb": 3072, "sampling_set_add50_s": 0.5}
    res["peak_rss_mb"] = round(peak_rss_mb(), 1)
    res["note"] = ("ms_per_query_*: one localize() call for all queries (inverted-index likelihoods of the map, "
                   "sampled new place over 300 samples, posterior), divided by the number of queries; "
                   "single-threaded numba")
    return res
