"""Running Algorithm 1 and its controls on one scenario."""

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


def _themes(imageset) -> np.ndarray:
    return np.asarray(imageset.themes).astype(str)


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
