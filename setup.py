"""The package list, which pyproject.toml cannot express: every ``swimopt*`` package plus the
top-level ``problems/`` folder shipped as ``swimopt.problems`` (so that an installed swimopt
finds the paper's problem files from any folder). Everything else is in pyproject.toml."""

from setuptools import find_packages, setup

setup(
    packages=[*find_packages(include=["swimopt", "swimopt.*"]), "swimopt.problems"],
    package_dir={"swimopt.problems": "problems"},
)
