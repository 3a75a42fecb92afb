"""Calibrate the retrieval exponent tau before any precision is looked at.

Algorithm 1 retrieves, for a novel route image q, ``n`` draws from the multinomial over the whole
repository with weights ``P(d_q | d_j)^(tau / N_q) = exp(-tau * log Perplexity(d_q | d_j))``
(``EvolutionConfig.temperature`` = tau, ``length_scaled=False``). The paper wants "a greater
number of images when the likelihood distribution is more uniform": the number of distinct
images a query brings in must depend on the query. The two readings we had fail that:
the literal Eq. 6 product (tau = N_q) is a near-delta for every query (one image each), and
1 / perplexity (tau = 1) is near-uniform for every query (about n distinct images each).

CRITERION (fixed before running; it uses the retrieval multinomials only: no FAB-MAP, no
precision, no held-out seed):

- population: every route image of the ``small`` preset's training seeds 0-4 taken as a query
  against the whole repository (pooled over the seeds);
- statistic: the expected number of distinct repository images among n = 50 draws,
  ``U_q(tau) = sum_j 1 - (1 - p_qj(tau))^50`` (exact, no sampling noise;
  :func:`selfhelp_env.topics.novelty.expected_unique_draws`);
- spread: the interquartile range IQR(tau) = q75 - q25 of U_q(tau) over the pooled queries;
- grid: 31 log-spaced values of tau from 1 to 1000 (``numpy.geomspace(1, 1000, 31)``);
- choice: the tau of the grid with the largest IQR (ties: the smallest tau). The standard
  deviation is reported beside it as a check, not used for the choice.

The JSON (default ``results/calibration/retrieval.json``) holds the criterion, the grid, per-tau
IQR / standard deviation / quartiles, the chosen tau, the histogram of the realised distinct-draw
counts at the chosen tau (one run of 50 draws per query, ``numpy.random.default_rng(0)``), the
same statistics for the two literal readings (tau = 1 and tau = N_q) and, as a secondary result
NOT used for the choice, the mean sampling-set size after each cycle of Algorithm 1's retrieval
(no FAB-MAP) at the chosen tau and at the two readings. A PNG (not committed) shows the IQR
against tau and the histogram.

    python scripts/calibrate_retrieval.py --cache-dir /tmp/cache               # small, seeds 0-4
    python scripts/calibrate_retrieval.py --cache-dir /work/cache-small --out results/calibration/retrieval.json
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

CRITERION = ("maximise the interquartile range, over the route images of the training seeds (pooled), of the "
             "expected number of distinct repository images among n draws from the retrieval multinomial "
             "p_j ∝ exp(-tau * log Perplexity(d_q|d_j)) (length_scaled=False); grid geomspace(1, 1000, 31); "
             "ties -> smallest tau; no FAB-MAP, no precision, no held-out seed")


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--preset", default="small", choices=("paper", "small", "tiny"))
    p.add_argument("--seeds", default="0-4", help="training seeds (a split name, 'A-B', or an int); default 0-4")
    p.add_argument("--cache-dir", default=None, help="scenario cache (default: SELFHELP_CACHE or ~/.cache)")
    p.add_argument("--workers", type=int, default=1, help="processes building missing scenarios")
    p.add_argument("--n-samples", type=int, default=50, help="draws per query (paper: 50)")
    p.add_argument("--out", default="results/calibration/retrieval.json")
    p.add_argument("--png", default=None, help="figure path (default: next to --out, .png)")
    p.add_argument("--label", default="", help="free text stored in the JSON (e.g. which world / commit)")
    return p.parse_args(argv)


def iqr(x: np.ndarray) -> float:
    q25, q75 = np.percentile(x, [25, 75])
    return float(q75 - q25)


def describe(u: np.ndarray) -> dict[str, float]:
    q = np.percentile(u, [5, 25, 50, 75, 95])
    return {"iqr": float(q[3] - q[1]), "std": float(np.std(u)), "mean": float(np.mean(u)),
            "p5": float(q[0]), "q25": float(q[1]), "median": float(q[2]), "q75": float(q[3]), "p95": float(q[4])}


def main(argv=None) -> int:
    args = parse_args(argv)
    from selfhelp_env import _config
    from selfhelp_env.scenario import ScenarioConfig, ScenarioPool, resolve_seeds
    from selfhelp_env.topics.novelty import draw_retrievals, expected_unique_draws, unique_draw_counts

    try:
        seeds = resolve_seeds(args.seeds)
        if set(seeds) & set(range(1000, 1016)):
            raise ValueError(f"--seeds={args.seeds!r} includes held-out seeds (1000-1015); calibration uses training seeds")
        n = _config.check_int("--n-samples", args.n_samples, 1)
        out = _config.check_output_file("--out", args.out, suffixes=(".json",))
        png = _config.check_output_file("--png", args.png or str(out.with_suffix(".png")), suffixes=(".png",))
        cache = _config.check_cache_dir("--cache-dir", args.cache_dir)
        workers = _config.check_int("--workers", args.workers, 1, 8)
    except ValueError as e:
        print(f"calibrate_retrieval: {e}", file=sys.stderr)
        return 2

    t0 = time.perf_counter()
    pool = ScenarioPool(args.preset, seeds, cache=cache, workers=workers, progress=True)
    lps, lengths, world_keys, arrays = [], [], {}, []
    for s in seeds:
        a = pool.get(s).arrays
        arrays.append(a)
        lps.append(np.asarray(a.route_repo_log_perplexity, dtype=np.float64))
        lengths.append(np.asarray(a.route_lengths, dtype=np.float64))
        cfg = ScenarioConfig.from_preset(args.preset, seed=s)
        world_keys[str(s)] = _config.config_key("world", cfg.world)
    print(f"loaded {len(seeds)} scenarios in {time.perf_counter() - t0:.1f} s: "
          + ", ".join(f"seed {s}: {lp.shape[0]} route x {lp.shape[1]} repository" for s, lp in zip(seeds, lps, strict=True)))

    grid = np.geomspace(1.0, 1000.0, 31)
    per_tau = []
    for tau in grid:
        u = np.concatenate([expected_unique_draws(lp, float(tau), n) for lp in lps])
        per_tau.append({"tau": float(tau), **describe(u)})
    spreads = np.array([r["iqr"] for r in per_tau])
    k = int(np.flatnonzero(spreads == spreads.max())[0])  # ties: smallest tau
    tau_star = float(grid[k])

    rng = np.random.default_rng(0)
    realised = np.concatenate([unique_draw_counts(draw_retrievals(lp, tau_star, n, rng)) for lp in lps])
    hist = np.bincount(realised, minlength=n + 1)[1:]
    u_star = np.concatenate([expected_unique_draws(lp, tau_star, n) for lp in lps])
    fill = {label: _fill(arrays, over, args.preset, seeds) for label, over in (
        (f"chosen (tau={tau_star:g})", {"temperature": tau_star, "length_scaled": False}),
        ("inverse_perplexity (tau=1)", {"temperature": 1.0, "length_scaled": False}),
        ("literal_eq6 (tau=N_q)", {"temperature": 1.0, "length_scaled": True}))}
    readings = {
        "inverse_perplexity (tau=1)": describe(np.concatenate([expected_unique_draws(lp, 1.0, n) for lp in lps])),
        "literal_eq6 (tau=N_q)": describe(np.concatenate(
            [expected_unique_draws(lp, np.maximum(ln, 1.0), n) for lp, ln in zip(lps, lengths, strict=True)])),
    }
    result = {
        "command": "python scripts/calibrate_retrieval.py " + " ".join(argv if argv is not None else sys.argv[1:]),
        "criterion": CRITERION,
        "label": args.label,
        "preset": args.preset,
        "seeds": list(seeds),
        "n_samples": n,
        "n_queries": int(u_star.size),
        "world_config_keys": world_keys,
        "grid": grid.tolist(),
        "per_tau": per_tau,
        "chosen_tau": tau_star,
        "chosen": {**describe(u_star), "length_scaled": False},
        "unique_draw_histogram": {"bins": list(range(1, n + 1)), "counts": hist.astype(int).tolist(),
                                  "draws_rng": "numpy.random.default_rng(0), seeds in order"},
        "readings": readings,
        "secondary_not_used_for_the_choice": {
            "mean_sampling_set_size_per_cycle": fill,
            "note": "Algorithm 1's retrieval and augmentation only (most novel k per section, n draws each; "
                    "no FAB-MAP evaluation), reset rng numpy.random.default_rng([seed, 1])",
        },
        "seconds": time.perf_counter() - t0,
    }
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1) + "\n")
    print(f"criterion: {CRITERION}")
    print(f"chosen tau = {tau_star:.4g} (IQR of expected distinct draws {spreads[k]:.2f}; median {per_tau[k]['median']:.1f} of {n})")
    for name, d in readings.items():
        print(f"  {name}: IQR {d['iqr']:.2f}, median {d['median']:.1f}")
    for name, f in fill.items():
        print(f"  secondary, mean |SS| per cycle, {name}: {f}")
    print(f"wrote {out}")
    _plot(png, grid, per_tau, k, hist, n, readings)
    print(f"wrote {png}")
    return 0


def _fill(arrays, overrides, preset, seeds) -> list[float]:
    """Mean sampling-set size after each cycle (index 0: the initial single image) of Algorithm 1's
    introspect-retrieve-augment steps with the preset's k, n and ``overrides``; no evaluation."""
    from selfhelp_env.evolution import EvolutionConfig, SamplingSetEvolution

    sizes = []
    for a, s in zip(arrays, seeds, strict=True):
        evo = SamplingSetEvolution(a, EvolutionConfig.from_preset(preset, **overrides))
        rng = np.random.default_rng([s, 1])
        evo.reset(rng)
        row = [len(evo.sampling_set)]
        for c in range(evo.config.n_cycles):
            q, _ = evo.candidates(cycle=c)
            evo.improve(q, evo.config.n_samples, rng)
            row.append(len(evo.sampling_set))
        sizes.append(row)
    return np.mean(sizes, axis=0).round(1).tolist()


def _plot(path: Path, grid, per_tau, k, hist, n, readings) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.8))
    a.semilogx(grid, [r["iqr"] for r in per_tau], "o-", label="IQR")
    a.semilogx(grid, [r["std"] for r in per_tau], "s--", alpha=0.6, label="std (check)")
    a.fill_between(grid, [r["q25"] for r in per_tau], [r["q75"] for r in per_tau], alpha=0.15, label="q25-q75 of U")
    a.axvline(grid[k], color="k", lw=0.8)
    a.set_xlabel("tau")
    a.set_ylabel(f"distinct draws of {n}")
    a.set_title(f"spread over queries; chosen tau = {grid[k]:.3g}")
    a.legend(fontsize="small")
    b.bar(np.arange(1, n + 1), hist, width=1.0)
    b.set_xlabel(f"distinct repository images among {n} draws")
    b.set_ylabel("route images (queries)")
    b.set_title(f"at tau = {grid[k]:.3g}")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
