"""Gymnasium environments of selfhelp-env, registered on ``import selfhelp_env`` (Gymnasium's
convention; string entry points only, so registering imports nothing heavy)."""

from __future__ import annotations

import gymnasium

_ENTRY_POINTS = {
    "SelfHelp/SamplingSet-v0": "selfhelp_env.envs.sampling_set_v0:SamplingSetEnv",
    "SelfHelp/SamplingSet-v1": "selfhelp_env.envs.sampling_set_v1:SamplingSetV1Env",
}

for _id, _entry in _ENTRY_POINTS.items():
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=_entry, max_episode_steps=None)
