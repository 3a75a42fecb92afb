"""The package as a wheel: it ships the assets, and an installed copy runs from anywhere."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

# ----------------------------------------------------------------------------------------------
# the wheel: it ships the assets, and an installed copy runs from anywhere


@pytest.mark.tiny_scenario
def test_the_wheel_installs_and_runs_reproduce_outside_the_checkout(request, tiny_cache, tmp_path):
    """Build the wheel of this checkout's tracked files (no isolated build environment, nothing
    downloaded), install it alone into a folder, and run its ``selfhelp reproduce --preset tiny``
    from a folder outside the checkout, with only the installed copy of the package importable
    (dependencies from this environment) and the tiny scenario in the cache."""
    import shutil
    import zipfile

    request.getfixturevalue("tiny_scenario")
    root = Path(__file__).resolve().parents[1]
    tracked = subprocess.run(["git", "-C", str(root), "ls-files", "-z"], capture_output=True, text=True, check=True)
    source = tmp_path / "source"
    for name in tracked.stdout.split("\0"):
        if name.split("/")[0] in ("selfhelp_env", "assets", "pyproject.toml", "setup.py", "README.md"):
            (source / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(root / name, source / name)
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "--no-input", "-q"]
    subprocess.run([*pip, "wheel", "--no-deps", "--no-build-isolation", "--no-index", str(source), "-w",
                    str(tmp_path / "wheel")], check=True, capture_output=True, cwd=tmp_path)
    (wheel,) = (tmp_path / "wheel").glob("selfhelp_env-*.whl")
    listed = set(zipfile.ZipFile(wheel).namelist())
    expected = {n for n in tracked.stdout.split("\0") if n.startswith("selfhelp_env/") and n.endswith(".py")}
    expected |= {"selfhelp_env/" + n for n in tracked.stdout.split("\0") if n.startswith("assets/")}
    assert {"selfhelp_env/assets/districts.json", "selfhelp_env/assets/modules/bench.xml"} <= expected
    assert expected <= listed, sorted(expected - listed)
    assert {n.split("/")[0] for n in listed if not n.startswith("selfhelp_env-")} == {"selfhelp_env"}  # no agents/ etc.

    site = tmp_path / "site"
    subprocess.run([*pip, "install", "--no-deps", "--no-index", "--no-compile", "--target", str(site), str(wheel)],
                   check=True, capture_output=True, cwd=tmp_path)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("SELFHELP_ASSETS", "PYTHONPATH")}
    env.update(PYTHONPATH=str(site), MUJOCO_GL="egl", MPLBACKEND="Agg")
    where = subprocess.run([sys.executable, "-c", "import selfhelp_env; from selfhelp_env.world.styles import assets_dir; "
                            "print(selfhelp_env.__file__); print(assets_dir())"],
                           capture_output=True, text=True, cwd=elsewhere, env=env, check=True).stdout.split()
    assert all(Path(p).is_relative_to(site) for p in where), where  # the installed copy, not the checkout
    run = subprocess.run([str(site / "bin" / "selfhelp"), "reproduce", "--preset", "tiny", "--seeds", "1",
                          "--out", "out", "--cache-dir", str(tiny_cache), "--no-figures", "--no-secondary",
                          "--no-progress", "--random-repeats", "2", "--max-random-repeats", "2"],
                         capture_output=True, text=True, cwd=elsewhere, env=env, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    results = json.loads((elsewhere / "out" / "results.json").read_text())
    assert results["seeds"] == [0] and results["per_seed"][0]["n_gt_pairs"] > 0
