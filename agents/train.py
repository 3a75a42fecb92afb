"""``python -m agents.train``: run :mod:`selfhelp_env.agents.train` (see its ``--help``)."""

import sys

from selfhelp_env.agents.train import main

if __name__ == "__main__":
    sys.exit(main())
