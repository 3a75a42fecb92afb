"""``python -m agents.paper_policy``: run :mod:`selfhelp_env.agents.paper_policy` (see its ``--help``)."""

import sys

from selfhelp_env.agents.paper_policy import main

if __name__ == "__main__":
    sys.exit(main())
