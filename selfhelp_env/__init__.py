"""selfhelp-env: a robot that improves its own FAB-MAP loop-closure detection by seeking out
the images that perplex it most (LDA topic perplexity) and retrieving similar images from a
repository into its FAB-MAP sampling set.

Importing the package registers the Gymnasium environments (``SelfHelp/SamplingSet-v0``, ``-v1``
``-v2`` and ``-v3``, string entry points only, so no environment module is imported) and sets
``MUJOCO_GL=egl`` (off-screen CPU rendering) unless the user chose a backend already
(:mod:`selfhelp_env._gl`).
"""

from __future__ import annotations

import logging

from selfhelp_env import _gl  # the GL backend choice, before anything imports mujoco

_gl.configure()

import gymnasium  # noqa: E402

__version__ = "0.1.0"

logging.getLogger(__name__).addHandler(logging.NullHandler())

PRESETS = ("paper", "small", "tiny", "city")

#: the registered environment ids by version: the one table every module takes its ids from
ENV_IDS = {"v0": "SelfHelp/SamplingSet-v0", "v1": "SelfHelp/SamplingSet-v1", "v2": "SelfHelp/SamplingSet-v2",
           "v3": "SelfHelp/SamplingSet-v3"}
#: the version commands default to
CURRENT_ENV = "v3"

# the environments and their entry points (strings: registering imports no environment)
_ENTRY_POINTS = {
    ENV_IDS["v0"]: "selfhelp_env.envs.legacy.sampling_set_v0:SamplingSetEnv",
    ENV_IDS["v1"]: "selfhelp_env.envs.legacy.sampling_set_v1:SamplingSetV1Env",
    ENV_IDS["v2"]: "selfhelp_env.envs.journey_env:JourneyEnv",
    ENV_IDS["v3"]: "selfhelp_env.envs.journey_env:JourneyEnv",
}
#: registered episode lengths and keyword arguments (``journey_env.MAX_EPISODE_STEPS`` and
#: ``VERSION_KWARGS``, kept here as literals so registering imports nothing; a test checks they agree)
_MAX_EPISODE_STEPS = {ENV_IDS["v2"]: 19, ENV_IDS["v3"]: 250}
_KWARGS = {ENV_IDS["v2"]: {"journeys": "recurring", "interval": None, "removal_memory": 1}}

for _id, _entry in _ENTRY_POINTS.items():
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=_entry, max_episode_steps=_MAX_EPISODE_STEPS.get(_id),
                           kwargs=dict(_KWARGS.get(_id, {})))
