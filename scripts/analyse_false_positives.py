"""What are the most confident false positives of loop-closure detection?

For one scenario (default ``small`` seed 0) and two sampling sets, the whole repository and the
set Algorithm 1 evolves with the preset's settings, take the hypotheses ranked by their log
posterior odds and list the top ``--top`` false positives under the strict ground truth: the
query and matched route frames, their camera distance, heading difference and route lag, whether
the tolerant ground truth counts the match, and how far the matched frame is from the query's
nearest true match. Each is put in one class:

- ``neighbour_of_true_match``: the query has a strict true match and the matched frame is within
  2 frames of one (the tolerant ground truth is meant to count these);
- ``same_pass_down_the_street``: the matched frame was taken on the same pass, looking the same way
  (heading within 45 degrees), at most ``3 * exclude_window`` frames earlier: the camera looks down
  the street it is about to drive, just outside the exclusion window;
- ``same_place_other_heading``: cameras within ``gt_tolerance_radius`` but looking another way;
- ``nearby_no_true_match``: cameras within ``gt_tolerance_radius``, same way, but not a strict pair
  and not next to one (e.g. a query without a strict match);
- ``elsewhere``: cameras farther apart than ``gt_tolerance_radius`` (perceptual aliasing).

    python scripts/analyse_false_positives.py --cache-dir /tmp/cache --out results/analysis/false_positives.json
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any

import numpy as np


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--preset", default="small", choices=("paper", "small", "tiny"))
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--cache-dir", default=None)
    p.add_argument("--top", type=int, default=20)
    p.add_argument("--out", default="results/analysis/false_positives.json")
    p.add_argument("--label", default="", help="free text stored in the JSON (e.g. which world / commit)")
    return p.parse_args(argv)


def _heading_diff_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.degrees(np.abs(np.angle(np.exp(1j * (a - b)))))


def false_positives(m, route, strict: np.ndarray, tolerant: np.ndarray, exclude_window: int, top: int,
                    tol_radius: float) -> dict:
    """The ``top`` most confident strict false positives of metrics ``m`` on ``route``."""
    bm, score = np.asarray(m.best_match), np.asarray(m.score)
    valid = np.flatnonzero(bm >= 0)
    order = valid[np.argsort(-score[valid], kind="stable")]
    s_set = {(int(i), int(j)) for i, j in strict}
    t_set = {(int(i), int(j)) for i, j in tolerant}
    true_of: dict[int, list[int]] = {}
    for i, j in strict:
        if i - j > exclude_window:
            true_of.setdefault(int(i), []).append(int(j))
    pos, head = np.asarray(route.positions, float)[:, :2], np.asarray(route.headings, float)
    rows: list[dict[str, Any]] = []
    n_fp = 0
    for rank, i in enumerate(order):
        j = int(bm[i])
        if (int(i), j) in s_set:
            continue
        n_fp += 1
        if len(rows) >= top:
            continue
        dist = float(np.linalg.norm(pos[i] - pos[j]))
        dh = float(_heading_diff_deg(head[i], head[j]))
        trues = true_of.get(int(i), [])
        frames_to_true = min((abs(j - t) for t in trues), default=None)
        dist_to_true = min((float(np.linalg.norm(pos[j] - pos[t])) for t in trues), default=None)
        if frames_to_true is not None and frames_to_true <= 2:
            kind = "neighbour_of_true_match"
        elif route.passes[i] == route.passes[j] and dh < 45.0 and i - j <= 3 * exclude_window:
            kind = "same_pass_down_the_street"
        elif dist <= tol_radius and dh >= 45.0:
            kind = "same_place_other_heading"
        elif dist <= tol_radius:
            kind = "nearby_no_true_match"
        else:
            kind = "elsewhere"
        rows.append({"rank": rank + 1, "query": int(i), "match": j, "log_odds": float(score[i]),
                     "distance_m": dist, "heading_diff_deg": dh, "route_lag": int(i - j),
                     "query_pass": int(route.passes[i]), "match_pass": int(route.passes[j]),
                     "tolerant_true": (int(i), j) in t_set, "query_has_strict_match": bool(trues),
                     "frames_to_true_match": frames_to_true, "distance_to_true_match_m": dist_to_true, "kind": kind})
    kinds: dict[str, int] = {}
    for r in rows:
        kinds[r["kind"]] = kinds.get(r["kind"], 0) + 1
    return {
        "n_hypotheses": int(valid.size), "n_strict_false_positives": n_fp,
        "first_false_positive_rank": rows[0]["rank"] if rows else None,
        "top": rows,
        "summary": {
            "kinds": kinds,
            "tolerant_true": int(sum(r["tolerant_true"] for r in rows)),
            "median_distance_m": float(np.median([r["distance_m"] for r in rows])) if rows else None,
            "median_heading_diff_deg": float(np.median([r["heading_diff_deg"] for r in rows])) if rows else None,
            "median_route_lag": float(np.median([r["route_lag"] for r in rows])) if rows else None,
        },
        "metrics": m.summary(),
    }


def main(argv=None) -> int:
    args = parse_args(argv)
    from selfhelp_env import _config
    from selfhelp_env.scenario import Scenario, ScenarioConfig

    try:
        top = _config.check_int("--top", args.top, 1, 1000)
        seed = _config.check_int("--seed", args.seed, 0)
        if 1000 <= seed <= 1015:
            raise ValueError(f"--seed={seed} is a held-out seed (1000-1015); analyse a training seed")
        out = _config.check_output_file("--out", args.out, suffixes=(".json",))
        cache = _config.check_cache_dir("--cache-dir", args.cache_dir)
    except ValueError as e:
        print(f"analyse_false_positives: {e}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    cfg = ScenarioConfig.from_preset(args.preset, seed=seed)
    scn = Scenario.build(cfg, cache=cache, progress=True, college=False)
    arrays = scn.evolution_arrays()
    assert arrays.tolerant_pairs is not None  # EvolutionArrays.__post_init__ sets it
    evo = scn.evolution()
    rng = np.random.default_rng([seed, 1])
    evo.reset(rng)
    evo.run(rng)
    sets = {"whole_repository": evo.evaluate_sampling_set(np.arange(arrays.n_repository)), "evolved": evo.evaluate()}
    wc = cfg.world
    result = {
        "command": "python scripts/analyse_false_positives.py " + " ".join(argv if argv is not None else sys.argv[1:]),
        "label": args.label, "preset": args.preset, "seed": seed,
        "world": {"gt_radius": wc.gt_radius, "gt_tolerance_radius": wc.gt_tolerance_radius,
                  "gt_tolerance_deg": wc.gt_tolerance_deg, "route_spacing": wc.route_spacing,
                  "revisit_lateral": wc.revisit_lateral, "config_key": _config.config_key("world", wc)},
        "evolution": {"temperature": cfg.evolution.temperature, "length_scaled": cfg.evolution.length_scaled,
                      "evolved_rng": f"numpy.random.default_rng([{seed}, 1])"},
        "exclude_window": int(arrays.exclude_window),
        "n_strict_pairs": int(len(arrays.gt_pairs)), "n_tolerant_pairs": int(len(arrays.tolerant_pairs)),
        "sets": {name: false_positives(m, scn.route, arrays.gt_pairs, arrays.tolerant_pairs, arrays.exclude_window,
                                       top, wc.gt_tolerance_radius) for name, m in sets.items()},
        "seconds": time.perf_counter() - t0,
    }
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1) + "\n")
    for name, r in result["sets"].items():
        s = r["summary"]
        print(f"{name}: {r['n_strict_false_positives']} strict FPs of {r['n_hypotheses']} hypotheses; first at rank "
              f"{r['first_false_positive_rank']}; top {len(r['top'])}: {s['kinds']}, tolerant-true {s['tolerant_true']}, "
              f"median distance {s['median_distance_m']:.1f} m, heading {s['median_heading_diff_deg']:.0f} deg, "
              f"lag {s['median_route_lag']:.0f}")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
