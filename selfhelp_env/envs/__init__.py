"""Gymnasium environments of selfhelp-env, registered on ``import selfhelp_env`` (Gymnasium's
convention; string entry points only, so registering imports nothing heavy)."""

from __future__ import annotations

import gymnasium

_ENTRY_POINTS = {
    "SelfHelp/SamplingSet-v0": "selfhelp_env.envs.sampling_set_v0:SamplingSetEnv",
    "SelfHelp/SamplingSet-v1": "selfhelp_env.envs.sampling_set_v1:SamplingSetV1Env",
    "SelfHelp/SamplingSet-v2": "selfhelp_env.envs.sampling_set_v2:SamplingSetV2Env",
}
#: registered episode lengths (v2: ``sampling_set_v2.MAX_EPISODE_STEPS``, kept here as a literal so
#: registering imports nothing)
_MAX_EPISODE_STEPS = {"SelfHelp/SamplingSet-v2": 19}

for _id, _entry in _ENTRY_POINTS.items():
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=_entry, max_episode_steps=_MAX_EPISODE_STEPS.get(_id))
