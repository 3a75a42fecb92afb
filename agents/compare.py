"""``python -m agents.compare``: run :mod:`selfhelp_env.agents.compare` (see its ``--help``)."""

import sys

from selfhelp_env.agents.compare import main

if __name__ == "__main__":
    sys.exit(main())
