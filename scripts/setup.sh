#!/usr/bin/env bash
# Create ./.venv (if missing) and install selfhelp-env with every extra into it.
# torch is pinned first: a plain `torch` requirement (pulled by stable-baselines3) would
# otherwise fetch a multi-GB CUDA build; 2.13.0 is a CPU build.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
[ -x .venv/bin/python ] || "$PY" -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q torch==2.13.0
.venv/bin/python -m pip install -q -e ".[rl,test,bench,dist]"
