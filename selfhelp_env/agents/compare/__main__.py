"""``python -m selfhelp_env.agents.compare``: the ``selfhelp compare`` command."""

import sys

from selfhelp_env.agents.compare import main

sys.exit(main())
