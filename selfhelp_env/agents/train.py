"""Train stable-baselines3 agents (PPO, A2C; sb3-contrib MaskablePPO) on ``SelfHelp/SamplingSet-v0``.

    python -m agents.train --algo ppo --preset small --timesteps 4000 --out models/small

writes ``<out>/<algo>_<action_mode>.zip`` (the SB3 model) and ``<out>/<algo>_<action_mode>.json``
(environment arguments, training seeds, timesteps, wall time, training episode returns), which
:mod:`selfhelp_env.agents.compare` reads back. Training environments run in ``SubprocVecEnv`` workers started
with ``spawn`` (never ``fork``: a process that made a GL context hangs Mesa after fork); each
worker loads the cached scenario itself. Environment ``i`` uses training scenario seed
``train_seeds[i % len(train_seeds)]``.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from selfhelp_env.agents._cli import script_main

log = logging.getLogger(__name__)

ALGOS = ("ppo", "a2c", "maskable_ppo")

# small-budget defaults: episodes are n_cycles (10) steps long. No entropy bonus and a larger
# learning rate than SB3's defaults: with ent_coef=0.01 / lr=3e-4 PPO stayed near its uniform
# initial policy over the 51 x 101 counts for 20k steps on `small` (sample_cost=3e-4); with
# ent_coef=0 / lr=1e-3 it starts improving after ~12k steps.
HYPERPARAMS: dict[str, dict[str, Any]] = {
    "ppo": dict(n_steps=128, batch_size=64, n_epochs=10, gamma=0.99, gae_lambda=0.95, ent_coef=0.0, learning_rate=1e-3),
    "maskable_ppo": dict(n_steps=128, batch_size=64, n_epochs=10, gamma=0.99, gae_lambda=0.95, ent_coef=0.0, learning_rate=1e-3),
    "a2c": dict(n_steps=10, gamma=0.99, ent_coef=0.0, learning_rate=1e-3),
}


def _make_env_fn(env_kwargs: dict[str, Any], scenario_seed: int):
    def _fn():
        import gymnasium as gym
        from stable_baselines3.common.monitor import Monitor

        import selfhelp_env  # noqa: F401  (registers the env in the worker)

        env = gym.make("SelfHelp/SamplingSet-v0", **{**env_kwargs, "scenario_seed": int(scenario_seed)})
        return Monitor(env, info_keywords=("max_precision", "sampling_set_size"))

    return _fn


def make_vec_env(
    env_kwargs: dict[str, Any],
    train_seeds: list[int],
    n_envs: int,
    vec: str = "subproc",
    seed: int = 0,
    norm_reward: bool = False,
):
    """``n_envs`` training envs (``vec``: ``"subproc"`` with spawn, or ``"dummy"`` in-process).

    ``norm_reward`` wraps them in ``VecNormalize(norm_obs=False, norm_reward=True)``: per-cycle
    metric gains are ~1e-2, so scaling the returns to unit variance speeds learning up. The
    policy itself never sees rewards, so evaluation runs on the raw environment.
    """
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    if n_envs < 1:
        raise ValueError(f"n_envs={n_envs} must be >= 1")
    if vec not in ("subproc", "dummy"):
        raise ValueError(f"vec={vec!r} is not allowed; choose 'subproc' or 'dummy'")
    fns = [_make_env_fn(env_kwargs, train_seeds[i % len(train_seeds)]) for i in range(n_envs)]
    venv = SubprocVecEnv(fns, start_method="spawn") if (vec == "subproc" and n_envs > 1) else DummyVecEnv(fns)
    venv.seed(seed)
    if norm_reward:
        venv = VecNormalize(venv, norm_obs=False, norm_reward=True, gamma=HYPERPARAMS["ppo"]["gamma"])
    return venv


class TqdmCallback:
    """A tqdm progress bar over timesteps, as an SB3 callback (built lazily: SB3 is optional)."""

    def __new__(cls, total: int, desc: str):
        from stable_baselines3.common.callbacks import BaseCallback
        from tqdm import tqdm

        class _Cb(BaseCallback):
            def _on_training_start(self) -> None:
                self.bar = tqdm(total=total, desc=desc, unit="step", mininterval=1.0)
                self.returns: list[float] = []

            def _on_step(self) -> bool:
                self.bar.update(self.training_env.num_envs)
                for info in self.locals.get("infos", []):
                    ep = info.get("episode")
                    if ep is not None:
                        self.returns.append(float(ep["r"]))
                        self.bar.set_postfix(ret=f"{np.mean(self.returns[-20:]):.4f}", refresh=False)
                return True

            def _on_training_end(self) -> None:
                self.bar.close()

        return _Cb()


def build_model(algo: str, venv, seed: int = 0, **overrides: Any):
    """An untrained SB3 model for ``algo`` on ``venv`` (MultiInputPolicy: the Dict observation)."""
    if algo not in ALGOS:
        raise ValueError(f"algo={algo!r} is not allowed; choose one of {', '.join(ALGOS)}")
    if algo == "ppo":
        from stable_baselines3 import PPO as cls
    elif algo == "a2c":
        from stable_baselines3 import A2C as cls
    else:
        from sb3_contrib import MaskablePPO as cls
    hp = {**HYPERPARAMS[algo], **overrides}
    return cls("MultiInputPolicy", venv, seed=seed, device="cpu", verbose=0, **hp)


def load_model(path: str | Path):
    """Load a model saved by :func:`train` and its metadata: ``(model, meta)``."""
    path = Path(path)
    meta = json.loads(path.with_suffix(".json").read_text())
    algo = meta["algo"]
    if algo == "ppo":
        from stable_baselines3 import PPO as cls
    elif algo == "a2c":
        from stable_baselines3 import A2C as cls
    else:
        from sb3_contrib import MaskablePPO as cls
    return cls.load(str(path.with_suffix(".zip")), device="cpu"), meta


def train(
    algo: str,
    env_kwargs: dict[str, Any],
    timesteps: int,
    train_seeds: list[int],
    n_envs: int = 2,
    vec: str = "subproc",
    seed: int = 0,
    out: str | Path | None = None,
    progress: bool = True,
    torch_threads: int = 1,
    norm_reward: bool = True,
    hyperparams: dict[str, Any] | None = None,
) -> tuple[Any, dict[str, Any]]:
    """Train ``algo`` for ``timesteps`` env steps; save ``<out>/<algo>_<mode>.{zip,json}`` if ``out``."""
    import torch

    torch.set_num_threads(int(torch_threads))
    if timesteps < 1:
        raise ValueError(f"timesteps={timesteps} must be >= 1")
    if algo == "maskable_ppo" and env_kwargs.get("action_mode", "counts") != "select":
        log.info("maskable_ppo masks padded candidates; it is most useful with action_mode='select'")
    venv = make_vec_env(env_kwargs, train_seeds, n_envs, vec=vec, seed=seed, norm_reward=norm_reward)
    try:
        model = build_model(algo, venv, seed=seed, **(hyperparams or {}))
        cb = TqdmCallback(timesteps, f"train {algo}") if progress else None
        t0 = time.perf_counter()
        model.learn(total_timesteps=int(timesteps), callback=cb)
        wall = time.perf_counter() - t0
    finally:
        venv.close()
    meta = {
        "algo": algo, "env_kwargs": env_kwargs, "train_seeds": list(map(int, train_seeds)), "n_envs": n_envs,
        "timesteps": int(model.num_timesteps), "seed": seed, "wall_s": round(wall, 2),
        "hyperparams": {**HYPERPARAMS[algo], **(hyperparams or {})}, "norm_reward": bool(norm_reward),
        "train_returns": [] if cb is None else cb.returns,
    }
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        stem = out / f"{algo}_{env_kwargs.get('action_mode', 'counts')}"
        model.save(str(stem.with_suffix(".zip")))
        stem.with_suffix(".json").write_text(json.dumps(meta, indent=2) + "\n")
        log.info("saved %s", stem.with_suffix(".zip"))
    return model, meta


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from selfhelp_env.agents.paper_policy import add_env_arguments

    add_env_arguments(parser)
    parser.add_argument("--algo", nargs="+", default=["ppo"], choices=ALGOS)
    parser.add_argument("--timesteps", type=int, default=4000)
    parser.add_argument("--train-seeds", type=int, nargs="+", default=[0], help="training scenario seeds")
    parser.add_argument("--n-envs", type=int, default=2)
    parser.add_argument("--vec", default="subproc", choices=("subproc", "dummy"))
    parser.add_argument("--seed", type=int, default=0, help="seed of the learner and the env resets")
    parser.add_argument("--out", default="models", help="directory for <algo>_<mode>.zip/.json")
    add_hp_argument(parser)


def add_hp_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--hp", nargs="*", default=[], metavar="KEY=VALUE",
                        help="hyperparameter overrides, e.g. --hp ent_coef=0 learning_rate=1e-3")


def parse_hp(items: list[str]) -> dict[str, Any]:
    """``["ent_coef=0", "n_steps=64"]`` -> ``{"ent_coef": 0.0, "n_steps": 64}``."""
    out: dict[str, Any] = {}
    for it in items:
        if "=" not in it:
            raise ValueError(f"--hp {it!r} must be KEY=VALUE")
        k, v = it.split("=", 1)
        try:
            out[k] = int(v)
        except ValueError:
            try:
                out[k] = float(v)
            except ValueError:
                out[k] = v
    return out


def run(args: argparse.Namespace) -> int:
    from selfhelp_env.agents.paper_policy import env_kwargs_from_args, prebuild

    kw = env_kwargs_from_args(args)
    prebuild(kw, args.train_seeds)  # build once here so spawned workers only load from the disk cache
    for algo in args.algo:
        _, meta = train(algo, kw, args.timesteps, args.train_seeds, args.n_envs, args.vec, args.seed, args.out,
                        hyperparams=parse_hp(args.hp))
        r = meta["train_returns"]
        tail = f"{np.mean(r[-20:]):.4f}" if r else "n/a"
        print(f"{algo}: {meta['timesteps']} steps in {meta['wall_s']} s; mean return of the last 20 episodes {tail}; "
              f"saved to {args.out}/{algo}_{kw['action_mode']}.zip")
    return 0


def main(argv: list[str] | None = None) -> int:
    return script_main(__doc__, add_arguments, run, argv)


if __name__ == "__main__":
    sys.exit(main())
