"""A uniformly random policy (a floor for the comparison)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np


class RandomPolicy:
    """Uniform over the valid actions of the env (masked candidates and query counts excluded).

    Args:
        env: the environment (or a wrapper of it); only its spaces and action masks are read.
        seed: seed of the policy's own generator (independent of the env's).
    """

    name = "random"

    def __init__(self, env: gym.Env, seed: int | None = 0) -> None:
        self.env = env.unwrapped
        self.action_space = env.action_space
        self.rng = np.random.default_rng(seed)

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        nvec = np.asarray(self.action_space.nvec)
        masks = getattr(self.env, "action_masks", None)
        if masks is None:
            return self.rng.integers(0, nvec).astype(np.int64), state
        m = masks()
        out = np.empty(nvec.size, dtype=np.int64)
        off = 0
        for i, n in enumerate(nvec):
            allowed = np.nonzero(m[off : off + n])[0]
            out[i] = allowed[self.rng.integers(allowed.size)]
            off += n
        return out, state
