"""The comparison's plots: rliable's interval estimates, performance profiles and probabilities of
improvement (``plot_utils``), and what each agent does against the novelty it saw. matplotlib and
rliable are imported when a plot is drawn."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from selfhelp_env._io import save_figure
from selfhelp_env.agents.scores import AGGREGATES, seeded


def plot_all(scores: Mapping[str, np.ndarray], summary: Mapping[str, Mapping[str, float]], out: Path,
             paper: str = "paper", one: str = "oracle") -> list[Path]:
    """``intervals.png``, ``profiles.png`` and ``improvement.png`` under ``out`` (``one``: the agent
    that scores 1, named in the axis labels)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from rliable import library as rly
    from rliable import plot_utils

    names = list(scores)
    colors = dict(zip(names, [plt.get_cmap("tab10")(i % 10) for i in range(len(names))], strict=True))
    point = {n: np.array([summary[n][k] for k in AGGREGATES]) for n in names}
    ci = {n: np.array([[summary[n][f"{k}_ci_low"] for k in AGGREGATES],
                       [summary[n][f"{k}_ci_high"] for k in AGGREGATES]]) for n in names}
    paths = []
    fig, _ = plot_utils.plot_interval_estimates(point, ci, metric_names=["Median", "IQM", "Mean", "Optimality gap"],
                                                algorithms=names, colors=colors,
                                                xlabel=f"normalised return (0 = random, 1 = {one})")
    paths.append(out / "intervals.png")
    save_figure(fig, paths[-1], dpi=110, bbox_inches="tight")
    plt.close(fig)

    allv = np.concatenate([np.ravel(v) for v in scores.values()])
    tau = np.linspace(min(0.0, float(allv.min())), max(1.0, float(allv.max())), 81)
    with seeded(0):
        prof, prof_ci = rly.create_performance_profile(dict(scores), tau, reps=200)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    plot_utils.plot_performance_profiles(prof, tau, performance_profile_cis=prof_ci, colors=colors, ax=ax,
                                         xlabel=rf"normalised return $\tau$ (0 = random, 1 = {one})")
    ax.legend([plt.Line2D([0], [0], color=colors[n], lw=2) for n in names], names, fontsize=8, loc="upper right")
    paths.append(out / "profiles.png")
    save_figure(fig, paths[-1], dpi=110, bbox_inches="tight")
    plt.close(fig)

    key = "prob_improvement_vs_paper"
    others = [n for n in names if key in summary[n]]
    if others:
        pe = {f"{n},{paper}": summary[n][key] for n in others}
        pci = {f"{n},{paper}": np.array([summary[n][f"{key}_ci_low"], summary[n][f"{key}_ci_high"]]) for n in others}
        fig, ax = plt.subplots(figsize=(5, 0.45 * len(others) + 1.2))
        plot_utils.plot_probability_of_improvement(pe, pci, ax=ax, colors=[colors[n] for n in others])
        paths.append(out / "improvement.png")
        save_figure(fig, paths[-1], dpi=110, bbox_inches="tight")
        plt.close(fig)
    return paths


def plot_behaviour(records_by_agent: Mapping[str, Sequence[Any]], path: Path) -> None:
    """Queries and draws per cycle against the section novelty the agent saw, one colour per agent."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for i, (n, recs) in enumerate(records_by_agent.items()):
        nov = np.concatenate([np.asarray(getattr(r, "section_novelty", []) or [], float) for r in recs])
        q = np.concatenate([np.asarray(r.n_queries, float) for r in recs])
        s = np.concatenate([np.asarray(r.n_samples, float) for r in recs])
        if nov.size != q.size or nov.size == 0:
            continue
        jitter = np.random.default_rng(i).uniform(-0.2, 0.2, q.size)
        axes[0].scatter(nov, q + jitter, s=6, alpha=0.35, color=f"C{i}", label=n)
        axes[1].scatter(nov, q * s + jitter, s=6, alpha=0.35, color=f"C{i}", label=n)
    axes[0].set_ylabel("queries in the cycle")
    axes[1].set_ylabel("retrieval draws in the cycle (queries x samples)")
    for ax in axes:
        ax.set_xlabel("novelty of the section (as observed)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, markerscale=2)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)
