"""Torque laws: open loop, the integral heading law (19)-(20), MPC, and design helpers.

The MPC, the design helpers (python-control) and the comparison tools are imported
on first use.
"""

from __future__ import annotations

import importlib

from ..torque import Controller, OpenLoop, PlantState, TorqueCommand
from .heading import HeadingSchedule, IntegralHeading

_LAZY = {
    "MPCController": "mpc",
    "MPCStats": "mpc",
    "MPCWeights": "mpc",
    "design_turn": "design",
    "integral_gain": "design",
    "IntegralGainDesign": "design",
    "TorqueLimit": "saturation",
    "waypoint_schedule": "comparison",
    "turn_metrics": "comparison",
    "run_controllers": "comparison",
    "TurnRun": "comparison",
}


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "Controller",
    "HeadingSchedule",
    "IntegralHeading",
    "OpenLoop",
    "PlantState",
    "TorqueCommand",
    *_LAZY,
]
