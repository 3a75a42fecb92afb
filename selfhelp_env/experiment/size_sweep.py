"""The repository-size sweep: does Algorithm 1 under the budget fall further behind an oracle set
as the repository it draws from grows?

For each repository size ``n`` of the sweep, the repository is cut to a seeded subset of ``n``
images (:func:`repository_subsets`: the first ``n`` of one permutation, so the subsets are nested
and shared by every journey: a smaller repository the robot could have had). On each journey,
Algorithm 1 runs under the budget of that repository by its rule
(:func:`~selfhelp_env.envs.journey_env.budget_rule` on the TRAINING journeys' kinds as the subset
holds them), and is compared with an oracle set of its final size (the subset's images of the
journey's own kinds) and with a random subset set of that size.

The streams are the experiment's (``default_rng([seed, stream, ...])``: 0 the initial set, 7
Algorithm 1 under the budget, 8 its random sets, 10 its oracle sets), indices taken within the
subset, so at the full repository a sweep entry is the experiment's budgeted run and controls,
bit for bit. The subsets' permutation comes from ``default_rng(SUBSET_STREAM)``, one for all
journeys.

Criteria, fixed before the sweep ran: per size, ``oracle_minus_budgeted`` is the paired
comparison of the experiment (:func:`~selfhelp_env.experiment.analysis.claim`: one number per
journey after the final cycle, 95 % BCa interval over the journeys, 0.5 points the smallest effect);
a trend with repository size counts only if the interval of the paired difference between the
largest and the smallest repository's gap (``trend``) excludes 0.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Sequence
from typing import Any

import numpy as np

from selfhelp_env import _config
from selfhelp_env.envs.journey_env import budget_rule, oracle_sizes
from selfhelp_env.evolution import EvolutionArrays, EvolutionConfig
from selfhelp_env.experiment import analysis, runs
from selfhelp_env.scenario import SPLITS

log = logging.getLogger(__name__)

#: the seed of the one permutation the nested repository subsets are cut from
SUBSET_STREAM = 12
#: the smallest repository of a sweep
MIN_SIZE = 2


def check_sizes(arg: str, sizes: Any) -> tuple[int, ...]:
    """Repository sizes of a sweep: at least two distinct integers >= :data:`MIN_SIZE`, ascending
    (an empty value is no sweep: ``()``)."""
    if sizes is None:
        return ()
    if isinstance(sizes, str):
        text = [t for t in sizes.replace(",", " ").split() if t]
        try:
            sizes = [int(t.replace("_", "")) for t in text]
        except ValueError:
            raise ValueError(f"{arg}={sizes!r} is not a list of repository sizes; allowed: integers >= {MIN_SIZE}, "
                             f"e.g. '2000,5000,20000'") from None
    values = sorted({_config.check_int(arg, s, MIN_SIZE) for s in sizes})
    if len(values) == 1:
        raise ValueError(f"{arg}={list(sizes)!r} holds one size; allowed: at least two distinct sizes >= {MIN_SIZE}")
    return tuple(values)


def check_sweep(arg: str, sizes: Any, world: Any, folders: Any = None) -> tuple[int, ...]:
    """:func:`check_sizes`, and a sweep the run can do: the journeys world (image folders have no
    district kinds), no size beyond its repository."""
    values = check_sizes(arg, sizes)
    if values:
        if folders or getattr(world, "layout", None) != "journeys":
            raise ValueError(f"{arg}={sizes!r} needs the journeys world (district kinds per journey); "
                             f"{'image folders have' if folders else 'this world has'} none")
        repository_subsets(repository_size(world), values, arg)
    return values


def repository_subsets(n_repository: int, sizes: Sequence[int], arg: str = "repository_sizes") -> dict[int, np.ndarray]:
    """``{n: the subset's repository indices, ascending}``: the first ``n`` of one permutation of
    the repository from ``default_rng(SUBSET_STREAM)`` (nested; the whole repository when ``n``
    is its size)."""
    order = np.random.default_rng(SUBSET_STREAM).permutation(int(n_repository))
    out = {}
    for n in sizes:
        if n > n_repository:
            raise ValueError(f"{arg} holds {n:,}, larger than the repository ({n_repository:,} images); "
                             f"allowed: sizes up to {n_repository:,}")
        out[int(n)] = np.sort(order[: int(n)]).astype(np.int64)
    return out


def subset_arrays(arrays: EvolutionArrays, subset: np.ndarray) -> EvolutionArrays:
    """``arrays`` with the repository cut to ``subset`` (its image ``j`` is ``subset[j]``; the
    bundle itself when the subset is the whole repository)."""
    if subset.size == arrays.n_repository:  # ascending and distinct: every image, in order
        return arrays
    repo_route = arrays.repo_route_log_perplexity
    return dataclasses.replace(
        arrays,
        route_repo_log_perplexity=arrays.route_repo_log_perplexity[:, subset],
        route_repo_loglik=arrays.route_repo_loglik[:, subset],
        repo_route_log_perplexity=None if repo_route is None else repo_route[subset])


def repository_size(world: Any) -> int:
    """The repository's images in the journeys world ``world``."""
    from selfhelp_env.world.journeys import shard_sizes

    return int(sum(shard_sizes(world)))


def training_kinds(world: Any) -> list[tuple[str, ...]]:
    """The district kinds of every TRAINING journey of the journeys world ``world`` (from the
    journeys' plans; nothing is rendered)."""
    from selfhelp_env.world.imageset import style_table
    from selfhelp_env.world.journeys import journey_plan

    table = style_table(world)
    return [tuple(journey_plan(world, table, s).kinds) for s in SPLITS["train"]]


def subset_budget(repository_kinds: np.ndarray, train_kinds: Sequence[Sequence[str]], subset: np.ndarray) -> int:
    """The budget of the repository cut to ``subset``, by its rule: the training journeys' oracle
    sizes are the subset's images of their kinds."""
    return budget_rule(oracle_sizes(np.asarray(repository_kinds)[subset], train_kinds), int(subset.size))


@dataclasses.dataclass(frozen=True)
class SizePoint:
    """One journey at one repository size: the budget and the final metrics (``keys`` order) of
    Algorithm 1 under it, of the oracle set (mean over its draws; ``None`` without an oracle pool)
    and of the random sets (mean over ``repeats``)."""

    n_repository: int
    budget: int
    final_size: int
    budgeted: np.ndarray
    oracle: np.ndarray | None
    random_set: np.ndarray


def sweep_journey(arrays: EvolutionArrays, config: EvolutionConfig, seed: int, keys: Sequence[str],
                  oracle_pool: np.ndarray, subsets: dict[int, np.ndarray], budgets: dict[int, int],
                  repeats: int) -> list[SizePoint]:
    """Algorithm 1 under each subset's budget on one journey, with its oracle and random sets."""
    out = []
    for n, subset in subsets.items():
        sub = subset_arrays(arrays, subset)
        ev = runs.evaluator(sub)
        initial = np.random.default_rng([seed, 0]).integers(sub.n_repository, size=1)
        cfg = dataclasses.replace(config, budget=int(budgets[n]))
        run = runs.run_variant(sub, cfg, "most_novel", np.random.default_rng([seed, 7]), initial)
        size = int(run.sizes[-1])
        pool = np.flatnonzero(np.isin(subset, oracle_pool)).astype(np.int64)
        oracle = runs.oracle_values(ev, pool, size, keys, seed, range(repeats), stream=10)
        rand = runs.random_set_values(ev, [size], keys, seed, range(repeats), stream=8)[:, 0, :]
        out.append(SizePoint(n, int(budgets[n]), size, run.vector(keys), None if oracle is None else oracle.mean(0),
                             rand.mean(0)))
        log.info("size sweep: journey %d, repository %d, budget %d: final set %d", seed, n, budgets[n], size)
    return out


def sweep_scenario(scn: Any, seed: int, keys: Sequence[str], sizes: Sequence[int],
                   train_kinds: Sequence[Sequence[str]], repeats: int) -> list[SizePoint]:
    """:func:`sweep_journey` on a built journeys-world scenario, the budgets by the rule."""
    arrays = runs.as_arrays(scn)
    repository_kinds = np.asarray(scn.repository.kinds).astype(str)
    subsets = repository_subsets(arrays.n_repository, sizes)
    budgets = {n: subset_budget(repository_kinds, train_kinds, idx) for n, idx in subsets.items()}
    return sweep_journey(arrays, scn.config.evolution, seed, keys, runs.oracle_pool(scn), subsets, budgets, repeats)


def summarise(points: Sequence[Sequence[SizePoint]], keys: Sequence[str]) -> dict[str, Any]:
    """The sweep over journeys (``points[j]`` journey ``j``'s :func:`sweep_journey`): per size the
    paired comparisons of the headline metric (``keys[0]``), and the trend (largest minus smallest
    repository's gap)."""
    headline = 0
    sizes = [p.n_repository for p in points[0]]
    rows: list[dict[str, Any]] = []
    gaps = []
    for i, n in enumerate(sizes):
        at = [journey[i] for journey in points]
        budgeted = [float(p.budgeted[headline]) for p in at]
        row: dict[str, Any] = {"n_repository": int(n), "budget": int(at[0].budget),
                               "final_size_per_seed": [p.final_size for p in at],
                               "budgeted_per_seed": budgeted}
        if all(p.oracle is not None for p in at):
            oracle = [float(p.oracle[headline]) for p in at if p.oracle is not None]
            gap = analysis.claim(oracle, budgeted)
            row["oracle_minus_budgeted"] = {"mean": gap["diff_mean"], **gap}
            gaps.append(np.asarray(gap["per_seed"]))
        row["budgeted_minus_random_set"] = analysis.claim(budgeted, [float(p.random_set[headline]) for p in at])
        rows.append(row)
    trend = None
    if len(gaps) == len(sizes):
        t = analysis.claim(gaps[-1], gaps[0])
        trend = {"meaning": f"oracle minus Algorithm 1 under the budget at {sizes[-1]:,} images minus the same at "
                            f"{sizes[0]:,} images", "mean": t["diff_mean"], **t}
    return {"metric": keys[headline], "sizes": rows, "trend": trend}
