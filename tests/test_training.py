"""Training on SamplingSet-v3 (synthetic tiny): gymnasium's and stable-baselines3's env checkers in
both action modes (render check included), a smoke training of each algorithm, checkpoints that
continue a run exactly where it stopped, a run killed with SIGKILL and rerun by the same command,
and the refusals (another setting's checkpoint, a file that is not one, bad options)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import warnings
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import selfhelp_env  # noqa: F401  (registers the envs)

TORCH_WORKER = pytest.mark.xdist_group("torch")
ENV_ID = "SelfHelp/SamplingSet-v3"
SYN = dict(preset="tiny", source="synthetic")
POOL = [0, 1]
#: small rollouts, so that a few hundred steps hold several updates and checkpoints
HP = {"n_steps": 32, "batch_size": 32, "n_epochs": 2}
ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("mode", ["counts", "select"])
def test_gymnasium_env_checker_passes_on_v3_with_its_render_check(mode):
    from gymnasium.utils.env_checker import check_env

    env = gym.make(ENV_ID, action_mode=mode, render_mode="rgb_array", scenario_seeds=POOL, **SYN)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=False)
    assert not [str(w.message) for w in caught if "gymnasium" in str(w.filename)]
    env = gym.make(ENV_ID, action_mode=mode, render_mode="rgb_array", scenario_seeds=POOL, **SYN)
    env.reset(seed=0)
    frame = env.render()  # what the render check looked at
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3 and frame.std() > 0


@TORCH_WORKER
@pytest.mark.parametrize("mode", ["counts", "select"])
def test_sb3_env_checker_passes_on_v3_with_its_render_check(mode):
    from stable_baselines3.common.env_checker import check_env

    env = gym.make(ENV_ID, action_mode=mode, render_mode="rgb_array", scenario_seeds=POOL, **SYN)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, warn=True, skip_render_check=False)
    assert not [str(w.message) for w in caught if "stable_baselines3" in str(w.filename)]


def _train(algo, steps, out, **kw):
    from selfhelp_env.agents.train import train

    return train(algo, {**SYN, "scenario_seeds": POOL}, steps, 0, env_id=ENV_ID, out=out, progress=False,
                 hyperparams={**HP, **kw.pop("hp", {})}, **kw)


@TORCH_WORKER
@pytest.mark.parametrize("algo", ["ppo", "recurrent_ppo", "maskable_ppo"])
def test_smoke_training_on_v3_saves_a_model_that_plays_and_its_speed(algo, tmp_path):
    from selfhelp_env.agents.rollout import MaskedModel, run_episode
    from selfhelp_env.agents.train import MODES, load_model

    model, meta = _train(algo, 256, tmp_path)
    assert meta["env_id"] == ENV_ID and meta["action_mode"] == MODES[algo] and meta["timesteps"] == 256
    assert meta["env_resolved"]["journeys"] == "markov" and meta["env_resolved"]["interval"] == 10
    # wall_s is stored to 0.01 s: the steps/s it was computed from gives it back to within that
    assert meta["wall_s"] > 0 and abs(256 / meta["steps_per_s"] - meta["wall_s"]) <= 0.006
    assert [(s["start_step"], s["end_step"], s["resumed"]) for s in meta["sessions"]] == [(0, 256, False)]
    assert meta["train_returns"] and np.all(np.isfinite(meta["train_returns"]))
    assert meta["command"].startswith("selfhelp_env.agents.train.train(")
    saved = json.loads((tmp_path / f"{algo}_{MODES[algo]}_s0.json").read_text())
    assert saved["timesteps"] == 256 and saved["steps_per_s"] == meta["steps_per_s"]
    loaded, _ = load_model(tmp_path / f"{algo}_{MODES[algo]}_s0.zip")
    env = gym.make(ENV_ID, action_mode=MODES[algo], scenario_seeds=POOL, **SYN)
    policy = MaskedModel(loaded) if algo == "maskable_ppo" else loaded
    rec = run_episode(env, policy, 7, agent=algo)
    assert len(rec.rewards) == env.unwrapped.n_steps and np.isfinite(rec.episode_return)


def _params(model):
    return [p.detach().numpy().copy() for p in model.policy.state_dict().values()]


@TORCH_WORKER
@pytest.mark.parametrize("algo", ["ppo", "recurrent_ppo"])
def test_a_continued_run_is_the_uninterrupted_run(algo, tmp_path):
    """128 steps in one go, and 64 then continued to 128 from the checkpoint: the same weights,
    training returns and learning curve (the envs, RNGs, LSTM states and callbacks came back)."""
    from selfhelp_env.agents.train import checkpoint_path, read_checkpoint

    whole, m_whole = _train(algo, 128, tmp_path / "whole", eval_freq=32, eval_episodes=2)
    half, m_half = _train(algo, 64, tmp_path / "split", eval_freq=32, eval_episodes=2)
    ckpt = read_checkpoint(checkpoint_path(tmp_path / "split", algo, 0))
    assert ckpt["run"]["num_timesteps"] == 64 and ckpt["state"]["envs"] is not None
    cont, m_cont = _train(algo, 128, tmp_path / "split", eval_freq=32, eval_episodes=2)
    assert [(s["start_step"], s["end_step"], s["env_state"]) for s in m_cont["sessions"]] == \
        [(0, 64, "new"), (64, 128, "restored")]
    assert all(np.array_equal(a, b) for a, b in zip(_params(whole), _params(cont), strict=True))
    assert not all(np.array_equal(a, b) for a, b in zip(_params(half), _params(cont), strict=True))  # it did learn on
    assert m_cont["train_returns"] == m_whole["train_returns"]
    assert m_cont["eval"]["timesteps"] == m_whole["eval"]["timesteps"] == [32, 64, 96, 128]
    assert m_cont["eval"]["mean_return"] == m_whole["eval"]["mean_return"]
    assert m_cont["timesteps"] == 128 and np.isclose(m_cont["wall_s"], sum(s["wall_s"] for s in m_cont["sessions"]),
                                                     atol=0.02)
    # finished: a rerun does nothing more (no new session, the files untouched)
    stamp = (tmp_path / "split" / f"{algo}_counts_s0.json").stat().st_mtime_ns
    _, again = _train(algo, 128, tmp_path / "split", eval_freq=32, eval_episodes=2)
    assert again["sessions"] == m_cont["sessions"]
    assert (tmp_path / "split" / f"{algo}_counts_s0.json").stat().st_mtime_ns == stamp


@TORCH_WORKER
def test_checkpoints_of_another_setting_or_not_checkpoints_are_refused(tmp_path):
    from selfhelp_env.agents.train import checkpoint_path

    _train("ppo", 64, tmp_path)
    with pytest.raises(ValueError, match=r"another run setting \(it differs in hyperparams\)"):
        _train("ppo", 128, tmp_path, hp={"learning_rate": 3e-4})
    with pytest.raises(ValueError, match=r"another run setting \(it differs in env_kwargs\)"):
        from selfhelp_env.agents.train import train
        train("ppo", {**SYN, "scenario_seeds": [0]}, 128, 0, env_id=ENV_ID, out=tmp_path, progress=False,
              hyperparams=HP)
    path = checkpoint_path(tmp_path, "ppo", 0)
    path.write_bytes(path.read_bytes()[:1000])  # what a write that is not atomic would leave
    with pytest.raises(ValueError, match=r"ppo_counts_s0.ckpt is not a training checkpoint"):
        _train("ppo", 128, tmp_path)


def _command(out: Path, steps: int) -> list[str]:
    return [sys.executable, "-m", "selfhelp_env.agents.train", "--preset", "tiny", "--source", "synthetic",
            "--pool", "0-1", "--timesteps", str(steps), "--hp", "n_steps=32", "batch_size=32", "n_epochs=2",
            "--checkpoint-every", "0", "--out", str(out)]


@TORCH_WORKER
def test_a_run_killed_with_sigkill_continues_from_its_checkpoint(tmp_path, capsys):
    """The training command (v3, its default env), killed with SIGKILL once it has written a
    checkpoint, then rerun as it was: the rerun starts at the checkpoint's step count and ends at
    the requested total; a temporary left by a write cut short is cleaned up."""
    out, steps = tmp_path / "models", 384
    ckpt = out / "ppo_counts_s0.ckpt"
    env = {**os.environ, "MUJOCO_GL": "egl"}
    proc = subprocess.Popen(_command(out, steps), cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while not ckpt.is_file() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert ckpt.is_file(), f"no checkpoint before the run ended: {proc.poll()}, {proc.stderr.read1()!r}"
        os.kill(proc.pid, signal.SIGKILL)
        assert proc.wait(timeout=30) == -signal.SIGKILL
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stdout.close()
        proc.stderr.close()
    assert not (out / "ppo_counts_s0.json").exists()  # it did not finish
    with zipfile.ZipFile(ckpt) as z:  # whatever the kill cut short, the checkpoint is whole
        at = json.loads(z.read("run.json"))["num_timesteps"]
    assert 0 < at < steps and at % 32 == 0
    stale = out / f".{ckpt.name}.{2 ** 22 + 12345}.dead.tmp"  # a pid above Linux's pid_max: no such process
    stale.write_bytes(b"PK\x03\x04 a write cut short")
    done = subprocess.run(_command(out, steps), cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert f"continued from the checkpoint at {at} steps; {steps} steps" in done.stdout
    meta = json.loads((out / "ppo_counts_s0.json").read_text())
    assert meta["env_id"] == ENV_ID and meta["timesteps"] == steps
    first, second = meta["sessions"]
    assert (first["start_step"], first["end_step"]) == (0, at)
    assert (second["start_step"], second["end_step"], second["resumed"], second["env_state"]) == \
        (at, steps, True, "restored")
    assert meta["command"] == " ".join(["python", "-m", "selfhelp_env.agents.train", *_command(out, steps)[3:]])
    assert not stale.exists()
    from selfhelp_env.agents import train  # the third time (in this process): nothing more to do

    assert train.main(_command(out, steps)[3:]) == 0
    assert "ppo_counts_s0: already trained (384 steps" in capsys.readouterr().out
    assert json.loads((out / "ppo_counts_s0.json").read_text())["sessions"] == meta["sessions"]


@pytest.mark.parametrize("extra, word", [
    (["--checkpoint-every", "601"], "--checkpoint-every=601.0 is out of range"),
    (["--checkpoint-every", "-1"], "--checkpoint-every=-1.0 is out of range"),
    (["--pool", "heldout"], "--pool"),
    (["--env", "v3", "--budget", "none"], "--budget=none"),
])
def test_bad_training_options_fail_at_once_naming_them(tmp_path, capsys, extra, word):
    from selfhelp_env.agents import train

    out = tmp_path / "m"
    code = train.main(["--preset", "tiny", "--source", "synthetic", "--pool", "0-1", "--out", str(out), *extra])
    err = capsys.readouterr().err.strip()
    assert code == 2 and word in err and len(err.splitlines()) == 1
    assert not out.exists()


def test_help_names_every_default_and_a_whole_description(capsys):
    from selfhelp_env.agents import train

    with pytest.raises(SystemExit):
        train.main(["--help"])
    text = capsys.readouterr().out
    assert "(default v3)" in text and "SamplingSet-v1, -v2 or -v3, resuming from checkpoints." in " ".join(text.split())
    parser_help = text.split("options:")[1]
    blocks = [b for b in parser_help.split("\n  -") if b.strip() and not b.lstrip().startswith("h, --help")]
    missing = [b.split()[0] for b in blocks if "default" not in b and "ignored" not in b]
    assert not missing, missing
