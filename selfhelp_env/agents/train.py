"""Train stable-baselines3 agents (PPO, A2C; sb3-contrib MaskablePPO, RecurrentPPO) on
``SelfHelp/SamplingSet-v1`` or ``-v2``.

    python -m agents.train --algo ppo a2c maskable_ppo --seeds 0-4 --preset small --timesteps 20000 --out models/small
    python -m agents.train --env v2 --algo ppo maskable_ppo recurrent_ppo --seeds 0-4 --preset small --timesteps 20000 --out models/v2

Each run writes ``<out>/<algo>_<mode>_s<seed>.zip`` (the SB3 model) and, beside it,
``<algo>_<mode>_s<seed>.json``: the algorithm, its hyper-parameters, the environment id and
arguments (its training pool of scenario seeds), the training seed, timesteps, wall time, the
package version and git commit, the learning curve and the training episode returns.
:mod:`selfhelp_env.agents.compare` reads them back. TensorBoard logs go to ``<out>/tb`` through
SB3's own ``tensorboard_log`` (``tensorboard --logdir <out>/tb``).

Every PPO/A2C/RecurrentPPO agent acts in ``counts`` mode (how many of the most novel candidates to
query, how many samples each); MaskablePPO acts in ``select`` mode (which candidates, with the env's
action masks). RecurrentPPO uses sb3-contrib's ``MultiInputLstmPolicy`` (an LSTM over the Dict
observation), the others ``MultiInputPolicy``. On v2 the env runs at its defaults unless told
otherwise, and the training pool must hold training journeys only (``SPLITS["train"]``). The
learning curve is SB3's ``EvalCallback`` (``MaskableEvalCallback`` for MaskablePPO) on the
*training* pool, re-seeded before every evaluation so that every point scores the same episodes;
:func:`plateau_step` reads the step count off it.

Training environments run in-process (``DummyVecEnv``) by default; ``--vec subproc`` starts
``SubprocVecEnv`` workers with ``spawn`` (never ``fork``: a process that made a GL context hangs
Mesa after fork).
"""

from __future__ import annotations

import argparse
import inspect
import json
import logging
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import selfhelp_env
from selfhelp_env import _config
from selfhelp_env._io import write_json_atomic
from selfhelp_env.agents._cli import POOL_ENVS, add_env_arguments, env_from_args, parse_kv, script_main
from selfhelp_env.scenario import resolve_seeds, training_seeds

log = logging.getLogger(__name__)

ENV_ID = "SelfHelp/SamplingSet-v1"
ENV_ID_V2 = "SelfHelp/SamplingSet-v2"
#: v1's algorithms (the default of its commands)
ALGOS = ("ppo", "a2c", "maskable_ppo")
#: v2's algorithms (the default of its commands)
ALGOS_V2 = ("ppo", "maskable_ppo", "recurrent_ppo")
#: every algorithm :func:`train` knows
ALL_ALGOS = ("ppo", "a2c", "maskable_ppo", "recurrent_ppo")
#: the action mode each algorithm trains in
MODES = {"ppo": "counts", "a2c": "counts", "maskable_ppo": "select", "recurrent_ppo": "counts"}
#: the policy class of each algorithm
POLICIES = {"ppo": "MultiInputPolicy", "a2c": "MultiInputPolicy", "maskable_ppo": "MultiInputPolicy",
            "recurrent_ppo": "MultiInputLstmPolicy"}

# Defaults for short episodes (n_cycles steps). No entropy bonus and a larger learning rate than
# SB3's defaults: with ent_coef=0.01 / lr=3e-4 PPO stayed near its uniform initial policy for 20k
# steps on `small` (world-v1, commit 203d842); with ent_coef=0 / lr=1e-3 it starts improving after ~12k steps.
HYPERPARAMS: dict[str, dict[str, Any]] = {
    "ppo": dict(n_steps=128, batch_size=64, n_epochs=10, gamma=0.99, gae_lambda=0.95, ent_coef=0.0, learning_rate=1e-3),
    "maskable_ppo": dict(n_steps=128, batch_size=64, n_epochs=10, gamma=0.99, gae_lambda=0.95, ent_coef=0.0, learning_rate=1e-3),
    "a2c": dict(n_steps=10, gamma=0.99, ent_coef=0.0, learning_rate=1e-3),
    # PPO's settings, with sb3-contrib's default LSTM (one layer of 256 units, separate actor and critic LSTMs)
    "recurrent_ppo": dict(n_steps=128, batch_size=64, n_epochs=10, gamma=0.99, gae_lambda=0.95, ent_coef=0.0, learning_rate=1e-3),
}

#: reset seeds of the learning-curve episodes (disjoint from compare's evaluation reset seeds 0..E-1)
EVAL_RESET_SEED = 50_000


def model_stem(algo: str, seed: int) -> str:
    """File stem of a trained model: ``<algo>_<mode>_s<seed>``."""
    return f"{algo}_{MODES[algo]}_s{int(seed)}"


def _algo_class(algo: str):
    _config.check_choice("algo", algo, ALL_ALGOS)
    if algo == "ppo":
        from stable_baselines3 import PPO as cls
    elif algo == "a2c":
        from stable_baselines3 import A2C as cls
    elif algo == "recurrent_ppo":
        from sb3_contrib import RecurrentPPO as cls
    else:
        from sb3_contrib import MaskablePPO as cls
    return cls


def check_hyperparams(algo: str, hyperparams: dict[str, Any]) -> dict[str, Any]:
    """Refuse a hyper-parameter the algorithm's constructor does not take (before any work)."""
    allowed = set(inspect.signature(_algo_class(algo).__init__).parameters) - {"self", "policy", "env", "seed", "device",
                                                                              "verbose", "tensorboard_log", "_init_setup_model"}
    bad = sorted(set(hyperparams) - allowed)
    if bad:
        raise ValueError(f"--hp {', '.join(bad)}: not a hyper-parameter of {algo}; allowed: {', '.join(sorted(allowed))}")
    return hyperparams


def git_commit() -> str | None:
    """The checkout's commit (``+dirty`` if tracked files differ), or None outside a git checkout."""
    here = Path(__file__).resolve().parent
    try:
        sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=10)
        if sha.returncode != 0:
            return None
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=here,
                               capture_output=True, text=True, timeout=10).stdout.strip()
        return sha.stdout.strip() + ("+dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return None


def _make_env_fn(env_id: str, env_kwargs: dict[str, Any]):
    def _fn():
        from stable_baselines3.common.monitor import Monitor

        import selfhelp_env  # noqa: F401  (registers the envs: this function runs in spawned workers too)

        return Monitor(gym.make(env_id, **env_kwargs))

    return _fn


def make_vec_env(env_kwargs: dict[str, Any], n_envs: int = 1, vec: str = "dummy", seed: int = 0,
                 norm_reward: bool = False, env_id: str = ENV_ID, training: bool = True):
    """``n_envs`` copies of the env (``vec``: ``"dummy"`` in-process or ``"subproc"`` with spawn).

    ``norm_reward`` wraps them in ``VecNormalize(norm_obs=False, norm_reward=True)``: per-cycle
    metric gains are ~1e-2, so scaling returns to unit variance speeds learning up. The policy
    never sees rewards, so evaluation runs on the raw rewards (``training=False`` wraps the same
    way without normalising, as SB3's ``EvalCallback`` requires).
    """
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    n_envs = _config.check_int("n_envs", n_envs, 1)
    _config.check_choice("vec", vec, ("dummy", "subproc"))
    fns = [_make_env_fn(env_id, env_kwargs) for _ in range(n_envs)]
    venv = SubprocVecEnv(fns, start_method="spawn") if (vec == "subproc" and n_envs > 1) else DummyVecEnv(fns)
    venv.seed(int(seed))
    if norm_reward:
        venv = VecNormalize(venv, norm_obs=False, norm_reward=training, training=training,
                            gamma=HYPERPARAMS["ppo"]["gamma"])
    return venv


def _callbacks(algo: str, eval_env, eval_freq: int, eval_episodes: int, log_path: Path | None,
               progress_total: int | None, desc: str):
    """SB3's (Maskable)EvalCallback re-seeded before every evaluation, and a tqdm bar."""
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList, EvalCallback

    if algo == "maskable_ppo":
        from sb3_contrib.common.maskable.callbacks import MaskableEvalCallback as base
    else:
        base = EvalCallback

    class _FixedEpisodesEval(base):  # type: ignore[misc, valid-type]
        def _on_step(self) -> bool:
            if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
                self.eval_env.seed(EVAL_RESET_SEED)  # the same episodes at every evaluation
            return super()._on_step()

    class _Bar(BaseCallback):
        def _on_training_start(self) -> None:
            self.bar = tqdm(total=progress_total, desc=desc, unit="step", mininterval=2.0)

        def _on_step(self) -> bool:
            self.bar.update(self.training_env.num_envs)
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

    cbs: list[Any] = []
    ev = None
    if eval_env is not None and eval_freq > 0:
        ev = _FixedEpisodesEval(eval_env, n_eval_episodes=eval_episodes, eval_freq=eval_freq,
                                log_path=None if log_path is None else str(log_path), deterministic=True,
                                verbose=0, warn=False)
        cbs.append(ev)
    if progress_total:
        cbs.append(_Bar())
    return CallbackList(cbs), ev


class _EpisodeReturns:
    """Training episode returns from the Monitor infos (raw rewards, before VecNormalize)."""

    def __new__(cls):
        from stable_baselines3.common.callbacks import BaseCallback

        class _Cb(BaseCallback):
            returns: list[float] = []

            def _on_training_start(self) -> None:
                self.returns = []

            def _on_step(self) -> bool:
                for info in self.locals.get("infos", []):
                    if "episode" in info:
                        self.returns.append(float(info["episode"]["r"]))
                return True

        return _Cb()


def train(
    algo: str,
    env_kwargs: dict[str, Any],
    timesteps: int,
    seed: int = 0,
    *,
    env_id: str = ENV_ID,
    n_envs: int = 1,
    vec: str = "dummy",
    out: str | Path | None = None,
    tensorboard: bool = True,
    eval_freq: int = 0,
    eval_episodes: int = 16,
    progress: bool = True,
    torch_threads: int = 1,
    norm_reward: bool = True,
    hyperparams: dict[str, Any] | None = None,
) -> tuple[Any, dict[str, Any]]:
    """Train ``algo`` (in its :data:`MODES` action mode) for ``timesteps`` env steps with
    training seed ``seed`` (the learner's and the env resets').

    ``env_kwargs`` are the env's arguments (for v1 and v2 its training pool ``scenario_seeds``; on
    v2 training journeys only); ``action_mode`` is set from the algorithm. With ``out``, saves
    ``<out>/<stem>.zip`` and ``<stem>.json`` (:func:`model_stem`) and TensorBoard logs under ``<out>/tb``.
    ``eval_freq > 0`` records a learning curve every ``eval_freq`` steps: the mean raw return of
    ``eval_episodes`` deterministic episodes on the same env arguments (the training pool).
    """
    if env_id == ENV_ID_V2:
        check_training_pool(_pool(env_kwargs))
    cls = _algo_class(algo)
    timesteps = _config.check_int("timesteps", timesteps, 1)
    seed = _config.check_int("seed", seed, 0)
    eval_freq = _config.check_int("eval_freq", eval_freq, 0)
    eval_episodes = _config.check_int("eval_episodes", eval_episodes, 1)
    env_kwargs = {**env_kwargs, "action_mode": MODES[algo]}
    import torch

    torch.set_num_threads(_config.check_int("torch_threads", torch_threads, 1))
    hp = {**HYPERPARAMS[algo], **check_hyperparams(algo, dict(hyperparams or {}))}
    stem = model_stem(algo, seed)
    out = None if out is None else Path(out)
    tb_dir = None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        tb_dir = out / "tb" if tensorboard else None
    resolved = resolved_setting(_make_env_fn(env_id, env_kwargs)())
    venv = make_vec_env(env_kwargs, n_envs, vec=vec, seed=seed, norm_reward=norm_reward, env_id=env_id)
    eval_env = None
    if eval_freq > 0:
        eval_env = make_vec_env(env_kwargs, 1, seed=EVAL_RESET_SEED, norm_reward=norm_reward, env_id=env_id,
                                training=False)
    tmp = tempfile.TemporaryDirectory(prefix="selfhelp-eval-")  # EvalCallback records only with a log_path
    try:
        model = cls(POLICIES[algo], venv, seed=seed, device="cpu", verbose=0,
                    tensorboard_log=None if tb_dir is None else str(tb_dir), **hp)
        cb, ev = _callbacks(algo, eval_env, max(1, eval_freq // n_envs) if eval_freq else 0, eval_episodes,
                            Path(tmp.name), timesteps if progress else None, f"train {stem}")
        rets = _EpisodeReturns()
        cb.callbacks.append(rets)
        cb.init_callback(model)
        t0 = time.perf_counter()
        model.learn(total_timesteps=timesteps, callback=cb, tb_log_name=stem)
        wall = time.perf_counter() - t0
    finally:
        venv.close()
        if eval_env is not None:
            eval_env.close()
        tmp.cleanup()
    curve = {"timesteps": [], "mean_return": []}
    if ev is not None and len(ev.evaluations_timesteps):
        curve = {"timesteps": [int(t) for t in ev.evaluations_timesteps],
                 "mean_return": [float(np.mean(r)) for r in ev.evaluations_results]}
    meta = {
        "algo": algo, "action_mode": MODES[algo], "env_id": env_id, "env_kwargs": env_kwargs,
        "env_resolved": resolved, "pool": _pool(env_kwargs), "seed": seed, "timesteps": int(model.num_timesteps),
        "timesteps_requested": timesteps, "n_envs": n_envs,
        "hyperparams": hp, "norm_reward": bool(norm_reward), "wall_s": round(wall, 2),
        "package_version": selfhelp_env.__version__, "git_commit": git_commit(),
        "eval": {"freq": eval_freq, "episodes": eval_episodes, "reset_seed": EVAL_RESET_SEED, **curve},
        "plateau_step": plateau_step(curve["timesteps"], curve["mean_return"]) if curve["timesteps"] else None,
        "train_returns": rets.returns,
    }
    if out is not None:
        model.save(str(out / f"{stem}.zip"))
        write_json_atomic(out / f"{stem}.json", meta)
        log.info("saved %s", out / f"{stem}.zip")
    return model, meta


#: env attributes that defaults resolve (a changed default must not pass silently between training and comparison)
RESOLVED = ("budget", "sample_cost", "reward_name", "n_cycles", "max_queries", "max_samples")
#: the same for SamplingSet-v2
RESOLVED_V2 = ("budget", "warm_start", "sample_cost", "reward_name", "n_steps", "k_novel", "n_samples", "n_candidates",
               "n_drop_slots", "max_samples", "temperature", "length_scaled", "tau_factors", "n_repository", "n_topics",
               "journeys", "interval")


def check_training_pool(seeds: Any) -> tuple[int, ...]:
    """Refuse journeys outside the training split (v2 agents train on training journeys only)."""
    return training_seeds(seeds, "scenario_seeds", "the training pool holds journeys",
                          "agents train on training journeys only")


def resolved_setting(env) -> dict[str, Any]:
    """The env's values of :data:`RESOLVED` (:data:`RESOLVED_V2` on v2; those it has), as plain
    Python numbers, strings and lists."""
    u = env.unwrapped
    names = RESOLVED_V2 if type(u).__name__ == "JourneyEnv" else RESOLVED
    out = {k: (getattr(u, k).item() if hasattr(getattr(u, k), "item") else getattr(u, k))
           for k in names if hasattr(u, k)}
    out = {k: list(v) if isinstance(v, tuple) else v for k, v in out.items()}
    cfg = getattr(u, "evolution_config", None)  # the retrieval exponent comes from the preset (calibrated)
    for k in ("temperature", "length_scaled", "removal") + (("removal_memory",) if names is RESOLVED_V2 else ()):
        if cfg is not None and hasattr(cfg, k):
            out[k] = getattr(cfg, k)
    return out


def _pool(env_kwargs: dict[str, Any]) -> list[int]:
    """The scenario seeds the env draws from (v1 and v2 ``scenario_seeds``; v0 ``scenario_seed``)."""
    if "scenario_seeds" in env_kwargs:
        return list(resolve_seeds(env_kwargs["scenario_seeds"]))
    return [int(env_kwargs.get("scenario_seed", 0))]


def load_model(path: str | Path):
    """Load a model saved by :func:`train` and its metadata: ``(model, meta)``."""
    path = Path(path)
    meta = json.loads(path.with_suffix(".json").read_text())
    return _algo_class(meta["algo"]).load(str(path.with_suffix(".zip")), device="cpu"), meta


def smooth(values: Any, window: int = 5) -> np.ndarray:
    """Trailing moving average (the first points average what there is)."""
    v = np.asarray(values, dtype=float)
    c = np.cumsum(np.insert(v, 0, 0.0))
    lo = np.maximum(np.arange(1, v.size + 1) - window, 0)
    return (c[1:] - c[lo]) / (np.arange(1, v.size + 1) - lo)


def plateau_step(timesteps: Any, returns: Any, window: int = 5, frac: float = 0.9) -> int | None:
    """The step count where a learning curve plateaus: the first evaluation at which the smoothed
    mean return (trailing mean over ``window`` evaluations) has covered ``frac`` of its total rise
    from the first evaluation to its maximum. ``None`` for an empty curve; the first step if it
    never rises. (Criterion fixed before the curves were looked at.)"""
    t = np.asarray(timesteps)
    if t.size == 0:
        return None
    s = smooth(returns, window)
    rise = s.max() - s[0]
    if rise <= 0:
        return int(t[0])
    return int(t[np.argmax(s >= s[0] + frac * rise)])


# ----------------------------------------------------------------------------------------------
# command line


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_env_arguments(parser, pool="train", envs=POOL_ENVS)
    parser.add_argument("--algo", nargs="+", default=["ppo"], choices=ALL_ALGOS)
    parser.add_argument("--seeds", default="0", help="training seeds: 'A-B', '0,3,5' or an int (default 0); "
                        "--action-mode is set by the algorithm (ppo, a2c, recurrent_ppo: counts; maskable_ppo: select)")
    parser.add_argument("--timesteps", type=int, default=20000)
    parser.add_argument("--eval-freq", type=int, default=0, help="learning-curve evaluation every N steps (0: none)")
    parser.add_argument("--eval-episodes", type=int, default=16)
    parser.add_argument("--n-envs", type=int, default=1)
    parser.add_argument("--vec", default="dummy", choices=("dummy", "subproc"))
    parser.add_argument("--out", default="models", help="directory for <algo>_<mode>_s<seed>.zip/.json and tb/")
    parser.add_argument("--hp", nargs="*", default=[], metavar="KEY=VALUE",
                        help="hyper-parameter overrides, e.g. --hp ent_coef=0 learning_rate=1e-3")


def run(args: argparse.Namespace) -> int:
    env_id, kw = env_from_args(args)
    try:
        seeds = resolve_seeds(args.seeds)
    except ValueError as exc:
        raise ValueError(f"--seeds: {exc}") from None
    if env_id == ENV_ID_V2:
        try:
            check_training_pool(kw["scenario_seeds"])
        except ValueError as exc:
            raise ValueError(f"--pool: {exc}") from None
    _config.check_int("--timesteps", args.timesteps, 1)
    _config.check_int("--eval-freq", args.eval_freq, 0)
    _config.check_int("--eval-episodes", args.eval_episodes, 1)
    _config.check_int("--n-envs", args.n_envs, 1)
    out = _config.check_output_dir("--out", args.out)
    hp = parse_kv(args.hp)
    for algo in args.algo:
        check_hyperparams(algo, hp)
    for algo in args.algo:
        for seed in seeds:
            _, meta = train(algo, kw, args.timesteps, seed, env_id=env_id, n_envs=args.n_envs, vec=args.vec, out=out,
                            eval_freq=args.eval_freq, eval_episodes=args.eval_episodes, hyperparams=hp)
            r = meta["train_returns"]
            tail = f"{np.mean(r[-20:]):.4f}" if r else "n/a"
            print(f"{model_stem(algo, seed)}: {meta['timesteps']} steps in {meta['wall_s']} s; mean return of the "
                  f"last 20 training episodes {tail}; plateau step {meta['plateau_step']}; saved to {out}")
    return 0


def main(argv: list[str] | None = None) -> int:
    return script_main(__doc__, add_arguments, run, argv)


if __name__ == "__main__":
    sys.exit(main())
