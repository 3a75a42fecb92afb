"""selfhelp_env.agents: the paper and random policies, rollouts, SB3 training and the comparison (tiny, synthetic
backend: the agent machinery does not depend on the simulated worlds)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import selfhelp_env  # noqa: F401
from selfhelp_env.agents import PaperPolicy, RandomPolicy
from selfhelp_env.agents.rollout import run_episode

ROOT = Path(__file__).resolve().parents[1]

ENV_ID = "SelfHelp/SamplingSet-v0"
KW = dict(preset="tiny", source="synthetic")


@pytest.mark.parametrize("mode", ["counts", "select"])
def test_paper_policy_is_k_most_novel_n_samples(mode):
    env = gym.make(ENV_ID, action_mode=mode, **KW)
    obs, _ = env.reset(seed=0)
    a, _ = PaperPolicy(env).predict(obs)
    assert env.action_space.contains(a)
    cand = env.unwrapped.evolution.candidates(5)[0]  # section 0 against the initial sampling set
    _, _, _, _, info = env.step(a)
    assert info["n_queries"] == 5 and info["n_samples"] == 10  # tiny preset: k = 5, n = 10
    assert info["queries"] == tuple(cand.tolist())  # the 5 most novel of section 0, most novel first


def test_random_policy_respects_masks_and_is_seeded():
    env = gym.make(ENV_ID, action_mode="select", n_candidates=25, **KW)
    obs, _ = env.reset(seed=0)
    p1, p2 = RandomPolicy(env, seed=4), RandomPolicy(env, seed=4)
    for _ in range(20):
        a1, a2 = p1.predict(obs)[0], p2.predict(obs)[0]
        assert np.array_equal(a1, a2) and env.action_space.contains(a1)
        assert not a1[20:25].any()  # the padded candidates (sections hold 20 images) are never chosen


def test_run_episode_record_is_consistent():
    env = gym.make(ENV_ID, sample_cost=1e-3, **KW)
    rec = run_episode(env, PaperPolicy(env), reset_seed=3, agent="paper")
    assert len(rec.metric) == 1 + env.unwrapped.n_cycles
    assert np.isclose(rec.episode_return, rec.metric[-1] - rec.metric[0] - 1e-3 * sum(rec.n_added))
    assert rec.final_size == 1 + sum(rec.n_added)


def test_ppo_and_maskable_ppo_train_and_act(tmp_path):
    from selfhelp_env.agents.train import load_model, train

    model, meta = train("ppo", dict(KW, action_mode="counts"), 128, [0], n_envs=1, vec="dummy", out=tmp_path,
                        progress=False, hyperparams={"n_steps": 64, "batch_size": 32})
    assert meta["timesteps"] >= 128 and (tmp_path / "ppo_counts.zip").exists()
    loaded, meta2 = load_model(tmp_path / "ppo_counts.zip")
    env = gym.make(ENV_ID, **KW)
    obs, _ = env.reset(seed=0)
    a, _ = loaded.predict(obs, deterministic=True)
    assert env.action_space.contains(np.asarray(a)) and meta2["algo"] == "ppo"
    m, _ = train("maskable_ppo", dict(KW, action_mode="select", n_candidates=25), 64, [0], n_envs=1,
                 vec="dummy", progress=False, hyperparams={"n_steps": 64, "batch_size": 32})
    envs = gym.make(ENV_ID, action_mode="select", n_candidates=25, **KW)
    obs, _ = envs.reset(seed=0)
    a, _ = m.predict(obs, action_masks=envs.unwrapped.action_masks(), deterministic=False)
    assert not np.asarray(a)[20:25].any()


def test_compare_writes_table_plot_and_json(tmp_path):
    from selfhelp_env.agents import compare

    parser = __import__("argparse").ArgumentParser()
    compare.add_arguments(parser)
    args = parser.parse_args(
        ["--preset", "tiny", "--source", "synthetic", "--train-timesteps", "128", "--train", "a2c",
         "--n-envs", "1", "--heldout-seeds", "5", "6", "--episodes", "2", "--out", str(tmp_path)]
    )
    assert compare.run(args) == 0
    md = (tmp_path / "compare.md").read_text()
    data = json.loads((tmp_path / "compare.json").read_text())
    tuned = "tuned(k={k},n={n})".format(**data["models"]["tuned"])
    for name in ("paper", "random", "a2c", tuned):
        assert f"| {name} | 4 |" in md
    assert set(data["summary"]) == {"paper", "random", "a2c", tuned}
    assert "a2c" in data["paired_vs_tuned"] and "the tuned constant" in md
    assert all(np.isfinite(e["episode_return"]) for eps in data["episodes"].values() for e in eps)
    assert {e["scenario_seed"] for e in data["episodes"]["paper"]} == {5, 6}
    assert (tmp_path / "compare.png").stat().st_size > 10_000
    bad = parser.parse_args(["--preset", "tiny", "--source", "synthetic", "--train-timesteps", "10",
                             "--train-seeds", "5", "--heldout-seeds", "5", "--out", str(tmp_path)])
    with pytest.raises(ValueError, match="overlap"):
        compare.run(bad)


def test_baseline_command(tmp_path, capsys):
    from selfhelp_env.agents import paper_policy

    parser = __import__("argparse").ArgumentParser()
    paper_policy.add_arguments(parser)
    args = parser.parse_args(["--preset", "tiny", "--source", "synthetic", "--episodes", "2", "--out", str(tmp_path)])
    assert paper_policy.run(args) == 0
    out = json.loads((tmp_path / "baseline.json").read_text())
    assert len(out["episodes"]) == 2 and len(out["episodes"][0]["cycles"]) == 4
    assert (tmp_path / "baseline_pr.png").exists()
    assert "| cycle | queries | added |" in capsys.readouterr().out


def test_agents_scripts_are_thin_and_not_installed():
    """``python -m agents.paper_policy`` runs from the checkout without runpy's RuntimeWarning, and
    the installed distribution does not ship a top-level package named ``agents``."""
    r = subprocess.run([sys.executable, "-W", "error::RuntimeWarning", "-m", "agents.paper_policy", "--help"],
                       cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "RuntimeWarning" not in r.stderr and "--preset" in r.stdout
    import tomllib

    include = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]["find"]["include"]
    assert include == ["selfhelp_env*"]
