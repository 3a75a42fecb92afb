"""A constant policy tuned on the training seeds: the best fixed ``(k, n)`` ("query the k most novel,
n samples each") from a small grid. A strong non-learning reference for the learnt agents: if RL
does not beat it, the RL agent has learnt at most a better constant."""

from __future__ import annotations

from typing import Any

import numpy as np

from selfhelp_env.agents.paper_policy import PaperPolicy

K_GRID = (0, 1, 2, 3, 5, 10, 25, 50)
N_GRID = (1, 2, 5, 10, 25, 50, 100)


def tune_constant(
    env_kwargs: dict[str, Any],
    train_seeds: list[int],
    episodes: int = 2,
    k_grid=K_GRID,
    n_grid=N_GRID,
) -> tuple[int, int, dict[tuple[int, int], float]]:
    """Grid search of the mean return of ``paper_action(k, n)`` over training scenarios and reset
    seeds ``1000..1000+episodes-1`` (not the evaluation reset seeds). Returns ``(k, n, table)``."""
    from selfhelp_env.agents.rollout import make_env, run_episode

    table: dict[tuple[int, int], list[float]] = {}
    for s in train_seeds:
        env = make_env(**{**env_kwargs, "scenario_seed": int(s)})
        u = env.unwrapped
        for k in k_grid:
            if k > u.max_queries:
                continue
            for n in n_grid:
                if n > u.max_samples:
                    continue
                pol = PaperPolicy(env, k, n)
                for e in range(episodes):
                    table.setdefault((k, n), []).append(run_episode(env, pol, 1000 + e).episode_return)
        env.close()
    mean = {kn: float(np.mean(v)) for kn, v in table.items()}
    (k, n) = max(mean, key=lambda kn: (mean[kn], -kn[0] * kn[1]))  # ties: the cheaper action
    return k, n, mean


class TunedPolicy(PaperPolicy):
    name = "tuned"
