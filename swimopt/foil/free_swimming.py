"""The free-swimming rigid foil driven by an internal torque (paper, Sects. 4-5).

The body is a rigid foil of mass ``m`` and moment of inertia ``I`` about its centroid (per unit
span), in a fluid of density ``rho`` at rest at infinity. Its planar velocities are unknowns; it
is driven by an internal torque ``tau(t)`` (the reaction wheel) from any controller of the
controller interface (:mod:`swimopt.torque`), and loaded by

* the pressure force and moment of the unsteady panel method
  (:meth:`swimopt.foil.PanelSolver.advance`), which contain the added-mass reaction, the
  lift of the bound circulation and the effect of the shed wake;
* a drag force along the chord (the allowed direction of the sleigh analogy, the viscous
  effect the inviscid panel method lacks), acting at the centroid::

      D = -(c_lin + 1/2 rho C_D l |u|) u,

  with ``u`` the chordwise velocity of the centroid, ``l`` the chord, ``C_D`` a quadratic drag
  coefficient based on the chord and ``c_lin`` an optional linear coefficient (N s/m^2).

Body frame and equations
------------------------
The solver's body frame is the foil recentred at its centroid and turned so that the leading
edge points along +x (the swimming direction of the sleigh analogy: the cusped trailing edge
plays the knife edge, behind the centre of mass). With body-frame velocities ``(u, v, omega)``
of the centroid (``u`` is the sleigh's ``u_x``) and the fluid force ``(F_x, F_y)`` (body
components) and moment ``M`` about the centroid, Newton-Euler in the rotating frame reads

    m (du/dt - v omega) = F_x + D,     m (dv/dt + u omega) = F_y,     I domega/dt = M + tau.

Time discretization and coupling
--------------------------------
The panel method takes ``d(phi)/dt`` by a first-order backward difference, so its force at
``t_k`` carries the added-mass reaction ``-M_a (V_k - V_{k-1})/dt``: an implicit function of
the unknown velocities ``V_k``. The body equations are discretized by the same backward Euler
step (the pose by the trapezoidal rule), and each step is solved as one nonlinear system in five
unknowns, the body velocities ``(u, v, omega)`` and the wake panel (eq. 33 of the paper: the
panel is aligned with the relative flow at its midpoint), by a quasi-Newton iteration: ``J`` is
the finite-difference Jacobian (five extra flow solves, at the first step and whenever the
iteration slows), updated by Broyden's rule in between; each iterate re-runs the flow step
with the trial kinematics and wake panel (:meth:`PanelSolver.advance` is a pure function of
``(state, kinematics, dt)``, run here as a single pass with the given panel). The step is
accepted when the Newton correction is below ``tol`` relative to the scales ``l Omega``
(velocities), ``Omega`` (rotation) and ``l Omega dt`` (the panel), and the accepted flow is the
one computed with the accepted unknowns, so body and fluid agree to that tolerance. The trial passes
need only the loads: the free vortices' convection velocities (their mutual induction and the
body's panels at each of them, the part of the flow step that grows with the wake) are
computed once, for the accepted pass (:meth:`PanelSolver.advance` with ``convect=False``, then
:meth:`PanelSolver.with_convection`), and the far wake enters the body's targets through a
local expansion built at the step's first pass. Three more savings of the strong coupling
(issue 14): the iteration starts from a quartic extrapolation of the last five steps
(:data:`PREDICTOR_ORDER`) and, the larger saving, from the Jacobian that the same phase of the
forcing ended with one period earlier (the quasi-Newton matrix of each of the
``steps_per_period`` phases is kept and Broyden-refined at every visit: on a limit cycle the
Jacobian is periodic, so it improves from period to period instead of lagging one step behind;
4.0 instead of 5.7 flow solves per step on the 70 s maneuver, measured); from the second
period on the start is periodic too (:data:`PERIODIC_PREDICTOR_ORDER`: the same phase one
period earlier plus the extrapolated change over a period; 3.0 flow solves per step, issue
22); the free vortices' sums run in compiled C where a compiler is present
(``swimopt.foil._ckernel``); the body's panels
act on the distant vortices through their far-field series (exact to round-off); and the old
wake's self-induction, the ``O(K^2)`` part of the convection, is summed in full only every
``far_wake_every`` steps and held in between, while the vortices shed in the last
:data:`FAR_WAKE_ACTIVE` steps (the wake near the body) are summed exactly at every step
(:class:`~swimopt.foil.wake.HeldMutualInduction`). This *strong* coupling is what a
neutrally buoyant body needs: its added mass exceeds its own mass (transversely about three
times for the default swimmer), and the *explicit* (loosely coupled) scheme,
``coupling="explicit"``, which uses the fluid force of the previous step, diverges at any time
step (kept to show it in the tests).

Two safeguards of the inviscid model, both counted in the results: the wake panel's angle to the
trailing-edge bisector is limited to 60 degrees (from rest the relative flow at the cusp is
transverse and eq. 33 alone has no fixed point; on the limit cycle the limit is not reached),
and free vortices that a swinging cusp would sweep into the body are put back just outside it
(``_Stepper.push_out``).

Units: SI (m, s, kg per unit span, N/m, N); speeds are also given in body lengths per second.
"""

from __future__ import annotations

import math
import time as _time
import warnings
from dataclasses import dataclass, field, fields, replace
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._checkpoint import CheckpointStore, DirectoryStore, as_store
from .._io import atomic_path, write_json
from .._periods import PeriodAverages, period_means
from .._settings import resolve_settings
from .._validation import (
    check_bool,
    check_int,
    check_nonnegative,
    check_positive,
    check_real,
    make_folder,
)
from ..errors import ConvergenceError, InvalidParameterError, SimulationError
from ..torque import Controller, CosineTorque, OpenLoop, PlantState, TorqueCommand
from . import checkpoint as ckpt
from .geometry import Foil, joukowski_foil
from .motion import BodyKinematics
from .record import FreeSwimRecord, StepEntry
from .solver import FlowState, PanelSolver, StepLoads
from .stepping import (
    PanelExtrapolation,
    check_steps,
    extrapolation_weights,
    periodic_extrapolation,
    run_steps,
)
from .wake import HeldMutualInduction, point_velocity

if TYPE_CHECKING:  # annotations only: matplotlib is imported where a figure is drawn
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure, SubFigure

__all__ = [
    "CORE_FRACTION",
    "COUPLINGS",
    "STRONG_TOL",
    "FoilRunSettings",
    "FreeSwimRun",
    "FreeSwimSettings",
    "FreeSwimmer",
    "JoukowskiSwimmer",
    "body_frame_foil",
    "default_swimmer",
    "simulate_free",
    "swim_from_rest",
]

COUPLINGS = ("strong", "explicit", "legacy")

PREDICTOR_ORDER = 4
"""Degree of the polynomial extrapolation of the last steps' body velocities and wake panels
that starts the strong coupling's iteration (the legacy coupling: 2 and 1, as before). The
saving in flow solves comes from the per-phase Jacobians; the order alone moves the count by a
few percent (:class:`~swimopt.foil.stepping.PanelExtrapolation`). From the second period on,
the strong coupling predicts instead by :data:`PERIODIC_PREDICTOR_ORDER`."""

PERIODIC_PREDICTOR_ORDER = 2
"""Degree of the strong coupling's periodic predictor, used once a period and three steps are
done: the unknowns of the same phase one period earlier plus the quadratic extrapolation of
their change over a period (:func:`~swimopt.foil.stepping.periodic_extrapolation`). On a limit
cycle that change is slow, so the first Newton correction falls from a median 4e-3 (the
quartic predictor, dominated by the wake panel) to 3e-5 (measured on the 30 s maneuver, issue
22), and a step needs one flow solve fewer."""

FAR_WAKE_ACTIVE = 256
"""Sheddings (steps, 8 periods at 32 steps per period) during which a free vortex's
convection velocity is summed exactly at every step in the strong coupling; only the older
wake's self-induction is held between refreshes (:class:`~swimopt.foil.wake.HeldMutualInduction`).
With 96 the 20 s maneuver's final heading moved by 0.03 degree against the exact summation
(``far_wake_every=1``), with 256 by 0.003 (measured), below the coupling tolerance's own
effect (0.03 degree between ``tol`` 1e-8 and 1e-10)."""

STRONG_TOL = 1e-10
"""Default coupling tolerance of the strong coupling (issue 22; 1e-8 before, and still for the
legacy and explicit couplings). The 70 s maneuver amplifies the coupling's tolerance into the
result: at 1e-8 its final mean heading came out +0.19 degree from the legacy coupling's with the
periodic predictor, -0.04 degree before it (issue 14), and +0.06 degree with the numpy vortex
sums, all three within the tolerance of the same equations; at 1e-10 it is -0.025 degree and
the mean speed +0.09% (measured). The periodic predictor pays for the two extra digits: 3.7
flow solves per step at 1e-10 against 4.0 at 1e-8 before it."""

WATER_DENSITY = 1000.0
"""Density of water (kg/m^3)."""


def body_frame_foil(foil: Foil) -> Foil:
    """The foil recentred at its centroid and turned by 180 degrees (leading edge along +x).

    The node order (trailing edge first, counter-clockwise) is kept: a rotation preserves it.
    """
    if not isinstance(foil, Foil):
        raise InvalidParameterError("foil", foil, "a swimopt.foil.Foil")
    cx, cy = foil.centroid
    z = foil.z_nodes - complex(cx, cy)
    # the chord line from the LE to the TE, turned to point along -x (TE behind)
    chord_dir = (foil.trailing_edge - foil.leading_edge) / abs(
        foil.trailing_edge - foil.leading_edge
    )
    z = z * (-1.0 / chord_dir)
    nodes = np.column_stack([z.real, z.imag])
    nodes[-1] = nodes[0]
    return Foil(nodes=nodes, name=foil.name)


def _polar_moment(foil: Foil) -> float:
    """Polar second moment of the enclosed area about the body-frame origin (m^4)."""
    x, y = foil.nodes[:, 0], foil.nodes[:, 1]
    x0, y0, x1, y1 = x[:-1], y[:-1], x[1:], y[1:]
    cross = x0 * y1 - x1 * y0
    ixx = np.sum(cross * (y0**2 + y0 * y1 + y1**2)) / 12.0
    iyy = np.sum(cross * (x0**2 + x0 * x1 + x1**2)) / 12.0
    return float(ixx + iyy)


@dataclass(frozen=True, kw_only=True)
class FreeSwimmer:
    """A rigid foil swimming freely under an internal torque (per unit span, SI units).

    Parameters
    ----------
    foil
        The body in any frame; it is recentred at its centroid with the leading edge along +x
        (:func:`body_frame_foil`).
    density
        Fluid density (kg/m^3), default water.
    mass
        Body mass per unit span (kg/m); ``None``: neutrally buoyant, ``density * area``.
    inertia
        Moment of inertia about the centroid per unit span (kg m); ``None``: a body of uniform
        density ``mass / area``.
    drag_coefficient
        ``C_D`` of the quadratic chordwise drag ``1/2 rho C_D l |u| u`` (based on the chord
        ``l``), >= 0.
    drag_linear
        Linear chordwise drag coefficient ``c_lin`` (N s/m^2), >= 0.
    core_radius
        Core radius of the shed vortices (m); default 5% of the chord (:data:`CORE_FRACTION`).
    wake_method
        ``"auto"``, ``"direct"`` or ``"fmm"``: wake summation of the panel solver.
    """

    foil: Foil
    density: float = WATER_DENSITY
    # None means "derive from density and the foil's area"; __post_init__ always sets a
    # float, so readers see ``float``
    mass: float = None  # type: ignore[assignment]
    inertia: float = None  # type: ignore[assignment]
    drag_coefficient: float = 0.0
    drag_linear: float = 0.0
    core_radius: float | None = None
    wake_method: str = "auto"
    body: Foil = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "body", body_frame_foil(self.foil))
        object.__setattr__(self, "density", check_positive("density", self.density))
        area = self.body.area
        if self.mass is None:
            object.__setattr__(self, "mass", self.density * area)
        else:
            object.__setattr__(self, "mass", check_positive("mass", self.mass))
        if self.inertia is None:
            object.__setattr__(self, "inertia", self.mass / area * _polar_moment(self.body))
        else:
            object.__setattr__(self, "inertia", check_positive("inertia", self.inertia))
        object.__setattr__(
            self, "drag_coefficient", check_nonnegative("drag_coefficient", self.drag_coefficient)
        )
        object.__setattr__(self, "drag_linear", check_nonnegative("drag_linear", self.drag_linear))
        if self.core_radius is None:
            object.__setattr__(self, "core_radius", CORE_FRACTION * self.body.chord)
        else:
            object.__setattr__(self, "core_radius", check_positive("core_radius", self.core_radius))
        if self.wake_method not in ("auto", "direct", "fmm"):
            raise InvalidParameterError(
                "wake_method", self.wake_method, "'auto', 'direct' or 'fmm'"
            )

    @property
    def chord(self) -> float:
        """Chord = body length (m)."""
        return self.body.chord

    @property
    def buoyancy_ratio(self) -> float:
        """``mass / (density * area)``: 1 for a neutrally buoyant body."""
        return self.mass / (self.density * self.body.area)

    def drag(self, u: float) -> float:
        """Chordwise drag force (N/m) at chordwise velocity ``u`` (m/s)."""
        return (
            -(self.drag_linear + 0.5 * self.density * self.drag_coefficient * self.chord * abs(u))
            * u
        )

    def drag_derivative(self, u: float) -> float:
        """``dD/du`` (N s/m^2)."""
        return -(self.drag_linear + self.density * self.drag_coefficient * self.chord * abs(u))

    def solver(self) -> PanelSolver:
        """A panel solver for the body (influence matrices built here)."""
        # a single pass per call: the free swimmer iterates the wake panel itself (_Stepper)
        return PanelSolver(
            self.body,
            density=self.density,
            core_radius=self.core_radius,
            wake_method=self.wake_method,
            tol=1e100,
            max_iterations=1,
        )

    def to_dict(self) -> dict:
        b = self.body
        return {
            "foil": self.foil.name,
            "n_panels": b.n_panels,
            "chord_m": self.chord,
            "width_m": float(np.ptp(b.nodes[:, 1])),
            "area_m2": b.area,
            "density_kg_m3": self.density,
            "mass_kg_per_m": self.mass,
            "inertia_kg_m": self.inertia,
            "buoyancy_ratio": self.buoyancy_ratio,
            "drag_coefficient": self.drag_coefficient,
            "drag_linear_N_s_per_m2": self.drag_linear,
            "drag_model": "D = -(c_lin + 1/2 rho C_D chord |u|) u, chordwise, at the centroid",
            "core_radius_m": self.core_radius,
            "wake_method": self.wake_method,
        }


CORE_FRACTION = 0.05
"""Default core radius of the shed vortices, as a fraction of the chord. Consecutive vortices
are shed ``|q| dt`` apart (about 2.5% of the chord at 32 steps per period on the default limit
cycle); with the panel solver's own default of 2% they do not overlap, the wake sheet is
under-resolved and the mean speed changes by 4-5% per halving of ``dt`` (0.394, 0.376, 0.360
BL/s at 16, 32, 64 steps per period, measured); with 5% the changes are 0.023 and 0.010 BL/s:
first-order convergence (0.386, 0.363, 0.353 BL/s)."""

DEFAULT_DRAG_LINEAR = 20.0
"""Linear chordwise drag of the default swimmer (N s/m^2 per unit span). The inviscid panel
method has no viscous drag; this stand-in for the drag of the yawing robot makes the velocity
transient decay over a few forcing periods (time constant ``(m + m_a,x)/c`` of about 2.3 s), as
the paper's foil does (Fig. 12a), and is linear like the sleigh's friction ``-c u_x``."""

DEFAULT_TORQUE = 8.1
"""Torque amplitude of the default forcing (N m per metre of span) at 1 Hz: about 0.385 BL/s."""


def default_swimmer(*, n_panels: int = 64, **overrides) -> FreeSwimmer:
    """The swimmer standing for the paper's robot (Sect. 3): a symmetric Joukowski foil of 36 cm
    chord and 14 cm width (``epsilon = 0.445``), neutrally buoyant in water (31.3 kg per metre of
    span), of uniform density, with the linear chordwise drag :data:`DEFAULT_DRAG_LINEAR`.

    ``overrides`` are further :class:`FreeSwimmer` fields.
    """
    n_panels = check_int("n_panels", n_panels, low=16)
    foil = joukowski_foil(epsilon=0.445, n_panels=n_panels, chord=0.36)
    overrides.setdefault("drag_linear", DEFAULT_DRAG_LINEAR)
    return FreeSwimmer(foil=foil, **overrides)


@dataclass(frozen=True, kw_only=True)
class JoukowskiSwimmer:
    """A free swimmer described by numbers: a symmetric Joukowski foil of uniform density (SI
    units, per metre of span); a problem file's ``[swimmer]`` table maps onto it by field name.
    The defaults are :func:`default_swimmer`'s robot (Sect. 3).

    Parameters
    ----------
    chord
        Chord = body length (m), > 0.
    epsilon
        Joukowski thickness parameter, in (0, 1) (0.445: 14 cm width at 36 cm chord).
    n_panels
        Panels of the body, 16 to 1024.
    density
        Fluid density (kg/m^3), > 0.
    buoyancy
        Body-to-fluid density ratio, > 0 (1: neutrally buoyant).
    drag_linear, drag_coefficient
        Chordwise drag ``-(c_lin + 1/2 rho C_D chord |u|) u``: ``c_lin`` (N s/m^2) and ``C_D``,
        both >= 0.
    core_fraction
        Core radius of the shed vortices as a fraction of the chord, in (0, 0.5] (see
        :data:`CORE_FRACTION`).
    """

    chord: float = 0.36
    epsilon: float = 0.445
    n_panels: int = 64
    density: float = WATER_DENSITY
    buoyancy: float = 1.0
    drag_linear: float = 20.0
    drag_coefficient: float = 0.0
    core_fraction: float = CORE_FRACTION

    def __post_init__(self) -> None:
        _set = partial(object.__setattr__, self)
        _set("chord", check_positive("chord", self.chord))
        eps = check_real("epsilon", self.epsilon, low=0.0, high=1.0, low_open=True, high_open=True)
        _set("epsilon", eps)
        _set("n_panels", check_int("n_panels", self.n_panels, low=16, high=1024))
        _set("density", check_positive("density", self.density))
        _set("buoyancy", check_positive("buoyancy", self.buoyancy))
        core = check_real("core_fraction", self.core_fraction, low=0.0, high=0.5, low_open=True)
        _set("core_fraction", core)
        for name in ("drag_linear", "drag_coefficient"):
            _set(name, check_nonnegative(name, getattr(self, name)))

    def build(self) -> FreeSwimmer:
        """The :class:`FreeSwimmer` (mass ``buoyancy * density * area``)."""
        foil = joukowski_foil(epsilon=self.epsilon, n_panels=self.n_panels, chord=self.chord)
        return FreeSwimmer(
            foil=foil,
            density=self.density,
            mass=self.buoyancy * self.density * foil.area,
            drag_linear=self.drag_linear,
            drag_coefficient=self.drag_coefficient,
            core_radius=self.core_fraction * self.chord,
        )


# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FreeSwimRun:
    """Time series of a free-swimming run on the step grid (SI units).

    Attributes
    ----------
    t
        Times (s), ``t[0] = 0``, ``steps_per_period`` steps per forcing period.
    u_x, v, omega
        Body-frame velocities of the centroid: chordwise (m/s, positive towards the leading
        edge), transverse (m/s), angular (rad/s, counter-clockwise).
    x, y, theta
        Centroid position (m) and heading (rad, unwrapped) in the inertial frame.
    tau, tau_feedback
        Applied torque (N per unit span... N m/m = N) and its held feedback part.
    force_x, force_y, moment, drag
        Fluid pressure force (body components, N/m), moment about the centroid (N), drag (N/m).
    te_body_vy, te_fluid_vy
        Body-frame transverse velocity of the trailing edge and of the fluid there induced by the
        free vortices (m/s) (the paper's Fig. 11); ``slip = te_body_vy - te_fluid_vy``.
    circulation
        Bound circulation (m^2/s).
    iterations
        Coupling iterations (flow solves) of each step.
    correction
        The last Newton correction of each step, relative to the velocity scales.
    n_vortices
        Free vortices after each step.
    pushed
        Vortices put back outside the body in each step (see ``_Stepper.push_out``).
    panel_limited
        1 where the wake panel sat at its angle limit in the accepted solution.
    inexact
        1 where the coupling iteration stalled at a kink of the piecewise-smooth flow step
        (the Kutta condition's fallback) and the best iterate, with a correction below 1e-2,
        was accepted (``correction`` holds it); 0 for converged steps.
    wake_z, wake_gamma
        The final wake: positions (complex, inertial, m) and circulations (m^2/s).
    Omega, steps_per_period, chord
        Forcing frequency (rad/s), steps per period, body length (m).
    swimmer
        What was simulated (its :meth:`FreeSwimmer.to_dict`).
    stats
        Wall time, solver calls, Jacobian refreshes, coupling, resume information.
    """

    t: np.ndarray
    u_x: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    tau: np.ndarray
    tau_feedback: np.ndarray
    force_x: np.ndarray
    force_y: np.ndarray
    moment: np.ndarray
    drag: np.ndarray
    te_body_vy: np.ndarray
    te_fluid_vy: np.ndarray
    circulation: np.ndarray
    iterations: np.ndarray
    correction: np.ndarray
    n_vortices: np.ndarray
    pushed: np.ndarray
    panel_limited: np.ndarray
    inexact: np.ndarray
    wake_z: np.ndarray
    wake_gamma: np.ndarray
    Omega: float
    steps_per_period: int
    chord: float
    swimmer: dict = field(default_factory=dict)
    stats: dict = field(default_factory=dict)

    SERIES = (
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
        "iterations",
        "correction",
        "n_vortices",
        "pushed",
        "panel_limited",
        "inexact",
    )

    @property
    def period(self) -> float:
        """Forcing period (s)."""
        return 2.0 * math.pi / self.Omega

    @property
    def accuracy(self) -> float:
        """The coupling's worst accepted correction over the run (dimensionless, relative to
        the velocity scales): at most ``tol`` when every step converged, at most the loose
        tolerance 1e-2 where a step was accepted at a kink (``inexact``, counted in
        ``stats["steps_inexact"]``); a step worse than that raises ``ConvergenceError``
        instead. ``nan`` for a run without steps."""
        if self.correction.size < 2:
            return math.nan
        return float(np.max(self.correction[1:]))

    @property
    def n_periods(self) -> int:
        """Whole forcing periods in the record."""
        return (self.t.size - 1) // self.steps_per_period

    @property
    def slip(self) -> np.ndarray:
        """Transverse velocity of the TE relative to the fluid there (m/s) (Fig. 11)."""
        return self.te_body_vy - self.te_fluid_vy

    @property
    def u_x_bl(self) -> np.ndarray:
        """Chordwise velocity in body lengths per second."""
        return self.u_x / self.chord

    def period_averages(self) -> PeriodAverages:
        """Averages over each whole period (eqs. (17)-(18)), the sleigh's type.

        ``t_start``, ``t_end`` (s), ``mean_velocity`` (``(n, 2)``: centroid displacement over
        the period / T, m/s), ``mean_heading`` (rad, trapezoidal mean of theta), ``mean_speed``
        (the mean velocity projected on the mean heading, m/s; divide by :attr:`chord` for
        BL/s) and ``mean_u_x`` (m/s).
        """
        return period_means(
            self.t,
            self.x,
            self.y,
            self.theta,
            self.u_x,
            samples_per_period=self.steps_per_period,
            period=self.period,
        )

    def mean_speed(self, periods: int = 1) -> float:
        """Eq. (18) averaged over the last ``periods`` whole periods (m/s)."""
        return float(np.mean(self.period_averages().mean_speed[-periods:]))

    def orbit_repeatability(self, *, relative_to: str = "magnitude") -> float:
        """Largest difference of ``(u_x, omega)`` between the last two periods, sample by sample.

        ``relative_to="magnitude"`` (default): relative to each velocity's largest magnitude over
        the last period (the orbit's extent in the velocity plane); ``"range"``: to its
        peak-to-peak range (stricter for ``u_x``, whose ``2 Omega`` oscillation is small beside
        its mean, so that a slow drift of the mean dominates).
        """
        if relative_to not in ("magnitude", "range"):
            raise InvalidParameterError("relative_to", relative_to, "'magnitude' or 'range'")
        N = self.steps_per_period
        if self.n_periods < 2:
            return math.nan
        end = self.n_periods * N
        a = slice(end - N, end)
        b = slice(end - 2 * N, end - N)
        out = 0.0
        for v in (self.u_x, self.omega):
            ref = np.ptp(v[a]) if relative_to == "range" else np.max(np.abs(v[a]))
            out = max(out, float(np.max(np.abs(v[a] - v[b]))) / max(float(ref), 1e-300))
        return out

    def to_dict(self) -> dict:
        """JSON-ready summary."""
        pa = self.period_averages() if self.n_periods >= 1 else None
        out = {
            "t_final_s": float(self.t[-1]),
            "steps": int(self.t.size - 1),
            "Omega_rad_s": self.Omega,
            "frequency_Hz": self.Omega / (2 * math.pi),
            "steps_per_period": self.steps_per_period,
            "chord_m": self.chord,
            "n_vortices": int(self.n_vortices[-1]) if self.n_vortices.size else 0,
            "swimmer": self.swimmer,
            "stats": self.stats,
        }
        if pa is not None:
            out["mean_speed_m_s"] = float(pa.mean_speed[-1])
            out["mean_speed_bl_per_s"] = float(pa.mean_speed[-1] / self.chord)
            out["mean_heading_deg"] = math.degrees(float(pa.mean_heading[-1]))
            out["orbit_repeatability"] = self.orbit_repeatability()
            out["orbit_repeatability_range"] = self.orbit_repeatability(relative_to="range")
        return out

    def save(self, directory: str | Path, name: str = "free_swim") -> Path:
        """Write ``<name>.npz`` (series and final wake) and ``<name>.json`` (summary)."""

        d = Path(directory)
        make_folder("directory", directory)
        arrays = {k: getattr(self, k) for k in self.SERIES}
        with atomic_path(d / f"{name}.npz") as tmp:
            np.savez(tmp, wake_z=self.wake_z, wake_gamma=self.wake_gamma, **arrays)
        write_json(d / f"{name}.json", self.to_dict(), default=float)
        return d / f"{name}.npz"

    # ------------------------------------------------------------------ plots
    def plot(self, ax=None, *, periods: int | None = None):
        """The velocity portrait ``(u_x in BL/s, omega in deg/s)`` (Figs. 7, 12b)."""
        fig, ax = _fig_ax(ax)
        n0 = 0 if periods is None else max(0, self.t.size - 1 - periods * self.steps_per_period)
        ax.plot(self.u_x_bl[n0:], np.degrees(self.omega[n0:]), lw=0.8)
        ax.set_xlabel("u_x [BL/s]")
        ax.set_ylabel("omega [deg/s]")
        return fig

    def plot_slip(self, ax=None, *, periods: int = 3):
        """Transverse velocity of the TE and of the fluid there over the last periods (Fig. 11)."""
        fig, ax = _fig_ax(ax)
        n0 = max(0, self.t.size - 1 - periods * self.steps_per_period)
        t = self.t[n0:]
        ax.plot(t, self.te_body_vy[n0:] / self.chord, "r-", label="trailing edge")
        ax.plot(t, self.te_fluid_vy[n0:] / self.chord, "b--", label="fluid at the TE (wake)")
        ax.plot(t, self.slip[n0:] / self.chord, "k:", label="difference (slip)")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("transverse velocity [BL/s]")
        ax.legend(fontsize=8)
        return fig

    def plot_wake(self, ax=None, *, last_chords: float | None = 3.0):
        """The foil and its point-vortex wake at the end of the run (Fig. 10)."""
        fig, ax = _fig_ax(ax)
        body = self.stats.get("body_nodes")
        zc = complex(self.x[-1], self.y[-1])
        e = np.exp(1j * self.theta[-1])
        z = self.wake_z
        g = self.wake_gamma
        if last_chords is not None and z.size:
            keep = np.abs(z - zc) < last_chords * self.chord
            z, g = z[keep], g[keep]
        if z.size:
            gmax = float(np.max(np.abs(g))) or 1.0
            ax.scatter(
                (z.real - zc.real) * 100,
                (z.imag - zc.imag) * 100,
                c=g,
                cmap="coolwarm",
                vmin=-gmax,
                vmax=gmax,
                s=3,
            )
        if body is not None:
            zb = (np.asarray(body[0]) + 1j * np.asarray(body[1])) * e
            ax.fill(zb.real * 100, zb.imag * 100, color="0.6")
        ax.set_aspect("equal")
        ax.set_xlabel("X - X_c [cm]")
        ax.set_ylabel("Y - Y_c [cm]")
        return fig


def _fig_ax(ax: Axes | None) -> tuple[Figure | SubFigure, Axes]:
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(figsize=(5, 4))
        return fig, ax
    return ax.figure, ax


# ----------------------------------------------------------------------------------------------
class _Stepper:
    """One strongly coupled step of body and flow (see the module docstring).

    Unknowns ``X = (u, v, omega, Re wp, Im wp)``: the body velocities at the new time and the
    wake panel ``wp`` (body frame). The panel solver is run as a single pass with the given
    wake panel (its own fixed-point iteration on the panel is switched off: from rest, with no
    through-flow at the trailing edge, that plain iteration oscillates without converging),
    and the panel's consistency ``wp = q_mid dt`` (eq. 33) joins the body equations in one
    quasi-Newton iteration with a finite-difference Jacobian, refreshed when the iteration
    slows and updated by Broyden's rule in between.
    """

    def __init__(
        self,
        swimmer: FreeSwimmer,
        solver: PanelSolver,
        dt: float,
        *,
        tol: float,
        max_iterations: int,
        Omega: float,
        coupling: str,
        max_panel_angle_deg: float = 60.0,
        far_wake_every: int = 1,
        steps_per_period: int | None = None,
    ) -> None:
        self.sw = swimmer
        self.solver = solver
        self.dt = dt
        self.tol = tol
        self.max_iter = max_iterations
        self.coupling = coupling
        U = swimmer.chord * Omega
        self.scale = np.array([U, U, Omega, U * dt, U * dt])
        self.J: np.ndarray | None = None
        # the Jacobian of each phase of the forcing, kept from one period to the next (None:
        # only the last step's); Broyden-refined at every visit, see step()
        self.J_phase = (
            np.full((steps_per_period, 5, 5), np.nan)
            if steps_per_period is not None and coupling == "strong"
            else None
        )
        self.body = solver.foil
        self.push_offset = 0.25 * solver.core_radius
        self.min_len = 1e-9 * swimmer.chord
        self.max_panel_angle = math.radians(max_panel_angle_deg)
        self.loose_tol = 1e-2
        self.inexact = False
        self.panel_limited = False
        self.last_pushed = 0
        self.jacobian_evaluations = 0
        self.solver_calls = 0
        # the trial passes of the strong coupling need only the loads: the free vortices'
        # convection velocities (their mutual induction and the body's panels at each of them,
        # the cost that grows with the wake) are computed once, for the accepted pass
        self.convect_trials = coupling != "strong"
        # the strong coupling's accepted pass: the old wake's self-induction held between
        # refreshes every far_wake_every steps (HeldMutualInduction), the rest exact
        self.mutual = (
            HeldMutualInduction(
                solver.core_radius,
                every=far_wake_every,
                active=FAR_WAKE_ACTIVE,
                method=solver.wake_method,
                fmm_threshold=solver.fmm_threshold,
            )
            if coupling == "strong"
            else None
        )
        self._chord = swimmer.chord  # a Foil property recomputed on each access
        self.te_bisector = solver.foil.te_bisector  # likewise

    def state(self) -> dict[str, np.ndarray]:
        """What a checkpoint must hold beyond the last Jacobian to continue bit for bit: the
        Jacobians of the phases and the held wake induction."""
        out = {} if self.mutual is None else self.mutual.state()
        if self.J_phase is not None:
            out["J_phase"] = self.J_phase.copy()
        return out

    def restore(self, state: dict[str, np.ndarray]) -> None:
        """Continue from :meth:`state` (as read from a checkpoint)."""
        if self.mutual is not None and "held_velocity" in state:
            self.mutual.restore(state)
        if self.J_phase is not None and "J_phase" in state:
            self.J_phase = np.array(state["J_phase"], dtype=float)

    def pose(
        self, pose_prev: tuple[float, float, float], V_prev: np.ndarray, V: np.ndarray
    ) -> tuple[float, float, float]:
        """Trapezoidal pose update: ``(x, y, theta)`` at the new time."""
        x0, y0, th0 = pose_prev
        th = th0 + 0.5 * self.dt * (V_prev[2] + V[2])
        v0 = complex(V_prev[0], V_prev[1]) * np.exp(1j * th0)
        v1 = complex(V[0], V[1]) * np.exp(1j * th)
        zc = complex(x0, y0) + 0.5 * self.dt * (v0 + v1)
        return zc.real, zc.imag, th

    def push_out(self, flow: FlowState, kin: BodyKinematics) -> tuple[FlowState, int]:
        """Free vortices that the convection of the coming step would carry into the body are
        put back just outside it instead (the nearest surface point plus ``push_offset`` along
        its normal), by changing their convection velocity for this step only.

        A swinging cusp sweeps over its freshly shed vortices; the inviscid model has no
        mechanism that keeps them out (a vortex inside the body would falsify the no-through-flow
        condition), so they are reflected to the surface, the usual remedy; circulation is kept,
        so Kelvin's theorem still holds. The count is recorded per step (``FreeSwimRun.pushed``).
        """
        if flow.wake_z.size == 0:
            return flow, 0
        dt = self.dt
        zwb = kin.to_body(flow.wake_z + dt * flow.wake_velocity)
        inside = self.body.contains(zwb)
        if not inside.any():
            return flow, 0
        idx = np.flatnonzero(inside)
        p = zwb[idx][:, None]
        a = self.body.z_nodes[None, :-1]
        ab = np.diff(self.body.z_nodes)[None, :]
        s = np.clip(((p - a) * np.conj(ab)).real / np.abs(ab) ** 2, 0.0, 1.0)
        q = a + s * ab
        j = np.argmin(np.abs(p - q), axis=1)
        rows = np.arange(idx.size)
        p_new = q[rows, j] + self.body.normals[j] * self.push_offset
        still = self.body.contains(p_new)
        if still.any():  # inside the thin cusp from the other side: go further out
            p_new[still] = q[rows, j][still] + self.body.normals[j][still] * 4 * self.push_offset
        vel = flow.wake_velocity.copy()
        vel[idx] = (kin.to_inertial(p_new) - flow.wake_z[idx]) / dt
        return replace(flow, wake_velocity=vel), int(idx.size)

    def evaluate(
        self,
        flow: FlowState,
        t: float,
        pose_prev: tuple[float, float, float],
        V_prev: np.ndarray,
        X: np.ndarray,
        tau: float,
    ) -> tuple[np.ndarray, FlowState, StepLoads, tuple[float, float, float]]:
        """One flow pass with trial unknowns ``X``; returns ``(R, new_flow, loads, pose)``."""
        dt = self.dt
        V = X[:3]
        wp = complex(X[3], X[4])
        x, y, th = self.pose(pose_prev, V_prev, V)
        dV = (V - V_prev) / dt
        # finite trial values skip the per-field checks (a tenth of a flow solve); others get
        # them, and their named error
        make = BodyKinematics.trusted if np.all(np.isfinite(X)) else BodyKinematics
        kin = make(
            t=t, x=x, y=y, theta=th, u=V[0], v=V[1], omega=V[2], du=dV[0], dv=dV[1], domega=dV[2]
        )
        flow, pushed = self.push_out(flow, kin)
        self.last_pushed = pushed
        new_flow, loads = self.solver.advance(
            replace(flow, wake_panel=wp), kin, dt, convect=self.convect_trials
        )
        self.solver_calls += 1
        R = np.empty(5)
        R[:3] = self.residual(V, V_prev, loads, tau)
        d = self.panel_defect(new_flow, kin, wp, loads.panel_flow)
        R[3], R[4] = d.real, d.imag
        return R, new_flow, loads, (x, y, th)

    def panel_defect(
        self,
        new_flow: FlowState,
        kin: BodyKinematics,
        wp: complex,
        q_mid: complex = complex(math.nan, math.nan),
    ) -> complex:
        """``q_mid dt - wp``: eq. (33) at the wake panel's midpoint (the solver's own update).

        ``q_mid``: the relative velocity there if the flow pass computed it for this panel
        (:attr:`StepLoads.panel_flow`, the same sum bit for bit); NaN: evaluated here.
        """
        s = self.solver
        if math.isfinite(q_mid.real):
            q = q_mid
        else:
            zm = s.z_te + 0.5 * wp
            vm = s._panels_at_point(zm, new_flow.sigma, new_flow.gamma)
            if new_flow.wake_z.size > 1:  # the free vortices before this step's shedding
                zwb = kin.to_body(new_flow.wake_z[:-1])
                vm += point_velocity(zm, zwb, new_flow.wake_gamma[:-1], s.core_radius)
            q = complex(vm - kin.point_velocity(zm))
        # eq. (33) with the panel's angle to the TE bisector limited to +-max_panel_angle: when
        # the relative flow at the TE is transverse (a body turning from rest) the plain
        # eq. (33) has no fixed point (the panel swings round the cusp); on a swimming limit
        # cycle the limit is not reached (the statistics count the steps where it is)
        b = self.te_bisector
        ang = math.atan2((q * np.conj(b)).imag, (q * np.conj(b)).real)
        lim = self.max_panel_angle
        self.panel_limited = abs(ang) > lim
        ang = min(max(ang, -lim), lim)
        wp_new = max(abs(q) * self.dt, self.min_len) * b * complex(math.cos(ang), math.sin(ang))
        return complex(wp_new - wp)

    def accepted(self, new_flow: FlowState) -> FlowState:
        """The accepted pass's flow, with the convection velocities the trial passes skip."""
        if self.convect_trials:
            return new_flow
        return self.solver.with_convection(new_flow, mutual=self.mutual)

    def drag(self, u: float) -> float:
        """:meth:`FreeSwimmer.drag` with the chord looked up once."""
        sw = self.sw
        return -(sw.drag_linear + 0.5 * sw.density * sw.drag_coefficient * self._chord * abs(u)) * u

    def residual(self, V, V_prev, loads: StepLoads, tau: float) -> np.ndarray:
        m, I, dt = self.sw.mass, self.sw.inertia, self.dt
        F = loads.force_body
        return np.array(
            [
                m * ((V[0] - V_prev[0]) / dt - V[1] * V[2]) - F.real - self.drag(V[0]),
                m * ((V[1] - V_prev[1]) / dt + V[0] * V[2]) - F.imag,
                I * (V[2] - V_prev[2]) / dt - loads.moment - tau,
            ]
        )

    def jacobian(
        self,
        flow: FlowState,
        t: float,
        pose_prev: tuple[float, float, float],
        V_prev: np.ndarray,
        X: np.ndarray,
        tau: float,
        *,
        R0: np.ndarray,
    ) -> np.ndarray:
        """Forward-difference Jacobian ``dR/dX`` (five flow passes)."""
        J = np.empty((5, 5))
        for j in range(5):
            h = 1e-7 * max(self.scale[j], abs(X[j])) if j >= 3 else 1e-7 * self.scale[j]
            Xj = X.copy()
            Xj[j] += h
            Rj, _, _, _ = self.evaluate(flow, t, pose_prev, V_prev, Xj, tau)
            J[:, j] = (Rj - R0) / h
        self.jacobian_evaluations += 1
        return J

    def step(
        self,
        flow: FlowState,
        t: float,
        *,
        pose_prev: tuple[float, float, float],
        V_prev: np.ndarray,
        V_guess: np.ndarray,
        tau: float,
        loads_prev: StepLoads | None,
        wp_guess: complex | None = None,
    ) -> tuple[np.ndarray, FlowState, StepLoads, tuple[float, float, float], int, float]:
        """Solve the step; returns ``(V, new_flow, loads, pose, iterations, correction)``."""
        wp0 = flow.wake_panel if wp_guess is None else wp_guess
        if wp0 == 0:  # first step: along the TE bisector, the relative speed of the TE
            s = self.solver
            vte = complex(V_guess[0], V_guess[1]) + 1j * V_guess[2] * s.z_te
            wp0 = s.foil.te_bisector * max(abs(vte), self.min_len / self.dt) * self.dt
        if self.coupling == "explicit":
            # loosely coupled: the body sees the fluid force of the previous step
            m, I, dt = self.sw.mass, self.sw.inertia, self.dt
            Fp = 0j if loads_prev is None else loads_prev.force_body
            Mp = 0.0 if loads_prev is None else loads_prev.moment
            u, v, w = V_prev
            V = np.array(
                [
                    u + dt / m * (Fp.real + self.sw.drag(u)) + dt * v * w,
                    v + dt / m * Fp.imag - dt * u * w,
                    w + dt / I * (Mp + tau),
                ]
            )
            X = np.array([*V, wp0.real, wp0.imag])
            for _ in range(self.max_iter):  # the wake panel alone, relaxed fixed point
                R, new_flow, loads, pose = self.evaluate(flow, t, pose_prev, V_prev, X, tau)
                if abs(complex(R[3], R[4])) <= self.tol * self.scale[3]:
                    break
                X[3:] += 0.5 * R[3:]
            return V, new_flow, loads, pose, 1, 0.0
        X = np.array([*V_guess, wp0.real, wp0.imag], dtype=float)
        phase = None
        if self.J_phase is not None:
            phase = (flow.step + 1) % self.J_phase.shape[0]
            if not np.isnan(self.J_phase[phase, 0, 0]):
                self.J = self.J_phase[phase].copy()
        corr = math.inf
        best = (math.inf, X)
        R_old = X_old = None
        refreshed = False
        self.inexact = False
        for it in range(1, self.max_iter + 1):
            R, new_flow, loads, pose = self.evaluate(flow, t, pose_prev, V_prev, X, tau)
            if not np.all(np.isfinite(R)):
                raise SimulationError("non-finite coupling residual", time=t, step=flow.step + 1)
            if self.J is None:
                self.J = self.jacobian(flow, t, pose_prev, V_prev, X, tau, R0=R)
                refreshed = True
            elif R_old is not None:  # Broyden's rank-one update on the last secant
                s_ = X - X_old
                y_ = R - R_old
                ss = float(s_ @ (s_ / self.scale**2))
                if ss > 0:
                    self.J = self.J + np.outer(y_ - self.J @ s_, s_ / self.scale**2) / ss
            dX = -np.linalg.solve(self.J, R)
            corr = float(np.max(np.abs(dX) / self.scale))
            if corr <= self.tol:
                if phase is not None and self.J_phase is not None:  # phase set: J_phase kept
                    self.J_phase[phase] = self.J
                return X[:3].copy(), self.accepted(new_flow), loads, pose, it, corr
            if corr < best[0]:
                best = (corr, X.copy())
            if it % 6 == 0 and not (refreshed and it < 12):  # slow: a fresh Jacobian
                self.J = self.jacobian(flow, t, pose_prev, V_prev, X, tau, R0=R)
                dX = -np.linalg.solve(self.J, R)
                refreshed = True
            R_old, X_old = R, X
            X = X + dX
        if best[0] <= self.loose_tol:
            # the flow step is only piecewise smooth in the unknowns (the Kutta condition's
            # fallback when no root lets the flow leave both sides, the panel's angle limit):
            # at a kink there may be no exact root; accept the best iterate, flagged
            self.inexact = True
            X = best[1]
            R, new_flow, loads, pose = self.evaluate(flow, t, pose_prev, V_prev, X, tau)
            return X[:3].copy(), self.accepted(new_flow), loads, pose, self.max_iter + 1, best[0]
        raise ConvergenceError(
            f"fluid-body coupling at t={t:.6g} s (step {flow.step + 1})",
            status=f"not converged after {self.max_iter} iterations, last correction {corr:.3g}",
            hint="reduce the time step (steps_per_period) or raise max_iterations",
        )


def _check_controller(controller) -> None:
    for attr in ("Omega", "sample_time", "command", "reset"):
        if not hasattr(controller, attr):
            raise InvalidParameterError(
                "controller",
                controller,
                "an object with the controller interface of swimopt.torque",
            )


@dataclass(frozen=True, kw_only=True)
class FreeSwimSettings:
    """The method options of a free-swimming run (:func:`simulate_free`), validated once.

    A problem file's ``[foil]`` table maps onto it (and onto :class:`FoilRunSettings`, which
    adds the run's length and its fit) by field name.

    Parameters
    ----------
    steps_per_period
        Time steps per forcing period ``2 pi / controller.Omega``, >= 8.
    coupling
        ``"strong"`` (default: iterated to convergence within each step; the trial passes
        compute the loads only, the far wake at the body through an expansion built once a
        step, and the accepted pass gets the free vortices' convection velocities; the
        iteration starts from a quartic predictor and the Jacobian of the same phase one
        period earlier, see the module docstring), ``"legacy"`` (the strong coupling as before
        issue 14: every trial pass a full flow step, a quadratic predictor, the last step's
        Jacobian, the full convection sum at every step; the benchmark's baseline) or
        ``"explicit"`` (loosely coupled; unstable for a neutrally buoyant body, kept for
        demonstration). Strong and legacy solve the same equations to ``tol``; their results
        differ by what ``tol`` itself allows after the wake has amplified it: on a 20 s
        maneuver with a 90 degree turn, mean speed (last period) 6e-4 to 7e-4 relative and
        final heading 0.04 degree apart at ``tol=1e-8``, but 9e-5 and 0.003 degree at
        ``tol=1e-10``; the legacy coupling alone at ``1e-8`` and ``1e-10`` differs by 1e-4
        and 0.03 degree (measured); over the 70 s maneuver see :data:`STRONG_TOL`.
    tol
        Convergence tolerance of the coupling iteration on the Newton correction, relative to
        the velocity scales ``chord * Omega`` and ``Omega`` (dimensionless), in (0, 1e-2];
        ``None``: the coupling's own
        (:attr:`~swimopt.foil.free_swimming.FreeSwimSettings.coupling_tol`:
        :data:`STRONG_TOL` for the strong coupling, 1e-8, as before issue 22, for the
        others).
    max_iterations
        Coupling iterations allowed per step, >= 2.
    far_wake_every
        Strong coupling: steps between full summations of the old wake's self-induction
        (:class:`~swimopt.foil.wake.HeldMutualInduction`; 1: the full sum at every step);
        >= 1. With 8 (default) the 20 s maneuver's mean speed moved by 8e-5 relative and its
        final heading by 0.003 degree against 1 (measured).
    checkpoint_every
        Simulated time (s) between checkpoints (rounded to whole steps, > 0), when the run is
        given a store; ``None``: every 10 forcing periods.
    """

    steps_per_period: int = 32
    coupling: str = "strong"
    tol: float | None = None
    max_iterations: int = 30
    far_wake_every: int = 8
    checkpoint_every: float | None = None

    def __post_init__(self) -> None:
        _set = partial(object.__setattr__, self)
        _set("steps_per_period", check_int("steps_per_period", self.steps_per_period, low=8))
        if self.coupling not in COUPLINGS:
            raise InvalidParameterError("coupling", self.coupling, f"one of {COUPLINGS}")
        if self.tol is not None:
            _set("tol", check_real("tol", self.tol, low=0.0, high=1e-2, low_open=True))
        _set("max_iterations", check_int("max_iterations", self.max_iterations, low=2))
        _set("far_wake_every", check_int("far_wake_every", self.far_wake_every, low=1))
        if self.checkpoint_every is not None:
            _set("checkpoint_every", check_positive("checkpoint_every", self.checkpoint_every))

    @property
    def coupling_tol(self) -> float:
        """The tolerance the coupling runs with: ``tol``, or the coupling's default (the strong
        coupling's steps are cheap enough to converge further)."""
        if self.tol is not None:
            return self.tol
        return STRONG_TOL if self.coupling == "strong" else 1e-8

    def free_swim(self) -> FreeSwimSettings:
        """These options alone, as a :class:`FreeSwimSettings` (for a subclass's instance)."""
        names = [f.name for f in fields(FreeSwimSettings)]
        return FreeSwimSettings(**{n: getattr(self, n) for n in names})


@dataclass(frozen=True, kw_only=True)
class FoilRunSettings(FreeSwimSettings):
    """A run of the free swimmer from rest under ``A cos(Omega t)`` and the fit of its limit
    cycle (:func:`swim_from_rest`; kind ``foil``): the options of :class:`FreeSwimSettings`
    and

    Parameters
    ----------
    periods
        Forcing periods of the run, >= ``fit_periods + 2``.
    fit_periods
        Whole periods at the end of the run that are fitted, >= 2.
    harmonics
        ``K`` of the fit, 1 to 10 (1: the paper's five balance equations).
    """

    periods: int = 30
    fit_periods: int = 4
    harmonics: int = 1

    def __post_init__(self) -> None:
        super().__post_init__()
        _set = partial(object.__setattr__, self)
        _set("fit_periods", check_int("fit_periods", self.fit_periods, low=2))
        _set("periods", check_int("periods", self.periods, low=self.fit_periods + 2))
        _set("harmonics", check_int("harmonics", self.harmonics, low=1, high=10))


def simulate_free(
    swimmer: FreeSwimmer,
    controller: Controller,
    t_final: float,
    settings: FreeSwimSettings | None = None,
    *,
    store: CheckpointStore | None = None,
    resume: bool = False,
    stop_after: int | None = None,
    progress: bool = False,
    checkpoint_dir: str | Path | None = None,
    **shorthand: Any,
) -> FreeSwimRun:
    """Simulate the free swimmer from rest under a torque law.

    Parameters
    ----------
    swimmer
        The body (:class:`FreeSwimmer`).
    controller
        Any object with the controller interface of :mod:`swimopt.torque` (``Omega``,
        ``sample_time``, ``reset()``, ``command(PlantState) -> TorqueCommand``). It is called at
        ``t = 0`` and every ``sample_time`` (a whole number of time steps) with the state at that
        instant; its command is held until the next sample.
    t_final
        Duration (s), > 0; the run ends at the first step at or after it.
    settings
        The method's options (:class:`FreeSwimSettings`, or a subclass whose free-swimming
        fields are used); its fields may also be given as keywords (``steps_per_period=16``).
    store
        Where checkpoints go (:class:`~swimopt._checkpoint.CheckpointStore`, key
        ``free_swim_checkpoint.npz``), every ``settings.checkpoint_every``; ``None``: none.
    resume
        Continue from the checkpoint in ``store`` if one exists for the same swimmer,
        controller and settings (the controller is rebuilt by replaying its recorded samples).
    stop_after
        Stop (as if interrupted) after this many steps of this call, writing a checkpoint first;
        for tests of the resume path.
    progress
        Show a tqdm progress bar.
    checkpoint_dir
        Deprecated (use ``store``): a folder, as ``store=DirectoryStore(checkpoint_dir)``.

    Returns
    -------
    FreeSwimRun

    Raises
    ------
    InvalidParameterError
        For bad arguments (named), or a checkpoint that does not match the run.
    ConvergenceError
        When the coupling iteration of a step fails to converge.
    SimulationError
        When the flow solver detects a vortex inside the body or a non-finite value.
    """
    s = resolve_settings(FreeSwimSettings, settings, shorthand, caller="simulate_free")
    if checkpoint_dir is not None:
        warnings.warn(
            "simulate_free(checkpoint_dir=...) is deprecated: pass store=DirectoryStore(folder)",
            DeprecationWarning,
            stacklevel=2,
        )
        store = store if store is not None else DirectoryStore(checkpoint_dir)
    cfg = _free_settings(
        swimmer, controller, t_final, s, store=store, resume=resume, stop_after=stop_after
    )
    wall = _time.perf_counter()
    stepper, loop = _start(cfg, swimmer, controller)
    k0 = loop.k

    def step(k: int) -> bool:
        _advance(loop, stepper, cfg, swimmer, k)
        return _after_step(loop, cfg, controller, stepper, k + 1)

    k = run_steps(step, cfg.n_steps, start=k0, progress=progress, desc="free swimmer")
    wall = _time.perf_counter() - wall
    stats = _free_stats(cfg, stepper, loop, k, wall=wall, swimmer=swimmer, controller=controller)
    return FreeSwimRun(
        **loop.rec.arrays(k + 1),
        wake_z=loop.flow.wake_z.copy(),
        wake_gamma=loop.flow.wake_gamma.copy(),
        Omega=cfg.Omega,
        steps_per_period=s.steps_per_period,
        chord=swimmer.chord,
        swimmer=swimmer.to_dict(),
        stats=stats,
    )


def swim_from_rest(
    swimmer: FreeSwimmer,
    torque: CosineTorque,
    settings: FoilRunSettings | None = None,
    *,
    store: CheckpointStore | None = None,
    resume: bool = False,
    progress: bool = False,
    **shorthand: Any,
) -> FreeSwimRun:
    """The free swimmer from rest under ``torque = A cos(Omega t)`` for ``settings.periods``
    forcing periods (:func:`simulate_free` with an open loop; paper, Sect. 4).

    Parameters
    ----------
    swimmer
        The body.
    torque
        The forcing (``A`` in N m per metre of span, ``Omega`` in rad/s).
    settings
        :class:`FoilRunSettings` (or keywords of its fields).
    store, resume, progress
        As in :func:`simulate_free`.
    """
    s = resolve_settings(FoilRunSettings, settings, shorthand, caller="swim_from_rest")
    if not isinstance(torque, CosineTorque):
        raise InvalidParameterError("torque", torque, "a swimopt CosineTorque")
    ctrl = OpenLoop(A=torque.A, Omega=torque.Omega)
    t_final = s.periods * 2 * math.pi / torque.Omega
    return simulate_free(
        swimmer, ctrl, t_final, s.free_swim(), store=store, resume=resume, progress=progress
    )


def _advance(
    loop: _Loop, stepper: _Stepper, cfg: _FreeSettings, swimmer: FreeSwimmer, k: int
) -> None:
    """The coupled step from ``t_k`` to ``t_{k+1}``, recorded into ``loop``."""
    t = (k + 1) * cfg.dt
    tau = float(loop.cmd(t))
    guess = _predict_velocities(loop, k, cfg.dt, tau, swimmer.inertia, cfg.Omega)
    wp_guess = loop.panel.next(loop.flow.wake_panel, k)
    V, flow_new, loads, pose_new, it, corr = stepper.step(
        loop.flow,
        t,
        pose_prev=loop.pose,
        V_prev=loop.V_prev,
        V_guess=guess,
        tau=tau,
        loads_prev=loop.loads_prev,
        wp_guess=wp_guess,
    )
    if not np.all(np.isfinite(V)) or np.max(np.abs(V) / stepper.scale[:3]) > 1e3:
        raise SimulationError(
            f"the body velocity diverged (u, v, omega) = {tuple(V)} (coupling={stepper.coupling})",
            time=t,
            step=k + 1,
        )
    loop.rec.store(
        k + 1,
        StepEntry(
            t=t,
            V=V,
            pose=pose_new,
            tau=tau,
            tau_feedback=loop.cmd.offset,
            loads=loads,
            drag=swimmer.drag(V[0]),
            circulation=stepper.solver.bound_circulation(flow_new),
            iterations=it,
            correction=corr,
            n_vortices=flow_new.n_vortices,
            pushed=stepper.last_pushed,
            panel_limited=stepper.panel_limited,
            inexact=stepper.inexact,
        ),
    )
    loop.V_prev2, loop.V_prev, loop.pose = loop.V_prev, V, pose_new
    loop.flow, loop.loads_prev = flow_new, loads


def _start(
    cfg: _FreeSettings, swimmer: FreeSwimmer, controller: Controller
) -> tuple[_Stepper, _Loop]:
    """The coupled stepper and the loop state: fresh, or from the checkpoint."""
    solver = swimmer.solver()
    s = cfg.options
    stepper = _Stepper(
        swimmer,
        solver,
        cfg.dt,
        tol=cfg.tol,
        max_iterations=s.max_iterations,
        Omega=cfg.Omega,
        coupling=s.coupling,
        far_wake_every=s.far_wake_every,
        steps_per_period=s.steps_per_period,
    )
    controller.reset()
    if cfg.resume and cfg.store is not None and cfg.store.read(ckpt.FILE_NAME) is not None:
        loop = _resumed_loop(cfg, controller, stepper)
    else:
        loop = _fresh_loop(cfg, controller, solver)
    if not isinstance(loop.cmd, TorqueCommand):
        raise InvalidParameterError(
            "controller.command", loop.cmd, "a swimopt.torque.TorqueCommand"
        )
    return stepper, loop


@dataclass(frozen=True)
class _FreeSettings:
    """What a free-swimming run derives from its validated inputs."""

    options: FreeSwimSettings
    dt: float
    n_steps: int
    Omega: float
    tol: float
    sample_every: int | None
    every_steps: int
    stop_after: int | None
    store: CheckpointStore | None
    resume: bool
    settings: dict  # what a checkpoint must match


def _sample_every(controller: Controller, dt: float) -> int | None:
    """The controller's sample time in whole steps (None: a continuous law)."""
    if controller.sample_time is None:
        return None
    ts = check_positive("controller.sample_time", controller.sample_time)
    sample_every = round(ts / dt)
    if sample_every < 1 or abs(sample_every * dt - ts) > 1e-9 * ts:
        raise InvalidParameterError(
            "controller.sample_time",
            ts,
            f"a whole number of time steps dt = T/steps_per_period = {dt:.6g} s",
        )
    return sample_every


def _free_settings(
    swimmer: FreeSwimmer,
    controller: Controller,
    t_final: float,
    s: FreeSwimSettings,
    *,
    store: CheckpointStore | None,
    resume: bool,
    stop_after: int | None,
) -> _FreeSettings:
    """Validate the inputs of :func:`simulate_free` (named errors) and derive the step."""
    if not isinstance(swimmer, FreeSwimmer):
        raise InvalidParameterError("swimmer", swimmer, "a FreeSwimmer")
    _check_controller(controller)
    t_final = check_positive("t_final", t_final)
    Omega = check_positive("controller.Omega", controller.Omega)
    dt = 2.0 * math.pi / Omega / s.steps_per_period
    if stop_after is not None:
        stop_after = check_int("stop_after", stop_after, low=1)
    if s.checkpoint_every is None:
        every_steps = 10 * s.steps_per_period
    else:
        every_steps = max(1, round(s.checkpoint_every / dt))
    store = as_store(store)
    check_bool("resume", resume)  # "no" was read as True
    if resume and store is None:
        raise InvalidParameterError("store", None, "a CheckpointStore when resume=True")
    tol = s.coupling_tol
    settings = {
        "dt": dt,
        "steps_per_period": s.steps_per_period,
        "coupling": s.coupling,
        "tol": tol,
        "Omega": Omega,
        "swimmer": swimmer.to_dict(),
        "controller": repr(controller),
        "far_wake_every": s.far_wake_every,
    }
    check_steps(t_final / dt, t_final, dt)
    return _FreeSettings(
        options=s,
        dt=dt,
        n_steps=math.ceil(t_final / dt - 1e-9),
        Omega=Omega,
        tol=tol,
        sample_every=_sample_every(controller, dt),
        every_steps=every_steps,
        stop_after=stop_after,
        store=store,
        resume=resume,
        settings=settings,
    )


@dataclass
class _Loop:
    """The mutable state of the free swimmer's loop between steps."""

    flow: FlowState
    V_prev: np.ndarray
    V_prev2: np.ndarray
    pose: tuple
    k: int
    rec: FreeSwimRecord
    samples: list
    cmd: TorqueCommand
    panel: PanelExtrapolation
    loads_prev: StepLoads | None = None
    resumed_from: int | None = None
    done_here: int = 0
    order: int = 2  # of the velocity predictor
    period: int | None = None  # steps per period of the periodic predictor (None: off)


def _orders(cfg: _FreeSettings) -> tuple[int, int]:
    """Degrees of the velocity and wake-panel predictors: :data:`PREDICTOR_ORDER` for the
    strong coupling, the quadratic and linear ones of before for the legacy coupling."""
    if cfg.settings["coupling"] == "strong":
        return PREDICTOR_ORDER, PREDICTOR_ORDER
    return 2, 1


def _period(cfg: _FreeSettings) -> int | None:
    """Steps per period for the strong coupling's periodic predictor; None for the others."""
    return cfg.settings["steps_per_period"] if cfg.settings["coupling"] == "strong" else None


def _panel_predictor(
    cfg: _FreeSettings, previous: complex = 0j, history: tuple[complex, ...] = ()
) -> PanelExtrapolation:
    """The wake panel's predictor of the coupling (periodic for the strong one)."""
    period = _period(cfg)
    if period is None:
        return PanelExtrapolation(previous, order=_orders(cfg)[1], history=history)
    return PanelExtrapolation(
        previous,
        order=PERIODIC_PREDICTOR_ORDER,
        history=history,
        period=period,
        fallback_order=_orders(cfg)[1],
    )


def _fresh_loop(cfg: _FreeSettings, controller, solver: PanelSolver) -> _Loop:
    """From rest at ``t = 0``: the controller's first command, the record's first entry."""
    rec = FreeSwimRecord(cfg.n_steps)
    st0 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    cmd = controller.command(PlantState(*st0))
    if isinstance(cmd, TorqueCommand):
        rec.set_initial(cmd)
    return _Loop(
        flow=solver.initial_state(BodyKinematics(t=0.0)),
        V_prev=np.zeros(3),
        V_prev2=np.zeros(3),
        pose=(0.0, 0.0, 0.0),
        k=0,
        rec=rec,
        samples=[st0],
        cmd=cmd,
        panel=_panel_predictor(cfg),
        order=_orders(cfg)[0],
        period=_period(cfg),
    )


def _resumed_loop(cfg: _FreeSettings, controller: Controller, stepper: _Stepper) -> _Loop:
    """From the checkpoint: the controller rebuilt by replaying its recorded samples."""
    assert cfg.store is not None  # _start resumes only from a store holding the checkpoint
    ck = ckpt.load(cfg.store, cfg.settings)
    stepper.J = ck.J
    stepper.restore(ck.extra)
    rec = ck.rec
    rec.grow(cfg.n_steps + 1)
    cmd = None
    for st_k in ck.samples:  # replay the controller's history to rebuild its internal state
        cmd = controller.command(PlantState(*st_k))
    if cmd is None:
        raise InvalidParameterError(
            "checkpoint", f"{cfg.store!r}[{ckpt.FILE_NAME!r}]", "a checkpoint with samples"
        )
    stepper.jacobian_evaluations = int(rec.meta.get("jacobian_evaluations", 0))
    stepper.solver_calls = int(rec.meta.get("solver_calls", 0))
    history = tuple(complex(*h) for h in rec.meta.get("wp_history", ()))
    panel = _panel_predictor(cfg, complex(*rec.meta.get("wp_prev", (0.0, 0.0))), history)
    return _Loop(
        flow=ck.flow,
        V_prev=ck.V_prev,
        V_prev2=ck.V_prev2,
        pose=ck.pose,
        k=ck.k,
        rec=rec,
        samples=ck.samples,
        cmd=cmd,
        panel=panel,
        resumed_from=ck.k,
        order=_orders(cfg)[0],
        period=_period(cfg),
    )


def _predict_velocities(
    loop: _Loop, k: int, dt: float, tau: float, inertia: float, Omega: float
) -> np.ndarray:
    """First guess of the body velocities at step ``k + 1``: the periodic predictor
    (:data:`PERIODIC_PREDICTOR_ORDER`) once a period and three steps are done, if
    ``loop.period`` is set; else the polynomial extrapolation of degree ``loop.order`` (fewer
    after the first steps) of the last steps; from rest the torque's impulse."""
    N = loop.period
    if N is not None and k > N + PERIODIC_PREDICTOR_ORDER:
        past = [loop.rec.velocities(k - j) for j in range(N + PERIODIC_PREDICTOR_ORDER + 1)]
        return periodic_extrapolation(past, N, PERIODIC_PREDICTOR_ORDER)
    if k >= 2:
        n = min(loop.order, k - 1)
        w = extrapolation_weights(n)
        return np.sum([w[j] * loop.rec.velocities(k - j) for j in range(n + 1)], axis=0)
    if k >= 1:
        return 2.0 * loop.V_prev - loop.V_prev2
    # from rest: the torque's impulse on twice the body's inertia (a nonzero start, since the
    # solver's first wake panel is degenerate for a body exactly at rest)
    w0 = dt * tau / (2.0 * inertia)
    return np.array([0.0, 0.0, w0 if w0 != 0.0 else 1e-6 * Omega])


def _after_step(
    loop: _Loop, cfg: _FreeSettings, controller: Controller, stepper: _Stepper, k: int
) -> bool:
    """After step ``k`` (now at ``t_k``): sample the controller, write a checkpoint when due;
    True to stop (``stop_after`` reached)."""
    loop.done_here += 1
    if cfg.sample_every is not None and k % cfg.sample_every == 0 and k < cfg.n_steps:
        V = loop.V_prev
        st_k = (k * cfg.dt, V[0], V[2], loop.pose[0], loop.pose[1], loop.pose[2])
        loop.samples.append(st_k)
        loop.cmd = controller.command(PlantState(*st_k))
    at_checkpoint = k % cfg.every_steps == 0
    stopping = cfg.stop_after is not None and loop.done_here >= cfg.stop_after and k < cfg.n_steps
    if cfg.store is not None and (at_checkpoint or stopping):
        wp_prev = loop.panel.previous
        loop.rec.meta.update(
            jacobian_evaluations=stepper.jacobian_evaluations,
            solver_calls=stepper.solver_calls,
            wp_prev=(wp_prev.real, wp_prev.imag),
            wp_history=[(h.real, h.imag) for h in loop.panel.history],
        )
        state = ckpt.Checkpoint(
            flow=loop.flow,
            V_prev=loop.V_prev,
            V_prev2=loop.V_prev2,
            pose=loop.pose,
            k=k,
            J=stepper.J,
            rec=loop.rec,
            samples=loop.samples,
            extra=stepper.state(),
        )
        ckpt.save(cfg.store, cfg.settings, state)
    return stopping


def _free_stats(
    cfg: _FreeSettings,
    stepper: _Stepper,
    loop: _Loop,
    k: int,
    *,
    wall: float,
    swimmer: FreeSwimmer,
    controller: Controller,
) -> dict[str, Any]:
    """The run's statistics (:attr:`FreeSwimRun.stats`)."""
    m = k + 1
    a = loop.rec.a
    return {
        "wall_time_s": wall,
        "solver_calls": stepper.solver_calls,
        "vortices_pushed_out": int(a["pushed"][: k + 1].sum()),
        "steps_panel_limited": int(a["panel_limited"][: k + 1].sum()),
        "steps_inexact": int(a["inexact"][: k + 1].sum()),
        "jacobian_evaluations": stepper.jacobian_evaluations,
        "far_wake_every": cfg.options.far_wake_every,
        "full_wake_sums": None if stepper.mutual is None else stepper.mutual.full_sums,
        "coupling": cfg.settings["coupling"],
        "tol": cfg.tol,
        "dt_s": cfg.dt,
        "steps": k,
        "complete": k >= cfg.n_steps,
        "resumed_from_step": loop.resumed_from,
        "mean_iterations": float(np.mean(a["iterations"][1:m])) if k else 0.0,
        "max_iterations": int(np.max(a["iterations"][1:m])) if k else 0,
        "body_nodes": [swimmer.body.nodes[:, 0].tolist(), swimmer.body.nodes[:, 1].tolist()],
        "controller": repr(controller),
    }
