"""Rendering ``report.md`` (and the CLI's summary lines) from the results dict of
:func:`selfhelp_env.experiment.reproduce.run_experiment`. Pure functions of that dict."""

from __future__ import annotations

from typing import Any

from selfhelp_env.experiment import analysis

#: the paper's reported numbers (Sec. VI, Fig. 8), the only place they are written down
PAPER_REFERENCE: dict[str, Any] = {
    "max_precision_first_cycle": 0.583,
    "max_precision_last_cycle": 0.653,
    "n_cycles": 10,
    "source": "Self Help (Sec. VI, Fig. 8): City Centre route, 2,800-image urban repository",
}

CLAIM_TITLES = {
    "rise": "rises over the cycles (final minus cycle 1)",
    "random_set": "beats a random set of equal size",
    "random_queries": "most novel queries beat random queries",
    "whole_repository": "against the whole repository",
    "oracle_set": "against an oracle set of equal size (the route's own district kinds)",
    "budget_rise": "under the budget: rises over the cycles",
    "budget_random_set": "under the budget: beats a random set of equal size",
    "budget_random_queries": "under the budget: most novel queries beat random queries",
    "budget_whole_repository": "under the budget: against the whole repository",
    "budget_oracle_set": "under the budget: against an oracle set of equal size",
}


def _pct(x: float) -> str:
    return f"{100 * x:.1f}"


def _label(key: str) -> str:
    return key.replace("_", " ")


def summary_lines(res: dict[str, Any]) -> list[str]:
    """One line per claim on the headline metric (printed by the CLI)."""
    head = res["headline_metric"]
    pc = res["per_cycle"]
    lines = [f"{_label(head)} (points; mean [95 % interval] over {len(res['seeds'])} seed(s)): cycle 1 "
             f"{_pct(pc['evolved'][head][1])} -> final {_pct(pc['evolved'][head][-1])} %, whole repository "
             f"{_pct(pc['whole_repository'][head])} %"]
    for name, title in CLAIM_TITLES.items():
        if name in res["claims"]:
            lines.append(f"{title}: {analysis.fmt_claim(res['claims'][name][head])}")
    return lines


def _claims_table(res: dict[str, Any]) -> list[str]:
    L = ["| claim | metric | evolved minus control (points) | 95 % interval | verdict | smallest effect | MC error | per seed |",
         "| --- | --- | ---: | ---: | --- | --- | ---: | --- |"]
    for name, title in CLAIM_TITLES.items():
        if name not in res["claims"]:
            continue
        for key in res["metrics"]:
            s = res["claims"][name][key]
            ci = "not computed (n < 3)" if s["ci_low"] is None else f"[{analysis._pts(s['ci_low'], 100)}, {analysis._pts(s['ci_high'], 100)}]"
            mark = "**" if key == res["headline_metric"] else ""
            L.append(f"| {title} | {mark}{_label(key)}{mark} | {analysis._pts(s['diff_mean'], 100)} | {ci} | {s['verdict']} | "
                     f"{s.get('effect', '')} | {100 * s['mc_error']:.2f} | "
                     + ", ".join(f"{100 * d:+.1f}" for d in s["per_seed"]) + " |")
    return L


def render_report(res: dict[str, Any]) -> str:
    head = res["headline_metric"]
    seeds = res["seeds"]
    s0 = res["per_seed"][0]
    ev = res["config"]["evolution"]
    pc = res["per_cycle"]
    L = [f"# Self Help reproduction: preset `{res['preset']}`, {len(seeds)} seed(s) {seeds}", ""]
    L.append(f"Command: `{res['command']}`")
    L.append("")
    src = res["source"]
    L.append(f"Source: {src if isinstance(src, str) else ', '.join(f'{k} `{v}`' for k, v in src.items())}. "
             f"Repository {s0['n_repository']} images; route {s0['n_route']} images in {ev['n_cycles']} sections "
             f"({s0['n_gt_pairs']} strict / {s0['n_tolerant_pairs']} tolerant ground-truth pairs, "
             f"{s0['n_queries_with_true_match']} queries with a true earlier match); k = {ev['k_novel']} most novel, "
             f"n = {ev['n_samples']} samples per cycle; vocabulary {res['config']['vision'].get('vocab_size')} words; "
             f"{res['config']['topics']['n_topics']} topics; retrieval tau = {ev['temperature']:g}"
             + (" x N_q" if ev["length_scaled"] else " (per word)") + ".")
    for roles in res.get("shared_folders") or []:
        flags = " and ".join("`--" + r.replace("_", "-") + "`" for r in roles)
        L.append("")
        L.append(f"**Note: {flags} are the same folder**: the same images serve both roles.")
    L.append("")
    L.append("## Claims")
    L.append("")
    L.append(f"Evidence per seed: {res['evidence']}. Interval: {res['interval']['method']} over seeds "
             f"({res['interval']['n_resamples']} resamples; none with fewer than {res['interval']['min_seeds']} seeds). "
             "\"holds\" only where the interval lies above 0, \"reversed\" where it lies below, \"not shown\" "
             f"otherwise; the smallest effect that matters is {100 * res.get('min_effect', analysis.MIN_EFFECT):g} points "
             "(\"reached\" where the interval lies beyond it). "
             f"Headline metric: **{_label(head)}**. MC error: Monte Carlo standard error of the "
             "difference from the finite random repeats."
             + (f" Algorithm 1 runs as published (no budget) and under an on-board budget of {res['budget']} images."
                if res.get("budget") else ""))
    L.append("")
    for name, r in res["random_repeats"].items():
        ok = "yes" if r["mc_below_third_of_half_width"] else (
            f"no at the cap of {r['cap']}, for " + ", ".join(_label(k) for k in r["metrics_above"]))
        L.append(f"- {name.replace('_', ' ')}: {r['repeats']} repeats per seed; MC error under a third of the "
                 f"interval's half-width for every metric: {ok}.")
    if len(seeds) < 10:
        L.append(f"- With {len(seeds)} seeds a bootstrap interval is too narrow (few distinct resamples): read the "
                 "intervals as optimistic.")
    L.append("")
    L += _claims_table(res)
    L.append("")
    L.append(f"Paper (City Centre): max precision {_pct(PAPER_REFERENCE['max_precision_first_cycle'])} % -> "
             f"{_pct(PAPER_REFERENCE['max_precision_last_cycle'])} % over {PAPER_REFERENCE['n_cycles']} cycles (one run, no "
             "interval, no controls).")
    L.append("")
    L.append("## Per cycle (mean over seeds, %)")
    L.append("")
    L.append("Cycle 0 is the initial sampling set (one random repository image). Descriptive only: the cycles are "
             "nested, so they are not separate evidence.")
    L.append("")
    keys = [k for k in (head, "max_precision") if k in pc["evolved"]]
    cols = " | ".join(f"{_label(k)} {w}" for k in keys for w in ("evolved", "random set", "random queries"))
    L.append(f"| cycle | SS size | {cols} | route log-ppl evolved | random set |")
    L.append("| ---: | ---: | " + " | ".join("---:" for _ in range(3 * len(keys))) + " | ---: | ---: |")
    rf = "route_log_perplexity"
    for i in pc["cycles"]:
        vals = " | ".join(_pct(pc[w][k][i]) for k in keys for w in ("evolved", "random_set", "random_queries"))
        L.append(f"| {i} | {pc['sampling_set_size'][i]:.0f} | {vals} | {pc['evolved'][rf][i]:.3f} | {pc['random_set'][rf][i]:.3f} |")
    L.append(f"| whole repository | {s0['n_repository']} | "
             + " | ".join(f"{_pct(pc['whole_repository'][k])} | |" for k in keys) + f" | {pc['whole_repository'][rf]:.3f} | |")
    L.append("")
    L.append("`route log-ppl`: mean over route images of min over the sampling set of log Perplexity(d_q | d_j) (lower = "
             "the set explains the route better; what introspection targets).")
    L.append("")
    if res.get("secondary"):
        L.append("## Secondary: retrieval exponent tau, Wei & Croft's lam and mu (mean over seeds)")
        L.append("")
        L.append(f"Each variant is Algorithm 1 with one setting changed (lam, mu: the route x repository log-perplexity "
                 f"recomputed with `topics.RetrievalModel`), compared at the final cycle with random sets of its own "
                 f"final size ({res['secondary_repeats']} repeats per seed).")
        L.append("")
        L.append(f"| group | variant | SS size cycle 1 / final | {_label(head)} cycle 1 -> final | max precision final "
                 f"| {_label(head)} minus random set (points) | verdict |")
        L.append("| --- | --- | ---: | ---: | ---: | ---: | --- |")
        for r in res["secondary"]:
            c = r["random_set"][head]
            ci = "" if c["ci_low"] is None else f" [{analysis._pts(c['ci_low'], 100)}, {analysis._pts(c['ci_high'], 100)}]"
            mp = _pct(r["final"]["max_precision"]) if "max_precision" in r["final"] else ""
            L.append(f"| {r['group']} | {r['label']} | {r['sizes'][1]:.0f} / {r['sizes'][-1]:.0f} | "
                     f"{_pct(r['cycle1'][head])} -> {_pct(r['final'][head])} | {mp} | {analysis._pts(c['diff_mean'], 100)}{ci} | "
                     f"{c['verdict']} |")
        L.append("")
    L += _size_sweep_section(res.get("repository_size_sweep"))
    if len(seeds) > 1:
        L.append(f"## Per seed: {_label(head)} per cycle (%)")
        L.append("")
        L.append("| seed | SS size final | " + " | ".join(f"cycle {i}" for i in pc["cycles"]) + " |")
        L.append("| ---: | ---: | " + " | ".join("---:" for _ in pc["cycles"]) + " |")
        for s in res["per_seed"]:
            L.append(f"| {s['seed']} | {s['sizes'][-1]} | " + " | ".join(_pct(v) for v in s["headline_per_cycle"]) + " |")
        L.append("")
    L += _figure_sections(res.get("figure_data", {}))
    t = res["timings"]
    L.append("## Timings (s)")
    L.append("")
    L.append("| seed | scenario build | runs and controls | peak RSS so far, MiB (this process / children) |")
    L.append("| ---: | ---: | ---: | ---: |")
    for s in res["per_seed"]:
        key = str(s["seed"])
        peak = t.get("peak_rss_mb", {}).get(key)
        rss = f"{peak['self']:,.0f} / {peak['children']:,.0f}" if peak else "not recorded"
        L.append(f"| {s['seed']} | {t['build'][key]['seconds']:.1f} | {t['runs'][key]:.1f} | {rss} |")
    L.append("")
    L.append(f"Added repeats: {t['added_repeats']:.1f} s. " + (f"Figures: {t['figures']:.1f} s. " if "figures" in t else "")
             + f"Total: {t['total']:.1f} s.")
    L.append("")
    if res.get("figures") or res.get("figures_not_written"):
        L.append("## Figures")
        L.append("")
        for f in res.get("figures") or []:
            L.append(f"![{f}]({f})")
        L.append("")
        if res.get("figures_not_written"):
            L.append("Not written (made, but the file could not be written):")
            L.append("")
            for f, why in res["figures_not_written"].items():
                L.append(f"- `{f}`: {why}")
            L.append("")
    return "\n".join(L)


def size_sweep_table(sweep: dict[str, Any]) -> list[str]:
    """The repository-size sweep (:mod:`.size_sweep`) as a Markdown table in points, and its trend."""
    L = ["| repository images | budget | oracle set minus Algorithm 1 under the budget | Algorithm 1 under the "
         "budget minus a random set |", "| ---: | ---: | --- | --- |"]
    for r in sweep["sizes"]:
        gap = r.get("oracle_minus_budgeted")
        L.append(f"| {r['n_repository']:,} | {r['budget']:,} | {analysis.fmt_claim(gap) if gap else 'no oracle pool'} | "
                 f"{analysis.fmt_claim(r['budgeted_minus_random_set'])} |")
    if sweep.get("trend"):
        L += ["", f"Trend ({sweep['trend']['meaning']}): {analysis.fmt_claim(sweep['trend'])}."]
    return L


def _size_sweep_section(sweep: dict[str, Any] | None) -> list[str]:
    if not sweep:
        return []
    return ["## Repository-size sweep", "",
            f"Algorithm 1 under each repository's budget (by its rule) on seeded nested subsets of the repository, "
            f"{_label(sweep['metric'])} after the final cycle, paired over the seeds (points).", "",
            *size_sweep_table(sweep), ""]


def _figure_sections(fd: dict[str, Any]) -> list[str]:
    L: list[str] = []
    if "fig4_loglik_vs_T" in fd:
        sweeps = sorted(set(fd.get("fig34_sweeps", {}).values()))
        L.append(f"## Fig. 4: log-likelihood at convergence against T ({', '.join(map(str, sweeps))} Gibbs sweeps each)")
        L.append("")
        L.append("| T | " + " | ".join(fd["fig4_loglik_vs_T"]) + " |")
        L.append("| --- | " + " | ".join("---:" for _ in fd["fig4_loglik_vs_T"]) + " |")
        L.append("| log P(w\\|z) | " + " | ".join(f"{v:.4g}" for v in fd["fig4_loglik_vs_T"].values()) + " |")
        L.append("")
        L.append(f"Maximum at T = {fd['fig4_best_T']}.")
        L.append("")
    if "top5_same_theme_all_route" in fd.get("fig6", {}):
        L.append(f"## Fig. 6: retrieval. Top-5 repository images share the query's style in "
                 f"{_pct(fd['fig6']['top5_same_theme_all_route'])} % of cases over all route images (chance "
                 f"{_pct(fd['fig6']['chance'])} %).")
        L.append("")
    if fd.get("fig7", {}).get("theme_share_all_most10_least10"):
        f7 = fd["fig7"]
        L.append("## Fig. 7: novelty of urban images under topics learnt on college")
        L.append("")
        L.append("| style | share of all | share of 10 % most novel | share of 10 % least novel | mean log Perplexity "
                 "| share of words unseen in college (%) |")
        L.append("| --- | ---: | ---: | ---: | ---: | ---: |")
        for t, (a, m, l) in f7["theme_share_all_most10_least10"].items():
            L.append(f"| {t} | {_pct(a)} | {_pct(m)} | {_pct(l)} | {f7['mean_log_perplexity_by_theme'][t]:.2f} | "
                     f"{_pct(f7['unseen_word_share_by_theme'][t])} |")
        L.append("")
        L.append(f"Correlation over urban images of log Perplexity with the share of their words never seen in college: "
                 f"{f7['corr_log_perplexity_unseen_share']:.2f}; with their number of words: "
                 f"{f7['corr_log_perplexity_n_words']:.2f}.")
        L.append("")
    for k, v in fd.get("skipped", {}).items():
        L.append(f"- {k} skipped: {v}")
    for k, v in fd.get("errors", {}).items():
        L.append(f"- {k} failed: `{v}`")
    if fd.get("skipped") or fd.get("errors"):
        L.append("")
    return L


#: the metrics of the results table of docs/RESULTS.md (the headline first)
README_METRICS = ("tolerant_average_precision", "tolerant_max_precision", "tolerant_recall_at_99",
                  "average_precision", "max_precision")


def readme_table(results: dict[str, dict[str, Any]]) -> str:
    """The results table of docs/RESULTS.md from ``{column title: results.json dict}`` (e.g. ``{"small, 10
    held-out seeds": ..., "paper, 3 held-out seeds": ...}``): per claim and metric, evolved minus
    control in points with its 95 % interval and verdict; the commands below the table."""
    cols = list(results)
    L = ["| claim | metric | " + " | ".join(cols) + " |", "| --- | --- | " + " | ".join("---" for _ in cols) + " |"]
    for name, title in CLAIM_TITLES.items():
        for key in README_METRICS:
            cells = [analysis.fmt_claim(r["claims"][name][key]) if key in r["claims"][name] else "" for r in results.values()]
            if any(cells):
                L.append(f"| {title} | {_label(key)} | " + " | ".join(cells) + " |")
    L.append("")
    L.append("Points = percentage points, evolved minus control, mean over seeds [95 % paired bootstrap interval]. "
             "Commands: " + "; ".join(f"{c}: `{r['command']}`" for c, r in results.items()) + ".")
    return "\n".join(L)
