"""The open-loop torque ``tau = A cos(Omega t)`` (defined at the ground, in
:mod:`swimopt.torque`, so the simulators need not import the controllers)."""

from ..torque import OpenLoop

__all__ = ["OpenLoop"]
