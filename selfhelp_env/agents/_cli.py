"""The command-line entry point shared by the agent scripts (``selfhelp ...``, ``python -m agents.X``)."""

from __future__ import annotations

import argparse
import logging
import sys
from typing import Callable


def script_main(
    doc: str | None,
    add_arguments: Callable[[argparse.ArgumentParser], None],
    run: Callable[[argparse.Namespace], int],
    argv: list[str] | None = None,
) -> int:
    """Parse ``argv`` with ``add_arguments``, call ``run``; a ``ValueError`` becomes exit code 2."""
    parser = argparse.ArgumentParser(description=(doc or "").splitlines()[0] if doc else None)
    add_arguments(parser)
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING)
    try:
        return run(args)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
