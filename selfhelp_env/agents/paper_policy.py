"""``selfhelp baseline``: run the paper's fixed policy (Algorithm 1, Sec. VI: the ``k`` most novel
images of each section, ``n`` retrieval samples each; the preset's ``k = 25``, ``n = 50``) in a
SamplingSet environment and print, per cycle, the queries, the images added, the sampling-set size
and the loop-closure metrics; ``--out DIR`` writes ``baseline.json`` and ``baseline_pr.png``
(precision-recall after each cycle, as the paper's Fig. 8).

Every argument, the output folder and the cache folder are checked before any scenario is loaded
or built (a bad one exits with status 2 and a one-line message). The policy is
:class:`selfhelp_env.agents.policies.PaperPolicy`; the environment options are those of every
agent command (:func:`selfhelp_env.agents._cli.add_env_arguments`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from selfhelp_env import _config
from selfhelp_env._io import save_figure, write_json_atomic
from selfhelp_env.agents._cli import (
    add_env_arguments,
    check_env_args,
    env_id_from_args,
    env_kwargs_from_args,
    prebuild,
    script_main,
)
from selfhelp_env.agents.policies import PaperPolicy
from selfhelp_env.agents.rollout import make_env
from selfhelp_env.envs import pr_curve


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_env_arguments(parser)
    parser.add_argument("--scenario-seed", type=int, default=0, help="the scenario played (default 0)")
    parser.add_argument("--episodes", type=int, default=1, help="episodes (reset seeds 0..E-1) (default 1)")
    parser.add_argument("--k", type=int, default=None, help="most novel images per cycle (default: the preset's)")
    parser.add_argument("--n", type=int, default=None, help="samples per image (default: the preset's)")
    parser.add_argument("--out", default=None, help="directory for baseline.json and baseline_pr.png (default: none, print only)")


def check_args(args: argparse.Namespace) -> dict[str, Any]:
    """Every argument of ``selfhelp baseline``, checked before any work."""
    sizes = check_env_args(args)
    _config.check_int("--scenario-seed", args.scenario_seed, 0)
    _config.check_int("--episodes", args.episodes, 1)
    if args.k is not None:
        _config.check_int("--k", args.k, 0, sizes["max_queries"])
    if args.n is not None:
        _config.check_int("--n", args.n, 0, sizes["max_samples"])
    if args.out is not None:
        _config.check_output_dir("--out", args.out)
    return sizes


def run(args: argparse.Namespace) -> int:
    check_args(args)
    env_id = env_id_from_args(args)
    v1 = env_id.endswith("-v1")
    kw = env_kwargs_from_args(args)
    prebuild(kw, [args.scenario_seed])
    env = make_env(env_id, **kw, **({"scenario_seeds": [args.scenario_seed]} if v1 else {"scenario_seed": args.scenario_seed}))
    u: Any = env.unwrapped  # a SelfHelp env (each version has its own attributes)
    tolerant = u.reward_name.startswith("tolerant_")
    policy = PaperPolicy(env, args.k, args.n)
    cols: tuple[str, ...] = ("tolerant_average_precision", "average_precision", "max_precision", "recall_at_100")
    episodes: list[dict[str, Any]] = []
    curves: list[Any] = []
    bar = tqdm(total=args.episodes * u.n_cycles, desc="paper policy", unit="cycle")
    for ep in range(args.episodes):
        obs, info = env.reset(seed=ep)
        cols = tuple(c for c in cols if c in info)
        rows = [dict(cycle=0, n_queries=0, n_added=0, **_scalars(info, cols))]
        if ep == 0:
            curves.append(("initial", *pr_curve(u.metrics, tolerant)))
        ret, done = 0.0, False
        while not done:
            obs, r, term, trunc, info = env.step(policy.predict(obs)[0])
            ret += float(r)
            done = term or trunc
            rows.append(dict(cycle=info["cycle"], n_queries=info["n_queries"], n_added=info["n_added"],
                             n_removed=len(info["removed"]), reward=r, **_scalars(info, cols)))
            if ep == 0:
                curves.append((f"cycle {info['cycle']}", *pr_curve(u.metrics, tolerant)))
            bar.update(1)
        episodes.append({"reset_seed": ep, "return": ret, "cycles": rows})
    bar.close()
    budget = getattr(u, "budget", None)
    print(f"\npaper policy on {u.backend.label} ({env_id}): action {policy.action.tolist()}, reward={u.reward_name}, "
          f"budget={budget}, sample_cost={u.sample_cost:.3g}")
    print("| cycle | queries | added | SS size | " + " | ".join(cols) + " |")
    print("| --- " * (4 + len(cols)) + "|")
    for row in episodes[0]["cycles"]:
        print(f"| {row['cycle']} | {row['n_queries']} | {row['n_added']} | {row['sampling_set_size']} | "
              + " | ".join(f"{row[c]:.3f}" for c in cols) + " |")
    rets = np.array([e["return"] for e in episodes])
    print(f"\nreturn over {len(rets)} episode(s): {rets.mean():.4f} ± {rets.std():.4f}")
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        write_json_atomic(out / "baseline.json",
                          {"env_id": env_id, "env": kw, "scenario_seed": args.scenario_seed,
                           "action": policy.action.tolist(), "sample_cost": u.sample_cost, "budget": budget,
                           "episodes": episodes}, default=str)
        _plot_pr(curves, out / "baseline_pr.png",
                 f"paper policy, {u.backend.label} ({'tolerant' if tolerant else 'strict'} ground truth)")
        print(f"wrote {out / 'baseline.json'} and {out / 'baseline_pr.png'}")
    env.close()
    return 0


def _scalars(info: dict[str, Any], cols: tuple[str, ...]) -> dict[str, Any]:
    out = {k: float(info[k]) for k in cols}
    out["sampling_set_size"] = int(info["sampling_set_size"])
    return out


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
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    return script_main(__doc__, add_arguments, run, argv)


if __name__ == "__main__":
    sys.exit(main())
