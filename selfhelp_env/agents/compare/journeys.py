"""The comparison on the journey envs ``SelfHelp/SamplingSet-v2`` and ``-v3``: the reference
policies and the trained models on held-out journeys, split by split, scored with rliable
(``selfhelp compare --env v2|v3``; v3's tuned references are read from the folder
``leaderboard_v3 tune`` writes: :func:`load_references_v3`, :func:`compare_v3`).

Agents and runs:

- the references of :mod:`selfhelp_env.agents.references`: ``paper``, ``random`` (``random_runs``
  policy seeds), ``best_constant`` and ``best_schedule`` (tuned on TRAINING journeys only:
  :class:`~selfhelp_env.agents.references.Tuned` files), ``heuristic``, and ``reference``, the best
  per episode of the privileged ``grid_oracle``, ``greedy`` and ``receding`` (each played too);
- every model of a models folder (:mod:`selfhelp_env.agents.train`), one run per training seed,
  grouped by algorithm (``ppo``, ``maskable_ppo``, ``recurrent_ppo``).

Every run plays episodes with reset seeds ``0..E-1`` on every journey of a split (a *task*); the
same (journey, reset seed) gives every agent the same warm start and draws. A run's score on a task
is its mean return over the episodes, normalised per journey: 0 = the random runs' mean return,
1 = the reference's. Per split (:func:`split_statistics`):

- per agent the IQM, mean, median and optimality gap of the normalised score with 95 %
  intervals of rliable's stratified bootstrap (runs within tasks and tasks), the probability of
  improvement ``P(X > Y)`` over every other agent (``prob_improvement_vs_<Y>`` with
  ``_ci_low``/``_ci_high`` from a bootstrap over the journeys, paired, and the runs within them), the raw return in AP points (per episode and per step, with the same
  bootstrap's interval) and what the agent does per step (:func:`~selfhelp_env.agents.evaluation.behaviour`);
- ``reference_minus_best_schedule_points``: the paired per-episode difference of the reference's
  and the best schedule's returns, in AP points per step, ``{mean, ci_low, ci_high}`` by the
  stratified bootstrap over episodes within journeys and over journeys;
- the criteria (:data:`CRITERIA`), each with its rule and verdict.

Episodes run as tasks of (run, journey) in spawned workers (``workers``), each written to
``work_dir`` when it finishes; a restarted comparison reads the finished ones back (a file counts
only for the same run, setting, journey and reset seeds).
"""

from __future__ import annotations

import hashlib
import json
import logging
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from selfhelp_env import ENV_IDS, _config
from selfhelp_env._io import write_json_atomic, write_text_atomic
from selfhelp_env._workers import run_tasks
from selfhelp_env.agents import references
from selfhelp_env.agents.evaluation import OBSERVATION_ARGS, Observed, behaviour, trained_models
from selfhelp_env.agents.rollout import JourneyRecord, MaskedModel, run_journey
from selfhelp_env.agents.scores import mean_interval, normalise, rliable_summary
from selfhelp_env.agents.train import ENV_ID_V2, MODES, check_training_pool, load_model, resolved_setting
from selfhelp_env.scenario import SPLITS, resolve_seeds

log = logging.getLogger(__name__)

ENV_ID_V3 = ENV_IDS["v3"]
#: the references in compare.json, in table order (``reference``: the best privileged per episode)
REFERENCE_NAMES = ("paper", "random", "best_constant", "best_schedule", "heuristic", "reference")
PRIVILEGED = references.PRIVILEGED
#: per env version: its references in table order, its privileged ones, its observation-only
#: closed-loop rule and the agents a learnt one is tested against
VERSIONS: dict[str, dict[str, Any]] = {
    ENV_ID_V2: {"names": REFERENCE_NAMES, "privileged": PRIVILEGED, "closed_loop": "heuristic",
                "versus": ("best_schedule", "paper"), "reference_version": "v2"},
    ENV_ID_V3: {"names": references.REFERENCES_V3, "privileged": references.PRIVILEGED_V3, "closed_loop": "rebuild",
                "versus": ("best_schedule", "rebuild"), "reference_version": "v3"},
}
DEFAULT_SPLITS = ("heldout", "unseen")
#: the design the criteria are measured on: journeys per split and episodes per journey, at least
MIN_JOURNEYS, MIN_EPISODES = 10, 5
#: headroom: the best constant's and the best schedule's IQM are at most this
HEADROOM_IQM = 0.6
#: the reference leads the best schedule by at least this many AP points per step
LEAD_POINTS = 1.0
#: the criteria (fixed before any result), by key
CRITERIA = {
    "headroom_best_constant": f"the best constant's IQM of the normalised score is at most {HEADROOM_IQM} "
                              "(point estimate; its interval is reported, and `interval_at_most` says whether "
                              "its upper end is too)",
    "headroom_best_schedule": f"the best schedule's IQM of the normalised score is at most {HEADROOM_IQM} "
                              "(as above)",
    "reference_leads_best_schedule": f"reference minus best schedule is at least {LEAD_POINTS} AP point per step "
                                     "(mean of the paired per-episode differences) and its 95 % interval excludes 0 "
                                     "(ci_low > 0)",
    "heuristic_beats_best_schedule": "the 95 % interval of P(heuristic > best schedule) lies above 0.5",
    "closed_loop_beats_best_constant": "the 95 % interval of P(rebuild > best constant) lies above 0.5",
    "closed_loop_beats_best_schedule": "the 95 % interval of P(rebuild > best schedule) lies above 0.5",
    "sample_size": f"at least {MIN_JOURNEYS} journeys with at least {MIN_EPISODES} episodes each",
}
#: the test of "X beats Y", reported for each learnt agent against the best schedule and the paper policy
BEATS_RULE = "X beats Y when the 95 % interval of P(X > Y) lies above 0.5 (loses: below 0.5; else not shown)"
#: version of the episode files in ``work_dir``
EPISODES_VERSION = 1


@dataclass(frozen=True)
class Run:
    """One run of a compared agent: its agent (group) name, its label and how its policy is made
    (JSON-able, so a spawned worker can make it): ``kind`` "reference" (``params``: ``name`` of
    :func:`~selfhelp_env.agents.references.reference_factories`, ``seed`` for random,
    ``constant``/``schedule``) or "model" (``params``: ``path``, ``algo``, ``size``, ``mtime_ns``)."""

    agent: str
    label: str
    kind: str
    action_mode: str
    params: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def reference_runs(constant: Sequence[int] | None, schedule: Sequence[Sequence[int]] | None, n_random: int,
                   action_mode: str = "counts", env_id: str = ENV_ID_V2, threshold: float | None = None) -> list[Run]:
    """The runs of every reference (the privileged ones hold the tuned constant and schedule as plans;
    v3's ``rebuild`` its tuned ``threshold``). Runs of another env than v2 name it in ``params``."""
    n_random = _config.check_int("random_runs", n_random, 1)
    v = VERSIONS[_config.check_choice("env_id", env_id, tuple(VERSIONS))]
    tuned = {"constant": None if constant is None else [int(x) for x in constant],
             "schedule": None if schedule is None else [[int(x) for x in a] for a in schedule]}
    env = {} if env_id == ENV_ID_V2 else {"env_id": env_id}
    runs = [Run("paper", "paper", "reference", action_mode, {"name": "paper", **env})]
    runs += [Run("random", f"random/s{i}", "reference", action_mode, {"name": "random", "seed": i, **env})
             for i in range(n_random)]
    if constant is not None:
        runs.append(Run("best_constant", "best_constant", "reference", action_mode,
                        {"name": "best_constant", **tuned, **env}))
    if schedule is not None:
        runs.append(Run("best_schedule", "best_schedule", "reference", action_mode,
                        {"name": "best_schedule", **tuned, **env}))
    rule = v["closed_loop"]
    if rule == "heuristic":
        runs.append(Run("heuristic", "heuristic", "reference", action_mode, {"name": "heuristic"}))
    elif threshold is not None:
        runs.append(Run(rule, rule, "reference", action_mode, {"name": rule, "threshold": float(threshold), **env}))
    runs += [Run(n, n, "reference", action_mode, {"name": n, **tuned, **env}) for n in v["privileged"]]
    return runs


def model_runs(models_dir: str | Path, env_kwargs: Mapping[str, Any], journeys: Sequence[int],
               env_id: str = ENV_ID_V2) -> list[Run]:
    """One run per model in ``models_dir`` (checked by :func:`~selfhelp_env.agents.evaluation.trained_models`:
    trained on ``env_id``, on training journeys only, none of ``journeys``, in the compared setting).
    A model that observed more (:data:`~selfhelp_env.agents.evaluation.OBSERVATION_ARGS`) is played
    with its own observation (``params["observation"]``) and is an agent of its own:
    ``ppo+shifts``."""
    out = []
    env = {} if env_id == ENV_ID_V2 else {"env_id": env_id}
    for p, m in trained_models(Path(models_dir), env_kwargs, list(journeys), env_id=env_id):
        st = p.stat()
        observed = {k: m["env_kwargs"][k] for k in OBSERVATION_ARGS if m["env_kwargs"].get(k)}
        agent = "+".join([m["algo"], *(k.removeprefix("observe_") for k in observed)])
        out.append(Run(agent, p.stem, "model", MODES[m["algo"]],
                       {"path": str(p.resolve()), "algo": m["algo"], "seed": int(m["seed"]), "size": st.st_size,
                        "mtime_ns": st.st_mtime_ns, "timesteps": int(m["timesteps"]), **env,
                        **({"observation": observed} if observed else {})}))
    return out


_MODELS: dict[tuple[str, int], Any] = {}


def make_policy(run: Run, env: gym.Env, journey: int) -> Any:
    """The policy of ``run`` in ``env`` (a random run is seeded by its policy seed and the journey,
    so its episodes do not depend on which worker plays them)."""
    p = run.params
    if run.kind == "model":
        key = (p["path"], p["mtime_ns"])
        if key not in _MODELS:
            _MODELS[key] = load_model(p["path"])[0]
        model = _MODELS[key]
        return MaskedModel(model) if p["algo"] == "maskable_ppo" else model
    if p["name"] == "random":
        return references.RandomPolicy(env, seed=[int(p["seed"]), int(journey)])
    version = VERSIONS[p.get("env_id", ENV_ID_V2)]["reference_version"]
    return references.reference_factories(p.get("constant"), p.get("schedule"), threshold=p.get("threshold"),
                                          version=version)[p["name"]](env)


def play(run: dict[str, Any], env_kwargs: Mapping[str, Any], journey: int, reset_seeds: Sequence[int]
         ) -> list[dict[str, Any]]:
    """Every episode (reset seeds ``reset_seeds``) of ``run`` on ``journey``, as record dicts
    (:class:`~selfhelp_env.agents.rollout.JourneyRecord` fields, with the novelty the agent saw)."""
    r = Run(**run)
    env = gym.make(r.params.get("env_id", ENV_ID_V2), **{**env_kwargs, **r.params.get("observation", {}),
                                                         "scenario_seeds": [int(journey)], "action_mode": r.action_mode})
    try:
        policy = Observed(make_policy(r, env, int(journey)))
        out = []
        for e in reset_seeds:
            policy.novelty = []
            rec = run_journey(env, policy, int(e), agent=r.label)
            rec.section_novelty = list(policy.novelty)
            out.append(rec.to_dict())
        return out
    finally:
        env.close()


def _task_key(run: Run, env_kwargs: Mapping[str, Any], journey: int, reset_seeds: Sequence[int]) -> str:
    blob = json.dumps({"run": run.to_dict(), "env": {k: v for k, v in env_kwargs.items() if k != "cache_dir"},
                       "journey": int(journey), "reset_seeds": [int(e) for e in reset_seeds],
                       "version": EPISODES_VERSION}, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def _episode_file(work_dir: Path, run: Run, key: str, journey: int) -> Path:
    safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in run.label)
    return work_dir / safe / f"j{int(journey)}-{key}.json"


def play_and_keep(run: dict[str, Any], env_kwargs: Mapping[str, Any], journey: int, reset_seeds: Sequence[int],
                  path: str | None, key: str) -> list[dict[str, Any]]:
    """:func:`play`, then (with ``path``) its records written there atomically with ``key``."""
    recs = play(run, env_kwargs, journey, reset_seeds)
    if path is not None:
        write_json_atomic(path, {"version": EPISODES_VERSION, "key": key, "run": run, "journey": int(journey),
                                 "records": recs})
    return recs


def _read_episodes(path: Path, key: str) -> list[dict[str, Any]] | None:
    try:
        d = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(d, dict) or d.get("key") != key or d.get("version") != EPISODES_VERSION:
        return None
    return d.get("records")


#: relative cost of a run's episodes, for the order in which tasks start (the longest first)
_COST = {"grid_oracle": 100, "receding": 30, "greedy": 5}


def evaluate(runs: Sequence[Run], env_kwargs: Mapping[str, Any], journeys: Sequence[int], reset_seeds: Sequence[int],
             work_dir: str | Path | None = None, workers: int = 1, progress: bool = False
             ) -> dict[str, dict[int, list[JourneyRecord]]]:
    """``{run label: {journey: [records]}}`` of every (run, journey) task, ``workers`` at a time in
    spawned processes; with ``work_dir`` each finished task is kept there and found again by a
    restart (see the module docstring)."""
    workers = _config.check_int("workers", workers, 1)
    wd = None if work_dir is None else Path(work_dir)
    out: dict[str, dict[int, list[JourneyRecord]]] = {r.label: {} for r in runs}
    todo, where = [], []
    for r in sorted(runs, key=lambda r: -_COST.get(r.agent, 1)):
        for j in journeys:
            key = _task_key(r, env_kwargs, j, reset_seeds)
            path = None if wd is None else _episode_file(wd, r, key, j)
            found = None if path is None else _read_episodes(path, key)
            if found is not None:
                out[r.label][int(j)] = [JourneyRecord(**d) for d in found]
                continue
            todo.append((r.to_dict(), dict(env_kwargs), int(j), [int(e) for e in reset_seeds],
                         None if path is None else str(path), key))
            where.append((r.label, int(j)))
    if len(todo) < len(runs) * len(journeys):
        log.info("%d of %d (run, journey) tasks were finished before", len(runs) * len(journeys) - len(todo),
                 len(runs) * len(journeys))
    if todo:
        results = run_tasks(play_and_keep, todo, workers, desc="episodes" if progress else None)
        for (label, j), recs in zip(where, results, strict=True):
            out[label][j] = [JourneyRecord(**d) for d in recs]
    return out


# ----------------------------------------------------------------------------------------------
# statistics of one split


def _returns(records: Mapping[str, Mapping[int, Sequence[JourneyRecord]]], runs: Sequence[Run],
             journeys: Sequence[int], n_episodes: int, privileged: Sequence[str] = PRIVILEGED) -> dict[str, np.ndarray]:
    """``{agent: (runs, journeys, episodes)}`` returns in AP points; ``reference``: the per-episode
    best of the privileged runs."""
    by_agent: dict[str, list[np.ndarray]] = {}
    for r in runs:
        m = np.array([[rec.episode_return for rec in records[r.label][int(j)]] for j in journeys], dtype=float)
        if m.shape != (len(journeys), n_episodes):
            raise ValueError(f"run {r.label} has {m.shape} episodes; expected {(len(journeys), n_episodes)}")
        by_agent.setdefault(r.agent, []).append(m)
    out = {a: np.stack(v) for a, v in by_agent.items()}
    held = [out[n][0] for n in privileged if n in out]
    if held:
        out["reference"] = np.max(np.stack(held), axis=0)[None]
    return out


def verdict_beats(p: float, lo: float, hi: float) -> str:
    """:data:`BEATS_RULE` on a probability of improvement and its interval."""
    return "beats" if lo > 0.5 else "loses" if hi < 0.5 else "not shown"


def split_statistics(records: Mapping[str, Mapping[int, Sequence[JourneyRecord]]], runs: Sequence[Run],
                     journeys: Sequence[int], reset_seeds: Sequence[int], n_steps: int, reps: int = 2000,
                     seed: int = 0, env_id: str = ENV_ID_V2) -> dict[str, Any]:
    """Every statistic of one split (see the module docstring): ``agents``, ``privileged``,
    ``reference_minus_best_schedule_points``, ``criteria``, ``normalisation``, ``raw_returns``
    (``{agent: (runs, journeys, episodes)}`` AP points) and ``scores`` (``{agent: (runs, kept
    journeys)}`` normalised)."""
    journeys = [int(j) for j in journeys]
    n_steps = _config.check_int("n_steps", n_steps, 1)
    v = VERSIONS[env_id]
    PRIV = v["privileged"]
    ret = _returns(records, runs, journeys, len(reset_seeds), PRIV)
    for need in ("random", "reference"):
        if need not in ret:
            raise ValueError(f"the runs hold no {need!r} agent; it defines the normalisation (0 = random, 1 = reference)")
    means = {a: v.mean(axis=2) for a, v in ret.items()}
    scores, norm = normalise(means, "random", "reference")
    learnt = sorted({r.agent for r in runs if r.kind == "model"})
    names = [n for n in v["names"] if n in scores] + learnt
    summary = rliable_summary({n: scores[n] for n in names}, reps=reps, seed=seed, versus=names)
    raw = mean_interval({n: means[n] / n_steps for n in names + [p for p in PRIV if p in means]}, reps, seed + 2)
    by_agent: dict[str, list[JourneyRecord]] = {}
    for r in runs:
        by_agent.setdefault(r.agent, []).extend(rec for j in journeys for rec in records[r.label][j])
    for n in names:
        d = summary[n]
        d["raw_return_mean"] = float(means[n].mean())
        d["raw_return_per_step"] = raw[n]["mean"]
        d["raw_return_per_step_ci_low"], d["raw_return_per_step_ci_high"] = raw[n]["ci_low"], raw[n]["ci_high"]
        if n != "reference":
            d["journey_metric_points"] = float(100.0 * np.mean([rec.journey_metric for rec in by_agent[n]]))
            d["behaviour"] = behaviour(by_agent[n])
    priv = [p for p in PRIV if p in scores]
    privileged: dict[str, Any] = {}
    if priv:
        psum = rliable_summary({p: scores[p] for p in priv}, reps=reps, seed=seed, versus=[])
        best = np.argmax(np.stack([ret[p][0] for p in priv]), axis=0)
        for i, p in enumerate(priv):
            privileged[p] = {**psum[p], "raw_return_mean": float(means[p].mean()),
                             "raw_return_per_step": raw[p]["mean"], "best_share": float(np.mean(best == i)),
                             "behaviour": behaviour(by_agent[p])}
    diff = None
    if "best_schedule" in ret:
        d = (ret["reference"][0] - ret["best_schedule"][0]) / n_steps  # (journeys, episodes), paired
        diff = mean_interval({"d": d.T}, reps, seed + 3)["d"]
        diff["per_journey"] = d.mean(axis=1).tolist()
    out = {
        "journeys": journeys, "episodes": len(reset_seeds), "agents": summary, "privileged": privileged,
        "reference_minus_best_schedule_points": diff,
        "normalisation": {"zero": "random", "one": "reference", **norm},
        "raw_returns": {a: v.tolist() for a, v in ret.items()},
        "scores": {n: scores[n].tolist() for n in names},
    }
    out["criteria"] = split_criteria(out, learnt, env_id)
    return out


def split_criteria(stats: Mapping[str, Any], learnt: Sequence[str], env_id: str = ENV_ID_V2) -> dict[str, Any]:
    """The criteria of one split's statistics: :data:`CRITERIA` (``holds``) and, for each learnt
    agent, ``<agent>_vs_best_schedule`` and ``<agent>_vs_paper`` (``verdict`` by :data:`BEATS_RULE`)."""
    ag = stats["agents"]
    out: dict[str, Any] = {}
    for name in ("best_constant", "best_schedule"):
        if name in ag:
            d = ag[name]
            out[f"headroom_{name}"] = {"rule": CRITERIA[f"headroom_{name}"], "iqm": d["iqm"], "ci_low": d["iqm_ci_low"],
                                       "ci_high": d["iqm_ci_high"], "holds": bool(d["iqm"] <= HEADROOM_IQM),
                                       "interval_at_most": bool(d["iqm_ci_high"] <= HEADROOM_IQM)}
    diff = stats["reference_minus_best_schedule_points"]
    if diff is not None:
        out["reference_leads_best_schedule"] = {
            "rule": CRITERIA["reference_leads_best_schedule"], "mean": diff["mean"], "ci_low": diff["ci_low"],
            "ci_high": diff["ci_high"], "holds": bool(diff["mean"] >= LEAD_POINTS and diff["ci_low"] > 0.0)}

    def beats(x: str, y: str) -> dict[str, Any] | None:
        k = f"prob_improvement_vs_{y}"
        if x not in ag or k not in ag[x]:
            return None
        p, lo, hi = ag[x][k], ag[x][f"{k}_ci_low"], ag[x][f"{k}_ci_high"]
        return {"rule": BEATS_RULE, "p": p, "ci_low": lo, "ci_high": hi, "verdict": verdict_beats(p, lo, hi)}

    h = beats("heuristic", "best_schedule")
    if h is not None:
        out["heuristic_beats_best_schedule"] = {**h, "rule": CRITERIA["heuristic_beats_best_schedule"],
                                                "holds": h["verdict"] == "beats"}
    for y in ("best_constant", "best_schedule"):
        c = beats("rebuild", y)
        if c is not None:
            out[f"closed_loop_beats_{y}"] = {**c, "rule": CRITERIA[f"closed_loop_beats_{y}"],
                                             "holds": c["verdict"] == "beats"}
    for a in learnt:
        for y in VERSIONS[env_id]["versus"]:
            v = beats(a, y)
            if v is not None:
                out[f"{a}_vs_{y}"] = v
    out["sample_size"] = {"rule": CRITERIA["sample_size"], "journeys": len(stats["journeys"]),
                          "episodes": stats["episodes"],
                          "holds": bool(len(stats["journeys"]) >= MIN_JOURNEYS and stats["episodes"] >= MIN_EPISODES)}
    return out


def combined_criteria(by_split: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    """Each criterion over the splits: its rule, its numbers per split (``values``), per split its
    ``holds`` or, for the learnt agents' reports, its ``verdict`` (``by_split``), and ``holds``
    (the criterion holds in every split)."""
    keys: list[str] = []
    for s in by_split.values():
        keys += [k for k in s["criteria"] if k not in keys]
    out: dict[str, Any] = {}
    for k in keys:
        per = {split: s["criteria"][k] for split, s in by_split.items() if k in s["criteria"]}
        first = next(iter(per.values()))
        entry: dict[str, Any] = {"rule": first["rule"],
                                 "values": {split: {n: v for n, v in c.items() if n != "rule"} for split, c in per.items()}}
        if "holds" in first:
            entry["by_split"] = {split: c["holds"] for split, c in per.items()}
            entry["holds"] = bool(all(entry["by_split"].values()) and len(per) == len(by_split))
        else:
            entry["by_split"] = {split: c["verdict"] for split, c in per.items()}
        out[k] = entry
    return out


# ----------------------------------------------------------------------------------------------
# the whole comparison


def check_tuned(tuned: references.Tuned, kind: str, resolved: Mapping[str, Any], journeys: Sequence[int]) -> None:
    """Refuse a tuned reference of another kind, tuned off the training split or on a compared
    journey, or in another setting (budget, cost, steps, action mode)."""
    if tuned.kind != kind:
        raise ValueError(f"the best {kind} file holds a {tuned.kind!r}, not a {kind!r}")
    try:
        check_training_pool(tuned.train_seeds)
    except ValueError as exc:
        raise ValueError(f"the best {kind} was tuned off the training split: {exc}") from None
    if set(tuned.train_seeds) & set(journeys):
        raise ValueError(f"the best {kind} was tuned on compared journeys {sorted(set(tuned.train_seeds) & set(journeys))}")
    # v3's schedules stretch to a journey's length (``SchedulePolicy``): its steps need not agree
    keys = ("budget", "sample_cost", "n_steps", "action_mode") if resolved.get("interval") is None else \
        ("budget", "sample_cost", "action_mode")
    for k in keys:
        if k in tuned.env_kwargs and tuned.env_kwargs[k] != resolved[k]:
            raise ValueError(f"the best {kind} was tuned at {k}={tuned.env_kwargs[k]!r}; the compared env has "
                             f"{k}={resolved[k]!r}")


def resolve_splits(splits: Sequence[str]) -> dict[str, list[int]]:
    """``["heldout", "unseen=2000-2003"]`` -> ``{"heldout": [1000..1015], "unseen": [2000..2003]}``:
    a split name alone means its seeds; ``NAME=SPEC`` any seeds of it (refused outside it)."""
    out: dict[str, list[int]] = {}
    for item in splits:
        name, sep, spec = str(item).partition("=")
        if name not in SPLITS or name == "train":
            raise ValueError(f"--splits {item!r}: choose held-out split names "
                             f"({', '.join(s for s in SPLITS if s != 'train')}), optionally NAME=SEEDS")
        seeds = list(resolve_seeds(spec if sep else name, "--splits"))
        outside = sorted(set(seeds) - set(SPLITS[name]))
        if outside:
            raise ValueError(f"--splits {item!r}: seeds {outside} are not in the {name} split "
                             f"{SPLITS[name][0]}-{SPLITS[name][-1]}")
        if name in out:
            raise ValueError(f"--splits names {name!r} twice")
        out[name] = seeds
    if not out:
        raise ValueError("--splits names no split")
    return out


def run_comparison(env_kwargs: Mapping[str, Any], splits: Mapping[str, Sequence[int]], constant: references.Tuned,
                   schedule: references.Tuned, models_dir: str | Path | None = None, episodes: int = MIN_EPISODES,
                   random_runs: int = 5, reps: int = 2000, seed: int = 0, work_dir: str | Path | None = None,
                   workers: int = 1, progress: bool = False, env_id: str = ENV_ID_V2,
                   rebuild: references.Tuned | None = None) -> dict[str, Any]:
    """The whole comparison (``compare.json``'s content): every run on every split, the statistics
    of each split (``by_split``), the first split's as v1's top-level ``agents`` and
    ``reference_minus_best_schedule_points``, and the criteria over the splits."""
    episodes = _config.check_int("episodes", episodes, 1)
    splits = {k: [int(s) for s in v] for k, v in splits.items()}
    every = [s for v in splits.values() for s in v]
    leaked = sorted(set(every) & set(SPLITS["train"]))
    if leaked:
        raise ValueError(f"the compared journeys hold training journeys {leaked}; compare on held-out journeys only")
    kw = dict(env_kwargs)
    v = VERSIONS[_config.check_choice("env_id", env_id, tuple(VERSIONS))]
    probe = gym.make(env_id, **{**kw, "scenario_seeds": every})  # a missing pool fails here, naming its build command
    resolved = resolved_setting(probe)
    u: Any = probe.unwrapped  # a SelfHelp env (each version has its own attributes)
    resolved["action_mode"] = u.action_mode
    probe.close()
    check_tuned(constant, "constant", resolved, every)
    check_tuned(schedule, "schedule", resolved, every)
    if rebuild is not None:
        check_tuned(rebuild, "rebuild", resolved, every)
    # one journey's env resolves the same length (v3: each journey's own length)
    play_kw = {**kw, "n_steps": resolved["n_steps"]} if resolved.get("interval") is None else dict(kw)
    runs = reference_runs(constant.actions[0], schedule.actions, random_runs, resolved["action_mode"], env_id,
                          None if rebuild is None else float(rebuild.actions[0][0]))
    models_meta: list[dict[str, Any]] = []
    if models_dir is not None:
        mruns = model_runs(models_dir, kw, every, env_id)
        runs += mruns
        models_meta = [{"label": r.label, **{k: r.params[k] for k in ("algo", "seed", "timesteps")}} for r in mruns]
    reset_seeds = list(range(episodes))
    log.info("%d runs x %d journeys x %d episodes", len(runs), len(every), episodes)
    recs = evaluate(runs, play_kw, list(dict.fromkeys(every)), reset_seeds, work_dir, workers, progress)
    by_split = {name: split_statistics(recs, runs, journeys, reset_seeds, resolved["n_steps"], reps, seed + 10 * i,
                                       env_id)
                for i, (name, journeys) in enumerate(splits.items())}
    first = next(iter(by_split))
    at_defaults = set(kw) <= {"preset", "source", "cache_dir", "action_mode"} and kw.get("action_mode", "counts") == "counts"
    return {
        "env_id": env_id, "env_kwargs": kw, "env_resolved": resolved, "at_defaults": bool(at_defaults),
        "splits": {k: list(v) for k, v in splits.items()}, "primary_split": first, "reset_seeds": reset_seeds,
        "train_pool": sorted(set(constant.train_seeds) | set(schedule.train_seeds)),
        "references": {
            "best_constant": {"actions": constant.actions, "train_seeds": list(constant.train_seeds),
                              "mean_training_return": constant.mean_return, "criterion": constant.criterion},
            "best_schedule": {"actions": schedule.actions, "train_seeds": list(schedule.train_seeds),
                              "mean_training_return": schedule.mean_return, "criterion": schedule.criterion},
            "reference": f"the best per episode of the privileged {', '.join(v['privileged'])}",
            **({} if rebuild is None else {"rebuild": {"threshold": float(rebuild.actions[0][0]),
                                                       "train_seeds": list(rebuild.train_seeds),
                                                       "mean_training_return": rebuild.mean_return,
                                                       "criterion": rebuild.criterion}}),
            "random_runs": int(random_runs),
        },
        "normalisation": {"zero": "random", "one": "reference", "per": "journey (mean return over its episodes)"},
        "bootstrap": {"library": "rliable", "reps": int(reps), "seed": int(seed), "confidence": 0.95,
                      "aggregates": "StratifiedBootstrap over runs within tasks and over tasks (task_bootstrap=True)",
                      "prob_improvement": "bootstrap over the tasks (paired) and the runs of each agent within them",
                      "reference_minus_best_schedule_points": "StratifiedBootstrap over episodes within journeys and "
                                                              "over journeys (paired: the same episodes)"},
        "agents": by_split[first]["agents"],
        "reference_minus_best_schedule_points": by_split[first]["reference_minus_best_schedule_points"],
        "criteria": combined_criteria(by_split),
        "by_split": by_split,
        "models": models_meta,
        "workers": int(workers),
    }


#: the files of v3's tuned references in the folder ``leaderboard_v3 tune`` writes (the best
#: schedule is the one ``schedule_refinement.json`` names)
REFERENCE_FILES_V3 = ("best_constant.json", "schedule_refinement.json", "rebuild.json")


def load_references_v3(folder: str | Path) -> dict[str, Any]:
    """v3's tuned references in ``folder``: ``{"constant", "schedule", "rebuild"}`` (:class:`references.Tuned`)
    and ``"refinement"`` (the phase counts' record, naming the best schedule's file)."""
    folder = Path(folder)
    missing = [n for n in REFERENCE_FILES_V3 if not (folder / n).is_file()]
    if missing:
        raise ValueError(f"{folder} holds no {', '.join(missing)}; tune v3's references first "
                         f"(python -m selfhelp_env.agents.leaderboard_v3 tune --work {folder})")
    refinement = json.loads((folder / "schedule_refinement.json").read_text())
    return {"constant": references.Tuned.load(folder / "best_constant.json"),
            "schedule": references.Tuned.load(refinement["best_schedule"]),
            "rebuild": references.Tuned.load(folder / "rebuild.json"), "refinement": refinement}


def compare_v3(env_kwargs: Mapping[str, Any], splits: Mapping[str, Sequence[int]], tuned: Mapping[str, Any],
               **options: Any) -> dict[str, Any]:
    """:func:`run_comparison` on ``SamplingSet-v3`` with the references of :func:`load_references_v3`
    (``tuned``); ``options`` are :func:`run_comparison`'s. ``references.schedule_refinement`` records
    how the best schedule was chosen."""
    result = run_comparison(env_kwargs, splits, tuned["constant"], tuned["schedule"], env_id=ENV_ID_V3,
                            rebuild=tuned["rebuild"], **options)
    result["references"]["schedule_refinement"] = tuned["refinement"]
    return result


def markdown(result: Mapping[str, Any], header: str) -> str:
    """``compare.md``: ``header``, per split a table (normalised IQM, raw return per step, the
    probabilities of improvement over the paper policy and the best schedule, behaviour), then the
    criteria."""
    def iv(d: Mapping[str, Any], k: str, f: str = ".3f") -> str:
        return f"{d[k]:{f}} [{d[k + '_ci_low']:{f}}, {d[k + '_ci_high']:{f}}]" if k in d else "—"

    lines = [header, ""]
    for split, s in result["by_split"].items():
        lines += [f"## {split}: journeys {s['journeys'][0]}..{s['journeys'][-1]} ({len(s['journeys'])}), "
                  f"{s['episodes']} episode(s) each", "",
                  "| agent | runs x tasks | IQM (0 = random, 1 = reference) | raw return, AP points per step "
                  "| P(X > paper) | P(X > best schedule) | queries/step | added/step | dropped/step |",
                  "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
        for n, d in s["agents"].items():
            b = d.get("behaviour", {})
            num = lambda k: f"{b[k]:.1f}" if k in b else "—"  # noqa: E731, B023  (used in this iteration only)
            lines.append(f"| {n} | {d['runs']} x {d['tasks']} | {iv(d, 'iqm')} | {iv(d, 'raw_return_per_step', '.2f')} "
                         f"| {iv(d, 'prob_improvement_vs_paper', '.2f')} | {iv(d, 'prob_improvement_vs_best_schedule', '.2f')} "
                         f"| {num('queries_per_cycle')} | {num('added_per_cycle')} | {num('dropped_per_cycle')} |")
        diff = s["reference_minus_best_schedule_points"]
        if diff is not None:
            lines += ["", f"Reference minus best schedule: {diff['mean']:.2f} [{diff['ci_low']:.2f}, "
                          f"{diff['ci_high']:.2f}] AP points per step."]
        lines.append("")
    lines += ["## Criteria", "", "| criterion | " + " | ".join(result["by_split"]) + " | holds |",
              "| --- | " + " | ".join("---" for _ in result["by_split"]) + " | --- |"]
    for k, c in result["criteria"].items():
        cells = [str(c["by_split"].get(s, "—")) for s in result["by_split"]]
        lines.append(f"| {k} | " + " | ".join(cells) + f" | {c.get('holds', '—')} |")
    return "\n".join(lines) + "\n"


HEADER = ("# Agents on held-out journeys of `{preset}` ({env_id}), {episodes} episode(s) each\n\nNormalised return: "
          "0 = random, 1 = the reference (the best privileged policy per episode), per journey. Raw returns in AP "
          "points per step. Intervals: 95 % stratified bootstrap (rliable).")


def write_outputs(result: Mapping[str, Any], out: str | Path) -> tuple[str, list[Path]]:
    """``compare.json``, ``compare.md`` and the plots (:func:`draw`) under ``out``: returns the
    markdown and the files written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_json_atomic(out / "compare.json", result)
    md = markdown(result, HEADER.format(preset=result["env_kwargs"]["preset"], env_id=result["env_id"],
                                        episodes=len(result["reset_seeds"])))
    write_text_atomic(out / "compare.md", md)
    return md, [out / "compare.json", out / "compare.md", *draw(result, out)]


def draw(result: Mapping[str, Any], out: str | Path) -> list[Path]:
    """rliable's interval estimates, performance profiles and probabilities of improvement of each
    split, under ``out/<split>/`` (:func:`selfhelp_env.agents.plots.plot_all`)."""
    from selfhelp_env.agents.plots import plot_all

    paths: list[Path] = []
    for split, s in result["by_split"].items():
        d = Path(out) / split
        d.mkdir(parents=True, exist_ok=True)
        paths += plot_all({n: np.asarray(v) for n, v in s["scores"].items()}, s["agents"], d, one="reference")
    return paths
