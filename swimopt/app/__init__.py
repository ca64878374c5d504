"""The app layer: problem files, runners, reports, plotting defaults and the command line.

Everything that runs problems and writes folders lives here; the library below
(:mod:`swimopt`) only returns results, which write themselves through their ``.save``.

* :mod:`.problems`: the TOML problem files (schema, loading, the shipped ``problems/``);
* :mod:`.kinds`: the registry of problem kinds (name -> runner class);
* :mod:`.runners`: the runner contract (:class:`~.runners.base.Runner`) and one runner per kind;
* :mod:`.reports`: the one report writer (``run``, ``reproduce``, Floquet, identification);
* :mod:`.plotting`: the matplotlib backend and figure files;
* :mod:`.cli`: the ``swimopt`` command;
* :mod:`.sweeps`: grids of problems on Dask, and :mod:`.sweeping` their parts (the only
  modules that import Dask).
"""

from __future__ import annotations

from .problems import Problem, load_problem, problem_paths

__all__ = ["Problem", "load_problem", "problem_paths"]
