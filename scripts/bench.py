"""Benchmark harness: one subcommand per stage, each writing a JSON file of named keys.

    python scripts/bench.py world  --preset small --out world.json
    python scripts/bench.py vision --preset small --out vision.json
    python scripts/bench.py kmeans --preset small --cache-dir D --out kmeans.json   # the vocabulary on 1 and 2 threads
    python scripts/bench.py topics --out topics.json
    python scripts/bench.py fabmap --out fabmap.json
    python scripts/bench.py env    --preset small --out env.json
    python scripts/bench.py scenario --preset small --seeds 5 --out scenario.json
    python scripts/bench.py suite  --out suite.json
    python scripts/bench.py main   --out results/bench/main_small.json    # README's main job, cold

Each stage lives in ``scripts/benches/<stage>.py`` with ``add_arguments(parser)`` and
``run(args) -> dict``. Timings on this shared machine are noisy: stages report medians and
ratios against a reference measured in the same run. Keys, once published, stay stable.
"""

from __future__ import annotations

import argparse
import importlib
import json
import logging
import os
import platform
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

STAGES = ("world", "vision", "kmeans", "topics", "lda_partitions", "fabmap", "env", "scenario", "repository", "suite", "main")


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("stage", choices=STAGES)
    stage = parser.parse_args(argv[:1]).stage
    module = importlib.import_module(f"benches.{stage}")  # only the chosen stage is imported
    sub = argparse.ArgumentParser(prog=f"bench.py {stage}")
    sub.add_argument("--out", required=True, help="JSON file to write")
    sub.add_argument("--cache-dir", default=None, help="artefact cache (default: the user cache)")
    module.add_arguments(sub)
    args = sub.parse_args(argv[1:])
    args.stage = stage
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    t0 = time.perf_counter()
    load_before = os.getloadavg()[0]
    result = module.run(args)
    result.setdefault("machine", {"cpus": os.cpu_count(), "python": platform.python_version(), "platform": platform.platform()})
    # the 1-minute load average (runnable processes, this bench's included) at the start and the end
    result.setdefault("load_average_1min", {"start": round(load_before, 2), "end": round(os.getloadavg()[0], 2)})
    result.setdefault("bench_wall_s", round(time.perf_counter() - t0, 3))
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2, sort_keys=True) + "\n")
    print(json.dumps(result, indent=2, sort_keys=True))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
