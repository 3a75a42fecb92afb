#!/usr/bin/env python
"""Reproduce the paper's experiment: a thin wrapper around ``selfhelp reproduce``.

    python scripts/reproduce.py --preset small --seeds 3 --out results/small
    python scripts/reproduce.py --preset paper --out results/paper

See ``selfhelp_env/experiment/`` for what is run and written.
"""

from __future__ import annotations

import sys

from selfhelp_env.cli import main

if __name__ == "__main__":
    sys.exit(main(["reproduce", *sys.argv[1:]]))
