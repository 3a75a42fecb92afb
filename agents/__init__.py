"""Agents for ``SelfHelp/SamplingSet-v0``: the paper's fixed policy, a random policy,
stable-baselines3 training (:mod:`agents.train`) and the comparison over held-out scenario seeds
(:mod:`agents.compare`).

Every agent has the stable-baselines3 ``predict(obs, state=None, episode_start=None,
deterministic=True) -> (action, state)`` signature, so fixed policies and learnt models are rolled
out by the same code (:func:`agents.rollout.run_episode`).

``agents`` is a top-level folder beside ``selfhelp_env``; run its modules from the repository root
(``python -m agents.train ...``) or through the ``selfhelp baseline`` / ``selfhelp compare`` commands.
"""

from __future__ import annotations

from agents.paper_policy import PaperPolicy
from agents.random_policy import RandomPolicy

__all__ = ["PaperPolicy", "RandomPolicy"]
