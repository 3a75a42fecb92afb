"""Loop-closure precision-recall (DESIGN.md "Loop-closure scoring"; paper Fig. 8).

Each query's hypothesis is its most probable candidate (earlier) location; it is accepted when
its posterior is at least the threshold, and it is a true positive when (query, location) is a
ground-truth pair. Recall is over the queries that have a true candidate match. Curves are
evaluated at every distinct score, so tied hypotheses are accepted together, never split.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True, eq=False)
class PRCurve:
    """A precision-recall curve, one point per distinct threshold (descending).

    Attributes
    ----------
    precision, recall, thresholds:
        Arrays of equal length: accepting hypotheses with score >= ``thresholds[k]`` gives
        ``precision[k]``, ``recall[k]``.
    true_positives, accepted:
        Counts at each threshold.
    n_positive:
        Queries with a true earlier match (the recall denominator).
    max_precision:
        Highest precision at non-zero recall (the paper's number); 0 when no threshold has
        non-zero recall.
    average_precision:
        sum_k (R_k - R_{k-1}) P_k with R_0 = 0 (step-wise area, as scikit-learn).
    recall_at_100:
        Highest recall at 100 % precision; 0 when no threshold reaches it.
    """

    precision: np.ndarray
    recall: np.ndarray
    thresholds: np.ndarray
    true_positives: np.ndarray
    accepted: np.ndarray
    n_positive: int
    max_precision: float
    average_precision: float
    recall_at_100: float
    extra: dict = field(default_factory=dict)

    def metrics(self) -> dict[str, float]:
        """The three scalar metrics as a plain dict."""
        return {"max_precision": self.max_precision, "average_precision": self.average_precision,
                "recall_at_100": self.recall_at_100}


def has_true_match(n: int, gt_pairs: Any, exclude_window: int = 0) -> np.ndarray:
    """(n,) bool: query i has a ground-truth pair (i, j) with a candidate j < i - exclude_window."""
    pairs = _pairs(gt_pairs, n)
    out = np.zeros(n, dtype=bool)
    if pairs.size:
        ok = pairs[:, 0] - pairs[:, 1] > exclude_window
        out[pairs[ok, 0]] = True
    return out


def _pairs(gt_pairs: Any, n: int) -> np.ndarray:
    p = np.asarray(gt_pairs, dtype=np.int64)
    if p.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"gt_pairs must have shape (M, 2); got {p.shape}")
    if p.min() < 0 or p.max() >= n:
        raise ValueError(f"gt_pairs indices must be in [0, {n - 1}]; got [{p.min()}, {p.max()}]")
    hi, lo = np.maximum(p[:, 0], p[:, 1]), np.minimum(p[:, 0], p[:, 1])
    keep = hi != lo
    return np.stack([hi[keep], lo[keep]], axis=1)


def precision_recall(best_prob: Any, best_match: Any, gt_pairs: Any, has_true: Any = None) -> PRCurve:
    """Loop-closure precision-recall over thresholds on the hypotheses' posteriors.

    Parameters
    ----------
    best_prob:
        (N,) posterior of each query's hypothesis.
    best_match:
        (N,) hypothesis location of each query; -1 = no hypothesis (never accepted).
    gt_pairs:
        (M, 2) ground-truth pairs of images showing the same place (either order).
    has_true:
        (N,) bool, queries that have a true earlier match (recall denominator); default: every
        query that appears as the later image of a pair.

    With no positive query every recall is 0 and the metrics are 0 (documented; never NaN).
    """
    prob = np.asarray(best_prob, dtype=np.float64).ravel()
    match = np.asarray(best_match, dtype=np.int64).ravel()
    n = prob.size
    if match.size != n:
        raise ValueError(f"best_match has {match.size} entries; best_prob has {n}")
    if np.isnan(prob).any():
        raise ValueError("best_prob must not hold NaN")
    pairs = _pairs(gt_pairs, n)
    if has_true is None:
        pos = has_true_match(n, pairs)
    else:
        pos = np.asarray(has_true, dtype=bool).ravel()
        if pos.size != n:
            raise ValueError(f"has_true has {pos.size} entries; best_prob has {n}")
    n_pos = int(pos.sum())
    valid = match >= 0
    if match.max(initial=-1) >= n:
        raise ValueError(f"best_match indices must be < {n}")
    qi = np.flatnonzero(valid)
    key_gt = np.unique(pairs[:, 0] * n + pairs[:, 1])
    hi, lo = np.maximum(qi, match[qi]), np.minimum(qi, match[qi])
    tp_q = np.isin(hi * n + lo, key_gt)
    scores = prob[qi]
    order = np.argsort(-scores, kind="stable")
    s_sorted = scores[order]
    tp_sorted = tp_q[order].astype(np.int64)
    if s_sorted.size == 0:
        empty = np.zeros(0)
        return PRCurve(empty, empty, empty, np.zeros(0, np.int64), np.zeros(0, np.int64), n_pos, 0.0, 0.0, 0.0)
    # last index of each run of equal scores
    ends = np.flatnonzero(np.r_[s_sorted[1:] != s_sorted[:-1], True])
    ctp = np.cumsum(tp_sorted)[ends]
    cacc = ends + 1
    thresholds = s_sorted[ends]
    precision = ctp / cacc
    recall = ctp / n_pos if n_pos else np.zeros(ctp.size)
    nz = recall > 0
    max_p = float(precision[nz].max()) if nz.any() else 0.0
    ap = float(np.sum(np.diff(np.r_[0.0, recall]) * precision))
    perfect = ctp == cacc
    r100 = float(recall[perfect].max()) if perfect.any() else 0.0
    return PRCurve(precision, recall, thresholds, ctp, cacc, n_pos, max_p, ap, r100)


def loop_closure_pr(posterior: Any, gt_pairs: Any) -> PRCurve:
    """:func:`precision_recall` of a :class:`~selfhelp_env.fabmap.posterior.SequentialPosterior`,
    recall over queries with a true match outside its exclusion window."""
    n = len(posterior)
    return precision_recall(posterior.best_prob, posterior.best_match, gt_pairs,
                            has_true_match(n, gt_pairs, posterior.exclude_window))


def plot_pr(curves: dict[str, PRCurve], ax: Any = None, **plot_kwargs: Any) -> Any:
    """Plot precision against recall for each labelled curve (legend shows max precision) on
    ``ax`` (a new figure when None); returns the axes."""
    import matplotlib

    if ax is None:
        if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "ps", "cairo") and not _has_display():
            matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(5, 4))
    for label, c in curves.items():
        if not isinstance(c, PRCurve):
            raise ValueError(f"curves[{label!r}] must be a PRCurve; got {type(c).__name__}")
        ax.step(c.recall, c.precision, where="post", label=f"{label} (max P {100 * c.max_precision:.1f}%)",
                **plot_kwargs)
    ax.set_xlabel("recall")
    ax.set_ylabel("precision")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.02)
    ax.grid(True, alpha=0.3)
    if curves:
        ax.legend(loc="lower left", fontsize="small")
    return ax


def _has_display() -> bool:
    import os

    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
