"""The data of the paper's figures (Fig. 3-8), computed from a scenario, and drawing them with
:mod:`selfhelp_env.figures`."""

from __future__ import annotations

import dataclasses
import logging
import os
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from selfhelp_env import world
from selfhelp_env._progress import progress_bar
from selfhelp_env.cache import Cache
from selfhelp_env.experiment import analysis, runs
from selfhelp_env.topics import RetrievalModel, fit_cached

log = logging.getLogger(__name__)

#: per preset: Fig. 3 topic counts (curves per Gibbs sweep; a subset of Fig. 4's) and Fig. 4 topic
#: counts (model selection; at least five), and the Gibbs sweeps EVERY Fig. 3/4 chain gets
#: (``None``: the preset's ``TopicConfig.n_iter``, so the scenario's own model is reused from the
#: cache; a number: every chain, the scenario's T included, is fitted with it). The college model
#: of Fig. 7 uses the scenario's own TopicConfig.
FIGURE_SETTINGS: dict[str, dict[str, Any]] = {
    # paper scale: each chain is ~1M tokens per sweep, so 200 sweeps (the paper's Fig. 3: T <= 200
    # converges within 200 sweeps) instead of the preset's 600
    "paper": {"fig3_topics": (3, 50, 100), "fig4_topics": (3, 10, 25, 50, 100), "sweeps": 200},
    "small": {"fig3_topics": (3, 50, 200), "fig4_topics": (3, 10, 25, 50, 100, 200), "sweeps": None},
    "tiny": {"fig3_topics": (3, 8), "fig4_topics": (2, 3, 5, 8, 12), "sweeps": None},
    "city": {"fig3_topics": (3, 50, 100), "fig4_topics": (3, 10, 25, 50, 100), "sweeps": 200},
}


def figure_sweeps(preset: str, topics: Any) -> int:
    """The Gibbs sweeps of every Fig. 3/4 chain on ``preset`` (``topics``: the scenario's TopicConfig)."""
    s = FIGURE_SETTINGS[preset]["sweeps"]
    return int(topics.n_iter if s is None else s)


def _t_label(evolution) -> str:
    c = evolution
    return ("N_q (Eq. 6)" if c.temperature == 1 else f"{c.temperature:g} N_q") if c.length_scaled else f"{c.temperature:g}"


def _themes(imageset) -> np.ndarray | None:
    """The images' town styles (``styles``, else ``themes``), or None when there are fewer than
    two (e.g. an image folder)."""
    if imageset is None:
        return None
    th = getattr(imageset, "styles", None)
    if th is None:
        th = getattr(imageset, "themes", None)
    if th is None:
        return None
    th = np.asarray(th).astype(str)
    return th if th.size and (th != "").all() and np.unique(th).size > 1 else None


def _style_names(*sets: np.ndarray) -> list[str]:
    """Style names in the world's own order (``world.STYLES`` or ``world.THEMES``), then any other."""
    known = list(getattr(world, "STYLES", getattr(world, "THEMES", ())))
    seen = set(np.concatenate(sets).tolist()) if sets else set()
    return [t for t in dict.fromkeys(known + sorted(seen)) if t in seen]


def make_figures(scn, first, results: dict[str, Any], cache: Cache, progress: bool,
                 seed_runs: Sequence[Any] | None = None) -> tuple[dict[str, Any], dict[str, bytes]]:
    """Compute the data of Fig. 3-8 (first seed ``first``, a ``SeedRun``) and of the per-cycle
    figure (every seed of ``seed_runs``, default ``[first]``: :func:`cycle_bands`) and draw them in
    memory; returns (numbers, ``{file name: PNG bytes}``), written by the caller; ``seconds`` holds
    each step's wall seconds. A figure that fails is recorded under ``errors`` (one log line;
    ``-vv`` shows the traceback); the run's numbers are never lost to a figure."""
    from selfhelp_env import figures  # matplotlib

    info: dict[str, Any] = {}
    files: dict[str, bytes] = {}
    settings = FIGURE_SETTINGS[scn.config.preset]
    has_styles = _themes(scn.repository) is not None

    def failed(what, exc):
        log.error("figure %s failed: %s: %s", what, type(exc).__name__, exc)
        log.debug("figure %s failed", what, exc_info=exc)
        info.setdefault("errors", {})[what] = repr(exc)

    def save(name, fn, *a, **kw):
        try:
            files[name] = figures.png_bytes(fn(*a, **kw))
        except Exception as exc:  # a figure must not lose the run's numbers
            failed(name, exc)

    steps = ["fig3-4", "fig5", "fig6", "fig7", "fig8"]
    seconds = info["seconds"] = {}
    for step in progress_bar(steps, progress, desc="figures", unit="fig"):
        t0 = time.perf_counter()
        try:
            if step == "fig5" and not has_styles:
                info.setdefault("skipped", {})[step] = "the images carry fewer than two town styles (an image folder)"
                continue
            if step == "fig7" and scn.college is None:
                info.setdefault("skipped", {})[step] = "no topic-training (college) set"
                continue
            if step == "fig3-4":
                sweeps = figure_sweeps(scn.config.preset, scn.config.topics)
                curves, final = topic_count_curves(scn, settings["fig4_topics"], sweeps, cache, progress)
                info["fig34_sweeps"] = {str(t): int(curves[t].size) for t in curves}
                fig3 = {t: curves[t] for t in settings["fig3_topics"] if t in curves}
                info["fig4_loglik_vs_T"] = {str(t): v for t, v in final.items()}
                info["fig4_best_T"] = int(max(final, key=lambda t: final[t]))
                save("fig3_gibbs_convergence.png", figures.fig3_gibbs_convergence, fig3)
                save("fig4_model_selection.png", figures.fig4_model_selection, final, chosen=scn.config.topics.n_topics,
                     title=f"Fig. 4: selecting the number of topics ({sweeps} Gibbs sweeps each)")
            elif step == "fig5":
                patches, labels, meta = topic_patches(scn)
                info["fig5"] = meta
                save("fig5_topic_patches.png", figures.fig5_topic_patches, patches, labels)
            elif step == "fig6":
                rows, meta = retrieval_examples(scn)
                info["fig6"] = meta
                save("fig6_retrieval.png", figures.fig6_retrieval, None, (), (), rows=rows)
            elif step == "fig7":
                data, meta = novelty_examples(scn, scn.config.topics.n_topics, scn.config.topics.n_iter, cache, progress)
                info["fig7"] = meta
                save("fig7_novelty.png", figures.fig7_novelty, **data)
            elif step == "fig8":
                ev = first.evolved
                pr_curves = [(f"cycle {i}" + (" (1 image)" if i == 0 else f", |SS|={ev.sizes[i]}"), r, p)
                             for i, (r, p) in enumerate(ev.curves)]
                head = results["headline_metric"]
                save("fig8_pr_curves.png", figures.fig8_pr_curves, pr_curves, [("whole repository", *first.whole_curve)],
                     title=f"Fig. 8: PR after each cycle ({'tolerant' if head.startswith('tolerant') else 'strict'} "
                           f"ground truth; retrieval tau = {_t_label(ev.config)}; seed {first.seed})")
                bands = cycle_bands(seed_runs or [first], head)
                info["per_cycle_bands"] = bands
                save(f"{head}_per_cycle.png", figures.fig_cycle_bands, bands)
                if results.get("secondary"):
                    save("secondary_sweeps.png", figures.fig_secondary_sweeps, results["secondary"], head)
        except Exception as exc:
            failed(step, exc)
        seconds[step] = time.perf_counter() - t0
    return info, files


#: the random stream of the per-cycle random sets of Algorithm 1 under the budget (the published
#: run's are the tables', stream 5; see :mod:`selfhelp_env.experiment.reproduce`)
BUDGET_CYCLE_STREAM = 11


def _band(ev: np.ndarray, ctrl: np.ndarray) -> dict[str, Any]:
    """One control at one cycle: the means over seeds of the control and of ``ev - ctrl`` (Algorithm
    1 minus control), the paired 95 % interval of that difference, and the band it gives around the
    control's mean (Algorithm 1's mean minus the interval's ends); ``None`` without an interval."""
    d = ev - ctrl
    lo, hi, _ = analysis.bootstrap_interval(d)
    mean_ev = float(ev.mean())
    return {"mean": float(ctrl.mean()), "diff_mean": float(d.mean()), "ci_low": lo, "ci_high": hi,
            "band_low": None if hi is None else mean_ev - hi, "band_high": None if lo is None else mean_ev - lo}


def _version(ev: np.ndarray, controls: dict[str, np.ndarray], oracle: np.ndarray | None, sizes: np.ndarray) -> dict[str, Any]:
    """``ev``: (seeds, cycles) of Algorithm 1; ``controls[label]``: (seeds, cycles); ``oracle``: (seeds,)
    at the final size or ``None``; ``sizes``: (seeds, cycles)."""
    out: dict[str, Any] = {"algorithm_1": ev.mean(0).tolist(), "sampling_set_size": sizes.mean(0).tolist(), "controls": {}}
    for label, c in controls.items():
        per = [_band(ev[:, j], c[:, j]) for j in range(ev.shape[1])]
        out["controls"][label] = {k: [p[k] for p in per] for k in per[0]}
    out["oracle_final"] = None if oracle is None else _band(ev[:, -1], oracle)
    return out


def cycle_bands(seed_runs: Sequence[Any], metric: str) -> dict[str, Any]:
    """The data of the per-cycle figure (:func:`selfhelp_env.figures.fig_cycle_bands`): ``metric``
    (the headline) per improvement cycle for Algorithm 1 as published and, when every seed ran it,
    under the budget, with each control per cycle (random sets of each cycle's size, random queries,
    the whole repository) as its mean over seeds and the paired 95 % interval over seeds of
    Algorithm 1 minus it at that cycle (``ci_low``/``ci_high``, ``None`` with fewer than 3 seeds),
    and the band that interval gives around the control (``band_low``/``band_high``); the oracle
    set at the final size only (``oracle_final``). The budgeted run's per-cycle random sets are
    drawn here (stream :data:`BUDGET_CYCLE_STREAM`, as many repeats as the published run's, one draw
    per distinct size); the claims (final cycle) are the results' ``claims``."""
    s0 = seed_runs[0]
    k = s0.keys.index(metric)

    def series(run) -> np.ndarray:
        return np.array([run.vector(s0.keys, c)[k] for c in range(len(run.metrics))])

    def oracle(values) -> np.ndarray | None:
        return None if any(v is None for v in values) else np.array([v[:, k].mean() for v in values])

    whole = np.array([[s.whole[metric]] for s in seed_runs])
    ev = np.array([series(s.evolved) for s in seed_runs])
    versions = {"as published": _version(
        ev, {"random set, same size": np.array([s.random_set_cycles[:, :, k].mean(0) for s in seed_runs]),
             "random queries": np.array([s.random_queries[:, :, k].mean(0) for s in seed_runs]),
             "whole repository": np.repeat(whole, ev.shape[1], axis=1)},
        oracle([s.oracle_set for s in seed_runs]), np.array([s.evolved.sizes for s in seed_runs]))}
    if all(getattr(s, "budgeted", None) is not None for s in seed_runs):
        bev = np.array([series(s.budgeted.evolved) for s in seed_runs])
        brs = []
        for s in seed_runs:
            sizes = np.asarray(s.budgeted.evolved.sizes)
            distinct = np.unique(sizes)
            vals = runs.random_set_values(s.ev, distinct.tolist(), s.keys, s.seed, range(s.random_set_cycles.shape[0]),
                                          stream=BUDGET_CYCLE_STREAM)[:, :, k].mean(0)
            brs.append(vals[np.searchsorted(distinct, sizes)])
        versions[f"under the budget (B = {s0.budgeted.budget})"] = _version(
            bev, {"random set, same size": np.array(brs),
                  "random queries": np.array([s.budgeted.random_queries[:, :, k].mean(0) for s in seed_runs]),
                  "whole repository": np.repeat(whole, bev.shape[1], axis=1)},
            oracle([s.budgeted.oracle_set for s in seed_runs]), np.array([s.budgeted.evolved.sizes for s in seed_runs]))
    return {"metric": metric, "n_seeds": len(seed_runs), "cycles": list(range(ev.shape[1])),
            "seeds": [int(s.seed) for s in seed_runs], "versions": versions}


def topic_count_curves(scn, topics, sweeps, cache, progress) -> tuple[dict[int, np.ndarray], dict[int, float]]:
    """LDA on the repository for each T, every chain with the same ``sweeps``: log-likelihood per
    sweep (Fig. 3) and at convergence (mean of the last 10 % of sweeps, Fig. 4). A chain whose
    config equals the scenario's own (same T, sweeps and priors) has its cache key, so it is loaded;
    any other T, or the scenario's T with other sweeps, is fitted. The chains are independent (each
    from its config's seed), so they run in threads (the Gibbs kernel releases the GIL), one per
    CPU this process may use, the largest T first; the results do not depend on the threads."""
    from concurrent.futures import ThreadPoolExecutor

    main = scn.config.topics
    ts = [int(t) for t in topics]
    threads = max(1, min(len(ts), len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1))

    def chain(t: int) -> np.ndarray:
        cfg = dataclasses.replace(main, n_topics=t, n_iter=int(sweeps), alpha=None)
        lda = fit_cached(scn.repo_bags.counts, cfg, cache, key_parts=("repository",), progress=progress and threads == 1)
        ll = np.asarray(lda.loglik_, dtype=float)
        if ll.size != int(sweeps):
            raise ValueError(f"T={t}: {ll.size} Gibbs sweeps recorded, expected {sweeps}")
        return ll

    with ThreadPoolExecutor(threads) as pool:
        futures = {t: pool.submit(chain, t) for t in sorted(ts, reverse=True)}
        done = {t: f.result() for t, f in progress_bar(list(futures.items()), progress, desc="LDA for Fig. 3/4",
                                                        unit="T", leave=False)}
    curves = {t: done[t] for t in ts}
    final = {t: float(ll[-max(1, ll.size // 10):].mean()) for t, ll in curves.items()}
    return curves, final


def specific_topics(theta: np.ndarray, styles: np.ndarray, n: int = 2) -> list[tuple[str, int, float]]:
    """``n`` (style, topic, lift) pairs, each a different style and topic: the topic whose mean
    proportion in that style's images most exceeds its mean elsewhere, largest lift first (no
    style names are assumed: they come from the images)."""
    names = [t for t in np.unique(styles) if 0 < (styles == t).sum() < styles.size]
    if not names:
        return []
    lift = np.array([theta[styles == t].mean(0) - theta[styles != t].mean(0) for t in names]).reshape(len(names), -1)
    out: list[tuple[str, int, float]] = []
    while len(out) < n and lift.size and np.isfinite(lift).any():
        i, t = np.unravel_index(np.nanargmax(lift), lift.shape)
        out.append((str(names[i]), int(t), float(lift[i, t])))
        lift[i, :] = -np.inf
        lift[:, t] = -np.inf
    return out


def topic_patches(scn, n_words: int = 5, n_inst: int = 4):
    """Fig. 5 data: the two topics most specific to a town style (:func:`specific_topics`; the
    paper shows foliage and walls), their top words, and patches where those words occur."""
    from selfhelp_env.figures import extract_patch  # matplotlib

    theta = np.asarray(scn.repo_theta)
    themes = _themes(scn.repository)
    phi = np.asarray(scn.lda.topic_word_)
    picked = specific_topics(theta, themes) if themes is not None else []
    if not picked:
        raise ValueError("Fig. 5 needs repository images of at least two styles")
    assert themes is not None  # topics were picked by style
    bags = scn.repo_bags
    patches, labels, meta = [], [], {}
    for name, t, lift in picked:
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
        labels.append(f"topic {t}: most specific to {name}")
        meta[name] = {"topic": int(t), "lift": lift, "top_words": top.tolist(), "mean_theta_by_theme": share}
    return patches, labels, meta


def retrieval_examples(scn, n_queries: int = 3, n_ret: int = 5):
    """Fig. 6 data: route queries (of different styles, when the images have styles) and their
    most similar repository images; with styles, how often the top 5 share the query's style."""
    lp = scn.route_repo_log_perplexity
    route_themes = _themes(scn.route)
    repo_themes = _themes(scn.repository)
    styled = route_themes is not None and repo_themes is not None
    rng = np.random.default_rng(scn.config.seed)
    if styled:
        assert route_themes is not None and repo_themes is not None
        picked = []
        for th in rng.permutation(np.unique(route_themes)):
            picked.append(int(rng.choice(np.nonzero(route_themes == th)[0])))
            if len(picked) == n_queries:
                break
    else:
        picked = sorted(int(q) for q in rng.choice(lp.shape[0], size=min(n_queries, lp.shape[0]), replace=False))
    rows, meta = [], []
    for q in picked:
        order = np.argsort(lp[q], kind="stable")[:n_ret]
        caps = [(f"{repo_themes[j]}  " if styled and repo_themes is not None else f"#{j}  ") + f"ppl {np.exp(lp[q, j]):.0f}" for j in order]
        rows.append((scn.route.images[q], [scn.repository.images[j] for j in order], caps,
                     f"query {q}" + (f": {route_themes[q]}" if styled and route_themes is not None else "")))
        ex = {"query": q, "retrieved": order.tolist()}
        if styled:
            assert route_themes is not None and repo_themes is not None
            ex.update({"query_theme": route_themes[q], "retrieved_themes": repo_themes[order].tolist(),
                       "same_theme_fraction": float(np.mean(repo_themes[order] == route_themes[q])),
                       "chance_same_theme": float(np.mean(repo_themes == route_themes[q]))})
        meta.append(ex)
    out: dict[str, Any] = {"examples": meta}
    if styled:  # over all route images: how often the top-5 shares the query's style, vs chance
        assert route_themes is not None and repo_themes is not None
        top = np.argsort(lp, axis=1, kind="stable")[:, :n_ret]
        out["top5_same_theme_all_route"] = float((repo_themes[top] == route_themes[:, None]).mean())
        out["chance"] = float(np.mean([np.mean(repo_themes == t) for t in route_themes]))
    return rows, out


def novelty_examples(scn, n_topics: int, n_iter: int, cache, progress, n_show: int = 5):
    """Fig. 7 data: topics learnt on college; redundancy of every urban image against the college
    corpus (Eq. 9); the most and least novel urban images and the theme shares."""
    tc = scn.config.topics
    cfg = dataclasses.replace(tc, n_topics=int(n_topics), n_iter=int(n_iter), alpha=None)
    lda = fit_cached(scn.college_bags.counts, cfg, cache, key_parts=("college",), progress=progress)
    model = RetrievalModel.from_lda(lda, scn.college_bags.counts, lam=tc.lam, mu=tc.mu)
    red = np.asarray(model.redundancy(scn.repo_bags.counts), dtype=float)
    themes = _themes(scn.repository)
    col_themes = _themes(scn.college)
    styled = themes is not None
    order = np.argsort(red, kind="stable")  # most novel first
    most, least = order[:n_show], order[::-1][:n_show]
    dec = max(1, red.size // 10)
    all_t = _style_names(themes) if themes is not None else []
    table = {} if themes is None else {t: (float(np.mean(themes == t)), float(np.mean(themes[order[:dec]] == t)), float(np.mean(themes[order[-dec:]] == t)))
             for t in all_t}

    def cap(i):
        return f"R = {red[i]:.0f}" + (f"  ({themes[i]})" if styled else f"  (#{i})")

    rng = np.random.default_rng(0)
    typ = rng.choice(len(scn.college), size=min(n_show, len(scn.college)), replace=False)
    data = dict(
        typical=[scn.college.images[i] for i in typ],
        typical_captions=[f"college: {col_themes[i]}" if col_themes is not None else f"topic-training #{i}" for i in typ],
        least_novel=[scn.repository.images[i] for i in least],
        least_captions=[cap(i) for i in least],
        most_novel=[scn.repository.images[i] for i in most],
        most_captions=[cap(i) for i in most],
        theme_table=table or None,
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
        "most_novel": [{"index": int(i), "R": float(red[i]), **({"theme": themes[i]} if themes is not None else {})}
                       for i in most],
        "least_novel": [{"index": int(i), "R": float(red[i]), **({"theme": themes[i]} if themes is not None else {})}
                        for i in least],
        "theme_share_all_most10_least10": table,
        "mean_redundancy_by_theme": mean_r,
        "college_themes": {} if col_themes is None else {t: int((col_themes == t).sum()) for t in np.unique(col_themes)},
    }
    return data, meta
