"""The registry of problem kinds: kind name -> its runner class (:class:`~.runners.base.Runner`).

Adding a kind is its runner module, one line here and its problem file. The mapping is
plain (no discovery): every runner module is imported with it, so what a kind needs only
when it runs it imports inside its functions (the foil, the identification stack, the
sweep's store and Dask driver): loading a problem then costs about 0.6 s more than
with the modules found on demand (measured under load, 3.8 s -> 4.4 s).
"""

from __future__ import annotations

from .runners.base import Runner
from .runners.continuation import ContinuationRunner
from .runners.floquet import FloquetRunner
from .runners.foil import FoilRunner
from .runners.foil_identify import FoilIdentifyRunner
from .runners.foil_pipeline import FoilPipelineRunner
from .runners.gait import GaitRunner
from .runners.hb_map import HBMapRunner
from .runners.identify import IdentifyRunner
from .runners.limit_cycle import LimitCycleRunner
from .runners.maneuver import ManeuverRunner
from .runners.monte_carlo_turn import MonteCarloTurnRunner
from .runners.multi_gait import MultiGaitRunner
from .runners.turn_comparison import TurnComparisonRunner
from .runners.turn_optimal import TurnOptimalRunner
from .sweeping.kind import SweepRunner

__all__ = ["KINDS", "runner_for"]

#: kind name (the ``kind`` of a problem file and the name of its settings table) -> runner
KINDS: dict[str, type[Runner]] = {
    "limit_cycle": LimitCycleRunner,
    "maneuver": ManeuverRunner,
    "hb_map": HBMapRunner,
    "floquet": FloquetRunner,
    "continuation": ContinuationRunner,
    "identify": IdentifyRunner,
    "turn_comparison": TurnComparisonRunner,
    "foil": FoilRunner,
    "foil_pipeline": FoilPipelineRunner,
    "gait": GaitRunner,
    "turn_optimal": TurnOptimalRunner,
    "monte_carlo_turn": MonteCarloTurnRunner,
    "foil_identify": FoilIdentifyRunner,
    "multi_gait": MultiGaitRunner,
    "sweep": SweepRunner,
}


def runner_for(kind: str) -> Runner:
    """The runner of a kind; ``KeyError`` naming the known kinds otherwise."""
    if kind not in KINDS:
        raise KeyError(f"unknown kind '{kind}' (known: {', '.join(sorted(KINDS))})")
    return KINDS[kind]()
