"""Layering guard (issue 13, item 4): the pipeline's lower stages do not pull in the heavy
libraries of the stages above them. Each import runs in a fresh interpreter, and the test
inspects ``sys.modules`` afterwards, so what an earlier test imported cannot hide a leak."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

HEAVY = ("mujoco", "cv2", "faiss", "torch")

# module -> heavy libraries it must NOT import
RULES = {
    "selfhelp_env.topics": HEAVY,
    "selfhelp_env.fabmap": HEAVY,
    "selfhelp_env.vision": ("mujoco",),
    # the package root registers the environments with string entry points only
    "selfhelp_env": HEAVY,
    # an argument error in the CLI must not pay for any stage's start-up
    "selfhelp_env.cli": HEAVY,
}


def _imported(module: str, watch: tuple[str, ...]) -> list[str]:
    code = (
        "import json, sys\n"
        f"import {module}\n"
        f"print(json.dumps([m for m in {list(watch)!r} if m in sys.modules]))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("module", sorted(RULES))
def test_stage_import_does_not_pull_heavy_libraries(module):
    leaked = _imported(module, RULES[module])
    assert leaked == [], f"import {module} imports {leaked}; make those imports lazy (inside the functions that need them)"


def test_the_guard_can_fail():
    """The probe itself sees a heavy import (cv2 is what vision's feature extraction uses)."""
    assert _imported("cv2", ("cv2",)) == ["cv2"]


def test_cli_help_imports_no_stage():
    """``selfhelp --help`` lists the commands without importing any of their modules."""
    code = (
        "import json, sys, contextlib, io\n"
        "from selfhelp_env import cli\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    try:\n"
        "        cli.main(['--help'])\n"
        "    except SystemExit:\n"
        "        pass\n"
        "mods = [m for m, _ in cli.COMMANDS.values()]\n"
        f"print(json.dumps(sorted([m for m in mods + {list(HEAVY)!r} if m in sys.modules])))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout.strip().splitlines()[-1]) == []
