"""Thin ``python -m agents.X`` scripts for a checkout (this folder is not installed).

The agents themselves live in the installed package :mod:`selfhelp_env.agents`. This file imports
nothing, so ``python -m agents.paper_policy`` runs its module once (no runpy ``RuntimeWarning``).
"""
