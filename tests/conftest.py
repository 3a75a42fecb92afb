"""Shared fixtures. Tests build only the ``tiny`` preset, in temporary caches; nothing depends on a
cache left by an earlier run.

- ``tiny_cache``: the session's cache directory (also the default cache of every test, through
  ``SELFHELP_CACHE``), so the tiny worlds are rendered once per test run whoever asks first.
- ``tiny_scenario``: :meth:`Scenario.build` of ``ScenarioConfig.from_preset("tiny", seed=0)`` in
  ``tiny_cache``, built once per session. Every test that needs rendered data uses it (or loads
  the same entries from ``tiny_cache``).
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
    """The session-wide temporary cache directory (a ``Path``)."""
    root = tmp_path_factory.getbasetemp() / "selfhelp-cache"
    root.mkdir(parents=True, exist_ok=True)
    return root


@pytest.fixture(scope="session")
def tiny_scenario(tiny_cache):
    """The tiny scenario (seed 0), built once per session in ``tiny_cache``."""
    from selfhelp_env.scenario import Scenario, ScenarioConfig

    return Scenario.build(ScenarioConfig.from_preset("tiny", seed=0), cache=tiny_cache)


@pytest.fixture(autouse=True)
def _isolated_cache(tiny_cache, monkeypatch):
    """Point the default cache at the session cache (a test that needs its own cache passes one)."""
    monkeypatch.setenv("SELFHELP_CACHE", str(tiny_cache))
    yield tiny_cache


@pytest.fixture
def cache_dir(tmp_path):
    """A cache directory of this test alone."""
    return tmp_path / "cache"


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
