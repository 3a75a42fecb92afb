"""The package list of the wheel (everything else is in pyproject.toml): the packages found under
selfhelp_env/, and selfhelp_env.assets, which pyproject.toml's package-dir maps onto the top-level
assets/ folder (the style tables and MJCF modules, shipped as package data)."""

from setuptools import find_packages, setup

setup(packages=[*find_packages(include=["selfhelp_env*"]), "selfhelp_env.assets", "selfhelp_env.assets.modules"])
