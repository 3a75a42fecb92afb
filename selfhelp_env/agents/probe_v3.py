"""Does SamplingSet-v3's observation carry usable information? A linear probe on the observation
(scikit-learn's logistic regression on standardised features, ``C = 1``, no tuning), fitted on
the TRAINING journeys and scored on each held-out split, against the same probe on ``progress``
alone (what a schedule sees).

    python -m selfhelp_env.agents.probe_v3 --preset small --cache-dir D --out results/agents/observation_probe_v3_small.json

Labels (privileged, from ``info["district_kind"]``), per step ``t >= 1``:

- ``new_kind`` (the criterion's): the images just driven are of a district kind the journey had
  not driven before, i.e. a new kind has just arrived and the set most needs fetching;
- ``boundary``: their kind differs from the previous step's (new kinds and returns).

The rollouts play the random policy (``numpy.random.default_rng([seed, journey])``), one episode
per journey. Per split: the ROC AUC of each probe over every step of every journey, and the
paired difference (observation minus progress) with a 95 % BCa interval over journeys
(``scipy.stats.bootstrap`` resampling the journeys). Criteria (:data:`CRITERIA`), fixed before
any result: the observation is *usable* when its AUC's interval lies above :data:`USABLE_AUC`
on the split, and carries information *beyond the step index* when the difference is at least
:data:`SMALLEST_AUC_GAIN` with an interval above 0.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from selfhelp_env import ENV_IDS, _config
from selfhelp_env._io import write_json_atomic
from selfhelp_env.agents._cli import script_main
from selfhelp_env.agents.compare.journeys import resolve_splits
from selfhelp_env.scenario import training_seeds

ENV_ID_V3 = ENV_IDS["v3"]
LABELS = ("new_kind", "boundary")
#: the observation's AUC interval on a held-out split lies above this
USABLE_AUC = 0.6
#: the smallest gain in AUC over the progress-only probe that matters
SMALLEST_AUC_GAIN = 0.05
CRITERIA = {
    "usable": f"the 95 % interval of the observation probe's AUC for new_kind lies above {USABLE_AUC}",
    "beyond_progress": f"the observation probe's AUC for new_kind exceeds the progress-only probe's by at least "
                       f"{SMALLEST_AUC_GAIN} (mean over the split) and the paired 95 % BCa interval over journeys "
                       "lies above 0",
}


def rollouts(env_kwargs: Mapping[str, Any], journeys: Sequence[int], seed: int = 0) -> list[dict[str, np.ndarray]]:
    """One random-policy episode per journey: ``[{"x": (steps, features), "progress": (steps, 1),
    "new_kind": (steps,), "boundary": (steps,)}]`` over steps ``t >= 1``."""
    env = gym.make(ENV_ID_V3, **{**env_kwargs, "scenario_seeds": list(journeys)})
    out = []
    for j in journeys:
        rng = np.random.default_rng([seed, int(j)])
        env.action_space.seed(int(rng.integers(2**31)))
        obs, info = env.reset(seed=0, options={"scenario_seed": int(j)})
        seen, last = {info["district_kind"]}, info["district_kind"]
        xs, prog, new, bound = [], [], [], []
        done = False
        while not done:
            obs, _, term, trunc, info = env.step(env.action_space.sample())
            done = term or trunc
            kind = info["district_kind"]
            xs.append(np.concatenate([np.ravel(obs[k]) for k in sorted(obs)]).astype(float))
            prog.append(float(obs["progress"][0]))
            new.append(kind not in seen)
            bound.append(kind != last)
            seen.add(kind)
            last = kind
        out.append({"x": np.array(xs), "progress": np.array(prog)[:, None], "new_kind": np.array(new),
                    "boundary": np.array(bound)})
    env.close()
    return out


def _fit(episodes: Sequence[Mapping[str, np.ndarray]], feature: str, label: str) -> Any:
    from sklearn.linear_model import LogisticRegression
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    x = np.concatenate([e[feature] for e in episodes])
    y = np.concatenate([e[label] for e in episodes])
    if y.all() or not y.any():
        raise ValueError(f"the training journeys' label {label!r} takes one value only: nothing to fit")
    return make_pipeline(StandardScaler(), LogisticRegression(C=1.0, max_iter=5000)).fit(x, y)


def _auc(y: np.ndarray, score: np.ndarray) -> float:
    from sklearn.metrics import roc_auc_score

    return float(roc_auc_score(y, score)) if 0 < y.sum() < y.size else 0.5


def split_scores(models: Mapping[str, Any], episodes: Sequence[Mapping[str, np.ndarray]], label: str,
                 reps: int = 2000, seed: int = 0) -> dict[str, Any]:
    """AUC of the observation (``x``) and progress probes on ``episodes`` and their paired
    difference with a 95 % BCa interval over journeys."""
    from scipy.stats import bootstrap

    y = [e[label] for e in episodes]
    scores = {f: [models[f].predict_proba(e[f])[:, 1] for e in episodes] for f in ("x", "progress")}

    def auc(feature: str, idx: np.ndarray) -> float:
        return _auc(np.concatenate([y[i] for i in idx]), np.concatenate([scores[feature][i] for i in idx]))

    every = np.arange(len(episodes))

    def diff(idx: np.ndarray) -> float:
        idx = np.asarray(idx, dtype=int)
        return auc("x", idx) - auc("progress", idx)

    def ci(stat: Any) -> tuple[float, float]:
        # BCa is undefined when every resample gives one value (e.g. AUC 1 throughout): then the
        # percentile interval, which is that value
        for method in ("BCa", "percentile"):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                res = bootstrap((every,), stat, n_resamples=reps, method=method, vectorized=False,
                                random_state=np.random.default_rng(seed))
            lo, hi = float(res.confidence_interval.low), float(res.confidence_interval.high)
            if np.isfinite(lo) and np.isfinite(hi):
                break
        return lo, hi

    obs_lo, obs_hi = ci(lambda idx: auc("x", np.asarray(idx, dtype=int)))
    d_lo, d_hi = ci(diff)
    return {"positives": int(sum(v.sum() for v in y)), "steps": int(sum(v.size for v in y)),
            "auc_observation": auc("x", every), "auc_observation_ci": [obs_lo, obs_hi],
            "auc_progress": auc("progress", every),
            "auc_difference": diff(every), "auc_difference_ci": [d_lo, d_hi]}


def measure(env_kwargs: Mapping[str, Any], splits: Mapping[str, Sequence[int]], train: Any = "train",
            seed: int = 0, reps: int = 2000) -> dict[str, Any]:
    """The probes fitted on the training journeys and scored on each split, with the criteria."""
    train_seeds = training_seeds(train, "train", "train holds seeds", "the probes are fitted on training journeys only")
    for name, seeds in splits.items():
        if len(seeds) < 2:
            raise ValueError(f"splits[{name!r}]={list(seeds)}: the interval over journeys needs at least 2 journeys")
    fit_eps = rollouts(env_kwargs, train_seeds, seed)
    out: dict[str, Any] = {"env_id": ENV_ID_V3, "env_kwargs": dict(env_kwargs), "train_seeds": list(train_seeds),
                           "policy": "random", "seed": seed, "probe": "StandardScaler + LogisticRegression(C=1)",
                           "criteria_rules": CRITERIA, "by_split": {}}
    models = {label: {f: _fit(fit_eps, f, label) for f in ("x", "progress")} for label in LABELS}
    for name, seeds in splits.items():
        eps = rollouts(env_kwargs, seeds, seed)
        per = {label: split_scores(models[label], eps, label, reps, seed) for label in LABELS}
        nk = per["new_kind"]
        per["criteria"] = {
            "usable": bool(nk["auc_observation_ci"][0] > USABLE_AUC),
            "beyond_progress": bool(nk["auc_difference"] >= SMALLEST_AUC_GAIN and nk["auc_difference_ci"][0] > 0),
        }
        out["by_split"][name] = {"journeys": list(seeds), **per}
    out["criteria"] = {k: all(s["criteria"][k] for s in out["by_split"].values()) for k in CRITERIA}
    return out


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--preset", default="small", choices=_config.PRESET_NAMES, help="preset (default: small)")
    parser.add_argument("--source", default="scenario", choices=("scenario", "synthetic"),
                        help="journeys (default: scenario)")
    parser.add_argument("--cache-dir", default=None, help="the cache holding the pools (default: $SELFHELP_CACHE, ...)")
    parser.add_argument("--train-pool", default="train", help="training journeys (default: the train split)")
    parser.add_argument("--splits", nargs="+", default=["heldout", "unseen"], metavar="SPLIT[=SEEDS]",
                        help="held-out splits to score on (default: heldout unseen)")
    parser.add_argument("--seed", type=int, default=0, help="the random policy's seed (default: 0)")
    parser.add_argument("--observe-shifts", action="store_true",
                        help="make the env with observe_shifts=True: the observation adds the distances between "
                             "topic mixes (default: off, the env's default observation)")
    parser.add_argument("--out", required=True, help="JSON file to write")


def run(args: argparse.Namespace) -> int:
    out = _config.check_output_file("--out", args.out)
    kw: dict[str, Any] = {"preset": args.preset, "source": args.source}
    if args.source == "scenario":
        kw["cache_dir"] = str(_config.check_cache_dir("--cache-dir", args.cache_dir))
    if args.observe_shifts:
        kw["observe_shifts"] = True
    splits = resolve_splits(args.splits)
    result = measure(kw, splits, args.train_pool, _config.check_int("--seed", args.seed, 0))
    result["command"] = "python -m selfhelp_env.agents.probe_v3 " + " ".join(sys.argv[1:])
    write_json_atomic(out, result)
    for name, s in result["by_split"].items():
        nk = s["new_kind"]
        print(f"{name}: new_kind AUC observation {nk['auc_observation']:.3f} "
              f"[{nk['auc_observation_ci'][0]:.3f}, {nk['auc_observation_ci'][1]:.3f}], progress "
              f"{nk['auc_progress']:.3f}, difference {nk['auc_difference']:+.3f} "
              f"[{nk['auc_difference_ci'][0]:+.3f}, {nk['auc_difference_ci'][1]:+.3f}]; criteria {s['criteria']}")
    print(f"wrote {out}")
    return 0


def main(argv: list[str] | None = None) -> int:
    return script_main(__doc__, add_arguments, run, argv)


if __name__ == "__main__":
    raise SystemExit(main())
