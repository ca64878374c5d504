"""The LimitCycle result: a harmonic-balance (or fitted) periodic orbit of the sleigh."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .._io import jsonable_items, write_json
from .._validation import (
    MAX_EVALUATION_POINTS,
    check_array,
    check_file_name,
    check_int,
    check_size,
    check_times,
    make_folder,
)
from ..errors import InvalidParameterError
from ..sleigh.params import CosineTorque, SleighParams, Slip
from ..torque import check_frequency
from .balance import HarmonicLayout, balance_function, mean_speed_function
from .hb_error import hb_error_batch

if TYPE_CHECKING:  # annotations only: matplotlib is imported where a figure is drawn
    from matplotlib.figure import Figure

__all__ = ["LimitCycle"]


@dataclass(frozen=True)
class LimitCycle:
    """A periodic orbit ``(u_x(t), omega(t))`` in the harmonic form (13)-(14).

    Attributes
    ----------
    coefficients
        ``z`` in the layout of :class:`~swimopt.periodic.balance.HarmonicLayout`.
    harmonics
        ``K``, the number of harmonics of each velocity.
    torque
        The forcing ``A cos(Omega t)``, or ``None`` when it is unknown (a limit cycle
        fitted from a record without the torque amplitude).
    slip
        The prescribed slip (12).
    params
        The sleigh, or ``None`` for a limit cycle fitted from data.
    stats
        Solver statistics: ``status``, ``iterations``, ``wall_time_s``, ``solver``,
        and ``balance_residual`` (max-norm of the balance equations at the solution).
    Omega
        The forcing frequency [rad/time]: ``torque.Omega``, and required when
        ``torque`` is ``None``.
    """

    coefficients: np.ndarray
    harmonics: int
    torque: CosineTorque | None
    slip: Slip
    params: SleighParams | None = None
    stats: dict = field(default_factory=dict)
    # None means "take torque.Omega"; __post_init__ always sets a float, so readers see ``float``
    Omega: float = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        K = check_int("harmonics", self.harmonics, low=1, high=40)
        object.__setattr__(self, "harmonics", K)
        z = check_array("coefficients", self.coefficients, ndim=1)
        if z.size != 4 * K + 1:
            raise InvalidParameterError(
                "coefficients", f"{z.size} numbers", f"4 harmonics + 1 = {4 * K + 1} numbers"
            )
        object.__setattr__(self, "coefficients", z)
        if self.torque is not None and not isinstance(self.torque, CosineTorque):
            raise InvalidParameterError("torque", self.torque, "a CosineTorque or None")
        if not isinstance(self.slip, Slip):
            raise InvalidParameterError("slip", self.slip, "a Slip")
        if self.params is not None and not isinstance(self.params, SleighParams):
            raise InvalidParameterError("params", self.params, "a SleighParams or None")
        if not isinstance(self.stats, dict):
            raise InvalidParameterError("stats", self.stats, "a dict")
        if self.torque is not None:
            if self.Omega is not None and self.Omega != self.torque.Omega:
                raise InvalidParameterError(
                    "Omega", self.Omega, f"torque.Omega={self.torque.Omega}"
                )
            object.__setattr__(self, "Omega", self.torque.Omega)
        elif self.Omega is None:
            raise InvalidParameterError("Omega", None, "the forcing frequency when torque is None")
        else:
            object.__setattr__(self, "Omega", check_frequency("Omega", self.Omega))

    @property
    def A(self) -> float | None:
        """The torque amplitude [torque], or ``None`` when unknown."""
        return None if self.torque is None else self.torque.A

    # ------------------------------------------------------------ coefficients
    @property
    def layout(self) -> HarmonicLayout:
        return HarmonicLayout(self.harmonics)

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.Omega

    @property
    def u_c(self) -> float:
        """The mean of ``u_x`` (the paper's ``u_c``, also called ``u_0``)."""
        return float(self.coefficients[0])

    def _first(self, which: int) -> float:
        return float(self.layout.split(self.coefficients)[which][0])

    @property
    def A_x(self) -> float:
        """Sine amplitude of the ``2 Omega`` term of ``u_x``."""
        return self._first(1)

    @property
    def B_x(self) -> float:
        """Cosine amplitude of the ``2 Omega`` term of ``u_x``."""
        return self._first(2)

    @property
    def A_w(self) -> float:
        """Sine amplitude of the ``Omega`` term of ``omega``."""
        return self._first(3)

    @property
    def B_w(self) -> float:
        """Cosine amplitude of the ``Omega`` term of ``omega``."""
        return self._first(4)

    # ------------------------------------------------------------ evaluation
    def u_x(self, t) -> np.ndarray:
        """``u_x(t)``, eq. (13) [length/time]."""
        Ux, _, _, _ = self.layout.basis(self.Omega * check_times("t", t))
        return Ux @ self.coefficients[: 2 * self.harmonics + 1]

    def omega(self, t) -> np.ndarray:
        """``omega(t)``, eq. (14) [rad/time]."""
        _, _, W, _ = self.layout.basis(self.Omega * check_times("t", t))
        return W @ self.coefficients[2 * self.harmonics + 1 :]

    def heading_oscillation(self, t) -> np.ndarray:
        """``theta(t) - mean(theta)``: the zero-mean integral of ``omega`` [rad]."""
        H = self.layout.heading_basis(self.Omega * check_times("t", t))
        return H @ self.coefficients[2 * self.harmonics + 1 :] / self.Omega

    @property
    def mean_speed(self) -> float:
        """The mean speed (18) on this orbit [length/time]; needs ``params`` (for ``b``)."""
        if self.params is None:
            raise AttributeError("mean_speed needs the sleigh's b: this limit cycle has no params")
        v = mean_speed_function(self.harmonics)(
            self.coefficients, self.params.b, [self.Omega, self.slip.A_y, self.slip.B_y]
        )
        return float(v)

    def balance_residual(self, params: SleighParams | None = None) -> float:
        """Max-norm of the balance equations (15) at these coefficients."""
        P = params or self.params
        if P is None:
            raise InvalidParameterError("params", None, "a SleighParams (the cycle has none)")
        if self.torque is None:
            raise AttributeError("balance_residual needs the torque: this cycle's is unknown")
        e = balance_function(self.harmonics)(
            self.coefficients,
            P.as_vector(),
            [self.torque.A, self.Omega, self.slip.A_y, self.slip.B_y],
        )
        return float(np.max(np.abs(np.asarray(e))))

    def ode_residual(self, n: int = 512) -> float:
        """How far the ansatz is from solving (7)-(8): the RMS over one period of
        ``d(u_x, omega)/dt - f(u_x, omega, t)``, relative to the RMS of ``d/dt``.

        This is the truncation error of the ``K``-harmonic ansatz (zero for the
        exact orbit), not the solver's tolerance.
        """
        if self.params is None:
            raise AttributeError("ode_residual needs params")
        n = check_size(
            "n",
            n,
            low=8,
            high=MAX_EVALUATION_POINTS,
            setting="swimopt._validation.MAX_EVALUATION_POINTS",
        )
        P, K = self.params, self.harmonics
        ph = 2 * np.pi * np.arange(n) / n
        Ux, dUx, W, dW = self.layout.basis(ph)
        zx, zw = self.coefficients[: 2 * K + 1], self.coefficients[2 * K + 1 :]
        u, w = Ux @ zx, W @ zw
        du, dw = self.Omega * (dUx @ zx), self.Omega * (dW @ zw)
        t = ph / self.Omega
        u_y, du_y = self.slip.velocity(t, self.Omega)
        f_u = P.b * w**2 + w * u_y - P.c / P.m * u
        # a fitted cycle without torque fails here with TypeError, as it always has
        f_w = (self.torque(t) - P.mb * w * u - P.mb * du_y) / P.alpha  # type: ignore[misc]
        num = np.sqrt(np.mean((du - f_u) ** 2 + (dw - f_w) ** 2))
        den = np.sqrt(np.mean(du**2 + dw**2))
        if den == 0.0:  # a constant orbit (e.g. the unforced sleigh): exact iff num is 0
            return 0.0 if num == 0.0 else float("inf")
        return float(num / den)

    @property
    def accuracy(self) -> float:
        """The cycle's own accuracy estimate (smaller is better; NaN when unknown).

        For a harmonic balance, ``stats["error_estimate"]``: a calibrated upper bound
        of the relative error of its mean speed (18), ``u_c`` and first harmonics
        against the true orbit (:mod:`~swimopt.periodic.hb_error`; computed here when
        the stats lack it); for a cycle fitted to data, ``stats["fit_residual"]`` (the
        RMS misfit relative to the RMS of the data's oscillation).
        """
        for key in ("error_estimate", "fit_residual"):
            if key in self.stats:
                return float(self.stats[key])
        if self.params is not None and self.torque is not None:
            return self.error_estimate()
        return float("nan")

    def error_estimate(self) -> float:
        """The calibrated accuracy estimate of a balanced cycle: an upper bound of the
        relative error of its mean speed (18), ``u_c`` and first harmonics against the
        true periodic steady state (:func:`~swimopt.periodic.hb_error.hb_error_batch`;
        ``inf`` when no reference balance is found or the cycle is unstable)."""
        if self.params is None or self.torque is None:
            raise AttributeError("error_estimate needs params and the torque")
        est = hb_error_batch(
            self.params,
            self.slip,
            self.harmonics,
            self.coefficients[None, :],
            [self.torque.A],
            [self.Omega],
            mean_speed=[self.mean_speed],
        )
        return float(est[0])

    # ------------------------------------------------------------ output
    def plot(self, ax=None, **style) -> Figure:
        """The orbit in the velocity plane ``(u_x, omega)``."""
        import matplotlib.pyplot as plt

        if ax is None:
            fig, ax = plt.subplots(figsize=(5, 4))
        else:
            fig = ax.figure
        t = np.linspace(0, self.period, 400)
        source = "harmonic balance" if self.params is not None else "fitted limit cycle"
        style = {"color": "b", "lw": 1.8, "label": f"{source} (K={self.harmonics})"} | style
        ax.plot(self.u_x(t), self.omega(t), **style)
        ax.set_xlabel(r"$u_x$")
        ax.set_ylabel(r"$\omega$")
        return fig

    def to_dict(self) -> dict:
        out = {
            "harmonics": self.harmonics,
            "coefficients": [float(v) for v in self.coefficients],
            "u_c": self.u_c,
            "A_x": self.A_x,
            "B_x": self.B_x,
            "A_w": self.A_w,
            "B_w": self.B_w,
            "torque": None if self.torque is None else self.torque.to_dict(),
            "Omega": self.Omega,
            "slip": self.slip.to_dict(),
            "stats": jsonable_items(self.stats),
        }
        if self.params is not None:
            out["params"] = self.params.to_dict()
            out["mean_speed"] = self.mean_speed
        return out

    def save(self, directory: str | Path, name: str = "limit_cycle") -> Path:
        name = check_file_name("name", name)  # stays inside directory
        d = Path(directory)
        make_folder("directory", directory)
        write_json(d / f"{name}.json", self.to_dict())
        return d
