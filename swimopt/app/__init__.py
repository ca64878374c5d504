"""The app layer: problem files, runners, reports, plotting defaults and the command line.

Everything that runs problems and writes folders lives here; the library below
(:mod:`swimopt`) only returns results, which write themselves through their ``.save``.

* :mod:`.problems`: the TOML problem files (schema, loading, the shipped ``problems/``);
* :mod:`.runners`: one runner per problem kind, and the registry of kinds;
* :mod:`.reports`: the one report writer (``run``, ``reproduce``, Floquet, identification);
* :mod:`.plotting`: the matplotlib backend and figure files;
* :mod:`.cli`: the ``swimopt`` command;
* :mod:`.sweeps`: grids of problems on Dask (the only module that imports Dask).
"""

from __future__ import annotations

from .problems import Problem, load_problem, problem_paths

__all__ = ["Problem", "load_problem", "problem_paths"]
