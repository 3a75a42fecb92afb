"""Compare agents on held-out scenarios by the field's standard, rliable (Agarwal et al., NeurIPS 2021).

    selfhelp compare --preset small --pool heldout --models models/small --out results/agents/compare

Agents: the reference agents (``random``, ``paper``, the best ``constant`` tuned on the training
pool, and the privileged one-step-lookahead ``oracle``) and every model saved by
:mod:`selfhelp_env.agents.train` in ``--models`` (one *run* per training seed). Every agent plays
``--episodes`` episodes (reset seeds ``0..E-1``) on every held-out scenario; a *task* is a
held-out scenario, a *run* a training seed (a policy seed for ``random``; the deterministic
reference agents have one run), and its score the mean return over the episodes.

Scores are normalised per task, 0 = the random agent's mean return, 1 = the oracle's. Over the
(runs x tasks) score matrices the comparison reports, with 95 % bootstrap intervals from
rliable's ``get_interval_estimates``:

- the IQM, mean and median of the normalised score, and the optimality gap (``gamma = 1``), with
  the stratified bootstrap resampling runs within tasks *and* the tasks (``task_bootstrap=True``):
  the question is how an agent does on new scenarios, and the reference agents have one run;
- the probability of improvement ``P(X > Y)`` of each agent over the paper policy and over the
  best constant (rliable's independent stratified bootstrap of the runs of both agents; the
  statistic is rliable's definition, vectorised: :func:`probability_of_improvement`).

Writes ``compare.json`` (per agent ``iqm``, ``iqm_ci_low``, ``iqm_ci_high``, ``mean``...,
``optimality_gap``..., ``prob_improvement_vs_paper`` with ``..._ci_low``/``..._ci_high``,
``prob_improvement_vs_constant`` likewise, and what the agent does per cycle), ``compare.md``, and
the plots ``intervals.png`` (rliable's interval estimates), ``profiles.png`` (performance
profiles), ``improvement.png`` (probabilities of improvement) and ``behaviour.png`` (queries and
samples per cycle against the novelty of the section).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import logging
import sys
import warnings
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from selfhelp_env import _config
from selfhelp_env.agents._cli import script_main

log = logging.getLogger(__name__)

REFERENCES = ("random", "paper", "constant", "oracle")
AGGREGATES = ("median", "iqm", "mean", "optimality_gap")


# ----------------------------------------------------------------------------------------------
# statistics (pure: score matrices in, numbers out)


def normalise(raw: Mapping[str, np.ndarray], random: str = "random", oracle: str = "oracle",
              min_range: float = 1e-9) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Per-task normalised scores (:func:`selfhelp_env.agents.oracle.normalise`: 0 = the random
    agent's mean return on the task, 1 = the oracle's).

    ``raw`` maps agent -> ``(runs, tasks)`` raw mean returns. A task where the oracle does not beat
    the random agent by more than ``min_range`` cannot tell agents apart; it is dropped (listed in
    the returned info) rather than divided by ~0. Raises if no task is left."""
    from selfhelp_env.agents import oracle as _oracle

    lo = np.asarray(raw[random], dtype=float).mean(axis=0)
    hi = np.asarray(raw[oracle], dtype=float).mean(axis=0)
    keep = hi - lo > min_range
    if not keep.any():
        raise ValueError("on every task the oracle's return is not above the random agent's; "
                         "normalised scores are undefined (the scenarios do not pose the problem)")
    out = {n: _oracle.normalise(np.asarray(v, dtype=float)[:, keep], lo[keep][None], hi[keep][None])
           for n, v in raw.items()}
    info = {"random_mean": lo.tolist(), "oracle_mean": hi.tolist(), "kept_tasks": np.flatnonzero(keep).tolist(),
            "dropped_tasks": np.flatnonzero(~keep).tolist()}
    return out, info


@contextlib.contextmanager
def _seeded(seed: int):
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
    from rliable import metrics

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


def rliable_summary(scores: Mapping[str, np.ndarray], paper: str = "paper", constant: str | None = "constant",
                    reps: int = 2000, seed: int = 0) -> dict[str, dict[str, float]]:
    """IQM / mean / median / optimality gap with 95 % intervals, and the probabilities of
    improvement over ``paper`` and ``constant``, per agent (see the module docstring)."""
    from rliable import library as rly

    reps = _config.check_int("reps", reps, 100)
    for n, v in scores.items():
        v = np.asarray(v)
        if v.ndim != 2 or v.size == 0 or not np.isfinite(v).all():
            raise ValueError(f"scores[{n!r}] must be a finite (runs, tasks) matrix, got shape {v.shape}")
    with _seeded(seed) as rs:
        point, ci = rly.get_interval_estimates(dict(scores), _aggregate, reps=reps, task_bootstrap=True,
                                               random_state=rs)
    out: dict[str, dict[str, float]] = {}
    for n in scores:
        d: dict[str, float] = {"runs": int(np.shape(scores[n])[0]), "tasks": int(np.shape(scores[n])[1])}
        for i, key in enumerate(AGGREGATES):
            d[key], d[f"{key}_ci_low"], d[f"{key}_ci_high"] = float(point[n][i]), float(ci[n][0, i]), float(ci[n][1, i])
        out[n] = d
    for ref, key in ((paper, "prob_improvement_vs_paper"), (constant, "prob_improvement_vs_constant")):
        if ref is None or ref not in scores:
            continue
        pairs = {n: (np.asarray(scores[n]), np.asarray(scores[ref])) for n in scores if n != ref}
        with _seeded(seed + 1) as rs:
            pp, pci = rly.get_interval_estimates(pairs, probability_of_improvement, reps=reps, random_state=rs)
        for n in pairs:
            out[n][key] = float(pp[n])
            out[n][f"{key}_ci_low"], out[n][f"{key}_ci_high"] = (float(np.ravel(pci[n])[0]), float(np.ravel(pci[n])[1]))
    return out


# ----------------------------------------------------------------------------------------------
# plots (rliable's plot_utils)


def plot_all(scores: Mapping[str, np.ndarray], summary: Mapping[str, Mapping[str, float]], out: Path,
             paper: str = "paper") -> list[Path]:
    """``intervals.png``, ``profiles.png`` and ``improvement.png`` under ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from rliable import library as rly
    from rliable import plot_utils

    names = list(scores)
    colors = dict(zip(names, [plt.get_cmap("tab10")(i % 10) for i in range(len(names))]))
    point = {n: np.array([summary[n][k] for k in AGGREGATES]) for n in names}
    ci = {n: np.array([[summary[n][f"{k}_ci_low"] for k in AGGREGATES],
                       [summary[n][f"{k}_ci_high"] for k in AGGREGATES]]) for n in names}
    paths = []
    fig, _ = plot_utils.plot_interval_estimates(point, ci, metric_names=["Median", "IQM", "Mean", "Optimality gap"],
                                                algorithms=names, colors=colors,
                                                xlabel="normalised return (0 = random, 1 = oracle)")
    paths.append(out / "intervals.png")
    fig.savefig(paths[-1], dpi=110, bbox_inches="tight")
    plt.close(fig)

    allv = np.concatenate([np.ravel(v) for v in scores.values()])
    tau = np.linspace(min(0.0, float(allv.min())), max(1.0, float(allv.max())), 81)
    with _seeded(0):
        prof, prof_ci = rly.create_performance_profile(dict(scores), tau, reps=200)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    plot_utils.plot_performance_profiles(prof, tau, performance_profile_cis=prof_ci, colors=colors, ax=ax,
                                         xlabel=r"normalised return $\tau$ (0 = random, 1 = oracle)")
    ax.legend([plt.Line2D([0], [0], color=colors[n], lw=2) for n in names], names, fontsize=8, loc="upper right")
    paths.append(out / "profiles.png")
    fig.savefig(paths[-1], dpi=110, bbox_inches="tight")
    plt.close(fig)

    key = "prob_improvement_vs_paper"
    others = [n for n in names if key in summary[n]]
    if others:
        pe = {f"{n},{paper}": summary[n][key] for n in others}
        pci = {f"{n},{paper}": np.array([summary[n][f"{key}_ci_low"], summary[n][f"{key}_ci_high"]]) for n in others}
        fig, ax = plt.subplots(figsize=(5, 0.45 * len(others) + 1.2))
        plot_utils.plot_probability_of_improvement(pe, pci, ax=ax, colors=[colors[n] for n in others])
        paths.append(out / "improvement.png")
        fig.savefig(paths[-1], dpi=110, bbox_inches="tight")
        plt.close(fig)
    return paths


# ----------------------------------------------------------------------------------------------
# what the agents do


def behaviour(records: Sequence[Any]) -> dict[str, Any]:
    """Per-cycle behaviour over an agent's episodes: queries, samples per query, images added,
    dropped (by the agent) and removed (by the budget rule) per cycle, the final sampling-set size, and the Spearman correlation of the queries
    (and of queries x samples) with the novelty of the section the agent saw."""
    from scipy.stats import spearmanr

    def cat(attr):
        return np.concatenate([np.asarray(getattr(r, attr, []) or [], dtype=float) for r in records])

    q, s, a = cat("n_queries"), cat("n_samples"), cat("n_added")
    rm, dr, nov = cat("n_removed"), cat("n_dropped"), cat("section_novelty")
    out: dict[str, Any] = {
        "cycles": int(q.size),
        "queries_per_cycle": float(q.mean()) if q.size else float("nan"),
        "samples_per_query": float(s[q > 0].mean()) if (q > 0).any() else 0.0,
        "added_per_cycle": float(a.mean()) if a.size else float("nan"),
        "dropped_per_cycle": float(dr.mean()) if dr.size else 0.0,  # named by the agent (select mode)
        "removed_per_cycle": float(rm.mean()) if rm.size else 0.0,  # by the env's removal rule (budget)
        "final_size": float(np.mean([r.sampling_set_size[-1] for r in records])),
        "wait_fraction": float(np.mean((q == 0) | (s == 0))) if q.size else float("nan"),
    }
    n_cyc = min((len(r.n_queries) for r in records), default=0)
    out["by_cycle"] = {
        key: [float(np.mean([getattr(r, attr)[c] for r in records])) for c in range(n_cyc)]
        for key, attr in (("queries", "n_queries"), ("samples", "n_samples"), ("added", "n_added"),
                          ("dropped", "n_dropped"), ("removed", "n_removed"), ("novelty", "section_novelty"))
        if all(len(getattr(r, attr, []) or []) >= n_cyc for r in records)
    }
    if nov.size == q.size and q.size > 2 and np.ptp(nov) > 0:
        for name, y in (("queries", q), ("draws", q * s)):
            rho = spearmanr(nov, y).statistic if np.ptp(y) > 0 else float("nan")
            out[f"spearman_{name}_vs_novelty"] = None if not np.isfinite(rho) else float(rho)
    return out


# ----------------------------------------------------------------------------------------------
# evaluation


class _Observed:
    """Wraps a policy to note the novelty of the section it saw before each action: the mean
    ``candidate_novelty`` of the real candidates (the section's most novel images)."""

    def __init__(self, policy: Any) -> None:
        self.policy = policy
        self.novelty: list[float] = []
        if hasattr(policy, "action_masks_fn"):
            self.action_masks_fn = True

    def predict(self, observation: Any, **kw: Any):
        m = np.asarray(observation["candidate_mask"]) > 0
        self.novelty.append(float(np.asarray(observation["candidate_novelty"])[m].mean()) if m.any() else 0.0)
        return self.policy.predict(observation, **kw)


def evaluate_runs(runs: Mapping[str, Callable[[Any], Any]], env_kwargs: Mapping[str, Any], env_id: str,
                  scenario_seeds: Sequence[int], reset_seeds: Sequence[int], progress: Any = None
                  ) -> tuple[np.ndarray, list[Any]]:
    """Every (scenario, reset seed) episode of each run on one env over the pool: ``(runs, tasks)``
    mean returns and the episode records (with ``section_novelty`` per cycle). ``runs`` maps a run
    label to ``make_policy(env)``. The same (scenario, reset seed) gives every agent the same
    initial sampling set."""
    from selfhelp_env.agents.rollout import make_env, run_episode

    env = make_env(env_id, **{**env_kwargs, "scenario_seeds": [int(s) for s in scenario_seeds]})
    out = np.empty((len(runs), len(scenario_seeds)))
    records = []
    try:
        for i, (label, make) in enumerate(runs.items()):
            policy = _Observed(make(env))
            for j, s in enumerate(scenario_seeds):
                rets = []
                for e in reset_seeds:
                    policy.novelty = []
                    rec = run_episode(env, policy, int(e), agent=label, options={"scenario_seed": int(s)})
                    rec.section_novelty = list(policy.novelty)
                    rets.append(rec.episode_return)
                    records.append(rec)
                    if progress is not None:
                        progress.update(1)
                out[i, j] = float(np.mean(rets))
    finally:
        env.close()
    return out, records


def reference_runs(name: str, n_random: int, constant: Any = None) -> dict[str, Callable[[Any], Any]]:
    """``make_policy`` per run of a reference agent (:mod:`~selfhelp_env.agents.policies`,
    :mod:`~selfhelp_env.agents.oracle`); ``constant`` is the tuned ``ConstantChoice``."""
    from selfhelp_env.agents import oracle, policies

    if name == "random":
        return {f"random/s{i}": (lambda env, i=i: policies.RandomPolicy(env, seed=i)) for i in range(n_random)}
    if name == "paper":
        return {"paper": lambda env: policies.PaperPolicy(env)}
    if name == "oracle":
        return {"oracle": lambda env: oracle.OraclePolicy(env)}
    if name == "constant":
        return {"constant": lambda env: policies.ConstantPolicy(env, constant.k, constant.n)}
    raise ValueError(f"reference agent {name!r} is not known; allowed: {', '.join(REFERENCES)}")


#: env arguments not compared as given: the pool, the action mode and the cache may differ between
#: training and comparison; budget, cost, reward and cycles are compared as the env resolves them
#: (a default given explicitly is the same setting)
_FREE_ENV_ARGS = ("scenario_seeds", "action_mode", "cache_dir", "budget", "sample_cost", "reward", "n_cycles")


def learnt_runs(models_dir: Path, env_kwargs: Mapping[str, Any], heldout: Sequence[int]
                ) -> tuple[dict[str, dict[str, Any]], dict[str, Any]]:
    """Group the models in ``models_dir`` by algorithm: ``{algo: {run label: make_policy}}``.
    Refuses a model trained on a held-out scenario or in another env setting (budget, reward,
    cost...: everything but the pool, the action mode and the cache)."""
    from selfhelp_env.agents.rollout import MaskedModel
    from selfhelp_env.agents.train import load_model

    def setting(kw):
        return {k: v for k, v in kw.items() if k not in _FREE_ENV_ARGS}

    import gymnasium as gym

    from selfhelp_env.agents.train import ENV_ID, resolved_setting

    groups: dict[str, dict[str, Any]] = {}
    meta: dict[str, Any] = {}
    probe = gym.make(ENV_ID, **{**env_kwargs, "scenario_seeds": list(heldout)})
    now = resolved_setting(probe)  # defaults as they resolve today (budget, cost...)
    probe.close()
    zips = sorted(Path(models_dir).glob("*.zip"))
    if not zips:
        raise ValueError(f"--models={str(models_dir)!r} holds no model (<algo>_<mode>_s<seed>.zip)")
    for p in zips:
        model, m = load_model(p)
        if setting(m["env_kwargs"]) != setting(env_kwargs):
            raise ValueError(f"{p} was trained with env arguments {setting(m['env_kwargs'])}, not the compared "
                             f"{setting(env_kwargs)}")
        then = m.get("env_resolved") or {}
        changed = {k: (then[k], now[k]) for k in then if k in now and then[k] != now[k]}
        if changed:
            raise ValueError(f"{p} was trained where the env resolved {', '.join(f'{k}={a!r}' for k, (a, _) in changed.items())}; "
                             f"today it resolves {', '.join(f'{k}={b!r}' for k, (_, b) in changed.items())} (a default changed)")
        overlap = sorted(set(heldout) & set(m["pool"]))
        if overlap:
            raise ValueError(f"{p} was trained on held-out scenario seeds {overlap}")
        wrap = (lambda env, model=model: MaskedModel(model)) if m["algo"] == "maskable_ppo" else (lambda env, model=model: model)
        groups.setdefault(m["algo"], {})[p.stem] = wrap
        meta.setdefault(m["algo"], []).append({k: v for k, v in m.items() if k not in ("train_returns", "eval")})
    return groups, meta


def markdown(summary: Mapping[str, Mapping[str, Any]], beh: Mapping[str, Mapping[str, Any]], header: str) -> str:
    def iv(d, k):
        return f"{d[k]:.3f} [{d[k + '_ci_low']:.3f}, {d[k + '_ci_high']:.3f}]" if k in d else "—"

    lines = [header, "",
             "| agent | runs x tasks | IQM | mean | optimality gap | P(X > paper) | P(X > constant) | queries/cycle "
             "| samples/query | added/cycle | removed/cycle |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for n, d in summary.items():
        b = beh.get(n, {})
        rm = b.get("removed_per_cycle")
        lines.append(f"| {n} | {d['runs']} x {d['tasks']} | {iv(d, 'iqm')} | {iv(d, 'mean')} | {iv(d, 'optimality_gap')} "
                     f"| {iv(d, 'prob_improvement_vs_paper')} | {iv(d, 'prob_improvement_vs_constant')} "
                     f"| {b.get('queries_per_cycle', float('nan')):.1f} | {b.get('samples_per_query', float('nan')):.1f} "
                     f"| {b.get('added_per_cycle', float('nan')):.1f} | {'—' if rm is None else f'{rm:.1f}'} |")
    return "\n".join(lines) + "\n"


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
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ----------------------------------------------------------------------------------------------
# command line


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from selfhelp_env.agents.train import add_env_arguments

    add_env_arguments(parser, pool="heldout")
    parser.add_argument("--train-pool", default="train",
                        help="scenario seeds the constant is tuned on and models must come from (default train)")
    parser.add_argument("--models", default=None, help="directory of models saved by selfhelp_env.agents.train")
    parser.add_argument("--reference", nargs="*", default=list(REFERENCES), choices=REFERENCES,
                        help="reference agents (random and oracle are required: they define the normalisation)")
    parser.add_argument("--constant", default=None,
                        help="the best constant's JSON (policies.save_constant); default: tune it on --train-pool "
                             "and save <out>/constant.json")
    parser.add_argument("--episodes", type=int, default=2, help="episodes per held-out scenario (reset seeds 0..E-1)")
    parser.add_argument("--random-runs", type=int, default=5, help="runs (policy seeds) of the random agent")
    parser.add_argument("--reps", type=int, default=2000, help="bootstrap replications")
    parser.add_argument("--seed", type=int, default=0, help="seed of the bootstrap")
    parser.add_argument("--out", default="results/agents/compare", help="directory for compare.json/.md and the plots")


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from selfhelp_env.agents.train import env_from_args
    from selfhelp_env.scenario import resolve_seeds

    # cheap checks first (no env import), then the env's own
    pools = {}
    for flag, spec in (("--pool", args.pool), ("--train-pool", args.train_pool)):
        try:
            pools[flag] = list(resolve_seeds(spec))
        except ValueError as exc:
            raise ValueError(f"{flag}: {exc}") from None
    heldout, train_pool = pools["--pool"], pools["--train-pool"]
    overlap = sorted(set(heldout) & set(train_pool))
    if overlap:
        raise ValueError(f"--pool and --train-pool overlap ({overlap}); held-out scenarios must be unseen")
    episodes = _config.check_int("--episodes", args.episodes, 1)
    n_random = _config.check_int("--random-runs", args.random_runs, 1)
    _config.check_int("--reps", args.reps, 100)
    _config.check_int("--seed", args.seed, 0)
    for need in ("random", "oracle"):
        if need not in args.reference:
            raise ValueError(f"--reference must include {need!r}: it defines the normalisation (0 = random, 1 = oracle)")
    env_id, kw = env_from_args(args)
    kw.pop("scenario_seeds")
    models = None
    if args.models is not None:
        models = Path(args.models)
        if not models.is_dir():
            raise ValueError(f"--models={args.models!r} is not a directory")
    out = _config.check_output_dir("--out", args.out)
    const_file = None
    if args.constant is not None:
        const_file = Path(args.constant)
        if not const_file.is_file():
            raise ValueError(f"--constant={args.constant!r} is not a file (a ConstantChoice JSON of policies.save_constant)")

    meta: dict[str, Any] = {}
    groups: dict[str, dict[str, Any]] = {}
    if models is not None:
        groups, meta["models"] = learnt_runs(models, kw, heldout)
    out.mkdir(parents=True, exist_ok=True)
    constant = None
    if "constant" in args.reference:
        from selfhelp_env.agents import policies

        if const_file is not None:
            constant = policies.load_constant(const_file)
            if sorted(set(heldout) & set(constant.train_seeds)):
                raise ValueError(f"--constant {const_file} was tuned on held-out scenarios")
        else:
            constant = policies.tune_constant(kw, train_pool, env_id=env_id, progress=True)
            policies.save_constant(constant, out / "constant.json")
        meta["constant"] = {"k": constant.k, "n": constant.n, "train_seeds": list(constant.train_seeds),
                            "source": str(const_file or out / "constant.json")}
    agents: dict[str, tuple[dict[str, Any], str]] = {}  # name -> (runs, action mode)
    for ref in args.reference:
        agents[ref] = (reference_runs(ref, n_random, constant), kw["action_mode"])
    from selfhelp_env.agents.train import MODES

    for algo, runs in groups.items():
        agents[algo] = (runs, MODES[algo])
    reset_seeds = list(range(episodes))
    bar = tqdm(total=sum(len(r) for r, _ in agents.values()) * len(heldout) * episodes, desc="evaluate", unit="episode")
    raw: dict[str, np.ndarray] = {}
    records: dict[str, list[Any]] = {}
    for name, (runs, mode) in agents.items():
        bar.set_postfix(agent=name)
        raw[name], records[name] = evaluate_runs(runs, {**kw, "action_mode": mode}, env_id, heldout, reset_seeds, bar)
    bar.close()
    scores, norm_info = normalise(raw)
    summary = rliable_summary(scores, paper="paper" if "paper" in scores else None,
                              constant="constant" if "constant" in scores else None, reps=args.reps, seed=args.seed)
    beh = {n: behaviour(r) for n, r in records.items()}
    for n in summary:
        summary[n]["raw_return_mean"] = float(raw[n].mean())
        summary[n]["behaviour"] = beh[n]
    result = {
        "env_id": env_id, "env_kwargs": kw, "heldout": list(heldout), "train_pool": train_pool,
        "reset_seeds": reset_seeds,
        "normalisation": {"zero": "random", "one": "oracle", **norm_info},
        "bootstrap": {"library": "rliable", "reps": args.reps, "seed": args.seed, "confidence": 0.95,
                      "aggregates": "StratifiedBootstrap over runs within tasks and over tasks (task_bootstrap=True)",
                      "prob_improvement": "StratifiedIndependentBootstrap over the runs of both agents"},
        "agents": summary, "raw_scores": {n: v.tolist() for n, v in raw.items()}, "meta": meta,
    }
    (out / "compare.json").write_text(json.dumps(result, indent=2) + "\n")
    header = (f"# Agents on held-out scenarios {heldout[0]}..{heldout[-1]} ({len(heldout)}) of `{kw['preset']}` "
              f"({env_id}), {episodes} episode(s) each\n\nNormalised return: 0 = random, 1 = oracle, per scenario. "
              "Intervals: 95 % stratified bootstrap (rliable).")
    md = markdown(summary, beh, header)
    (out / "compare.md").write_text(md)
    paths = plot_all(scores, summary, out)
    plot_behaviour(records, out / "behaviour.png")
    print(md)
    print("wrote " + ", ".join(str(p) for p in [out / "compare.json", out / "compare.md", *paths, out / "behaviour.png"]))
    return 0


def main(argv: list[str] | None = None) -> int:
    return script_main(__doc__, add_arguments, run, argv)


if __name__ == "__main__":
    sys.exit(main())
