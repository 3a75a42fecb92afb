"""Normalised scores of agents and their statistics by rliable (Agarwal et al., NeurIPS 2021): pure
functions, ``(runs, tasks)`` score matrices in, numbers out.

- :func:`normalise`: per task, 0 = the random agent's mean return, 1 = the oracle's
  (:func:`selfhelp_env.agents.oracle.normalise`); tasks where the oracle does not beat random are
  dropped.
- :func:`rliable_summary`: the IQM, mean and median of the normalised score and the optimality gap
  (``gamma = 1``), with 95 % intervals from rliable's stratified bootstrap over runs within tasks
  *and* the tasks (``task_bootstrap=True``), and the probability of improvement ``P(X > Y)`` over
  the paper policy and the best constant (:func:`probability_of_improvement_interval`).
- :func:`probability_of_improvement`: rliable's statistic, vectorised.
- :func:`probability_of_improvement_interval`: its 95 % interval from a bootstrap over the tasks
  (paired: one draw of tasks for both agents) and, within each drawn task, over each agent's
  runs. rliable's ``StratifiedIndependentBootstrap`` resamples the runs only (it has no
  ``task_bootstrap``), so between two agents of one run each its interval has no width.
- :func:`mean_interval`: the mean of a ``(runs, tasks)`` matrix (raw returns, paired differences)
  with the same stratified bootstrap's 95 % interval.
"""

from __future__ import annotations

import contextlib
import warnings
import zlib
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


#: bootstrap replications drawn at once by :func:`probability_of_improvement_interval` (memory)
_POI_CHUNK_CELLS = 4_000_000


def probability_of_improvement_interval(scores_x: np.ndarray, scores_y: np.ndarray, reps: int = 2000,
                                        rng: np.random.Generator | None = None) -> tuple[float, float]:
    """The 95 % percentile interval of :func:`probability_of_improvement` (``(runs, tasks)``
    matrices on the same tasks): each replication draws the tasks with replacement (the same draw
    for both agents: they are paired by task) and, within each drawn task, each agent's runs with
    replacement, as the aggregates' stratified bootstrap with ``task_bootstrap=True`` does."""
    x, y = np.asarray(scores_x, dtype=float), np.asarray(scores_y, dtype=float)
    if x.ndim != 2 or y.ndim != 2 or x.shape[1] != y.shape[1] or x.size == 0 or y.size == 0:
        raise ValueError(f"scores_x and scores_y must be (runs, tasks) matrices on the same tasks, got shapes "
                         f"{x.shape} and {y.shape}")
    reps = _config.check_int("reps", reps, 1)
    rng = np.random.default_rng(0) if rng is None else rng
    (rx, n_tasks), ry = x.shape, y.shape[0]
    chunk = max(1, _POI_CHUNK_CELLS // (rx * ry * n_tasks))
    stats = []
    for start in range(0, reps, chunk):
        b = min(chunk, reps - start)
        tasks = rng.integers(0, n_tasks, size=(b, 1, n_tasks))
        xs = x[rng.integers(0, rx, size=(b, rx, n_tasks)), tasks]  # (b, runs_x, tasks)
        ys = y[rng.integers(0, ry, size=(b, ry, n_tasks)), tasks]
        gt = (xs[:, :, None, :] > ys[:, None, :, :]).mean(axis=(1, 2))
        eq = (xs[:, :, None, :] == ys[:, None, :, :]).mean(axis=(1, 2))
        stats.append((gt + 0.5 * eq).mean(axis=1))
    lo, hi = np.percentile(np.concatenate(stats), [2.5, 97.5])
    return float(lo), float(hi)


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
        for n in (n for n in scores if n != ref):
            x, y = np.asarray(scores[n]), np.asarray(scores[ref])
            # one stream per pair of names: adding an agent leaves the other pairs' intervals as they were
            rng = np.random.default_rng([seed + 1, zlib.crc32(n.encode()), zlib.crc32(ref.encode())])
            out[n][key] = probability_of_improvement(x, y)
            out[n][f"{key}_ci_low"], out[n][f"{key}_ci_high"] = probability_of_improvement_interval(x, y, reps, rng)
    return out
