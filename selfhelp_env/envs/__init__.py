"""Gymnasium environments of selfhelp-env, registered on import of :mod:`selfhelp_env`."""

from __future__ import annotations

import gymnasium

_ENV_ID = "SelfHelp/SamplingSet-v0"

if _ENV_ID not in gymnasium.registry:
    gymnasium.register(
        id=_ENV_ID,
        entry_point="selfhelp_env.envs.sampling_set_v0:SamplingSetEnv",
        max_episode_steps=None,
    )
