"""The ``selfhelp`` command line. Each subcommand lives in the module of the stage it belongs
to, which provides ``add_arguments(parser)`` and ``run(args) -> int``; this file only wires them.
The CLI (unlike library code) prints and draws.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys

# subcommand -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "sheet": ("selfhelp_env.world.cli", "render a labelled contact sheet of a world's images"),
    "words": ("selfhelp_env.vision.cli", "build (or load) the vocabulary and bags of words of a world"),
    "reproduce": ("selfhelp_env.experiment", "run the paper's experiment and write results, report and figures"),
    "baseline": ("selfhelp_env.agents.paper_policy", "run the paper's fixed policy in the Gymnasium environment"),
    "compare": ("selfhelp_env.agents.compare", "compare agents over held-out scenario seeds"),
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="selfhelp", description=__doc__.splitlines()[0])
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more logging (-v info, -vv debug)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, (module, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.set_defaults(_module=module)
        try:
            importlib.import_module(module).add_arguments(p)
        except ImportError as exc:  # a stage not installed in this build
            p.set_defaults(_unavailable=str(exc))
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    level = [logging.WARNING, logging.INFO, logging.DEBUG][min(args.verbose, 2)]
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    if getattr(args, "_unavailable", None):
        print(f"selfhelp {args.command}: not available: {args._unavailable}", file=sys.stderr)
        return 2
    try:
        return int(importlib.import_module(args._module).run(args) or 0)
    except ValueError as exc:
        print(f"selfhelp {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
