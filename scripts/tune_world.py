"""World-tuning runs (training seeds only): does a world variant pose the problem?

**The journeys world** (world v3, the default): ``python scripts/tune_world.py NAME [--seeds 0-4]
[--set KEY=JSON ...] [--size B] [--cache-dir DIR] [--out results/tuning/NAME.json]`` builds the
variant's shared repository once and its training journeys (``build_scenarios``, 2 spawned
workers) and scores each journey with ``scripts/benches/scenario.score_journey``: *oracle* (``B``
repository images of the journey's own district kinds), *random* (``B`` of the whole
repository), *whole*; default ``B``: SamplingSet-v2's budget rule on the variant's training
journeys (the median number of repository images of a journey's kinds, clipped to 5-10 % of the
repository). ``gap`` = oracle - random per journey; the summary is the paired mean with a 95 % BCa
interval.

**World-v4** (``--set layout='"towns"'``), the earlier mode:

    python scripts/tune_world.py NAME [--seeds 0-4] [--set KEY=JSON ...] [--table PATH]
                                 [--shares 0.12,0.05,0] [--cache-dir DIR] [--out results/tuning/NAME.json]

Builds the variant's small scenarios with ``build_scenarios`` (2 spawned workers, in
``--cache-dir``, default ``/tmp/tune-NAME``) and scores FAB-MAP loop closure on each route by tolerant
AP (points) with 100-image sampling sets (fewer if the route's styles have fewer images: then
the random sets have the oracle's size too) by ``scripts/benches/scenario.score_sets``, as
``scripts/bench.py scenario`` does but with fewer repeats (``--repeats 8``): *oracle* (route
styles only), *random* (uniform over the repository), *whole*. ``gap`` = oracle - random per seed; the summary is the paired mean with a 95 % BCa
interval (``scripts/benches/scenario.paired``). ``--shares`` adds an emulation on the built
world: random sets holding Binomial(size, share) route-style images (the rest other styles), i.e.
the oracle's lead if the route's styles were that share of the repository (the vocabulary and
topics stay those of the built repository). ``--set`` takes ScenarioConfig overrides
(``n_urban=900``, ``route_schedule=["market","terraces"]``, ``repository_weights={...}``);
``--table`` a style table (its ``modules/`` beside it). Held-out seeds (1000+) are refused.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("name")
    p.add_argument("--seeds", default="0-4", help="training seeds A-B")
    p.add_argument("--table", default="", help="style table path ('' = assets/styles.json)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=JSON", help="ScenarioConfig override")
    p.add_argument("--repeats", type=int, default=8)
    p.add_argument("--size", type=int, default=None, help="journeys world: the sets' size B (default: v2's budget rule)")
    p.add_argument("--shares", default="", help="comma-separated route-style shares to emulate")
    p.add_argument("--cache-dir", default=None)
    p.add_argument("--out", default=None)
    a = p.parse_args(argv)
    import selfhelp_env  # noqa: F401
    from benches.scenario import _seeds, paired, score_sets
    from selfhelp_env.cache import Cache
    from selfhelp_env.scenario import Scenario, ScenarioConfig, build_scenarios

    overrides = {}
    for kv in a.set:
        key, _, value = kv.partition("=")
        try:
            overrides[key] = json.loads(value)
        except json.JSONDecodeError:
            raise SystemExit(f"--set {kv!r}: the value must be JSON (e.g. n_urban=900)") from None
    if a.table:
        overrides["style_table"] = str(Path(a.table).resolve())
    lo, _, hi = a.seeds.partition("-")
    seeds = _seeds(f"{lo}-{hi or lo}")
    command = "python scripts/tune_world.py " + " ".join(sys.argv[1:] if argv is None else argv)
    if ScenarioConfig.from_preset("small", seed=seeds[0], **overrides).world.shared_repository:
        return _tune_journeys(a, seeds, overrides, command)
    shares = [float(s) for s in a.shares.split(",") if s]
    cache = Cache(a.cache_dir or f"/tmp/tune-{a.name}")
    t = time.perf_counter()
    build_scenarios("small", seeds, workers=2, cache=cache, progress=False, **overrides)
    build_s = time.perf_counter() - t
    rows = []
    for seed in seeds:
        scn = Scenario.build(ScenarioConfig.from_preset("small", seed=seed, **overrides), cache=cache, college=False)
        sc = score_sets(scn, seed, 100, a.repeats)
        ap, rng, same, other, k = sc["ap"], sc["rng"], sc["pool"], sc["other"], sc["k"]
        o, r = float(np.mean(sc["oracle"])), float(np.mean(sc["random"]))
        row = dict(seed=seed, oracle=round(o, 2), random=round(r, 2), whole=round(sc["whole"], 2),
                   gap=round(o - r, 2), oracle_pool=int(len(same)), repository=int(len(same) + len(other)),
                   set_size=k, route_styles=sc["route_styles"])
        for s in shares:
            v = []
            for _ in range(10):
                n = int(min(rng.binomial(k, s), len(same)))
                v.append(ap(np.concatenate([rng.choice(same, n, replace=False), rng.choice(other, k - n, replace=False)])))
            row[f"gap_at_share_{s:g}"] = round(o - float(np.mean(v)), 2)
        rows.append(row)
        print(row, flush=True)
    out = dict(name=a.name, command=command,
               overrides=overrides, seeds=seeds, repeats=a.repeats, build_s_per_scenario=round(build_s / len(seeds), 1),
               oracle_minus_random=paired([r["gap"] for r in rows]), rows=rows)
    for s in shares:
        out[f"oracle_minus_random_at_share_{s:g}"] = paired([r[f"gap_at_share_{s:g}"] for r in rows])
    print(json.dumps({k: v for k, v in out.items() if k.startswith("oracle")}))
    if a.out:
        Path(a.out).parent.mkdir(parents=True, exist_ok=True)
        Path(a.out).write_text(json.dumps(out, indent=1) + "\n")
    return 0


def _tune_journeys(a, seeds: list[int], overrides: dict, command: str) -> int:
    import subprocess

    from benches.scenario import paired, score_journey
    from selfhelp_env.cache import Cache
    from selfhelp_env.envs.journey_env import budget_rule
    from selfhelp_env.scenario import ScenarioConfig, ScenarioPool, build_scenarios

    cache = Cache(a.cache_dir or f"/tmp/tune-{a.name}")
    t = time.perf_counter()
    build_scenarios("small", seeds, workers=2, cache=cache, progress=False, **overrides)
    build_s = time.perf_counter() - t
    pool = ScenarioPool("small", seeds, cache=cache, **overrides)
    entries = [pool.get(s) for s in seeds]
    d = entries[0].arrays.n_repository
    size = a.size or budget_rule([len(e.oracle_indices()) for e in entries], d)
    rows = []
    for e in entries:
        sc = score_journey(e, ScenarioConfig.from_preset("small", seed=e.seed, **overrides), size, a.repeats)
        o, r = float(np.mean(sc["oracle"])), float(np.mean(sc["random"]))
        rows.append(dict(seed=e.seed, kinds=list(e.journey_kinds), oracle=round(o, 2), random=round(r, 2),
                         whole=round(sc["whole"], 2), gap=round(o - r, 2), oracle_pool=int(len(sc["pool"])),
                         set_size=sc["k"], kinds_share=round(len(sc["pool"]) / d, 4)))
        print(rows[-1], flush=True)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                            cwd=Path(__file__).resolve().parent).stdout.strip()
    out = dict(name=a.name, command=command, commit=commit, layout="journeys", overrides=overrides, seeds=seeds,
               repeats=a.repeats, size=size, repository_images=d, build_s=round(build_s, 1),
               oracle_minus_random=paired([r["gap"] for r in rows]),
               oracle_minus_whole=paired([r["oracle"] - r["whole"] for r in rows]), rows=rows)
    print(json.dumps({k: v for k, v in out.items() if k.startswith("oracle") or k == "size"}))
    if a.out:
        from selfhelp_env._io import write_json_atomic

        write_json_atomic(a.out, out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
