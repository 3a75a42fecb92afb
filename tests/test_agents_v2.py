"""Agents on SamplingSet-v2: episodes for every agent type (masks, recurrent states, episode
starts), training on training journeys only, the learning-curve step rule, the comparison's
statistics and criteria against independent computations, the compare command and the
leaderboard pipeline end to end (synthetic tiny, restarted), and the real tiny journey of the
fixture (``tiny_scenario``)."""

from __future__ import annotations

import argparse
import json
import time

import gymnasium as gym
import numpy as np
import pytest

import selfhelp_env  # noqa: F401  (registers the envs)

TORCH_WORKER = pytest.mark.xdist_group("torch")
ENV_ID = "SelfHelp/SamplingSet-v2"
SYN = dict(preset="tiny", source="synthetic", n_steps=3)


class _Spy:
    """A policy that records what rollouts pass it: the recurrent state it gets back, episode
    starts and (when mask-aware) the action masks; it plays the first allowed value of each head."""

    def __init__(self, env, masks: bool) -> None:
        self.env = env.unwrapped
        if masks:
            self.action_masks_fn = True
        self.seen: list[tuple] = []

    def predict(self, observation, state=None, episode_start=None, deterministic=True, action_masks=None):
        self.seen.append((state, bool(np.asarray(episode_start).ravel()[0]), action_masks))
        m = self.env.action_masks() if action_masks is None else action_masks
        heads = np.split(m, np.cumsum(self.env.action_space.nvec)[:-1])
        a = np.array([int(np.flatnonzero(h).max()) for h in heads])  # the largest allowed value of each head
        return a, (0 if state is None else state + 1)


@pytest.mark.parametrize("mode", ["counts", "select"])
def test_journey_rollouts_pass_masks_states_and_episode_starts(mode):
    from selfhelp_env.agents import references
    from selfhelp_env.agents.rollout import JourneyRecord, run_episode

    env = gym.make(ENV_ID, action_mode=mode, scenario_seeds="0-1", **SYN)
    u = env.unwrapped
    spy = _Spy(env, masks=True)
    masks = []
    orig = u.action_masks
    u.action_masks = lambda: masks.append(orig()) or masks[-1]  # what the env gave, step by step
    rec = run_episode(env, spy, 4, agent="spy", options={"scenario_seed": 1})
    assert isinstance(rec, JourneyRecord) and rec.scenario_seed == 1 and len(rec.rewards) == 3
    assert [s for s, _, _ in spy.seen] == [None, 0, 1]  # the recurrent state comes back
    assert [b for _, b, _ in spy.seen] == [True, False, False]  # episode_start at the first step only
    assert len(masks) == 3 and all(np.array_equal(m, g) for (_, _, m), g in zip(spy.seen, masks, strict=True))  # the env's masks
    assert np.isclose(rec.episode_return, sum(rec.rewards))
    assert np.allclose(rec.rewards, np.subtract(rec.reward_metric, rec.reward_cost))
    assert np.allclose(rec.reward_cost, u.sample_cost * np.asarray(rec.n_added))
    assert len(rec.metric) == 4 and rec.journey_metric == rec.metric[-1]
    # a policy without masks is not given any; the references' runner is the same rollout
    plain = _Spy(env, masks=False)
    again = references.run_episode(env, plain, 4, 1, agent="spy")
    assert all(m is None for _, _, m in plain.seen) and again.rewards == rec.rewards


def test_training_on_v2_takes_training_journeys_only(capsys):
    from selfhelp_env.agents import train
    from selfhelp_env.sweep import add_arguments, tasks_from_args

    t = time.perf_counter()
    with pytest.raises(ValueError, match=r"journeys \[1000\] outside the training split"):
        train.train("ppo", {**SYN, "scenario_seeds": [0, 1000]}, 10, env_id=train.ENV_ID_V2)
    assert time.perf_counter() - t < 1.0  # refused before any import or env
    assert train.main(["--env", "v2", "--preset", "tiny", "--source", "synthetic", "--pool", "unseen",
                       "--out", "/proc/never"]) == 2
    assert "--pool" in capsys.readouterr().err
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    tasks, _ = tasks_from_args(parser.parse_args(["train", "--env", "v2", "--preset", "tiny", "--source", "synthetic",
                                                  "--seeds", "0-1", "--out", "/tmp/never-written"]))
    assert sorted({(t.params["algo"], t.params["env_id"]) for t in tasks}) == sorted(
        (a, ENV_ID) for a in ("ppo", "maskable_ppo", "recurrent_ppo"))
    assert len(tasks) == 6 and all(t.params["env_kwargs"]["scenario_seeds"] == list(range(16)) for t in tasks)
    v1, _ = tasks_from_args(parser.parse_args(["train", "--preset", "tiny", "--source", "synthetic", "--seeds", "0",
                                               "--out", "/tmp/never-written"]))
    assert sorted(t.params["algo"] for t in v1) == ["a2c", "maskable_ppo", "ppo"]  # v1's default is unchanged
    with pytest.raises(ValueError, match="--pool"):
        tasks_from_args(parser.parse_args(["train", "--env", "v2", "--preset", "tiny", "--source", "synthetic",
                                           "--pool", "990-1001", "--out", "/tmp/never-written"]))


def test_step_counts_follow_the_pilot_curves():
    from selfhelp_env.agents.curves import step_counts

    models = {"a": {"algo": "ppo", "plateau_step": 13_500}, "b": {"algo": "ppo", "plateau_step": 8_000},
              "c": {"algo": "recurrent_ppo", "plateau_step": 2_000}, "d": {"algo": "maskable_ppo", "plateau_step": None}}
    assert step_counts({"models": models}) == {"ppo": 17_000, "recurrent_ppo": 3_000}  # latest plateau x 1.25, up
    assert step_counts({"models": models}, multiple=64) == {"ppo": 16_896, "recurrent_ppo": 2_560}
    assert step_counts({"models": {"x": {"algo": "ppo", "plateau_step": 10}}}) == {"ppo": 1000}  # at least one multiple


def test_split_statistics_against_an_independent_computation():
    """The per-split numbers from hand-made episode returns: the reference is the best privileged
    return per episode, scores are normalised per journey (random 0, reference 1), the paired
    difference is per step, and the criteria follow their rules."""
    from selfhelp_env.agents.compare import journeys as C
    from selfhelp_env.agents.rollout import JourneyRecord

    rng = np.random.default_rng(3)
    journeys, E, n = [1000, 1001, 1002, 1003], 3, 4
    base = rng.normal(200, 20, len(journeys))[:, None]
    level = {"paper": 1.0, "random": 0.0, "best_constant": 3.0, "best_schedule": 4.0, "heuristic": 5.0,
             "grid_oracle": 9.0, "greedy": 7.0, "receding": 8.0}
    runs = C.reference_runs([1, 2, 0, 2], [[1, 2, 0, 2]] * n, 2)
    ret: dict[str, np.ndarray] = {}
    records = {}
    for r in runs:
        m = base + level[r.agent] * n + rng.normal(0, 0.5, (len(journeys), E))
        if r.agent == "greedy":
            m[0, 0] = 10_000.0  # greedy wins one episode
        ret.setdefault(r.agent, []).append(m)
        records[r.label] = {j: [JourneyRecord(r.label, j, e, float(m[i, e]), 0.5, n_queries=[1] * n, n_samples=[2] * n,
                                              n_added=[1] * n, n_dropped=[0] * n, n_removed=[0] * n,
                                              sampling_set_size=[3] * (n + 1))
                                for e in range(E)] for i, j in enumerate(journeys)}
    s = C.split_statistics(records, runs, journeys, list(range(E)), n, reps=200, seed=0)
    ref = np.maximum.reduce([ret[p][0] for p in ("grid_oracle", "greedy", "receding")])
    assert np.allclose(s["raw_returns"]["reference"][0], ref) and ref[0, 0] == 10_000.0
    lo, hi = np.mean(ret["random"], axis=(0, 2)), ref.mean(axis=1)
    expect = (ret["heuristic"][0].mean(axis=1) - lo) / (hi - lo)
    assert np.allclose(s["scores"]["heuristic"][0], expect)
    assert np.allclose(np.mean(s["scores"]["random"], axis=0), 0) and np.allclose(s["scores"]["reference"], 1)
    a = s["agents"]
    assert list(a) == list(C.REFERENCE_NAMES)
    assert np.isclose(a["heuristic"]["raw_return_per_step"], ret["heuristic"][0].mean() / n)
    assert a["heuristic"]["raw_return_per_step_ci_low"] <= a["heuristic"]["raw_return_per_step"] <= \
        a["heuristic"]["raw_return_per_step_ci_high"]
    for x in a:
        for y in a:
            assert (f"prob_improvement_vs_{y}" in a[x]) == (x != y)
    assert a["heuristic"]["prob_improvement_vs_best_schedule"] == 1.0
    d = s["reference_minus_best_schedule_points"]
    assert np.isclose(d["mean"], ((ref - ret["best_schedule"][0]) / n).mean()) and d["ci_low"] <= d["mean"] <= d["ci_high"]
    assert s["privileged"]["greedy"]["best_share"] == pytest.approx(1 / 12)
    c = s["criteria"]
    assert c["heuristic_beats_best_schedule"]["holds"] and c["reference_leads_best_schedule"]["holds"]
    assert c["headroom_best_schedule"]["holds"] == (a["best_schedule"]["iqm"] <= 0.6)
    assert not c["sample_size"]["holds"] and c["sample_size"]["journeys"] == 4
    both = C.combined_criteria({"heldout": s, "unseen": {**s, "criteria": {**c, "heuristic_beats_best_schedule": {
        **c["heuristic_beats_best_schedule"], "holds": False}}}})
    assert both["heuristic_beats_best_schedule"]["holds"] is False and both["reference_leads_best_schedule"]["holds"]
    assert C.verdict_beats(0.7, 0.55, 0.8) == "beats" and C.verdict_beats(0.3, 0.2, 0.45) == "loses"
    assert C.verdict_beats(0.6, 0.45, 0.7) == "not shown"


def test_splits_and_bad_compare_arguments_are_refused_before_work(tmp_path):
    from selfhelp_env.agents import compare
    from selfhelp_env.agents.compare import journeys
    from selfhelp_env.agents.references import Tuned

    assert journeys.resolve_splits(["heldout=1000-1002", "unseen"])["unseen"] == list(range(2000, 2016))
    for bad, word in ((["train"], "held-out split"), (["heldout=2000"], "not in the heldout split"),
                      (["heldout", "heldout=1000"], "twice")):
        with pytest.raises(ValueError, match=word):
            journeys.resolve_splits(bad)
    other = tmp_path / "c.json"
    Tuned("constant", [[1, 2, 0, 2]], {}, (0,), 1, 0.0, "x").save(other)
    base = ["--env", "v2", "--preset", "tiny", "--source", "synthetic", "--out", str(tmp_path / "out")]
    for extra, word in ((["--pool", "1000"], "--splits"), (["--train-pool", "heldout"], "--train-pool"),
                        (["--reference", "random", "oracle"], "--reference"), (["--workers", "0"], "--workers"),
                        (["--schedule", str(other)], "not a 'schedule'"), (["--constant", str(tmp_path)], "--constant"),
                        (["--budget", "none"], "budget")):
        p = argparse.ArgumentParser()
        compare.add_arguments(p)
        with pytest.raises(ValueError, match=word):
            compare.run(p.parse_args(base + extra))
    assert not (tmp_path / "out").exists()


@TORCH_WORKER
def test_leaderboard_and_compare_end_to_end_on_synthetic_tiny(tmp_path, capsys):
    """The whole pipeline on synthetic tiny (two journeys per split, in one process), its
    compare.json against the raw returns it holds, a restart that redoes nothing, and the compare
    command on the same models and references giving the same numbers."""
    from selfhelp_env import cli
    from selfhelp_env.agents import leaderboard_v2

    work, out = tmp_path / "work", tmp_path / "out"
    argv = ["--preset", "tiny", "--source", "synthetic", "--n-steps", "3", "--work", str(work), "--out", str(out),
            "--train-pool", "0-1", "--splits", "heldout=1000-1001", "unseen=2000-2001", "--seeds", "0-1",
            "--pilot-timesteps", "128", "--pilot-evals", "2", "--final-evals", "1", "--eval-episodes", "1",
            "--step-multiple", "64", "--tuning-episodes", "1", "--schedule-passes", "1", "--episodes", "2",
            "--random-runs", "2", "--reps", "200", "--workers", "1"]
    assert leaderboard_v2.main(argv) == 0
    printed = capsys.readouterr().out
    assert "total    ~" in printed and "step counts" in printed
    data = json.loads((out / "compare.json").read_text())
    assert data["env_id"] == ENV_ID and data["env_kwargs"] == {"preset": "tiny", "action_mode": "counts",
                                                               "source": "synthetic", "cache_dir": None, "n_steps": 3}
    assert set(data["by_split"]) == {"heldout", "unseen"} and data["primary_split"] == "heldout"
    learnt = ("maskable_ppo", "ppo", "recurrent_ppo")
    assert list(data["agents"]) == ["paper", "random", "best_constant", "best_schedule", "heuristic", "reference",
                                    *learnt]
    assert data["agents"] == data["by_split"]["heldout"]["agents"]
    for split, s in data["by_split"].items():
        raw = {k: np.asarray(v) for k, v in s["raw_returns"].items()}
        assert raw["ppo"].shape == (2, 2, 2) and raw["random"].shape == (2, 2, 2) and raw["paper"].shape == (1, 2, 2)
        assert np.array_equal(raw["reference"][0], np.max([raw[p][0] for p in ("grid_oracle", "greedy", "receding")], 0))
        # the grid oracle holds the tuned constant and schedule as plans: never below them (the same draws)
        assert np.all(raw["grid_oracle"][0] >= np.maximum(raw["best_constant"][0], raw["best_schedule"][0]) - 1e-9)
        for name, d in s["agents"].items():
            for k in ("iqm", "raw_return_per_step"):
                assert d[f"{k}_ci_low"] - 1e-9 <= d[k] <= d[f"{k}_ci_high"] + 1e-9, (split, name, k)
            assert np.isclose(d["raw_return_mean"], raw[name].mean()) and d["runs"] == raw[name].shape[0]
            assert {f"prob_improvement_vs_{o}" for o in s["agents"] if o != name} <= set(d)
        assert s["agents"]["reference"]["iqm"] == 1.0
        diff = s["reference_minus_best_schedule_points"]
        assert np.isclose(diff["mean"], ((raw["reference"][0] - raw["best_schedule"][0]) / 3).mean())
        for a in learnt:
            assert s["criteria"][f"{a}_vs_best_schedule"]["verdict"] in ("beats", "loses", "not shown")
    crit = data["criteria"]
    assert {"headroom_best_constant", "headroom_best_schedule", "reference_leads_best_schedule",
            "heuristic_beats_best_schedule", "sample_size", "ppo_vs_paper"} <= set(crit)
    assert crit["sample_size"]["holds"] is False and data["at_defaults"] is False  # n_steps was set
    lb = data["leaderboard"]
    assert lb["step_counts"] == json.loads((work / "pilot_curves.json").read_text())["step_counts"]
    assert set(lb["step_counts"]) == set(learnt) and all(v % 64 == 0 for v in lb["step_counts"].values())
    assert lb["command"].startswith("python -m selfhelp_env.agents.leaderboard_v2 ") and "--n-steps 3" in lb["command"]
    metas = [json.loads(p.read_text()) for p in (work / "models").glob("*.json")]
    assert sorted((m["algo"], m["seed"]) for m in metas) == sorted((a, s) for a in learnt for s in (0, 1))
    assert all(m["timesteps_requested"] == lb["step_counts"][m["algo"]] and m["pool"] == [0, 1] for m in metas)
    assert {m["algo"]: m["action_mode"] for m in metas} == {"ppo": "counts", "maskable_ppo": "select",
                                                          "recurrent_ppo": "counts"}
    assert list((work / "models" / "tb").glob("recurrent_ppo_counts_s1_*/events.out.tfevents.*"))
    for name in ("best_constant.json", "best_schedule.json", "pilot_curves.json", "learning_curves.json",
                 "compare.md", "heldout/intervals.png", "unseen/profiles.png"):
        assert (out / name).stat().st_size > 100, name
    # a restart redoes nothing: same files, same numbers
    stamps = {p: p.stat().st_mtime_ns for p in [*work.rglob("*.zip"), *(work / "episodes").rglob("*.json")]}
    assert leaderboard_v2.main(argv) == 0
    assert "all trained before" in capsys.readouterr().out
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps
    assert json.loads((out / "compare.json").read_text())["agents"] == data["agents"]
    # the compare command on the same models and tuned references: the same episodes, the same numbers
    cmp = tmp_path / "cmp"
    assert cli.main(["compare", "--env", "v2", "--preset", "tiny", "--source", "synthetic", "--n-cycles", "3",
                     "--splits", "heldout=1000-1001", "unseen=2000-2001", "--train-pool", "0-1",
                     "--models", str(work / "models"), "--constant", str(work / "best_constant.json"),
                     "--schedule", str(work / "best_schedule.json"), "--episodes", "2", "--random-runs", "2",
                     "--reps", "200", "--out", str(cmp)]) == 0
    again = json.loads((cmp / "compare.json").read_text())
    assert again["agents"] == data["agents"] and again["criteria"] == data["criteria"]
    assert len(list((cmp / "episodes").rglob("j*.json"))) == 15 * 4  # (run, journey) files


@TORCH_WORKER
@pytest.mark.tiny_scenario
def test_the_real_tiny_journey(request, tiny_cache, tmp_path, capsys):
    """On the fixture's journey (0, a training journey): tuning, the three algorithms and every
    reference play on real arrays through the comparison's machinery; the leaderboard refuses
    held-out journeys that are not built, naming the build command, at once and creating nothing."""
    request.getfixturevalue("tiny_scenario")
    from selfhelp_env.agents import leaderboard_v2, references
    from selfhelp_env.agents.compare import journeys as C
    from selfhelp_env.agents.train import MODES, train
    from selfhelp_env.scenario import ScenarioPool

    ScenarioPool("tiny", [0], cache=tiny_cache)  # the pool entry of the cached scenario (no rendering)
    kw = dict(preset="tiny", source="scenario", cache_dir=str(tiny_cache))
    env = gym.make(ENV_ID, **kw, scenario_seeds=[0])
    n = env.unwrapped.n_steps
    grid = references.action_grid(env, (0, 2, 5), (5, 10), (0,), None)
    constant = references.tune_constant(kw, [0], 1, grid=grid)
    schedule = references.tune_schedule(kw, [0], 1, grid=grid, start=constant.actions[0], passes=1)
    assert len(schedule.actions) == n and schedule.mean_return >= constant.mean_return - 1e-9
    runs = C.reference_runs(constant.actions[0], schedule.actions, 1)
    for algo in ("ppo", "maskable_ppo", "recurrent_ppo"):
        train(algo, {**kw, "scenario_seeds": [0]}, 32, 0, env_id=ENV_ID, out=tmp_path / "m", progress=False,
              tensorboard=False, hyperparams={"n_steps": 32, "batch_size": 32, "n_epochs": 1})
    for algo in ("ppo", "maskable_ppo", "recurrent_ppo"):  # played on their training journey: the machinery only
        path = tmp_path / "m" / f"{algo}_{MODES[algo]}_s0.zip"
        runs.append(C.Run(algo, path.stem, "model", MODES[algo],
                          {"path": str(path), "algo": algo, "seed": 0, "mtime_ns": path.stat().st_mtime_ns}))
    recs = C.evaluate(runs, kw, [0], [0, 1])
    s = C.split_statistics(recs, runs, [0], [0, 1], n, reps=200)
    assert set(s["agents"]) == {*C.REFERENCE_NAMES, "ppo", "maskable_ppo", "recurrent_ppo"}
    for r in runs:
        for rec in recs[r.label][0]:
            assert len(rec.rewards) == n and np.isfinite(rec.episode_return) and rec.scenario_seed == 0
            assert all(q <= env.unwrapped.n_candidates for q in rec.n_queries)
    assert np.all(np.asarray(s["raw_returns"]["grid_oracle"]) >= np.asarray(s["raw_returns"]["best_schedule"]) - 1e-9)
    # the leaderboard's check: held-out journeys of the tiny world are not in the cache
    work = tmp_path / "lb"
    t = time.perf_counter()
    code = leaderboard_v2.main(["--preset", "tiny", "--cache-dir", str(tiny_cache), "--train-pool", "0",
                                "--splits", "heldout=1000", "--work", str(work), "--out", str(work / "out")])
    err = capsys.readouterr().err
    assert code == 2 and time.perf_counter() - t < 1.0
    assert "selfhelp build --preset tiny --seeds 1000" in err and len(err.strip().splitlines()) == 1
    assert not work.exists()


@pytest.mark.parametrize("version", ["v2", "v3"])
def test_a_model_trained_outside_the_training_journeys_is_refused(version, tmp_path):
    from selfhelp_env import ENV_IDS
    from selfhelp_env.agents.evaluation import trained_models

    kw = {"preset": "tiny", "source": "synthetic", "action_mode": "counts", "cache_dir": None}
    (tmp_path / "ppo_counts_s0.zip").write_bytes(b"")
    meta = {"algo": "ppo", "env_id": ENV_IDS[version], "env_kwargs": {**kw, "scenario_seeds": [2005]},
            "pool": [2005], "seed": 0}
    (tmp_path / "ppo_counts_s0.json").write_text(json.dumps(meta))
    with pytest.raises(ValueError, match="training journeys only"):
        trained_models(tmp_path, kw, [1001], env_id=ENV_IDS[version])
    meta["env_kwargs"]["scenario_seeds"] = meta["pool"] = [3]
    (tmp_path / "ppo_counts_s0.json").write_text(json.dumps(meta))
    assert [p.name for p, _ in trained_models(tmp_path, kw, [1001], env_id=ENV_IDS[version])] == ["ppo_counts_s0.zip"]


@TORCH_WORKER
def test_a_model_trained_observing_shifts_is_its_own_agent_played_with_its_observation(tmp_path, capsys):
    """``train --observe-shifts`` records the option; the comparison accepts the model in the
    compared setting without it, names it ``ppo+shifts`` and plays it with the shifts observed."""
    from selfhelp_env.agents import train
    from selfhelp_env.agents.compare import journeys

    v3 = "SelfHelp/SamplingSet-v3"
    argv = ["--env", "v3", "--preset", "tiny", "--source", "synthetic", "--n-cycles", "3", "--pool", "0-1",
            "--timesteps", "64", "--hp", "n_steps=32", "batch_size=32", "--out", str(tmp_path), "--observe-shifts"]
    assert train.main(argv) == 0
    meta = json.loads((tmp_path / "ppo_counts_s0.json").read_text())
    assert meta["env_kwargs"]["observe_shifts"] is True
    kw = {"preset": "tiny", "source": "synthetic", "action_mode": "counts", "cache_dir": None, "n_steps": 3}
    (run,) = journeys.model_runs(tmp_path, kw, [1000], env_id=v3)
    assert (run.agent, run.params["observation"]) == ("ppo+shifts", {"observe_shifts": True})
    (record,) = journeys.play(run.to_dict(), kw, 1000, [0])
    assert record["agent"] == "ppo_counts_s0" and len(record["rewards"]) == 3
    capsys.readouterr()
    assert train.main([*argv[:-1], "--env", "v1", "--observe-shifts"]) == 2
    assert "--observe-shifts: SamplingSet-v1 has no such observation" in capsys.readouterr().err
