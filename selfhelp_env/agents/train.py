"""Train stable-baselines3 agents (PPO, A2C, RecurrentPPO, MaskablePPO) on SamplingSet-v1, -v2 or -v3, resuming from checkpoints.

    python -m selfhelp_env.agents.train --algo ppo recurrent_ppo maskable_ppo --seeds 0-4 --preset small --timesteps 20000 --out models/v3
    python -m selfhelp_env.agents.train --env v2 --algo ppo maskable_ppo recurrent_ppo --seeds 0-4 --preset small --timesteps 20000 --out models/v2
    python -m agents.train --env v1 --algo ppo a2c maskable_ppo --seeds 0-4 --preset small --timesteps 20000 --out models/small

The command trains on ``SelfHelp/SamplingSet-v3`` unless ``--env`` says otherwise. Each run writes
``<out>/<algo>_<mode>_s<seed>.zip`` (the SB3 model) and, beside it, ``<algo>_<mode>_s<seed>.json``:
the algorithm, its hyper-parameters, the environment id and arguments (its training pool of
scenario seeds), the training seed, timesteps, wall time and steps per second, the package version
and git commit, the command, the learning curve and the training episode returns.
:mod:`selfhelp_env.agents.compare` reads them back. TensorBoard logs go to
``<out>/tb`` through SB3's own ``tensorboard_log`` (``tensorboard --logdir <out>/tb``).

**Checkpoints and resuming.** While it learns, a run writes ``<out>/<stem>.ckpt`` at the first
rollout boundary after every ``checkpoint_every`` seconds of wall time (default and most 600 s;
``--checkpoint-every``) and once more at the end. A checkpoint is one zip archive written to a
temporary file and renamed over the previous one (``_io.write_bytes_atomic``), so a run killed at
any moment, even during a write, leaves the last complete checkpoint. It holds:

- ``model.zip``: SB3's own ``model.save`` (policy weights, optimiser state, ``num_timesteps``,
  ``_n_updates``, the last observation and episode starts);
- ``state.pkl``: the python, numpy and torch RNG states, the training envs themselves (pickled;
  each JourneyEnv keeps its ``np_random`` and episode state), VecNormalize's statistics and
  running returns, RecurrentPPO's LSTM states (SB3 does not save them), the callbacks' records
  (learning curve, training returns, call counts) and the wall time so far;
- ``run.json``: the run's setting (algorithm, env id and arguments, seed, hyper-parameters, vector
  env, evaluation) and its step count.

Rerunning the same command with the same ``--out`` loads the checkpoint (``<Algo>.load(...,
env=..., force_reset=False)``, then ``learn(reset_num_timesteps=False)``) and continues up to the
requested total; a run whose checkpoint already reached it does nothing more. A checkpoint of
another setting is refused (``ValueError``), never continued. With in-process envs (``--vec
dummy``) the continuation is the run that was interrupted (the same steps, bit for bit, when the
env's state pickles exactly); ``SubprocVecEnv`` workers cannot be pickled from here, so a resume
there re-seeds them from the checkpoint's step count and starts new episodes (deterministic given
the checkpoint). The four algorithms are on-policy: there is no replay buffer to save.

Every PPO/A2C/RecurrentPPO agent acts in ``counts`` mode (how many of the most novel candidates to
query, how many samples each); MaskablePPO acts in ``select`` mode (which candidates, with the env's
action masks). RecurrentPPO uses sb3-contrib's ``MultiInputLstmPolicy`` (an LSTM over the Dict
observation), the others ``MultiInputPolicy``. On v2 and v3 the env runs at its defaults unless
told otherwise, and the training pool must hold training journeys only (``SPLITS["train"]``). The
learning curve is SB3's ``EvalCallback`` (``MaskableEvalCallback`` for MaskablePPO) on the
*training* pool, re-seeded before every evaluation so that every point scores the same episodes;
:func:`plateau_step` reads the step count off it.

Training environments run in-process (``DummyVecEnv``) by default; ``--vec subproc`` starts
``SubprocVecEnv`` workers with ``spawn`` (never ``fork``: a process that made a GL context hangs
Mesa after fork).
"""

from __future__ import annotations

import argparse
import copy
import inspect
import io
import json
import logging
import os
import pickle
import random
import shlex
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import selfhelp_env
from selfhelp_env import CURRENT_ENV, ENV_IDS, _config
from selfhelp_env._io import write_bytes_atomic, write_json_atomic
from selfhelp_env.agents._cli import TRAIN_ENVS, add_env_arguments, env_from_args, parse_kv, script_main
from selfhelp_env.scenario import resolve_seeds, training_seeds

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm

log = logging.getLogger(__name__)

#: the default env of :func:`train` (the command's is :data:`ENV_ID_V3`)
ENV_ID_V1 = ENV_IDS["v1"]
ENV_ID_V2 = ENV_IDS["v2"]
ENV_ID_V3 = ENV_IDS["v3"]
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


def _algo_class(algo: str) -> type[BaseAlgorithm]:
    _config.check_choice("algo", algo, ALL_ALGOS)
    if algo == "ppo":
        from stable_baselines3 import PPO

        return PPO
    if algo == "a2c":
        from stable_baselines3 import A2C

        return A2C
    if algo == "recurrent_ppo":
        from sb3_contrib import RecurrentPPO

        return RecurrentPPO
    from sb3_contrib import MaskablePPO

    return MaskablePPO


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
                 norm_reward: bool = False, env_id: str = ENV_ID_V1, training: bool = True):
    """``n_envs`` copies of the env (``vec``: ``"dummy"`` in-process or ``"subproc"`` with spawn).

    ``norm_reward`` wraps them in ``VecNormalize(norm_obs=False, norm_reward=True)``: per-cycle
    metric gains are ~1e-2, so scaling returns to unit variance speeds learning up. The policy
    never sees rewards, so evaluation runs on the raw rewards (``training=False`` wraps the same
    way without normalising, as SB3's ``EvalCallback`` requires).
    """
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv, VecNormalize

    n_envs = _config.check_int("n_envs", n_envs, 1)
    _config.check_choice("vec", vec, ("dummy", "subproc"))
    fns = [_make_env_fn(env_id, env_kwargs) for _ in range(n_envs)]
    venv: VecEnv = SubprocVecEnv(fns, start_method="spawn") if (vec == "subproc" and n_envs > 1) else DummyVecEnv(fns)
    venv.seed(int(seed))
    if norm_reward:
        venv = VecNormalize(venv, norm_obs=False, norm_reward=training, training=training,
                            gamma=HYPERPARAMS["ppo"]["gamma"])
    return venv


#: the longest wall time between two checkpoints, in seconds (the default of ``checkpoint_every``)
CHECKPOINT_EVERY_S = 600.0
#: the checkpoint archive's layout (``run.json`` holds it)
CHECKPOINT_FORMAT = 1
#: modules a checkpoint may name by the path they had when it was written
MOVED_MODULES = {
    "selfhelp_env.envs.sampling_set_v0": "selfhelp_env.envs.legacy.sampling_set_v0",
    "selfhelp_env.envs.sampling_set_v1": "selfhelp_env.envs.legacy.sampling_set_v1",
    "selfhelp_env.envs._backend": "selfhelp_env.envs.legacy._backend",
}


class _CheckpointUnpickler(pickle.Unpickler):
    """``pickle.Unpickler`` that finds a class of a moved module (:data:`MOVED_MODULES`) where it is now."""

    def find_class(self, module: str, name: str) -> Any:
        return super().find_class(MOVED_MODULES.get(module, module), name)


def unpickle_checkpoint(data: bytes) -> Any:
    """``pickle.loads`` of a checkpoint's pickled part, with moved modules found where they are now."""
    return _CheckpointUnpickler(io.BytesIO(data)).load()


def checkpoint_path(out: str | Path, algo: str, seed: int) -> Path:
    """The checkpoint of a run: ``<out>/<algo>_<mode>_s<seed>.ckpt`` (a zip archive; not ``.zip``,
    so that the folder's models are only the finished ones)."""
    return Path(out) / f"{model_stem(algo, seed)}.ckpt"


def _callbacks(algo: str, eval_env, eval_freq: int, eval_episodes: int, log_path: Path | None,
               progress_total: int | None, progress_start: int, desc: str, save: Any, every_s: float,
               saved_at: int):
    """SB3's callbacks of a run, in a ``CallbackList``: (Maskable)EvalCallback re-seeded before
    every evaluation (``"eval"``), the training episode returns (``"returns"``), a tqdm bar and the
    checkpointer, which calls ``save()`` at the first rollout start at least ``every_s`` seconds
    after the last checkpoint (the buffer is empty there and the last update done) and at the end.
    Returns ``(callback list, {key: callback})`` for the callbacks whose records a checkpoint keeps."""
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList, EvalCallback

    if algo == "maskable_ppo":
        from sb3_contrib.common.maskable.callbacks import MaskableEvalCallback

        base: type[EvalCallback] = MaskableEvalCallback
    else:
        base = EvalCallback

    class _FixedEpisodesEval(base):  # type: ignore[misc, valid-type]
        def _on_step(self) -> bool:
            if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
                self.eval_env.seed(EVAL_RESET_SEED)  # the same episodes at every evaluation
            return super()._on_step()

    class _Returns(BaseCallback):
        """Training episode returns from the Monitor infos (raw rewards, before VecNormalize)."""

        def __init__(self) -> None:
            super().__init__()
            self.returns: list[float] = []

        def _on_step(self) -> bool:
            for info in self.locals.get("infos", []):
                if "episode" in info:
                    self.returns.append(float(info["episode"]["r"]))
            return True

    class _Bar(BaseCallback):
        def _on_training_start(self) -> None:
            self.bar = tqdm(total=progress_total, initial=progress_start, desc=desc, unit="step", mininterval=2.0)

        def _on_step(self) -> bool:
            self.bar.update(self.training_env.num_envs)
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

    class _Checkpointer(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.saved_at, self.last = saved_at, time.monotonic()

        def _save(self) -> None:
            save()
            self.saved_at, self.last = int(self.model.num_timesteps), time.monotonic()

        def _on_rollout_start(self) -> None:
            if self.model.num_timesteps > self.saved_at and time.monotonic() - self.last >= every_s:
                self._save()

        def _on_step(self) -> bool:
            return True

        def _on_training_end(self) -> None:
            if self.model.num_timesteps > self.saved_at:
                self._save()

    kept: dict[str, Any] = {"returns": _Returns()}
    if eval_env is not None and eval_freq > 0:
        kept["eval"] = _FixedEpisodesEval(eval_env, n_eval_episodes=eval_episodes, eval_freq=eval_freq,
                                          log_path=None if log_path is None else str(log_path), deterministic=True,
                                          verbose=0, warn=False)
    cbs: list[Any] = list(kept.values())
    if progress_total:
        cbs.append(_Bar())
    if save is not None:
        cbs.append(_Checkpointer())  # last: it saves what the others recorded
    return CallbackList(cbs), kept


#: the callbacks' records a checkpoint keeps (besides each one's call count)
_CALLBACK_RECORDS = ("returns", "evaluations_timesteps", "evaluations_results", "evaluations_length",
                     "evaluations_successes", "best_mean_reward", "last_mean_reward")


def _callback_state(kept: dict[str, Any]) -> dict[str, dict[str, Any]]:
    return {key: {"n_calls": cb.n_calls, **{k: copy.deepcopy(getattr(cb, k)) for k in _CALLBACK_RECORDS if hasattr(cb, k)}}
            for key, cb in kept.items()}


def _set_callback_state(kept: dict[str, Any], state: dict[str, dict[str, Any]]) -> None:
    for key, values in state.items():
        if key in kept:
            for k, v in values.items():
                setattr(kept[key], k, v)


def _rng_state(model: Any) -> dict[str, Any]:
    """The generators SB3 draws from: python's, numpy's global (PPO's minibatch shuffles), torch's
    (action sampling) and the action space's."""
    import torch

    return {"python": random.getstate(), "numpy": np.random.get_state(), "torch": torch.get_rng_state(),
            "action_space": model.action_space.np_random.bit_generator.state}


def _set_rng_state(model: Any, state: dict[str, Any]) -> None:
    import torch

    random.setstate(state["python"])
    np.random.set_state(state["numpy"])
    torch.set_rng_state(state["torch"])
    model.action_space.np_random.bit_generator.state = state["action_space"]


def _unnormalised(venv: Any) -> Any:
    from stable_baselines3.common.vec_env import VecNormalize

    return venv.venv if isinstance(venv, VecNormalize) else venv


def _env_state(venv: Any) -> bytes | None:
    """The training envs, pickled (in-process envs only; ``None`` for subprocess workers or envs
    that do not pickle)."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    inner = _unnormalised(venv)
    if not isinstance(inner, DummyVecEnv):
        return None
    try:
        return pickle.dumps(inner.envs)
    except (pickle.PicklingError, TypeError, AttributeError) as exc:
        log.warning("the training envs do not pickle (%s); a resumed run re-seeds them", exc)
        return None


def _vec_normalize_state(venv: Any) -> tuple[bytes, np.ndarray] | None:
    """VecNormalize pickled as ``VecNormalize.save`` does (its statistics), with its running
    returns (which its pickle leaves out)."""
    from stable_baselines3.common.vec_env import VecNormalize

    return (pickle.dumps(venv), venv.returns.copy()) if isinstance(venv, VecNormalize) else None


def _restore_envs(venv: Any, state: dict[str, Any]) -> Any:
    """Put a checkpoint's envs and VecNormalize statistics into ``venv`` (as built by
    :func:`make_vec_env`); returns the vector env to train on. Whether the envs came back is
    ``state["envs"] is not None``."""
    inner = _unnormalised(venv)
    if state["envs"] is not None:
        envs = unpickle_checkpoint(state["envs"])
        for old in inner.envs:
            old.close()
        inner.envs[:] = envs
    if state["vec_normalize"] is None:
        return venv
    data, returns = state["vec_normalize"]
    restored = unpickle_checkpoint(data)  # as VecNormalize.load does
    restored.set_venv(inner)
    restored.returns = returns.copy()
    return restored


def run_setting(algo: str, env_id: str, env_kwargs: dict[str, Any], seed: int, hyperparams: dict[str, Any] | None,
                n_envs: int, vec: str, norm_reward: bool, eval_freq: int, eval_episodes: int) -> dict[str, Any]:
    """What a continued run must share with its checkpoint (as JSON values): the algorithm, the env
    and its arguments (the action mode set by the algorithm; the cache too: the pickled envs load
    their journeys from it), the seed, the hyper-parameters (:data:`HYPERPARAMS` with
    ``hyperparams`` over them), the vector env and the evaluation."""
    kw = {**env_kwargs, "action_mode": MODES[algo]}
    setting = {"algo": algo, "env_id": env_id, "env_kwargs": kw, "seed": int(seed),
               "hyperparams": {**HYPERPARAMS[algo], **(hyperparams or {})}, "n_envs": int(n_envs),
               "vec": vec if n_envs > 1 else "dummy", "norm_reward": bool(norm_reward), "eval_freq": int(eval_freq),
               "eval_episodes": int(eval_episodes)}
    return json.loads(json.dumps(setting, default=str))


def check_resume(out: str | Path, algo: str, seed: int, timesteps: int, setting: dict[str, Any]
                 ) -> tuple[bool, dict[str, Any] | None]:
    """Where the run ``(algo, seed)`` in ``out`` stands: ``(has a checkpoint, metadata if finished)``.
    Finished: its model and metadata are saved and its checkpoint reached ``timesteps``. Raises
    ``ValueError`` (starting ``out=``) when the checkpoint is not one or is of another ``setting``
    (:func:`run_setting`): a rerun never continues another run."""
    out = Path(out)
    path = checkpoint_path(out, algo, seed)
    if not path.is_file():
        return False, None
    run = _checkpoint_run(path)
    then = {k: v for k, v in run.items() if k in setting}
    if then != setting:
        diff = sorted(k for k in setting if then.get(k) != setting[k])
        raise ValueError(f"out={str(out)!r} holds {path.name}, a checkpoint of another run setting (it differs in "
                         f"{', '.join(diff)}); allowed: the setting it was written with, or another out folder")
    stem = model_stem(algo, seed)
    try:
        meta = json.loads((out / f"{stem}.json").read_text())
    except (OSError, ValueError):
        return True, None
    finished = (int(run["num_timesteps"]) >= timesteps and (out / f"{stem}.zip").is_file()
                and meta.get("timesteps") == int(run["num_timesteps"]))
    return True, meta if finished else None


def _checkpoint_run(path: Path) -> dict[str, Any]:
    return read_checkpoint(path, state=False)["run"]


def read_checkpoint(path: str | Path, state: bool = True) -> dict[str, Any]:
    """A checkpoint written by :func:`train`: ``{"run": run.json, "model": model.zip bytes, "state":
    the unpickled state}`` (only ``"run"`` with ``state=False``). Raises ``ValueError`` naming the
    file when it is not one."""
    path = Path(path)
    try:
        with zipfile.ZipFile(path) as z:
            run = json.loads(z.read("run.json"))
            if run.get("format") != CHECKPOINT_FORMAT:
                raise ValueError(f"format {run.get('format')!r}")
            if not state:
                return {"run": run}
            return {"run": run, "model": z.read("model.zip"), "state": unpickle_checkpoint(z.read("state.pkl"))}
    except (OSError, zipfile.BadZipFile, KeyError, ValueError, pickle.UnpicklingError, EOFError) as exc:
        raise ValueError(f"out={str(path.parent)!r}: {path.name} is not a training checkpoint of this package "
                         f"({exc}); allowed: a file written by selfhelp_env.agents.train (format "
                         f"{CHECKPOINT_FORMAT}), or remove it to start over") from None


def _write_checkpoint(path: Path, run: dict[str, Any], model: Any, state: dict[str, Any]) -> None:
    buf = io.BytesIO()
    model.save(buf)
    archive = io.BytesIO()
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("run.json", json.dumps(run, indent=2, default=str))
        z.writestr("model.zip", buf.getvalue())
        z.writestr("state.pkl", pickle.dumps(state))
    write_bytes_atomic(path, archive.getvalue())
    log.info("checkpoint %s at %d steps", path, run["num_timesteps"])


def _remove_stale_temporaries(path: Path) -> None:
    """Temporaries of checkpoint writes whose writer is gone (killed during a write)."""
    for tmp in path.parent.glob(f".{path.name}.*.tmp"):
        try:
            pid = int(tmp.name.split(".")[-3])
            os.kill(pid, 0)
        except ProcessLookupError:
            tmp.unlink(missing_ok=True)
        except (ValueError, IndexError, PermissionError):
            continue


def train(
    algo: str,
    env_kwargs: dict[str, Any],
    timesteps: int,
    seed: int = 0,
    *,
    env_id: str = ENV_ID_V1,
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
    checkpoint_every: float = CHECKPOINT_EVERY_S,
    command: str | None = None,
) -> tuple[Any, dict[str, Any]]:
    """Train ``algo`` (in its :data:`MODES` action mode) for ``timesteps`` env steps with
    training seed ``seed`` (the learner's and the env resets').

    ``env_kwargs`` are the env's arguments (for v1, v2 and v3 its training pool ``scenario_seeds``;
    on v2 and v3 training journeys only); ``action_mode`` is set from the algorithm. With ``out``,
    saves ``<out>/<stem>.zip`` and ``<stem>.json`` (:func:`model_stem`), TensorBoard logs under
    ``<out>/tb`` and the checkpoint ``<stem>.ckpt`` (:func:`checkpoint_path`) at least every
    ``checkpoint_every`` seconds (0..600; 0: at every rollout) and at the end; a call whose ``out``
    holds a checkpoint of the same run continues it up to ``timesteps`` (and only loads the model
    when it is finished: :func:`check_resume`). ``eval_freq > 0`` records a learning curve every
    ``eval_freq`` steps: the mean raw return of ``eval_episodes`` deterministic episodes on the
    same env arguments (the training pool). ``command`` is recorded in the metadata (default: this
    call).
    """
    if env_id in (ENV_ID_V2, ENV_ID_V3):
        check_training_pool(_pool(env_kwargs))
    cls = _algo_class(algo)
    timesteps = _config.check_int("timesteps", timesteps, 1)
    seed = _config.check_int("seed", seed, 0)
    n_envs = _config.check_int("n_envs", n_envs, 1)
    eval_freq = _config.check_int("eval_freq", eval_freq, 0)
    eval_episodes = _config.check_int("eval_episodes", eval_episodes, 1)
    every_s = _config.check_float("checkpoint_every", checkpoint_every, 0.0, CHECKPOINT_EVERY_S)
    env_kwargs = {**env_kwargs, "action_mode": MODES[algo]}
    hp = {**HYPERPARAMS[algo], **check_hyperparams(algo, dict(hyperparams or {}))}
    stem = model_stem(algo, seed)
    out = None if out is None else Path(out)
    setting = run_setting(algo, env_id, env_kwargs, seed, hp, n_envs, vec, norm_reward, eval_freq, eval_episodes)
    ckpt_path = None if out is None else checkpoint_path(out, algo, seed)
    ckpt = None
    if out is not None:
        assert ckpt_path is not None
        resumable, done = check_resume(out, algo, seed, timesteps, setting)
        if done is not None:
            log.info("%s: already trained (%d steps in %s)", stem, done["timesteps"], out)
            return load_model(out / f"{stem}.zip")[0], done
        ckpt = read_checkpoint(ckpt_path) if resumable else None
    import torch

    torch.set_num_threads(_config.check_int("torch_threads", torch_threads, 1))
    tb_dir = None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        tb_dir = out / "tb" if tensorboard else None
        assert ckpt_path is not None
        _remove_stale_temporaries(ckpt_path)
    resolved = resolved_setting(_make_env_fn(env_id, env_kwargs)())
    venv = make_vec_env(env_kwargs, n_envs, vec=vec, seed=seed, norm_reward=norm_reward, env_id=env_id)
    eval_env = None
    if eval_freq > 0:
        eval_env = make_vec_env(env_kwargs, 1, seed=EVAL_RESET_SEED, norm_reward=norm_reward, env_id=env_id,
                                training=False)
    state = None if ckpt is None else ckpt["state"]
    wall_before = 0.0 if state is None else float(state["wall_s"])
    sessions: list[dict[str, Any]] = [] if state is None else list(state["sessions"])
    tmp = tempfile.TemporaryDirectory(prefix="selfhelp-eval-")  # EvalCallback records only with a log_path
    try:
        tb = None if tb_dir is None else str(tb_dir)
        if state is None:
            model = cls(POLICIES[algo], venv, seed=seed, device="cpu", verbose=0, tensorboard_log=tb, **hp)
        else:
            venv = _restore_envs(venv, state)
            exact = state["envs"] is not None
            assert ckpt is not None  # state comes from it
            model = cls.load(io.BytesIO(ckpt["model"]), env=venv, device="cpu", force_reset=not exact,
                             tensorboard_log=tb)
            if exact and state.get("lstm_states") is not None:
                model._last_lstm_states = state["lstm_states"]  # type: ignore[attr-defined]  # RecurrentPPO's; its save leaves them out
            if not exact:  # new episodes, seeded by the checkpoint's step count
                venv.seed(seed + int(model.num_timesteps))
            _set_rng_state(model, state["rng"])
            log.info("%s: continuing from %s at %d steps", stem, ckpt_path, model.num_timesteps)
        start = int(model.num_timesteps)
        t0 = time.perf_counter()

        def session() -> dict[str, Any]:
            return {"start_step": start, "end_step": int(model.num_timesteps), "wall_s": round(time.perf_counter() - t0, 2),
                    "resumed": state is not None,
                    "env_state": "new" if state is None else ("restored" if state["envs"] is not None else "reseeded")}

        def save() -> None:
            assert ckpt_path is not None  # save is the callback only when there is an output folder
            _write_checkpoint(ckpt_path, {"format": CHECKPOINT_FORMAT, **setting, "num_timesteps": int(model.num_timesteps),
                                          "timesteps_requested": timesteps}, model, {
                "rng": _rng_state(model), "envs": _env_state(model.get_env()),
                "vec_normalize": _vec_normalize_state(model.get_env()),
                "lstm_states": getattr(model, "_last_lstm_states", None), "callbacks": _callback_state(kept),
                "wall_s": wall_before + time.perf_counter() - t0, "sessions": sessions + [session()]})

        cb, kept = _callbacks(algo, eval_env, max(1, eval_freq // n_envs) if eval_freq else 0, eval_episodes,
                              Path(tmp.name), timesteps if progress else None, start, f"train {stem}",
                              None if out is None else save, every_s, start)
        if state is not None:
            _set_callback_state(kept, state["callbacks"])
        if timesteps > start:
            model.learn(total_timesteps=timesteps - start, callback=cb, tb_log_name=stem,
                        reset_num_timesteps=state is None)
        sessions.append(session())
        wall = wall_before + time.perf_counter() - t0
    finally:
        venv.close()
        if eval_env is not None:
            eval_env.close()
        tmp.cleanup()
    ev = kept.get("eval")
    curve: dict[str, list[Any]] = {"timesteps": [], "mean_return": []}
    if ev is not None and len(ev.evaluations_timesteps):
        curve = {"timesteps": [int(t) for t in ev.evaluations_timesteps],
                 "mean_return": [float(np.mean(r)) for r in ev.evaluations_results]}
    steps = int(model.num_timesteps)
    meta = {
        "algo": algo, "action_mode": MODES[algo], "env_id": env_id, "env_kwargs": env_kwargs,
        "env_resolved": resolved, "pool": _pool(env_kwargs), "seed": seed, "timesteps": steps,
        "timesteps_requested": timesteps, "n_envs": n_envs, "vec": setting["vec"],
        "hyperparams": hp, "norm_reward": bool(norm_reward), "wall_s": round(wall, 2),
        "steps_per_s": round(steps / wall, 2) if wall > 0 else None,
        "sessions": sessions,
        "checkpoint": None if out is None or ckpt_path is None else {"file": ckpt_path.name, "every_s": every_s},
        "package_version": selfhelp_env.__version__, "git_commit": git_commit(),
        "command": command or (f"selfhelp_env.agents.train.train({algo!r}, env_kwargs, {timesteps}, {seed}, "
                               f"env_id={env_id!r}, out={None if out is None else str(out)!r})"),
        "eval": {"freq": eval_freq, "episodes": eval_episodes, "reset_seed": EVAL_RESET_SEED, **curve},
        "plateau_step": plateau_step(curve["timesteps"], curve["mean_return"]) if curve["timesteps"] else None,
        "train_returns": kept["returns"].returns,
    }
    if out is not None:
        buf = io.BytesIO()
        model.save(buf)
        write_bytes_atomic(out / f"{stem}.zip", buf.getvalue())
        write_json_atomic(out / f"{stem}.json", meta)
        log.info("saved %s", out / f"{stem}.zip")
    return model, meta


#: env attributes that defaults resolve (a changed default must not pass silently between training and comparison)
RESOLVED = ("budget", "sample_cost", "reward_name", "n_cycles", "max_queries", "max_samples")
#: the same for SamplingSet-v2 and -v3 (one class)
RESOLVED_V2 = ("budget", "warm_start", "sample_cost", "reward_name", "n_steps", "k_novel", "n_samples", "n_candidates",
               "n_drop_slots", "max_samples", "temperature", "length_scaled", "tau_factors", "n_repository", "n_topics",
               "journeys", "interval")


def check_training_pool(seeds: Any) -> tuple[int, ...]:
    """Refuse journeys outside the training split (v2 and v3 agents train on training journeys only)."""
    return training_seeds(seeds, "scenario_seeds", "the training pool holds journeys",
                          "agents train on training journeys only")


def resolved_setting(env) -> dict[str, Any]:
    """The env's values of :data:`RESOLVED` (:data:`RESOLVED_V2` on v2 and v3; those it has), as plain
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
    add_env_arguments(parser, pool="train", envs=TRAIN_ENVS, default_env=CURRENT_ENV,
                      action_mode_help="ignored: each --algo trains in its own mode (ppo, a2c, recurrent_ppo: counts; "
                                       "maskable_ppo: select) (default counts)")
    parser.add_argument("--algo", nargs="+", default=["ppo"], choices=ALL_ALGOS,
                        help="algorithms to train, one run per algorithm and seed (default ppo)")
    parser.add_argument("--seeds", default="0", help="training seeds: 'A-B', '0,3,5' or an int (default 0)")
    parser.add_argument("--timesteps", type=int, default=20000,
                        help="env steps per run, in total over its resumes (default 20000)")
    parser.add_argument("--eval-freq", type=int, default=0,
                        help="learning-curve evaluation every N steps (default 0: none)")
    parser.add_argument("--eval-episodes", type=int, default=16, help="episodes per evaluation (default 16)")
    parser.add_argument("--n-envs", type=int, default=1, help="training envs per run (default 1)")
    parser.add_argument("--vec", default="dummy", choices=("dummy", "subproc"),
                        help="vector env: in-process 'dummy' or spawned 'subproc' workers (default dummy)")
    parser.add_argument("--out", default="models",
                        help="directory for <algo>_<mode>_s<seed>.zip/.json/.ckpt and tb/ (default models); a rerun "
                             "with the same --out continues each run from its checkpoint")
    parser.add_argument("--checkpoint-every", type=float, default=CHECKPOINT_EVERY_S, metavar="SECONDS",
                        help="wall time between checkpoints, 0..600 (default 600; 0: at every rollout)")
    parser.add_argument("--hp", nargs="*", default=[], metavar="KEY=VALUE",
                        help="hyper-parameter overrides, e.g. --hp ent_coef=0 learning_rate=1e-3 (default none: "
                             "HYPERPARAMS)")
    parser.add_argument("--observe-shifts", action="store_true",
                        help="v2, v3: the agents observe the env's topic-mix shifts (observe_shifts=True; "
                             "default: off)")


def run(args: argparse.Namespace, argv: list[str] | None = None) -> int:
    env_id, kw = env_from_args(args)
    if args.observe_shifts:
        if env_id not in (ENV_ID_V2, ENV_ID_V3):
            raise ValueError(f"--observe-shifts: SamplingSet-{args.env} has no such observation; allowed with "
                             "--env v2 or v3")
        kw["observe_shifts"] = True
    try:
        seeds = resolve_seeds(args.seeds)
    except ValueError as exc:
        raise ValueError(f"--seeds: {exc}") from None
    if env_id in (ENV_ID_V2, ENV_ID_V3):
        try:
            check_training_pool(kw["scenario_seeds"])
        except ValueError as exc:
            raise ValueError(f"--pool: {exc}") from None
    _config.check_int("--timesteps", args.timesteps, 1)
    _config.check_int("--eval-freq", args.eval_freq, 0)
    _config.check_int("--eval-episodes", args.eval_episodes, 1)
    _config.check_int("--n-envs", args.n_envs, 1)
    _config.check_float("--checkpoint-every", args.checkpoint_every, 0.0, CHECKPOINT_EVERY_S)
    out = _config.check_output_dir("--out", args.out)
    hp = parse_kv(args.hp)
    for algo in args.algo:
        check_hyperparams(algo, hp)
    command = " ".join(shlex.quote(a) for a in ["python", "-m", "selfhelp_env.agents.train",
                                                *(sys.argv[1:] if argv is None else argv)])
    done = {}
    for algo in args.algo:  # every checkpoint in --out is of these runs, before any work
        for seed in seeds:
            setting = run_setting(algo, env_id, kw, seed, hp, args.n_envs, args.vec, True, args.eval_freq,
                                  args.eval_episodes)
            try:
                done[algo, seed] = check_resume(out, algo, seed, args.timesteps, setting)[1]
            except ValueError as exc:
                raise ValueError(f"--out{str(exc).removeprefix('out')}") from None
    for algo in args.algo:
        for seed in seeds:
            finished = done[algo, seed]
            if finished is not None:
                print(f"{model_stem(algo, seed)}: already trained ({finished['timesteps']} steps in {out})")
                continue
            _, meta = train(algo, kw, args.timesteps, seed, env_id=env_id, n_envs=args.n_envs, vec=args.vec,
                            out=out, eval_freq=args.eval_freq, eval_episodes=args.eval_episodes, hyperparams=hp,
                            checkpoint_every=args.checkpoint_every, command=command)
            r = meta["train_returns"]
            tail = f"{np.mean(r[-20:]):.4f}" if r else "n/a"
            first = meta["sessions"][-1]["start_step"]
            how = f"continued from the checkpoint at {first} steps; " if first else ""
            print(f"{model_stem(algo, seed)}: {how}{meta['timesteps']} steps in {meta['wall_s']} s "
                  f"({meta['steps_per_s']} steps/s); mean return of the last 20 training episodes {tail}; "
                  f"plateau step {meta['plateau_step']}; saved to {out}")
    return 0


def main(argv: list[str] | None = None) -> int:
    return script_main(__doc__, add_arguments, lambda args: run(args, argv), argv)


if __name__ == "__main__":
    sys.exit(main())
