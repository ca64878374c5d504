"""The dissipative Chaplygin sleigh: parameters, forcing, slip, symbolic model, simulation."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import attach, names_from

if TYPE_CHECKING:  # the names for type checkers; at run time each loads on first use
    from .batch import BatchResult, IntegralFeedback, simulate_batch
    from .model import STATE_NAMES, SleighModel, sleigh_functions, to_iosystem
    from .params import CosineTorque, SleighParams, Slip
    from .simulate import simulate
    from .trajectory import PeriodAverages, Trajectory

_LAZY = {
    **names_from(
        "swimopt.sleigh.batch",
        ("BatchResult", "IntegralFeedback", "simulate_batch"),
    ),
    **names_from(
        "swimopt.sleigh.model",
        ("STATE_NAMES", "SleighModel", "sleigh_functions", "to_iosystem"),
    ),
    **names_from(
        "swimopt.sleigh.params",
        ("CosineTorque", "SleighParams", "Slip"),
    ),
    **names_from(
        "swimopt.sleigh.simulate",
        ("simulate",),
    ),
    **names_from(
        "swimopt.sleigh.trajectory",
        ("PeriodAverages", "Trajectory"),
    ),
}
__getattr__, __dir__ = attach(__name__, globals(), _LAZY)

__all__ = [
    "STATE_NAMES",
    "BatchResult",
    "CosineTorque",
    "IntegralFeedback",
    "PeriodAverages",
    "SleighModel",
    "SleighParams",
    "Slip",
    "Trajectory",
    "simulate",
    "simulate_batch",
    "sleigh_functions",
    "to_iosystem",
]
