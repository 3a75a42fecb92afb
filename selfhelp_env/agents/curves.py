"""Learning curves of trained models and the step counts read off them.

    python -m selfhelp_env.agents.curves models/curves --out results/agents/learning_curves.json

reads every ``<algo>_<mode>_s<seed>.json`` written by :mod:`selfhelp_env.agents.train` (with
``--eval-freq``) in the folder, and writes a JSON summary (per model: the evaluation steps, the
mean return of the evaluation episodes, its trailing mean and the plateau step of
:func:`~selfhelp_env.agents.train.plateau_step`) and ``<out>.png`` (the curves, the plateau steps
marked).

The step count of an algorithm is read off its pilot curves by one rule (:func:`step_counts`, fixed
before any v2 curve was seen; v1's counts were made by hand the same way): the latest plateau step
of the algorithm's pilot runs, times :data:`STEP_FACTOR`, rounded up to a multiple of
:data:`STEP_MULTIPLE`. The summary holds them as ``step_counts``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from selfhelp_env import _config
from selfhelp_env._io import save_figure, write_json_atomic
from selfhelp_env.agents._cli import script_main
from selfhelp_env.agents.train import plateau_step, smooth

WINDOW = 5
FRAC = 0.9
#: step count = the latest pilot plateau x STEP_FACTOR, rounded up to a multiple of STEP_MULTIPLE
STEP_FACTOR = 1.25
STEP_MULTIPLE = 1000


def step_counts(summary: dict[str, Any], factor: float = STEP_FACTOR, multiple: int = STEP_MULTIPLE) -> dict[str, int]:
    """``{algo: training steps}`` from the pilot curves of :func:`summarise`: the latest plateau step
    over the algorithm's models, times ``factor``, rounded up to a multiple of ``multiple`` (at
    least one multiple)."""
    factor = _config.check_float("factor", factor, 1.0)
    multiple = _config.check_int("multiple", multiple, 1)
    latest: dict[str, int] = {}
    for m in summary["models"].values():
        if m["plateau_step"] is not None:
            latest[m["algo"]] = max(latest.get(m["algo"], 0), int(m["plateau_step"]))
    return {a: max(multiple, multiple * math.ceil(p * factor / multiple - 1e-9)) for a, p in sorted(latest.items())}


def step_rule(factor: float = STEP_FACTOR, multiple: int = STEP_MULTIPLE) -> str:
    """:func:`step_counts`' rule in words (stored beside the counts)."""
    return (f"the latest plateau step of the algorithm's pilot runs x {factor:g}, rounded up to a multiple of "
            f"{multiple} steps")


def summarise(models_dir: str | Path) -> dict[str, Any]:
    """Per model (file stem) its learning curve and plateau step; refuses a folder without curves."""
    out: dict[str, Any] = {}
    for p in sorted(Path(models_dir).glob("*.json")):
        meta = json.loads(p.read_text())
        ev = meta.get("eval", {})
        if not ev.get("timesteps"):
            continue
        t, r = ev["timesteps"], ev["mean_return"]
        out[p.stem] = {
            "algo": meta["algo"], "seed": meta["seed"], "pool": meta["pool"], "timesteps_trained": meta["timesteps"],
            "wall_s": meta["wall_s"], "eval_episodes": ev["episodes"], "eval_reset_seed": ev["reset_seed"],
            "timesteps": t, "mean_return": r, "smoothed": smooth(r, WINDOW).tolist(),
            "plateau_step": plateau_step(t, r, WINDOW, FRAC),
            "steps_per_s": round(meta["timesteps"] / max(meta["wall_s"], 1e-9), 1),
        }
    if not out:
        raise ValueError(f"no learning curve in {str(models_dir)!r} (train with --eval-freq > 0)")
    summary = {"criterion": f"first evaluation where the trailing mean over {WINDOW} evaluations has covered "
                            f"{FRAC:.0%} of its rise from the first evaluation to its maximum", "models": out}
    summary["step_counts"], summary["step_rule"] = step_counts(summary), step_rule()
    return summary


def plot(summary: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    models = summary["models"]
    fig, axes = plt.subplots(1, len(models), figsize=(4.2 * len(models), 3.4), squeeze=False)
    for ax, (name, m) in zip(axes[0], models.items(), strict=True):
        ax.plot(m["timesteps"], m["mean_return"], "o", ms=3, alpha=0.5, label="evaluation")
        ax.plot(m["timesteps"], m["smoothed"], "-", label=f"trailing mean ({WINDOW})")
        if m["plateau_step"] is not None:
            ax.axvline(m["plateau_step"], color="k", ls="--", lw=1, label=f"plateau {m['plateau_step']}")
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("training steps")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    axes[0][0].set_ylabel("mean return (training pool)")
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("models", help="folder of models trained with --eval-freq")
    parser.add_argument("--out", required=True, help="JSON summary to write (the plot goes beside it as .png)")
    parser.add_argument("--note", default=None, help="note stored in the JSON (world, cache, commit...) (default: none)")


def run(args: argparse.Namespace) -> int:
    if not Path(args.models).is_dir():
        raise ValueError(f"models={args.models!r} is not a folder")
    out = _config.check_output_file("--out", args.out, (".json",))
    summary = summarise(args.models)
    if args.note:
        summary["note"] = args.note
    write_json_atomic(out, summary)
    plot(summary, out.with_suffix(".png"))
    for name, m in summary["models"].items():
        best = int(np.argmax(m["smoothed"]))
        print(f"{name}: plateau at {m['plateau_step']} steps (smoothed return {m['smoothed'][0]:.4f} -> max "
              f"{m['smoothed'][best]:.4f} at {m['timesteps'][best]}); {m['steps_per_s']} steps/s")
    print(f"step counts ({summary['step_rule']}): {summary['step_counts']}")
    print(f"wrote {out} and {out.with_suffix('.png')}")
    return 0


def main(argv: list[str] | None = None) -> int:
    return script_main(__doc__, add_arguments, run, argv)


if __name__ == "__main__":
    sys.exit(main())
