"""The ``selfhelp`` command line. Each subcommand lives in the module of the stage it belongs
to, which provides ``add_arguments(parser)`` and ``run(args) -> int``; this file only wires them.
The CLI (unlike library code) prints and draws.

Only the module of the chosen subcommand is imported (``selfhelp --help`` imports none), so an
argument error costs no MuJoCo, torch or OpenCV start-up. A command checks all its arguments and
its output and cache locations (``_config.check_output_dir`` / ``check_cache_dir``) before any
work; a ``ValueError`` becomes a one-line message and exit status 2, an ``OSError`` during the
work a one-line message and status 1 (``-vv`` shows the traceback). An interrupt (Ctrl-C,
``SIGINT``) prints one line and exits with status 130; spawned workers are stopped with it, and
what the cache already holds stays valid (entries are committed atomically).
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys

DESCRIPTION = (
    "selfhelp-env: a robot improves its FAB-MAP loop-closure detection by seeking out the images that "
    "perplex it most and retrieving similar ones into its sampling set (Self Help, Algorithm 1)."
)

# subcommand -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "sheet": ("selfhelp_env.world.cli", "render a labelled contact sheet of a world's images"),
    "words": ("selfhelp_env.vision.cli", "build (or load) the vocabulary and bags of words of a world"),
    "build": ("selfhelp_env.scenario.cli", "build a pool of scenarios (e.g. --seeds train) in spawned processes"),
    "reproduce": ("selfhelp_env.experiment", "run the paper's experiment and write results, report and figures"),
    "baseline": ("selfhelp_env.agents.paper_policy", "run the paper's fixed policy in the Gymnasium environment"),
    "compare": ("selfhelp_env.agents.compare", "compare agents over held-out scenario seeds (rliable)"),
    "sweep": ("selfhelp_env.sweep", "run pool builds, experiment variants or agent trainings as Ray tasks"),
}


class _Parser(argparse.ArgumentParser):
    """An argument error is one line (``selfhelp CMD: error: ...``) and exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {_one_line(message)} (see {self.prog} --help)\n")


def _chosen(argv: list[str]) -> str | None:
    """The subcommand named in ``argv`` (the first non-option word; top-level options take no value)."""
    return next((a for a in argv if not a.startswith("-")), None)


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser; only ``command``'s module is imported to add its arguments (``"*"``: all)."""
    parser = _Parser(prog="selfhelp", description=DESCRIPTION)
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more logging (-v info, -vv debug)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name, (module, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.set_defaults(_module=module)
        if command in (name, "*"):
            importlib.import_module(module).add_arguments(p)
    return parser


def _one_line(exc: BaseException | str) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    command = _chosen(argv)
    try:
        parser = build_parser(command)
    except ModuleNotFoundError as exc:
        if not exc.name or exc.name.split(".")[0] == "selfhelp_env":
            raise  # a bug in the package, not a missing optional dependency
        print(f"selfhelp {command}: not available: it needs the package {exc.name!r} "
              f"(pip install {exc.name.split('.')[0]})", file=sys.stderr)
        return 2
    args = parser.parse_args(argv)
    level = [logging.WARNING, logging.INFO, logging.DEBUG][min(args.verbose, 2)]
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    try:
        return int(importlib.import_module(args._module).run(args) or 0)
    except KeyboardInterrupt:
        if args.verbose >= 2:
            logging.exception("selfhelp %s", args.command)
        print(f"selfhelp {args.command}: interrupted (exit status 130); finished cache entries are kept",
              file=sys.stderr)
        return 130
    except ValueError as exc:
        if args.verbose >= 2:
            logging.exception("selfhelp %s", args.command)
        print(f"selfhelp {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except OSError as exc:
        if args.verbose >= 2:
            logging.exception("selfhelp %s", args.command)
        print(f"selfhelp {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
