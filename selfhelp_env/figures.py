"""The paper's figures (Fig. 3-8) drawn with matplotlib (Agg backend) from plain arrays.

Every function takes the data it draws (no stage objects), returns the ``Figure`` and, when
``path`` is given, saves a PNG there (and closes the figure). ``selfhelp reproduce`` computes the
data (``selfhelp_env.experiment``) and calls these.
"""

from __future__ import annotations

import io
import logging
import os
from collections.abc import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from selfhelp_env._io import save_figure  # noqa: E402

log = logging.getLogger(__name__)

__all__ = [
    "fig3_gibbs_convergence",
    "fig4_model_selection",
    "fig5_topic_patches",
    "fig6_retrieval",
    "fig7_novelty",
    "fig8_pr_curves",
    "fig_cycle_metrics",
    "fig_cycle_bands",
    "fig_secondary_sweeps",
    "extract_patch",
    "png_bytes",
]


def png_bytes(fig, dpi: int = 110) -> bytes:
    """The figure drawn as PNG in memory (as :func:`_finish` saves it); the figure is closed."""
    buf = io.BytesIO()
    try:
        fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    finally:
        plt.close(fig)
    return buf.getvalue()


def _finish(fig, path: str | os.PathLike[str] | None, dpi: int = 110):
    if path is not None:
        try:
            save_figure(fig, path, dpi=dpi, bbox_inches="tight")
        finally:
            plt.close(fig)
        log.info("wrote %s", path)
    return fig


def fig3_gibbs_convergence(loglik_by_t: Mapping[int, np.ndarray], path=None, title: str | None = None):
    """Fig. 3: data log-likelihood ``log P(w|z)`` after each Gibbs iteration, one line per T."""
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for t in sorted(loglik_by_t):
        ll = np.asarray(loglik_by_t[t], dtype=float)
        ax.plot(np.arange(1, ll.size + 1), ll, label=f"T = {t}", lw=1.4)
    ax.set_xlabel("Gibbs sampling iteration")
    ax.set_ylabel("log P(w | z)")
    ax.set_title(title or "Fig. 3: MCMC convergence")
    ax.legend(loc="lower right")
    ax.grid(alpha=0.3)
    return _finish(fig, path)


def fig4_model_selection(loglik_vs_t: Mapping[int, float], chosen: int | None = None, path=None, title: str | None = None):
    """Fig. 4: converged data log-likelihood against the number of topics T."""
    ts = np.array(sorted(loglik_vs_t))
    ll = np.array([loglik_vs_t[t] for t in ts], dtype=float)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.plot(ts, ll, "o-", lw=1.4)
    best = int(ts[np.argmax(ll)])
    ax.axvline(best, color="C3", ls="--", lw=1, label=f"maximum at T = {best}")
    if chosen is not None and chosen != best:
        ax.axvline(chosen, color="C2", ls=":", lw=1, label=f"used T = {chosen}")
    ax.set_xscale("log")
    ax.set_xticks(ts)
    ax.set_xticklabels([str(t) for t in ts])
    ax.set_xlabel("number of topics T")
    ax.set_ylabel("log P(w | T) (at convergence)")
    ax.set_title(title or "Fig. 4: selecting the number of topics")
    ax.legend()
    ax.grid(alpha=0.3)
    return _finish(fig, path)


def extract_patch(image: np.ndarray, x: float, y: float, size: float, out: int = 40) -> np.ndarray:
    """A square RGB patch of side ``~2 * size`` around keypoint ``(x, y)``, resized to ``out`` px."""
    h, w = image.shape[:2]
    r = max(10, int(round(size)))
    x0, y0 = int(round(x)) - r, int(round(y)) - r
    pad = np.pad(image, ((r, r), (r, r), (0, 0)), mode="edge")
    crop = pad[y0 + r : y0 + 3 * r, x0 + r : x0 + 3 * r]
    if crop.size == 0:
        return np.zeros((out, out, 3), np.uint8)
    yi = np.linspace(0, crop.shape[0] - 1, out).round().astype(int)
    xi = np.linspace(0, crop.shape[1] - 1, out).round().astype(int)
    return crop[np.ix_(yi, xi)]


def fig5_topic_patches(
    patches: Sequence[Sequence[Sequence[np.ndarray]]],
    topic_labels: Sequence[str],
    path=None,
    title: str | None = None,
):
    """Fig. 5: for each topic, its most probable visual words along rows and instances of each
    word (image patches) along columns. ``patches[t][w]`` is a list of RGB patches."""
    n_top = len(patches)
    n_words = max(len(p) for p in patches)
    n_inst = max((len(w) for p in patches for w in p), default=1)
    fig, axes = plt.subplots(n_words, n_top * n_inst, figsize=(1.0 * n_top * n_inst + 0.6 * n_top, 1.05 * n_words + 0.6),
                             squeeze=False)
    for t in range(n_top):
        for w in range(n_words):
            for i in range(n_inst):
                ax = axes[w, t * n_inst + i]
                ax.set_xticks([])
                ax.set_yticks([])
                for s in ax.spines.values():
                    s.set_visible(False)
                if w < len(patches[t]) and i < len(patches[t][w]):
                    ax.imshow(patches[t][w][i])
                if t == 0 and i == 0 and w < len(patches[t]):
                    ax.set_ylabel(f"word {w + 1}", fontsize=7)
        axes[0, t * n_inst + n_inst // 2].set_title(topic_labels[t], fontsize=9)
    fig.suptitle(title or "Fig. 5: most probable visual words of two topics (rows) and their instances (columns)", fontsize=10)
    fig.subplots_adjust(wspace=0.08, hspace=0.1)
    return _finish(fig, path)


def fig6_retrieval(
    query: np.ndarray,
    retrieved: Sequence[np.ndarray],
    captions: Sequence[str],
    query_caption: str = "query",
    path=None,
    title: str | None = None,
    rows: Sequence[tuple[np.ndarray, Sequence[np.ndarray], Sequence[str], str]] | None = None,
):
    """Fig. 6: a query image (left, framed) and its most similar repository images.

    ``rows`` draws several queries, one per row, each ``(query, retrieved, captions, query_caption)``.
    """
    all_rows = list(rows) if rows is not None else [(query, retrieved, captions, query_caption)]
    n_col = 1 + max(len(r[1]) for r in all_rows)
    fig, axes = plt.subplots(len(all_rows), n_col, figsize=(2.2 * n_col, 1.9 * len(all_rows) + 0.4), squeeze=False)
    for r, (q, ims, caps, qc) in enumerate(all_rows):
        for c in range(n_col):
            ax = axes[r, c]
            ax.set_xticks([])
            ax.set_yticks([])
            if c == 0:
                ax.imshow(q)
                for s in ax.spines.values():
                    s.set_edgecolor("C3")
                    s.set_linewidth(3)
                ax.set_xlabel(qc, fontsize=7)
            elif c - 1 < len(ims):
                ax.imshow(ims[c - 1])
                ax.set_xlabel(caps[c - 1], fontsize=7)
            else:
                ax.axis("off")
    fig.suptitle(title or "Fig. 6: topic-model retrieval (query framed, five most similar repository images)", fontsize=10)
    fig.tight_layout()
    return _finish(fig, path)


def fig7_novelty(
    typical: Sequence[np.ndarray],
    typical_captions: Sequence[str],
    least_novel: Sequence[np.ndarray],
    least_captions: Sequence[str],
    most_novel: Sequence[np.ndarray],
    most_captions: Sequence[str],
    theme_table: Mapping[str, tuple[float, float, float]] | None = None,
    path=None,
    title: str | None = None,
):
    """Fig. 7: (a) typical images of the topic-training set (college), (b) the least novel and (c)
    the most novel repository (urban) images with their redundancy. ``theme_table`` maps a theme to
    ``(share among all, among the most novel, among the least novel)`` and is drawn as bars (d)."""
    n_col = max(len(typical), len(least_novel), len(most_novel))
    n_rows = 3 + (theme_table is not None)
    fig = plt.figure(figsize=(2.1 * n_col, 2.0 * 3 + (2.6 if theme_table is not None else 0)))
    gs = fig.add_gridspec(n_rows, n_col, height_ratios=[1, 1, 1] + ([1.3] if theme_table is not None else []))
    labels = ["(a) topic-training set (college)", "(b) least novel urban images", "(c) most novel urban images"]
    for r, (ims, caps) in enumerate([(typical, typical_captions), (least_novel, least_captions), (most_novel, most_captions)]):
        for c in range(n_col):
            ax = fig.add_subplot(gs[r, c])
            ax.set_xticks([])
            ax.set_yticks([])
            if c < len(ims):
                ax.imshow(ims[c])
                ax.set_xlabel(caps[c], fontsize=7)
            else:
                ax.axis("off")
            if c == 0:
                ax.set_ylabel(labels[r], fontsize=8)
    if theme_table is not None:
        ax = fig.add_subplot(gs[3, :])
        themes = list(theme_table)
        x = np.arange(len(themes))
        vals = np.array([theme_table[t] for t in themes], dtype=float)
        for i, lab in enumerate(["all urban images", "most novel 10%", "least novel 10%"]):
            ax.bar(x + (i - 1) * 0.27, vals[:, i], width=0.27, label=lab)
        ax.set_xticks(x)
        ax.set_xticklabels(themes)
        ax.set_ylabel("share of images")
        ax.set_title("(d) dominant theme of the images", fontsize=9)
        ax.legend(fontsize=8)
    fig.suptitle(title or "Fig. 7: detecting novel images (topics learnt on college)", fontsize=10)
    fig.tight_layout()
    return _finish(fig, path)


def fig8_pr_curves(
    curves: Sequence[tuple[str, np.ndarray, np.ndarray]],
    controls: Sequence[tuple[str, np.ndarray, np.ndarray]] = (),
    path=None,
    title: str | None = None,
):
    """Fig. 8: precision-recall after each improvement cycle (``(label, recall, precision)``), with
    control curves drawn dashed."""
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    cmap = plt.get_cmap("viridis")
    n = max(1, len(curves) - 1)
    for i, (lab, rec, prec) in enumerate(curves):
        ax.step(np.r_[0.0, rec], np.r_[prec[:1] if len(prec) else [1.0], prec], where="post",
                color=cmap(i / n), lw=1.3, label=lab)
    for j, (lab, rec, prec) in enumerate(controls):
        ax.step(np.r_[0.0, rec], np.r_[prec[:1] if len(prec) else [1.0], prec], where="post",
                color=["C3", "k", "C1", "C4"][j % 4], ls="--", lw=1.2, label=lab)
    ax.set_xlabel("recall")
    ax.set_ylabel("precision")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.02)
    ax.set_title(title or "Fig. 8: precision-recall after each improvement cycle")
    ax.legend(fontsize=7, loc="upper right", ncol=2)
    ax.grid(alpha=0.3)
    return _finish(fig, path)


def fig_cycle_metrics(
    cycles: np.ndarray,
    series: Mapping[str, tuple[np.ndarray, np.ndarray | None]],
    ylabel: str,
    path=None,
    title: str | None = None,
):
    """A metric against the improvement cycle: ``series[label] = (mean, std or None)``."""
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for i, (lab, (mean, std)) in enumerate(series.items()):
        mean = np.asarray(mean, dtype=float)
        style = "--" if (lab.startswith("random") or lab.startswith("whole")) else "o-"
        ax.plot(cycles, mean, style, lw=1.4, ms=4, label=lab, color=f"C{i}")
        if std is not None:
            std = np.asarray(std, dtype=float)
            ax.fill_between(cycles, mean - std, mean + std, alpha=0.15, color=f"C{i}")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("improvement cycle (0 = one random image)")
    ax.set_ylabel(ylabel)
    ax.set_title(title or ylabel)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _finish(fig, path)


#: the suffix of a band's label: the band belongs to the line labelled with the text before it
BAND_SUFFIX = ": paired 95 % interval"


def _nan(values) -> np.ndarray:
    """``None`` (no interval) as NaN, so no band is drawn there."""
    return np.array([np.nan if v is None else v for v in values], dtype=float)


def _control_with_band(ax, x, mean, low, high, label: str, color: str, style: str = "s--"):
    """A control's line and, around it, its band (``low``..``high``; the band's label is the line's
    plus :data:`BAND_SUFFIX`); returns the legend handle ``(line, band)`` and its text."""
    from matplotlib.patches import Patch

    (line,) = ax.plot(x, mean, style, lw=1.1, ms=3, color=color, label=label)
    lo, hi = _nan(low), _nan(high)
    if np.isfinite(lo).any():
        ax.fill_between(x, lo, hi, color=color, alpha=0.18, lw=0, label=label + BAND_SUFFIX)
        return (line, Patch(color=color, alpha=0.18)), label + " (band: paired 95 % interval)"
    return line, label


def fig_cycle_bands(data: Mapping, path=None, title: str | None = None):
    """The headline metric against the improvement cycle, one panel per version of Algorithm 1
    (as published, under the budget): Algorithm 1 (solid) and each control (dashed) with its paired
    95 % interval drawn as a band around the control's line (Algorithm 1's mean minus the interval
    of the per-seed difference, Algorithm 1 minus control, at that cycle): Algorithm 1 is ahead of a
    control at a cycle where its line clears that control's band. The oracle set, measured at the
    final size only, is a marker with the same interval at the last cycle. ``data`` is
    :func:`selfhelp_env.experiment.figdata.cycle_bands`'s."""
    from matplotlib.legend_handler import HandlerTuple

    versions = data["versions"]
    x = np.asarray(data["cycles"])
    metric = data["metric"].replace("_", " ")
    fig, axes = plt.subplots(1, len(versions), figsize=(6.2 * len(versions), 4.6), squeeze=False, sharey=True)
    colors = {"random set, same size": "C1", "random queries": "C2", "whole repository": "C7"}
    for ax, (name, v) in zip(axes[0], versions.items(), strict=True):
        handles, labels = [], []
        (alg,) = ax.plot(x, v["algorithm_1"], "o-", lw=1.6, ms=3.5, color="C0", label="Algorithm 1 (most novel queries)")
        handles.append(alg)
        labels.append(alg.get_label())
        for i, (lab, c) in enumerate(v["controls"].items()):
            h, t = _control_with_band(ax, x, c["mean"], c["band_low"], c["band_high"], lab,
                                      colors.get(lab, f"C{3 + i}"), "--" if lab.startswith("whole") else "s--")
            handles.append(h)
            labels.append(t)
        o = v.get("oracle_final")
        if o is not None:
            lo, hi = _nan([o["band_low"]])[0], _nan([o["band_high"]])[0]
            err = None if not np.isfinite(lo) else [[o["mean"] - lo], [hi - o["mean"]]]
            eb = ax.errorbar([x[-1] + 0.25], [o["mean"]], yerr=err, fmt="D", color="C3", ms=5, capsize=3,
                             label="oracle set, same size (final cycle)")
            handles.append(eb)
            labels.append("oracle set, same size (final cycle" + (", bar: paired 95 % interval)" if err else ")"))
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_xlabel("improvement cycle (0 = one random image)")
        ax.set_title(name, fontsize=10)
        ax.grid(alpha=0.3)
        if ax is axes[0][0]:
            legend = (handles, labels)
    axes[0][0].set_ylabel(metric)
    n = int(data["n_seeds"])
    note = ("bands: paired 95 % interval of Algorithm 1 minus the control, drawn around the control "
            "(Algorithm 1 is ahead where its line clears the band)" if n >= 3 else
            f"no intervals with {n} seed(s) (at least 3)")
    fig.suptitle(title or f"{metric} per cycle, mean over {n} seed(s); the claims use the final cycle only\n{note}",
                 fontsize=9)
    fig.tight_layout(rect=(0, 0.09, 1, 1))
    fig.legend(*legend, fontsize=7, loc="lower center", ncol=3, frameon=False,
               handler_map={tuple: HandlerTuple(ndivide=None, pad=0)})
    return _finish(fig, path)


def fig_secondary_sweeps(rows: Sequence[Mapping], metric: str, path=None, title: str | None = None):
    """Secondary results: for each sweep group (``row["group"]``: tau, lam, mu) the final ``metric``
    of Algorithm 1 (solid) and of random sets of the same size (dashed), against the variant; the
    random set's line carries a band, the paired 95 % interval of the difference taken from
    Algorithm 1 (Algorithm 1's value minus the interval's ends): Algorithm 1 is ahead where its line
    clears the band."""
    groups = list(dict.fromkeys(r["group"] for r in rows))
    banded = any(r["random_set"][metric]["ci_low"] is not None for r in rows)
    fig, axes = plt.subplots(1, len(groups), figsize=(4.6 * len(groups), 4.0), squeeze=False)
    for ax, g in zip(axes[0], groups, strict=True):
        rs = [r for r in rows if r["group"] == g]
        x = np.arange(len(rs))
        ev = np.array([r["final"][metric] for r in rs], dtype=float)
        diff = [r["random_set"][metric] for r in rs]
        ctrl = ev - np.array([d["diff_mean"] for d in diff])
        ax.plot(x, ev, "o-", lw=1.4, color="C0", label="Algorithm 1")
        lo, hi = _nan([d["ci_low"] for d in diff]), _nan([d["ci_high"] for d in diff])
        _control_with_band(ax, x, ctrl, ev - hi, ev - lo, "random set, same size", "C1")
        ax.set_xticks(x)
        ax.set_xticklabels([r["label"] for r in rs], rotation=35, ha="right", fontsize=7)
        ax.set_title(g, fontsize=9)
        ax.set_ylabel(metric.replace("_", " ") + " (final cycle)")
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7)
    note = ("band: paired 95 % interval; Algorithm 1 is ahead where its line clears it" if banded else
            "no intervals with fewer than 3 seeds")
    fig.suptitle(title or f"Secondary results: retrieval exponent and Wei & Croft smoothing ({note})", fontsize=10)
    fig.tight_layout()
    return _finish(fig, path)
