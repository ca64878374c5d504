"""Result containers of the panel method: steady solutions and prescribed-motion runs.

Both are frozen dataclasses with ``.plot(ax=None, ...)`` returning a matplotlib figure (never
showing it), ``.to_dict()`` (JSON-serializable scalars and short lists) and ``.save(dir)``
(``summary.json`` plus the series as NPZ and CSV).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .._io import atomic_path, write_json
from .._validation import make_folder
from ..errors import InvalidParameterError

if TYPE_CHECKING:  # annotations only: matplotlib is imported where a figure is drawn
    from matplotlib.figure import Figure

__all__ = ["FoilRun", "SteadySolution"]


def _axes(ax, ncols: int = 1, figsize=(7, 4)):
    # pyplot is imported on first use (it is slow to import); the backend is the caller's
    # choice (matplotlib's default, or what the application or the tests select)
    if ax is None:
        import matplotlib.pyplot as plt

        fig, axs = plt.subplots(1, ncols, figsize=figsize, squeeze=False)
        return fig, list(axs[0])
    return ax.figure, [ax]


@dataclass(frozen=True, kw_only=True)
class SteadySolution:
    """Steady potential flow past a fixed foil.

    Attributes
    ----------
    alpha
        Angle of the free stream to the body x-axis (rad).
    freestream
        Free-stream speed (m/s).
    x_control, y_control
        Control points (m, body frame).
    cp
        Pressure coefficient ``1 - (q/U)^2`` at the control points.
    q_tangential
        Tangential surface velocity (m/s, along the counter-clockwise panel tangent).
    sigma, gamma
        Source densities and the uniform vortex density (m/s).
    circulation
        Bound circulation (m^2/s, counter-clockwise positive).
    cl, cd, cm
        Force and moment coefficients by pressure integration (lift normal to the free stream;
        moment about ``moment_reference``, nose up positive).
    cl_kutta_joukowski
        ``-2 circulation/(U c)``.
    """

    foil_name: str
    n_panels: int
    chord: float
    alpha: float
    freestream: float
    x_control: np.ndarray
    y_control: np.ndarray
    cp: np.ndarray
    q_tangential: np.ndarray
    sigma: np.ndarray
    gamma: float
    circulation: float
    cl: float
    cd: float
    cm: float
    cl_kutta_joukowski: float
    moment_reference: tuple[float, float]
    kutta: bool = True

    def to_dict(self) -> dict:
        """Scalars and the Cp distribution as lists."""
        return {
            "foil": self.foil_name,
            "n_panels": self.n_panels,
            "chord": self.chord,
            "alpha_rad": self.alpha,
            "freestream": self.freestream,
            "circulation": self.circulation,
            "cl": self.cl,
            "cd": self.cd,
            "cm": self.cm,
            "cl_kutta_joukowski": self.cl_kutta_joukowski,
            "moment_reference": list(self.moment_reference),
            "kutta": self.kutta,
            "x_control": self.x_control.tolist(),
            "cp": self.cp.tolist(),
        }

    def plot(self, ax=None) -> Figure:
        """Plot ``-Cp`` against x/c (upper and lower surfaces)."""
        fig, (ax,) = _axes(ax)
        x = self.x_control / self.chord
        ax.plot(x, -self.cp, "k.-", ms=3, lw=0.8)
        ax.set_xlabel("x / c")
        ax.set_ylabel("-Cp")
        ax.set_title(
            f"{self.foil_name}, alpha = {np.degrees(self.alpha):.2f} deg, CL = {self.cl:.4f}"
        )
        ax.grid(alpha=0.3)
        return fig

    def save(self, directory: str | Path) -> Path:
        """Write ``summary.json`` and ``surface.csv`` into ``directory`` (created)."""
        d = Path(directory)
        make_folder("directory", directory)
        write_json(d / "summary.json", self.to_dict())
        with atomic_path(d / "surface.csv") as tmp:
            np.savetxt(
                tmp,
                np.column_stack(
                    [self.x_control, self.y_control, self.cp, self.q_tangential, self.sigma]
                ),
                delimiter=",",
                header="x,y,cp,q_tangential,sigma",
                comments="",
            )
        return d


@dataclass(frozen=True, kw_only=True)
class FoilRun:
    """Time series of a prescribed-motion run.

    Attributes
    ----------
    t
        Times (s), shape ``(K,)``.
    cl, cd, cm
        Lift, drag and moment coefficients: lift along the inertial y-axis and drag along +x (the
        direction of the relative free stream), referred to ``0.5 rho U^2 c`` (``c^2`` for the
        moment); moment about ``moment_reference`` (body x, m), nose-up (clockwise) positive.
    force
        Fluid force, inertial components (complex, N/m), by pressure integration.
    force_impulse
        The same from the rate of change of the fluid impulse (a cross-check; first-order
        backward difference, so it lags ``force`` by about ``dt/2`` in transients).
    moment
        Moment about the body-frame origin, counter-clockwise (N).
    bound_circulation, shed_circulation
        Bound circulation and the total circulation of the free vortices (m^2/s); their sum is
        constant (Kelvin).
    te_body_vy, te_wake_vy
        Transverse (body y) velocity of the TE and the velocity the free vortices induce there
        (m/s), as in Fig. 11 of the paper.
    x, y, theta
        Pose of the body-frame origin.
    cp
        Pressure coefficients at the control points, ``(K, N)``.
    x_control, y_control
        Control points (body frame, m).
    body_nodes
        Foil nodes (body frame, ``(N+1, 2)``).
    wake_z, wake_gamma
        Final free vortices (inertial, complex m) and circulations.
    iterations
        Wake-panel iterations per step.
    wake_snapshots
        ``(t, x, y, theta, wake_z, wake_gamma)`` every ``wake_every`` steps, if requested.
    stats
        Solver statistics (wall time, steps, Kutta fallbacks, ...).
    parameters
        The run's parameters.
    """

    t: np.ndarray
    cl: np.ndarray
    cd: np.ndarray
    cm: np.ndarray
    force: np.ndarray
    force_impulse: np.ndarray
    moment: np.ndarray
    bound_circulation: np.ndarray
    shed_circulation: np.ndarray
    te_body_vy: np.ndarray
    te_wake_vy: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    cp: np.ndarray
    x_control: np.ndarray
    y_control: np.ndarray
    body_nodes: np.ndarray
    wake_z: np.ndarray
    wake_gamma: np.ndarray
    iterations: np.ndarray
    wake_snapshots: tuple = ()
    stats: dict = field(default_factory=dict)
    parameters: dict = field(default_factory=dict)

    @property
    def kelvin_residual(self) -> np.ndarray:
        """``bound + shed - initial bound`` circulation at each step (m^2/s)."""
        total = self.bound_circulation + self.shed_circulation
        return total - self.parameters.get("initial_circulation", 0.0)

    def to_dict(self) -> dict:
        """Parameters, statistics and summary figures (no long series)."""
        return {
            "parameters": self.parameters,
            "stats": self.stats,
            "n_steps": int(self.t.size),
            "final_time": float(self.t[-1]) if self.t.size else 0.0,
            "n_vortices": int(self.wake_z.size),
            "max_abs_kelvin_residual": float(np.max(np.abs(self.kelvin_residual)))
            if self.t.size
            else 0.0,
            "mean_cl": float(np.mean(self.cl)) if self.t.size else 0.0,
            "mean_cd": float(np.mean(self.cd)) if self.t.size else 0.0,
        }

    def plot(self, ax=None, *, kind: str = "coefficients", snapshot: int | None = None):
        """Plot ``kind``: ``"coefficients"`` (CL, CD, CM against t), ``"wake"`` (body and free
        vortices, coloured by sign, as the paper's Fig. 10: at the end, or at
        ``wake_snapshots[snapshot]``), ``"pressure"`` (-Cp at the last step), or
        ``"trailing_edge"`` (Fig. 11: TE transverse velocities)."""
        fig, (ax,) = _axes(ax)
        if kind == "coefficients":
            ax.plot(self.t, self.cl, label="CL")
            ax.plot(self.t, self.cd, label="CD")
            ax.plot(self.t, self.cm, label="CM")
            ax.set_xlabel("t (s)")
            ax.legend()
        elif kind == "wake":
            if snapshot is None:
                th, x0, y0 = self.theta[-1], self.x[-1], self.y[-1]
                wz, wg = self.wake_z, self.wake_gamma
            else:
                _, x0, y0, th, wz, wg = self.wake_snapshots[snapshot]
            zb = (self.body_nodes[:, 0] + 1j * self.body_nodes[:, 1]) * np.exp(1j * th) + (
                x0 + 1j * y0
            )
            ax.fill(zb.real, zb.imag, color="0.6")
            pos = wg >= 0
            ax.scatter(wz.real[pos], wz.imag[pos], s=3, c="tab:red", label="ccw")
            ax.scatter(wz.real[~pos], wz.imag[~pos], s=3, c="tab:blue", label="cw")
            ax.set_aspect("equal")
            ax.set_xlabel("X (m)")
            ax.set_ylabel("Y (m)")
            ax.legend(loc="upper right", markerscale=3)
        elif kind == "pressure":
            ax.plot(self.x_control, -self.cp[-1], "k.-", ms=3, lw=0.8)
            ax.set_xlabel("x (m, body frame)")
            ax.set_ylabel("-Cp")
        elif kind == "trailing_edge":
            ax.plot(self.t, self.te_body_vy, "r", label="TE velocity (body y)")
            ax.plot(self.t, self.te_wake_vy, "b--", label="fluid velocity from the wake")
            ax.set_xlabel("t (s)")
            ax.set_ylabel("m/s")
            ax.legend()
        else:
            raise InvalidParameterError(
                "kind", kind, "'coefficients', 'wake', 'pressure' or 'trailing_edge'"
            )
        ax.grid(alpha=0.3)
        return fig

    def save(self, directory: str | Path) -> Path:
        """Write ``summary.json``, ``series.npz`` (all arrays) and ``coefficients.csv``."""
        d = Path(directory)
        make_folder("directory", directory)
        write_json(d / "summary.json", self.to_dict(), default=str)
        arrays = {
            k: getattr(self, k)
            for k in (
                "t",
                "cl",
                "cd",
                "cm",
                "force",
                "force_impulse",
                "moment",
                "bound_circulation",
                "shed_circulation",
                "te_body_vy",
                "te_wake_vy",
                "x",
                "y",
                "theta",
                "cp",
                "x_control",
                "y_control",
                "body_nodes",
                "wake_z",
                "wake_gamma",
                "iterations",
            )
        }
        if self.wake_snapshots:
            snaps = self.wake_snapshots
            arrays["snapshot_pose"] = np.array([s[:4] for s in snaps])
            arrays["snapshot_offsets"] = np.cumsum([0] + [s[4].size for s in snaps])
            arrays["snapshot_wake_z"] = np.concatenate([s[4] for s in snaps])
            arrays["snapshot_wake_gamma"] = np.concatenate([s[5] for s in snaps])
        with atomic_path(d / "series.npz") as tmp:
            np.savez_compressed(tmp, **arrays)
        with atomic_path(d / "coefficients.csv") as tmp:
            np.savetxt(
                tmp,
                np.column_stack([self.t, self.cl, self.cd, self.cm, self.bound_circulation]),
                delimiter=",",
                header="t,cl,cd,cm,bound_circulation",
                comments="",
            )
        return d
