"""``selfhelp baseline``: run the paper's fixed policy (Algorithm 1, Sec. VI: the ``k`` most novel
images of each section, ``n`` retrieval samples each; the preset's ``k = 25``, ``n = 50``) in a
SamplingSet environment and print, per cycle, the queries, the images added, the sampling-set size
and the loop-closure metrics; ``--out DIR`` writes ``baseline.json`` and ``baseline_pr.png``
(precision-recall after each cycle, as the paper's Fig. 8).

Every argument, the output folder and the cache folder are checked before any scenario is loaded
or built (a bad one exits with status 2 and a one-line message).

The policy classes live in :mod:`selfhelp_env.agents.policies`; :class:`PaperPolicy` is
re-exported here. :func:`add_env_arguments`, :func:`env_kwargs_from_args`,
:func:`check_env_args` and :func:`prebuild` are shared by the agent commands.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path
from typing import Any

import numpy as np

from selfhelp_env import _config
from selfhelp_env.agents._cli import script_main
from selfhelp_env.agents.policies import PaperPolicy

log = logging.getLogger(__name__)

__all__ = ["PaperPolicy", "add_env_arguments", "env_kwargs_from_args", "env_id_from_args", "check_env_args",
           "prebuild", "main"]

ENV_IDS = {"v0": "SelfHelp/SamplingSet-v0", "v1": "SelfHelp/SamplingSet-v1"}


def _budget(text: str) -> int | str | None:
    """``--budget``: an integer >= 1, ``none`` (unbounded) or ``preset`` (the env's default)."""
    t = text.strip().lower()
    if t in ("none", "preset"):
        return None if t == "none" else "preset"
    try:
        return int(t)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--budget={text!r}: give an integer >= 1, 'none' or 'preset'") from None


def add_env_arguments(parser: argparse.ArgumentParser, preset: str = "small") -> None:
    """Environment options shared by the agent commands (``None`` = the env's own default)."""
    from selfhelp_env.envs._metrics import FRACTION_KEYS

    g = parser.add_argument_group("environment")
    g.add_argument("--env", default="v1", choices=tuple(ENV_IDS), help="SamplingSet version (default v1)")
    g.add_argument("--preset", default=preset, choices=("paper", "small", "tiny"))
    g.add_argument("--action-mode", default="counts", choices=("counts", "select"))
    g.add_argument("--reward", default=None, choices=FRACTION_KEYS,
                   help="metric whose gain is rewarded (default: v1 tolerant_average_precision, v0 max_precision)")
    g.add_argument("--sample-cost", type=float, default=None,
                   help="reward cost per image added (default: v1 0.02 / budget, v0 0)")
    g.add_argument("--budget", type=_budget, default="preset",
                   help="maximum sampling-set size: an integer, 'none' or 'preset' (default: v1's preset budget; v0 none)")
    g.add_argument("--n-cycles", type=int, default=None, help="cycles per episode (default: the preset's)")
    g.add_argument("--source", default="scenario", choices=("scenario", "synthetic"),
                   help="'scenario' (simulated worlds, cached) or 'synthetic' arrays (smoke runs)")
    g.add_argument("--cache-dir", default=None, help="artefact cache (default: $SELFHELP_CACHE or the user cache)")


def env_id_from_args(args: argparse.Namespace) -> str:
    return ENV_IDS[getattr(args, "env", "v0")]


def env_kwargs_from_args(args: argparse.Namespace) -> dict[str, Any]:
    """Keyword arguments of the env (those left at ``None`` take the env's default)."""
    v1 = env_id_from_args(args).endswith("-v1")
    kw: dict[str, Any] = dict(preset=args.preset, action_mode=args.action_mode, source=args.source,
                              cache_dir=args.cache_dir)
    if args.reward is not None:
        kw["reward"] = args.reward
    elif not v1:
        kw["reward"] = "max_precision"
    if args.sample_cost is not None:
        kw["sample_cost"] = args.sample_cost
    elif not v1:
        kw["sample_cost"] = 0.0
    if args.budget != "preset":
        kw["budget"] = args.budget
    elif not v1:
        kw["budget"] = None
    if args.n_cycles is not None:
        kw["n_cycles"] = args.n_cycles
    return kw


def check_env_args(args: argparse.Namespace) -> dict[str, Any]:
    """Validate the environment options and ``--cache-dir`` before any work (v1's argument rules,
    which v0 shares). Returns the env's resolved sizes (see ``SamplingSetV1Env.check_arguments``)."""
    from selfhelp_env.envs.sampling_set_v1 import SamplingSetV1Env

    kw = env_kwargs_from_args(args)
    if args.source == "scenario":
        _config.check_cache_dir("--cache-dir", args.cache_dir)
    if not env_id_from_args(args).endswith("-v1"):
        from selfhelp_env.envs.sampling_set_v0 import REWARDS

        _config.check_choice("--reward", kw["reward"], REWARDS)
    return SamplingSetV1Env.check_arguments(**{**kw, "scenario_seeds": [0]})


def prebuild(env_kwargs: dict[str, Any], scenario_seeds: list[int]) -> None:
    """Load or build each scenario once with a progress bar (the env then finds it in memory)."""
    from selfhelp_env.envs._backend import EARLIER_WORLD, get_backend

    for s in scenario_seeds:
        print(f"scenario {env_kwargs['source']}/{env_kwargs['preset']} seed {s}: loading (building on a cold cache)",
              file=sys.stderr, flush=True)
        get_backend(env_kwargs["source"], env_kwargs["preset"], int(s), env_kwargs.get("cache_dir"), progress=True,
                    world=EARLIER_WORLD)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_env_arguments(parser)
    parser.add_argument("--scenario-seed", type=int, default=0)
    parser.add_argument("--episodes", type=int, default=1, help="episodes (reset seeds 0..E-1)")
    parser.add_argument("--k", type=int, default=None, help="most novel images per cycle (default: the preset's)")
    parser.add_argument("--n", type=int, default=None, help="samples per image (default: the preset's)")
    parser.add_argument("--out", default=None, help="directory for baseline.json and baseline_pr.png")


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
    from tqdm import tqdm

    from selfhelp_env.agents.rollout import make_env
    from selfhelp_env.envs._metrics import pr_curve

    check_args(args)
    env_id = env_id_from_args(args)
    v1 = env_id.endswith("-v1")
    kw = env_kwargs_from_args(args)
    prebuild(kw, [args.scenario_seed])
    env = make_env(env_id, **kw, **({"scenario_seeds": [args.scenario_seed]} if v1 else {"scenario_seed": args.scenario_seed}))
    u = env.unwrapped
    tolerant = u.reward_name.startswith("tolerant_")
    policy = PaperPolicy(env, args.k, args.n)
    cols = ("tolerant_average_precision", "average_precision", "max_precision", "recall_at_100")
    episodes, curves = [], []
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
            ret += r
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
        (out / "baseline.json").write_text(json.dumps(
            {"env_id": env_id, "env": kw, "scenario_seed": args.scenario_seed, "action": policy.action.tolist(),
             "sample_cost": u.sample_cost, "budget": budget, "episodes": episodes}, indent=2, default=str) + "\n")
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
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    return script_main(__doc__, add_arguments, run, argv)


if __name__ == "__main__":
    sys.exit(main())
