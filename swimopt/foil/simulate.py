"""Entry points: the steady solver and prescribed-motion runs.

``solve_steady`` is the classical Hess-Smith problem (same influence matrices as the unsteady
solver) with the steady Kutta condition ``q_1 = -q_N`` (equal pressure on the two TE panels with no
time derivative: ``q_1^2 = q_N^2`` with the flow leaving both sides), which is linear.
``simulate_prescribed`` drives :class:`~swimopt.foil.solver.PanelSolver` with a prescribed motion.
"""

from __future__ import annotations

import inspect
import math
import time as _time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .._validation import check_bool, check_int, check_positive, check_real
from ..errors import InvalidParameterError
from .geometry import Foil
from .influence import BodyInfluence
from .motion import BodyKinematics, check_motion
from .record import SeriesRecord
from .results import FoilRun, SteadySolution
from .solver import FlowState, PanelSolver, StepLoads
from .stepping import PanelExtrapolation, check_steps, run_steps

__all__ = ["simulate_prescribed", "solve_steady"]


def solve_steady(
    foil: Foil,
    *,
    alpha: float = 0.0,
    freestream: float = 1.0,
    kutta: bool = True,
    moment_reference: tuple[float, float] | None = None,
    influence: BodyInfluence | None = None,
) -> SteadySolution:
    """Steady flow past ``foil`` with the free stream at angle ``alpha`` (rad) to the body x-axis.

    Parameters
    ----------
    foil
        The body.
    alpha
        Angle of attack (rad): the relative free stream is ``U (cos alpha, sin alpha)``.
    freestream
        Free-stream speed U (m/s).
    kutta
        Apply the Kutta condition (else the circulation is zero, e.g. for a cylinder).
    moment_reference
        Point (m, body frame) for the moment; default the quarter chord on the chord line.
    influence
        Precomputed :class:`BodyInfluence` of ``foil`` (to reuse over many angles).
    """
    if not isinstance(foil, Foil):
        raise InvalidParameterError("foil", foil, "a swimopt.foil.Foil")
    alpha = check_real("alpha", alpha, low=-math.pi, high=math.pi)
    # the dynamic pressure of the coefficients overflows above MAX_SPEED (3e307: cl = nan)
    U = check_real("freestream", freestream, low=MIN_SPEED, high=MAX_SPEED)
    kutta = check_bool("kutta", kutta)
    infl = influence if influence is not None else BodyInfluence.build(foil)
    t, n = foil.tangents, foil.normals
    qinf = U * np.exp(1j * alpha)
    qn = (qinf * np.conj(n)).real
    qt = (qinf * np.conj(t)).real
    N = foil.n_panels
    if kutta:
        # rows: An sigma + Bn gamma = -q_inf . n and q_1 + q_N = 0,
        # with q = At sigma + Bt gamma + q_inf . t
        M = np.empty((N + 1, N + 1))
        M[:N, :N] = infl.An
        M[:N, N] = infl.Bn
        M[N, :N] = infl.At[0] + infl.At[-1]
        M[N, N] = infl.Bt[0] + infl.Bt[-1]
        rhs = np.concatenate([-qn, [-(qt[0] + qt[-1])]])
        sol = np.linalg.solve(M, rhs)
        sigma, gamma = sol[:N], float(sol[N])
    else:
        sigma, gamma = infl.solve(-qn), 0.0
    q = infl.At @ sigma + gamma * infl.Bt + qt
    cp = 1.0 - (q / U) ** 2
    chord = foil.chord
    # pressure force: p - p_inf = 0.5 rho (U^2 - q^2) = 0.5 rho U^2 cp; per unit 0.5 rho U^2:
    f = -cp * foil.panel_lengths * n
    F = complex(np.sum(f))
    Fw = F * np.exp(-1j * alpha)  # components along and normal to the free stream
    if moment_reference is None:
        zle, zte = foil.leading_edge, foil.trailing_edge
        zr = zle + 0.25 * (zte - zle)
    else:
        zr = complex(*moment_reference)
    m_ccw = float(np.sum((np.conj(foil.midpoints - zr) * f).imag))
    circulation = gamma * foil.perimeter
    zc = foil.midpoints
    return SteadySolution(
        foil_name=foil.name,
        n_panels=N,
        chord=chord,
        alpha=alpha,
        freestream=U,
        x_control=zc.real.copy(),
        y_control=zc.imag.copy(),
        cp=cp,
        q_tangential=q,
        sigma=sigma,
        gamma=gamma,
        circulation=circulation,
        cl=Fw.imag / chord,
        cd=Fw.real / chord,
        cm=-m_ccw / chord**2,
        cl_kutta_joukowski=-2 * circulation / (U * chord),
        moment_reference=(zr.real, zr.imag),
        kutta=kutta,
    )


def simulate_prescribed(
    foil: Foil,
    motion,
    t_final: float,
    dt: float,
    *,
    freestream: float = 1.0,
    density: float = 1.0,
    core_radius: float | None = None,
    shedding: bool = True,
    wake_method: str = "auto",
    time_derivative: str = "bdf1",
    moment_reference: float | None = None,
    reference_speed: float | None = None,
    initial_circulation: float = 0.0,
    max_vortices: int = 200_000,
    progress: bool = False,
    solver: PanelSolver | None = None,
    wake_every: int | None = None,
) -> FoilRun:
    """Run the unsteady panel method for a prescribed rigid motion.

    The body starts at ``t = 0`` in fluid at rest (an impulsive start) and takes
    ``round(t_final/dt)`` steps of ``dt``.

    Parameters
    ----------
    foil
        The body.
    motion
        A prescribed motion (:mod:`swimopt.foil.motion`): anything with ``kinematics(t, *,
        freestream)``.
    t_final, dt
        Final time and time step (s).
    freestream
        Speed U (m/s) at which the body advances along -x (the relative flow comes from -x).
        Not added for :class:`~swimopt.foil.motion.RigidMotion`, whose pose is the full motion.
    density
        Fluid density (kg/m^3).
    core_radius
        Gaussian core radius of the free vortices (m); default 2% of the chord.
    shedding
        False: no Kutta condition and no wake (added-mass runs).
    wake_method
        ``"auto"``, ``"direct"`` or ``"fmm"``: summation of the free-vortex velocities.
    time_derivative
        ``"bdf1"`` (validated default) or ``"bdf2"``: backward difference of ``d phi/dt``.
    moment_reference
        Body x (m) of the moment reference; default the motion's pivot (or 0).
    reference_speed
        Speed (m/s) of the coefficients; default ``freestream`` (1 if that is 0).
    initial_circulation
        Bound circulation at ``t = 0`` (m^2/s).
    max_vortices
        Refuse runs that would shed more vortices than this (memory guard).
    progress
        Show a tqdm progress bar.
    wake_every
        If given, keep a snapshot of the free vortices (inertial positions, circulations) and
        of the body pose every ``wake_every`` steps, in ``FoilRun.wake_snapshots``.
    solver
        A prebuilt :class:`PanelSolver` for ``foil`` (reuses its factorization); overrides
        ``density``, ``core_radius``, ``shedding``, ``wake_method`` and ``time_derivative``.
    """
    cfg = _check_prescribed(
        foil,
        motion,
        t_final,
        dt,
        freestream=freestream,
        reference_speed=reference_speed,
        max_vortices=max_vortices,
        shedding=shedding,
        moment_reference=moment_reference,
        wake_every=wake_every,
    )
    solver = _prescribed_solver(
        foil,
        solver,
        density=density,
        core_radius=core_radius,
        shedding=shedding,
        wake_method=wake_method,
        time_derivative=time_derivative,
    )
    dt = cfg.dt
    kin_at = _kinematics_of(motion, cfg.U)
    state = solver.initial_state(kin_at(0.0), circulation=initial_circulation)
    q_ref = 0.5 * solver.density * cfg.u_ref**2
    rec = _PrescribedRecord(
        SeriesRecord(cfg.n_steps, _prescribed_fields(foil.n_panels)),
        solver,
        _ImpulseForce(solver, initial_circulation, dt),
        cfg=cfg,
        q_ref=q_ref,
    )
    panel = PanelExtrapolation()

    def step(k: int) -> bool:
        nonlocal state
        kin = kin_at((k + 1) * dt)
        guess = panel.next(state.wake_panel, k)
        state, loads = solver.advance(
            state if guess is None else replace(state, wake_panel=guess), kin, dt
        )
        rec.put(k, kin, state, loads)
        return False

    t_start = _time.perf_counter()
    run_steps(step, cfg.n_steps, progress=progress, desc="foil")
    return _prescribed_run(
        foil,
        solver,
        rec.series.a,
        state,
        snapshots=tuple(rec.snapshots),
        q_ref=q_ref,
        wall=_time.perf_counter() - t_start,
        settings=cfg.settings(foil, motion, initial_circulation=initial_circulation),
    )


@dataclass(frozen=True)
class _PrescribedSetup:
    """The validated step and references of a prescribed run."""

    t_final: float
    dt: float
    n_steps: int
    U: float  # the freestream (m/s)
    u_ref: float  # the coefficients' reference speed (m/s)
    x_ref: float  # the moment reference (body x, m)
    wake_every: int | None

    def settings(self, foil: Foil, motion: object, *, initial_circulation: float) -> dict[str, Any]:
        """The run's settings as :attr:`FoilRun.parameters` reports them."""
        return {
            "foil": foil.name,
            "n_panels": foil.n_panels,
            "chord": foil.chord,
            "t_final": self.t_final,
            "dt": self.dt,
            "freestream": self.U,
            "reference_speed": self.u_ref,
            "moment_reference_x": self.x_ref,
            "initial_circulation": initial_circulation,
            "motion": repr(motion),
        }


class _PrescribedRecord:
    """What a prescribed run records after each step: the series, the pressure force's
    impulse estimate and, every ``wake_every`` steps, a snapshot of the wake."""

    def __init__(
        self,
        series: SeriesRecord,
        solver: PanelSolver,
        impulse: _ImpulseForce,
        *,
        cfg: _PrescribedSetup,
        q_ref: float,
    ) -> None:
        self.series, self.solver, self.impulse = series, solver, impulse
        self.x_ref, self.q_ref, self.wake_every = cfg.x_ref, q_ref, cfg.wake_every
        self.chord = solver.foil.chord
        self.snapshots: list[tuple] = []

    def put(self, k: int, kin: BodyKinematics, state: FlowState, loads: StepLoads) -> None:
        """Entry ``k``: the step to ``kin.t``."""
        q_ref = self.q_ref
        # moment about the body point (x_ref, 0): M_ref = M_o - r_ref x F (body frame)
        m_ref = loads.moment - self.x_ref * loads.force_body.imag
        self.series.put(
            k,
            t=kin.t,
            force=loads.force,
            moment=loads.moment,
            cm=-m_ref / (q_ref * self.chord**2),
            bound_circulation=self.solver.bound_circulation(state),
            shed_circulation=float(np.sum(state.wake_gamma)),
            te_body_vy=loads.te_body_vy,
            te_wake_vy=loads.te_wake_vy,
            x=kin.x,
            y=kin.y,
            theta=kin.theta,
            cp=loads.pressure / q_ref,
            iterations=loads.iterations,
            force_impulse=self.impulse.force(kin, state, loads),
            kutta_fallback=loads.kutta_fallback,
        )
        if self.wake_every is not None and (k + 1) % self.wake_every == 0:
            self.snapshots.append((kin.t, kin.x, kin.y, kin.theta, state.wake_z, state.wake_gamma))


def _prescribed_solver(
    foil: Foil,
    solver: PanelSolver | None,
    *,
    density: float,
    core_radius: float | None,
    shedding: bool,
    wake_method: str,
    time_derivative: str,
) -> PanelSolver:
    """The given solver (built for ``foil``) or a new one with these options."""
    if solver is None:
        return PanelSolver(
            foil,
            density=density,
            core_radius=core_radius,
            shedding=shedding,
            wake_method=wake_method,
            time_derivative=time_derivative,
        )
    if solver.foil is not foil:
        raise InvalidParameterError("solver", solver, "a PanelSolver built for this foil")
    return solver


#: the speeds (m/s) a prescribed run accepts as ``freestream`` (besides 0) and
#: ``reference_speed``: below MIN_SPEED the dynamic pressure of the coefficients underflows
MIN_SPEED, MAX_SPEED = 1e-9, 1e6


def _check_prescribed(
    foil: Foil,
    motion: object,
    t_final: float,
    dt: float,
    *,
    freestream: float,
    reference_speed: float | None,
    max_vortices: int,
    shedding: bool,
    moment_reference: float | None,
    wake_every: int | None,
) -> _PrescribedSetup:
    """The validated step and references of a prescribed run."""
    if not isinstance(foil, Foil):  # None gave an AttributeError
        raise InvalidParameterError("foil", foil, "a swimopt.foil.Foil")
    check_bool("shedding", shedding)
    check_motion(motion)
    t_final = check_positive("t_final", t_final)
    dt = check_positive("dt", dt)
    check_steps(t_final / dt, t_final, dt)  # 1e12 steps were a MemoryError, inf an OverflowError
    n_steps = round(t_final / dt)
    if n_steps < 1 or abs(n_steps * dt - t_final) > 1e-6 * t_final:
        raise InvalidParameterError(
            "dt", dt, f"a divisor of t_final={t_final} (t_final/dt integer)"
        )
    U = check_real("freestream", freestream, low=0.0, high=MAX_SPEED)
    if 0.0 < U < MIN_SPEED:  # 1e-300 underflowed the dynamic pressure to 0: ZeroDivisionError
        raise InvalidParameterError(
            "freestream", freestream, f"0 or in [{MIN_SPEED:g}, {MAX_SPEED:g}]"
        )
    max_vortices = check_int("max_vortices", max_vortices, low=1)
    if shedding and n_steps > max_vortices:
        raise InvalidParameterError(
            "t_final", t_final, f"at most max_vortices={max_vortices} steps of dt (one vortex each)"
        )
    if dt > foil.chord / max(U, 1e-12):
        raise InvalidParameterError(
            "dt", dt, f"<= chord/freestream = {foil.chord / max(U, 1e-12):.4g} s"
        )
    u_ref = U
    if reference_speed is not None:
        u_ref = check_real("reference_speed", reference_speed, low=MIN_SPEED, high=MAX_SPEED)
    if wake_every is not None:
        wake_every = check_int("wake_every", wake_every, low=1)
    x_ref = (
        getattr(motion, "pivot", 0.0)
        if moment_reference is None
        else check_real("moment_reference", moment_reference)
    )
    return _PrescribedSetup(
        t_final=t_final,
        dt=dt,
        n_steps=n_steps,
        U=U,
        u_ref=1.0 if u_ref == 0 else u_ref,
        x_ref=x_ref,
        wake_every=wake_every,
    )


def _kinematics_of(motion, U: float):
    """``t -> BodyKinematics`` of a prescribed motion (which may take ``kinematics(t)`` only)."""
    try:
        takes_freestream = "freestream" in inspect.signature(motion.kinematics).parameters
    except (TypeError, ValueError):  # pragma: no cover
        takes_freestream = False

    def kin_at(t: float) -> BodyKinematics:
        kin = motion.kinematics(t, freestream=U) if takes_freestream else motion.kinematics(t)
        if not isinstance(kin, BodyKinematics):
            raise InvalidParameterError(
                "motion", motion, "kinematics(t) returning a swimopt.foil.BodyKinematics"
            )
        return kin

    return kin_at


def _prescribed_fields(n_panels: int) -> dict:
    return {
        "t": float,
        "force": complex,
        "moment": float,
        "cm": float,
        "bound_circulation": float,
        "shed_circulation": float,
        "te_body_vy": float,
        "te_wake_vy": float,
        "x": float,
        "y": float,
        "theta": float,
        "cp": (float, (n_panels,)),
        "iterations": np.int32,
        "force_impulse": complex,
        "kutta_fallback": bool,
    }


class _ImpulseForce:
    """The force from the rate of change of the fluid impulse (the cross-check of
    :attr:`FoilRun.force_impulse`).

    The fluid impulse ``P = rho sum Gamma (y, -x)`` of all vorticity (free vortices, the surface
    sheet ``q_t l`` that separates the flow from a rigidly moving interior, and that interior's
    ``2 omega`` over the area); the force is ``F = -dP/dt + rho A dV_c/dt`` (the interior's
    momentum), by a first-order backward difference.
    """

    def __init__(self, solver: PanelSolver, initial_circulation: float, dt: float) -> None:
        self.solver = solver
        self.area = solver.foil.area
        self.zc_body = complex(*solver.foil.centroid)
        self.initial_circulation = initial_circulation
        self.dt = dt
        self.p_prev = 0j
        self.vc_prev = 0j

    def force(self, kin: BodyKinematics, state, loads) -> complex:
        """The impulse force at this step (complex, inertial components, N/m)."""
        solver, area, dt = self.solver, self.area, self.dt
        z_s = kin.to_inertial(solver.zc)
        g_s = loads.q_tangential * solver.lengths
        # the discrete sheet's circulation differs from L gamma by the midpoint rule's error;
        # spread that difference over the surface so that the total is zero (Kelvin) and the
        # impulse does not depend on the origin (else it drifts as the body travels)
        excess = np.sum(g_s) + 2 * kin.omega * area + np.sum(state.wake_gamma)
        excess -= self.initial_circulation
        g_s = g_s - excess * solver.lengths / solver.perimeter
        p_now = (
            -1j
            * solver.density
            * (
                np.sum(g_s * z_s)
                + np.sum(state.wake_gamma * state.wake_z)
                + 2 * kin.omega * area * complex(kin.to_inertial(self.zc_body))
            )
        )
        vc = complex(kin.rotate_to_inertial(kin.point_velocity(self.zc_body)))
        f = -(p_now - self.p_prev) / dt + solver.density * area * (vc - self.vc_prev) / dt
        self.p_prev, self.vc_prev = p_now, vc
        return complex(f)


def _prescribed_run(
    foil: Foil,
    solver: PanelSolver,
    a: dict[str, np.ndarray],
    state: FlowState,
    *,
    snapshots: tuple[tuple, ...],
    q_ref: float,
    wall: float,
    settings: dict[str, Any],
) -> FoilRun:
    """The :class:`FoilRun` of the recorded series ``a``."""
    chord, K, its = foil.chord, a["t"].size, a["iterations"]
    zc = foil.midpoints
    parameters = {
        **settings,
        "density": solver.density,
        "core_radius": solver.core_radius,
        "shedding": solver.shedding,
        "wake_method": solver.wake_method,
        "time_derivative": solver.time_derivative,
    }
    order = (
        "foil",
        "n_panels",
        "chord",
        "t_final",
        "dt",
        "freestream",
        "reference_speed",
        "density",
        "core_radius",
        "shedding",
        "wake_method",
        "time_derivative",
        "moment_reference_x",
        "initial_circulation",
        "motion",
    )
    return FoilRun(
        t=a["t"],
        cl=a["force"].imag / (q_ref * chord),
        cd=a["force"].real / (q_ref * chord),
        cm=a["cm"],
        force=a["force"],
        force_impulse=a["force_impulse"],
        moment=a["moment"],
        bound_circulation=a["bound_circulation"],
        shed_circulation=a["shed_circulation"],
        te_body_vy=a["te_body_vy"],
        te_wake_vy=a["te_wake_vy"],
        x=a["x"],
        y=a["y"],
        theta=a["theta"],
        cp=a["cp"],
        x_control=zc.real.copy(),
        y_control=zc.imag.copy(),
        body_nodes=foil.nodes.copy(),
        wake_z=state.wake_z,
        wake_snapshots=snapshots,
        wake_gamma=state.wake_gamma,
        iterations=its,
        stats={
            "wall_time_s": wall,
            "n_steps": K,
            "ms_per_step": 1e3 * wall / K,
            "kutta_fallbacks": int(np.sum(a["kutta_fallback"])),
            "max_iterations": int(its.max()),
            "mean_iterations": float(its.mean()),
        },
        parameters={k: parameters[k] for k in order},
    )
