"""Forwards ``python -m selfhelp_env.agents.budget_v2 ARGS`` to ``python -m selfhelp_env.agents.budget
--env v2 ARGS`` (the measurement's one home), so the commands recorded in ``results/env/`` still run."""

import sys

from selfhelp_env.agents.budget import main

if __name__ == "__main__":
    raise SystemExit(main(["--env", "v2", *sys.argv[1:]]))
