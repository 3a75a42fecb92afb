"""The loop-closure numbers the environments read, all from the scoring of
:mod:`selfhelp_env.fabmap.evaluate` (docs/INTERFACES.md, fabmap; no scoring is computed here).

- :func:`summary` — the scalar metrics of one evaluation (``LoopClosureMetrics.summary()``).
- :func:`pr_curve` — the strict or tolerant precision-recall curve (for rendering).
- :class:`ObservedRoute` — the metrics a robot can measure itself: only on the route images it has
  observed so far (a prefix of the route), against the ground truth among those images.
  FAB-MAP's score of image ``i`` depends only on earlier images and on the sampling set, so the
  prefix metric is the whole-route evaluation restricted to the first ``P`` queries, re-scored by
  :func:`selfhelp_env.fabmap.evaluate.evaluate_loop_closures` against the pairs inside the prefix.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from selfhelp_env.fabmap.evaluate import evaluate_loop_closures

#: summary() keys that are fractions in [0, 1] (usable as a reward or an observation)
FRACTION_KEYS = (
    "tolerant_average_precision", "average_precision",
    "tolerant_max_precision", "max_precision",
    "tolerant_recall_at_100", "recall_at_100",
    "tolerant_recall_at_99", "recall_at_99",
)


def summary(m: Any) -> dict[str, float]:
    """``m.summary()`` as plain floats (``fabmap.LoopClosureMetrics``)."""
    return {k: float(v) for k, v in m.summary().items()}


def pr_curve(m: Any, tolerant: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """``(recall, precision)`` of the tolerant (default) or strict curve of ``m``."""
    c = m.tolerant if tolerant else m.strict
    return np.asarray(c.recall), np.asarray(c.precision)


class ObservedRoute:
    """Prefix evaluation of one scenario's route (built once per scenario, reused every step).

    Args:
        arrays: the scenario's :class:`~selfhelp_env.evolution.EvolutionArrays`.
    """

    def __init__(self, arrays: Any) -> None:
        self.n = arrays.n_route
        self.exclude_window = int(arrays.exclude_window)
        self.strict = np.asarray(arrays.gt_pairs, dtype=np.int64).reshape(-1, 2)
        tol = getattr(arrays, "tolerant_pairs", None)
        self.tolerant = self.strict if tol is None else np.asarray(tol, dtype=np.int64).reshape(-1, 2)
        # pairs are (i, j) with i > j: a pair lies inside the prefix [0, P) when i < P
        self._strict = self.strict[np.argsort(self.strict[:, 0], kind="stable")]
        self._tol = self.tolerant[np.argsort(self.tolerant[:, 0], kind="stable")]
        self._tol_i = self._tol[:, 0]
        # section ends: the prefix length after observing s sections
        sec = np.asarray(arrays.route_sections)
        self.section_end = np.searchsorted(sec, np.arange(int(sec.max()) + 2), side="left")

    def prefix_length(self, n_sections_observed: int) -> int:
        return int(self.section_end[min(int(n_sections_observed), self.section_end.size - 1)])

    def summary(self, m: Any, n_sections_observed: int) -> dict[str, float]:
        """Metrics of ``m``'s hypotheses on the first ``n_sections_observed`` sections only."""
        p = self.prefix_length(n_sections_observed)
        if p == self.n:
            return summary(m)
        strict = self._strict[: np.searchsorted(self._strict[:, 0], p, side="left")]
        tol = self._tol[: np.searchsorted(self._tol_i, p, side="left")]
        bm = np.asarray(m.best_match)[:p]
        sub = evaluate_loop_closures(np.asarray(m.score)[:p], bm, strict, tol, self.exclude_window,
                                     sampling_set_size=int(m.sampling_set_size))
        return summary(sub)
