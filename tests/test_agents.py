"""selfhelp_env.agents: the paper and random policies, rollouts, SB3 training and the comparison (tiny, synthetic
backend: the agent machinery does not depend on the simulated worlds)."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import selfhelp_env
from selfhelp_env.agents import PaperPolicy, RandomPolicy
from selfhelp_env.agents.rollout import run_episode

# tests that import torch (stable-baselines3) or rliable run on one xdist worker: the imports cost
# seconds in each process
TORCH_WORKER = pytest.mark.xdist_group("torch")

ROOT = Path(__file__).resolve().parents[1]

ENV_ID = "SelfHelp/SamplingSet-v0"
V1 = "SelfHelp/SamplingSet-v1"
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


@TORCH_WORKER
def test_ppo_trains_on_the_real_tiny_pool_and_saves_its_configuration(tmp_path, tiny_towns_scenario, tiny_cache):
    from selfhelp_env.agents.train import load_model, train

    kw = {"preset": "tiny", "scenario_seeds": [0], "cache_dir": str(tiny_cache)}
    model, meta = train("ppo", kw, 64, 3, env_id=V1, out=tmp_path, eval_freq=32, eval_episodes=2,
                        progress=False, hyperparams={"n_steps": 32, "batch_size": 32})
    assert (tmp_path / "ppo_counts_s3.zip").exists() and meta["timesteps"] >= 64
    saved = json.loads((tmp_path / "ppo_counts_s3.json").read_text())
    assert saved["algo"] == "ppo" and saved["seed"] == 3 and saved["action_mode"] == "counts"
    assert saved["hyperparams"]["n_steps"] == 32 and saved["hyperparams"]["learning_rate"] == 1e-3
    assert saved["env_kwargs"] == {**kw, "action_mode": "counts"} and saved["pool"] == [0] and saved["env_id"] == V1
    assert saved["package_version"] == selfhelp_env.__version__ and "git_commit" in saved
    assert saved["env_resolved"]["budget"] == gym.make(V1, **kw).unwrapped.budget
    assert saved["eval"]["timesteps"] == [32, 64] and all(np.isfinite(saved["eval"]["mean_return"]))
    assert list((tmp_path / "tb").glob("ppo_counts_s3_*/events.out.tfevents.*"))  # SB3's tensorboard_log
    loaded, meta2 = load_model(tmp_path / "ppo_counts_s3.zip")
    env = gym.make(V1, **kw)
    obs, _ = env.reset(seed=0)
    a, _ = loaded.predict(obs, deterministic=True)
    assert env.action_space.contains(np.asarray(a)) and meta2["seed"] == 3
    assert np.array_equal(a, model.predict(obs, deterministic=True)[0])
    from selfhelp_env.agents import curves

    assert curves.main([str(tmp_path), "--out", str(tmp_path / "lc.json")]) == 0
    lc = json.loads((tmp_path / "lc.json").read_text())["models"]["ppo_counts_s3"]
    assert lc["timesteps"] == [32, 64] and lc["plateau_step"] in (32, 64)
    assert np.allclose(lc["mean_return"], saved["eval"]["mean_return"]) and (tmp_path / "lc.png").exists()


@TORCH_WORKER
def test_maskable_ppo_selects_within_masks_and_bad_arguments_are_refused():
    from selfhelp_env.agents.train import train

    kw = {"preset": "tiny", "source": "synthetic", "scenario_seeds": [0, 1]}
    m, meta = train("maskable_ppo", kw, 32, 0, env_id=V1, progress=False, hyperparams={"n_steps": 32, "batch_size": 32})
    assert meta["action_mode"] == "select"
    env = gym.make(V1, action_mode="select", **kw)
    obs, _ = env.reset(seed=0)
    for _ in range(3):
        mask = env.unwrapped.action_masks()
        a, _ = m.predict(obs, action_masks=mask, deterministic=False)
        flat = np.concatenate([np.eye(n, dtype=bool)[v] for n, v in zip(env.action_space.nvec, a, strict=True)])
        assert not (flat & ~mask).any()  # only allowed choices
        obs, *_ = env.step(a)
    with pytest.raises(ValueError, match="algo"):
        train("dqn", kw, 10, env_id=V1)
    with pytest.raises(ValueError, match="timesteps"):
        train("ppo", kw, 0, env_id=V1)
    with pytest.raises(ValueError, match="bogus"):
        train("a2c", kw, 10, env_id=V1, hyperparams={"bogus": 1})


def test_plateau_step_reads_the_smoothed_curve():
    from selfhelp_env.agents.train import plateau_step, smooth

    t = np.arange(1, 21) * 1000
    curve = np.minimum(np.arange(20), 8) / 8.0  # rises until the 9th evaluation, then flat
    assert np.allclose(smooth([1, 2, 3, 4], 2), [1, 1.5, 2.5, 3.5])
    p = plateau_step(t, curve, window=1, frac=0.9)
    assert p == 9000  # 0.9 of the rise is first reached at value 1.0 (8/8) -> index 8
    assert plateau_step(t, curve, window=5) > p  # smoothing delays it
    assert plateau_step(t, np.zeros(20)) == 1000 and plateau_step([], []) is None


@TORCH_WORKER
def test_probability_of_improvement_is_rliables():
    from rliable import metrics

    from selfhelp_env.agents.scores import probability_of_improvement

    rng = np.random.default_rng(0)
    for shape_x, shape_y in (((5, 8), (3, 8)), ((1, 4), (5, 4)), ((5, 3), (5, 3))):
        x = rng.integers(0, 4, shape_x).astype(float)  # ties on purpose
        y = rng.integers(0, 4, shape_y).astype(float)
        assert np.isclose(probability_of_improvement(x, y), metrics.probability_of_improvement(x, y))
    assert probability_of_improvement(x, x) == 0.5


def test_probability_of_improvement_interval_resamples_the_tasks():
    """Between two agents of one run each, the interval comes from the tasks: it has width when
    the per-task outcomes differ, holds the point estimate, is reproducible under a seed, and
    narrows with more tasks; one agent ahead on every task gives [1, 1]."""
    from selfhelp_env.agents.scores import probability_of_improvement, probability_of_improvement_interval

    x = np.array([[1.0, 0.0, 1.0, 1.0, 0.0, 1.0, 1.0, 1.0]])
    y = np.full((1, 8), 0.5)
    lo, hi = probability_of_improvement_interval(x, y, 2000, np.random.default_rng(3))
    assert lo < probability_of_improvement(x, y) == 0.75 < hi and hi - lo > 0.3
    assert (lo, hi) == probability_of_improvement_interval(x, y, 2000, np.random.default_rng(3))
    lo4, hi4 = probability_of_improvement_interval(np.tile(x, 4), np.tile(y, 4), 2000, np.random.default_rng(3))
    assert hi4 - lo4 < hi - lo  # four times the tasks (runs resampled within each)
    assert probability_of_improvement_interval(y + 1, y, 500, np.random.default_rng(0)) == (1.0, 1.0)
    rng = np.random.default_rng(1)  # runs within a task are resampled too: one task, spread runs
    a, b = rng.normal(size=(5, 1)), rng.normal(size=(5, 1))
    lo1, hi1 = probability_of_improvement_interval(a, b, 2000, np.random.default_rng(0))
    assert lo1 < probability_of_improvement(a, b) < hi1
    with pytest.raises(ValueError, match="same tasks"):
        probability_of_improvement_interval(x, np.zeros((1, 7)))


@TORCH_WORKER
def test_normalise_and_rliable_summary():
    from selfhelp_env.agents.scores import normalise, rliable_summary

    rng = np.random.default_rng(1)
    base = rng.normal(0, 1, 6)  # per-task difficulty
    raw = {"random": base + rng.normal(0, 0.05, (4, 6)), "oracle": (base + 1)[None], "paper": (base + 0.3)[None],
           "constant": (base + 0.5)[None], "learnt": base + 0.8 + rng.normal(0, 0.05, (5, 6))}
    scores, info = normalise(raw)
    assert np.allclose(scores["oracle"], 1) and np.isclose(scores["random"].mean(), 0)
    assert np.allclose(scores["paper"], 0.3, atol=0.1) and info["dropped_tasks"] == []
    s = rliable_summary(scores, reps=200, seed=0)
    assert s == rliable_summary(scores, reps=200, seed=0)  # seeded bootstrap
    for n, d in s.items():
        assert d["iqm_ci_low"] <= d["iqm"] <= d["iqm_ci_high"], n
        assert np.isclose(d["optimality_gap"], 1 - d["mean"], atol=1e-9)  # every score <= 1 here but the oracle's
    assert s["oracle"]["iqm"] == 1 and s["oracle"]["iqm_ci_low"] == 1
    assert abs(s["random"]["iqm"]) < 0.05 and s["random"]["prob_improvement_vs_paper"] == 0
    assert s["learnt"]["prob_improvement_vs_paper"] == 1 and s["learnt"]["prob_improvement_vs_constant"] == 1
    assert s["learnt"]["prob_improvement_vs_constant_ci_low"] <= 1 and "prob_improvement_vs_paper" not in s["paper"]
    assert s["paper"]["prob_improvement_vs_constant"] == 0 and s["constant"]["prob_improvement_vs_paper"] == 1
    flat = dict(raw, oracle=raw["random"].mean(0, keepdims=True))  # oracle == random on every task
    with pytest.raises(ValueError, match="oracle"):
        normalise(flat)
    part = dict(raw, oracle=np.where(np.arange(6) < 2, raw["random"].mean(0), base + 1)[None])
    assert normalise(part)[1]["dropped_tasks"] == [0, 1]


@TORCH_WORKER
def test_compare_command_end_to_end(tmp_path):
    """selfhelp compare on synthetic tiny pools: trained models + references -> compare.json with
    rliable's numbers for every agent, the markdown table and the plots."""
    from selfhelp_env import cli
    from selfhelp_env.agents import compare, train

    models = tmp_path / "models"
    env = ["--preset", "tiny", "--source", "synthetic"]
    assert train.main([*env, "--env", "v1", "--pool", "0,1", "--algo", "ppo", "--seeds", "0-1", "--timesteps", "32",
                       "--hp", "n_steps=32", "batch_size=32", "--out", str(models)]) == 0
    assert sorted(p.name for p in models.glob("*.zip")) == ["ppo_counts_s0.zip", "ppo_counts_s1.zip"]
    out = tmp_path / "cmp"
    args = [*env, "--env", "v1", "--pool", "1000,1001", "--train-pool", "0,1", "--models", str(models), "--episodes", "1",
            "--random-runs", "2", "--reps", "200", "--out", str(out)]
    assert cli.main(["compare", *args]) == 0
    data = json.loads((out / "compare.json").read_text())
    assert set(data["agents"]) == {"random", "paper", "constant", "oracle", "ppo"}
    for name, d in data["agents"].items():
        for k in ("iqm", "mean", "optimality_gap"):
            assert d[f"{k}_ci_low"] <= d[k] + 1e-12 and d[k] <= d[f"{k}_ci_high"] + 1e-12, (name, k)
        assert np.isfinite(d["raw_return_mean"]) and d["behaviour"]["cycles"] == d["runs"] * 2 * 3
        assert len(d["behaviour"]["by_cycle"]["novelty"]) == 3
    ppo = data["agents"]["ppo"]
    assert ppo["runs"] == 2 and ppo["tasks"] == 2
    for ref in ("paper", "constant"):
        key = f"prob_improvement_vs_{ref}"
        assert 0 <= ppo[f"{key}_ci_low"] <= ppo[key] <= ppo[f"{key}_ci_high"] <= 1
    assert data["agents"]["oracle"]["iqm"] == 1 and data["agents"]["oracle"]["optimality_gap"] == 0
    raw = data["raw_scores"]
    assert np.isclose(np.mean(raw["random"]), np.mean(data["normalisation"]["random_mean"]))
    assert json.loads((out / "constant.json").read_text())["train_seeds"] == [0, 1]
    assert "| ppo | 2 x 2 |" in (out / "compare.md").read_text()
    for png in ("intervals.png", "profiles.png", "improvement.png", "behaviour.png"):
        assert (out / png).stat().st_size > 10_000, png
    # a model trained on a held-out scenario, or in another setting, is refused before evaluation
    for bad, word in ((["--pool", "0,1", "--train-pool", "2,3"], "trained on held-out"),
                      (["--pool", "1000,1001", "--budget", "7"], "resolved budget=")):
        a = [*env, "--env", "v1", *bad, "--models", str(models), "--out", str(tmp_path / "bad")]
        with pytest.raises(ValueError, match=word):
            p = __import__("argparse").ArgumentParser()
            compare.add_arguments(p)
            compare.run(p.parse_args(a))
    # a model trained when a default resolved otherwise (e.g. the cost per image) is refused too
    meta_file = models / "ppo_counts_s1.json"
    meta = json.loads(meta_file.read_text())
    meta["env_resolved"]["sample_cost"] += 1.0
    meta_file.write_text(json.dumps(meta))
    with pytest.raises(ValueError, match="a default changed"):
        p = __import__("argparse").ArgumentParser()
        compare.add_arguments(p)
        compare.run(p.parse_args(args))
    # and so is a model trained on another env (the train command's default is the current env)
    meta["env_resolved"]["sample_cost"] -= 1.0
    meta["env_id"] = "SelfHelp/SamplingSet-v3"
    meta_file.write_text(json.dumps(meta))
    with pytest.raises(ValueError, match="trained on 'SelfHelp/SamplingSet-v3', not the compared 'SelfHelp/SamplingSet-v1'"):
        p = __import__("argparse").ArgumentParser()
        compare.add_arguments(p)
        compare.run(p.parse_args(args))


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
    import ast

    # setup.py lists the packages: those found under selfhelp_env, and the assets package data
    calls = [n for n in ast.walk(ast.parse((ROOT / "setup.py").read_text())) if isinstance(n, ast.Call)]
    finds = [ast.literal_eval(k.value) for c in calls if getattr(c.func, "id", "") == "find_packages" for k in c.keywords]
    names = [n.value for n in ast.walk(ast.parse((ROOT / "setup.py").read_text()))
             if isinstance(n, ast.Constant) and isinstance(n.value, str) and n.value.startswith("selfhelp_env.")]
    assert finds == [["selfhelp_env*"]] and names and all(n.startswith("selfhelp_env.assets") for n in names)


# ----------------------------------------------------------------------------------------------
# every agents command's options say what they do and what they default to


def _agents_commands() -> list[str]:
    """The command modules of ``selfhelp_env.agents`` (those with ``add_arguments`` and ``run``)."""
    import ast
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    out = []
    for p in sorted((root / "selfhelp_env" / "agents").rglob("*.py")):
        functions = {n.name for n in ast.parse(p.read_text()).body if isinstance(n, ast.FunctionDef)}
        if {"add_arguments", "run"} <= functions:
            name = ".".join(p.relative_to(root).with_suffix("").parts)
            out.append(name.removesuffix(".__init__"))
    return out


def _help_problems(parser) -> list[str]:
    """Options of ``parser`` without a help text, or whose help does not state their default (an
    option with a default other than ``None`` names it; a ``None`` default says what it means)."""
    import argparse

    bad = []
    for a in parser._actions:
        if isinstance(a, argparse._HelpAction):
            continue
        name = a.option_strings[0] if a.option_strings else a.dest
        text = a.help or ""
        if not text.strip():
            bad.append(f"{name}: no help")
            continue
        if a.required or not a.option_strings or isinstance(a, (argparse._StoreTrueAction, argparse._StoreFalseAction)):
            continue
        if "default" not in text.lower():
            bad.append(f"{name}: the help names no default ({a.default!r})")
            continue
        for v in a.default if isinstance(a.default, (list, tuple)) else [a.default]:
            forms = {str(v)} | ({f"{v:g}"} if isinstance(v, float) else set())
            if v is not None and not any(f in text for f in forms):
                bad.append(f"{name}: the help does not state the default {v!r}")
    return bad


@TORCH_WORKER
def test_every_agents_option_has_help_naming_its_default():
    import argparse
    import importlib

    modules = _agents_commands()
    assert {"selfhelp_env.agents.compare", "selfhelp_env.agents.budget", "selfhelp_env.agents.train",
            "selfhelp_env.agents.leaderboard_v3", "selfhelp_env.agents.best_constant"} <= set(modules)
    found = {}
    for m in modules:
        parser = argparse.ArgumentParser()
        importlib.import_module(m).add_arguments(parser)
        assert len(parser._actions) > 2, m
        found[m] = _help_problems(parser)
    assert {m: p for m, p in found.items() if p} == {}
    # the check fails on an option without help, without a default, or with a wrong one
    planted = argparse.ArgumentParser()
    planted.add_argument("--a", default=3)
    planted.add_argument("--b", default=None, help="what b is")
    planted.add_argument("--c", default=5, help="what c is (default 4)")
    planted.add_argument("--d", default="x", help="what d is (default x)")
    assert _help_problems(planted) == ["--a: no help", "--b: the help names no default (None)",
                                       "--c: the help does not state the default 5"]


# ----------------------------------------------------------------------------------------------
# compare --constant FILE: the file is checked whole, naming the flag and the file


def _constant_file(path: Path, **changes) -> Path:
    from selfhelp_env.agents.policies import ConstantChoice

    d = ConstantChoice(5, 2, "SelfHelp/SamplingSet-v1", {"preset": "tiny"}, (0, 1), 2).to_dict()
    d.update(changes)
    for k in [k for k, v in changes.items() if v is None]:
        del d[k]
    path.write_text(json.dumps(d))
    return path


@pytest.mark.parametrize("changes, why", [
    ({}, None),
    ({"k": "5"}, "k='5'"),
    ({"train_seeds": None}, "missing keys train_seeds"),
    ({"seeds": [0]}, "unknown keys seeds"),
    ({"train_seeds": [1000]}, r"tuned on held-out scenarios \[1000\]"),
    ({"n": 10_000}, "n=10000 exceeds"),
    ({"grid_return": {"1,1": "x"}}, "grid_return"),
    ({"env_id": "SelfHelp/SamplingSet-v2"}, "tuned for SelfHelp/SamplingSet-v2; allowed: a constant tuned for "
                                            "SelfHelp/SamplingSet-v1"),
    ({"env_kwargs": {"preset": "small"}}, r"tuned with preset='small' \(here 'tiny'\)"),
    ({"env_kwargs": {"preset": "tiny", "budget": 7}}, r"tuned with budget=7 \(here 50\)"),
    ({"env_kwargs": {"preset": "tiny", "action_mode": "select", "cache_dir": "/elsewhere"}}, "action_mode='select'"),
], ids=["valid", "k-string", "missing", "unknown", "held-out", "n-too-large", "grid", "other-env", "other-preset",
        "other-budget", "other-mode"])
def test_constant_file_is_checked_whole(tmp_path, changes, why):
    from selfhelp_env.agents._cli import check_constant_file

    path = _constant_file(tmp_path / "c.json", **changes)
    kw = {"preset": "tiny", "source": "synthetic", "action_mode": "counts", "cache_dir": None}
    if why is None:
        assert check_constant_file("--constant", path, [1000, 1001], kw).train_seeds == (0, 1)
        return
    with pytest.raises(ValueError, match=f"^--constant='{re.escape(str(path))}'.*{why}"):
        check_constant_file("--constant", path, [1000, 1001], kw)
