"""Controller design: the integral gain of eq. (19) from the averaged heading dynamics,
and :func:`design_turn`, which returns a ready controller for a turning maneuver.

The averaged heading model
--------------------------
On the straight limit cycle the heading oscillates about a constant mean. A small
torque bias ``tau_0`` turns the mean heading: averaging eq. (8) over a period,

    alpha d(omega_bar)/dt = tau_0 - D omega_bar,        d(theta_bar)/dt = omega_bar,

with the damping ``D = m b u_c + m b^2 (c/m) |W|^2 / (Omega^2 + (c/m)^2)``. The first
term is the obvious mean of ``m b omega u_x``; the second is its correlation part: a
slow ``omega_bar`` perturbs ``u_x`` through ``b omega^2`` in (7), ``delta u_x' = 2 b
omega_lc omega_bar - (c/m) delta u_x``, and that perturbation beats with the limit
cycle's own ``omega_lc = A_w sin + B_w cos`` (``|W|^2 = A_w^2 + B_w^2``). For the Fig. 3
sleigh the correlation adds 37% to ``D``; without it the model over-predicts the
overshoot of the closed loop (16% vs the simulated 2.4% at ``K_I = 0.002``; with it
3.3%). The rotational lag ``alpha / D`` (about 7 time units there, more than a period)
matters as much as the window delay of (19), so it is kept.

The law (19) applied at ``N`` samples per period is the FIR filter ``tau_k = -K_I h
sum_trapezoid(e_{k-N..k})``, ``h = T/N``, held between samples; with the plant
discretized exactly (zero-order hold) the loop is an exact discrete-time LTI model
in python-control, whose margins, poles and step response choose ``K_I``.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._io import atomic_path, write_json
from .._settings import resolve_settings, settings_fields
from .._validation import check_int, check_positive, check_real, make_folder
from ..errors import InvalidParameterError
from ..metrics import settling_time
from ..periodic.limit_cycle import LimitCycle
from ..periodic.tracking import amplitude_for_speed
from ..sleigh.params import SleighParams, Slip, require
from ..torque import check_frequency
from .heading import HeadingSchedule, IntegralHeading
from .mpc import MPCController, MPCSettings, NMPCSettings, resolve_mpc_settings
from .saturation import TorqueLimit

if TYPE_CHECKING:  # annotations only: matplotlib is imported where a figure is drawn
    from matplotlib.figure import Figure

__all__ = [
    "IntegralGainDesign",
    "IntegralGainSettings",
    "TurnDesign",
    "TurnDesignSettings",
    "averaged_heading_damping",
    "averaged_heading_loop",
    "design_turn",
    "integral_gain",
    "predicted_step_response",
]

CRITERIA = ("phase_margin", "settling")
METHODS = ("integral", "mpc")
#: the fields of NMPCSettings that design_turn takes as keywords (tau_max and
#: samples_per_period are its own arguments)
MPC_OPTIONS = tuple(
    f for f in settings_fields(NMPCSettings) if f not in ("tau_max", "samples_per_period")
)


def averaged_heading_damping(limit_cycle) -> float:
    """``D`` of the averaged heading model (module docstring) [torque time]."""
    P = limit_cycle.params
    cm = P.c / P.m
    Om = limit_cycle.Omega
    W2 = float(np.sum(np.square(limit_cycle.A_w)) + np.sum(np.square(limit_cycle.B_w)))
    return P.m * P.b * limit_cycle.u_c + P.m * P.b**2 * cm * W2 / (Om**2 + cm**2)


def _model(limit_cycle, damping, inertia) -> tuple[float, float]:
    """``(D, alpha)`` of the averaged model: the sleigh's, or the given (identified) ones."""
    D = averaged_heading_damping(limit_cycle) if damping is None else damping
    alpha = limit_cycle.params.alpha if inertia is None else inertia
    return check_positive("damping", D), check_positive("inertia", alpha)


def averaged_heading_loop(
    limit_cycle,
    K_I: float,
    *,
    samples_per_period: int = 32,
    damping: float | None = None,
    inertia: float | None = None,
    slow_mode: tuple[float, float] | None = None,
):
    """The discrete open loop ``L(z) = C(z) G(z)`` of the law (19) on the averaged model.

    Returns ``(L, G)``: python-control transfer functions with ``dt = T/N``; ``G`` maps
    the held bias torque to the mean heading, ``C`` is the trapezoidal window of (19).
    ``damping`` and ``inertia`` replace the model's ``D`` and ``alpha`` (e.g. identified
    on the plant, :mod:`swimopt.steering`); default: the sleigh's. ``slow_mode = (r,
    tau_s)`` multiplies the plant by the lead ``(1 + r tau_s s) / (1 + tau_s s)``: an
    early turning-rate gain ``r`` times the steady ``1/D`` that relaxes to it on ``tau_s``
    (:attr:`swimopt.steering.SteeringResponse.slow_mode`).
    """
    import control

    N = check_int("samples_per_period", samples_per_period, low=4, high=512)
    K_I = check_real("K_I", K_I, low=0.0)
    D, alpha = _model(limit_cycle, damping, inertia)
    h = 2 * math.pi / limit_cycle.Omega / N
    Gc = control.tf([1.0], [alpha, D, 0.0])
    if slow_mode is not None:
        r = check_positive("slow_mode ratio", slow_mode[0])
        tau_s = check_positive("slow_mode time", slow_mode[1])
        Gc = Gc * control.tf([r * tau_s, 1.0], [tau_s, 1.0])
    G = control.c2d(Gc, h, method="zoh")
    fir = np.ones(N + 1)
    fir[0] = fir[-1] = 0.5
    C = control.tf(K_I * h * fir, np.r_[1.0, np.zeros(N)], h)
    return C * G, G


@dataclass(frozen=True)
class _Step:
    """The heading step a design is judged on: its size and the settling band [deg], and the
    horizon of the predicted response [time]."""

    step_deg: float
    band_deg: float
    t_end: float


def _analyse(
    limit_cycle: LimitCycle,
    K_I: float,
    N: int,
    step: _Step,
    *,
    margins: bool = True,
    response: bool = True,
    damping: float | None = None,
    inertia: float | None = None,
    slow_mode: tuple[float, float] | None = None,
) -> dict[str, Any]:
    """Margins and the predicted step response of the loop of gain ``K_I`` (``N`` samples
    per period) on the averaged model."""
    import control

    L, _ = averaged_heading_loop(
        limit_cycle,
        K_I,
        samples_per_period=N,
        damping=damping,
        inertia=inertia,
        slow_mode=slow_mode,
    )
    gm = pm = wcp = float("nan")
    if margins:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            gm, pm, _wcg, wcp = control.margin(L)
        if not response:
            return {"phase_margin_deg": float(pm)}
    cl = control.feedback(L, 1)
    rho = float(np.max(np.abs(control.poles(cl))))
    h = L.dt
    t = np.arange(0.0, step.t_end, h)
    if rho >= 1:
        y = np.full(t.size, np.nan)
    else:
        y = np.asarray(control.step_response(cl, t).outputs).ravel()
    # the normalized response from the step at t = 0 (its sample there is the value before
    # the step); an unstable loop's NaN response counts as outside: inf
    settle = float(settling_time(t, y, target=1.0, band=step.band_deg / step.step_deg, t_start=0.0))
    return {
        "gain_margin": float(gm),
        "phase_margin_deg": float(pm),
        "crossover": float(wcp),
        "spectral_radius": rho,
        "overshoot": float(max(0.0, np.max(y) - 1.0)) if rho < 1 else float("inf"),
        "settling_time": settle,
        "t": t,
        "y": y,
    }


def predicted_step_response(
    limit_cycle,
    K_I: float,
    *,
    samples_per_period: int = 32,
    step_deg: float = 90.0,
    band_deg: float = 2.0,
    t_end: float | None = None,
    damping: float | None = None,
    inertia: float | None = None,
    slow_mode: tuple[float, float] | None = None,
) -> dict:
    """The closed loop of the law (19) on the averaged heading model after a heading step.

    Parameters
    ----------
    limit_cycle, K_I, samples_per_period, damping, inertia, slow_mode
        As in :func:`averaged_heading_loop`.
    step_deg, band_deg
        The step and the settling band [deg], > 0.
    t_end
        Horizon of the response [time]; default ``40 T + 40 alpha/D``.

    Returns
    -------
    dict
        ``settling_time`` [time] (``inf`` when the loop is unstable or still outside the band
        at ``t_end``), ``overshoot`` (fraction of the step), ``spectral_radius``, and the
        normalized response ``t``, ``y``.
    """
    N = check_int("samples_per_period", samples_per_period, low=4, high=512)
    step_deg = check_positive("step_deg", step_deg)
    band_deg = check_positive("band_deg", band_deg)
    D, alpha = _model(limit_cycle, damping, inertia)
    if t_end is None:
        t_end = 40 * 2 * math.pi / limit_cycle.Omega + 40 * alpha / D
    t_end = check_positive("t_end", t_end)
    step = _Step(step_deg, band_deg, t_end)
    a = _analyse(
        limit_cycle, K_I, N, step, margins=False, damping=D, inertia=alpha, slow_mode=slow_mode
    )
    return {k: a[k] for k in ("settling_time", "overshoot", "spectral_radius", "t", "y")}


@dataclass(frozen=True)
class IntegralGainDesign:
    """The gain of the integral heading law (19) chosen on the averaged heading model.

    Attributes
    ----------
    K_I
        The gain [torque/(rad time)].
    criterion
        ``"phase_margin"`` (the gain that gives ``target_phase_margin_deg``) or
        ``"settling"`` (the gain with the shortest predicted settling time).
    phase_margin_deg, gain_margin, crossover
        Margins of the discrete loop [deg], [-], crossover frequency [rad/time].
    spectral_radius
        Largest closed-loop pole modulus (< 1: stable).
    time_constant
        ``-h / ln(spectral_radius)`` [time].
    predicted_overshoot
        Of the mean heading after a step (fraction of the step).
    predicted_settling_time
        Time after a step of ``step_deg`` until the mean heading stays within
        ``band_deg`` [time].
    damping, u_c, Omega, samples_per_period, step_deg, band_deg
        Model and design settings.
    t, response
        The predicted normalized step response.
    """

    K_I: float
    criterion: str
    target_phase_margin_deg: float | None
    phase_margin_deg: float
    gain_margin: float
    crossover: float
    spectral_radius: float
    time_constant: float
    predicted_overshoot: float
    predicted_settling_time: float
    damping: float
    u_c: float
    Omega: float
    samples_per_period: int
    step_deg: float
    band_deg: float
    t: np.ndarray = field(repr=False)
    response: np.ndarray = field(repr=False)

    def to_dict(self) -> dict:
        return {
            k: getattr(self, k)
            for k in (
                "K_I",
                "criterion",
                "target_phase_margin_deg",
                "phase_margin_deg",
                "gain_margin",
                "crossover",
                "spectral_radius",
                "time_constant",
                "predicted_overshoot",
                "predicted_settling_time",
                "damping",
                "u_c",
                "Omega",
                "samples_per_period",
                "step_deg",
                "band_deg",
            )
        }

    def plot(self, ax=None) -> Figure:
        """The predicted step response of the mean heading (averaged model)."""
        import matplotlib.pyplot as plt

        if ax is None:
            fig, ax = plt.subplots(figsize=(5, 4))
        else:
            fig = ax.figure
        ax.plot(self.t, self.step_deg * self.response, "k-", label="averaged model")
        for s in (1, -1):
            ax.axhline(self.step_deg + s * self.band_deg, color="0.6", ls=":", lw=0.8)
        ax.set_xlabel("time after the step")
        ax.set_ylabel("mean heading [deg]")
        ax.set_title(f"K_I = {self.K_I:.4g}, PM = {self.phase_margin_deg:.1f} deg")
        ax.legend(loc="best", fontsize=8)
        return fig

    def save(self, directory) -> Path:
        d = Path(directory)
        make_folder("directory", directory)
        write_json(d / "integral_gain.json", self.to_dict())
        with atomic_path(d / "integral_gain_step.csv") as tmp:
            np.savetxt(
                tmp,
                np.column_stack([self.t, self.response]),
                delimiter=",",
                header="t,normalized_mean_heading",
                comments="",
            )
        return d


def _fastest_settling(
    limit_cycle: LimitCycle, K_unit: float, N: int, step: _Step, model: dict[str, Any]
) -> float:
    """The gain of the shortest predicted settling time: a scan, then a finer one."""

    def settling(grid: np.ndarray) -> list[float]:
        return [
            _analyse(limit_cycle, k, N, step, margins=False, **model)["settling_time"] for k in grid
        ]

    grid = K_unit * np.logspace(-2, 1, 31)
    times = settling(grid)
    i = int(np.argmin(times))
    if not math.isfinite(times[i]):
        raise InvalidParameterError(
            "criterion", "settling", "'phase_margin' (no gain settles on this model)"
        )
    fine = np.geomspace(grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)], 21)
    return float(fine[int(np.argmin(settling(fine)))])


@dataclass(frozen=True, kw_only=True)
class IntegralGainSettings:
    """How :func:`integral_gain` chooses ``K_I`` of eq. (19) on the averaged heading model.

    Parameters
    ----------
    criterion
        ``"settling"`` (default): the gain with the shortest predicted settling time of
        a ``step_deg`` step into a ``band_deg`` band (a scan of the gain, then a finer
        one); ``"phase_margin"``: the gain whose loop has ``phase_margin`` degrees.
    phase_margin
        Target phase margin [deg], in [20, 85] (used by ``"phase_margin"``).
    samples_per_period
        Samples per period of the law (as in :class:`IntegralHeading`), in [4, 512].
    step_deg, band_deg
        The step and the band of the settling time [deg], > 0.
    """

    criterion: str = "settling"
    phase_margin: float = 60.0
    samples_per_period: int = 32
    step_deg: float = 90.0
    band_deg: float = 2.0

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if self.criterion not in CRITERIA:
            raise InvalidParameterError("criterion", self.criterion, f"one of {CRITERIA}")
        set_(
            self,
            "phase_margin",
            check_real("phase_margin", self.phase_margin, low=20.0, high=85.0),
        )
        set_(
            self,
            "samples_per_period",
            check_int("samples_per_period", self.samples_per_period, low=4, high=512),
        )
        set_(self, "step_deg", check_positive("step_deg", self.step_deg))
        set_(self, "band_deg", check_positive("band_deg", self.band_deg))


def integral_gain(
    limit_cycle: LimitCycle,
    settings: IntegralGainSettings | None = None,
    *,
    damping: float | None = None,
    inertia: float | None = None,
    slow_mode: tuple[float, float] | None = None,
    **shorthand: Any,
) -> IntegralGainDesign:
    """Choose ``K_I`` of eq. (19) on the averaged heading model (python-control).

    Parameters
    ----------
    limit_cycle
        The straight-swimming limit cycle (from speed tracking,
        :func:`~swimopt.periodic.tracking.amplitude_for_speed`): gives ``u_c``, the
        ``omega`` harmonics, the sleigh and ``Omega``.
    settings
        The criterion, the sampling and the step (:class:`IntegralGainSettings`); ``None``:
        the defaults. Its fields may be given as keywords instead (``**shorthand``, e.g.
        ``criterion="phase_margin", phase_margin=50.0``).
    damping, inertia, slow_mode
        ``D``, ``alpha`` of the model in place of the sleigh's, e.g. identified on the plant
        (:func:`swimopt.steering.steering_integral_gain`), and its slow mode
        (:func:`averaged_heading_loop`).
    **shorthand
        Fields of :class:`IntegralGainSettings`.

    Returns
    -------
    IntegralGainDesign
    """
    s = resolve_settings(IntegralGainSettings, settings, shorthand, caller="integral_gain")
    criterion, pm_target, N = s.criterion, s.phase_margin, s.samples_per_period
    for attr in ("u_c", "A_w", "B_w", "params", "Omega"):
        if not hasattr(limit_cycle, attr):
            raise InvalidParameterError("limit_cycle", limit_cycle, "a swimopt LimitCycle")
    if limit_cycle.u_c <= 0:
        raise InvalidParameterError(
            "limit_cycle.u_c", limit_cycle.u_c, "> 0 (a sleigh swimming forward)"
        )
    D, alpha = _model(limit_cycle, damping, inertia)
    T = 2 * math.pi / limit_cycle.Omega
    t_end = 40 * T + 40 * alpha / D + (0.0 if slow_mode is None else 10 * slow_mode[1])
    step = _Step(s.step_deg, s.band_deg, t_end)
    model: dict[str, Any] = {"damping": D, "inertia": alpha, "slow_mode": slow_mode}
    # natural gain unit: the crossover of the window-free, lag-free loop at 1/T
    K_unit = D / T**2

    def pm_of(K: float) -> float:
        return _analyse(limit_cycle, K, N, step, response=False, **model)["phase_margin_deg"]

    if criterion == "phase_margin":
        lo, hi = 1e-4 * K_unit, 1e2 * K_unit
        if pm_of(lo) < pm_target:
            raise InvalidParameterError(
                "phase_margin", pm_target, "a margin reachable by this loop (lower it)"
            )
        for _ in range(60):  # bisection in log K: the margin falls as the gain rises
            mid = math.sqrt(lo * hi)
            if pm_of(mid) > pm_target:
                lo = mid
            else:
                hi = mid
            if hi / lo < 1 + 1e-5:
                break
        K = math.sqrt(lo * hi)
    else:
        K = _fastest_settling(limit_cycle, K_unit, N, step, model)
    a = _analyse(limit_cycle, K, N, step, **model)
    h = T / N
    return IntegralGainDesign(
        K_I=float(K),
        criterion=criterion,
        target_phase_margin_deg=pm_target if criterion == "phase_margin" else None,
        phase_margin_deg=a["phase_margin_deg"],
        gain_margin=a["gain_margin"],
        crossover=a["crossover"],
        spectral_radius=a["spectral_radius"],
        time_constant=float(-h / math.log(a["spectral_radius"])),
        predicted_overshoot=a["overshoot"],
        predicted_settling_time=a["settling_time"],
        damping=D,
        u_c=float(limit_cycle.u_c),
        Omega=float(limit_cycle.Omega),
        samples_per_period=N,
        step_deg=s.step_deg,
        band_deg=s.band_deg,
        t=a["t"],
        response=a["y"],
    )


@dataclass(frozen=True)
class TurnDesign:
    """A ready turning controller with what it was designed from (:func:`design_turn`).

    Attributes
    ----------
    controller
        The torque law: :class:`IntegralHeading`, :class:`TorqueLimit` around it (a
        ``tau_max`` was given), or :class:`MPCController`.
    method
        ``"integral"`` or ``"mpc"``.
    limit_cycle
        The speed-tracking limit cycle: its amplitude is the feedforward ``A``.
    gain
        The :class:`IntegralGainDesign` of ``K_I`` (integral law), else ``None``.
    """

    controller: IntegralHeading | TorqueLimit | MPCController
    method: str
    limit_cycle: LimitCycle
    gain: IntegralGainDesign | None = None

    @property
    def A(self) -> float:
        """The feedforward (speed-tracking) amplitude [torque]."""
        return float(self.limit_cycle.torque.A)  # type: ignore[union-attr]  # a design's cycle has its torque

    @property
    def K_I(self) -> float | None:
        """The integral gain, or ``None`` for MPC."""
        return None if self.gain is None else self.gain.K_I

    def to_dict(self) -> dict:
        return {
            "method": self.method,
            "A": self.A,
            "K_I": self.K_I,
            "limit_cycle": self.limit_cycle.to_dict(),
            "gain": None if self.gain is None else self.gain.to_dict(),
        }


@dataclass(frozen=True, kw_only=True)
class TurnDesignSettings:
    """How :func:`design_turn` builds a turning controller.

    Parameters
    ----------
    method
        ``"integral"``: the law (19)-(20) with ``A`` from speed tracking and ``K_I`` from
        :func:`integral_gain`; ``"mpc"``: :class:`~swimopt.controllers.mpc.MPCController`.
        One of ``METHODS``.
    harmonics
        Harmonics of the speed-tracking balance, >= 1.
    criterion, phase_margin
        Gain choice of the integral law (:class:`IntegralGainSettings`).
    samples_per_period
        Feedback samples per period, in [4, 512] (the MPC's range is [4, 64]); ``None``:
        32 for the integral law, the MPC settings' own (default 8) for MPC.
    """

    method: str = "integral"
    harmonics: int = 1
    criterion: str = "settling"
    phase_margin: float = 60.0
    samples_per_period: int | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if self.method not in METHODS:
            raise InvalidParameterError("method", self.method, f"one of {METHODS}")
        set_(self, "harmonics", check_int("harmonics", self.harmonics, low=1))
        if self.criterion not in CRITERIA:
            raise InvalidParameterError("criterion", self.criterion, f"one of {CRITERIA}")
        set_(
            self,
            "phase_margin",
            check_real("phase_margin", self.phase_margin, low=20.0, high=85.0),
        )
        if self.samples_per_period is not None:
            N = check_int("samples_per_period", self.samples_per_period, low=4, high=512)
            set_(self, "samples_per_period", N)


def _split_shorthand(shorthand: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """``design_turn``'s keywords: those of :class:`TurnDesignSettings` and the MPC's
    (``MPC_OPTIONS``); another keyword is refused, naming both sets."""
    own = set(settings_fields(TurnDesignSettings))
    turn = {k: v for k, v in shorthand.items() if k in own}
    mpc = {k: v for k, v in shorthand.items() if k not in own}
    unknown = sorted(set(mpc) - set(MPC_OPTIONS))
    if unknown:
        raise InvalidParameterError(
            "mpc_options", unknown, f"keywords among {sorted(own)} and {MPC_OPTIONS}"
        )
    return turn, mpc


def _schedule_argument(schedule: Any, heading_schedule: Any) -> HeadingSchedule:
    """``design_turn``'s schedule, also under its former name ``heading_schedule``
    (deprecated: one round with a :class:`DeprecationWarning`)."""
    if heading_schedule is not None:
        warnings.warn(
            "design_turn(heading_schedule=...) is deprecated: pass schedule=...",
            DeprecationWarning,
            stacklevel=3,
        )
        if schedule is not None:
            raise InvalidParameterError(
                "heading_schedule", heading_schedule, "not given together with schedule"
            )
        schedule = heading_schedule
    if schedule is None:
        raise InvalidParameterError("schedule", None, "a HeadingSchedule or a heading [rad]")
    if isinstance(schedule, HeadingSchedule):
        return schedule
    return HeadingSchedule.constant(check_real("schedule", schedule))


def design_turn(
    params: SleighParams,
    v_ref: float,
    schedule: HeadingSchedule | float | None = None,
    settings: TurnDesignSettings | None = None,
    *,
    Omega: float,
    tau_max: float | None = None,
    slip: Slip | None = None,
    mpc: MPCSettings | None = None,
    heading_schedule: HeadingSchedule | float | None = None,
    **shorthand: Any,
) -> TurnDesign:
    """A ready controller that swims at mean speed ``v_ref`` along a heading schedule.

    Parameters
    ----------
    params
        The sleigh.
    v_ref
        Target mean speed (18) [length/time], > 0 and reachable at ``Omega``.
    schedule
        The reference mean heading (a :class:`HeadingSchedule`, or a constant [rad]).
    settings
        The method and its design (:class:`TurnDesignSettings`); ``None``: the defaults.
    Omega
        Forcing frequency [rad/time], > 0.
    tau_max
        Torque limit [torque] or ``None``. For the integral law it is an actuator
        saturation (:class:`TorqueLimit`) and must exceed ``A``; for MPC a hard
        constraint of the NLP (``None``: the MPC settings' own).
    slip
        The prescribed slip (12) of the model, or ``None``.
    mpc
        The MPC's settings (:class:`~swimopt.controllers.mpc.NMPCSettings`, or the shared
        :class:`~swimopt.controllers.mpc.MPCSettings`) for ``method="mpc"``; ``None``: the
        defaults. ``tau_max`` and ``samples_per_period`` given here replace its own.
    heading_schedule
        Deprecated name of ``schedule`` (a :class:`DeprecationWarning`).
    **shorthand
        Fields of :class:`TurnDesignSettings` (``method``, ``criterion``, ...) and, for MPC, the
        fields of :class:`~swimopt.controllers.mpc.NMPCSettings` named in
        ``MPC_OPTIONS`` (``horizon_periods``, ``weights``, ``preview``, ...).

    Returns
    -------
    TurnDesign
        The controller (``.controller``), the speed-tracking orbit (``.limit_cycle``)
        and, for the integral law, the gain design (``.gain``).

    Raises
    ------
    InvalidParameterError
        For a bad argument, an unknown method, a ``tau_max`` below what speed tracking
        needs, MPC keywords with the integral law.
    InfeasibleTargetError
        When ``v_ref`` is out of reach at ``Omega``.
    """
    require("params", params, SleighParams)
    turn_kw, mpc_kw = _split_shorthand(shorthand)
    s = resolve_settings(TurnDesignSettings, settings, turn_kw, caller="design_turn")
    if s.method == "integral" and (mpc_kw or mpc is not None):
        raise InvalidParameterError(
            "mpc_options", sorted(mpc_kw) or ["mpc"], "empty for method='integral'"
        )
    v_ref = check_positive("v_ref", v_ref)
    Omega = check_frequency("Omega", Omega)
    schedule = _schedule_argument(schedule, heading_schedule)
    if tau_max is not None:
        tau_max = check_positive("tau_max", tau_max)
    lc = amplitude_for_speed(params, v_ref, Omega=Omega, slip=slip, harmonics=s.harmonics)
    assert lc.torque is not None  # amplitude_for_speed returns the cycle of its torque
    A = float(lc.torque.A)
    if s.method == "integral":
        N = 32 if s.samples_per_period is None else s.samples_per_period
        if tau_max is not None and tau_max <= A:
            raise InvalidParameterError(
                "tau_max",
                tau_max,
                f"> A = {A:.6g} (the speed-tracking amplitude of the integral law)",
            )
        design = integral_gain(
            lc, criterion=s.criterion, phase_margin=s.phase_margin, samples_per_period=N
        )
        ctrl: IntegralHeading | TorqueLimit = IntegralHeading(
            lc.torque, K_I=design.K_I, schedule=schedule, samples_per_period=N
        )
        if tau_max is not None:
            ctrl = TorqueLimit(ctrl, tau_max)
        return TurnDesign(controller=ctrl, method=s.method, limit_cycle=lc, gain=design)
    # the MPC's settings: its own, with this call's limit, sampling and keywords
    base = resolve_mpc_settings(NMPCSettings, mpc, mpc_kw, caller="design_turn")
    N = base.samples_per_period if s.samples_per_period is None else s.samples_per_period
    limit = base.tau_max if tau_max is None else tau_max
    options = dataclasses.replace(base, tau_max=limit, samples_per_period=N)
    mpc_ctrl = MPCController(params, lc.torque, options, v_ref=v_ref, schedule=schedule, slip=slip)
    return TurnDesign(controller=mpc_ctrl, method=s.method, limit_cycle=lc)
