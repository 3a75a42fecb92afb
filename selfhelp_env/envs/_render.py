"""``rgb_array`` frames of the SamplingSet environments (matplotlib, Agg canvas, no display needed).

The env builds a frozen :class:`RenderRecord` from its own state (``env.render_record()``); the
pure function :func:`draw_frame` draws it. Nothing here reads an env or normalises its numbers.

Top: the observed section's images (queried ones first, framed in red, then the rest by the
env's bar value); thumbnails when the scenario has images, otherwise bars of that value. Bottom:
the precision-recall curve of the current sampling set against the initial one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

N_THUMBS = 8
FIG_SIZE = (8.0, 6.0)
DPI = 80


@dataclass(frozen=True)
class Thumb:
    index: int  # route image index
    image: Any  # (H, W, 3) uint8 or None
    bar: float  # value in [0, 1] drawn when there is no image
    queried: bool


@dataclass(frozen=True)
class RenderRecord:
    """Everything one frame shows (built by the env, drawn by :func:`draw_frame`)."""

    title: str
    thumbs: tuple[Thumb, ...]
    bar_label: str
    initial: tuple[np.ndarray, np.ndarray]  # (recall, precision)
    current: tuple[np.ndarray, np.ndarray]
    curve_label: str

    @classmethod
    def build(
        cls,
        *,
        label: str,
        cycle: int,
        n_cycles: int,
        sampling_set_size: int,
        budget: int | None,
        section: np.ndarray,
        bar_values: np.ndarray,
        queries: np.ndarray,
        route_images: np.ndarray | None,
        initial: tuple[np.ndarray, np.ndarray],
        current: tuple[np.ndarray, np.ndarray],
        metric_name: str,
        metric: float,
        bar_label: str = "novelty",
        curve_label: str = "strict ground truth",
    ) -> RenderRecord:
        """Choose the thumbnails: the queried images first, then the section by ``bar_values``
        (highest first), at most :data:`N_THUMBS`."""
        section = np.asarray(section, dtype=np.int64)
        bars = dict(zip(section.tolist(), np.asarray(bar_values, dtype=np.float64).tolist(), strict=True))
        queried = [int(q) for q in queries]
        rest = [int(section[i]) for i in np.argsort(-np.asarray(bar_values, dtype=np.float64), kind="stable")]
        shown = list(dict.fromkeys(queried + rest))[:N_THUMBS]
        qset = set(queried)
        thumbs = tuple(
            Thumb(q, None if route_images is None else route_images[q], float(np.clip(bars.get(q, 0.0), 0.0, 1.0)), q in qset)
            for q in shown
        )
        cap = "" if budget is None else f"/{budget}"
        title = (f"{label}  cycle {cycle}/{n_cycles}  |SS|={sampling_set_size}{cap}  queried {len(queried)}  "
                 f"{metric_name} {metric:.3f}")
        return cls(title, thumbs, bar_label, _curve(initial), _curve(current), curve_label)


def _curve(c: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    r, p = (np.array(x, dtype=np.float64) for x in c)
    r.setflags(write=False)
    p.setflags(write=False)
    return r, p


def draw_frame(record: RenderRecord) -> np.ndarray:
    """The frame of ``record`` as an ``(H, W, 3)`` uint8 array (a pure function of the record)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=FIG_SIZE, dpi=DPI)
    canvas = FigureCanvasAgg(fig)
    gs = fig.add_gridspec(2, N_THUMBS, height_ratios=[1.0, 2.2], hspace=0.35, wspace=0.08)
    for i in range(N_THUMBS):
        ax = fig.add_subplot(gs[0, i])
        ax.set_xticks([])
        ax.set_yticks([])
        if i >= len(record.thumbs):
            ax.set_axis_off()
            continue
        t = record.thumbs[i]
        if t.image is not None:
            ax.imshow(t.image)
        else:
            ax.bar([0], [t.bar], color="tab:blue")
            ax.set_ylim(0, 1)
            if i == 0:
                ax.set_ylabel(record.bar_label, fontsize=7)
        color, width = ("red", 3.0) if t.queried else ("0.6", 1.0)
        for s in ax.spines.values():
            s.set_edgecolor(color)
            s.set_linewidth(width)
        ax.set_title(f"#{t.index}", fontsize=7, color=color)
    ax = fig.add_subplot(gs[1, :])
    for (rec, prec), color, name in ((record.initial, "0.6", "initial"), (record.current, "tab:red", "now")):
        if rec.size:
            ax.step(rec, prec, where="post", color=color, label=name)
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.02)
    ax.set_xlabel(f"recall ({record.curve_label})")
    ax.set_ylabel("precision")
    ax.grid(alpha=0.3)
    if record.initial[0].size or record.current[0].size:
        ax.legend(loc="lower left", fontsize=8)
    fig.suptitle(record.title, fontsize=9)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


@dataclass(frozen=True)
class JourneyFrame:
    """What one frame of a journey env shows (built by the env, drawn by :func:`draw_journey_frame`)."""

    title: str
    images: Any  # (n, H, W, 3) uint8 of the images just driven, or None
    novelty: np.ndarray  # (n,) their novelty under the set, in [0, 1]
    set_kinds: tuple[str, ...]  # district kinds in the set
    set_counts: tuple[int, ...]  # images of each
    current_kind: str  # the kind being driven (privileged: for the viewer)
    rewards: tuple[float, ...]  # the step rewards so far


def draw_journey_frame(record: JourneyFrame) -> np.ndarray:
    """The frame of ``record`` as an ``(H, W, 3)`` uint8 array: top, the images just driven (their
    novelty as bars when there are no images); bottom left, the set's images per district kind
    (the kind being driven in red); bottom right, the step rewards so far and their sum."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=FIG_SIZE, dpi=DPI)
    canvas = FigureCanvasAgg(fig)
    gs = fig.add_gridspec(2, N_THUMBS, height_ratios=[1.0, 2.0], hspace=0.45, wspace=0.1)
    n = int(np.asarray(record.novelty).size)
    shown = np.linspace(0, n - 1, min(n, N_THUMBS)).round().astype(int) if n else np.zeros(0, int)
    for i in range(N_THUMBS):
        ax = fig.add_subplot(gs[0, i])
        ax.set_xticks([])
        ax.set_yticks([])
        if i >= shown.size:
            ax.set_axis_off()
            continue
        k = int(shown[i])
        if record.images is not None:
            ax.imshow(np.asarray(record.images[k]))
        else:
            ax.bar([0], [float(record.novelty[k])], color="tab:blue")
            ax.set_ylim(0, 1)
            if i == 0:
                ax.set_ylabel("novelty", fontsize=7)
        ax.set_title(f"novelty {float(record.novelty[k]):.2f}", fontsize=6)
    left = gs[1, : N_THUMBS // 2]
    ax = fig.add_subplot(left)
    order = np.argsort(-np.asarray(record.set_counts, dtype=np.int64), kind="stable")[:10]
    names = [record.set_kinds[i] for i in order]
    counts = [record.set_counts[i] for i in order]
    colors = ["tab:red" if k == record.current_kind else "tab:blue" for k in names]
    ax.barh(range(len(names)), counts, color=colors)
    ax.set_yticks(range(len(names)), [str(k)[:14] for k in names], fontsize=6)
    ax.invert_yaxis()
    ax.set_xlabel("images in the set", fontsize=7)
    ax.set_title("set by district kind (red: the one driven)", fontsize=7)
    ax = fig.add_subplot(gs[1, N_THUMBS // 2:])
    r = np.asarray(record.rewards, dtype=np.float64)
    if r.size:
        ax.bar(np.arange(1, r.size + 1), r, color=np.where(r >= 0, "tab:green", "tab:red"))
    ax.set_xlabel("step", fontsize=7)
    ax.set_ylabel("reward (AP points)", fontsize=7)
    ax.set_title(f"return so far {r.sum():.1f}", fontsize=7)
    ax.grid(alpha=0.3)
    fig.suptitle(record.title, fontsize=8)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()
