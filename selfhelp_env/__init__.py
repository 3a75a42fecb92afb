"""selfhelp-env: a robot that improves its own FAB-MAP loop-closure detection by seeking out
the images that perplex it most (LDA topic perplexity) and retrieving similar images from a
repository into its FAB-MAP sampling set.

Importing the package registers the Gymnasium environments (``SelfHelp/SamplingSet-v0``, ``-v1`` and ``-v2``,
string entry points only) and
sets ``MUJOCO_GL=egl`` (off-screen CPU rendering) unless the user chose a backend already
(:mod:`selfhelp_env._gl`).
"""

from __future__ import annotations

import logging

from selfhelp_env import _gl  # noqa: E402  (the GL backend choice, before anything imports mujoco)

_gl.configure()

__version__ = "0.1.0"

logging.getLogger(__name__).addHandler(logging.NullHandler())

from selfhelp_env import envs as _envs  # noqa: E402,F401  (registers the environments)

PRESETS = ("paper", "small", "tiny")
