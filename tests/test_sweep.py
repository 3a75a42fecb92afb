"""selfhelp_env.sweep: tasks on a local Ray, results gathered in one folder, no rerun of a finished
task, every argument checked before any work."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys

import pytest

from selfhelp_env import sweep

# the [dist] extra (scripts/setup.sh installs it); found, not imported: importing ray costs about
# a second in each pytest-xdist worker at collection
pytestmark = pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="ray (the [dist] extra) is not installed")

TINY = {"preset": "tiny", "source": "synthetic", "scenario_seeds": [0, 1]}


def _tasks(models):
    return sweep.train_tasks(["a2c"], "0-1", TINY, 20, str(models))


# Ray's start-up and two SB3 trainings in Ray workers took 115 s of a 237 s clean-clone suite under load
# (about 25 s idle): kept out of CI; run it with `pytest -m slow tests/test_sweep.py`.
@pytest.mark.slow
def test_two_task_sweep_on_local_ray_then_restart_skips_finished(tmp_path, monkeypatch, ray_tmpdir):
    out = tmp_path / "sweep"
    tasks = _tasks(out / "models")
    assert len({t.task_id for t in tasks}) == 2
    summary = sweep.run_sweep(tasks, out, num_cpus=2, progress=False)
    assert (summary["n_done"], summary["n_skipped"], summary["n_failed"]) == (2, 0, 0), summary
    for t in tasks:
        rec = json.loads(sweep.result_path(out, t).read_text())
        assert rec["status"] == "done" and rec["task"]["params"]["seed"] == t.params["seed"]
        assert rec["result"]["seed"] == t.params["seed"] and rec["result"]["timesteps"] >= 20
        assert (out / "models" / f"a2c_counts_s{t.params['seed']}.zip").exists()
        assert rec["pid"] != os.getpid()  # ran in a Ray worker
    index = json.loads((out / "sweep.json").read_text())
    assert index["n_tasks"] == 2 and {t["status"] for t in index["tasks"].values()} == {"done"}
    mtimes = {t.task_id: sweep.result_path(out, t).stat().st_mtime_ns for t in tasks}

    # restart: nothing is submitted, nothing rewritten
    def no_ray(*a, **k):
        raise AssertionError("a finished task was submitted again")

    monkeypatch.setattr(sweep, "_run_on_ray", no_ray)
    again = sweep.run_sweep(_tasks(out / "models"), out, num_cpus=2, progress=False)
    assert (again["n_done"], again["n_skipped"]) == (0, 2)
    other = sweep.train_tasks(["ppo"], "0", TINY, 20, str(out / "models"))  # another sweep into the same folder
    monkeypatch.setattr(sweep, "_run_on_ray", lambda todo, *a: {t.task_id: {"status": "done", "kind": t.kind,
                                                                            "params": dict(t.params)} for t in todo})
    sweep.run_sweep(other, out, progress=False)
    assert json.loads((out / "sweep.json").read_text())["n_tasks"] == 3  # the index keeps both sweeps' tasks
    assert {t.task_id: sweep.result_path(out, t).stat().st_mtime_ns for t in tasks} == mtimes

    # a truncated result file (killed writer elsewhere) makes exactly that task run again
    sweep.result_path(out, tasks[1]).write_text('{"status": "do')
    seen = []
    monkeypatch.setattr(sweep, "_run_on_ray", lambda todo, *a: seen.extend(todo) or
                        {t.task_id: {"status": "done", "kind": t.kind, "params": dict(t.params)} for t in todo})
    sweep.run_sweep(_tasks(out / "models"), out, num_cpus=2, progress=False)
    assert [t.task_id for t in seen] == [tasks[1].task_id]


def test_train_tasks_per_algorithm_steps_longest_first():
    tasks = sweep.train_tasks(["maskable_ppo", "ppo"], "0-1", TINY, {"ppo": 30, "maskable_ppo": 10}, "/m")
    assert [(t.params["algo"], t.params["timesteps"], t.params["seed"]) for t in tasks] == [
        ("ppo", 30, 0), ("ppo", 30, 1), ("maskable_ppo", 10, 0), ("maskable_ppo", 10, 1)]
    assert sweep._timesteps(["7"], ["ppo", "a2c"]) == {"ppo": 7, "a2c": 7}


def test_task_id_is_stable_and_ignores_context():
    a = sweep.Task("build", {"preset": "tiny", "seed": 3}, {"cache_dir": "/a"})
    b = sweep.Task("build", {"seed": 3, "preset": "tiny"}, {"cache_dir": "/b"})
    c = sweep.Task("build", {"preset": "tiny", "seed": 4})
    assert a.task_id == b.task_id != c.task_id and a.task_id.startswith("build-tiny-3-")
    with pytest.raises(ValueError, match="repeats a task"):
        sweep.run_sweep([a, b], "/nonexistent-never-created", progress=False)
    with pytest.raises(ValueError, match="kind"):
        sweep.Task("deploy", {})


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "selfhelp_env.cli", "sweep", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=120)


def test_sweep_help_and_argument_errors_before_any_work(tmp_path, capsys):
    r = _cli("--help", cwd=tmp_path)
    assert r.returncode == 0 and "build" in r.stdout and "train" in r.stdout and "experiment" in r.stdout
    r = _cli("train", "--help", cwd=tmp_path)
    assert r.returncode == 0 and "--address" in r.stdout and "--timesteps" in r.stdout
    afile = tmp_path / "afile"
    afile.write_text("x")
    out = tmp_path / "never"
    bad = [
        (["train", "--timesteps", "0", "--out", str(out)], "--timesteps"),
        (["train", "--seeds", "4-1", "--out", str(out)], "seeds"),
        (["train", "--algo", "ppo", "a2c", "--timesteps", "ppo=10", "--out", str(out)], "a2c"),
        (["train", "--algo", "ppo", "--timesteps", "ppo=x", "--out", str(out)], "--timesteps"),
        (["train", "--pool", "nope", "--out", str(out)], "seeds"),
        (["train", "--num-cpus", "0", "--out", str(out)], "--num-cpus"),
        (["train", "--hp", "bogus=1", "--out", str(out)], "bogus"),
        (["train", "--env", "v0", "--out", str(out)], "--env"),
        (["build", "--preset", "tiny", "--seeds", "0", "--out", str(afile)], "--out"),
        (["build", "--preset", "tiny", "--address", "", "--out", str(out)], "--address"),
        (["build", "--preset", "tiny", "--cache-dir", str(afile), "--out", str(out)], "--cache-dir"),
        (["build", "--preset", "tiny", "--num-cpus", "1", "--cpus-per-task", "2", "--out", str(out)], "--cpus-per-task"),
    ]
    from selfhelp_env import cli

    for args, word in bad:
        try:
            code = cli.main(["sweep", *args])
        except SystemExit as exc:  # argparse's own errors
            code = exc.code
        err = capsys.readouterr().err
        assert code == 2, (args, err)
        assert word in err and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    import ray

    assert not out.exists() and not ray.is_initialized()


def test_build_and_experiment_tasks_run_their_stage(tmp_path, tiny_scenario, tiny_cache):
    """The task bodies call the stages (in-process here; the Ray path is the test above): a pool
    build of the cached tiny seed 0, and Algorithm 1 with its controls on it."""
    build = sweep.build_tasks("tiny", [0], str(tiny_cache))
    rec = sweep.execute(build[0].to_dict(), str(tmp_path))
    assert rec["result"] == {"preset": "tiny", "seed": 0}
    assert sweep.read_result(sweep.result_path(tmp_path, build[0]))["status"] == "done"
    exp = sweep.experiment_tasks("tiny", [0], ["main"], random_repeats=2, cache_dir=str(tiny_cache))
    assert len(exp) == 1 and exp[0].params["variant"] == "main"
    res = sweep.execute(exp[0].to_dict(), str(tmp_path))["result"]
    assert res["seed"] == 0 and json.dumps(res)  # SeedRun.to_dict(), JSON-able
    with pytest.raises(ValueError, match="--variants"):
        sweep.experiment_tasks("tiny", [0], ["no such variant"])
    assert len(sweep.experiment_tasks("tiny", [0, 1])) == 2 * (1 + len(sweep._variants("tiny")))
