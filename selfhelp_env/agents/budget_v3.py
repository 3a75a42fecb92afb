"""Forwards ``python -m selfhelp_env.agents.budget_v3 ARGS`` to ``python -m selfhelp_env.agents.budget
--env v3 ARGS`` (the measurement's one home), so the commands recorded in ``results/env/`` still run."""

import sys

from selfhelp_env.agents.budget import main

if __name__ == "__main__":
    raise SystemExit(main(["--env", "v3", *sys.argv[1:]]))
