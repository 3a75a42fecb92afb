"""Statistics over scenario seeds: paired differences, bootstrap intervals, Monte Carlo error.

The evidence rule (fixed before any result was looked at):

- **One number per seed and metric**: the value after the *final* improvement cycle. The cycles of
  one run are nested (each sampling set contains the previous one), so they are not independent
  evidence; nothing counts "cycles ahead".
- **Claims** (each a paired difference per seed, evolved minus the other):

  ============================ ===============================================================
  ``rise``                     Algorithm 1 after the final cycle minus after cycle 1 (the paper's
                               58.3 % -> 65.3 % is first -> last cycle)
  ``random_set``               Algorithm 1 minus random repository sets of the final evolved
                               size (mean over repeats)
  ``random_queries``           Algorithm 1 minus Algorithm 1 with ``k`` random images of each
                               section instead of the most novel ones (mean over repeats)
  ``whole_repository``         Algorithm 1 minus every repository image as the sampling set
  ============================ ===============================================================

- **Interval**: 95 % bootstrap interval of the mean of the per-seed differences
  (``scipy.stats.bootstrap``, one-sample, i.e. paired, BCa; percentile where BCa is undefined,
  e.g. all differences equal; the method used is recorded). Fewer than 3 seeds: no interval.
- **Verdict**: ``"holds"`` when the interval lies above 0, ``"reversed"`` when it lies below 0,
  ``"not shown"`` otherwise (and always without an interval).
- **Monte Carlo error** of a random control: the standard error of ``diff_mean`` due to the finite
  number of repeats, ``sqrt(sum_s var_s / R) / n`` (``var_s`` the variance over repeats of seed
  ``s``). It must be under a third of the interval's half-width (:func:`mc_ok`); the runner adds
  repeats until it is, or a cap is reached, and records which.

:func:`claim` returns, per metric, the dict written to ``results.json``::

    diff_mean   mean over seeds of the per-seed difference (evolved minus control)
    ci_low      lower end of the 95 % interval (None with fewer than 3 seeds)
    ci_high     upper end (None with fewer than 3 seeds)
    per_seed    the per-seed differences, in seed order
    mc_error    Monte Carlo standard error of diff_mean (0 for deterministic controls)
    verdict     "holds" | "not shown" | "reversed"
    method      "BCa" | "percentile" | None
    n_seeds     number of seeds
    min_effect  the smallest effect that matters (:data:`MIN_EFFECT`, fixed before any result)
    effect      "reached" (the interval lies beyond the smallest effect, in the verdict's
                direction), "not reached" (a verdict whose interval reaches inside it) or
                "not shown" (no verdict)
"""

from __future__ import annotations

import logging
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy.stats import bootstrap

log = logging.getLogger(__name__)

CONFIDENCE = 0.95
N_RESAMPLES = 9999
MIN_SEEDS_FOR_INTERVAL = 3
#: the Monte Carlo error must be below this fraction of the interval's half-width
MC_FRACTION = 1.0 / 3.0
EVIDENCE = "the value after the final improvement cycle (one number per seed and metric)"
#: The smallest difference that matters, as a fraction (0.005 = 0.5 points of a metric in percent),
#: fixed before any result of the journeys world: a verdict says whether its interval lies beyond it.
MIN_EFFECT = 0.005
CLAIMS = {
    "rise": "Algorithm 1, final cycle minus cycle 1",
    "random_set": "Algorithm 1 minus a random repository set of the same (final) size",
    "random_queries": "Algorithm 1 minus Algorithm 1 with random instead of most novel queries",
    "whole_repository": "Algorithm 1 minus the whole repository as sampling set",
    "oracle_set": "Algorithm 1 minus an oracle set of the same size (repository images of the route's own district "
                  "kinds only; all of them when there are fewer)",
}
#: The same claims for Algorithm 1 under the on-board budget (its random-queries control is under
#: the budget too).
BUDGET_CLAIMS = {
    "budget_rise": "Algorithm 1 under the budget, final cycle minus cycle 1",
    "budget_random_set": "Algorithm 1 under the budget minus a random repository set of the same (final) size",
    "budget_random_queries": "Algorithm 1 under the budget minus the same with random instead of most novel queries",
    "budget_whole_repository": "Algorithm 1 under the budget minus the whole repository as sampling set",
    "budget_oracle_set": "Algorithm 1 under the budget minus an oracle set of the same size",
}


def bootstrap_interval(diffs: Sequence[float] | np.ndarray, seed: int = 0) -> tuple[float | None, float | None, str | None]:
    """95 % bootstrap interval of the mean of paired differences ``(low, high, method)``; ``(None,
    None, None)`` with fewer than :data:`MIN_SEEDS_FOR_INTERVAL` values."""
    d = np.asarray(diffs, dtype=float)
    if d.size < MIN_SEEDS_FOR_INTERVAL:
        return None, None, None
    if np.ptp(d) == 0.0:  # every resample has the same mean: the interval is that point
        return float(d[0]), float(d[0]), "percentile"
    for method in ("BCa", "percentile"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = bootstrap((d,), np.mean, confidence_level=CONFIDENCE, n_resamples=N_RESAMPLES,
                                  method=method, rng=np.random.default_rng(seed))
        lo, hi = float(res.confidence_interval.low), float(res.confidence_interval.high)
        if np.isfinite(lo) and np.isfinite(hi):
            return lo, hi, method
    return None, None, None


def verdict(ci_low: float | None, ci_high: float | None) -> str:
    if ci_low is None or ci_high is None:
        return "not shown"
    if ci_low > 0:
        return "holds"
    if ci_high < 0:
        return "reversed"
    return "not shown"


def mc_error(control_repeats: Sequence[np.ndarray] | None) -> float:
    """Monte Carlo standard error of the mean over seeds of ``evolved - mean(repeats)``:
    ``control_repeats[s]`` holds seed ``s``'s repeat values (one metric)."""
    if control_repeats is None:
        return 0.0
    var = [np.var(np.asarray(r, dtype=float), ddof=1) / len(r) if len(r) > 1 else 0.0 for r in control_repeats]
    return float(np.sqrt(np.sum(var)) / len(control_repeats))


def claim(evolved: Sequence[float] | np.ndarray, control: Sequence[float] | np.ndarray, control_repeats: Sequence[np.ndarray] | None = None,
          seed: int = 0) -> dict[str, Any]:
    """The paired comparison of one metric (see the module docstring for the keys).

    ``evolved[s]``, ``control[s]``: seed ``s``'s numbers; ``control_repeats[s]``: the repeat values
    whose mean is ``control[s]`` (random controls), for the Monte Carlo error."""
    d = np.asarray(evolved, dtype=float) - np.asarray(control, dtype=float)
    if not np.all(np.isfinite(d)):
        raise ValueError(f"non-finite per-seed differences {d.tolist()}")
    lo, hi, method = bootstrap_interval(d, seed)
    v = verdict(lo, hi)
    return {
        "diff_mean": float(d.mean()),
        "ci_low": lo,
        "ci_high": hi,
        "per_seed": d.tolist(),
        "mc_error": mc_error(control_repeats),
        "verdict": v,
        "method": method,
        "n_seeds": int(d.size),
        "min_effect": MIN_EFFECT,
        "effect": effect(v, lo, hi),
    }


def effect(verdict_: str, ci_low: float | None, ci_high: float | None, min_effect: float = MIN_EFFECT) -> str:
    """Whether a verdict's interval lies beyond the smallest effect that matters, in its direction."""
    if verdict_ == "holds":
        assert ci_low is not None  # a verdict other than "not shown" has its interval
        return "reached" if ci_low >= min_effect else "not reached"
    if verdict_ == "reversed":
        assert ci_high is not None
        return "reached" if ci_high <= -min_effect else "not reached"
    return "not shown"


def mc_ok(stats: dict[str, Any]) -> bool | None:
    """Whether the Monte Carlo error is under :data:`MC_FRACTION` of the interval's half-width;
    ``None`` when there is no interval (or it has zero width) to compare with."""
    if stats["ci_low"] is None or stats["ci_high"] <= stats["ci_low"]:
        return None
    return stats["mc_error"] < MC_FRACTION * 0.5 * (stats["ci_high"] - stats["ci_low"])


def _pts(x: float, scale: float) -> str:
    return f"{round(scale * x, 2) + 0.0:+.2f}"  # + 0.0: no "-0.00"


def fmt_claim(s: dict[str, Any], scale: float = 100.0) -> str:
    """``+1.23 [+0.40, +2.10] holds`` (in points when ``scale=100``), and whether a verdict's
    interval lies beyond the smallest effect that matters (``, 0.5 reached``)."""
    if s["ci_low"] is None:
        return f"{_pts(s['diff_mean'], scale)} (no interval, n = {s['n_seeds']}) {s['verdict']}"
    text = f"{_pts(s['diff_mean'], scale)} [{_pts(s['ci_low'], scale)}, {_pts(s['ci_high'], scale)}] {s['verdict']}"
    if s.get("effect") in ("reached", "not reached"):
        text += f", {scale * s['min_effect']:g} {s['effect']}"
    return text
