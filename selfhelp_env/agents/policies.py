"""The fixed reference agents: the paper's policy, a uniformly random policy and the best constant.

Every agent has stable-baselines3's ``predict(obs, state=None, episode_start=None,
deterministic=True) -> (action, state)`` and works in both SamplingSet versions and action modes.

- :class:`PaperPolicy` — Algorithm 1: the ``k`` most novel candidates, ``n`` samples each
  (the preset's ``k = 25``, ``n = 50`` by default); never names drops (the env's removal rule trims).
- :class:`RandomPolicy` — uniform over the valid actions (the env's action masks): the 0 of the
  normalised score.
- :class:`ConstantPolicy` — a fixed ``(k, n)``; :func:`tune_constant` picks the best one from a
  grid on the TRAINING pool only (held-out seeds are never used), and :func:`save_constant` /
  :func:`load_constant` keep the choice with how it was made (``results/agents/``;
  ``python -m selfhelp_env.agents.best_constant``).
"""

from __future__ import annotations

import json
import logging
from collections.abc import Sequence
from dataclasses import MISSING, asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from selfhelp_env import _config
from selfhelp_env._io import write_json_atomic
from selfhelp_env.agents.rollout import make_env, run_episode
from selfhelp_env.scenario import SPLITS, resolve_seeds

log = logging.getLogger(__name__)

#: grids of the best-constant search (clipped to the env's action space); k = 0 is "do nothing"
K_GRID = (0, 1, 2, 3, 5, 10, 25, 50)
N_GRID = (1, 2, 5, 10, 25, 50, 100)
#: reset seeds of the tuning episodes (kept apart from the evaluation reset seeds 0..E-1)
TUNING_RESET_SEED = 10_000


class PaperPolicy:
    """Always the same action: the ``k`` most novel candidates, ``n`` samples each.

    Args:
        env: the environment (or a wrapper); its action mode and sizes fix the action.
        k, n: override the preset's values (``None``: the preset's ``k_novel`` and ``n_samples``).
    """

    name = "paper"

    def __init__(self, env: gym.Env, k: int | None = None, n: int | None = None) -> None:
        u: Any = env.unwrapped  # a SelfHelp env (each version has its own attributes)
        self.action = u.paper_action(k, n)

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        return self.action.copy(), state


class ConstantPolicy(PaperPolicy):
    """A fixed ``(k, n)`` (e.g. the best constant of :func:`tune_constant`)."""

    def __init__(self, env: gym.Env, k: int, n: int) -> None:
        super().__init__(env, k, n)
        self.k, self.n = int(k), int(n)
        self.name = f"constant(k={self.k},n={self.n})"


class RandomPolicy:
    """Uniform over the valid actions of the env (masked candidates, slots and counts excluded).

    Args:
        env: the environment (or a wrapper of it); only its spaces and action masks are read.
        seed: seed of the policy's own generator (independent of the env's).
    """

    name = "random"

    def __init__(self, env: gym.Env, seed: int | Sequence[int] | None = 0) -> None:
        self.env: Any = env.unwrapped  # a SelfHelp env (each version has its own attributes)
        space: Any = env.action_space  # MultiDiscrete
        self.nvec = np.asarray(space.nvec)
        self.rng = np.random.default_rng(seed)

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        masks = getattr(self.env, "action_masks", None)
        if masks is None:
            return self.rng.integers(0, self.nvec).astype(np.int64), state
        m = masks()
        out = np.empty(self.nvec.size, dtype=np.int64)
        off = 0
        for i, n in enumerate(self.nvec):
            allowed = np.flatnonzero(m[off: off + n])
            out[i] = allowed[self.rng.integers(allowed.size)]
            off += n
        return out, state


@dataclass(frozen=True)
class ConstantChoice:
    """The best constant and how it was chosen."""

    k: int
    n: int
    env_id: str
    env_kwargs: dict[str, Any]
    train_seeds: tuple[int, ...]
    episodes_per_seed: int
    criterion: str = "highest mean return over training scenarios x tuning episodes; ties: fewer k*n"
    grid_return: dict[str, float] = field(default_factory=dict)  # "k,n" -> mean return

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["train_seeds"] = list(self.train_seeds)
        return d


def tune_constant(
    env_kwargs: dict[str, Any],
    train_seeds: Any = "train",
    episodes: int = 2,
    k_grid: Sequence[int] = K_GRID,
    n_grid: Sequence[int] = N_GRID,
    env_id: str = "SelfHelp/SamplingSet-v1",
    progress: bool = False,
) -> ConstantChoice:
    """Grid search of the mean return of ``paper_action(k, n)`` on the TRAINING scenarios.

    Each ``(k, n)`` runs ``episodes`` episodes (reset seeds ``TUNING_RESET_SEED + e``, never the
    evaluation reset seeds) on every training scenario; the same reset seeds for every grid point,
    so the comparison is paired. Held-out seeds are refused.
    """
    seeds = resolve_seeds(train_seeds)
    leaked = sorted(set(seeds) & set(SPLITS["heldout"]))
    if leaked:
        raise ValueError(f"train_seeds hold held-out seeds {leaked}; the best constant is tuned on training seeds only")
    _config.check_int("episodes", episodes, 1)
    table: dict[tuple[int, int], list[float]] = {}
    v1 = env_id.endswith("-v1")
    envs = [make_env(env_id, **{**env_kwargs, "scenario_seeds": list(seeds)})] if v1 else [
        make_env(env_id, **{**env_kwargs, "scenario_seed": int(s)}) for s in seeds]
    u: Any = envs[0].unwrapped  # a SelfHelp env (each version has its own attributes)
    grid = [(k, n) for k in k_grid for n in n_grid if k <= u.max_queries and n <= u.max_samples]
    bar = None
    if progress:
        bar = tqdm(total=len(grid) * len(seeds) * episodes, desc="best constant", unit="episode")
    for k, n in grid:
        for i, s in enumerate(seeds):
            env = envs[0] if v1 else envs[i]
            pol = ConstantPolicy(env, k, n)
            for e in range(episodes):
                opts = {"scenario_seed": int(s)} if v1 else None
                rec = run_episode(env, pol, TUNING_RESET_SEED + e, agent=pol.name, options=opts)
                table.setdefault((k, n), []).append(rec.episode_return)
                if bar is not None:
                    bar.update(1)
    if bar is not None:
        bar.close()
    for env in envs:
        env.close()
    mean = {kn: float(np.mean(v)) for kn, v in table.items()}
    k, n = max(mean, key=lambda kn: (mean[kn], -kn[0] * kn[1], -kn[0]))
    log.info("best constant k=%d n=%d (mean training return %.4f)", k, n, mean[(k, n)])
    resolved = {**env_kwargs, "budget": u.budget, "sample_cost": u.sample_cost, "n_cycles": u.n_cycles}
    return ConstantChoice(int(k), int(n), env_id, resolved, tuple(seeds), int(episodes),
                          grid_return={f"{a},{b}": v for (a, b), v in mean.items()})


def save_constant(choice: ConstantChoice, path: str | Path) -> Path:
    """Write the choice (and its grid of training returns) as JSON."""
    return write_json_atomic(path, choice.to_dict(), sort_keys=True, default=str)


def load_constant(path: str | Path) -> ConstantChoice:
    """The choice saved by :func:`save_constant`, checked whole: ``ValueError`` naming ``path``
    for a file that cannot be read, is not JSON, or lacks, adds or mistypes a field."""
    path = Path(path)
    try:
        d = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ValueError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    except (ValueError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: not valid JSON ({exc}); allowed: a file written by save_constant "
                         "(python -m selfhelp_env.agents.best_constant)") from None
    names = [f.name for f in fields(ConstantChoice)]
    required = [f.name for f in fields(ConstantChoice) if f.default is MISSING and f.default_factory is MISSING]
    if not isinstance(d, dict):
        raise ValueError(f"{path}: a JSON {type(d).__name__}, not an object; allowed: an object with the keys "
                         f"{', '.join(required)}")
    missing, unknown = [k for k in required if k not in d], sorted(set(d) - set(names))
    problems = ([f"missing keys {', '.join(missing)}"] if missing else []) + (
        [f"unknown keys {', '.join(unknown)}"] if unknown else [])
    if problems:
        raise ValueError(f"{path}: {'; '.join(problems)}; allowed: the keys {', '.join(names)} "
                         f"({', '.join(required)} required)")
    try:
        return ConstantChoice(
            k=_config.check_int("k", d["k"], 0), n=_config.check_int("n", d["n"], 0),
            env_id=_text("env_id", d["env_id"]), env_kwargs=_object("env_kwargs", d["env_kwargs"]),
            train_seeds=resolve_seeds(d["train_seeds"], "train_seeds"),
            episodes_per_seed=_config.check_int("episodes_per_seed", d["episodes_per_seed"], 1),
            **({"criterion": _text("criterion", d["criterion"])} if "criterion" in d else {}),
            grid_return={str(key): _config.check_float(f"grid_return[{key!r}]", v)
                         for key, v in _object("grid_return", d.get("grid_return", {})).items()})
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


def _text(name: str, value: Any) -> str:
    if not isinstance(value, str):
        raise ValueError(f"{name}={value!r} must be a string")
    return value


def _object(name: str, value: Any) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise ValueError(f"{name}={value!r} must be a JSON object")
    return value
