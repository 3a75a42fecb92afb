"""Normalised scores of agents and their statistics by rliable (Agarwal et al., NeurIPS 2021): pure
functions, ``(runs, tasks)`` score matrices in, numbers out.

- :func:`normalise`: per task, 0 = the random agent's mean return, 1 = the oracle's
  (:func:`selfhelp_env.agents.oracle.normalise`); tasks where the oracle does not beat random are
  dropped.
- :func:`rliable_summary`: the IQM, mean and median of the normalised score and the optimality gap
  (``gamma = 1``), with 95 % intervals from rliable's stratified bootstrap over runs within tasks
  *and* the tasks (``task_bootstrap=True``), and the probability of improvement ``P(X > Y)`` over
  the paper policy and the best constant (rliable's independent stratified bootstrap of the runs
  of both agents).
- :func:`probability_of_improvement`: rliable's statistic, vectorised.
- :func:`mean_interval`: the mean of a ``(runs, tasks)`` matrix (raw returns, paired differences)
  with the same stratified bootstrap's 95 % interval.
"""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from selfhelp_env import _config
from selfhelp_env.agents.oracle import normalise as normalise_returns

AGGREGATES = ("median", "iqm", "mean", "optimality_gap")


def normalise(raw: Mapping[str, np.ndarray], random: str = "random", oracle: str = "oracle",
              min_range: float = 1e-9) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Per-task normalised scores (:func:`selfhelp_env.agents.oracle.normalise`: 0 = the random
    agent's mean return on the task, 1 = the oracle's).

    ``raw`` maps agent -> ``(runs, tasks)`` raw mean returns. A task where the oracle does not beat
    the random agent by more than ``min_range`` cannot tell agents apart; it is dropped (listed in
    the returned info) rather than divided by ~0. Raises if no task is left."""
    lo = np.asarray(raw[random], dtype=float).mean(axis=0)
    hi = np.asarray(raw[oracle], dtype=float).mean(axis=0)
    keep = hi - lo > min_range
    if not keep.any():
        raise ValueError("on every task the oracle's return is not above the random agent's; "
                         "normalised scores are undefined (the scenarios do not pose the problem)")
    out = {n: normalise_returns(np.asarray(v, dtype=float)[:, keep], lo[keep][None], hi[keep][None])
           for n, v in raw.items()}
    info = {"random_mean": lo.tolist(), "oracle_mean": hi.tolist(), "kept_tasks": np.flatnonzero(keep).tolist(),
            "dropped_tasks": np.flatnonzero(~keep).tolist()}
    return out, info


@contextlib.contextmanager
def seeded(seed: int):
    """rliable draws its bootstrap indices from numpy's global generator (``np.random.choice`` in
    ``StratifiedBootstrap.update_indices``; its ``random_state`` reaches only arch), so seed that
    for the call and restore it afterwards; arch's deprecation warning about the RandomState that
    rliable passes is silenced."""
    state = np.random.get_state()
    np.random.seed(seed)
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="random_state is deprecated", category=FutureWarning)
            yield np.random.RandomState(seed)
    finally:
        np.random.set_state(state)


def _aggregate(x: np.ndarray) -> np.ndarray:
    from rliable import metrics  # rliable: an optional dependency (the rl extra)

    return np.array([metrics.aggregate_median(x), metrics.aggregate_iqm(x), metrics.aggregate_mean(x),
                     metrics.aggregate_optimality_gap(x, gamma=1)])


def probability_of_improvement(scores_x: np.ndarray, scores_y: np.ndarray) -> float:
    """rliable's ``metrics.probability_of_improvement`` (P(X_m > Y_m), ties counting one half,
    averaged over tasks m: the Mann-Whitney U statistic over ``runs_x * runs_y``), vectorised over
    tasks and runs: rliable calls scipy's ``mannwhitneyu`` once per task and bootstrap
    replication, which took minutes here. Equal to rliable's value (tests/test_agents.py)."""
    x = np.asarray(scores_x, dtype=float)[:, None, :]
    y = np.asarray(scores_y, dtype=float)[None, :, :]
    return float(((x > y).mean(axis=(0, 1)) + 0.5 * (x == y).mean(axis=(0, 1))).mean())


def _check_matrices(scores: Mapping[str, np.ndarray]) -> None:
    for n, v in scores.items():
        v = np.asarray(v)
        if v.ndim != 2 or v.size == 0 or not np.isfinite(v).all():
            raise ValueError(f"scores[{n!r}] must be a finite (runs, tasks) matrix, got shape {v.shape}")


def mean_interval(values: Mapping[str, np.ndarray], reps: int = 2000, seed: int = 0
                  ) -> dict[str, dict[str, float]]:
    """``{name: {mean, ci_low, ci_high}}`` of each ``(runs, tasks)`` matrix: its mean and the 95 %
    interval of rliable's stratified bootstrap over runs within tasks and over tasks
    (``task_bootstrap=True``, as the aggregates of :func:`rliable_summary`)."""
    from rliable import library as rly  # an optional dependency (the rl extra)

    reps = _config.check_int("reps", reps, 100)
    _check_matrices(values)
    with seeded(seed) as rs:
        point, ci = rly.get_interval_estimates({n: np.asarray(v, dtype=float) for n, v in values.items()},
                                               lambda x: np.array([np.mean(x)]), reps=reps, task_bootstrap=True,
                                               random_state=rs)
    return {n: {"mean": float(np.ravel(point[n])[0]), "ci_low": float(np.ravel(ci[n])[0]),
                "ci_high": float(np.ravel(ci[n])[1])} for n in values}


def rliable_summary(scores: Mapping[str, np.ndarray], paper: str | None = "paper", constant: str | None = "constant",
                    reps: int = 2000, seed: int = 0, versus: Sequence[str] | None = None) -> dict[str, dict[str, Any]]:
    """IQM / mean / median / optimality gap with 95 % intervals, and the probabilities of
    improvement over ``paper`` and ``constant``, per agent (see the module docstring).

    ``versus`` (optional): the agents to report ``prob_improvement_vs_<name>`` against, in place of
    ``paper`` and ``constant``; every other agent gets one such key (and its interval) per name."""
    from rliable import library as rly  # an optional dependency (the rl extra)

    reps = _config.check_int("reps", reps, 100)
    _check_matrices(scores)
    with seeded(seed) as rs:
        point, ci = rly.get_interval_estimates(dict(scores), _aggregate, reps=reps, task_bootstrap=True,
                                               random_state=rs)
    out: dict[str, dict[str, Any]] = {}
    for n in scores:
        d: dict[str, float] = {"runs": int(np.shape(scores[n])[0]), "tasks": int(np.shape(scores[n])[1])}
        for i, key in enumerate(AGGREGATES):
            d[key], d[f"{key}_ci_low"], d[f"{key}_ci_high"] = float(point[n][i]), float(ci[n][0, i]), float(ci[n][1, i])
        out[n] = d
    refs = ((paper, "prob_improvement_vs_paper"), (constant, "prob_improvement_vs_constant")) if versus is None else \
        tuple((ref, f"prob_improvement_vs_{ref}") for ref in versus)
    for ref, key in refs:
        if ref is None or ref not in scores:
            continue
        pairs = {n: (np.asarray(scores[n]), np.asarray(scores[ref])) for n in scores if n != ref}
        with seeded(seed + 1) as rs:
            pp, pci = rly.get_interval_estimates(pairs, probability_of_improvement, reps=reps, random_state=rs)
        for n in pairs:
            out[n][key] = float(pp[n])
            out[n][f"{key}_ci_low"], out[n][f"{key}_ci_high"] = (float(np.ravel(pci[n])[0]), float(np.ravel(pci[n])[1]))
    return out
