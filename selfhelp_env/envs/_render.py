"""``rgb_array`` frames of :class:`SamplingSetEnv` (matplotlib, Agg canvas, no display needed).

Top: the observed section's most novel images (most novel first; thumbnails when the scenario has
images, otherwise bars of their redundancy), the ones queried this cycle framed in red. Bottom:
the precision-recall curve of the current sampling set against the initial one, with the metrics.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from selfhelp_env.envs.sampling_set_v0 import SamplingSetEnv

N_THUMBS = 8
FIG_SIZE = (8.0, 6.0)
DPI = 80


def render_frame(env: "SamplingSetEnv") -> np.ndarray:
    """The current frame as an ``(H, W, 3)`` uint8 array."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=FIG_SIZE, dpi=DPI)
    FigureCanvasAgg(fig)
    gs = fig.add_gridspec(2, N_THUMBS, height_ratios=[1.0, 2.2], hspace=0.35, wspace=0.08)
    b = env.backend
    evo = env.evolution
    section = env._last_section
    queried = set(int(q) for q in env._last_queries)
    # the section's images in novelty order w.r.t. the sampling set *now*
    if section.size:
        r = evo.log_perplexity_to_sampling_set(section)
        shown = section[np.argsort(-r, kind="stable")][:N_THUMBS]
        # queried images first so the chosen ones are visible
        shown = np.array(sorted(shown, key=lambda q: (q not in queried,)), dtype=np.int64)
        extra = [q for q in env._last_queries if q not in set(shown.tolist())]
        shown = np.concatenate([np.asarray(extra, dtype=np.int64), shown])[:N_THUMBS]
    else:
        shown = np.zeros(0, dtype=np.int64)
    for i in range(N_THUMBS):
        ax = fig.add_subplot(gs[0, i])
        ax.set_xticks([])
        ax.set_yticks([])
        if i >= shown.size:
            ax.set_axis_off()
            continue
        q = int(shown[i])
        if b.route_images is not None:
            ax.imshow(b.route_images[q])
        else:
            v = float(np.clip((env._red_mid - evo.log_perplexity_to_sampling_set([q])[0]) / env._red_scale, 0.0, 1.0))
            ax.bar([0], [v], color="tab:blue")
            ax.set_ylim(0, 1)
        color, width = ("red", 3.0) if q in queried else ("0.6", 1.0)
        for s in ax.spines.values():
            s.set_edgecolor(color)
            s.set_linewidth(width)
        ax.set_title(f"#{q}", fontsize=7, color=color)
    ax = fig.add_subplot(gs[1, :])
    m0, m = env.initial_metrics, env.metrics
    if m0 is not None and m0.recall.size:
        ax.step(m0.recall, m0.precision, where="post", color="0.6", label=f"initial (max P {m0.max_precision:.3f})")
    if m is not None and m.recall.size:
        ax.step(m.recall, m.precision, where="post", color="tab:red", label=f"now (max P {m.max_precision:.3f})")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.02)
    ax.set_xlabel("recall")
    ax.set_ylabel("precision")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower left", fontsize=8)
    ss = evo.sampling_set.size
    ap = 0.0 if m is None else m.average_precision
    fig.suptitle(
        f"{b.label}  cycle {evo.cycle}/{env.n_cycles}  |SS|={ss}  queried {len(queried)}  AP {ap:.3f}",
        fontsize=9,
    )
    fig.canvas.draw()
    frame = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    return frame
