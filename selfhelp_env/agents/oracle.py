"""The oracle: a lookahead on the true metric, the ceiling of the normalised score.

:class:`OraclePolicy` is PRIVILEGED: at every step it asks the env (``SamplingSet-v1``'s
``lookahead(action, repeat)``) for the exact return each action of a small grid would earn, with
the same random draws the real steps will make, and plays the best first action. It sees the
whole-route ground truth and the future draws, so it is a ceiling for comparisons, not a
competitor.

- ``horizon="episode"`` (default): each candidate is scored as "this action now and at every
  remaining cycle" (a receding-horizon plan over the grid's constants). Re-planning can only keep
  or raise the value of the plan in hand, so on every episode its return is at least that of every
  constant policy in its grid, the paper's policy included (exactly, same draws).
- ``horizon=1``: the one-step greedy lookahead (the immediate reward only). Measured on the small
  training pool it is beaten by the best constant (k=50, n=1): a greedy step does not see that
  cheap additions pay off later, so it is no ceiling there.

:func:`normalise` maps returns to the score ``0 = random, 1 = oracle``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from selfhelp_env import _config


def _grid(full: int, preset_value: int) -> list[int]:
    """A small grid of counts up to ``full``: 0, 1, and fractions of the preset's value."""
    vals = {0, 1, preset_value // 4, preset_value // 2, preset_value, 2 * preset_value, full}
    return sorted(v for v in vals if 0 <= v <= full)


class OraclePolicy:
    """Lookahead over a grid of actions (the env's own ``paper_action`` family).

    Args:
        env: a ``SelfHelp/SamplingSet-v1`` env (or a wrapper); must expose ``lookahead``.
        k_grid, n_grid: query counts and samples per query to try (default: 0, 1, k/4, k/2, k,
            2k and the action-space maximum; the same for n, without 0).
        drop_grid: in ``select`` mode, how many of the first drop slots to drop (default: 0, K/4,
            K/2, K).
        horizon: ``"episode"`` (default) or a number of steps each candidate is played for.

    The grid always holds the paper's action. ``last_gains`` holds ``{action tuple: lookahead
    return}`` of the last decision.
    """

    name = "oracle"

    def __init__(self, env: gym.Env, k_grid: Sequence[int] | None = None, n_grid: Sequence[int] | None = None,
                 drop_grid: Sequence[int] | None = None, horizon: int | str = "episode") -> None:
        u: Any = env.unwrapped  # a SelfHelp env (each version has its own attributes)
        if horizon != "episode":
            _config.check_int("horizon", horizon, 1)
        self.horizon = horizon
        if not hasattr(u, "lookahead"):
            raise ValueError(f"the oracle needs an env with lookahead() (SelfHelp/SamplingSet-v1); got {type(u).__name__}")
        self.env = u
        ks = list(k_grid) if k_grid is not None else _grid(u.max_queries, u.k_novel)
        ns = list(n_grid) if n_grid is not None else [n for n in _grid(u.max_samples, u.n_samples) if n > 0]
        if u.action_mode == "select":
            K = u.n_drop_slots
            ds = list(drop_grid) if drop_grid is not None else sorted({0, K // 4, K // 2, K})
        else:
            ds = [0]
        actions = {tuple(u.paper_action().tolist())}
        for k in ks:
            for n in ns if k > 0 else ns[:1]:  # querying nothing: the sample count does not matter
                for d in ds:
                    actions.add(tuple(u.paper_action(k, n, d).tolist()))
        # deterministic order: cheaper actions first, so ties go to the cheaper action
        self.actions = sorted(actions, key=lambda a: (int(np.sum(a[:-1])) * a[-1], a))
        self.last_gains: dict[tuple[int, ...], float] = {}

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        u = self.env
        repeat = u.n_cycles - u.evolution.cycle if self.horizon == "episode" else int(self.horizon)
        gains = {a: u.lookahead(np.asarray(a, dtype=np.int64), repeat) for a in self.actions}
        self.last_gains = gains
        best = max(self.actions, key=lambda a: gains[a])  # max keeps the first of equal gains
        return np.asarray(best, dtype=np.int64), state


def normalise(returns: Any, random: Any, oracle: Any) -> np.ndarray:
    """Normalised score ``(returns - random) / (oracle - random)``: 0 = random, 1 = oracle.

    ``random`` and ``oracle`` are scalars or arrays that broadcast with ``returns`` (e.g. per
    scenario and reset seed, for paired normalisation). Refuses non-finite inputs and references
    where the oracle is not above random (the score would be undefined or flipped).
    """
    r, lo, hi = (np.asarray(x, dtype=np.float64) for x in (returns, random, oracle))
    for name, a in (("returns", r), ("random", lo), ("oracle", hi)):
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{name} holds non-finite values; allowed: finite returns")
    span = np.broadcast_to(hi - lo, np.broadcast_shapes(r.shape, lo.shape, hi.shape))
    if np.any(span <= 1e-12):
        raise ValueError(f"oracle - random = {float(np.min(span)):.3g} somewhere; the normalised score needs the "
                         "oracle's return above random's (pool them over more episodes, or report raw returns)")
    return (r - lo) / (hi - lo)
