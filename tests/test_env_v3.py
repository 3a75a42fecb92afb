"""SelfHelp/SamplingSet-v3: markov journeys (the world's plan), decisions every ``interval`` images
scored online on the images they drive, the budget and cost rules, the privileged helpers
(``unit_metric``, ``set_sampling_set``), the rebuild rule and the tracking reference, frames,
and the references' tuning and comparison end to end on synthetic journeys.

Journeys come from the synthetic source (no rendering); the world's markov plans come from the
layouts alone (nothing is rendered)."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest

import selfhelp_env  # noqa: F401  (registers the envs)
from selfhelp_env.agents import references
from selfhelp_env.envs.journey_env import (
    ENV_ID_V3,
    MAX_EPISODE_STEPS,
    VERSION_KWARGS,
    JourneyEnv,
    kinds_budget_rule,
)
from selfhelp_env.world import WorldConfig
from selfhelp_env.world.journeys import MARKOV_LENGTHS, journey_plan
from selfhelp_env.world.styles import load_table

SYN = dict(preset="tiny", source="synthetic", scenario_seeds="0-3")


def make(**kw) -> JourneyEnv:
    env = gym.make(ENV_ID_V3, **{**SYN, **kw}).unwrapped
    assert isinstance(env, JourneyEnv)
    return env


def test_registration():
    spec = gym.spec(ENV_ID_V3)
    assert spec.entry_point == "selfhelp_env.envs.journey_env:JourneyEnv"
    assert spec.kwargs == VERSION_KWARGS[ENV_ID_V3] and spec.max_episode_steps == MAX_EPISODE_STEPS[ENV_ID_V3]
    assert gym.spec("SelfHelp/SamplingSet-v2").entry_point == spec.entry_point  # one class, two versions
    env = make()
    assert env.journeys == "markov" and env.interval == 10 and env.n_drop_slots == env.budget
    assert env.n_candidates == 10 and env.render_mode is None


def test_markov_plans_cannot_be_foreseen():
    """Kinds per journey vary, section lengths vary within their range, every district is visited,
    and new kinds arrive at sections that differ between journeys; the recurring plan is as before."""
    table = load_table(layout="journeys")
    small = WorldConfig.from_preset("small", journey_schedule="markov", journey_kinds_max=6)
    lo, hi = (round(f * small.n_citycentre / small.n_sections) for f in MARKOV_LENGTHS)
    plans = [journey_plan(small, table, s) for s in range(16)]
    assert len({len(p.kinds) for p in plans}) >= 3 and all(2 <= len(p.kinds) <= 6 for p in plans)
    for p in plans:
        assert sum(p.lengths) == small.n_citycentre and len(p.lengths) == len(p.schedule)
        assert min(p.lengths) >= lo and max(p.lengths[:-1]) <= hi
        assert set(p.schedule) == set(range(len(p.kinds)))
    second = {p.schedule.index(1) for p in plans}
    assert len(second) >= 3  # the second kind does not arrive at a fixed section
    recurring = journey_plan(WorldConfig.from_preset("small"), table, 0)
    assert len(set(recurring.lengths)) == 1 and len(recurring.kinds) == 4
    assert "journey_schedule" not in WorldConfig.from_preset("small").part("route")  # v2's cache keys unchanged
    with pytest.raises(ValueError, match="journey_kinds_max=0"):
        WorldConfig.from_preset("small", journey_schedule="markov")


def test_steps_are_intervals_scored_on_the_images_they_drive():
    """A step drives the next ``interval`` images (section boundaries ignored) and its reward is
    100 x the metric of those images with the set held then (``unit_metric``), minus the cost."""
    env = make(n_steps=5)
    env.reset(seed=2, options={"scenario_seed": 1})
    for t in range(1, 6):
        held = env.evolution.sampling_set.copy()
        a = env.paper_action(0, 0, 0)  # keep the set: the reward is the metric of that set
        expected = env.unit_metric(t, held)
        _, r, term, _, info = env.step(a)
        assert info["step"] == t and r == pytest.approx(100.0 * expected, abs=1e-9)
        assert np.array_equal(env._j.units[t], np.arange(10 * t, 10 * t + 10))
    assert term


def test_set_sampling_set_charges_its_transfers():
    env = make(sample_cost=0.5)
    env.reset(seed=0, options={"scenario_seed": 2})
    before = env.evolution.sampling_set
    new = np.setdiff1d(np.arange(env.n_repository), before)[: env.budget]
    env.set_sampling_set(new)
    assert np.array_equal(env.evolution.sampling_set, np.sort(new))
    metric = env.unit_metric(1, new)
    _, r, _, _, info = env.step(env.paper_action(0, 0, 0))
    assert r == pytest.approx(100.0 * metric - 0.5 * new.size) and info["reward_cost"] == pytest.approx(0.5 * new.size)
    _, r2, _, _, info2 = env.step(env.paper_action(0, 0, 0))
    assert info2["reward_cost"] == 0.0  # charged once
    with pytest.raises(ValueError, match="budget allows"):
        env.set_sampling_set(np.arange(env.budget + 1))


def test_rebuild_rule_fires_on_novel_images_only():
    env = make()
    obs, _ = env.reset(seed=1)
    never, always = references.RebuildPolicy(env, 1.0), references.RebuildPolicy(env, 0.0)
    nov = obs["candidate_novelty"][obs["candidate_mask"] > 0]
    a_never, _ = never.predict(obs)
    a_always, _ = always.predict(obs)
    assert nov.mean() < 1.0
    assert list(a_never[:3]) == [0, 0, 0]
    n_real, k_real = int(obs["candidate_mask"].sum()), int(obs["drop_mask"].sum())
    assert list(a_always[:3]) == [n_real, -(-env.budget // n_real), k_real]
    with pytest.raises(ValueError, match="threshold=2"):
        references.RebuildPolicy(env, 2)


def test_tracking_reference_follows_the_true_kind():
    env = make(scenario_seeds=[3])
    env.reset(seed=0)
    policy = references.TrackingPolicy(env)
    kinds = np.asarray(env.entry.repo_kinds).astype(str)
    done = False
    while not done:
        policy.predict(None)
        want = str(env.unit_kinds[env.step_index + 1])
        have = kinds[env.evolution.sampling_set]
        assert np.mean(have == want) >= min(1.0, np.sum(kinds == want) / env.budget) - 1e-12
        done = env.step(env.paper_action(0, 0, 0))[2]


def test_frames_show_the_episode():
    env = make(render_mode="rgb_array")
    with pytest.raises(RuntimeError, match="reset"):
        env.render()
    env.reset(seed=0)
    first = env.render()
    env.step(env.paper_action())
    second = env.render()
    assert first.dtype == np.uint8 and first.ndim == 3 and first.shape == second.shape
    assert not np.array_equal(first, second)  # the rewards so far and the set changed


def test_same_seed_same_episode_and_pickling():
    def run(env):
        env.reset(seed=7)
        rng = np.random.default_rng(0)
        out = []
        for _ in range(4):
            out.append(env.step(rng.integers(0, env.action_space.nvec))[1])
        return out

    assert run(make()) == run(make())
    env = make()
    env.reset(seed=7)
    env.step(env.paper_action())
    twin = pickle.loads(pickle.dumps(env))
    a = env.paper_action(3, 2, 1)
    assert env.step(a)[1] == twin.step(a)[1]


def test_kinds_budget_rule_and_defaults():
    assert kinds_budget_rule([48, 46, 48, 47]) == 71  # 1.5 x 47.5 = 71.25
    assert kinds_budget_rule([0, 0, 8, 7]) == 11  # kinds the repository lacks are left out
    with pytest.raises(ValueError, match="not all 0"):
        kinds_budget_rule([0, 0])
    from selfhelp_env.agents.budget import measure_budget_v3 as measure_budget

    res = measure_budget("tiny", "synthetic")
    assert res["budget"] == make().budget == kinds_budget_rule(list(res["kind_sizes"].values()))
    with pytest.raises(ValueError, match="sample_cost=None: no default is measured"):
        make(preset="city", scenario_seeds=[0])


def test_recorded_budget_commands_forward_to_the_one_measurement(tmp_path):
    """``python -m selfhelp_env.agents.budget_v3 ...`` (the command results/env/ files record) runs the
    merged measurement with ``--env v3``: the same numbers, and the file names the command to rerun."""
    import json
    import subprocess
    import sys

    from selfhelp_env.agents.budget import measure_budget_v3

    out = tmp_path / "b.json"
    argv = ["--preset", "tiny", "--what", "budget", "--source", "synthetic", "--out", str(out)]
    subprocess.run([sys.executable, "-m", "selfhelp_env.agents.budget_v3", *argv], check=True, capture_output=True)
    res = json.loads(out.read_text())
    assert {k: v for k, v in res.items() if k != "command"} == measure_budget_v3("tiny", "synthetic")
    assert res["command"].startswith("python -m selfhelp_env.agents.budget --env v3 --what budget --preset tiny")
    again = tmp_path / "again.json"
    rerun = res["command"].replace(str(out), str(again)).split()
    assert rerun[:3] == ["python", "-m", "selfhelp_env.agents.budget"]
    subprocess.run([sys.executable, *rerun[1:]], check=True, capture_output=True)
    assert json.loads(again.read_text())["budget"] == res["budget"]


@pytest.mark.parametrize("kw,match", [
    ({"interval": 0}, "interval=0"),
    ({"interval": 10**6}, "interval=1000000"),
    ({"journeys": "loops"}, "journeys='loops'"),
    ({"removal_memory": 0}, "removal_memory=0"),
    ({"interval": 1, "preset": "small"}, "interval=1 gives"),
])
def test_bad_arguments(kw, match):
    with pytest.raises(ValueError, match=match):
        make(**kw)


def test_references_tune_and_compare_end_to_end(tmp_path):
    """The v3 references tuned on training journeys and compared on held-out ones: the criteria
    of the comparison are there, with their rules and verdicts."""
    from selfhelp_env.agents import leaderboard_v3

    work, out = tmp_path / "work", tmp_path / "out"
    base = ["--preset", "tiny", "--source", "synthetic", "--work", str(work), "--train-pool", "0-1"]
    for what in (["--what", "constant"], ["--what", "rebuild"], ["--what", "schedule", "--phases", "1", "2"]):
        assert leaderboard_v3.main(["tune", *what, *base]) == 0
    refinement = (work / "schedule_refinement.json").read_text()
    assert '"relative_change"' in refinement
    assert leaderboard_v3.main(["compare", *base, "--splits", "heldout=1000", "unseen=2000", "--episodes", "1",
                                "--random-runs", "1", "--workers", "1", "--out", str(out)]) == 0
    import json

    res = json.loads((out / "compare.json").read_text())
    assert res["env_id"] == ENV_ID_V3
    assert {"paper", "random", "best_constant", "best_schedule", "rebuild", "reference"} <= set(res["agents"])
    for key in ("headroom_best_constant", "headroom_best_schedule", "closed_loop_beats_best_constant",
                "closed_loop_beats_best_schedule"):
        assert set(res["criteria"][key]["by_split"]) == {"heldout", "unseen"}
    assert res["references"]["rebuild"]["threshold"] in references.REBUILD_THRESHOLDS
    assert set(res["by_split"]["heldout"]["privileged"]) == set(references.PRIVILEGED_V3)
    # selfhelp compare defaults to v3 and reads the same tuned references: the same numbers
    from selfhelp_env import CURRENT_ENV, cli
    from selfhelp_env.agents import compare

    assert CURRENT_ENV == "v3" and _parse(compare, []).env == CURRENT_ENV
    argv = ["--preset", "tiny", "--source", "synthetic", "--train-pool", "0-1", "--splits", "heldout=1000",
            "unseen=2000", "--episodes", "1", "--random-runs", "1", "--out", str(tmp_path / "cmp")]
    with pytest.raises(ValueError, match="--references: --env v3 needs"):
        compare.run(_parse(compare, argv))
    with pytest.raises(ValueError, match="--constant is v2's"):
        compare.run(_parse(compare, [*argv, "--references", str(work), "--constant", str(work / "best_constant.json")]))
    assert not (tmp_path / "cmp").exists()
    assert cli.main(["compare", *argv, "--references", str(work)]) == 0
    again = json.loads((tmp_path / "cmp" / "compare.json").read_text())
    assert again["env_id"] == ENV_ID_V3 and again["agents"] == res["agents"] and again["criteria"] == res["criteria"]
    assert again["references"] == res["references"] and "schedule_refinement" in again["references"]


def test_leaderboard_sample_cost_reaches_the_tuned_references_and_is_checked(tmp_path):
    """``--sample-cost 0`` tunes the references without a transfer cost (their files say so); a
    negative cost is refused by the env, naming the argument."""
    import json

    from selfhelp_env.agents import leaderboard_v3

    base = ["--preset", "tiny", "--source", "synthetic", "--train-pool", "0"]
    assert leaderboard_v3.main(["tune", "--what", "rebuild", *base, "--sample-cost", "0",
                                "--work", str(tmp_path / "free")]) == 0
    tuned = json.loads((tmp_path / "free" / "rebuild.json").read_text())
    assert tuned["env_kwargs"]["sample_cost"] == 0
    with pytest.raises(ValueError, match="sample_cost"):
        leaderboard_v3.run(_parse(leaderboard_v3, ["tune", "--what", "rebuild", *base, "--sample-cost", "-1",
                                                   "--work", str(tmp_path / "bad")]))


def _parse(module, argv):
    import argparse

    parser = argparse.ArgumentParser()
    module.add_arguments(parser)
    return parser.parse_args(argv)


def test_observe_shifts_adds_the_distances_between_topic_mixes():
    from selfhelp_env.envs.journey_env import SHIFT_KEYS

    plain = gym.make("SelfHelp/SamplingSet-v3", preset="tiny", source="synthetic")
    env = gym.make("SelfHelp/SamplingSet-v3", preset="tiny", source="synthetic", observe_shifts=True)
    assert not set(SHIFT_KEYS) & set(plain.observation_space.spaces)
    assert set(env.observation_space.spaces) == set(plain.observation_space.spaces) | set(SHIFT_KEYS)

    def tv(a, b):
        return 0.5 * float(np.abs(a.astype(np.float64) - b.astype(np.float64)).sum())

    obs, _ = env.reset(seed=0)
    assert obs["section_shift"][0] == 0.0 and env.observation_space.contains(obs)
    shifts, done = [], False
    while not done:
        before = obs["section_topics"]
        obs, _, term, trunc, _ = env.step(env.action_space.sample())
        done = term or trunc
        assert env.observation_space.contains(obs)
        assert obs["section_shift"][0] == pytest.approx(tv(obs["section_topics"], before), abs=1e-6)
        assert obs["section_set_gap"][0] == pytest.approx(tv(obs["section_topics"], obs["sampling_set_topics"]), abs=1e-6)
        assert obs["section_journey_gap"][0] == pytest.approx(tv(obs["section_topics"], obs["journey_topics"]), abs=1e-6)
        shifts.append(float(obs["section_shift"][0]))
    assert max(shifts) > 0.05  # the district changes somewhere on the journey
    with pytest.raises(ValueError, match="observe_shifts"):
        gym.make("SelfHelp/SamplingSet-v3", preset="tiny", source="synthetic", observe_shifts=1)
