"""Agents for the ``SelfHelp/SamplingSet`` environments: the paper's fixed policy, a random policy,
the best constant, an oracle, stable-baselines3 training (:mod:`selfhelp_env.agents.train`) and the
rliable comparison over held-out scenario seeds (:mod:`selfhelp_env.agents.compare`).

Every agent has the stable-baselines3 ``predict(obs, state=None, episode_start=None,
deterministic=True) -> (action, state)`` signature, so fixed policies and learnt models are rolled
out by the same code (:func:`selfhelp_env.agents.rollout.run_episode`).

Commands: ``selfhelp baseline`` / ``selfhelp compare`` / ``selfhelp sweep``, or from a checkout
``python -m agents.train`` and ``python -m agents.paper_policy`` (thin scripts in the top-level
``agents/`` folder, which is not installed).

Submodules are imported lazily (the policies resolve on first access), so
``python -m selfhelp_env.agents.<module>`` does not import the module twice.
"""

from __future__ import annotations

import importlib
from typing import Any

_LAZY = {
    "PaperPolicy": "selfhelp_env.agents.policies",
    "RandomPolicy": "selfhelp_env.agents.policies",
    "ConstantPolicy": "selfhelp_env.agents.policies",
    "OraclePolicy": "selfhelp_env.agents.oracle",
}

__all__ = list(_LAZY)


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
