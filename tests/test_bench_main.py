"""``python scripts/bench.py main``: the main job's timing stage (``scripts/benches/main.py``), on a
stub of the job and on ``selfhelp reproduce --preset tiny`` in the session's tiny cache (no floor:
it renders)."""

from __future__ import annotations

import json
import math
import sys
import textwrap
from pathlib import Path

import pytest

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


@pytest.fixture
def bench_main(monkeypatch):
    monkeypatch.syspath_prepend(str(SCRIPTS))
    import benches.main

    return benches.main


#: a stub of ``selfhelp reproduce``: spends 0.6 CPU seconds (more than its phases), then writes ``results.json`` with the timings
#: ``reproduce.run_experiment`` writes (two seeds; the first built the repository)
STUB = textwrap.dedent("""
    import json, sys, time
    from pathlib import Path
    t = time.process_time()
    x = 0
    while time.process_time() - t < 0.6:
        x += 1
    out = Path(sys.argv[1]); out.mkdir(parents=True)
    timings = {"build": {"0": {"seconds": 0.35, "repository": 0.2, "repository_shards": 0.15, "repository_lda": 0.03,
                               "repository_lda_cpu": 9.0, "journey": 0.1, "college": 0.05, "total": 0.35},
                         "1": {"seconds": 0.02, "repository": 0.01, "journey": 0.01, "total": 0.02}},
               "runs": {"0": 0.04, "1": 0.03}, "added_repeats": 0.01, "figures": 0.02, "total": 0.5}
    (out / "results.json").write_text(json.dumps({"command": "stub", "timings": timings,
                                                  "figure_data": {"seconds": {"fig8": 0.02}}}))
""")


def _check(res: dict, bench_main) -> None:
    """The stage's JSON: its keys, phases adding up to the total, finite numbers."""
    json.dumps(res, allow_nan=False)
    assert {"command", "job_command", "preset", "total_s", "cpu_s", "peak_rss_mb", "phases", "repository_phases",
            "figure_steps", "render_images", "target_s", "within_target", "over_target_s", "bound", "load",
            "floor", "repository_workers", "results_sha256", "cache_sha256"} <= set(res)
    ph = res["phases"]
    assert tuple(ph) == bench_main.PHASES and all(v >= 0 for v in ph.values())
    assert sum(v for k, v in ph.items() if k != "other") <= res["total_s"] + 0.02
    assert math.isclose(sum(ph.values()), res["total_s"], abs_tol=0.05)
    assert res["bound"]["phase"] == max((k for k in ph if k != "other"), key=ph.get)
    assert res["within_target"] == (res["total_s"] <= res["target_s"])
    assert {"loadavg_1min_before", "loadavg_1min_after", "other_cpu_s", "other_cores", "idle"} <= set(res["load"])


def test_main_stage_on_a_stub_of_the_job(bench_main, tmp_path):
    out = tmp_path / "out"
    cmd = [sys.executable, "-c", STUB, str(out)]
    job = bench_main.run_job(cmd, tmp_path / "cache", out)
    assert job["wall_s"] >= 0.6 and job["cpu_s"] >= 0.6 and job["peak_rss_mb"] > 0
    floor = {"per_image_s": 0.1, "per_image_culled_s": 0.02}
    res = bench_main.summarise(job, floor, {"repository": 100, "route": 20, "college": 10}, "tiny", "bench cmd", cmd)
    _check(res, bench_main)
    assert res["command"] == "bench cmd" and res["job_command"].endswith(str(out))
    ph = res["phases"]
    assert ph["repository"] == pytest.approx(0.21) and ph["journey"] == pytest.approx(0.11)
    assert ph["experiment"] == pytest.approx(0.08) and ph["figures"] == pytest.approx(0.02)
    assert ph["other"] == pytest.approx(res["total_s"] - 0.47, abs=0.02) and ph["other"] > 0  # the process start
    assert res["repository_phases"] == {"lda": 0.03, "shards": 0.15}  # CPU seconds are not phases
    assert res["figure_steps"] == {"fig8": 0.02}
    assert res["floor"]["floor_s"] == {"repository": 2.0, "journey": 0.4, "college": 0.2}
    assert res["floor"]["phase_over_floor"]["repository"] == pytest.approx(0.21 / 2.0, abs=1e-3)
    failing = [sys.executable, "-c", "import sys; print('boom'); sys.exit(3)"]
    with pytest.raises(SystemExit, match="exit 3"):
        bench_main.run_job(failing, tmp_path / "cache", tmp_path / "none")


def test_main_stage_reads_the_phases_of_the_real_job(bench_main, tiny_scenario, tiny_cache, tmp_path):
    """The real command on tiny (the session's cache: the repository and journey 0 are built)."""
    out = tmp_path / "out"
    cmd = bench_main.job_command("tiny", 0, out, tiny_cache) + [
        "--no-figures", "--no-secondary", "--random-repeats", "2", "--max-random-repeats", "2", "--no-progress"]
    job = bench_main.run_job(cmd, tiny_cache, out)
    res = bench_main.summarise(job, None, {"repository": 1, "route": 1, "college": 1}, "tiny", "bench cmd", cmd)
    _check(res, bench_main)
    ph = res["phases"]
    assert ph["repository"] > 0 and ph["journey"] > 0 and ph["experiment"] > 0
    assert ph["college"] == 0 and ph["figures"] == 0  # --no-figures: no college set, no figures
    assert res["floor"] is None and res["figure_steps"] == {}


def test_results_digest_ignores_seconds_and_the_command_only(bench_main):
    res = {"command": "selfhelp reproduce --out /tmp/a", "timings": {"total": 1.0}, "claims": {"x": [0.5, 0.25]},
           "figure_data": {"seconds": {"fig8": 0.1}, "fig4_best_T": 50}, "per_seed": [{"step_seconds_median": 0.1}]}
    same = {**res, "command": "selfhelp reproduce --out /tmp/b", "timings": {"total": 2.0},
            "figure_data": {"seconds": {"fig8": 0.3}, "fig4_best_T": 50}, "per_seed": [{"step_seconds_median": 0.2}]}
    assert bench_main.results_digest(res) == bench_main.results_digest(same)
    assert bench_main.results_digest(res) != bench_main.results_digest({**res, "claims": {"x": [0.5, 0.26]}})
    assert bench_main.results_digest(res) != bench_main.results_digest({**res, "figure_data": {"fig4_best_T": 25}})
