"""Input checks shared by the SamplingSet environments (actions and index lists)."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces


def check_action(action: Any, space: spaces.MultiDiscrete, action_mode: str) -> np.ndarray:
    """``action`` as int64 if it is an element of ``space`` (integral floats accepted), else a
    ``ValueError`` naming the shape, the non-integer values or the first entry out of range."""
    a = np.asarray(action)
    if a.shape != space.shape:
        raise ValueError(f"action has shape {a.shape}; expected {space.shape} for action_mode={action_mode!r} "
                         f"(an element of {space})")
    if not np.issubdtype(a.dtype, np.integer):
        if not (np.issubdtype(a.dtype, np.floating) and np.all(np.isfinite(a)) and np.all(a == np.round(a))):
            raise ValueError(f"action={a.tolist()!r} must hold integers (an element of {space})")
    a = a.astype(np.int64)
    hi = space.nvec - 1
    bad = (a < 0) | (a > hi)
    if bad.any():
        i = int(np.argmax(bad))
        raise ValueError(f"action[{i}]={int(a[i])} is out of range; allowed: 0..{int(hi[i])} "
                         f"(action_mode={action_mode!r}, {space})")
    return a


def index_list(name: str, value: Any, n: int) -> np.ndarray:
    """Repository indices given exactly as integers (``1.5``, ``True`` or ``"3"`` are refused)."""
    a = np.asarray(value)
    if a.ndim != 1 or a.size == 0 or not np.issubdtype(a.dtype, np.integer):
        raise ValueError(f"{name}={value!r} must be a non-empty 1-d sequence of integer repository indices 0..{n - 1}")
    if a.min() < 0 or a.max() >= n:
        raise ValueError(f"{name} holds {a.min()}..{a.max()}; allowed: repository indices 0..{n - 1}")
    return a.astype(np.int64)
