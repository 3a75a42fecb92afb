"""Shared fixtures. Tests build only the ``tiny`` preset, in temporary caches; nothing depends on a
cache left by an earlier run.

- ``tiny_cache``: the session's cache directory (also the default cache of every test, through
  ``SELFHELP_CACHE``), shared by the pytest-xdist workers, so the tiny worlds are rendered once per
  test run whoever asks first.
- ``tiny_scenario``: :meth:`Scenario.build` of ``ScenarioConfig.from_preset("tiny", seed=0)`` (the
  journeys world: the tiny shared repository and journey 0) in ``tiny_cache``, built once per
  session. Every test that needs rendered data uses it (or loads the same entries from
  ``tiny_cache``).
- ``tiny_towns_scenario``: the same for world-v4 (``world__layout="towns"``), the world of
  SamplingSet-v0 and -v1 (without the college set, which they never read).
- ``cache_dir``: an empty cache of one test alone (for tests of caching itself).
- ``ray_tmpdir``: Ray's temporary folder for one test (``$RAY_TMPDIR``, short, below ``/tmp``):
  everything Ray writes, ``ray/ray_current_cluster`` included, goes there, so a test never needs
  a ``/tmp/ray`` left by an earlier run; at the end every process that still carries it in its
  environment (the nodes the test started, also when it failed) is killed and the folder removed.

The run leaves no process behind: every process the suite starts inherits ``$SELFHELP_TEST_RUN``
(one value per run), and at the end of the run (:func:`pytest_sessionfinish`) any such process still
alive after a grace period is listed, killed and fails the run.
"""

from __future__ import annotations

import os
import shutil
import signal
import tempfile
import time
import uuid
from collections.abc import Collection
from collections.abc import Set as AbstractSet
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

import numpy as np
import pytest

#: the variable every process of this test run inherits (set once, in the first process: the
#: pytest-xdist workers inherit the controller's value)
RUN_MARK = "SELFHELP_TEST_RUN"
os.environ.setdefault(RUN_MARK, uuid.uuid4().hex)

#: seconds a process started by the suite may take to end after the run before it counts as left
LEAK_GRACE_S = 20.0


def processes_with(variable: str, value: str, exclude: AbstractSet[int] = frozenset()) -> dict[int, str]:
    """Live processes (pid -> command line) whose environment has ``variable=value``, other than
    ``exclude``; zombies and processes that end meanwhile are skipped (read from ``/proc``)."""
    want = f"{variable}={value}".encode()
    found = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit() or int(entry) in exclude:
            continue
        try:
            with open(f"/proc/{entry}/stat", "rb") as f:
                if f.read().rsplit(b")", 1)[1].split()[0] == b"Z":
                    continue
            with open(f"/proc/{entry}/environ", "rb") as f:
                if want not in f.read().split(b"\0"):
                    continue
            with open(f"/proc/{entry}/cmdline", "rb") as f:
                found[int(entry)] = f.read().replace(b"\0", b" ").decode(errors="replace").strip()
        except (OSError, IndexError):  # ended meanwhile, or not ours to read
            continue
    return found


def _ancestors() -> set[int]:
    """This process and its ancestors (a run started by a test run is not its leak)."""
    pids, pid = set(), os.getpid()
    while pid > 1 and pid not in pids:
        pids.add(pid)
        try:
            with open(f"/proc/{pid}/stat", "rb") as f:
                pid = int(f.read().rsplit(b")", 1)[1].split()[1])
        except (OSError, IndexError, ValueError):
            break
    return pids


def _own_resource_tracker() -> set[int]:
    """The pid of this process's multiprocessing resource tracker, if it runs: a helper that ends
    with this process (in a one-process run, the checking process started it), not a leak."""
    import multiprocessing.resource_tracker as tracker

    pid = getattr(tracker._resource_tracker, "_pid", None)  # the module's one tracker (no public accessor)
    return set() if pid is None else {int(pid)}


def left_processes(variable: str, value: str, grace: float, keep: Collection[int] = ()) -> dict[int, str]:
    """:func:`processes_with` (other than this process, its ancestors and ``keep``), after waiting up
    to ``grace`` seconds for them to end; those still alive are killed (``SIGKILL``) and returned."""
    deadline = time.monotonic() + grace
    while True:
        alive = processes_with(variable, value, exclude=_ancestors() | set(keep))
        if not alive or time.monotonic() >= deadline:
            break
        time.sleep(0.25)
    for pid in alive:
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass
    return alive


@pytest.hookimpl(trylast=True)  # after pytest-xdist has stopped its workers
def pytest_sessionfinish(session, exitstatus):
    """Fail the run if a process it started (a Ray daemon, a spawned worker, a command) is alive
    :data:`LEAK_GRACE_S` seconds after the last test; the run's first process checks (under
    pytest-xdist, the controller, once its workers are gone)."""
    if os.environ.get("PYTEST_XDIST_WORKER"):
        return
    left = left_processes(RUN_MARK, os.environ[RUN_MARK], LEAK_GRACE_S, keep=_own_resource_tracker())
    if left:
        lines = "\n".join(f"  pid {pid}: {cmd[:300]}" for pid, cmd in sorted(left.items()))
        session.config.get_terminal_writer().line(
            f"\nFAILED: {len(left)} process(es) started by this test run were still alive "
            f"{LEAK_GRACE_S:.0f} s after it (now killed):\n{lines}", red=True, bold=True)
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


@pytest.fixture(scope="session")
def tiny_cache(tmp_path_factory):
    """The session-wide temporary cache directory (a ``Path``). Under pytest-xdist each worker has
    its own base temporary directory below one shared parent: the workers share the cache there."""
    base = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        base = base.parent
    root = base / "selfhelp-cache"
    root.mkdir(parents=True, exist_ok=True)
    return root


@pytest.fixture(scope="session")
def tiny_scenario(tiny_cache):
    """The tiny scenario (seed 0), built once per session in ``tiny_cache``: under pytest-xdist the
    first worker renders it while holding a lock, the others then load it from the cache."""
    from filelock import FileLock

    from selfhelp_env.scenario import Scenario, ScenarioConfig

    with FileLock(f"{tiny_cache}.lock"):
        return Scenario.build(ScenarioConfig.from_preset("tiny", seed=0), cache=tiny_cache)


@pytest.fixture(scope="session")
def tiny_towns_scenario(tiny_cache):
    """The tiny world-v4 scenario (seed 0), built once per session in ``tiny_cache`` (under its own
    lock, so another worker can render it while the first renders ``tiny_scenario``)."""
    from filelock import FileLock

    from selfhelp_env.scenario import Scenario, ScenarioConfig

    with FileLock(f"{tiny_cache}.towns.lock"):
        return Scenario.build(ScenarioConfig.from_preset("tiny", seed=0, world__layout="towns"), cache=tiny_cache,
                              college=False)


#: the session fixtures that render, in the order their first users are scheduled
RENDERED = ("tiny_scenario", "tiny_towns_scenario")


def _group(item) -> str | None:
    mark = item.get_closest_marker("xdist_group")
    return mark.args[0] if mark else None


@pytest.hookimpl(trylast=True)  # after -m/-k deselection
def pytest_collection_modifyitems(config, items):
    """Order the tests for the pytest-xdist workers (pyproject's addopts): one test that needs each
    rendered session fixture first (:data:`RENDERED`; each goes to its own worker), then half of the
    tests that need none, then the others that need one (with the whole ``xdist_group`` of any of
    them), then the rest. The workers that get the first tests render the fixtures while the other
    tests run; when the others come, they are in the shared cache; the run ends on many small
    tests, which keeps the workers even. A test that reaches a fixture only through
    ``request.getfixturevalue`` carries the fixture's mark (``tiny_scenario``, ``tiny_towns_scenario``)."""
    def needs(item, name):
        return name in item.fixturenames or item.get_closest_marker(name) is not None

    users = {i for i in items if any(needs(i, name) for name in RENDERED)}
    groups = {_group(i) for i in users} - {None}
    users |= {i for i in items if _group(i) in groups}
    firsts = []
    for name in RENDERED:
        first = next((i for i in items if needs(i, name) and _group(i) is None and i not in firsts), None)
        if first is not None:
            firsts.append(first)
    if firsts:
        rest = [i for i in items if i not in users]
        half = len(rest) // 2
        items[:] = [*firsts, *rest[:half], *(i for i in items if i in users and i not in firsts), *rest[half:]]


@pytest.fixture(autouse=True)
def _isolated_cache(tiny_cache, monkeypatch):
    """Point the default cache at the session cache (a test that needs its own cache passes one),
    and stable-baselines3's default log folder (``SB3-<date>`` in ``/tmp`` otherwise) below it."""
    monkeypatch.setenv("SELFHELP_CACHE", str(tiny_cache))
    monkeypatch.setenv("SB3_LOGDIR", str(tiny_cache.parent / "sb3-logs"))
    yield tiny_cache


@pytest.fixture
def cache_dir(tmp_path):
    """A cache directory of this test alone."""
    return tmp_path / "cache"


@pytest.fixture
def ray_tmpdir(monkeypatch):
    """Ray's temporary folder for this test alone (a ``Path``; see the module docstring)."""
    root = tempfile.mkdtemp(prefix="ray", dir="/tmp")  # Ray's socket paths must stay short
    os.mkdir(os.path.join(root, "ray"))
    monkeypatch.setenv("RAY_TMPDIR", root)
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    try:
        yield Path(root)
    finally:
        for pid in left_processes("RAY_TMPDIR", root, grace=5.0):
            print(f"ray_tmpdir: killed pid {pid}, still alive after the test")
        shutil.rmtree(root, ignore_errors=True)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
