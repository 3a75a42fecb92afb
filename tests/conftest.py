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
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

import numpy as np
import pytest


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
def rng():
    return np.random.default_rng(12345)
