"""Runners: what ``swimopt run`` does for each kind of problem.

A kind is a module ``swimopt.runners.<module>`` with ``KIND``, a ``Settings``
dataclass, ``settings_from_table(table, path)`` and
``run(problem, out_dir, *, quick=False, progress=True) -> RunOutput``. Modules are
imported only when their kind is used, so a kind's heavy dependencies load lazily.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from .base import Comparison, RunOutput

__all__ = ["KINDS", "Comparison", "RunOutput", "runner_for"]

KINDS: dict[str, str] = {
    "limit_cycle": "swimopt.app.runners.limit_cycle",
    "maneuver": "swimopt.app.runners.maneuver",
    "hb_map": "swimopt.app.runners.hb_map",
    "floquet": "swimopt.app.runners.floquet",
    "continuation": "swimopt.app.runners.continuation",
    "identify": "swimopt.app.runners.identify",
    "turn_comparison": "swimopt.app.runners.turn_comparison",
    "foil": "swimopt.app.runners.foil",
    "foil_pipeline": "swimopt.app.runners.foil_pipeline",
    "gait": "swimopt.app.runners.gait",
    "turn_optimal": "swimopt.app.runners.turn_optimal",
    "monte_carlo_turn": "swimopt.app.runners.monte_carlo_turn",
    "foil_identify": "swimopt.app.runners.foil_identify",
    "multi_gait": "swimopt.app.runners.multi_gait",
    "sweep": "swimopt.app.sweeps",
}


def runner_for(kind: str) -> ModuleType:
    """The runner module of a kind; ``KeyError`` naming the known kinds otherwise."""
    if kind not in KINDS:
        raise KeyError(f"unknown kind '{kind}' (known: {', '.join(sorted(KINDS))})")
    try:
        return importlib.import_module(KINDS[kind])
    except ModuleNotFoundError as exc:
        if exc.name == KINDS[kind]:
            raise KeyError(f"kind '{kind}' is not available in this version") from None
        raise
