"""Optimal control on the sleigh surrogate: optimal gaits and optimal maneuvers.

* :func:`optimize_gait` -> :class:`Gait`: the periodic torque waveform that swims
  fastest, cheapest or with the least RMS torque under a motor's limits (direct
  collocation, IPOPT; its settings :class:`GaitSettings`), reported against
  :func:`cosine_baseline`, the best pure cosine.
* :func:`simulate_gait`: the independent replay of a gait's waveform.
* :func:`tradeoff_curves` -> :class:`TradeOff`: cost of transport against speed (its
  settings :class:`TradeoffSettings`); :class:`FoilCheckSettings`: a gait's check on the foil.
* :func:`optimal_turn` -> :class:`OptimalTurn`: the fastest or cheapest change of mean
  heading; :func:`compare_turn` simulates it beside the integral law and the MPC.
* :func:`tracked_turn`: the optimal turn closed loop on another plant (the foil): its
  torque as feedforward plus the integral law (19) on the error about its planned heading;
  :func:`settling_time` of any record.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import attach, names_from

if TYPE_CHECKING:  # the names for type checkers; at run time each loads on first use
    from .gait import FoilCheckSettings, Gait, GaitSettings, PlayedWaveform
    from .optimize import GaitReplay, cosine_baseline, optimize_gait, simulate_gait
    from .pareto import TradeOff, TradeoffSettings, tradeoff_curves
    from .turn import OptimalTurn, TurnPlayer, TurnSettings, optimal_turn
    from .turn_comparison import TurnComparison, TurnComparisonSettings, compare_turn
    from .turn_tracking import (
        FoilTurnCheck,
        PlanFeedback,
        TrackedTurnSettings,
        settling_time,
        tracked_turn,
    )

_LAZY = {
    **names_from(
        "swimopt.optimal.gait",
        ("FoilCheckSettings", "Gait", "GaitSettings", "PlayedWaveform"),
    ),
    **names_from(
        "swimopt.optimal.optimize",
        ("GaitReplay", "cosine_baseline", "optimize_gait", "simulate_gait"),
    ),
    **names_from(
        "swimopt.optimal.pareto",
        ("TradeOff", "TradeoffSettings", "tradeoff_curves"),
    ),
    **names_from(
        "swimopt.optimal.turn",
        ("OptimalTurn", "TurnPlayer", "TurnSettings", "optimal_turn"),
    ),
    **names_from(
        "swimopt.optimal.turn_comparison",
        ("TurnComparison", "TurnComparisonSettings", "compare_turn"),
    ),
    **names_from(
        "swimopt.optimal.turn_tracking",
        ("FoilTurnCheck", "PlanFeedback", "TrackedTurnSettings", "settling_time", "tracked_turn"),
    ),
}
__getattr__, __dir__ = attach(__name__, globals(), _LAZY)

__all__ = [
    "FoilCheckSettings",
    "FoilTurnCheck",
    "Gait",
    "GaitReplay",
    "GaitSettings",
    "OptimalTurn",
    "PlanFeedback",
    "PlayedWaveform",
    "TrackedTurnSettings",
    "TradeOff",
    "TradeoffSettings",
    "TurnComparison",
    "TurnComparisonSettings",
    "TurnPlayer",
    "TurnSettings",
    "compare_turn",
    "cosine_baseline",
    "optimal_turn",
    "optimize_gait",
    "settling_time",
    "simulate_gait",
    "tracked_turn",
    "tradeoff_curves",
]
