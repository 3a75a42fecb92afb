"""Playing the compared agents on held-out scenarios: the runs of the reference agents and of the
trained models (refused when trained on a held-out scenario or in another env setting), every
(scenario, reset seed) episode of each run, and what each agent does per cycle."""

from __future__ import annotations

import functools
import json
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from scipy.stats import spearmanr

from selfhelp_env.agents import oracle, policies
from selfhelp_env.agents.rollout import MaskedModel, make_env, run_episode
from selfhelp_env.agents.train import ENV_ID_V1, ENV_ID_V2, ENV_ID_V3, check_training_pool, load_model, resolved_setting

REFERENCES = ("random", "paper", "constant", "oracle")


def behaviour(records: Sequence[Any]) -> dict[str, Any]:
    """Per-cycle behaviour over an agent's episodes: queries, samples per query, images added,
    dropped (by the agent) and removed (by the budget rule) per cycle, the final sampling-set size, and the Spearman correlation of the queries
    (and of queries x samples) with the novelty of the section the agent saw."""
    def cat(attr):
        return np.concatenate([np.asarray(getattr(r, attr, []) or [], dtype=float) for r in records])

    q, s, a = cat("n_queries"), cat("n_samples"), cat("n_added")
    rm, dr, nov = cat("n_removed"), cat("n_dropped"), cat("section_novelty")
    out: dict[str, Any] = {
        "cycles": int(q.size),
        "queries_per_cycle": float(q.mean()) if q.size else float("nan"),
        "samples_per_query": float(s[q > 0].mean()) if (q > 0).any() else 0.0,
        "added_per_cycle": float(a.mean()) if a.size else float("nan"),
        "dropped_per_cycle": float(dr.mean()) if dr.size else 0.0,  # named by the agent (select mode)
        "removed_per_cycle": float(rm.mean()) if rm.size else 0.0,  # by the env's removal rule (budget)
        "final_size": float(np.mean([r.sampling_set_size[-1] for r in records])),
        "wait_fraction": float(np.mean((q == 0) | (s == 0))) if q.size else float("nan"),
    }
    n_cyc = min((len(r.n_queries) for r in records), default=0)
    out["by_cycle"] = {
        key: [float(np.mean([getattr(r, attr)[c] for r in records])) for c in range(n_cyc)]
        for key, attr in (("queries", "n_queries"), ("samples", "n_samples"), ("added", "n_added"),
                          ("dropped", "n_dropped"), ("removed", "n_removed"), ("novelty", "section_novelty"))
        if all(len(getattr(r, attr, []) or []) >= n_cyc for r in records)
    }
    if nov.size == q.size and q.size > 2 and np.ptp(nov) > 0:
        for name, y in (("queries", q), ("draws", q * s)):
            rho = spearmanr(nov, y).statistic if np.ptp(y) > 0 else float("nan")
            out[f"spearman_{name}_vs_novelty"] = None if not np.isfinite(rho) else float(rho)
    return out


class Observed:
    """Wraps a policy to note the novelty of the section it saw before each action: the mean
    ``candidate_novelty`` of the real candidates (the section's most novel images)."""

    def __init__(self, policy: Any) -> None:
        self.policy = policy
        self.novelty: list[float] = []
        if hasattr(policy, "action_masks_fn"):
            self.action_masks_fn = True

    def predict(self, observation: Any, **kw: Any):
        m = np.asarray(observation["candidate_mask"]) > 0
        self.novelty.append(float(np.asarray(observation["candidate_novelty"])[m].mean()) if m.any() else 0.0)
        return self.policy.predict(observation, **kw)


def evaluate_runs(runs: Mapping[str, Callable[[Any], Any]], env_kwargs: Mapping[str, Any], env_id: str,
                  scenario_seeds: Sequence[int], reset_seeds: Sequence[int], progress: Any = None
                  ) -> tuple[np.ndarray, list[Any]]:
    """Every (scenario, reset seed) episode of each run on one env over the pool: ``(runs, tasks)``
    mean returns and the episode records (with ``section_novelty`` per cycle). ``runs`` maps a run
    label to ``make_policy(env)``. The same (scenario, reset seed) gives every agent the same
    initial sampling set."""
    env = make_env(env_id, **{**env_kwargs, "scenario_seeds": [int(s) for s in scenario_seeds]})
    out = np.empty((len(runs), len(scenario_seeds)))
    records = []
    try:
        for i, (label, make) in enumerate(runs.items()):
            policy = Observed(make(env))
            for j, s in enumerate(scenario_seeds):
                rets = []
                for e in reset_seeds:
                    policy.novelty = []
                    rec = run_episode(env, policy, int(e), agent=label, options={"scenario_seed": int(s)})
                    # an EpisodeRecord (v1) takes it as an extra attribute
                    rec.section_novelty = list(policy.novelty)  # type: ignore[union-attr]
                    rets.append(rec.episode_return)
                    records.append(rec)
                    if progress is not None:
                        progress.update(1)
                out[i, j] = float(np.mean(rets))
    finally:
        env.close()
    return out, records


def reference_runs(name: str, n_random: int, constant: Any = None) -> dict[str, Callable[[Any], Any]]:
    """``make_policy`` per run of a reference agent (:mod:`~selfhelp_env.agents.policies`,
    :mod:`~selfhelp_env.agents.oracle`); ``constant`` is the tuned ``ConstantChoice``."""
    if name == "random":
        return {f"random/s{i}": functools.partial(policies.RandomPolicy, seed=i) for i in range(n_random)}
    if name == "paper":
        return {"paper": lambda env: policies.PaperPolicy(env)}
    if name == "oracle":
        return {"oracle": lambda env: oracle.OraclePolicy(env)}
    if name == "constant":
        return {"constant": lambda env: policies.ConstantPolicy(env, constant.k, constant.n)}
    raise ValueError(f"reference agent {name!r} is not known; allowed: {', '.join(REFERENCES)}")


#: env options that change only what a model observes: a model is compared with its own (the
#: comparison plays it with them), so they may differ from the compared setting
OBSERVATION_ARGS = ("observe_shifts",)
#: env arguments not compared as given: the pool, the action mode and the cache may differ between
#: training and comparison; budget, cost, reward and cycles are compared as the env resolves them
#: (a default given explicitly is the same setting)
_FREE_ENV_ARGS = ("scenario_seeds", "action_mode", "cache_dir", "budget", "sample_cost", "reward", "n_cycles",
                  *OBSERVATION_ARGS)
#: the same for SamplingSet-v2 (its resolved settings: ``train.RESOLVED_V2``)
_FREE_ENV_ARGS_V2 = ("scenario_seeds", "action_mode", "cache_dir", "build", "budget", "warm_start", "sample_cost",
                     "reward", "n_steps", "temperature", "n_candidates", "n_drop_slots", "max_samples",
                     *OBSERVATION_ARGS)


def trained_models(models_dir: Path, env_kwargs: Mapping[str, Any], heldout: Sequence[int], env_id: str = ENV_ID_V1
                   ) -> list[tuple[Path, dict[str, Any]]]:
    """``[(model file, its metadata)]`` of every model in ``models_dir``, each checked against the
    compared setting: refused when trained on a compared (held-out) seed, in another env setting
    (budget, reward, cost...: everything but the pool, the action mode, the cache and what the
    model observes, :data:`OBSERVATION_ARGS`) or where a default resolved otherwise, or on another
    env; on v2 and v3 also when trained outside the training journeys."""
    free = _FREE_ENV_ARGS_V2 if env_id == ENV_ID_V2 else _FREE_ENV_ARGS

    def setting(kw):
        return {k: v for k, v in kw.items() if k not in free}

    probe = gym.make(env_id, **{**env_kwargs, "scenario_seeds": list(heldout)})
    now = resolved_setting(probe)  # defaults as they resolve today (budget, cost...)
    probe.close()
    zips = sorted(Path(models_dir).glob("*.zip"))
    if not zips:
        raise ValueError(f"--models={str(models_dir)!r} holds no model (<algo>_<mode>_s<seed>.zip)")
    out = []
    for p in zips:
        m = json.loads(p.with_suffix(".json").read_text())
        if m.get("env_id", ENV_ID_V1) != env_id:  # metadata without an env id predates v2: v1's
            raise ValueError(f"{p} was trained on {m.get('env_id', ENV_ID_V1)!r}, not the compared {env_id!r}")
        if setting(m["env_kwargs"]) != setting(env_kwargs):
            raise ValueError(f"{p} was trained with env arguments {setting(m['env_kwargs'])}, not the compared "
                             f"{setting(env_kwargs)}")
        then = m.get("env_resolved") or {}
        changed = {k: (then[k], now[k]) for k in then if k in now and then[k] != now[k]}
        if changed:
            raise ValueError(f"{p} was trained where the env resolved {', '.join(f'{k}={a!r}' for k, (a, _) in changed.items())}; "
                             f"today it resolves {', '.join(f'{k}={b!r}' for k, (_, b) in changed.items())} (a default changed)")
        overlap = sorted(set(heldout) & set(m["pool"]))
        if overlap:
            raise ValueError(f"{p} was trained on held-out scenario seeds {overlap}")
        if env_id in (ENV_ID_V2, ENV_ID_V3):
            check_training_pool(m["pool"])
        out.append((p, m))
    return out


def learnt_runs(models_dir: Path, env_kwargs: Mapping[str, Any], heldout: Sequence[int]
                ) -> tuple[dict[str, dict[str, Any]], dict[str, Any]]:
    """Group the models in ``models_dir`` by algorithm: ``{algo: {run label: make_policy}}``.
    Refuses a model trained on a held-out scenario or in another env setting (budget, reward,
    cost...: everything but the pool, the action mode and the cache; :func:`trained_models`)."""
    groups: dict[str, dict[str, Any]] = {}
    meta: dict[str, Any] = {}
    for p, _ in trained_models(models_dir, env_kwargs, heldout):
        model, m = load_model(p)
        wrap = (lambda env, model=model: MaskedModel(model)) if m["algo"] == "maskable_ppo" else (lambda env, model=model: model)
        groups.setdefault(m["algo"], {})[p.stem] = wrap
        meta.setdefault(m["algo"], []).append({k: v for k, v in m.items() if k not in ("train_returns", "eval")})
    return groups, meta
