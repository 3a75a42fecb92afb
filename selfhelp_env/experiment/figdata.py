"""The data of the paper's figures (Fig. 3-8), computed from a scenario, and drawing them."""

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

from selfhelp_env.experiment.runs import FIGURE_SETTINGS, _t_label, _themes, _tqdm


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
