"""``selfhelp compare``: agents on held-out scenarios or journeys, scored by the field's standard,
rliable (Agarwal et al., NeurIPS 2021). ``--env`` picks the environment (default: the current one,
``selfhelp_env.CURRENT_ENV``); the scoring is :mod:`selfhelp_env.agents.scores`'s.

    selfhelp compare --preset small --references WORK --models models/v3 --workers 2 --out results/agents/compare_v3
    selfhelp compare --env v2 --preset small --models models/v2 --episodes 5 --workers 2 --out results/agents/compare_v2_small
    selfhelp compare --env v1 --preset small --pool heldout --models models/small --out results/agents/compare

**The journey envs** (``--env v2`` or ``v3``, at the env's defaults unless options are given): the
held-out splits ``--splits`` (default ``heldout unseen``), each reported on its own, with the env's
references, normalised 0 = random, 1 = the privileged reference:
:mod:`selfhelp_env.agents.compare.journeys` (its docstring lists what ``compare.json`` holds). v2's
tuned references come from ``--constant``/``--schedule`` files or are tuned on ``--train-pool`` first;
v3's from the folder ``--references`` that ``python -m selfhelp_env.agents.leaderboard_v3 tune`` wrote.

**SamplingSet-v1** (``--env v1``, over the scenario pool ``--pool``). Agents: the reference agents
(``random``, ``paper``, the best ``constant`` tuned on the training pool, and the privileged
lookahead ``oracle``) and every model saved by :mod:`selfhelp_env.agents.train` in ``--models``
(one *run* per training seed). Every agent plays ``--episodes`` episodes (reset seeds ``0..E-1``)
on every held-out scenario; a *task* is a held-out scenario, a *run* a training seed (a policy
seed for ``random``; the deterministic reference agents have one run), and its score the mean
return over the episodes.

Scores are normalised per task, 0 = the random agent's mean return, 1 = the oracle's. Over the
(runs x tasks) score matrices the comparison reports, with 95 % bootstrap intervals from
rliable's ``get_interval_estimates`` (:mod:`selfhelp_env.agents.scores`):

- the IQM, mean and median of the normalised score, and the optimality gap (``gamma = 1``), with
  the stratified bootstrap resampling runs within tasks *and* the tasks (``task_bootstrap=True``):
  the question is how an agent does on new scenarios, and the reference agents have one run;
- the probability of improvement ``P(X > Y)`` of each agent over the paper policy and over the
  best constant (a bootstrap over the tasks, paired, and each agent's runs within them:
  :func:`~selfhelp_env.agents.scores.probability_of_improvement_interval`; the statistic is
  rliable's definition, vectorised: :func:`~selfhelp_env.agents.scores.probability_of_improvement`).

Writes ``compare.json`` (per agent ``iqm``, ``iqm_ci_low``, ``iqm_ci_high``, ``mean``...,
``optimality_gap``..., ``prob_improvement_vs_paper`` with ``..._ci_low``/``..._ci_high``,
``prob_improvement_vs_constant`` likewise, and what the agent does per cycle), ``compare.md``, and
the plots ``intervals.png`` (rliable's interval estimates), ``profiles.png`` (performance
profiles), ``improvement.png`` (probabilities of improvement) and ``behaviour.png`` (queries and
samples per cycle against the novelty of the section).

A model trained on another env than the compared one is refused before any episode.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from selfhelp_env import CURRENT_ENV, _config
from selfhelp_env._io import write_json_atomic, write_text_atomic
from selfhelp_env.agents import policies
from selfhelp_env.agents._cli import COMPARE_ENVS, add_env_arguments, check_constant_file, env_from_args, script_main
from selfhelp_env.agents.compare import journeys
from selfhelp_env.agents.evaluation import REFERENCES, behaviour, evaluate_runs, learnt_runs, reference_runs
from selfhelp_env.agents.plots import plot_all, plot_behaviour
from selfhelp_env.agents.scores import normalise, rliable_summary
from selfhelp_env.agents.train import MODES
from selfhelp_env.scenario import resolve_seeds


def markdown(summary: Mapping[str, Mapping[str, Any]], beh: Mapping[str, Mapping[str, Any]], header: str) -> str:
    """``compare.md``: ``header``, then one table row per agent (statistics with intervals, behaviour)."""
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


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_env_arguments(parser, pool="heldout", envs=COMPARE_ENVS, default_env=CURRENT_ENV)
    parser.add_argument("--train-pool", default="train",
                        help="scenario seeds the references are tuned on and models must come from (default train)")
    parser.add_argument("--models", default=None,
                        help="directory of models saved by selfhelp_env.agents.train (default: none, references only)")
    parser.add_argument("--episodes", type=int, default=None,
                        help=f"episodes per held-out scenario or journey (reset seeds 0..E-1; default v1 2; v2, v3 "
                             f"{journeys.MIN_EPISODES})")
    parser.add_argument("--random-runs", type=int, default=5, help="runs (policy seeds) of the random agent (default 5)")
    parser.add_argument("--reps", type=int, default=2000, help="bootstrap replications (default 2000)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the bootstrap (default 0)")
    parser.add_argument("--out", default="results/agents/compare",
                        help="directory for compare.json/.md and the plots (default results/agents/compare)")
    parser.add_argument("--constant", default=None,
                        help="v1: the best constant's JSON (policies.save_constant); v2: the best constant's "
                             "references.Tuned JSON (default: tune it on --train-pool and save <out>/constant.json, "
                             "v2 <out>/best_constant.json)")
    g = parser.add_argument_group("--env v1")
    g.add_argument("--reference", nargs="*", default=list(REFERENCES), choices=REFERENCES,
                   help="reference agents; random and oracle are required: they define the normalisation "
                        f"(default: {' '.join(REFERENCES)})")
    g = parser.add_argument_group("--env v2, v3")
    g.add_argument("--splits", nargs="+", default=None, metavar="SPLIT[=SEEDS]",
                   help="held-out splits, each reported on its own (default: heldout unseen); NAME=SEEDS takes some "
                        "seeds of a split, e.g. heldout=1000-1009")
    g.add_argument("--schedule", default=None,
                   help="v2: the best schedule's JSON (references.Tuned) (default: tune it on --train-pool and save "
                        "<out>/best_schedule.json)")
    g.add_argument("--references", default=None,
                   help="v3: the folder of tuned references written by python -m selfhelp_env.agents.leaderboard_v3 "
                        f"tune ({', '.join(journeys.REFERENCE_FILES_V3)}) (default: none; required for v3)")
    g.add_argument("--work", default=None,
                   help="folder of finished episodes, read back by a restart (default <out>/episodes)")
    g.add_argument("--workers", type=int, default=1, help="spawned processes playing episodes (default 1)")


def run(args: argparse.Namespace) -> int:
    """Compare on ``--env``: v1 over a scenario pool, v2 and v3 over held-out journeys."""
    return run_pool(args) if args.env == "v1" else run_journeys(args)


# ----------------------------------------------------------------------------------------------
# --env v1: a scenario pool


def run_pool(args: argparse.Namespace) -> int:
    """``selfhelp compare --env v1``: every agent on the held-out scenarios of ``--pool``."""
    for flag, value in (("--splits", args.splits), ("--schedule", args.schedule), ("--references", args.references),
                        ("--work", args.work)):
        if value is not None:
            raise ValueError(f"{flag} is for the journey envs (--env v2, v3); --env v1 compares over --pool")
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
    episodes = _config.check_int("--episodes", 2 if args.episodes is None else args.episodes, 1)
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
    const_file = None if args.constant is None else Path(args.constant)
    constant = None if const_file is None else check_constant_file("--constant", const_file, heldout, kw, env_id)

    meta: dict[str, Any] = {}
    groups: dict[str, dict[str, Any]] = {}
    if models is not None:
        groups, meta["models"] = learnt_runs(models, kw, heldout)
    out.mkdir(parents=True, exist_ok=True)
    if "constant" in args.reference:
        if constant is None:
            constant = policies.tune_constant(kw, train_pool, env_id=env_id, progress=True)
            policies.save_constant(constant, out / "constant.json")
        meta["constant"] = {"k": constant.k, "n": constant.n, "train_seeds": list(constant.train_seeds),
                            "source": str(const_file or out / "constant.json")}
    agents: dict[str, tuple[dict[str, Any], str]] = {}  # name -> (runs, action mode)
    for ref in args.reference:
        agents[ref] = (reference_runs(ref, n_random, constant), kw["action_mode"])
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
                      "prob_improvement": "bootstrap over the tasks (paired) and the runs of each agent within them"},
        "agents": summary, "raw_scores": {n: v.tolist() for n, v in raw.items()}, "meta": meta,
    }
    write_json_atomic(out / "compare.json", result)
    header = (f"# Agents on held-out scenarios {heldout[0]}..{heldout[-1]} ({len(heldout)}) of `{kw['preset']}` "
              f"({env_id}), {episodes} episode(s) each\n\nNormalised return: 0 = random, 1 = oracle, per scenario. "
              "Intervals: 95 % stratified bootstrap (rliable).")
    md = markdown(summary, beh, header)
    write_text_atomic(out / "compare.md", md)
    paths = plot_all(scores, summary, out)
    plot_behaviour(records, out / "behaviour.png")
    print(md)
    print("wrote " + ", ".join(str(p) for p in [out / "compare.json", out / "compare.md", *paths, out / "behaviour.png"]))
    return 0


# ----------------------------------------------------------------------------------------------
# --env v2, v3: held-out journeys (selfhelp_env.agents.compare.journeys)


def _load_tuned(flag: str, path: str, kind: str) -> Any:
    from selfhelp_env.agents.references import Tuned

    try:
        tuned = Tuned.load(path)
    except (OSError, ValueError, TypeError, KeyError) as exc:
        raise ValueError(f"{flag}={path!r} is not a Tuned {kind} JSON (references.Tuned.save): {exc}") from None
    if tuned.kind != kind:
        raise ValueError(f"{flag}={path!r} holds a {tuned.kind!r}, not a {kind!r}")
    return tuned


def check_journey_args(args: argparse.Namespace) -> dict[str, Any]:
    """Every argument of ``selfhelp compare --env v2|v3``, checked before any work."""
    from selfhelp_env.agents.train import check_training_pool

    if args.pool != "heldout":
        raise ValueError(f"--pool is v1's; with --env {args.env} name the held-out journeys with --splits")
    if list(args.reference) != list(REFERENCES):
        raise ValueError(f"--reference is v1's; --env {args.env} plays every reference of the env")
    splits = journeys.resolve_splits(args.splits or journeys.DEFAULT_SPLITS)
    try:
        train_pool = list(check_training_pool(args.train_pool))
    except ValueError as exc:
        raise ValueError(f"--train-pool: {exc}") from None
    c: dict[str, Any] = {"splits": splits, "train_pool": train_pool,
         "episodes": _config.check_int("--episodes", journeys.MIN_EPISODES if args.episodes is None else args.episodes, 1),
         "random_runs": _config.check_int("--random-runs", args.random_runs, 1),
         "reps": _config.check_int("--reps", args.reps, 100), "seed": _config.check_int("--seed", args.seed, 0),
         "workers": _config.check_int("--workers", args.workers, 1)}
    _, kw = env_from_args(args)
    kw.pop("scenario_seeds")
    c["env_kwargs"] = kw
    if args.models is not None and not Path(args.models).is_dir():
        raise ValueError(f"--models={args.models!r} is not a directory")
    if args.env == "v3":
        for flag, value in (("--constant", args.constant), ("--schedule", args.schedule)):
            if value is not None:
                raise ValueError(f"{flag} is v2's; --env v3 reads its tuned references from --references")
        if args.references is None:
            raise ValueError("--references: --env v3 needs the folder of its tuned references (python -m "
                             "selfhelp_env.agents.leaderboard_v3 tune --work FOLDER)")
        c["tuned"] = journeys.load_references_v3(args.references)
    elif args.references is not None:
        raise ValueError("--references is v3's; --env v2 takes --constant and --schedule")
    else:
        c["constant"] = None if args.constant is None else _load_tuned("--constant", args.constant, "constant")
        c["schedule"] = None if args.schedule is None else _load_tuned("--schedule", args.schedule, "schedule")
    c["out"] = _config.check_output_dir("--out", args.out)
    c["work"] = c["out"] / "episodes" if args.work is None else _config.check_output_dir("--work", args.work)
    return c


def run_journeys(args: argparse.Namespace) -> int:
    """``selfhelp compare --env v2|v3``: v2 tunes the references not given on the training journeys;
    then every agent plays the held-out splits."""
    from selfhelp_env.agents import references

    c = check_journey_args(args)
    out, kw = c["out"], c["env_kwargs"]
    options = dict(models_dir=args.models, episodes=c["episodes"], random_runs=c["random_runs"], reps=c["reps"],
                   seed=c["seed"], work_dir=c["work"], workers=c["workers"], progress=True)
    out.mkdir(parents=True, exist_ok=True)
    if args.env == "v3":
        result = journeys.compare_v3(kw, c["splits"], c["tuned"], **options)
    else:
        constant, schedule = c["constant"], c["schedule"]
        if constant is None:
            constant = references.tune_constant(kw, c["train_pool"], progress=True)
            constant.save(out / "best_constant.json")
        if schedule is None:
            schedule = references.tune_schedule(kw, c["train_pool"], start=constant.actions[0], progress=True)
            schedule.save(out / "best_schedule.json")
        result = journeys.run_comparison(kw, c["splits"], constant, schedule, **options)
    result["arguments"] = {k: v for k, v in sorted(vars(args).items()) if not callable(v)}
    md, paths = journeys.write_outputs(result, out)
    print(md)
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0


def main(argv: list[str] | None = None) -> int:
    return script_main(__doc__, add_arguments, run, argv)
