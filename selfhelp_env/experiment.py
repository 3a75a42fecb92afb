"""``selfhelp reproduce``: the paper's experiment end to end (Sec. VI, Fig. 3-8).

For each scenario seed ``S .. S+N-1`` it builds the :class:`~selfhelp_env.scenario.Scenario`,
runs Algorithm 1 with the paper's policy (the ``k`` most novel images of each section, ``n``
samples each) and, in the same run, the controls:

- ``random set``: a sampling set of the same size as the evolved one after each cycle, drawn
  uniformly from the repository (``--random-repeats`` draws, averaged);
- ``random queries``: Algorithm 1 with ``k`` random images of each section instead of the most
  novel ones (does introspection matter, or only retrieval?);
- ``whole repository``: every repository image in the sampling set.

It writes ``DIR/results.json`` (every number), ``DIR/report.md`` (tables of max precision and
average precision per cycle, sampling-set sizes, the controls, timings, the Fig. 7 theme table)
and the figures as PNG (Fig. 3-8 from the first seed, plus the metric-per-cycle summary over all
seeds).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import os
import platform
import time
from pathlib import Path
from typing import Any

import numpy as np

from selfhelp_env import _config
from selfhelp_env.cache import Cache, as_cache

log = logging.getLogger(__name__)

#: per preset: Fig. 3 topic counts (curves per Gibbs iteration), Fig. 4 topic counts (model
#: selection), Gibbs sweeps of the chains other than the scenario's own T (``extra_iter``; the
#: scenario's model is reused from the cache), sweeps and topic count of the college model (Fig. 7).
FIGURE_SETTINGS: dict[str, dict[str, Any]] = {
    # paper scale: each extra chain is ~1M tokens per sweep (minutes), so fewer T and 200 sweeps
    # (the paper's Fig. 3: T <= 200 converges within 200 sweeps)
    "paper": {"fig3_topics": (3, 50, 100), "fig4_topics": (3, 50, 100), "extra_iter": 200, "n_iter": 600,
              "college_topics": 50},
    "small": {"fig3_topics": (3, 50, 200), "fig4_topics": (3, 10, 25, 50, 100, 200), "extra_iter": 300, "n_iter": 300,
              "college_topics": 50},
    "tiny": {"fig3_topics": (3, 8), "fig4_topics": (3, 8), "extra_iter": 50, "n_iter": 50, "college_topics": 8},
}


#: the exponent of the budget variants (a regime where the set grows gradually)
FIG8B_TEMPERATURE = 30.0


def _t_label(scn) -> str:
    c = scn.config.evolution
    return ("N_q (Eq. 6)" if c.temperature == 1 else f"{c.temperature:g} N_q") if c.length_scaled else f"{c.temperature:g}"


#: retrieval-exponent variants run beside the default (label, EvolutionConfig overrides)
TEMPERATURE_SWEEP: tuple[tuple[str, dict[str, Any]], ...] = (
    ("1/perplexity (T=1)", {"temperature": 1.0, "length_scaled": False}),
    ("perplexity^-10", {"temperature": 10.0, "length_scaled": False}),
    ("perplexity^-30", {"temperature": 30.0, "length_scaled": False}),
    ("perplexity^-100", {"temperature": 100.0, "length_scaled": False}),
    ("literal Eq. 6 (T=N_q)", {"temperature": 1.0, "length_scaled": True}),
    ("literal Eq. 6, random queries instead of most novel", {"temperature": 1.0, "length_scaled": True,
                                                              "random_queries": True}),
    ("perplexity^-100, random queries instead of most novel", {"temperature": 100.0, "length_scaled": False,
                                                                "random_queries": True}),
)


#: sampling-set budget per preset for the removal-rule variants (the paper's future work)
BUDGETS = {"paper": 500, "small": 100, "tiny": 15}


def sweep_variants(preset: str) -> list[tuple[str, dict[str, Any]]]:
    """The retrieval-exponent variants plus, at ``FIG8B_TEMPERATURE``, a size budget with each
    removal rule."""
    out = list(TEMPERATURE_SWEEP)
    b = BUDGETS[preset]
    for rule in ("least_needed", "most_perplexing", "oldest"):
        out.append((f"perplexity^-{FIG8B_TEMPERATURE:g}, budget {b}, remove {rule}",
                    {"temperature": FIG8B_TEMPERATURE, "length_scaled": False, "budget": b, "removal": rule}))
    return out


# ----------------------------------------------------------------------------------------------
# CLI


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--preset", default="small", choices=_config.PRESET_NAMES, help="sizes of everything (default: small)")
    parser.add_argument("--seed", type=int, default=0, help="first scenario seed (default 0)")
    parser.add_argument("--seeds", type=int, default=1, help="number of scenario seeds, seed .. seed+N-1 (default 1)")
    parser.add_argument("--out", default=None, help="output directory (default: results/<preset>)")
    parser.add_argument("--cache-dir", default=None, help="cache directory (default: $SELFHELP_CACHE or ~/.cache/selfhelp-env)")
    parser.add_argument("--random-repeats", type=int, default=5, help="random equal-size sets per cycle (default 5)")
    parser.add_argument("--temperature", type=float, default=None,
                        help="retrieval exponent of the main policy (default: the preset's, 1)")
    parser.add_argument("--per-word", action="store_true",
                        help="main policy retrieves by Perplexity^-temperature (DESIGN.md's 1/perplexity reading) "
                             "instead of the presets' literal Eq. 6 product P(d_q|d_j)^temperature")
    parser.add_argument("--no-figures", action="store_true", help="skip the figures (tables only)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")


def run(args: argparse.Namespace) -> int:
    out = Path(args.out) if args.out else Path("results") / args.preset
    t = time.perf_counter()
    res = run_experiment(
        preset=args.preset,
        seed=args.seed,
        n_seeds=args.seeds,
        out=out,
        cache=args.cache_dir,
        progress=not args.no_progress,
        random_repeats=args.random_repeats,
        figures=not args.no_figures,
        overrides={
            **({} if args.temperature is None else {"evolution__temperature": args.temperature}),
            **({"evolution__length_scaled": False} if args.per_word else {}),
        } or None,
    )
    agg = res["aggregate"]
    print(f"selfhelp reproduce: preset {args.preset}, seeds {res['seeds']}, {time.perf_counter() - t:.1f} s")
    print(f"  max precision, first -> last cycle (mean over seeds): {agg['evolved_max_precision'][1]:.3f} -> "
          f"{agg['evolved_max_precision'][-1]:.3f}; random equal-size set at the end: {agg['random_max_precision'][-1]:.3f}; "
          f"whole repository: {agg['whole_max_precision']:.3f}")
    print(f"  wrote {out / 'report.md'}, {out / 'results.json'} and {len(res.get('figures', []))} figures")
    return 0


# ----------------------------------------------------------------------------------------------
# the experiment


def _tqdm(iterable, progress: bool, **kw):
    if not progress:
        return iterable
    from tqdm.auto import tqdm

    return tqdm(iterable, **kw)


def run_seed(scn, seed: int, random_repeats: int = 5, progress: bool = False) -> dict[str, Any]:
    """Algorithm 1 and the controls on one scenario; every number as plain Python types."""
    cfg = scn.config.evolution
    evo = scn.evolution(rng=seed)
    D = evo.arrays.n_repository
    rng = np.random.default_rng([seed, 1])
    rng_ctrl = np.random.default_rng([seed, 2])
    lp = evo.arrays.route_repo_log_perplexity
    m0 = evo.evaluate()
    cycles = [_cycle_record(0, evo.sampling_set, m0, None)]
    curves = [(m0.recall, m0.precision)]
    snapshots = [evo.sampling_set]
    step_times = []
    for _ in _tqdm(range(cfg.n_cycles), progress, desc=f"seed {seed}: cycles", unit="cycle", leave=False):
        r = evo.step(rng=rng)
        step_times.append(r.seconds)
        cycles.append(_cycle_record(r.cycle + 1, evo.sampling_set, r.metrics, r))
        curves.append((r.metrics.recall, r.metrics.precision))
        snapshots.append(evo.sampling_set)
    final_ss = evo.sampling_set
    # control 1: random sets of the same size as the evolved set after each cycle
    for rec, ss in zip(cycles, snapshots):
        size = rec["sampling_set_size"]
        sets = [rng_ctrl.choice(D, size=size, replace=False) for _ in range(random_repeats)]
        ms = [evo.evaluate_sampling_set(idx) for idx in sets]
        # how well the sampling set explains the whole route: mean over route images of
        # min_{j in SS} log perplexity (lower = less perplexed; the quantity Algorithm 1 targets)
        rec["route_log_perplexity"] = float(lp[:, ss].min(axis=1).mean())
        rec["random_route_log_perplexity"] = float(np.mean([lp[:, idx].min(axis=1).mean() for idx in sets]))
        rec["random_max_precision"] = float(np.mean([m.max_precision for m in ms]))
        rec["random_max_precision_std"] = float(np.std([m.max_precision for m in ms]))
        rec["random_average_precision"] = float(np.mean([m.average_precision for m in ms]))
        rec["random_recall_at_100"] = float(np.mean([m.recall_at_100 for m in ms]))
    # control 2: Algorithm 1 with random queries of each section (same k, n)
    evo_rq = scn.evolution(rng=seed)
    rng_rq = np.random.default_rng([seed, 3])
    rq = [evo_rq.evaluate().summary()]
    while not evo_rq.done:
        sec = evo_rq.section_indices()
        q = rng_rq.choice(sec, size=min(cfg.k_novel, sec.size), replace=False)
        rq.append(evo_rq.step(rng=rng_rq, queries=q).metrics.summary())
    # the retrieval exponent (DESIGN.md): 1/perplexity weights (temperature 1) up to the
    # literal Eq. 6 product (temperature N_q); each with a random equal-size control at the end
    sweep = []
    for label, over in sweep_variants(scn.config.preset):
        if evo.arrays.route_lengths is None and over.get("length_scaled"):
            continue
        conf = {k: v for k, v in over.items() if k != "random_queries"}
        e = scn.evolution(config=dataclasses.replace(cfg, **conf), rng=seed)
        rng_e = np.random.default_rng([seed, 1])
        rng_q = np.random.default_rng([seed, 3])
        rng_r = np.random.default_rng([seed, 5])
        rows = [(e.evaluate(), e.sampling_set)]
        while not e.done:
            q = None
            if over.get("random_queries"):  # introspection switched off: k random images of the section
                sec = e.section_indices()
                q = rng_q.choice(sec, size=min(e.config.k_novel, sec.size), replace=False)
            rows.append((e.step(rng=rng_e, queries=q).metrics, e.sampling_set))
        rec = {"label": label, **over, "sizes": [], "max_precision": [], "average_precision": [],
               "random_max_precision": [], "random_average_precision": [], "route_log_perplexity": [],
               "random_route_log_perplexity": []}
        for m, ss in rows:
            sets = [rng_r.choice(D, size=ss.size, replace=False) for _ in range(random_repeats)]
            ms = [e.evaluate_sampling_set(idx) for idx in sets]
            rec["sizes"].append(int(ss.size))
            rec["max_precision"].append(float(m.max_precision))
            rec["average_precision"].append(float(m.average_precision))
            rec["random_max_precision"].append(float(np.mean([x.max_precision for x in ms])))
            rec["random_average_precision"].append(float(np.mean([x.average_precision for x in ms])))
            rec["route_log_perplexity"].append(float(lp[:, ss].min(axis=1).mean()))
            rec["random_route_log_perplexity"].append(float(np.mean([lp[:, idx].min(axis=1).mean() for idx in sets])))
        rec["_curves"] = [(m.recall, m.precision) for m, _ in rows]
        sweep.append(rec)
    # control 3: the whole repository
    whole = evo.evaluate_sampling_set(np.arange(D))
    last_rand = evo.evaluate_sampling_set(np.random.default_rng([seed, 4]).choice(D, size=final_ss.size, replace=False))
    repo_th, route_th = _themes(scn.repository), _themes(scn.route)
    names = sorted(set(repo_th) | set(route_th))

    def share(th):
        return {t: float(np.mean(th == t)) for t in names}

    return {
        "seed": seed,
        "theme_share": {"repository": share(repo_th), "route": share(route_th),
                        "evolved_sampling_set": share(repo_th[final_ss]),
                        "route_queries": share(route_th[np.concatenate([c["queries"] for c in cycles[1:]]).astype(int)])
                        if len(cycles) > 1 else {}},
        "n_repository": D,
        "n_route": evo.arrays.n_route,
        "n_gt_pairs": int(evo.arrays.gt_pairs.shape[0]),
        "n_queries_with_true_match": int(evo.has_true_match.sum()),
        "cycles": cycles,
        "random_queries": rq,
        "temperature_sweep": sweep,
        "whole_repository": whole.summary(),
        "final_sampling_set": final_ss.tolist(),
        "step_seconds_median": float(np.median(step_times)) if step_times else 0.0,
        "step_seconds": step_times,
        "_curves": curves,
        "_controls": [("random set, final size", last_rand.recall, last_rand.precision),
                      ("whole repository", whole.recall, whole.precision)],
    }


def _cycle_record(cycle: int, ss: np.ndarray, m, r) -> dict[str, Any]:
    rec = {"cycle": cycle, **m.summary()}
    if r is not None:
        rec.update({
            "queries": r.queries.tolist(),
            "query_redundancy_mean": float(np.mean(r.query_redundancy)) if r.query_redundancy.size else 0.0,
            "n_added": int(r.added.size),
            "n_removed": int(r.removed.size),
        })
    return rec


def aggregate(per_seed: list[dict[str, Any]]) -> dict[str, Any]:
    """Mean and standard deviation over seeds of the per-cycle metrics."""

    def stack(key, src="cycles"):
        return np.array([[c[key] for c in s[src]] for s in per_seed], dtype=float)

    ev, rnd = stack("max_precision"), stack("random_max_precision")
    rq = stack("max_precision", "random_queries")
    out = {
        "cycles": list(range(ev.shape[1])),
        "evolved_max_precision": ev.mean(0).tolist(),
        "evolved_max_precision_std": ev.std(0).tolist(),
        "evolved_average_precision": stack("average_precision").mean(0).tolist(),
        "random_max_precision": rnd.mean(0).tolist(),
        "random_max_precision_std": rnd.std(0).tolist(),
        "random_average_precision": stack("random_average_precision").mean(0).tolist(),
        "random_queries_max_precision": rq.mean(0).tolist(),
        "sampling_set_size": stack("sampling_set_size").mean(0).tolist(),
        "route_log_perplexity": stack("route_log_perplexity").mean(0).tolist(),
        "random_route_log_perplexity": stack("random_route_log_perplexity").mean(0).tolist(),
        "whole_max_precision": float(np.mean([s["whole_repository"]["max_precision"] for s in per_seed])),
        "whole_average_precision": float(np.mean([s["whole_repository"]["average_precision"] for s in per_seed])),
    }
    sw = [s["temperature_sweep"] for s in per_seed]
    if sw and sw[0] and all(len(x) == len(sw[0]) for x in sw):
        out["temperature_sweep"] = []
        for i in range(len(sw[0])):
            rec = {k: sw[0][i][k] for k in ("label", "temperature", "length_scaled", "budget", "removal", "random_queries")
                   if k in sw[0][i]}
            for key in ("sizes", "max_precision", "average_precision", "random_max_precision",
                        "random_average_precision", "route_log_perplexity", "random_route_log_perplexity"):
                a = np.array([x[i][key] for x in sw], dtype=float)
                rec[key] = a.mean(0).tolist()
                if key in ("max_precision", "random_max_precision"):
                    rec[key + "_std"] = a.std(0).tolist()
            mp = np.array([x[i]["max_precision"] for x in sw], dtype=float)[:, 1:]
            rmp = np.array([x[i]["random_max_precision"] for x in sw], dtype=float)[:, 1:]
            ap = np.array([x[i]["average_precision"] for x in sw], dtype=float)[:, 1:]
            rap = np.array([x[i]["random_average_precision"] for x in sw], dtype=float)[:, 1:]
            rec["mp_minus_random_mean"] = float((mp - rmp).mean())
            rec["mp_minus_random_per_seed"] = (mp - rmp).mean(1).tolist()
            rec["ap_minus_random_mean"] = float((ap - rap).mean())
            rec["cycles_ahead"] = int((mp.mean(0) > rmp.mean(0)).sum())
            rec["cycles_behind"] = int((mp.mean(0) < rmp.mean(0)).sum())
            out["temperature_sweep"].append(rec)
    diff = ev[:, 1:] - rnd[:, 1:]
    out["evolved_minus_random_mean_over_cycles"] = float(diff.mean())
    out["evolved_minus_random_per_seed"] = diff.mean(1).tolist()
    out["evolved_beats_random_cycles"] = int((ev[:, 1:].mean(0) > rnd[:, 1:].mean(0)).sum())
    out["rise_first_to_last"] = float(ev[:, -1].mean() - ev[:, 1].mean())
    return out


def run_experiment(
    preset: str = "small",
    seed: int = 0,
    n_seeds: int = 1,
    out: str | os.PathLike = "results/small",
    cache: Cache | str | None = None,
    progress: bool = True,
    random_repeats: int = 5,
    figures: bool = True,
    overrides: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Run the experiment and write ``results.json``, ``report.md`` and the figures into ``out``."""
    from selfhelp_env.scenario import Scenario, ScenarioConfig

    _config.check_preset(preset)
    _config.check_int("seed", seed, 0)
    _config.check_int("n_seeds", n_seeds, 1)
    _config.check_int("random_repeats", random_repeats, 1)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cache = as_cache(cache)
    t_all = time.perf_counter()
    timings: dict[str, Any] = {"build": {}, "evolution": {}}
    per_seed, first_scn = [], None
    seeds = list(range(seed, seed + n_seeds))
    for s in _tqdm(seeds, progress and n_seeds > 1, desc="scenario seeds", unit="seed"):
        t = time.perf_counter()
        scn = Scenario.build(ScenarioConfig.from_preset(preset, seed=s, **(overrides or {})), cache=cache, progress=progress)
        timings["build"][str(s)] = {"seconds": time.perf_counter() - t, **{k: float(v) for k, v in scn.timings.items()}}
        t = time.perf_counter()
        per_seed.append(run_seed(scn, s, random_repeats, progress))
        timings["evolution"][str(s)] = time.perf_counter() - t
        if first_scn is None:
            first_scn = scn
        else:
            del scn
    agg = aggregate(per_seed)
    fig_info: dict[str, Any] = {}
    fig_files: list[str] = []
    if figures:
        t = time.perf_counter()
        fig_info, fig_files = make_figures(first_scn, per_seed, agg, out, cache, progress)
        timings["figures"] = time.perf_counter() - t
    timings["total"] = time.perf_counter() - t_all
    results = {
        "preset": preset,
        "seeds": seeds,
        "config": _config_summary(first_scn),
        "aggregate": agg,
        "per_seed": [_public(s) for s in per_seed],
        "figures": fig_files,
        "figure_data": fig_info,
        "timings": timings,
        "machine": {"python": platform.python_version(), "cpus": os.cpu_count()},
    }
    (out / "results.json").write_text(json.dumps(results, indent=1, default=_json_default))
    (out / "report.md").write_text(render_report(results))
    return results


def _public(obj):
    """Drop private (``_``-prefixed) keys, recursively, before writing JSON."""
    if isinstance(obj, dict):
        return {k: _public(v) for k, v in obj.items() if not str(k).startswith("_")}
    if isinstance(obj, list):
        return [_public(v) for v in obj]
    return obj


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


def _config_summary(scn) -> dict[str, Any]:
    import dataclasses

    c = scn.config
    return {p: dataclasses.asdict(getattr(c, p)) for p in ("world", "vision", "topics", "fabmap", "evolution")}


# ----------------------------------------------------------------------------------------------
# figures


def make_figures(scn, per_seed, agg, out: Path, cache: Cache, progress: bool) -> tuple[dict[str, Any], list[str]]:
    """Compute the data of Fig. 3-8 (first seed) and draw them; returns (numbers, file names)."""
    from selfhelp_env import figures as F

    info: dict[str, Any] = {}
    files: list[str] = []
    settings = FIGURE_SETTINGS[scn.config.preset]

    def save(name, fn, *a, **kw):
        try:
            fn(*a, path=out / name, **kw)
            files.append(name)
        except Exception as exc:  # a figure must not lose the run's numbers
            log.exception("figure %s failed: %s", name, exc)
            info.setdefault("errors", {})[name] = repr(exc)

    steps = ["fig3-4", "fig5", "fig6", "fig7", "fig8"]
    for step in _tqdm(steps, progress, desc="figures", unit="fig"):
        try:
            if step == "fig3-4":
                curves, final = topic_count_curves(scn, settings["fig4_topics"], settings["extra_iter"], cache, progress)
                info["fig34_sweeps"] = {str(t): int(curves[t].size) for t in curves}
                fig3 = {t: curves[t] for t in settings["fig3_topics"] if t in curves}
                info["fig4_loglik_vs_T"] = {str(t): v for t, v in final.items()}
                info["fig4_best_T"] = int(max(final, key=final.get))
                save("fig3_gibbs_convergence.png", F.fig3_gibbs_convergence, fig3)
                save("fig4_model_selection.png", F.fig4_model_selection, final, chosen=scn.config.topics.n_topics)
            elif step == "fig5":
                patches, labels, meta = topic_patches(scn)
                info["fig5"] = meta
                save("fig5_topic_patches.png", F.fig5_topic_patches, patches, labels)
            elif step == "fig6":
                rows, meta = retrieval_examples(scn)
                info["fig6"] = meta
                save("fig6_retrieval.png", F.fig6_retrieval, None, (), (), rows=rows)
            elif step == "fig7":
                data, meta = novelty_examples(scn, settings["college_topics"], settings["n_iter"], cache, progress)
                info["fig7"] = meta
                save("fig7_novelty.png", F.fig7_novelty, **data)
            elif step == "fig8":
                s0 = per_seed[0]
                curves = [(f"cycle {i}" + (" (1 image)" if i == 0 else f", |SS|={s0['cycles'][i]['sampling_set_size']}"), r, p)
                          for i, (r, p) in enumerate(s0["_curves"])]
                save("fig8_pr_curves.png", F.fig8_pr_curves, curves, s0["_controls"],
                     title=f"Fig. 8: precision-recall after each cycle (retrieval weights Perplexity^-{_t_label(scn)})")
                for rec in s0.get("temperature_sweep", []):
                    # Fig. 8 (b): the literal Eq. 6 reading, where the set grows gradually
                    if rec.get("length_scaled") and not rec.get("budget") and not rec.get("random_queries"):
                        curves_b = [(f"cycle {i}, SS size {rec['sizes'][i]}", r, p) for i, (r, p) in enumerate(rec["_curves"])]
                        save("fig8b_pr_curves_eq6.png", F.fig8_pr_curves, curves_b, s0["_controls"][1:],
                             title=f"Fig. 8 (b): precision-recall per cycle, {rec['label']}")
                cyc = np.array(agg["cycles"])
                t_main = _t_label(scn)
                series = {
                    f"Algorithm 1, Perplexity^-{t_main}": (agg["evolved_max_precision"], agg["evolved_max_precision_std"]),
                    f"random set, same size (Perplexity^-{t_main})": (agg["random_max_precision"], agg["random_max_precision_std"]),
                }
                for r in agg.get("temperature_sweep", []):
                    if r.get("length_scaled") and not r.get("budget") and not r.get("random_queries"):
                        series["Algorithm 1, literal Eq. 6"] = (r["max_precision"], r["max_precision_std"])
                        series["random set, same size (Eq. 6)"] = (r["random_max_precision"], r["random_max_precision_std"])
                series["whole repository"] = (np.full(cyc.size, agg["whole_max_precision"]), None)
                save("max_precision_per_cycle.png", F.fig_cycle_metrics, cyc, series, "maximum precision",
                     title=f"Max precision per cycle (mean ± sd over {len(per_seed)} seed(s))")
                if agg.get("temperature_sweep"):
                    save("temperature_sweep.png", F.fig_temperature_sweep, agg["temperature_sweep"],
                         agg["whole_max_precision"], len(per_seed))
        except Exception as exc:
            log.exception("figure step %s failed", step)
            info.setdefault("errors", {})[step] = repr(exc)
    return info, files


def topic_count_curves(scn, topics, extra_iter, cache, progress) -> tuple[dict[int, np.ndarray], dict[int, float]]:
    """LDA on the repository for each T: log-likelihood per sweep (Fig. 3) and at convergence
    (mean of the last 10% of sweeps, Fig. 4). The scenario's own T reuses its cached model; other T
    run ``extra_iter`` sweeps."""
    from selfhelp_env import topics as tp

    curves, final = {}, {}
    main = scn.config.topics
    for t in _tqdm(list(topics), progress, desc="LDA for Fig. 3/4", unit="T", leave=False):
        cfg = main if int(t) == main.n_topics else dataclasses.replace(main, n_topics=int(t), n_iter=int(extra_iter), alpha=None)
        lda = tp.fit_cached(scn.repo_bags.counts, cfg, cache, progress, key_parts=("repository",))
        ll = np.asarray(lda.loglik_, dtype=float)
        curves[int(t)] = ll
        final[int(t)] = float(ll[-max(1, ll.size // 10):].mean())
    return curves, final


def _themes(imageset) -> np.ndarray:
    return np.asarray(imageset.themes).astype(str)


def topic_patches(scn, n_words: int = 5, n_inst: int = 4):
    """Fig. 5 data: two topics (the one most specific to park/foliage images and the one most
    specific to brick/plaster walls), their top words, and patches where those words occur."""
    from selfhelp_env.figures import extract_patch

    theta = np.asarray(scn.repo_theta)
    themes = _themes(scn.repository)
    phi = np.asarray(scn.lda.topic_word_)

    def topic_for(group):
        inside = np.isin(themes, group)
        if not inside.any() or inside.all():
            return int(np.argmax(theta.mean(0))), 0.0
        lift = theta[inside].mean(0) - theta[~inside].mean(0)
        return int(np.argmax(lift)), float(lift.max())

    t_fol, lift_f = topic_for(["park"])
    t_wall, lift_w = topic_for(["brick", "plaster"])
    if t_wall == t_fol:
        order = np.argsort(-(theta[np.isin(themes, ["brick", "plaster"])].mean(0)))
        t_wall = int(next(t for t in order if t != t_fol))
    bags = scn.repo_bags
    patches, labels, meta = [], [], {}
    for name, t in (("foliage/trees (park)", t_fol), ("walls/houses (brick, plaster)", t_wall)):
        top = np.argsort(-phi[t])[:n_words]
        rows = []
        for w in top:
            occ = bags.patches(int(w))  # (m, 4): image, x, y, size
            if occ.shape[0]:
                img = occ[:, 0].astype(np.int64)
                # prefer instances in images where topic t is strong, one per image
                order = np.argsort(-theta[img, t], kind="stable")
                occ, img = occ[order], img[order]
                _, first = np.unique(img, return_index=True)
                occ = occ[np.sort(first)][:n_inst]
            rows.append([extract_patch(scn.repository.images[int(o[0])], o[1], o[2], o[3]) for o in occ])
        patches.append(rows)
        share = {th: float(theta[themes == th, t].mean()) for th in np.unique(themes)}
        labels.append(f"topic {t}: {name}")
        meta[name] = {"topic": int(t), "top_words": top.tolist(), "mean_theta_by_theme": share}
    meta["lift"] = {"park": lift_f, "walls": lift_w}
    return patches, labels, meta


def retrieval_examples(scn, n_queries: int = 3, n_ret: int = 5):
    """Fig. 6 data: route queries of different themes and their most similar repository images."""
    lp = scn.route_repo_log_perplexity
    route_themes = _themes(scn.route)
    repo_themes = _themes(scn.repository)
    rng = np.random.default_rng(scn.config.seed)
    picked = []
    for th in rng.permutation(np.unique(route_themes)):
        cand = np.nonzero(route_themes == th)[0]
        picked.append(int(rng.choice(cand)))
        if len(picked) == n_queries:
            break
    rows, meta = [], []
    for q in picked:
        order = np.argsort(lp[q], kind="stable")[:n_ret]
        rows.append((scn.route.images[q], [scn.repository.images[j] for j in order],
                     [f"{repo_themes[j]}  ppl {np.exp(lp[q, j]):.0f}" for j in order],
                     f"query {q}: {route_themes[q]}"))
        meta.append({"query": q, "query_theme": route_themes[q], "retrieved": order.tolist(),
                     "retrieved_themes": repo_themes[order].tolist(),
                     "same_theme_fraction": float(np.mean(repo_themes[order] == route_themes[q])),
                     "chance_same_theme": float(np.mean(repo_themes == route_themes[q]))})
    # over all route images: how often the top-5 shares the query's theme, vs chance
    top = np.argsort(lp, axis=1, kind="stable")[:, :n_ret]
    same = (repo_themes[top] == route_themes[:, None]).mean()
    chance = np.mean([np.mean(repo_themes == t) for t in route_themes])
    return rows, {"examples": meta, "top5_same_theme_all_route": float(same), "chance": float(chance)}


def novelty_examples(scn, n_topics: int, n_iter: int, cache, progress, n_show: int = 5):
    """Fig. 7 data: topics learnt on college; redundancy of every urban image against the college
    corpus (Eq. 9); the most and least novel urban images and the theme shares."""
    from selfhelp_env import topics as tp

    tc = scn.config.topics
    cfg = dataclasses.replace(tc, n_topics=int(n_topics), n_iter=int(n_iter), alpha=None)
    lda = tp.fit_cached(scn.college_bags.counts, cfg, cache, progress, key_parts=("college",))
    model = tp.RetrievalModel.from_lda(lda, scn.college_bags.counts, lam=tc.lam, mu=tc.mu)
    red = np.asarray(model.redundancy(scn.repo_bags.counts), dtype=float)
    themes = _themes(scn.repository)
    col_themes = _themes(scn.college)
    order = np.argsort(red, kind="stable")  # most novel first
    most, least = order[:n_show], order[::-1][:n_show]
    dec = max(1, red.size // 10)
    all_t = list(dict.fromkeys(["brick", "park", "plaster", "shops", "modern", "plaza", "medieval"] + list(np.unique(themes))))
    all_t = [t for t in all_t if (themes == t).any()]
    table = {t: (float(np.mean(themes == t)), float(np.mean(themes[order[:dec]] == t)), float(np.mean(themes[order[-dec:]] == t)))
             for t in all_t}
    rng = np.random.default_rng(0)
    typ = rng.choice(len(scn.college), size=min(n_show, len(scn.college)), replace=False)
    data = dict(
        typical=[scn.college.images[i] for i in typ],
        typical_captions=[f"college: {col_themes[i]}" for i in typ],
        least_novel=[scn.repository.images[i] for i in least],
        least_captions=[f"R = {red[i]:.0f}  ({themes[i]})" for i in least],
        most_novel=[scn.repository.images[i] for i in most],
        most_captions=[f"R = {red[i]:.0f}  ({themes[i]})" for i in most],
        theme_table=table,
    )
    mean_r = {t: float(red[themes == t].mean()) for t in all_t}
    # what drives novelty: the share of an urban image's word occurrences that never occur in the
    # college set (their probability comes only from smoothing)
    seen = np.asarray((scn.college_bags.counts > 0).sum(axis=0)).ravel() > 0
    rc = scn.repo_bags.counts.tocsr()
    tot = np.maximum(np.asarray(rc.sum(axis=1)).ravel(), 1)
    unseen = np.asarray(rc.multiply((~seen)[None, :].astype(np.int32)).sum(axis=1)).ravel() / tot
    log_ppl = np.log(-red)
    meta_extra = {
        "mean_log_perplexity_by_theme": {t: float(log_ppl[themes == t].mean()) for t in all_t},
        "unseen_word_share_by_theme": {t: float(unseen[themes == t].mean()) for t in all_t},
        "corr_log_perplexity_unseen_share": float(np.corrcoef(log_ppl, unseen)[0, 1]) if red.size > 2 else 0.0,
        "corr_log_perplexity_n_words": float(np.corrcoef(log_ppl, tot)[0, 1]) if red.size > 2 else 0.0,
    }
    meta = {
        **meta_extra,
        "most_novel": [{"index": int(i), "R": float(red[i]), "theme": themes[i]} for i in most],
        "least_novel": [{"index": int(i), "R": float(red[i]), "theme": themes[i]} for i in least],
        "theme_share_all_most10_least10": table,
        "mean_redundancy_by_theme": mean_r,
        "college_themes": {t: int((col_themes == t).sum()) for t in np.unique(col_themes)},
    }
    return data, meta


# ----------------------------------------------------------------------------------------------
# report


def _pct(x: float) -> str:
    return f"{100 * x:.1f}"


def render_report(res: dict[str, Any]) -> str:
    agg = res["aggregate"]
    seeds = res["seeds"]
    L = [f"# Self Help reproduction: preset `{res['preset']}`, seeds {seeds}", ""]
    c = res["config"]
    L.append(f"Repository {res['per_seed'][0]['n_repository']} urban images; route {res['per_seed'][0]['n_route']} "
             f"images in {c['evolution']['n_cycles']} sections ({res['per_seed'][0]['n_gt_pairs']} ground-truth pairs, "
             f"{res['per_seed'][0]['n_queries_with_true_match']} queries with a true earlier match); "
             f"k = {c['evolution']['k_novel']} most novel, n = {c['evolution']['n_samples']} samples per cycle; "
             f"vocabulary {c['vision']['vocab_size']} words; {c['topics']['n_topics']} topics; main policy's retrieval "
             f"weights Perplexity^-{c['evolution']['temperature']:g}" + (" x N_q" if c['evolution']['length_scaled'] else "")
             + (f"; budget {c['evolution']['budget']} ({c['evolution']['removal']})" if c['evolution']['budget'] else "") + ".")
    L.append("")
    L.append("## Summary")
    L.append("")
    sz = agg["sampling_set_size"]
    L.append(f"- Main policy: max precision {_pct(agg['evolved_max_precision'][0])} % (one image) -> "
             f"{_pct(agg['evolved_max_precision'][1])} % after cycle 1 -> {_pct(agg['evolved_max_precision'][-1])} % after "
             f"cycle {agg['cycles'][-1]}; sampling set {sz[1]:.0f} -> {sz[-1]:.0f} of {res['per_seed'][0]['n_repository']} "
             f"images; evolved minus random equal-size set {100 * agg['evolved_minus_random_mean_over_cycles']:+.2f} points "
             f"(mean over cycles and seeds); whole repository {_pct(agg['whole_max_precision'])} %.")
    for r in agg.get("temperature_sweep", []):
        L.append(f"- {r['label']}: MP {_pct(r['max_precision'][1])} -> {_pct(r['max_precision'][-1])} %, set "
                 f"{r['sizes'][1]:.0f} -> {r['sizes'][-1]:.0f}; evolved minus random {100 * r['mp_minus_random_mean']:+.2f} "
                 f"points MP ({r['cycles_ahead']} cycles ahead, {r['cycles_behind']} behind), "
                 f"{100 * r['ap_minus_random_mean']:+.2f} points AP.")
    f7 = res.get("figure_data", {}).get("fig7")
    if f7:
        tab = f7["theme_share_all_most10_least10"]
        most = sorted(tab, key=lambda t: -tab[t][1])
        least = sorted(tab, key=lambda t: -tab[t][2])
        L.append("- Fig. 7 (topics learnt on college): most novel 10 % of urban images: "
                 + ", ".join(f"{t} {_pct(tab[t][1])} %" for t in most if tab[t][1] > 0)
                 + "; least novel 10 %: " + ", ".join(f"{t} {_pct(tab[t][2])} %" for t in least if tab[t][2] > 0) + ".")
    L.append("")
    L.append("## Max precision (MP) and average precision (AP) per cycle, mean over seeds (%)")
    L.append("")
    L.append("Cycle 0 is the initial sampling set (one random repository image). `random set` is a uniformly random "
             "repository subset of the same size as the evolved set; `random queries` runs Algorithm 1 with random "
             "instead of most novel images.")
    L.append("")
    L.append("| cycle | SS size | MP evolved | ± sd | AP evolved | MP random set | ± sd | AP random set | MP random queries "
             "| route log-ppl evolved | route log-ppl random |")
    L.append("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for i in agg["cycles"]:
        L.append(f"| {i} | {agg['sampling_set_size'][i]:.0f} | {_pct(agg['evolved_max_precision'][i])} | "
                 f"{_pct(agg['evolved_max_precision_std'][i])} | {_pct(agg['evolved_average_precision'][i])} | "
                 f"{_pct(agg['random_max_precision'][i])} | {_pct(agg['random_max_precision_std'][i])} | "
                 f"{_pct(agg['random_average_precision'][i])} | {_pct(agg['random_queries_max_precision'][i])} | "
                 f"{agg['route_log_perplexity'][i]:.3f} | {agg['random_route_log_perplexity'][i]:.3f} |")
    L.append(f"| whole repository | {res['per_seed'][0]['n_repository']} | {_pct(agg['whole_max_precision'])} | | "
             f"{_pct(agg['whole_average_precision'])} | | | | | | |")
    L.append("")
    L.append(f"- Max precision, cycle 1 -> cycle {agg['cycles'][-1]}: {_pct(agg['evolved_max_precision'][1])} % -> "
             f"{_pct(agg['evolved_max_precision'][-1])} % (paper: 58.3 % -> 65.3 %).")
    L.append(f"- Evolved minus random equal-size set, mean over cycles 1..{agg['cycles'][-1]}: "
             f"{100 * agg['evolved_minus_random_mean_over_cycles']:+.1f} points; per seed: "
             + ", ".join(f"{100 * d:+.1f}" for d in agg["evolved_minus_random_per_seed"])
             + f"; the evolved set is ahead in {agg['evolved_beats_random_cycles']} of {len(agg['cycles']) - 1} cycles.")
    L.append("- `route log-ppl`: mean over all route images of min over the sampling set of log Perplexity(d_q | d_j) "
             "(lower = the set explains the route better; what Algorithm 1's introspection targets).")
    L.append("")
    if agg.get("temperature_sweep"):
        L.append("## Retrieval exponent (DESIGN.md science note) and size budget, mean over seeds")
        L.append("")
        L.append("Algorithm 1 with retrieval weights `Perplexity(d_q|d_j)^-T` (T = 1: the 1/perplexity reading; "
                 "T = N_q: the literal Eq. 6 product). Each compared per cycle with random repository sets of the "
                 "same size. Differences are in percentage points, mean over cycles 1..end.")
        L.append("")
        L.append("| retrieval weights | SS size after cycle 1 / end | MP cycle 1 -> end (%) | random set MP cycle 1 -> end (%) "
                 "| MP evolved - random | per seed | cycles ahead / behind | AP evolved - random |")
        L.append("| --- | ---: | ---: | ---: | ---: | --- | ---: | ---: |")
        for r in agg["temperature_sweep"]:
            L.append(f"| {r['label']} | {r['sizes'][1]:.0f} / {r['sizes'][-1]:.0f} | {_pct(r['max_precision'][1])} -> "
                     f"{_pct(r['max_precision'][-1])} | {_pct(r['random_max_precision'][1])} -> "
                     f"{_pct(r['random_max_precision'][-1])} | {100 * r['mp_minus_random_mean']:+.2f} | "
                     + ", ".join(f"{100 * d:+.2f}" for d in r["mp_minus_random_per_seed"])
                     + f" | {r['cycles_ahead']} / {r['cycles_behind']} | {100 * r['ap_minus_random_mean']:+.2f} |")
        L.append("")
        for r in agg["temperature_sweep"]:
            L.append(f"<details><summary>{r['label']}: per cycle</summary>")
            L.append("")
            L.append("| cycle | SS size | MP evolved | MP random | AP evolved | AP random | route log-ppl evolved | random |")
            L.append("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
            for i in range(len(r["sizes"])):
                L.append(f"| {i} | {r['sizes'][i]:.0f} | {_pct(r['max_precision'][i])} | {_pct(r['random_max_precision'][i])} | "
                         f"{_pct(r['average_precision'][i])} | {_pct(r['random_average_precision'][i])} | "
                         f"{r['route_log_perplexity'][i]:.3f} | {r['random_route_log_perplexity'][i]:.3f} |")
            L.append("")
            L.append("</details>")
            L.append("")
    ts = res["per_seed"][0].get("theme_share")
    if ts:
        L.append(f"Theme shares (seed {res['per_seed'][0]['seed']}, %):")
        L.append("")
        names = list(ts["repository"])
        L.append("| set | " + " | ".join(names) + " |")
        L.append("| --- | " + " | ".join("---:" for _ in names) + " |")
        for k, v in ts.items():
            if v:
                L.append(f"| {k} | " + " | ".join(_pct(v.get(t, 0.0)) for t in names) + " |")
        L.append("")
    if len(seeds) > 1:
        L.append("## Per seed: max precision per cycle (%)")
        L.append("")
        L.append("| seed | " + " | ".join(str(i) for i in agg["cycles"]) + " | whole |")
        L.append("| ---: | " + " | ".join("---:" for _ in agg["cycles"]) + " | ---: |")
        for s in res["per_seed"]:
            L.append(f"| {s['seed']} | " + " | ".join(_pct(cy["max_precision"]) for cy in s["cycles"])
                     + f" | {_pct(s['whole_repository']['max_precision'])} |")
        L.append("")
    fd = res.get("figure_data", {})
    if "fig7" in fd:
        f7 = fd["fig7"]
        L.append("## Fig. 7: novelty of urban images under topics learnt on college")
        L.append("")
        L.append("| theme | share of all | share of 10 % most novel | share of 10 % least novel | mean log Perplexity "
                 "| share of words unseen in college (%) |")
        L.append("| --- | ---: | ---: | ---: | ---: | ---: |")
        for t, (a, m, l) in f7["theme_share_all_most10_least10"].items():
            L.append(f"| {t} | {_pct(a)} | {_pct(m)} | {_pct(l)} | {f7['mean_log_perplexity_by_theme'][t]:.2f} | "
                     f"{_pct(f7['unseen_word_share_by_theme'][t])} |")
        L.append("")
        L.append(f"Correlation over urban images of log Perplexity (= log(-R)) with the share of their words never seen "
                 f"in college: {f7['corr_log_perplexity_unseen_share']:.2f}; with their number of words: "
                 f"{f7['corr_log_perplexity_n_words']:.2f}.")
        L.append("")
        L.append("Most novel: " + ", ".join(f"{e['theme']} (R={e['R']:.0f})" for e in f7["most_novel"]) + ".  ")
        L.append("Least novel: " + ", ".join(f"{e['theme']} (R={e['R']:.0f})" for e in f7["least_novel"]) + ".")
        L.append("")
    if "fig4_loglik_vs_T" in fd:
        L.append("## Fig. 4: log-likelihood at convergence against T")
        L.append("")
        L.append("| T | " + " | ".join(fd["fig4_loglik_vs_T"]) + " |")
        L.append("| --- | " + " | ".join("---:" for _ in fd["fig4_loglik_vs_T"]) + " |")
        L.append("| log P(w\\|z) | " + " | ".join(f"{v:.4g}" for v in fd["fig4_loglik_vs_T"].values()) + " |")
        L.append("")
        L.append(f"Maximum at T = {fd['fig4_best_T']}.")
        L.append("")
    if "fig6" in fd:
        L.append(f"## Fig. 6: retrieval. Top-5 repository images share the query's theme in "
                 f"{_pct(fd['fig6']['top5_same_theme_all_route'])} % of cases over all route images (chance "
                 f"{_pct(fd['fig6']['chance'])} %).")
        L.append("")
    if "errors" in fd:
        L.append("## Figure errors")
        L.append("")
        for k, v in fd["errors"].items():
            L.append(f"- {k}: `{v}`")
        L.append("")
    t = res["timings"]
    L.append("## Timings (s)")
    L.append("")
    L.append("| seed | scenario build | of which world | vision | topics | fabmap | evolution + controls | median cycle |")
    L.append("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for s in res["per_seed"]:
        b = t["build"][str(s["seed"])]
        L.append(f"| {s['seed']} | {b['seconds']:.1f} | {b.get('world', 0):.1f} | {b.get('vision', 0):.1f} | "
                 f"{b.get('topics', 0):.1f} | {b.get('fabmap', 0):.1f} | {t['evolution'][str(s['seed'])]:.2f} | "
                 f"{s['step_seconds_median'] * 1000:.2f} ms |")
    L.append("")
    if "figures" in t:
        L.append(f"Figures: {t['figures']:.1f} s. Total: {t['total']:.1f} s.")
    else:
        L.append(f"Total: {t['total']:.1f} s.")
    L.append("")
    if res["figures"]:
        L.append("## Figures")
        L.append("")
        for f in res["figures"]:
            L.append(f"![{f}]({f})")
        L.append("")
    return "\n".join(L)
