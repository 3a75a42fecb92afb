"""Rendering ``report.md`` from the results dict."""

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
