"""Torque laws: open loop, the integral heading law (19)-(20), MPC, and design helpers.

The package exports the light laws; the MPC (:mod:`.mpc`), the design helpers
(:mod:`.design`, python-control imported inside the functions that use it), the torque
limit (:mod:`.saturation`) and the comparison tools (:mod:`.comparison`) are imported from
their modules.
"""

from __future__ import annotations

from ..torque import Controller, OpenLoop, PlantState, TorqueCommand
from .heading import HeadingSchedule, IntegralHeading

__all__ = [
    "Controller",
    "HeadingSchedule",
    "IntegralHeading",
    "OpenLoop",
    "PlantState",
    "TorqueCommand",
]
