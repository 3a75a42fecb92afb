"""Compare agents on held-out scenario seeds: the paper's policy, a random policy and learnt
stable-baselines3 agents (PPO, A2C, MaskablePPO).

    python -m agents.compare --preset small --train-timesteps 4000 --heldout-seeds 100 101 --out results/compare
    selfhelp compare --preset small --models models/small --out results/compare

Learnt agents come from ``--models DIR`` (files written by :mod:`selfhelp_env.agents.train`) and/or are trained
here first (``--train-timesteps N`` on ``--train-seeds``). Each agent runs ``--episodes`` episodes
(reset seeds ``0..E-1``) on every held-out scenario seed; the same reset seed gives every agent the
same initial sampling set, so differences are paired. Writes ``compare.md`` (the table),
``compare.json`` (every episode) and ``compare.png`` (metric and sampling-set size per cycle,
return per agent).
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path
from typing import Any

import numpy as np

from selfhelp_env.agents._cli import script_main

log = logging.getLogger(__name__)


FIXED = ("paper", "random", "tuned")


def _fixed_agents(names: list[str], seed: int, env_kwargs: dict[str, Any], train_seeds: list[int],
                  meta: dict[str, Any]) -> dict[str, Any]:
    from selfhelp_env.agents.paper_policy import PaperPolicy
    from selfhelp_env.agents.random_policy import RandomPolicy

    out: dict[str, Any] = {}
    for n in names:
        if n == "paper":
            out[n] = lambda env: PaperPolicy(env)
        elif n == "random":
            out[n] = lambda env, s=seed: RandomPolicy(env, seed=s)
        elif n == "tuned":
            from selfhelp_env.agents.tuned_policy import tune_constant

            k, ns, table = tune_constant(env_kwargs, train_seeds)
            meta["tuned"] = {"k": k, "n": ns, "train_seeds": list(train_seeds),
                             "grid_return": {f"{a},{b}": v for (a, b), v in table.items()}}
            out[f"tuned(k={k},n={ns})"] = lambda env, k=k, ns=ns: PaperPolicy(env, k, ns)
        else:
            raise ValueError(f"fixed agent {n!r} is not known; allowed: {', '.join(FIXED)}")
    return out


def _learnt_agent(model: Any, algo: str):
    from selfhelp_env.agents.rollout import MaskedModel

    return (lambda env: MaskedModel(model)) if algo == "maskable_ppo" else (lambda env: model)


def summarise(records: list[Any]) -> dict[str, float]:
    """Mean and spread (standard deviation over episodes) of return, final metric and SS size."""
    ret = np.array([r.episode_return for r in records])
    fin = np.array([r.final_metric for r in records])
    size = np.array([r.final_size for r in records], dtype=float)
    return {
        "episodes": len(records),
        "return_mean": float(ret.mean()), "return_std": float(ret.std()),
        "final_metric_mean": float(fin.mean()), "final_metric_std": float(fin.std()),
        "size_mean": float(size.mean()), "size_std": float(size.std()),
        "added_per_cycle": float(np.mean([np.mean(r.n_added) for r in records])),
        "queries_per_cycle": float(np.mean([np.mean(r.n_queries) for r in records])),
        "samples_per_query": float(np.mean([np.mean(r.n_samples) for r in records])),
    }


def paired_vs(records: list[Any], reference: list[Any]) -> dict[str, float]:
    """Return difference to ``reference`` over matching (scenario seed, reset seed) episodes."""
    ref = {(r.scenario_seed, r.reset_seed): r.episode_return for r in reference}
    d = np.array([r.episode_return - ref[(r.scenario_seed, r.reset_seed)] for r in records
                  if (r.scenario_seed, r.reset_seed) in ref])
    if d.size == 0:
        return {"diff_mean": float("nan"), "diff_se": float("nan"), "wins": 0, "n": 0}
    se = float(d.std(ddof=1) / np.sqrt(d.size)) if d.size > 1 else float("nan")
    return {"diff_mean": float(d.mean()), "diff_se": se, "wins": int((d > 1e-12).sum()),
            "ties": int((np.abs(d) <= 1e-12).sum()), "n": int(d.size)}


def markdown_table(summary: dict[str, dict[str, float]], paired: dict[str, dict[str, float]], metric: str) -> str:
    lines = [
        f"| agent | episodes | return (mean ± sd) | final {metric} (mean ± sd) | final SS size (mean ± sd) "
        "| queries/cycle | samples/query | return − paper (mean ± se, wins/n) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, s in summary.items():
        p = paired.get(name)
        ptxt = "—" if p is None or name == "paper" else (
            f"{p['diff_mean']:+.4f} ± {p['diff_se']:.4f} ({p['wins']}/{p['n']})")
        lines.append(
            f"| {name} | {s['episodes']} | {s['return_mean']:.4f} ± {s['return_std']:.4f} "
            f"| {s['final_metric_mean']:.4f} ± {s['final_metric_std']:.4f} "
            f"| {s['size_mean']:.1f} ± {s['size_std']:.1f} | {s['queries_per_cycle']:.1f} "
            f"| {s['samples_per_query']:.1f} | {ptxt} |"
        )
    return "\n".join(lines) + "\n"


def plot(records_by_agent: dict[str, list[Any]], metric: str, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    names = list(records_by_agent)
    for i, name in enumerate(names):
        recs = records_by_agent[name]
        m = np.array([r.metric for r in recs])
        s = np.array([r.sampling_set_size for r in recs], dtype=float)
        x = np.arange(m.shape[1])
        for ax, arr in ((axes[0], m), (axes[1], s)):
            mu, sd = arr.mean(0), arr.std(0)
            ax.plot(x, mu, "o-", ms=3, color=f"C{i}", label=name)
            ax.fill_between(x, mu - sd, mu + sd, color=f"C{i}", alpha=0.15)
    axes[0].set_ylabel(metric)
    axes[1].set_ylabel("sampling-set size")
    for ax in axes[:2]:
        ax.set_xlabel("improvement cycle (0 = one random image)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    rets = [np.array([r.episode_return for r in records_by_agent[n]]) for n in names]
    axes[2].bar(range(len(names)), [r.mean() for r in rets], yerr=[r.std() for r in rets],
                color=[f"C{i}" for i in range(len(names))], capsize=4)
    axes[2].set_xticks(range(len(names)), names, rotation=20)
    axes[2].set_ylabel("episode return (mean ± sd)")
    axes[2].grid(alpha=0.3, axis="y")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from selfhelp_env.agents.paper_policy import add_env_arguments
    from selfhelp_env.agents.train import ALGOS

    add_env_arguments(parser)
    parser.add_argument("--heldout-seeds", type=int, nargs="+", default=[100, 101], help="evaluation scenario seeds")
    parser.add_argument("--episodes", type=int, default=3, help="episodes per held-out seed (reset seeds 0..E-1)")
    parser.add_argument("--fixed", nargs="*", default=["paper", "random", "tuned"], choices=FIXED,
                        help="fixed agents: paper, random, tuned (best constant (k, n) on the training seeds)")
    parser.add_argument("--models", default=None, help="directory of models saved by agents.train (<algo>_<mode>.zip)")
    parser.add_argument("--train", nargs="*", default=["ppo", "a2c"], choices=ALGOS,
                        help="algorithms to train first when --train-timesteps > 0")
    parser.add_argument("--train-timesteps", type=int, default=0, help="train --train agents first (0: only load)")
    parser.add_argument("--train-seeds", type=int, nargs="+", default=[0], help="training scenario seeds")
    parser.add_argument("--n-envs", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="results/compare", help="directory for compare.md/.json/.png")
    from selfhelp_env.agents.train import add_hp_argument

    add_hp_argument(parser)


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from selfhelp_env.agents.paper_policy import env_kwargs_from_args, prebuild
    from selfhelp_env.agents.rollout import evaluate

    kw = env_kwargs_from_args(args)
    overlap = sorted(set(args.heldout_seeds) & set(args.train_seeds))
    if overlap and args.train_timesteps > 0:
        raise ValueError(f"--heldout-seeds and --train-seeds overlap ({overlap}); held-out seeds must be unseen")
    if args.episodes < 1:
        raise ValueError(f"--episodes={args.episodes} must be >= 1")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    meta: dict[str, Any] = {}
    if "tuned" in args.fixed:
        prebuild(kw, args.train_seeds)
    agents = _fixed_agents(list(args.fixed), args.seed, kw, list(args.train_seeds), meta)
    if args.train_timesteps > 0 and args.train:
        from selfhelp_env.agents.train import train

        prebuild(kw, args.train_seeds)
        for algo in args.train:
            from selfhelp_env.agents.train import parse_hp

            model, m = train(algo, kw, args.train_timesteps, args.train_seeds, args.n_envs, "subproc", args.seed,
                             out / "models", hyperparams=parse_hp(args.hp))
            agents[algo] = _learnt_agent(model, algo)
            meta[algo] = {k: v for k, v in m.items() if k != "train_returns"}
    if args.models:
        from selfhelp_env.agents.train import load_model

        for p in sorted(Path(args.models).glob("*.zip")):
            model, m = load_model(p)
            if m["env_kwargs"].get("action_mode") != kw["action_mode"] or m["env_kwargs"].get("preset") != kw["preset"]:
                log.warning("skipping %s: trained for %s", p, m["env_kwargs"])
                continue
            overlap = sorted(set(args.heldout_seeds) & set(m["train_seeds"]))
            if overlap:
                raise ValueError(f"{p} was trained on held-out seeds {overlap}")
            name = p.stem.rsplit("_", 1)[0]
            agents[name] = _learnt_agent(model, m["algo"])
            meta[name] = {k: v for k, v in m.items() if k != "train_returns"}
    if not agents:
        raise ValueError("no agents to compare (give --fixed, --models or --train-timesteps)")
    prebuild(kw, args.heldout_seeds)
    reset_seeds = list(range(args.episodes))
    records: dict[str, list[Any]] = {}
    bar = tqdm(total=len(agents) * len(args.heldout_seeds) * len(reset_seeds), desc="evaluate", unit="episode")
    for name, make in agents.items():
        bar.set_postfix(agent=name)
        records[name] = evaluate(name, make, kw, list(args.heldout_seeds), reset_seeds, progress=bar)
    bar.close()
    summary = {n: summarise(r) for n, r in records.items()}
    paired = {n: paired_vs(r, records["paper"]) for n, r in records.items()} if "paper" in records else {}
    tuned = next((n for n in records if n.startswith("tuned")), None)
    paired_tuned = ({n: paired_vs(r, records[tuned]) for n, r in records.items() if n in meta and n != "tuned"}
                    if tuned else {})
    table = markdown_table(summary, paired, args.reward)
    header = (
        f"# Agents on held-out scenario seeds {args.heldout_seeds} ({kw['source']}/{kw['preset']}, "
        f"action_mode={kw['action_mode']}, reward={kw['reward']}, sample_cost={kw['sample_cost']}, "
        f"budget={kw['budget']})\n\n{args.episodes} episode(s) per seed; spread = standard deviation over "
        "episodes; the last column is the paired return difference to the paper policy (same scenario "
        "and reset seed), with its standard error and how many episodes the agent did strictly better.\n\n"
    )
    verdict = _verdict(paired, "the paper policy")
    if paired_tuned:
        verdict += "\n" + _verdict(paired_tuned, f"the tuned constant {tuned}", learnt_only=True)
    (out / "compare.md").write_text(header + table + "\n" + verdict + "\n")
    (out / "compare.json").write_text(json.dumps(
        {"env": kw, "heldout_seeds": args.heldout_seeds, "reset_seeds": reset_seeds, "summary": summary,
         "paired_vs_paper": paired, "paired_vs_tuned": paired_tuned, "models": meta,
         "episodes": {n: [r.to_dict() for r in rs] for n, rs in records.items()}}, indent=2) + "\n")
    plot(records, args.reward, out / "compare.png", f"{kw['source']}/{kw['preset']} held-out seeds {args.heldout_seeds}")
    print(table)
    print(verdict)
    print(f"wrote {out / 'compare.md'}, {out / 'compare.json'}, {out / 'compare.png'}")
    return 0


def _verdict(paired: dict[str, dict[str, float]], ref: str, learnt_only: bool = False) -> str:
    if not paired:
        return f"No reference ({ref}) in this comparison."
    lines = []
    for n, p in paired.items():
        if n == "paper" or p["n"] == 0 or (learnt_only and (n == "random" or n.startswith("tuned"))):
            continue
        tie = abs(p["diff_mean"]) <= 1e-9
        se = 0.0 if np.isnan(p["diff_se"]) else p["diff_se"]
        better = not tie and p["diff_mean"] > 2 * se
        worse = not tie and -p["diff_mean"] > 2 * se
        word = ("ties with" if tie else "beats" if better else "is worse than" if worse
                else "is not distinguishable from")
        lines.append(f"- {n} {word} {ref} on held-out seeds (paired return difference "
                     f"{p['diff_mean']:+.4f} ± {p['diff_se']:.4f} se, better in {p['wins']}/{p['n']} episodes).")
    return "\n".join(lines) if lines else f"No agent to compare with {ref}."


def main(argv: list[str] | None = None) -> int:
    return script_main(__doc__, add_arguments, run, argv)


if __name__ == "__main__":
    sys.exit(main())
