"""Test-suite benchmark: README's test command, on pytest-xdist's workers and on one process.

    python scripts/bench.py suite --out suite.json [--repeats 1] [--reference REV]

Runs ``python -m pytest`` from the repository root as README's test command does (pyproject's
addopts: 2 pytest-xdist workers), then the same tests in one process (``-n 0``, the reference,
measured in the same run) ``--repeats`` times each, alternating. Each run has its own fresh
temporary cache, so every run renders the tiny worlds; numba's on-disk cache stays as it is (a
fresh clone compiles on its first run, as CI does). Keys: ``suite_s`` and ``suite_serial_s``
(median wall seconds), ``serial_over_suite`` (their ratio), ``suite_runs_s``,
``suite_serial_runs_s``, ``tests`` (passed, skipped, failed of the last run), ``repeats``.

``--reference REV`` also runs the suite of an earlier commit (its own test command, from a git
worktree of REV, with this checkout's virtual environment and REV's package on ``PYTHONPATH``)
after one untimed run that fills its numba cache: ``reference_suite_s``, ``reference_runs_s``,
``reference_tests``, ``reference_rev`` and ``suite_over_reference`` (below 1: faster than REV).
``--reference-deselect NODEID ...`` leaves tests out of the reference's runs (pytest
``--deselect``; recorded as ``reference_deselected``).

``--same-tests`` (with ``--reference``) times both suites on the tests they share only: each
side's test ids are collected (``--collect-only``) and keyed by what follows the file name
(``Class::test[param]``), so a test moved to another file still pairs; a key found in exactly one
file of each side is shared, every other test of either side is deselected (the
``--reference-deselect`` ones included, on both sides). Keys: ``same_tests`` (how many),
``only_suite`` and ``only_reference`` (how many each side left out).
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--repeats", type=int, default=1, help="runs of each configuration (1-10)")
    parser.add_argument("--reference", default=None, metavar="REV", help="also time the suite of this git commit")
    parser.add_argument("--reference-deselect", nargs="+", default=[], metavar="NODEID",
                        help="tests of the reference left out of its runs (pytest --deselect; e.g. a test that "
                             "fails there and was fixed since); recorded in the file (default: none)")
    parser.add_argument("--same-tests", action="store_true",
                        help="with --reference: time both suites on the tests they share only, paired by the "
                             "test's name within its file (default: every test of each)")


def _pytest(extra: list[str], root: Path) -> subprocess.CompletedProcess[str]:
    """``python -m pytest -q`` with ``extra`` in the suite at ``root`` (its package on ``PYTHONPATH``
    when it is not this checkout), its output captured."""
    env = dict(os.environ, MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    if root != ROOT:
        env["PYTHONPATH"] = str(root)
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *extra], cwd=root,
                          env=env, capture_output=True, text=True)


def _collect(root: Path) -> list[str]:
    """The test ids of the suite at ``root``."""
    proc = _pytest(["-n", "0", "--collect-only"], root)
    if proc.returncode != 0:
        raise SystemExit(f"pytest --collect-only in {root} failed (exit {proc.returncode}): {proc.stdout[-2000:]}")
    return [ln for ln in proc.stdout.splitlines() if "::" in ln and not ln.startswith(" ")]


def _key(node: str) -> str:
    return node.split("::", 1)[1]


def split_by_shared(suite: list[str], reference: list[str], left_out: list[str]) -> tuple[int, list[str], list[str]]:
    """``(shared, suite ids to deselect, reference ids to deselect)``: a test is shared when its key
    (its id without the file) stands once in each list and is not left out (``left_out``: node ids,
    a test's without its parameters leaving out all of them, as ``--deselect`` does)."""
    def once(ids: list[str]) -> set[str]:
        return {k for k, n in collections.Counter(_key(i) for i in ids).items() if n == 1}
    left_keys = [_key(n) for n in left_out]

    def left(key: str) -> bool:  # pytest's --deselect takes a node id's prefix: a test with all its parameters
        return any(key == k or key.startswith(k + "[") for k in left_keys)
    shared = {k for k in once(suite) & once(reference) if not left(k)}
    return (len(shared), [n for n in suite if _key(n) not in shared], [n for n in reference if _key(n) not in shared])


def _run(extra: list[str], root: Path = ROOT) -> tuple[float, dict]:
    t = time.perf_counter()
    proc = _pytest(extra, root)
    wall = time.perf_counter() - t
    tail = proc.stdout.strip().splitlines()[-1] if proc.stdout.strip() else ""
    counts = {k: int(n) for n, k in re.findall(r"(\d+) (passed|skipped|failed|errors?)", tail)}
    if proc.returncode != 0:
        failed = [ln for ln in proc.stdout.splitlines() if ln.startswith(("FAILED", "ERROR"))]
        raise SystemExit(f"pytest {' '.join(extra) or '(README command)'} in {root} failed (exit {proc.returncode}): "
                         f"{tail}\n" + "\n".join(failed))
    return wall, counts


def run(args: argparse.Namespace) -> dict:
    if not 1 <= args.repeats <= 10:
        raise SystemExit(f"--repeats={args.repeats}: must be 1-10")
    if args.same_tests and not args.reference:
        raise SystemExit("--same-tests: needs --reference REV (the suite to share the tests with)")
    own: list[str] = []
    shared = None
    with contextlib.ExitStack() as stack:
        ref_root = None
        if args.reference:
            tmp = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="bench-suite-")))
            ref_root = tmp / "ref"
            if (ROOT.parent / "shared").is_dir():  # data the tests read from beside the repository
                (tmp / "shared").symlink_to(ROOT.parent / "shared")
            git = ["git", "-C", str(ROOT)]
            try:
                rev = subprocess.run([*git, "rev-parse", "--short", args.reference], check=True, capture_output=True,
                                     text=True).stdout.strip()
                subprocess.run([*git, "worktree", "add", "--detach", "-q", str(ref_root), rev], check=True,
                               capture_output=True, text=True)
            except subprocess.CalledProcessError as exc:
                raise SystemExit(f"--reference={args.reference}: {exc.stderr.strip() or exc}") from None
            stack.callback(subprocess.run, [*git, "worktree", "remove", "--force", str(ref_root)], capture_output=True)
            left_out = list(args.reference_deselect)
            if args.same_tests:
                shared, own_ids, left_out = split_by_shared(_collect(ROOT), _collect(ref_root), left_out)
                own = [arg for node in own_ids for arg in ("--deselect", node)]
                print(f"{shared} tests in both; left out: {len(own_ids)} of this suite, {len(left_out)} of {rev}",
                      flush=True)
            deselect = [arg for node in left_out for arg in ("--deselect", node)]
            _run(deselect, ref_root)  # untimed: fills the reference's numba cache
        counts: dict[str, int]
        ref_counts: dict[str, int]
        par, ser, ref, counts, ref_counts = [], [], [], {}, {}
        for _ in range(args.repeats):
            wall, counts = _run(own)
            par.append(wall)
            wall, _ = _run([*own, "-n", "0"])
            ser.append(wall)
            line = f"suite {par[-1]:.1f} s (xdist), {ser[-1]:.1f} s (one process)"
            if ref_root is not None:
                wall, ref_counts = _run(deselect, ref_root)
                ref.append(wall)
                line += f", reference {rev}: {ref[-1]:.1f} s"
            print(line, flush=True)
    s, r = statistics.median(par), statistics.median(ser)
    out = {"suite_s": round(s, 2), "suite_serial_s": round(r, 2), "serial_over_suite": round(r / s, 3),
           "suite_runs_s": [round(x, 2) for x in par], "suite_serial_runs_s": [round(x, 2) for x in ser],
           "tests": counts, "repeats": args.repeats}
    if ref:
        m = statistics.median(ref)
        out.update(reference_rev=rev, reference_suite_s=round(m, 2), reference_runs_s=[round(x, 2) for x in ref],
                   reference_tests=ref_counts, suite_over_reference=round(s / m, 3),
                   reference_deselected=list(args.reference_deselect))
    if shared is not None:
        out.update(same_tests=shared, only_suite=len(own) // 2, only_reference=len(deselect) // 2)
    return out
