"""The foil -> surrogate sleigh -> controller -> foil pipeline (paper, Sects. 5-6, Figs. 12-13).

:func:`identify_foil` runs the free-swimming foil from rest under ``tau = A cos(Omega t)``, fits
its limit cycle (:func:`swimopt.identify.fit_limit_cycle`), identifies the surrogate sleigh with
the QP (39) (:func:`swimopt.identify.identify_surrogate`, homogeneous constraint as in the
paper), simulates the sleigh from rest under the same torque (:func:`swimopt.sleigh.simulate`)
and compares the limit cycles, the transients and the mean speeds (Fig. 12a-c).

:func:`turn_foil` designs a turn on the surrogate (speed tracking,
:func:`swimopt.periodic.tracking.amplitude_for_speed`, plus the integral heading law (19)-(20)
with ``K_I`` from :func:`swimopt.controllers.design.integral_gain`, or the MPC
:class:`swimopt.controllers.mpc.MPCController`; both through
:func:`swimopt.controllers.design.design_turn`), applies the same torque law to the sleigh and to
the foil, and compares their mean headings and mean speeds (Fig. 13).

The surrogate is identified in SI units (m/s, rad/s, N m per metre of span): its ``m, b, c,
alpha`` are per unit span; speeds are also reported in body lengths per second.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._checkpoint import CheckpointStore
from ._io import write_json
from ._settings import resolve_settings, settings_fields
from ._validation import check_bool, check_int, check_positive, check_real, make_folder
from .errors import ConvergenceError, InvalidParameterError
from .foil.free_swimming import (
    FoilRunSettings,
    FreeSwimmer,
    FreeSwimRun,
    FreeSwimSettings,
    simulate_free,
    swim_from_rest,
)
from .robust_gain import RobustGainDesign, robust_integral_gain
from .sleigh import SleighParams, Slip, Trajectory
from .steering import SteeringResponse, steering_integral_gain
from .torque import CosineTorque

if TYPE_CHECKING:  # annotations only: importing identify loads cvxpy, controllers python-control
    from matplotlib.figure import Figure

    from .controllers import HeadingSchedule, IntegralHeading
    from .controllers.design import IntegralGainDesign
    from .controllers.mpc import MPCController
    from .controllers.realtime import RealTimeMPC
    from .controllers.saturation import TorqueLimit
    from .identify import SurrogateFit
    from .periodic.limit_cycle import LimitCycle

__all__ = [
    "GAINS",
    "SLIP_MODELS",
    "FoilIdentification",
    "FoilPipelineSettings",
    "FoilTurn",
    "FoilTurnSettings",
    "IdentifyFoilSettings",
    "TrackingSettings",
    "identify_foil",
    "pipeline_turns",
    "tracking_limit_cycle",
    "turn_foil",
]

SLIP_MODELS = ("trailing_edge", "none")
GAINS = ("surrogate", "steering", "robust")
WEIGHTS = ("speed", "paper", "unit")


def _orbit_mismatch(
    a: tuple[np.ndarray, np.ndarray, np.ndarray],
    b: tuple[np.ndarray, np.ndarray, np.ndarray],
    Omega: float,
) -> float:
    """RMS difference of two periodic orbits ``(t, u_x, omega)`` sampled over one period each,
    after aligning them on the torque's phase, relative to the RMS of the first (larger of
    u_x and omega)."""
    (t_a, ua, wa), (t_b, ub, wb) = a, b
    ph = np.linspace(0.0, 2 * math.pi, 256, endpoint=False)

    def resample(t: np.ndarray, v: np.ndarray) -> np.ndarray:
        p = np.mod(Omega * np.asarray(t), 2 * math.pi)
        order = np.argsort(p)
        pp, vv = p[order], np.asarray(v)[order]
        return np.interp(ph, pp, vv, period=2 * math.pi)

    rms = lambda v: float(np.sqrt(np.mean(np.square(v))))  # noqa: E731
    du = rms(resample(t_a, ua) - resample(t_b, ub)) / max(rms(resample(t_a, ua)), 1e-300)
    dw = rms(resample(t_a, wa) - resample(t_b, wb)) / max(rms(resample(t_a, wa)), 1e-300)
    return max(du, dw)


@dataclass(frozen=True)
class FoilIdentification:
    """Result of :func:`identify_foil`.

    Attributes
    ----------
    run
        The foil's run from rest.
    limit_cycle
        Its fitted limit cycle (harmonics, SI).
    fit
        The identified surrogate (:class:`swimopt.identify.SurrogateFit`).
    sleigh
        The surrogate's simulation from rest under the same torque (a sleigh ``Trajectory``).
    foil_mean_speed, sleigh_mean_speed
        Mean speeds (18) on the converged orbits (m/s), averaged over the last period.
    orbit_mismatch
        RMS difference of the two limit cycles (last period of each) relative to the foil's.
    A, Omega
        The torque ``A cos(Omega t)`` (see :attr:`torque`).
    """

    run: FreeSwimRun
    limit_cycle: LimitCycle
    fit: SurrogateFit
    sleigh: Trajectory
    foil_mean_speed: float
    sleigh_mean_speed: float
    orbit_mismatch: float
    A: float
    Omega: float
    stats: dict = field(default_factory=dict)

    @property
    def speed_error(self) -> float:
        """``v_sleigh / v_foil - 1``."""
        return self.sleigh_mean_speed / self.foil_mean_speed - 1.0

    @property
    def params(self) -> SleighParams:
        """The surrogate's :class:`~swimopt.sleigh.SleighParams`."""
        assert self.fit.params is not None  # identify_foil raises otherwise
        return self.fit.params

    @property
    def torque(self) -> CosineTorque:
        """The identification's forcing."""
        return CosineTorque(A=self.A, Omega=self.Omega)

    def to_dict(self) -> dict:
        L = self.run.chord
        f = self.fit
        return {
            "A_N": self.A,
            "Omega_rad_s": self.Omega,
            "foil_mean_speed_m_s": self.foil_mean_speed,
            "foil_mean_speed_bl_per_s": self.foil_mean_speed / L,
            "sleigh_mean_speed_m_s": self.sleigh_mean_speed,
            "sleigh_mean_speed_bl_per_s": self.sleigh_mean_speed / L,
            "speed_error": self.speed_error,
            "orbit_mismatch": self.orbit_mismatch,
            "harmonics": {
                "u_c": self.limit_cycle.u_c,
                "A_x": self.limit_cycle.A_x,
                "B_x": self.limit_cycle.B_x,
                "A_w": self.limit_cycle.A_w,
                "B_w": self.limit_cycle.B_w,
            },
            "surrogate": {
                "m": f.m,
                "b": f.b,
                "c": f.c,
                "alpha": f.alpha,
                "I": f.I,
                "status": f.status,
                "relative_residual": f.relative_residual,
                "slip_A_y": f.slip.A_y,
                "slip_B_y": f.slip.B_y,
            },
            "fit_drift": self.limit_cycle.stats.get("drift"),
            "fit_residual": self.limit_cycle.stats.get("fit_residual"),
            "foil_orbit_repeatability": self.run.orbit_repeatability(),
            "stats": self.stats,
        }

    def plot(self, ax=None) -> Figure:
        """Fig. 12: (a) transients, (b) limit cycles, (c) mean speeds; returns the figure."""
        import matplotlib.pyplot as plt

        if ax is not None:
            raise InvalidParameterError("ax", ax, "None (the figure has three panels)")
        L = self.run.chord
        fig, axs = plt.subplots(1, 3, figsize=(13, 4))
        r, s = self.run, self.sleigh
        axs[0].plot(r.u_x / L, np.degrees(r.omega), "b-", lw=0.7, label="foil")
        ks = s.t <= r.t[-1] + 1e-9
        axs[0].plot(s.u_x[ks] / L, np.degrees(s.omega[ks]), "r--", lw=0.7, label="surrogate sleigh")
        axs[0].set_title(f"(a) from rest, first {r.t[-1]:.0f} s")
        N = r.steps_per_period
        axs[1].plot(r.u_x[-N - 1 :] / L, np.degrees(r.omega[-N - 1 :]), "b-", label="foil")
        lp = s.last_period()
        axs[1].plot(
            np.append(lp["u_x"], lp["u_x"][0]) / L,
            np.degrees(np.append(lp["omega"], lp["omega"][0])),
            "r--",
            label="sleigh",
        )
        axs[1].set_title("(b) limit cycles")
        for a in axs[:2]:
            a.set_xlabel("u_x [BL/s]")
            a.set_ylabel("omega [deg/s]")
            a.legend(fontsize=8)
        pa = r.period_averages()
        ps = s.period_averages()
        axs[2].plot(pa.t_end, pa.mean_speed / r.chord, "b--o", ms=3, label="foil")
        keep = ps.t_end <= r.t[-1] + 1e-9
        axs[2].plot(ps.t_end[keep], ps.mean_speed[keep] / L, "r-", label="sleigh")
        axs[2].set_xlabel("t [s]")
        axs[2].set_ylabel("mean speed (18) [BL/s]")
        axs[2].set_title(f"(c) difference {100 * self.speed_error:+.2f}%")
        axs[2].legend(fontsize=8)
        fig.tight_layout()
        return fig

    def save(self, directory: str | Path) -> Path:

        d = Path(directory)
        make_folder("directory", directory)
        self.run.save(d, "foil_run")
        self.sleigh.save(d, "surrogate_sleigh")
        write_json(d / "identification.json", self.to_dict(), default=float)
        return d


@dataclass(frozen=True, kw_only=True)
class IdentifyFoilSettings(FoilRunSettings):
    """The options of :func:`identify_foil` (kind ``foil_identify``): the foil's run from rest
    and its fit (:class:`~swimopt.foil.free_swimming.FoilRunSettings`: ``periods``,
    ``fit_periods``, ``harmonics``, the free-swimming options) and

    Parameters
    ----------
    slip_model
        The constraint of the surrogate: ``"trailing_edge"`` (default: the affine constraint
        (12) with the fitted ``Omega`` harmonics of the trailing edge's transverse velocity,
        the sleigh of Sect. 2 with periodic slip; the foil's knife edge is its trailing edge,
        which moves sideways with the fluid there, Sect. 4) or ``"none"`` (the homogeneous
        sleigh the paper uses for the foil, Sect. 5).
    weights
        Row weights of (39): ``"speed"`` (default: the ``2 Omega`` rows (15b)-(15c) weighted
        1e-3, so that the mean (15a) and the rotational rows (15d)-(15e) are fitted first and
        ``m`` by the ``2 Omega`` rows alone: the foil's ``2 Omega`` response of ``u_x`` lags
        ``omega^2`` by more than the 90 degrees a first-order sleigh can produce, so those rows
        cannot be met and would otherwise bend the mean speed), ``"paper"`` or ``"unit"``.
    sleigh_periods
        Periods of the surrogate's simulation from rest, >= 2; ``None``: ``max(periods,
        200)`` (it must reach its own limit cycle, which can take longer than the foil's).
    """

    slip_model: str = "trailing_edge"
    weights: str = "speed"
    sleigh_periods: int | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.slip_model not in SLIP_MODELS:
            raise InvalidParameterError("slip_model", self.slip_model, f"one of {SLIP_MODELS}")
        if self.weights not in WEIGHTS:
            raise InvalidParameterError("weights", self.weights, "'speed', 'paper' or 'unit'")
        if self.sleigh_periods is not None:
            n = check_int("sleigh_periods", self.sleigh_periods, low=2)
            object.__setattr__(self, "sleigh_periods", n)

    @property
    def surrogate_periods(self) -> int:
        """Periods of the surrogate's simulation (``sleigh_periods`` or its default)."""
        return max(self.periods, 200) if self.sleigh_periods is None else self.sleigh_periods


def identify_foil(
    swimmer: FreeSwimmer,
    torque: CosineTorque,
    settings: IdentifyFoilSettings | None = None,
    *,
    run: FreeSwimRun | None = None,
    store: CheckpointStore | None = None,
    resume: bool = False,
    progress: bool = False,
    **shorthand: Any,
) -> FoilIdentification:
    """Foil from rest -> fitted limit cycle -> surrogate sleigh (39) -> sleigh from rest.

    Parameters
    ----------
    swimmer
        The free swimmer.
    torque
        The forcing ``A cos(Omega t)`` (N m per metre of span, rad/s).
    settings
        :class:`IdentifyFoilSettings` (or keywords of its fields: ``periods=16``).
    run
        A finished foil run to reuse (then the foil is not simulated).
    store, resume, progress
        The foil run's checkpoints, as in :func:`~swimopt.foil.free_swimming.simulate_free`.

    Raises
    ------
    InvalidParameterError
        For a bad argument (named).
    ConvergenceError
        When (39) finds no identifiable surrogate (``status`` is the fit's: ``"degenerate"``,
        ``"unidentifiable"``).
    """
    from .identify import fit_limit_cycle, identify_surrogate
    from .sleigh import simulate

    s = resolve_settings(IdentifyFoilSettings, settings, shorthand, caller="identify_foil")
    if not isinstance(torque, CosineTorque):
        raise InvalidParameterError("torque", torque, "a swimopt CosineTorque")
    A, Omega = torque.A, torque.Omega
    if run is None:
        run = swim_from_rest(swimmer, torque, s, store=store, resume=resume, progress=progress)
    elif not isinstance(run, FreeSwimRun):
        raise InvalidParameterError("run", run, "None or a FreeSwimRun")
    lc = fit_limit_cycle(
        run.t,
        run.u_x,
        run.omega,
        Omega,
        harmonics=s.harmonics,
        periods=s.fit_periods,
        A=A,
        u_y=run.te_body_vy,
        drift_tol=0.05,
    )
    fit = identify_surrogate(lc, weights=_row_weights(s), use_slip=s.slip_model == "trailing_edge")
    if fit.params is None:
        raise ConvergenceError(
            "the QP (39) found no surrogate sleigh for the foil's limit cycle",
            status=fit.status,
            hint="run the foil longer (periods) so that its limit cycle settles, fit more "
            "periods, or try slip_model='none' or other weights",
        )
    n_s = s.surrogate_periods
    tr = simulate(fit.params, torque, n_s * torque.period, slip=fit.slip, points_per_period=64)
    N = run.steps_per_period
    lp = tr.last_period()
    mis = _orbit_mismatch(
        (run.t[-N:], run.u_x[-N:], run.omega[-N:]), (lp["t"], lp["u_x"], lp["omega"]), Omega
    )
    return FoilIdentification(
        run=run,
        limit_cycle=lc,
        fit=fit,
        sleigh=tr,
        foil_mean_speed=run.mean_speed(1),
        sleigh_mean_speed=tr.mean_speed(1),
        orbit_mismatch=mis,
        A=A,
        Omega=Omega,
        stats={
            "foil_periods": run.n_periods,
            "sleigh_periods": n_s,
            "harmonics": s.harmonics,
            "fit_periods": s.fit_periods,
            "slip_model": s.slip_model,
            "weights": s.weights,
            "foil_wall_time_s": run.stats.get("wall_time_s"),
        },
    )


def _row_weights(s: IdentifyFoilSettings) -> np.ndarray | str:
    """The row weights of (39), or the name of a scaling (see ``IdentifyFoilSettings``)."""
    if s.weights != "speed":
        return s.weights
    w = np.ones(4 * s.harmonics + 1)
    w[1 : 2 * s.harmonics + 1] = 1e-3
    return w


# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FoilTurn:
    """Result of :func:`turn_foil`.

    Attributes
    ----------
    controller
        The torque law (applied to both).
    schedule
        The reference heading.
    v_ref
        Target mean speed (m/s).
    foil, sleigh
        The foil's run and the surrogate's trajectory under the same law.
    method
        ``"integral"``, ``"mpc"`` or ``"rti"`` (the real-time iteration MPC).
    gain
        Where ``K_I`` of the integral law came from: ``"surrogate"`` (the paper's method, the
        averaged heading model of the surrogate) or ``"steering"`` (the foil's identified
        steering response, :mod:`swimopt.steering`); ``None`` for MPC.
    """

    controller: IntegralHeading | TorqueLimit | MPCController | RealTimeMPC
    schedule: HeadingSchedule
    v_ref: float
    foil: FreeSwimRun
    sleigh: Trajectory
    method: str
    gain: str | None = None
    stats: dict = field(default_factory=dict)

    @property
    def label(self) -> str:
        """``"mpc"``, ``"rti"``, ``"integral_surrogate"`` or ``"integral_steering"`` (file
        names)."""
        return self.method if self.gain is None else f"{self.method}_{self.gain}"

    def averages(self) -> dict[str, dict[str, np.ndarray]]:
        """Per-period mean heading (rad) and mean speed (m/s) of foil and sleigh."""
        pf = self.foil.period_averages()
        ps = self.sleigh.period_averages()
        return {
            "foil": {"t": pf.t_end, "heading": pf.mean_heading, "speed": pf.mean_speed},
            "sleigh": {"t": ps.t_end, "heading": ps.mean_heading, "speed": ps.mean_speed},
        }

    def metrics(self) -> dict:
        """Final mean headings and speeds, and their errors (the acceptance figures)."""
        av = self.averages()
        target = float(self.schedule.final)
        hf, hs = float(av["foil"]["heading"][-1]), float(av["sleigh"]["heading"][-1])
        vf, vs = float(av["foil"]["speed"][-1]), float(av["sleigh"]["speed"][-1])
        t_turn = self.schedule.times[-1]
        after = av["foil"]["t"] > t_turn + 0.5 * (av["foil"]["t"][-1] - t_turn)
        return {
            "target_heading_deg": math.degrees(target),
            "foil_heading_deg": math.degrees(hf),
            "sleigh_heading_deg": math.degrees(hs),
            "foil_minus_sleigh_heading_deg": math.degrees(hf - hs),
            "foil_minus_target_heading_deg": math.degrees(hf - target),
            "v_ref_m_s": self.v_ref,
            "v_ref_bl_per_s": self.v_ref / self.foil.chord,
            "foil_speed_m_s": vf,
            "sleigh_speed_m_s": vs,
            "foil_speed_error": vf / self.v_ref - 1.0,
            "sleigh_speed_error": vs / self.v_ref - 1.0,
            "foil_speed_error_after_turn_max": float(
                np.max(np.abs(av["foil"]["speed"][after] / self.v_ref - 1.0))
            )
            if after.any()
            else math.nan,
        }

    def to_dict(self) -> dict:
        return {
            "method": self.method,
            "gain": self.gain,
            "schedule": self.schedule.to_dict(),
            "controller": repr(self.controller),
            **self.metrics(),
            "stats": self.stats,
        }

    def plot(self, ax=None) -> Figure:
        """Fig. 13: (a) mean heading, (b) mean speed, (c) velocity portrait; the figure."""
        import matplotlib.pyplot as plt

        if ax is not None:
            raise InvalidParameterError("ax", ax, "None (the figure has three panels)")
        L = self.foil.chord
        av = self.averages()
        fig, axs = plt.subplots(1, 3, figsize=(13, 4))
        axs[0].plot(av["foil"]["t"], np.degrees(av["foil"]["heading"]), "b-", label="foil")
        axs[0].plot(av["sleigh"]["t"], np.degrees(av["sleigh"]["heading"]), "r--", label="sleigh")
        ts = np.linspace(0, self.foil.t[-1], 400)
        axs[0].plot(ts, np.degrees(self.schedule(ts)), "k:", lw=0.8, label="reference")
        axs[0].set_ylabel("mean heading [deg]")
        axs[1].plot(av["foil"]["t"], av["foil"]["speed"] / L, "b-", label="foil")
        axs[1].plot(av["sleigh"]["t"], av["sleigh"]["speed"] / L, "r--", label="sleigh")
        axs[1].axhline(self.v_ref / L, color="k", ls=":", lw=0.8, label="target")
        axs[1].set_ylabel("mean speed [BL/s]")
        for a in axs[:2]:
            a.set_xlabel("t [s]")
            a.legend(fontsize=8)
        axs[2].plot(
            self.sleigh.u_x / L, np.degrees(self.sleigh.omega), "r-", lw=0.5, label="sleigh"
        )
        axs[2].plot(
            self.foil.u_x / L, np.degrees(self.foil.omega), "b-", lw=0.5, alpha=0.6, label="foil"
        )
        axs[2].set_xlabel("u_x [BL/s]")
        axs[2].set_ylabel("omega [deg/s]")
        axs[2].legend(fontsize=8)
        how = {"surrogate": "K_I from the surrogate", "steering": "K_I from the foil's steering"}
        what = how.get(self.gain or "", "real-time MPC" if self.method == "rti" else "MPC")
        fig.suptitle(f"90 degree turn ({self.method}, {what})")
        fig.tight_layout()
        return fig

    def save(self, directory: str | Path) -> Path:

        d = Path(directory)
        make_folder("directory", directory)
        self.foil.save(d, f"turn_foil_{self.label}")
        self.sleigh.save(d, f"turn_sleigh_{self.label}")
        write_json(d / f"turn_{self.label}.json", self.to_dict(), default=float)
        return d


@dataclass(frozen=True, kw_only=True)
class TrackingSettings:
    """The options of :func:`tracking_limit_cycle`: the fixed-point iteration on the torque
    amplitude when the slip scales with it.

    Parameters
    ----------
    max_iterations
        Fixed-point iterations on ``A``, >= 1.
    rtol
        Relative change of ``A`` (dimensionless) at which the iteration stops, in (0, 1e-2].
    """

    max_iterations: int = 50
    rtol: float = 1e-10

    def __post_init__(self) -> None:
        n = check_int("max_iterations", self.max_iterations, low=1)
        object.__setattr__(self, "max_iterations", n)
        tol = check_real("rtol", self.rtol, low=0.0, high=1e-2, low_open=True)
        object.__setattr__(self, "rtol", tol)


def tracking_limit_cycle(
    surrogate: SleighParams,
    v_ref: float,
    Omega: float,
    settings: TrackingSettings | None = None,
    *,
    slip: Slip | None = None,
    slip_reference_A: float | None = None,
    **shorthand: Any,
) -> tuple[LimitCycle, Slip | None, int]:
    """The surrogate's speed-tracking limit cycle of a turn, and the slip it was solved with.

    With ``slip_reference_A`` the slip is taken as proportional to the torque amplitude (the
    trailing edge's transverse velocity is proportional to omega, which is to the torque), and
    :func:`~swimopt.periodic.tracking.amplitude_for_speed` is iterated on ``A`` with the slip
    scaled accordingly: a surrogate whose slip is fixed at its identified value under-predicts
    how the foil's speed grows with ``A``.

    Parameters
    ----------
    surrogate
        The surrogate sleigh.
    v_ref
        Target mean speed (18) (m/s), > 0.
    Omega
        Forcing frequency (rad/s), > 0.
    settings
        :class:`TrackingSettings` (or keywords of its fields).
    slip, slip_reference_A
        The surrogate's slip or None, and the torque amplitude (N m per metre of span) at which
        it was identified (None: the slip held fixed).

    Returns
    -------
    (limit_cycle, slip, iterations)
        ``limit_cycle.torque.A`` is the amplitude of the maneuver.
    """
    from .periodic.tracking import amplitude_for_speed

    s = resolve_settings(TrackingSettings, settings, shorthand, caller="tracking_limit_cycle")
    if not isinstance(surrogate, SleighParams):
        raise InvalidParameterError("surrogate", surrogate, "a swimopt SleighParams")
    v_ref = check_positive("v_ref", v_ref)
    Omega = check_positive("Omega", Omega)
    if slip is not None and not isinstance(slip, Slip):
        raise InvalidParameterError("slip", slip, "None or a swimopt Slip")
    if slip is None or slip_reference_A is None:
        return amplitude_for_speed(surrogate, v_ref, Omega=Omega, slip=slip), slip, 0
    A_ref = check_positive("slip_reference_A", slip_reference_A)
    A_k = A_ref
    for it in range(1, s.max_iterations + 1):
        sk = Slip(A_y=slip.A_y * A_k / A_ref, B_y=slip.B_y * A_k / A_ref)
        lc = amplitude_for_speed(surrogate, v_ref, Omega=Omega, slip=sk)
        assert lc.torque is not None  # amplitude_for_speed returns the cycle of its torque
        A_new = float(lc.torque.A)
        if abs(A_new - A_k) <= s.rtol * A_k:
            return lc, sk, it
        A_k = A_new
    raise ConvergenceError(
        "speed tracking with the slip scaled by the amplitude",
        status=f"no fixed point of A after {s.max_iterations} iterations (last A = {A_k:.6g})",
        hint="use slip_reference_A=None (a slip fixed at its identified value)",
    )


METHODS = ("integral", "mpc", "rti")
CRITERIA = ("settling", "phase_margin")


@dataclass(frozen=True, kw_only=True)
class FoilTurnSettings(FreeSwimSettings):
    """The options of :func:`turn_foil` (a problem file's ``[turn]`` table): the foil run's
    (:class:`~swimopt.foil.free_swimming.FreeSwimSettings`: ``steps_per_period``,
    ``checkpoint_every``, the coupling) and

    Parameters
    ----------
    t_turn, t_final
        Time of the heading step (s) and end of the maneuver (s), ``0 < t_turn < t_final``
        (default the paper's timeline, Fig. 13: 50 of 70 s).
    turn_deg
        The heading step (deg), in [-180, 180].
    method
        ``"integral"`` (speed tracking + the integral law (19)-(20)), ``"mpc"`` (the full
        NMPC) or ``"rti"``: :class:`~swimopt.controllers.realtime.RealTimeMPC` on the
        surrogate, by default with ``qp_solver="qrqp"``, the QP solver of its C export.
    gain
        The integral law's ``K_I``: ``"surrogate"`` (the paper's method as printed:
        :func:`~swimopt.controllers.design.integral_gain` on the surrogate's averaged heading
        model), ``"steering"`` (the same design on the foil's identified steering response,
        :func:`swimopt.steering.steering_integral_gain`) or ``"robust"`` (one ``K_I`` with the
        shortest worst-case settling over the foil's response and the surrogate,
        :func:`swimopt.robust_gain.robust_integral_gain`).
    samples_per_period
        Feedback samples per period, a divisor of ``steps_per_period``; ``None``: 16 for the
        integral law and the real-time MPC, 8 for the NMPC.
    criterion, phase_margin
        The choice of ``K_I`` (:func:`~swimopt.controllers.design.integral_gain`; with
        ``gain="steering"`` of :func:`~swimopt.steering.steering_integral_gain`):
        ``"settling"`` or ``"phase_margin"`` with ``phase_margin`` degrees, in [20, 85];
        ``None``: the design's default (refused with ``gain="robust"``, which has its own
        minimax criterion).
    tau_max
        The MPCs' torque limit (N m per metre of span), > 0; ``None``: the controller's.
    design_options
        Further keywords of :func:`~swimopt.controllers.design.design_turn` or, for
        ``"rti"``, of :class:`~swimopt.controllers.realtime.RealTimeMPC` (``compiled``,
        ``preparation_iterations``, ...).
    """

    t_turn: float = 50.0
    t_final: float = 70.0
    turn_deg: float = 90.0
    method: str = "integral"
    gain: str = "surrogate"
    samples_per_period: int | None = None
    criterion: str | None = None
    phase_margin: float | None = None
    tau_max: float | None = None
    design_options: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        super().__post_init__()
        _set = partial(object.__setattr__, self)
        tf = check_positive("t_final", self.t_final)
        _set("t_final", tf)
        _set(
            "t_turn",
            check_real("t_turn", self.t_turn, low=0.0, high=tf, low_open=True, high_open=True),
        )
        _set("turn_deg", check_real("turn_deg", self.turn_deg, low=-180.0, high=180.0))
        if self.method not in METHODS:
            raise InvalidParameterError("method", self.method, "'integral', 'mpc' or 'rti'")
        if self.gain not in GAINS:
            raise InvalidParameterError("gain", self.gain, f"one of {GAINS}")
        if self.samples_per_period is not None:
            n = check_int("samples_per_period", self.samples_per_period, low=1)
            if self.steps_per_period % n:
                raise InvalidParameterError(
                    "samples_per_period",
                    n,
                    f"a divisor of steps_per_period={self.steps_per_period}",
                )
            _set("samples_per_period", n)
        if self.criterion is not None and self.criterion not in CRITERIA:
            raise InvalidParameterError("criterion", self.criterion, "'settling' or 'phase_margin'")
        if self.phase_margin is not None:
            pm = check_real("phase_margin", self.phase_margin, low=20.0, high=85.0)
            _set("phase_margin", pm)
        if self.tau_max is not None:
            _set("tau_max", check_positive("tau_max", self.tau_max))
        if not isinstance(self.design_options, Mapping):
            raise InvalidParameterError(
                "design_options", self.design_options, "a table of keywords"
            )
        _set("design_options", dict(self.design_options))

    @property
    def samples(self) -> int:
        """Feedback samples per period (``samples_per_period`` or the method's default)."""
        if self.samples_per_period is not None:
            return self.samples_per_period
        # the MPCs hold their torque over a sample: at 8 per period that staircase drove the
        # foil (not the surrogate) 25% fast and +-5 deg off the heading under the RTI (Fig. 13
        # quick timeline, 48 panels); at 16 within 0.5% and 0.2 deg
        return 8 if self.method == "mpc" else 16

    def design_keywords(self) -> dict[str, Any]:
        """The keywords of the controller's design: ``criterion``, ``phase_margin``,
        ``tau_max`` where set, and ``design_options``."""
        named = {
            "criterion": self.criterion,
            "phase_margin": self.phase_margin,
            "tau_max": self.tau_max,
        }
        return {**{k: v for k, v in named.items() if v is not None}, **self.design_options}


def _check_turn_gain(s: FoilTurnSettings, steering: SteeringResponse | None) -> None:
    """``turn_foil``'s choice of ``K_I`` and what it needs."""
    gain, method = s.gain, s.method
    if gain in ("steering", "robust"):
        if method != "integral":
            raise InvalidParameterError("gain", gain, f"'surrogate' for method={method!r}")
        if not isinstance(steering, SteeringResponse):
            raise InvalidParameterError("steering", steering, "a SteeringResponse")
        allowed = {"criterion", "phase_margin"} if gain == "steering" else set()
        extra = sorted(set(s.design_keywords()) - allowed)
        if extra:
            raise InvalidParameterError(
                "design_options", extra, ", ".join(sorted(allowed)) or "none"
            )
    elif steering is not None:
        raise InvalidParameterError("steering", steering, "None unless gain='steering'/'robust'")


def _identified_gain(
    s: FoilTurnSettings,
    steering: SteeringResponse,
    lc: LimitCycle,
    *,
    surrogate: SleighParams,
    slip: Slip | None,
) -> IntegralGainDesign | RobustGainDesign:
    """``K_I`` on the foil's identified steering response: alone (``"steering"``) or with the
    surrogate simulated directly, the shortest worst-case settling (``"robust"``)."""
    if s.gain == "robust":
        return robust_integral_gain(
            lc,
            [steering],
            surrogate=surrogate,
            slip=slip,
            names=("foil", "surrogate"),
            samples_per_period=s.samples,
            step_deg=abs(s.turn_deg),
            horizon=s.t_final - s.t_turn,
        )
    return steering_integral_gain(steering, lc, samples_per_period=s.samples, **s.design_keywords())


def _turn_controller(
    s: FoilTurnSettings,
    surrogate: SleighParams,
    lc: LimitCycle,
    *,
    v_ref: float,
    Omega: float,
    slip: Slip | None,
    steering: SteeringResponse | None,
) -> tuple[Any, IntegralGainDesign | RobustGainDesign | None, HeadingSchedule]:
    """The torque law of the turn (and its ``K_I`` design, None for the MPCs)."""
    from .controllers import HeadingSchedule, IntegralHeading
    from .controllers.design import design_turn

    assert lc.torque is not None  # amplitude_for_speed's cycle, with its torque
    schedule = HeadingSchedule.from_degrees([(0.0, 0.0), (s.t_turn, s.turn_deg)])
    if s.method == "rti":
        from .controllers.realtime import RealTimeMPC

        kw: dict[str, Any] = {"qp_solver": "qrqp", **s.design_keywords()}
        rti = RealTimeMPC(
            surrogate,
            lc.torque,
            v_ref=v_ref,
            schedule=schedule,
            slip=slip,
            samples_per_period=s.samples,
            **kw,
        )
        return rti, None, schedule
    if s.gain == "surrogate":
        turn = design_turn(
            surrogate,
            v_ref,
            schedule,
            Omega=Omega,
            method=s.method,
            slip=slip,
            samples_per_period=s.samples,
            **s.design_keywords(),
        )
        return turn.controller, turn.gain, schedule
    # K_I from the foil's identified response (and, robust, the surrogate's simulation)
    assert steering is not None
    design = _identified_gain(s, steering, lc, surrogate=surrogate, slip=slip)
    ctrl = IntegralHeading(
        lc.torque, K_I=design.K_I, schedule=schedule, samples_per_period=s.samples
    )
    return ctrl, design, schedule


def turn_foil(
    swimmer: FreeSwimmer,
    surrogate: SleighParams,
    v_ref: float,
    settings: FoilTurnSettings | None = None,
    *,
    Omega: float,
    slip: Slip | None = None,
    slip_reference_A: float | None = None,
    steering: SteeringResponse | None = None,
    store: CheckpointStore | None = None,
    resume: bool = False,
    progress: bool = False,
    **shorthand: Any,
) -> FoilTurn:
    """Design a turn and apply the same torque law to the surrogate sleigh and the foil (Fig. 13).

    Parameters
    ----------
    swimmer
        The free swimmer.
    surrogate
        The surrogate :class:`~swimopt.sleigh.SleighParams` (e.g. ``identify_foil(...).params``).
    v_ref
        Target mean speed (m/s).
    settings
        :class:`FoilTurnSettings`. Its fields may also be given as keywords (``t_turn=10.0``);
        other keywords join its ``design_options``.
    Omega
        Forcing frequency (rad/s).
    slip, slip_reference_A
        The surrogate's slip (e.g. ``identify_foil(...).fit.slip``) or ``None``, and the torque
        amplitude at which it was identified (see :func:`tracking_limit_cycle`).
    steering
        The foil's :class:`~swimopt.steering.SteeringResponse` (required for
        ``gain="steering"`` and ``"robust"``), best identified at the maneuver's amplitude
        (``tracking_limit_cycle(...)[0].torque.A``).
    store, resume, progress
        The foil run's checkpoints, as in :func:`~swimopt.foil.free_swimming.simulate_free`.
    """
    from .sleigh import simulate

    names = set(settings_fields(FoilTurnSettings))
    extra = {k: v for k, v in shorthand.items() if k not in names}
    given = {k: v for k, v in shorthand.items() if k in names}
    if extra:  # a design keyword of the controller (e.g. compiled=True)
        base = settings.design_options if isinstance(settings, FoilTurnSettings) else {}
        given["design_options"] = {**base, **given.get("design_options", {}), **extra}
    s = resolve_settings(FoilTurnSettings, settings, given, caller="turn_foil")
    if not isinstance(surrogate, SleighParams):
        raise InvalidParameterError("surrogate", surrogate, "a swimopt SleighParams")
    v_ref = check_positive("v_ref", v_ref)
    _check_turn_gain(s, steering)
    lc, slip, slip_iterations = tracking_limit_cycle(
        surrogate, v_ref, Omega, slip=slip, slip_reference_A=slip_reference_A
    )
    assert lc.torque is not None  # amplitude_for_speed's cycle, with its torque
    ctrl, design, schedule = _turn_controller(
        s, surrogate, lc, v_ref=v_ref, Omega=Omega, slip=slip, steering=steering
    )
    tr = simulate(surrogate, ctrl, s.t_final, slip=slip, points_per_period=max(64, s.samples))
    run = simulate_free(
        swimmer, ctrl, s.t_final, s.free_swim(), store=store, resume=resume, progress=progress
    )
    stats = {
        "A": float(lc.torque.A),
        "samples_per_period": s.samples,
        "slip_A_y": None if slip is None else slip.A_y,
        "slip_B_y": None if slip is None else slip.B_y,
        "slip_iterations": slip_iterations,
        "K_I": None if design is None else design.K_I,
        "design": None if design is None else design.to_dict(),
        "steering": None if steering is None else steering.to_dict(),
        "foil_wall_time_s": run.stats.get("wall_time_s"),
    }
    if s.method == "rti":  # the foil run's QP timings, failures and peak torque
        stats["rti"] = ctrl.stats.summary()
    return FoilTurn(
        controller=ctrl,
        schedule=schedule,
        v_ref=v_ref,
        foil=run,
        sleigh=tr,
        method=s.method,
        gain=s.gain if s.method == "integral" else None,
        stats=stats,
    )


# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class FoilPipelineSettings:
    """The foil pipeline's own options (kind ``foil_pipeline``: foil -> surrogate ->
    controller -> foil, Sects. 5-6); the identification and the turn have theirs
    (:class:`IdentifyFoilSettings`, :class:`FoilTurnSettings`, the ``[identify]`` and
    ``[turn]`` tables), and :func:`pipeline_turns` makes the turn's cases from them.

    Parameters
    ----------
    v_ref_bl
        Target mean speed (body lengths per second), > 0.
    steering_gain
        The second integral-law case: ``"robust"`` (default: one ``K_I`` with the shortest
        worst-case settling time over the foil's identified response and the surrogate) or
        ``"steering"`` (``K_I`` on the foil's response alone, chosen by
        ``steering_criterion``, ``steering_phase_margin``).
    steering_criterion, steering_phase_margin
        The choice of ``K_I`` for ``steering_gain = "steering"`` (as
        :attr:`FoilTurnSettings.criterion`, ``phase_margin``; the margin in [20, 85] deg).
    mpc
        Also run the MPC alternative (slow).
    rti
        Also run the real-time iteration MPC (one QP per sample, the QP solver of its C
        export) on the surrogate, under the MPC's torque limit.
    rti_c
        With ``rti``: export it to C, build it with ``cc`` and drive it through ctypes with the
        measured states of the foil run (the largest torque difference is reported).
    mpc_tau_max_factor
        The MPCs' torque limit as a multiple (> 1) of the forcing amplitude ``A`` (unbounded,
        the MPC's plan for the surrogate drives the foil to bang-bang torques far beyond ``A``).

    The steering experiment itself (offset, window, slow mode) is the pipeline file's
    ``[steering]`` table (:class:`swimopt.steering.SteeringSettings`).
    """

    v_ref_bl: float = 0.385
    steering_gain: str = "robust"
    steering_criterion: str = "settling"
    steering_phase_margin: float = 60.0
    mpc: bool = False
    rti: bool = False
    rti_c: bool = False
    mpc_tau_max_factor: float = 1.25

    def __post_init__(self) -> None:
        _set = partial(object.__setattr__, self)
        _set("v_ref_bl", check_positive("v_ref_bl", self.v_ref_bl))
        if self.steering_gain not in ("robust", "steering"):
            raise InvalidParameterError(
                "steering_gain", self.steering_gain, "'robust' or 'steering'"
            )
        if self.steering_criterion not in CRITERIA:
            raise InvalidParameterError(
                "steering_criterion", self.steering_criterion, "'settling' or 'phase_margin'"
            )
        pm = check_real("steering_phase_margin", self.steering_phase_margin, low=20.0, high=85.0)
        _set("steering_phase_margin", pm)
        for name in ("mpc", "rti", "rti_c"):
            check_bool(name, getattr(self, name))
        if self.rti_c and not self.rti:
            raise InvalidParameterError("rti_c", self.rti_c, "false unless rti = true")
        factor = check_real("mpc_tau_max_factor", self.mpc_tau_max_factor, low=1.0, low_open=True)
        _set("mpc_tau_max_factor", factor)


def pipeline_turns(
    turn: FoilTurnSettings, pipeline: FoilPipelineSettings, *, A: float
) -> dict[str, FoilTurnSettings]:
    """The turns of the foil pipeline, by label: the integral law with ``K_I`` on the
    surrogate (``turn``'s criterion), with the foil's ``steering_gain`` and, as
    ``pipeline`` asks, the NMPC and the real-time MPC under ``mpc_tau_max_factor * A``
    (``A``: the forcing amplitude, N m per metre of span)."""
    A = check_positive("A", A)
    integral = replace(turn, method="integral", gain="surrogate")
    cases = {"integral_surrogate": integral}
    if pipeline.steering_gain == "robust":  # chosen by its own minimax criterion
        cases["integral_robust"] = replace(
            integral, gain="robust", criterion=None, phase_margin=None
        )
    else:
        cases["integral_steering"] = replace(
            integral,
            gain="steering",
            criterion=pipeline.steering_criterion,
            phase_margin=pipeline.steering_phase_margin,
        )
    tau_max = pipeline.mpc_tau_max_factor * A
    mpc = replace(turn, gain="surrogate", criterion=None, phase_margin=None, tau_max=tau_max)
    if pipeline.mpc:  # the NMPC's own sampling (see FoilTurnSettings.samples)
        cases["mpc"] = replace(mpc, method="mpc", samples_per_period=None)
    if pipeline.rti:  # the integral law's sampling
        cases["rti"] = replace(mpc, method="rti")
    return cases
