"""Shared fixtures: every test works in a fresh temporary cache directory and builds only the
``tiny`` preset; nothing depends on a cache left by an earlier run."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

import numpy as np
import pytest


@pytest.fixture(autouse=True)
def _isolated_cache(tmp_path_factory, monkeypatch):
    """Point the default cache at a per-session temporary directory."""
    root = tmp_path_factory.getbasetemp() / "selfhelp-cache"
    monkeypatch.setenv("SELFHELP_CACHE", str(root))
    yield root


@pytest.fixture
def cache_dir(tmp_path):
    """A cache directory of this test alone."""
    return tmp_path / "cache"


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
