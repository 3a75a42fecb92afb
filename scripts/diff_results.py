#!/usr/bin/env python
"""Compare two results JSON files value by value: does a rerun reproduce a stored file?

    python scripts/diff_results.py results/agents/references_v2_small/compare.json RERUN/compare.json \
        --ignore arguments workers --out results/reproduction/references_v2_small.json

Walks both files together and lists every leaf path whose values differ (floats compared exactly:
a reproduction is bit for bit), every path only one side has, and the paths left out by
``--ignore`` (a key name, matched at any depth: run settings such as output folders, timings).
Exit status 0 when nothing differs, 1 otherwise; ``--out`` also writes the verdict as JSON with the
command that made it.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path
from typing import Any


def differences(a: Any, b: Any, ignore: frozenset[str], path: str = "") -> dict[str, list[str]]:
    """``{"differ": [...], "only_first": [...], "only_second": [...], "ignored": [...]}``: the leaf
    paths (``a/b/0``) where ``a`` and ``b`` disagree."""
    out: dict[str, list[str]] = {"differ": [], "only_first": [], "only_second": [], "ignored": []}

    def walk(x: Any, y: Any, where: str) -> None:
        if isinstance(x, dict) and isinstance(y, dict):
            for k in sorted(set(x) | set(y), key=str):
                p = f"{where}/{k}" if where else str(k)
                if k in ignore:
                    out["ignored"].append(p)
                elif k not in y:
                    out["only_first"].append(p)
                elif k not in x:
                    out["only_second"].append(p)
                else:
                    walk(x[k], y[k], p)
        elif isinstance(x, list) and isinstance(y, list) and len(x) == len(y):
            for i, (u, v) in enumerate(zip(x, y, strict=True)):
                walk(u, v, f"{where}/{i}")
        elif type(x) is not type(y) or x != y:
            out["differ"].append(where or "/")

    walk(a, b, path)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("first", type=Path, help="the stored results file")
    parser.add_argument("second", type=Path, help="the rerun's file")
    parser.add_argument("--ignore", nargs="*", default=[], metavar="KEY",
                        help="key names left out at any depth (default: none)")
    parser.add_argument("--out", type=Path, default=None, help="also write the verdict here (default: print only)")
    args = parser.parse_args(argv)
    try:
        a, b = (json.loads(p.read_text()) for p in (args.first, args.second))
    except (OSError, json.JSONDecodeError) as exc:
        parser.error(f"cannot read a results file: {exc}")
    found = differences(a, b, frozenset(args.ignore))
    same = not (found["differ"] or found["only_first"] or found["only_second"])
    for kind in ("differ", "only_first", "only_second"):
        for p in found[kind][:50]:
            print(f"{kind}: {p}")
    print(f"{'identical' if same else 'different'}: {args.first} vs {args.second} "
          f"({len(found['differ'])} values differ, {len(found['only_first'])} + {len(found['only_second'])} "
          f"paths on one side only; ignored {sorted(set(args.ignore))})")
    if args.out is not None:
        from selfhelp_env._io import write_json_atomic

        write_json_atomic(args.out, {"first": str(args.first), "second": str(args.second), "identical": same,
                                     **found, "command": shlex.join(["python", "scripts/diff_results.py",
                                                                     *(argv if argv is not None else sys.argv[1:])])})
        print(f"wrote {args.out}")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
