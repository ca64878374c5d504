"""Preallocated time series of the foil's runs (prescribed and free), and the free swimmer's.

:class:`SeriesRecord` holds one array per named quantity, preallocated for the whole run and
grown on resume; :class:`FreeSwimRecord` is the free swimmer's (index 0 is the initial state),
which :mod:`~swimopt.foil.checkpoint` writes and reads. It lives here rather than in
:mod:`~swimopt.foil.free_swimming` so that the checkpoint module and the driver both import it
without importing each other.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..torque import TorqueCommand
from .solver import StepLoads

__all__ = ["FreeSwimRecord", "SeriesRecord", "StepEntry"]


class SeriesRecord:
    """Named series of ``size`` entries each: ``fields`` maps a name to its dtype, or to
    ``(dtype, trailing_shape)`` for a vector per step (e.g. a pressure distribution)."""

    def __init__(self, size: int, fields: dict) -> None:
        self.fields = {k: v if isinstance(v, tuple) else (v, ()) for k, v in fields.items()}
        self.a = {k: np.zeros((size, *shape), dtype=dt) for k, (dt, shape) in self.fields.items()}
        self.meta: dict = {}

    def grow(self, size: int) -> None:
        """Extend every series to ``size`` entries (zeros appended), keeping the values."""
        for k, arr in self.a.items():
            if arr.shape[0] < size:
                new = np.zeros((size, *arr.shape[1:]), dtype=arr.dtype)
                new[: arr.shape[0]] = arr
                self.a[k] = new

    def put(self, i: int, **values) -> None:
        """Store the values of entry ``i`` (names of ``fields``)."""
        for k, v in values.items():
            self.a[k][i] = v

    def arrays(self, size: int) -> dict[str, np.ndarray]:
        """Copies of the first ``size`` entries of every series."""
        return {k: arr[:size].copy() for k, arr in self.a.items()}


@dataclass(frozen=True, kw_only=True)
class StepEntry:
    """One accepted step of the free swimmer, as :meth:`FreeSwimRecord.store` records it.

    Attributes
    ----------
    t
        Time (s).
    V
        Body velocities ``(u, v, omega)`` (m/s, m/s, rad/s).
    pose
        ``(x, y, theta)`` (m, m, rad).
    tau, tau_feedback
        Applied torque and its held feedback part (N m per metre of span).
    loads
        The flow step's loads.
    drag
        Chordwise drag (N/m).
    circulation
        Bound circulation (m^2/s).
    iterations, correction
        Coupling iterations and the last relative Newton correction.
    n_vortices, pushed
        Free vortices after the step; vortices put back outside the body.
    panel_limited, inexact
        The wake panel at its angle limit; the step accepted at a kink.
    """

    t: float
    V: np.ndarray
    pose: tuple[float, float, float]
    tau: float
    tau_feedback: float
    loads: StepLoads
    drag: float
    circulation: float
    iterations: int
    correction: float
    n_vortices: int
    pushed: int
    panel_limited: bool
    inexact: bool


class FreeSwimRecord(SeriesRecord):
    """The free swimmer's series (index 0 is the initial state at rest)."""

    FLOATS = (
        "t",
        "u_x",
        "v",
        "omega",
        "x",
        "y",
        "theta",
        "tau",
        "tau_feedback",
        "force_x",
        "force_y",
        "moment",
        "drag",
        "te_body_vy",
        "te_fluid_vy",
        "circulation",
        "correction",
    )
    INTS = ("iterations", "n_vortices", "pushed", "panel_limited", "inexact")

    def __init__(self, n_steps: int) -> None:
        fields = {k: float for k in self.FLOATS} | {k: np.int64 for k in self.INTS}
        super().__init__(n_steps + 1, fields)

    def set_initial(self, cmd: TorqueCommand) -> None:
        """The torque at ``t = 0``."""
        self.a["tau"][0] = float(cmd(0.0))
        self.a["tau_feedback"][0] = cmd.offset

    def store(self, i: int, e: StepEntry) -> None:
        """Entry ``i``: the step's time, velocities, pose, torque, loads and diagnostics."""
        a = self.a
        a["t"][i] = e.t
        a["u_x"][i], a["v"][i], a["omega"][i] = e.V
        a["x"][i], a["y"][i], a["theta"][i] = e.pose
        a["tau"][i], a["tau_feedback"][i] = e.tau, e.tau_feedback
        a["force_x"][i], a["force_y"][i] = e.loads.force_body.real, e.loads.force_body.imag
        a["moment"][i], a["drag"][i] = e.loads.moment, e.drag
        a["te_body_vy"][i], a["te_fluid_vy"][i] = e.loads.te_body_vy, e.loads.te_wake_vy
        a["circulation"][i] = e.circulation
        a["iterations"][i], a["correction"][i] = e.iterations, e.correction
        a["n_vortices"][i] = e.n_vortices
        a["pushed"][i] = e.pushed
        a["panel_limited"][i] = int(e.panel_limited)
        a["inexact"][i] = int(e.inexact)

    def velocities(self, i: int) -> np.ndarray:
        """``(u, v, omega)`` of entry ``i``."""
        a = self.a
        return np.array([a["u_x"][i], a["v"][i], a["omega"][i]])
