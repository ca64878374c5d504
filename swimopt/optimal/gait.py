"""Optimal periodic gaits of the sleigh: which torque waveform swims best under a motor's limits.

:func:`optimize_gait` solves the periodic optimal-control problem by direct collocation
(see :mod:`swimopt.optimal._transcription` for the discretization and
:mod:`swimopt.optimal._nlp` for the rotor and power model) with IPOPT;
:func:`cosine_baseline` finds the best pure cosine ``A cos(Omega t)`` for the same
objective and limits (a harmonic-balance grid refined by the same collocation with the
cosine as the only control), and every optimized :class:`Gait` reports its gain
against it. :func:`simulate_gait` replays a gait's waveform by direct integration
(scipy, interval by interval): the independent check of an optimum.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .._io import atomic_path, jsonable_items, write_json
from .._validation import (
    check_accuracy,
    check_bool,
    check_choice,
    check_int,
    check_positive,
    check_real,
    check_times,
)
from ..errors import InvalidParameterError
from ..periodic.collocation import SCHEMES, collocation_mesh
from ..sleigh.params import SleighParams, Slip
from ..torque import PlantState, TorqueCommand

if TYPE_CHECKING:  # annotations only: matplotlib is imported where a figure is drawn
    from matplotlib.figure import Figure

__all__ = ["FoilCheckSettings", "Gait", "GaitSettings", "PlayedWaveform"]

NEGATIVE_POWER = ("counts", "lost")
CONTROLS = ("piecewise", "fourier", "cosine")
OBJECTIVES = ("max_speed", "min_cost_of_transport", "min_torque_rms")
#: default tolerance of the gait's accuracy contract: relative error of its mean speed
#: against the replay (the collocation at N = 32, d = 4 and Omega ~ 1 agrees to ~1e-9)
GAIT_MAX_ERROR = 1e-4
#: the most starts ``optimize_gait(starts=n)`` takes
MAX_STARTS = 64
#: slack of the "below margin" check: a margin met as an active NLP constraint (to IPOPT's
#: constraint tolerance 1e-10 on the Jury conditions) is met, not missed by rounding
MARGIN_SLACK = 1e-8


# --------------------------------------------------------------------------- settings
@dataclass(frozen=True, kw_only=True)
class GaitSettings:
    """The settings of a gait optimization (:func:`~swimopt.optimal.optimize_gait`): what is
    optimized, under which limits, on which mesh, with what effort; the ``[gait]`` table of a
    problem file. The physical inputs (the sleigh, the gait frequency ``Omega``, the slip)
    are the call's arguments.

    Parameters
    ----------
    tau_max
        The motor's torque limit, > 0 [torque], enforced at every mesh point (everywhere for
        piecewise-constant controls). Required: a limit is part of the problem.
    objective
        ``"max_speed"`` (mean speed (18)), ``"min_cost_of_transport"`` (mean motor power
        over mean speed at ``v_ref``) or ``"min_torque_rms"`` (at ``v_ref``).
    control
        ``"piecewise"`` (constant on each of the ``intervals``), ``"fourier"``
        (``harmonics`` harmonics) or ``"cosine"`` (``A cos(Omega t)``).
    harmonics
        ``K`` in [1, 30] for ``control="fourier"``.
    v_ref
        The mean speed to reach, > 0 [length/time]: required for the minimizations, None
        for ``"max_speed"``. (Formerly ``v_target``, still accepted by the calls with a
        ``DeprecationWarning``.)
    turn_rate
        The prescribed mean turning rate [rad/time], ``|r| <= Omega / 2`` (checked by the
        call, which knows ``Omega``); 0 swims straight.
    free_period
        Optimize the period too, within ``[T/4, 4T]`` of ``T = 2 pi / Omega``.
    anchor_phase
        Pin the phase of the waveform's fundamental to ``cos(Omega t)`` (its ``sin``
        coefficient zero, its ``cos`` coefficient >= 0): the phase at which a prescribed
        slip was identified (a surrogate of a swimmer, :func:`swimopt.pipeline.identify_foil`).
        Without it the optimizer may shift the waveform against the prescribed slip, which
        the swimmer's own slip would follow (see :mod:`swimopt.optimal._transcription`).
    rotor_inertia
        ``I_r`` > 0 of the reaction wheel [mass length^2] (see :mod:`swimopt.optimal._nlp`);
        None: no rotor model (power ``tau omega``).
    rotor_speed_max
        Bound on ``|Omega_r - omega|`` > 0 [rad/time] (needs ``rotor_inertia``); None: none.
    stability_margin
        Required ``1 - |mu|_max`` in [0, 1) at the period ``T0 = 2 pi / Omega``: a bound on
        the Floquet exponent per unit time, ``log|mu|max / T <= log(1 - margin) / T0``, so
        ``|mu|max <= (1 - margin)^(T / T0)`` at the gait's period ``T`` (with a free period,
        a gait played twice per period does not meet it for free). A constraint of the NLP
        (the Jury conditions on the collocated monodromy, see
        :mod:`swimopt.optimal._transcription`; infeasible below Liouville's ``det M``),
        and checked again on the independently computed multipliers (``"below margin"``).
        The cosine baseline is not constrained. None: no margin.
    negative_power
        ``"counts"`` (regenerated) or ``"lost"`` (smoothly, ``max(P, 0)``).
    intervals, degree, scheme
        The collocation mesh: ``N`` in [8, 400], ``d`` in [1, 7], ``"legendre"`` or
        ``"radau"``.
    compare
        Also compute the best cosine (:func:`~swimopt.optimal.cosine_baseline`) and report
        the gain.
    starts
        The effort of the globalized solve: ``"auto"`` or an int in [1, 64] (see
        :mod:`swimopt.optimal.optimize`). A start that fails is recorded and skipped.
    accuracy, max_error
        The accuracy contract (``"raise"``, ``"warn"``, ``"ignore"``; docs/reliability.md):
        the estimate :attr:`Gait.accuracy` bounds the relative error of the mean speed;
        ``max_error`` > 0 (default 1e-4).
    """

    tau_max: float
    objective: str = "max_speed"
    control: str = "piecewise"
    harmonics: int = 5
    v_ref: float | None = None
    turn_rate: float = 0.0
    free_period: bool = False
    anchor_phase: bool = False
    rotor_inertia: float | None = None
    rotor_speed_max: float | None = None
    stability_margin: float | None = None
    negative_power: str = "counts"
    intervals: int = 32
    degree: int = 4
    scheme: str = "legendre"
    compare: bool = True
    starts: str | int = "auto"
    accuracy: str = "warn"
    max_error: float = GAIT_MAX_ERROR

    def __post_init__(self) -> None:
        set_ = object.__setattr__  # frozen: the validated values replace the given ones
        set_(self, "tau_max", check_positive("tau_max", self.tau_max))
        check_choice("objective", self.objective, OBJECTIVES)
        check_choice("control", self.control, CONTROLS)
        set_(self, "harmonics", check_int("harmonics", self.harmonics, low=1, high=30))
        if self.objective == "max_speed":
            if self.v_ref is not None:
                raise InvalidParameterError("v_ref", self.v_ref, "None for 'max_speed'")
        elif self.v_ref is None:
            raise InvalidParameterError("v_ref", None, f"a speed > 0 for {self.objective!r}")
        else:
            set_(self, "v_ref", check_positive("v_ref", self.v_ref))
        set_(self, "turn_rate", check_real("turn_rate", self.turn_rate))
        for flag in ("free_period", "anchor_phase", "compare"):
            set_(self, flag, check_bool(flag, getattr(self, flag)))
        if self.rotor_inertia is not None:
            set_(self, "rotor_inertia", check_positive("rotor_inertia", self.rotor_inertia))
        if self.rotor_speed_max is not None:
            if self.rotor_inertia is None:
                raise InvalidParameterError(
                    "rotor_speed_max", self.rotor_speed_max, "None unless rotor_inertia is given"
                )
            set_(self, "rotor_speed_max", check_positive("rotor_speed_max", self.rotor_speed_max))
        if self.stability_margin is not None:  # |mu| <= 1 - margin, 1 - margin > 0 (a radius)
            margin = check_real(
                "stability_margin", self.stability_margin, low=0.0, high=1.0, high_open=True
            )
            set_(self, "stability_margin", margin)
        check_choice("negative_power", self.negative_power, NEGATIVE_POWER)
        set_(self, "intervals", check_int("intervals", self.intervals, low=8, high=400))
        set_(self, "degree", check_int("degree", self.degree, low=1, high=7))
        check_choice("scheme", self.scheme, SCHEMES)
        if self.starts != "auto":
            if isinstance(self.starts, str):
                raise InvalidParameterError(
                    "starts", self.starts, f"'auto' or an int in [1, {MAX_STARTS}]"
                )
            set_(self, "starts", check_int("starts", self.starts, low=1, high=MAX_STARTS))
        _, max_error = check_accuracy(self.accuracy, self.max_error, name="max_error")
        set_(self, "max_error", max_error)

    @property
    def n_starts(self) -> int | None:
        """``None`` for ``starts="auto"``, else the number of starts."""
        return None if self.starts == "auto" else int(self.starts)


@dataclass(frozen=True, kw_only=True)
class FoilCheckSettings:
    """The foil check of a max-speed gait (``studies/optimal_gaits.py``; the ``[foil_check]``
    table of ``problems/gait_max_speed.toml``): the foil's own surrogate is identified at the
    cosine ``A cos(Omega t)`` (:func:`swimopt.pipeline.identify_foil`), and its max-speed
    waveform of peak ``A`` is played open loop on the panel-method foil beside the cosine.

    Parameters
    ----------
    A
        The peak torque of the waveform and the cosine's amplitude, > 0 [N m per metre of
        span].
    periods
        The periods of each foil run from rest, >= 6.
    """

    A: float
    periods: int = 16

    def __post_init__(self) -> None:
        object.__setattr__(self, "A", check_positive("A", self.A))
        object.__setattr__(self, "periods", check_int("periods", self.periods, low=6))


# --------------------------------------------------------------------------- controller
@dataclass(frozen=True)
class PlayedWaveform:
    """An open-loop controller that plays a periodic torque sampled and held (zero-order hold).

    It speaks the :class:`swimopt.torque.Controller` protocol, so the sleigh simulator
    and the panel-method foil can both play it. A piecewise-constant gait played at its
    own mesh (``sample_time = T / N``) is reproduced exactly.

    Attributes
    ----------
    values
        The torque held over each of the ``n`` samples of one period [torque].
    Omega
        The gait's frequency ``2 pi / T`` [rad/time].
    """

    values: tuple[float, ...]
    Omega: float

    @property
    def sample_time(self) -> float:
        """``T / n`` [time]."""
        return 2.0 * math.pi / self.Omega / len(self.values)

    def reset(self) -> None:
        """Nothing to forget: the waveform is a function of time only."""

    def command(self, state: PlantState) -> TorqueCommand:
        k = round(state.t / self.sample_time) % len(self.values)
        return TorqueCommand(0.0, self.Omega, float(self.values[k]))

    def __call__(self, t: float | np.ndarray) -> np.ndarray:
        k = np.floor(np.asarray(t) / self.sample_time + 1e-9).astype(int) % len(self.values)
        return np.asarray(self.values)[k]


# --------------------------------------------------------------------------- result
@dataclass(frozen=True)
class Gait:
    """An optimized (or the best cosine) periodic gait of the sleigh.

    Attributes
    ----------
    params, slip
        The sleigh and its slip (12), at the gait's frequency.
    settings
        What was asked (:class:`GaitSettings`): the objective, the limits and targets, the
        control parameterization and the mesh; read through the properties below
        (:attr:`objective`, :attr:`tau_max`, ...). A baseline cosine's are the problem's
        with ``control="cosine"`` and no margin.
    period
        ``T`` [time].
    controls
        Piecewise: the ``N`` interval torques; Fourier: ``(a_1..a_K, b_1..b_K)``;
        cosine: ``(A,)`` [torque].
    mesh_states, collocation_states
        ``(N + 1, n)`` and ``(N, d, n)``: ``(u_x, omega, theta[, Omega_r])``.
    mean_speed
        Distance per period over ``T`` (arc of the mean path when circling) [length/time].
    mean_power, mean_positive_power
        Mean motor power, and its mean when negative power is lost [torque rad/time].
    torque_rms, peak_torque
        [torque].
    monodromy
        ``(2, 2)`` derivative of the period map of ``(u_x, omega)``.
    margin_period
        ``T0 = 2 pi / Omega`` of the problem (the period at which the margin is stated)
        [time]; ``None``: the gait's own period.
    baseline
        The best cosine for the same problem (``None`` for a cosine gait or if none).
    stats
        Solver statistics (``status``, ``iterations``, ``wall_time_s``...).
    """

    params: SleighParams
    slip: Slip
    settings: GaitSettings
    period: float
    controls: np.ndarray
    mesh_states: np.ndarray
    collocation_states: np.ndarray
    mean_speed: float
    mean_power: float
    mean_positive_power: float
    torque_rms: float
    peak_torque: float
    monodromy: np.ndarray
    margin_period: float | None = None
    baseline: Gait | None = None
    stats: dict = field(default_factory=dict)

    # ------------------------------------------------------------ the problem's settings
    @property
    def objective(self) -> str:
        """What was optimized (:attr:`GaitSettings.objective`)."""
        return self.settings.objective

    @property
    def control(self) -> str:
        """The torque's parameterization (:attr:`GaitSettings.control`)."""
        return self.settings.control

    @property
    def harmonics(self) -> int:
        """``K`` of a Fourier gait; 0 for the other controls."""
        return self.settings.harmonics if self.control == "fourier" else 0

    @property
    def scheme(self) -> str:
        """The collocation scheme."""
        return self.settings.scheme

    @property
    def intervals(self) -> int:
        """The mesh's ``N``."""
        return self.settings.intervals

    @property
    def degree(self) -> int:
        """The collocation degree ``d``."""
        return self.settings.degree

    @property
    def tau_max(self) -> float:
        """The torque limit [torque]."""
        return self.settings.tau_max

    @property
    def turn_rate(self) -> float:
        """The prescribed mean turning rate [rad/time]."""
        return self.settings.turn_rate

    @property
    def v_ref(self) -> float | None:
        """The mean-speed target of a minimization [length/time] (None for max speed)."""
        return self.settings.v_ref

    @property
    def v_target(self) -> float | None:
        """Deprecated name of :attr:`v_ref` (one release)."""
        warnings.warn("Gait.v_target is now Gait.v_ref", DeprecationWarning, stacklevel=2)
        return self.v_ref

    @property
    def rotor_inertia(self) -> float | None:
        """``I_r`` of the rotor model, or None."""
        return self.settings.rotor_inertia

    @property
    def rotor_speed_max(self) -> float | None:
        """The bound on the rotor's relative speed [rad/time], or None."""
        return self.settings.rotor_speed_max

    @property
    def negative_power(self) -> str:
        """``"counts"`` or ``"lost"``."""
        return self.settings.negative_power

    @property
    def stability_margin(self) -> float | None:
        """The requested margin (or ``None``): ``1 - |mu|max >= margin`` at the reference
        period :attr:`margin_period`, i.e. a bound on the Floquet exponent per unit time,
        ``log|mu|max / T <= log(1 - margin) / margin_period`` (:attr:`margin_radius` at the
        gait's own period), so that a gait played twice per period does not meet it for
        free. A constraint of the optimization (:func:`~swimopt.optimal.optimize_gait`),
        checked again on the independently computed :attr:`monodromy` by :attr:`status`."""
        return self.settings.stability_margin

    # ------------------------------------------------------------ derived
    @property
    def Omega(self) -> float:
        """``2 pi / T`` [rad/time]."""
        return 2.0 * math.pi / self.period

    @property
    def cost_of_transport(self) -> float:
        """Mean motor power over mean speed (negative power per ``negative_power``)."""
        P = self.mean_positive_power if self.negative_power == "lost" else self.mean_power
        return P / self.mean_speed

    @property
    def objective_value(self) -> float:
        return {
            "max_speed": self.mean_speed,
            "min_cost_of_transport": self.cost_of_transport,
            "min_torque_rms": self.torque_rms,
        }[self.objective]

    @property
    def gain(self) -> float | None:
        """Relative improvement over :attr:`baseline`: speed ratio - 1 (max speed) or the
        fraction of cost / RMS saved (minimizations); ``None`` without a baseline."""
        if self.baseline is None:
            return None
        J, Jb = self.objective_value, self.baseline.objective_value
        return J / Jb - 1.0 if self.objective == "max_speed" else 1.0 - J / Jb

    @property
    def multipliers(self) -> np.ndarray:
        """The Floquet multipliers of ``(u_x, omega)``, by decreasing modulus."""
        mu = np.linalg.eigvals(self.monodromy).astype(complex)
        return mu[np.argsort(-np.abs(mu), kind="stable")]

    @property
    def spectral_radius(self) -> float:
        return float(np.max(np.abs(self.multipliers)))

    @property
    def accuracy(self) -> float:
        """The accuracy estimate of :attr:`mean_speed` (smaller is better): its relative
        difference to the replay by :func:`~swimopt.optimal.simulate_gait`
        (``stats["accuracy"]``; NaN if none was made, e.g. a baseline cosine)."""
        return float(self.stats.get("accuracy", math.nan))

    @property
    def floquet_exponent(self) -> float:
        """``log(|mu|max) / T`` [1/time]: the decay rate per unit time of the slowest
        perturbation (independent of playing the gait several times per period)."""
        return math.log(max(self.spectral_radius, 1e-300)) / self.period

    @property
    def margin_radius(self) -> float | None:
        """The largest ``|mu|`` the margin allows at this gait's period,
        ``(1 - margin)^(T / margin_period)`` (``None`` without a margin)."""
        if self.stability_margin is None:
            return None
        T0 = self.margin_period or self.period
        return (1.0 - self.stability_margin) ** (self.period / T0)

    @property
    def is_stable(self) -> bool:
        """An asymptotically stable limit cycle (all nontrivial ``|mu| < 1``)."""
        return self.spectral_radius < 1.0

    @property
    def status(self) -> str:
        """``"stable"``, ``"unstable"`` (not a limit cycle the swimmer settles on), or
        ``"below margin"`` (stable, but ``|mu|max`` above :attr:`margin_radius`)."""
        if not self.is_stable:
            return "unstable"
        radius = self.margin_radius
        if radius is not None and self.spectral_radius > radius + MARGIN_SLACK:
            return "below margin"
        return "stable"

    # ------------------------------------------------------------ evaluation
    def torque(self, t) -> np.ndarray:
        """The waveform ``tau(t)`` [torque], periodic."""
        s = np.mod(check_times("t", t) / self.period, 1.0)
        U = self.controls
        if self.control == "piecewise":
            return U[np.minimum((s * self.intervals).astype(int), self.intervals - 1)]
        if self.control == "cosine":
            return U[0] * np.cos(2 * np.pi * s)
        i = np.arange(1, self.harmonics + 1)[None, :]
        ph = 2 * np.pi * i * s[:, None]
        K = self.harmonics
        return np.cos(ph) @ U[:K] + np.sin(ph) @ U[K:]

    def state(self, t) -> np.ndarray:
        """The collocation polynomial at times ``t`` in ``[0, T]``: ``(len(t), n)``."""
        mesh = collocation_mesh(self.scheme, self.degree)
        t = check_times("t", t)
        s = np.clip(t / self.period, 0.0, 1.0) * self.intervals
        k = np.minimum(np.floor(s).astype(int), self.intervals - 1)
        P = np.concatenate([self.mesh_states[k][:, None, :], self.collocation_states[k]], axis=1)
        return np.einsum("mr,mrn->mn", mesh.basis(s - k), P)

    def rotor_relative_speed(self, t) -> np.ndarray:
        """``Omega_r - omega`` [rad/time] (rotor model only)."""
        if self.rotor_inertia is None:
            raise AttributeError("no rotor model: pass rotor_inertia to optimize_gait")
        st = self.state(t)
        return st[:, 3] - st[:, 1]

    def controller(self, samples_per_period: int | None = None) -> PlayedWaveform:
        """An open-loop controller playing the waveform (zero-order hold).

        Parameters
        ----------
        samples_per_period
            Samples per period; default the mesh's ``N`` for a piecewise gait (exact)
            and ``8 N`` otherwise (each sample holds the waveform's mean over it). For the
            foil it must divide its time steps per period.
        """
        n = samples_per_period or (
            self.intervals if self.control == "piecewise" else 8 * self.intervals
        )
        n = check_int("samples_per_period", n, low=2)
        if self.control == "piecewise" and n % self.intervals == 0:
            vals = np.repeat(self.controls, n // self.intervals)
        else:  # the mean of the waveform over each sample (Simpson on 8 sub-points)
            sub = (np.arange(n)[:, None] + (np.arange(8)[None, :] + 0.5) / 8) / n * self.period
            vals = self.torque(sub.ravel()).reshape(n, 8).mean(axis=1)
        return PlayedWaveform(tuple(float(v) for v in vals), self.Omega)

    def initial_state(self) -> np.ndarray:
        """``(u_x, omega, x, y, theta)`` at ``t = 0`` on the orbit (for a simulation)."""
        X0 = self.mesh_states[0]
        return np.array([X0[0], X0[1], 0.0, 0.0, X0[2]])

    # ------------------------------------------------------------ output
    def to_dict(self) -> dict:
        mu = self.multipliers
        out = {
            "objective": self.objective,
            "control": self.control,
            "harmonics": self.harmonics,
            "mesh": {"scheme": self.scheme, "intervals": self.intervals, "degree": self.degree},
            "params": self.params.to_dict(),
            "slip": self.slip.to_dict(),
            "period": self.period,
            "Omega": self.Omega,
            "tau_max": self.tau_max,
            "turn_rate": self.turn_rate,
            "v_ref": self.v_ref,
            "rotor_inertia": self.rotor_inertia,
            "rotor_speed_max": self.rotor_speed_max,
            "negative_power": self.negative_power,
            "mean_speed": self.mean_speed,
            "mean_power": self.mean_power,
            "mean_positive_power": self.mean_positive_power,
            "cost_of_transport": self.cost_of_transport,
            "torque_rms": self.torque_rms,
            "peak_torque": self.peak_torque,
            "objective_value": self.objective_value,
            "multipliers_real": mu.real.tolist(),
            "multipliers_imag": mu.imag.tolist(),
            "spectral_radius": self.spectral_radius,
            "accuracy": self.accuracy,
            "floquet_exponent": self.floquet_exponent,
            "stability_margin": self.stability_margin,
            "margin_radius": self.margin_radius,
            "status": self.status,
            "controls": self.controls.tolist(),
            "stats": jsonable_items(self.stats),
            "gain": self.gain,
        }
        if self.baseline is not None:
            out["baseline"] = self.baseline.to_dict()
        return out

    def plot(self, ax=None) -> Figure:
        """Waveform (with the baseline cosine), orbit in ``(u_x, omega)`` and path; the figure.

        ``ax``: three axes to draw on, or ``None`` for a new figure.
        """
        import matplotlib.pyplot as plt

        if ax is None:
            fig, ax = plt.subplots(1, 3, figsize=(13, 3.8))
        fig = ax[0].figure
        t = np.linspace(0.0, self.period, 24 * self.intervals + 1)
        for g, style in ((self, {"color": "C0"}), (self.baseline, {"color": "C1", "ls": "--"})):
            if g is None:
                continue
            tg = t / self.period * g.period
            label = f"{g.control} ({g.objective_value:.4g})"
            ax[0].plot(tg, g.torque(tg), label=label, **style)
            st = g.state(tg)
            ax[1].plot(st[:, 0], st[:, 1], **style)
            xy = _path(g, periods=4)
            ax[2].plot(xy[:, 0], xy[:, 1], **style)
        ax[0].axhline(self.tau_max, color="0.6", lw=0.8)
        ax[0].axhline(-self.tau_max, color="0.6", lw=0.8)
        ax[0].set(xlabel="t", ylabel=r"$\tau$", title=f"{self.objective}: waveform")
        ax[0].legend(fontsize=8)
        ax[1].set(xlabel=r"$u_x$", ylabel=r"$\omega$", title=f"orbit ({self.status})")
        ax[2].set(xlabel="x", ylabel="y", title="path (4 periods)", aspect="equal")
        fig.tight_layout()
        return fig

    def save(self, directory: str | Path, name: str = "gait") -> Path:
        """``<name>.json`` (scalars, controls) and ``<name>.csv`` (the mesh states)."""
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        write_json(d / f"{name}.json", self.to_dict())
        t = np.linspace(0.0, self.period, self.intervals + 1)
        names = ["t", "u_x", "omega", "theta"] + (["Omega_r"] if self.rotor_inertia else [])
        data = np.column_stack([t, self.mesh_states, self.torque(np.minimum(t, self.period))])
        with atomic_path(d / f"{name}.csv") as tmp:
            np.savetxt(tmp, data, delimiter=",", header=",".join([*names, "tau"]), comments="")
        return d


def _path(g: Gait, periods: int) -> np.ndarray:
    """The path of the centre of mass over ``periods`` periods (trapezoid on the orbit)."""
    n = 24 * g.intervals
    t = np.linspace(0.0, g.period, n + 1)
    st = g.state(t)
    u_y = g.slip.u_y(t, g.Omega)
    xy, out = np.zeros(2), [np.zeros(2)]
    for p in range(periods):
        th = st[:, 2] + p * g.turn_rate * g.period
        v = u_y + g.params.b * st[:, 1]
        vel = np.column_stack(
            [st[:, 0] * np.cos(th) - v * np.sin(th), st[:, 0] * np.sin(th) + v * np.cos(th)]
        )
        steps = 0.5 * (vel[1:] + vel[:-1]) * np.diff(t)[:, None]
        pts = xy + np.cumsum(steps, axis=0)
        out.append(pts)
        xy = pts[-1]
    return np.vstack([out[0][None, :], *out[1:]])
