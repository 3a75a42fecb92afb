"""Statistics over scenario seeds."""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import os
import platform
import time
from pathlib import Path
from typing import Any

import numpy as np

from selfhelp_env import _config
from selfhelp_env.cache import Cache, as_cache

log = logging.getLogger(__name__)

def aggregate(per_seed: list[dict[str, Any]]) -> dict[str, Any]:
    """Mean and standard deviation over seeds of the per-cycle metrics."""

    def stack(key, src="cycles"):
        return np.array([[c[key] for c in s[src]] for s in per_seed], dtype=float)

    ev, rnd = stack("max_precision"), stack("random_max_precision")
    rq = stack("max_precision", "random_queries")
    out = {
        "cycles": list(range(ev.shape[1])),
        "evolved_max_precision": ev.mean(0).tolist(),
        "evolved_max_precision_std": ev.std(0).tolist(),
        "evolved_average_precision": stack("average_precision").mean(0).tolist(),
        "random_max_precision": rnd.mean(0).tolist(),
        "random_max_precision_std": rnd.std(0).tolist(),
        "random_average_precision": stack("random_average_precision").mean(0).tolist(),
        "random_queries_max_precision": rq.mean(0).tolist(),
        "sampling_set_size": stack("sampling_set_size").mean(0).tolist(),
        "route_log_perplexity": stack("route_log_perplexity").mean(0).tolist(),
        "random_route_log_perplexity": stack("random_route_log_perplexity").mean(0).tolist(),
        "whole_max_precision": float(np.mean([s["whole_repository"]["max_precision"] for s in per_seed])),
        "whole_average_precision": float(np.mean([s["whole_repository"]["average_precision"] for s in per_seed])),
    }
    sw = [s["temperature_sweep"] for s in per_seed]
    if sw and sw[0] and all(len(x) == len(sw[0]) for x in sw):
        out["temperature_sweep"] = []
        for i in range(len(sw[0])):
            rec = {k: sw[0][i][k] for k in ("label", "temperature", "length_scaled", "budget", "removal", "random_queries")
                   if k in sw[0][i]}
            for key in ("sizes", "max_precision", "average_precision", "random_max_precision",
                        "random_average_precision", "route_log_perplexity", "random_route_log_perplexity"):
                a = np.array([x[i][key] for x in sw], dtype=float)
                rec[key] = a.mean(0).tolist()
                if key in ("max_precision", "random_max_precision"):
                    rec[key + "_std"] = a.std(0).tolist()
            mp = np.array([x[i]["max_precision"] for x in sw], dtype=float)[:, 1:]
            rmp = np.array([x[i]["random_max_precision"] for x in sw], dtype=float)[:, 1:]
            ap = np.array([x[i]["average_precision"] for x in sw], dtype=float)[:, 1:]
            rap = np.array([x[i]["random_average_precision"] for x in sw], dtype=float)[:, 1:]
            rec["mp_minus_random_mean"] = float((mp - rmp).mean())
            rec["mp_minus_random_per_seed"] = (mp - rmp).mean(1).tolist()
            rec["ap_minus_random_mean"] = float((ap - rap).mean())
            rec["cycles_ahead"] = int((mp.mean(0) > rmp.mean(0)).sum())
            rec["cycles_behind"] = int((mp.mean(0) < rmp.mean(0)).sum())
            out["temperature_sweep"].append(rec)
    diff = ev[:, 1:] - rnd[:, 1:]
    out["evolved_minus_random_mean_over_cycles"] = float(diff.mean())
    out["evolved_minus_random_per_seed"] = diff.mean(1).tolist()
    out["evolved_beats_random_cycles"] = int((ev[:, 1:].mean(0) > rnd[:, 1:].mean(0)).sum())
    out["rise_first_to_last"] = float(ev[:, -1].mean() - ev[:, 1].mean())
    return out
