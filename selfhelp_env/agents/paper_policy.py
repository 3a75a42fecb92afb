"""The paper's fixed policy (Algorithm 1, Sec. VI): query the ``k`` most novel images of each
section and draw ``n`` retrieval samples for each (``k = 25``, ``n = 50``; the preset's values).

As a command (``selfhelp baseline`` or ``python -m agents.paper_policy``) it runs the policy in
``SelfHelp/SamplingSet-v0`` and prints, per cycle, the queries, the images added, the
sampling-set size and the loop-closure metrics; ``--out DIR`` writes ``baseline.json`` and
``baseline_pr.png`` (precision-recall after each cycle, as the paper's Fig. 8).
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from selfhelp_env.agents._cli import script_main

log = logging.getLogger(__name__)


class PaperPolicy:
    """Always the same action: the ``k`` most novel candidates, ``n`` samples each.

    Args:
        env: the environment (or a wrapper); its action mode and sizes fix the action.
        k, n: override the preset's values (``None``: the preset's ``k_novel`` and ``n_samples``).
    """

    name = "paper"

    def __init__(self, env: gym.Env, k: int | None = None, n: int | None = None) -> None:
        self.action = env.unwrapped.paper_action(k, n)

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        return self.action.copy(), state


def add_env_arguments(parser: argparse.ArgumentParser, preset: str = "small") -> None:
    """Environment options shared by the agent commands."""
    g = parser.add_argument_group("environment")
    g.add_argument("--preset", default=preset, choices=("paper", "small", "tiny"))
    g.add_argument("--action-mode", default="counts", choices=("counts", "select"))
    g.add_argument("--reward", default="max_precision", choices=("max_precision", "average_precision", "recall_at_100"))
    g.add_argument("--sample-cost", type=float, default=0.0, help="reward cost per image added (default 0)")
    g.add_argument("--budget", type=int, default=None, help="maximum sampling-set size (default: none)")
    g.add_argument("--n-cycles", type=int, default=None, help="cycles per episode (default: the preset's)")
    g.add_argument("--source", default="scenario", choices=("scenario", "synthetic"),
                   help="'scenario' (simulated worlds, cached) or 'synthetic' arrays (smoke runs)")
    g.add_argument("--cache-dir", default=None, help="artefact cache (default: $SELFHELP_CACHE or the user cache)")


def env_kwargs_from_args(args: argparse.Namespace) -> dict[str, Any]:
    return dict(
        preset=args.preset, action_mode=args.action_mode, reward=args.reward, sample_cost=args.sample_cost,
        budget=args.budget, n_cycles=args.n_cycles, source=args.source, cache_dir=args.cache_dir,
    )


def prebuild(env_kwargs: dict[str, Any], scenario_seeds: list[int]) -> None:
    """Load or build each scenario once with a progress bar (the env then finds it in memory)."""
    from selfhelp_env.envs._backend import get_backend

    for s in scenario_seeds:
        print(f"scenario {env_kwargs['source']}/{env_kwargs['preset']} seed {s}: loading (building on a cold cache)",
              file=sys.stderr, flush=True)
        get_backend(env_kwargs["source"], env_kwargs["preset"], int(s), env_kwargs.get("cache_dir"), progress=True)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_env_arguments(parser)
    parser.add_argument("--scenario-seed", type=int, default=0)
    parser.add_argument("--episodes", type=int, default=1, help="episodes (reset seeds 0..E-1)")
    parser.add_argument("--k", type=int, default=None, help="most novel images per cycle (default: the preset's)")
    parser.add_argument("--n", type=int, default=None, help="samples per image (default: the preset's)")
    parser.add_argument("--out", default=None, help="directory for baseline.json and baseline_pr.png")


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from selfhelp_env.agents.rollout import make_env

    kw = env_kwargs_from_args(args)
    if args.episodes < 1:
        raise ValueError(f"--episodes={args.episodes} must be >= 1")
    prebuild(kw, [args.scenario_seed])
    env = make_env(**kw, scenario_seed=args.scenario_seed)
    u = env.unwrapped
    policy = PaperPolicy(env, args.k, args.n)
    episodes = []
    curves = []
    bar = tqdm(total=args.episodes * u.n_cycles, desc="paper policy", unit="cycle")
    for ep in range(args.episodes):
        obs, info = env.reset(seed=ep)
        rows = [dict(cycle=0, n_queries=0, n_added=0, **_scalars(info))]
        if ep == 0:
            curves.append(("initial", u.metrics.recall.copy(), u.metrics.precision.copy()))
        ret, done = 0.0, False
        while not done:
            obs, r, term, trunc, info = env.step(policy.predict(obs)[0])
            ret += r
            done = term or trunc
            rows.append(dict(cycle=info["cycle"], n_queries=info["n_queries"], n_added=info["n_added"],
                             reward=r, **_scalars(info)))
            if ep == 0:
                curves.append((f"cycle {info['cycle']}", u.metrics.recall.copy(), u.metrics.precision.copy()))
            bar.update(1)
        episodes.append({"reset_seed": ep, "return": ret, "cycles": rows})
    bar.close()
    print(f"\npaper policy on {u.backend.label}: k={policy.action.tolist()} (action), reward={u.reward_name}")
    print("| cycle | queries | added | SS size | max precision | average precision | recall@100 |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for row in episodes[0]["cycles"]:
        print(f"| {row['cycle']} | {row['n_queries']} | {row['n_added']} | {row['sampling_set_size']} | "
              f"{row['max_precision']:.3f} | {row['average_precision']:.3f} | {row['recall_at_100']:.3f} |")
    rets = np.array([e["return"] for e in episodes])
    print(f"\nreturn over {len(rets)} episode(s): {rets.mean():.4f} ± {rets.std():.4f}")
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "baseline.json").write_text(json.dumps(
            {"env": kw, "scenario_seed": args.scenario_seed, "action": policy.action.tolist(), "episodes": episodes},
            indent=2) + "\n")
        _plot_pr(curves, out / "baseline_pr.png", f"paper policy, {u.backend.label}")
        print(f"wrote {out / 'baseline.json'} and {out / 'baseline_pr.png'}")
    env.close()
    return 0


def _scalars(info: dict[str, Any]) -> dict[str, Any]:
    return {k: info[k] for k in ("max_precision", "average_precision", "recall_at_100", "sampling_set_size")}


def _plot_pr(curves, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    cmap = plt.get_cmap("viridis")
    n = max(1, len(curves) - 1)
    for i, (lab, rec, prec) in enumerate(curves):
        ax.step(rec, prec, where="post", color=cmap(i / n), lw=1.3, label=lab)
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.02)
    ax.set_xlabel("recall")
    ax.set_ylabel("precision")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    return script_main(__doc__, add_arguments, run, argv)


if __name__ == "__main__":
    sys.exit(main())
