"""Loop-closure scoring: the package's one precision-recall implementation (paper Fig. 8).

Each query's hypothesis is its most probable candidate (earlier) location, ranked by a
confidence ``score`` (the log posterior odds of :func:`~selfhelp_env.fabmap.posterior.best_log_odds`,
which does not saturate); it is accepted when its score is at least the threshold, and it is a
true positive when (query, location) is a ground-truth pair. Recall is over the queries that
have a true candidate match. Curves are evaluated at every distinct score, so tied hypotheses
are accepted together, never split.

Two ground truths are scored (:func:`evaluate_loop_closures`): *strict* (the world's pairs within
``gt_radius``) and *tolerant* (within ``gt_tolerance_radius`` / ``gt_tolerance_deg``, which also
counts the neighbouring frames of a true revisit, as place-recognition benchmarks do). The
headline metric is :data:`HEADLINE_METRIC`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from selfhelp_env import _config

#: The metric that README's headline numbers and the env's default comparisons use.
HEADLINE_METRIC = "tolerant_average_precision"

#: Keys of :meth:`PRCurve.metrics` (one ground truth).
PR_METRIC_KEYS = ("max_precision", "average_precision", "recall_at_100", "recall_at_99",
                  "tp_at_100", "fp_at_100", "tp_at_99", "fp_at_99")

#: Keys of :meth:`LoopClosureMetrics.summary`: strict, then ``tolerant_``-prefixed, then the size.
METRIC_KEYS = PR_METRIC_KEYS + tuple(f"tolerant_{k}" for k in PR_METRIC_KEYS) + ("sampling_set_size",)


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
    recall_at_100, recall_at_99:
        Highest recall at precision 1 (at precision >= 0.99); 0 when no threshold reaches it.
    tp_at_100, fp_at_100, tp_at_99, fp_at_99:
        True / false positives accepted at the threshold that gives ``recall_at_100``
        (``recall_at_99``); among thresholds of equal recall the highest (fewest accepted).
        0 when no threshold reaches the precision.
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
    recall_at_99: float
    tp_at_100: int
    fp_at_100: int
    tp_at_99: int
    fp_at_99: int

    def metrics(self) -> dict[str, float]:
        """Every scalar metric (:data:`PR_METRIC_KEYS`) as plain Python numbers."""
        return {k: (int(v) if k.startswith(("tp_", "fp_")) else float(v))
                for k, v in ((k, getattr(self, k)) for k in PR_METRIC_KEYS)}


@dataclass(frozen=True, eq=False)
class LoopClosureMetrics:
    """Loop-closure quality of one set of hypotheses under the strict and the tolerant ground
    truth (:func:`evaluate_loop_closures`).

    Attributes
    ----------
    strict, tolerant:
        The PR curves against the strict and the tolerant ground-truth pairs.
    best_match:
        (N,) hypothesis location of each query (-1: none).
    score:
        (N,) its confidence (log posterior odds; finite).
    sampling_set_size:
        Size of the sampling set behind the new-place term (0 when not applicable).
    """

    strict: PRCurve
    tolerant: PRCurve
    best_match: np.ndarray
    score: np.ndarray
    sampling_set_size: int = 0

    def summary(self) -> dict[str, float]:
        """Every scalar (:data:`METRIC_KEYS`): strict metrics, ``tolerant_`` ones, the size."""
        out: dict[str, Any] = dict(self.strict.metrics())
        out.update({f"tolerant_{k}": v for k, v in self.tolerant.metrics().items()})
        out["sampling_set_size"] = int(self.sampling_set_size)
        return out

    def as_dict(self) -> dict[str, Any]:
        """:meth:`summary` plus the strict and tolerant curves (``precision``, ``recall``,
        ``thresholds``, ``tolerant_precision``, ...)."""
        return {**self.summary(), "precision": self.strict.precision, "recall": self.strict.recall,
                "thresholds": self.strict.thresholds, "tolerant_precision": self.tolerant.precision,
                "tolerant_recall": self.tolerant.recall, "tolerant_thresholds": self.tolerant.thresholds}

    @property
    def headline(self) -> float:
        """The value of :data:`HEADLINE_METRIC`."""
        return float(self.summary()[HEADLINE_METRIC])

    @property
    def max_precision(self) -> float:
        """Strict max precision (the paper's number)."""
        return self.strict.max_precision

    @property
    def average_precision(self) -> float:
        """Strict average precision."""
        return self.strict.average_precision

    @property
    def recall_at_100(self) -> float:
        """Strict recall at 100 % precision."""
        return self.strict.recall_at_100

    @property
    def precision(self) -> np.ndarray:
        """The strict curve's precision (``strict.precision``)."""
        return self.strict.precision

    @property
    def recall(self) -> np.ndarray:
        """The strict curve's recall (``strict.recall``)."""
        return self.strict.recall

    @property
    def thresholds(self) -> np.ndarray:
        """The strict curve's thresholds (``strict.thresholds``)."""
        return self.strict.thresholds


def has_true_match(n: int, gt_pairs: Any, exclude_window: int = 0) -> np.ndarray:
    """(n,) bool: query i has a ground-truth pair (i, j) with a candidate j < i - exclude_window."""
    return _positives(_pairs(gt_pairs, n), n, exclude_window)


def _positives(pairs: np.ndarray, n: int, exclude_window: int) -> np.ndarray:
    out = np.zeros(n, dtype=bool)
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


def _hypotheses(scores: Any, best_match: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Validated ``(score, match, order)``: ``order`` sorts the valid hypotheses by descending
    score (stable)."""
    s = np.asarray(scores, dtype=np.float64).ravel()
    match = np.asarray(best_match, dtype=np.int64).ravel()
    n = s.size
    if match.size != n:
        raise ValueError(f"best_match has {match.size} entries; scores has {n}")
    if np.isnan(s).any():
        raise ValueError("scores must not hold NaN")
    if match.max(initial=-1) >= n:
        raise ValueError(f"best_match indices must be < {n}")
    qi = np.flatnonzero(match >= 0)
    order = qi[np.argsort(-s[qi], kind="stable")]
    return s, match, order


def _true_hypotheses(match: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """(N,) bool: the hypothesis (i, match[i]) is a ground-truth pair (either order); O(M)."""
    tp = np.zeros(match.size, dtype=bool)
    if pairs.size:
        hi, lo = pairs[:, 0], pairs[:, 1]
        tp[hi[match[hi] == lo]] = True
        tp[lo[match[lo] == hi]] = True
    return tp


def _at_precision(ok: np.ndarray, recall: np.ndarray, ctp: np.ndarray, cacc: np.ndarray) -> tuple[float, int, int]:
    """(recall, TP, FP) at the threshold of highest recall among ``ok`` (ties: highest threshold)."""
    if not ok.any():
        return 0.0, 0, 0
    k = np.flatnonzero(ok)[np.argmax(recall[ok])]
    return float(recall[k]), int(ctp[k]), int(cacc[k] - ctp[k])


def _curve(s: np.ndarray, match: np.ndarray, order: np.ndarray, pairs: np.ndarray, pos: np.ndarray) -> PRCurve:
    n_pos = int(np.count_nonzero(pos))
    if order.size == 0:
        e, ei = np.zeros(0), np.zeros(0, np.int64)
        return PRCurve(e, e, e, ei, ei, n_pos, 0.0, 0.0, 0.0, 0.0, 0, 0, 0, 0)
    tp_sorted = _true_hypotheses(match, pairs)[order]
    s_sorted = s[order]
    ends = np.empty(s_sorted.size, dtype=bool)  # last index of each group of tied scores
    np.not_equal(s_sorted[1:], s_sorted[:-1], out=ends[:-1])
    ends[-1] = True
    ends = np.flatnonzero(ends)
    ctp = np.cumsum(tp_sorted)[ends]
    cacc = ends + 1
    precision = ctp / cacc
    recall = ctp / n_pos if n_pos else np.zeros(ctp.size)
    nz = recall > 0
    max_p = float(precision[nz].max()) if nz.any() else 0.0
    ap = float(recall[0] * precision[0] + np.dot(np.diff(recall), precision[1:]))
    r100, tp100, fp100 = _at_precision(ctp == cacc, recall, ctp, cacc)
    r99, tp99, fp99 = _at_precision(100 * ctp >= 99 * cacc, recall, ctp, cacc)
    return PRCurve(precision, recall, s_sorted[ends], ctp, cacc, n_pos, max_p, ap, r100, r99, tp100, fp100, tp99, fp99)


def precision_recall(scores: Any, best_match: Any, gt_pairs: Any, has_true: Any = None) -> PRCurve:
    """Loop-closure precision-recall over thresholds on the hypotheses' confidence.

    Parameters
    ----------
    scores:
        (N,) confidence of each query's hypothesis (higher = more confident; e.g. the log
        posterior odds of :func:`~selfhelp_env.fabmap.posterior.best_log_odds`); not NaN.
    best_match:
        (N,) hypothesis location of each query; -1 = no hypothesis (never accepted).
    gt_pairs:
        (M, 2) ground-truth pairs of images showing the same place (either order).
    has_true:
        (N,) bool, queries that have a true earlier match (recall denominator); default: every
        query that appears as the later image of a pair.

    With no positive query every recall is 0 and the metrics are 0 (documented; never NaN).
    """
    s, match, order = _hypotheses(scores, best_match)
    n = s.size
    pairs = _pairs(gt_pairs, n)
    if has_true is None:
        pos = has_true_match(n, pairs)
    else:
        pos = np.asarray(has_true, dtype=bool).ravel()
        if pos.size != n:
            raise ValueError(f"has_true has {pos.size} entries; scores has {n}")
    return _curve(s, match, order, pairs, pos)


def evaluate_loop_closures(score: Any, best_match: Any, strict_pairs: Any, tolerant_pairs: Any,
                           exclude_window: int, sampling_set_size: int = 0) -> LoopClosureMetrics:
    """Score the hypotheses ``(i, best_match[i])`` ranked by ``score`` against the strict and the
    tolerant ground truth; recall over the queries with a true match outside ``exclude_window``
    (for each ground truth). Returns :class:`LoopClosureMetrics`."""
    w = _config.check_int("exclude_window", exclude_window, 0)
    size = _config.check_int("sampling_set_size", sampling_set_size, 0)
    s, match, order = _hypotheses(score, best_match)
    n = s.size
    curves = []
    for name, gt in (("strict_pairs", strict_pairs), ("tolerant_pairs", tolerant_pairs)):
        try:
            pairs = _pairs(gt, n)
        except ValueError as e:
            raise ValueError(f"{name}: {e}") from None
        curves.append(_curve(s, match, order, pairs, _positives(pairs, n, w)))
    return LoopClosureMetrics(curves[0], curves[1], match.copy(), s.copy(), size)


def loop_closure_pr(posterior: Any, gt_pairs: Any) -> PRCurve:
    """:func:`precision_recall` of a :class:`~selfhelp_env.fabmap.posterior.SequentialPosterior`
    (ranked by its log posterior odds ``score``), recall over queries with a true match outside
    its exclusion window."""
    n = len(posterior)
    return precision_recall(posterior.score, posterior.best_match, gt_pairs,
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
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
