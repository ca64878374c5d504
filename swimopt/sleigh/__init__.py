"""The dissipative Chaplygin sleigh: parameters, forcing, slip, symbolic model, simulation."""

from .batch import BatchResult, IntegralFeedback, simulate_batch
from .model import STATE_NAMES, SleighModel, sleigh_functions, to_iosystem
from .params import CosineTorque, SleighParams, Slip
from .simulate import simulate
from .trajectory import PeriodAverages, Trajectory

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
