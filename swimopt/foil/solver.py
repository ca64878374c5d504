"""The unsteady panel method of Basu & Hancock (1978) in the body frame (paper, Sect. 4).

Unknowns at step k: constant source densities ``sigma_j`` on the N body panels and one uniform
vortex density ``gamma_k`` on all of them (bound circulation ``Gamma_b = L gamma``, L the
perimeter). A straight wake panel leaves the TE with length ``Delta`` and direction ``alpha_w``
and carries the circulation shed during the step; Kelvin's theorem fixes it:
``Gamma_wp = -(Gamma_b,k - Gamma_b,k-1) = -L (gamma_k - gamma_{k-1})`` (the paper's eq. 29 prints
a factor ``2L``; ``d Gamma_b/dt = L d gamma/dt`` is what follows from ``Gamma_b = L gamma``). So
bound plus shed circulation is constant to round-off at every step.

Step, given the body kinematics at ``t_k`` and the flow state at ``t_{k-1}``:

1. Convect the free vortices over ``dt`` with the velocities stored at ``t_{k-1}`` (explicit
   Euler) and express them in the body frame.
2. Normal boundary condition at the control points (paper eq. 23):
   ``An sigma + gamma Bn + gamma_w Wn + Cn = (V_body . n)``, with ``Cn`` the free vortices and
   ``gamma_w = -L (gamma - gamma_{k-1})/Delta``. With the LU factors of ``An`` (computed once per
   foil), ``sigma = s0 + gamma s1`` (eq. 24-25; the printed eq. 24 inverts ``A^t`` where the normal
   matrix ``A^n`` is meant).
3. Unsteady Kutta condition: equal pressure at the control points of the two TE panels.
   With the unsteady Bernoulli equation in the body frame (below) it reads
   ``1/2 (q_N^2 - q_1^2) - 1/2 (|V_N|^2 - |V_1|^2) + d(phi_N - phi_1)/dt = 0``, with ``q`` the
   tangential velocity relative to the body and ``V`` the body velocity at the control points.
   Both ``q`` and ``phi_N - phi_1`` (the same discrete potential as used for the pressures,
   see 5.) are affine in ``gamma``, so this is a quadratic in
   ``gamma`` (the paper's eq. 32 prints the same panel twice; here the two TE panels are 1 and N).
   **Root choice**: the root for which the flow leaves the TE on both sides (``q_1 < 0 < q_N``
   with the tangent orientation of :mod:`~swimopt.foil.geometry`, the paper's ``u_N^t > 0`` and
   ``u_1^t < 0``); if both or neither root qualifies, the root nearer ``gamma_{k-1}`` (the
   continuous branch). A negative discriminant (no real root) takes the vertex of the parabola,
   which minimizes the pressure jump, and is counted in the statistics.
4. The wake panel is aligned with the relative velocity at its midpoint, ``Delta e^{i alpha_w} =
   q_mid dt`` (eq. 33), and steps 2-4 are iterated to a fixed point (relative change of the
   panel below ``tol``). A flow reversal at the TE that points the panel into the body is
   not modelled: the shed vortex then lies inside the body and the next step raises
   :class:`~swimopt.errors.SimulationError`.
5. Pressures: unsteady Bernoulli in the body frame,
   ``p - p_inf = -rho (d phi/dt|_body + |q|^2/2 - |V|^2/2)``, where ``phi`` is the disturbance
   potential (fluid at rest at infinity), ``q = grad(phi) - V`` and ``d phi/dt|_body`` is the
   first-order backward difference ``(phi_k - phi_{k-1})/dt`` at the control points, which are
   fixed in the body frame (``time_derivative="bdf2"``: second order, in the Kutta condition
   too). ``phi`` at the control points is the sum of
   (a) the potential of the source panels, single valued: either integrated along the surface
   like (b) (second order in the panel size; the default with shedding) or evaluated in closed
   form (first order, but right at a cusp without circulation, where the tangential velocity is
   singular and the integral is poor: 7% error in the added mass of a Joukowski foil at 200
   panels; the default without shedding), and
   (b) the potential of the vortical part (bound vortex, wake panel, free vortices), multivalued,
   so integrated: trapezoidal rule on the tangential velocity along the surface from the LE
   control point, referenced to infinity by a Gauss-Legendre integral along the outward normal
   ray there. The reference only shifts all pressures alike and does not enter force or moment
   (a uniform pressure integrates to zero on a closed polygon).
6. Force and moment by pressure integration over the panels (the force from the rate of change
   of the fluid impulse is computed as a cross-check by
   :func:`~swimopt.foil.simulate.simulate_prescribed`).
7. Shedding: the wake panel's circulation becomes a point vortex at the panel midpoint; the
   velocities of all free vortices at ``t_k`` (body panels + bound vortex + other vortices with the
   Gaussian-core kernel of :mod:`~swimopt.foil.wake`) are stored for the next convection.

Interface for the free swimmer (next issue): :meth:`PanelSolver.advance` is a pure function of
``(state, kinematics, dt)``: it never mutates ``state``, so a strongly coupled solver can call it
repeatedly with trial kinematics within one step (e.g. fixed-point or Newton iterations on
``(u, v, omega)`` and their rates against the returned loads, or added-mass-implicit updates) and
keep only the converged result. The convection of step 1 uses the velocities stored in ``state``,
so it does not depend on the trial kinematics. :meth:`PanelSolver.added_mass` gives the body's
3x3 added-mass matrix for an implicit (added-mass-split) update of the accelerations.

Units: SI; ``density`` in kg/m^3 (per unit span), forces in N/m, moments in N.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np
from scipy.linalg.lapack import dgetrs

from .._validation import check_bool, check_int, check_positive, check_real
from ..errors import ConvergenceError, InvalidParameterError, SimulationError
from .geometry import Foil
from .influence import BodyInfluence, panel_log, panel_velocity
from .motion import BodyKinematics
from .wake import (
    FMM_THRESHOLD,
    FarWakeExpansion,
    HeldMutualInduction,
    direct_velocity,
    point_velocity,
    wake_velocity,
)

__all__ = ["FlowState", "PanelSolver", "StepLoads"]

_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class FlowState:
    """The flow after a step (or the initial flow at rest). Never mutated by the solver.

    Attributes
    ----------
    t
        Time (s).
    step
        Step index (0 for the initial state).
    wake_z
        Free vortex positions, inertial frame (complex, m).
    wake_gamma
        Their circulations (m^2/s, counter-clockwise positive).
    wake_velocity
        Their velocities at ``t`` (complex, inertial components, m/s), used to convect them over
        the next step.
    gamma
        Uniform bound vortex density (m/s).
    sigma
        Source densities (m/s).
    phi
        Disturbance potential at the control points (m^2/s).
    kutta_jump
        Discrete ``phi_N - phi_1`` between the TE control points (m^2/s).
    wake_panel
        The last wake panel, ``Delta e^{i alpha_w}`` in the body frame (complex, m), or 0.
    kinematics
        The body kinematics at ``t``, if any.
    phi_previous, kutta_jump_previous, dt_previous
        ``phi`` and ``kutta_jump`` one step earlier and the last step, for the second-order
        backward difference (``time_derivative="bdf2"``).
    """

    t: float
    step: int
    wake_z: np.ndarray
    wake_gamma: np.ndarray
    wake_velocity: np.ndarray
    gamma: float
    sigma: np.ndarray
    phi: np.ndarray
    kutta_jump: float
    wake_panel: complex = 0j
    kinematics: BodyKinematics | None = None
    phi_previous: np.ndarray | None = None
    kutta_jump_previous: float = 0.0
    dt_previous: float = 0.0

    @property
    def n_vortices(self) -> int:
        """Number of free vortices."""
        return int(self.wake_z.size)


@dataclass(frozen=True)
class StepLoads:
    """Loads and diagnostics of one step.

    Attributes
    ----------
    force
        Fluid force on the body, inertial components (complex ``Fx + i Fy``, N/m).
    force_body
        The same in body-frame components.
    moment
        Moment about the body-frame origin, counter-clockwise (N).
    pressure
        ``p - p_inf`` at the control points (Pa).
    q_tangential
        Tangential velocity relative to the body at the control points (m/s).
    te_body_vy
        Body-frame transverse (y) velocity of the TE point (m/s).
    te_wake_vy
        Body-frame transverse velocity induced at the TE by the free vortices (m/s).
    iterations
        Wake-panel iterations.
    kutta_fallback
        Whether the Kutta quadratic had no real root or no root with flow leaving both sides.
    panel_flow
        Eq. (33)'s relative velocity ``q_mid`` at the midpoint of the step's wake panel (body
        components, m/s; NaN without shedding): the free swimmer's panel residual reuses it.
    """

    force: complex
    force_body: complex
    moment: float
    pressure: np.ndarray
    q_tangential: np.ndarray
    te_body_vy: float
    te_wake_vy: float
    iterations: int
    kutta_fallback: bool = False
    panel_flow: complex = complex(math.nan, math.nan)


class PanelSolver:
    """Unsteady panel method for one foil; influence matrices and LU factors built once.

    Parameters
    ----------
    foil
        The body (fixed shape).
    density
        Fluid density (kg/m^3).
    core_radius
        Gaussian core radius of the free vortices (m); default 2% of the chord.
    shedding
        If False, no Kutta condition, no wake: the bound circulation stays at its initial value
        (used for added-mass checks and bodies without a sharp edge).
    wake_method
        ``"direct"``, ``"fmm"`` or ``"auto"`` (FMM above ``fmm_threshold`` vortices).
    fmm_threshold
        Number of vortices above which ``"auto"`` uses the FMM.
    max_iterations, tol
        Wake-panel fixed-point iteration: stop when the panel end moves less than
        ``tol * Delta``.
    check_body
        Raise :class:`SimulationError` if a free vortex enters the body.
    surface_potential
        How the source part of the surface potential is obtained (see step 5 of the module
        docstring): ``"integrated"`` (trapezoidal rule on the tangential velocity: second order,
        the better choice when the Kutta condition keeps the TE flow regular), ``"direct"``
        (closed form at the control points: first order, but right at a cusp without
        circulation, where the tangential velocity is singular) or ``"auto"`` (integrated with
        shedding, direct without).
    time_derivative
        Backward difference of ``d phi/dt`` (pressures and the Kutta condition alike):
        ``"bdf1"`` (first order, the default, as in Basu & Hancock; all validation figures use
        it) or ``"bdf2"`` (second order after the first step; needs a constant ``dt``, else
        falls back to first order). In small-amplitude heave at 80 steps per period BDF2 halves
        the phase error against Theodorsen (3.5 -> 1.6 deg) but the amplitude error grows
        (3% -> 5% at k = 1), so it is not the default.
    """

    def __init__(
        self,
        foil: Foil,
        *,
        density: float = 1.0,
        core_radius: float | None = None,
        shedding: bool = True,
        wake_method: str = "auto",
        fmm_threshold: int = FMM_THRESHOLD,
        max_iterations: int = 50,
        tol: float = 1e-7,
        check_body: bool = True,
        surface_potential: str = "auto",
        time_derivative: str = "bdf1",
    ) -> None:
        if not isinstance(foil, Foil):
            raise InvalidParameterError("foil", foil, "a swimopt.foil.Foil")
        self.foil = foil
        self.density = check_positive("density", density)
        chord = foil.chord
        self.core_radius = (
            0.02 * chord if core_radius is None else check_positive("core_radius", core_radius)
        )
        if wake_method not in ("auto", "direct", "fmm"):
            raise InvalidParameterError("wake_method", wake_method, "'auto', 'direct' or 'fmm'")
        self.wake_method = wake_method
        self.fmm_threshold = check_int("fmm_threshold", fmm_threshold, low=0)
        self.shedding = check_bool("shedding", shedding)  # "yes" was read as True
        self.max_iterations = check_int("max_iterations", max_iterations, low=1)
        self.tol = check_real("tol", tol, low=0.0, low_open=True)
        self.check_body = check_bool("check_body", check_body)

        self.infl = BodyInfluence.build(foil)
        self.zc = foil.midpoints
        self.tan = foil.tangents
        self.nrm = foil.normals
        self.lengths = foil.panel_lengths
        self.znodes = foil.z_nodes
        self.z_te = foil.trailing_edge
        self.perimeter = foil.perimeter
        n = foil.n_panels
        # discrete surface potential: phi_i - phi_ref = (P @ u_t)_i, trapezoid between control
        # points (phi_{i+1} - phi_i = (u_i l_i + u_{i+1} l_{i+1})/2), from the LE control point
        self.i_ref = int(np.argmax(np.abs(self.zc - self.z_te)))
        half = 0.5 * self.lengths
        cum = np.zeros((n, n))
        for i in range(1, n):  # O(N) rows, built once per foil
            cum[i] = cum[i - 1]
            cum[i, i - 1] += half[i - 1]
            cum[i, i] += half[i]
        self.P = cum - cum[self.i_ref]
        self.kutta_weights = self.P[-1] - self.P[0]
        if time_derivative not in ("bdf1", "bdf2"):
            raise InvalidParameterError("time_derivative", time_derivative, "'bdf1' or 'bdf2'")
        self.time_derivative = time_derivative
        if surface_potential not in ("auto", "integrated", "direct"):
            raise InvalidParameterError(
                "surface_potential", surface_potential, "'auto', 'integrated' or 'direct'"
            )
        if surface_potential == "auto":
            surface_potential = "integrated" if self.shedding else "direct"
        self.surface_potential = surface_potential
        if surface_potential == "direct":
            self.Phi = self.infl.Phi
        else:  # trapezoid of the source tangential velocity, anchored at the LE control point
            self.Phi = self.P @ self.infl.At + self.infl.Phi[self.i_ref][None, :]
        self.kutta_weights_src = self.Phi[-1] - self.Phi[0]
        # foil-level pieces of the wake-panel iteration (see advance): only the two TE rows of
        # the tangential velocity and two scalar products enter the Kutta quadratic
        At, Bt = self.infl.At, self.infl.Bt
        self._ends = np.array([0, n - 1])
        self._At_e = At[self._ends]
        self._b = self.infl.solve(self.infl.Bn)  # An^-1 Bn
        self._Bt_Atb_e = Bt[self._ends] - self._At_e @ self._b
        self._kws_b = float(self.kutta_weights_src @ self._b)
        self._kw_Bt = float(self.kutta_weights @ Bt)
        # ray from the LE control point to infinity along the outward normal, Gauss-Legendre in
        # u on (0, 1) with s = ell u/(1 - u): the integrand decays like 1/s^2
        xg, wg = np.polynomial.legendre.leggauss(16)
        ug = 0.5 * (xg + 1)
        ell = 0.25 * chord
        self.ray_n = complex(self.nrm[self.i_ref])
        self.ray_z = self.zc[self.i_ref] + self.ray_n * ell * ug / (1 - ug)
        self.ray_w = 0.5 * wg * ell / (1 - ug) ** 2
        dz = np.diff(self.znodes)
        self._panel_weights_conj = np.conj(dz / np.abs(dz))
        self.ray_log = panel_log(self.ray_z, self.znodes[:-1], self.znodes[1:])
        self.n_panels = n
        self._min_panel_length = 1e-9 * chord
        self._xn, self._yn = self.znodes.real.copy(), self.znodes.imag.copy()
        self._lu, self._piv = self.infl.lu
        # the fixed targets of the wake summation: control points, the ray, the TE point
        self._targets = np.concatenate([self.zc, self.ray_z, [self.z_te]])
        # trial steps (advance(convect=False)): vortices beyond _far_radius of the body origin
        # enter the targets nearer than half of it through a local expansion built once a step
        r_body = float(np.max(np.abs(np.concatenate([self.zc, [self.z_te]]))))
        self._far_radius = max(4.0 * r_body, 12.0 * self.core_radius)
        self._expanded = np.abs(self._targets) <= 0.5 * self._far_radius
        self._far_cache: tuple | None = None
        # the body's panels seen from afar (the convection of the distant free vortices): the
        # conjugate velocity of the chain of panels as a series in 1/z, exact to round-off
        # beyond _mp_radius (|z_nodes| / |z| <= 1/3, 34 terms: (1/3)^34 < 1e-16)
        self._mp_scale = float(np.max(np.abs(self.znodes)))
        self._mp_radius = 3.0 * self._mp_scale
        n_mp = np.arange(1, 35)[:, None]
        za, zb = self.znodes[:-1] / self._mp_scale, self.znodes[1:] / self._mp_scale
        # log((z - a)/(z - b)) = sum_n (b^n - a^n) / (n z^n) for |z| > |a|, |b|
        self._mp_powers = (zb[None, :] ** n_mp - za[None, :] ** n_mp) / n_mp

    # ------------------------------------------------------------------------------------------
    def added_mass(self) -> np.ndarray:
        """The 3x3 added-mass matrix of the body for ``(u, v, omega)`` about the body origin.

        For the free swimmer's implicit (added-mass) coupling. Acyclic potential flow (no
        circulation, no wake): for each unit motion ``k`` the sources solve
        ``An sigma_k = n_k`` with ``n = (n_x, n_y, x n_y - y n_x)``, the potential at the control
        points is evaluated in closed form (right at a cusp, see step 5 of the module
        docstring), and ``M_ik = -rho sum_j phi_k n_i l`` (kg/m, kg and kg m; symmetrized, the
        asymmetry before that is a measure of the discretization error). Fluid force on the
        body accelerating from rest: ``-M (du, dv, domega)``.
        """
        zc, n, lengths = self.zc, self.nrm, self.lengths
        normals = np.column_stack([n.real, n.imag, (np.conj(zc) * n).imag])
        sigma = self._solve(normals)
        phi = self.infl.Phi @ sigma
        M = -self.density * (normals * lengths[:, None]).T @ phi
        return 0.5 * (M + M.T)

    def bound_circulation(self, state: FlowState) -> float:
        """Bound circulation ``L gamma`` (m^2/s, counter-clockwise positive)."""
        return self.perimeter * state.gamma

    def initial_state(
        self, kinematics: BodyKinematics | None = None, *, circulation: float = 0.0
    ) -> FlowState:
        """The fluid at rest (potential zero), with bound circulation ``circulation`` (m^2/s).

        A nonzero initial circulation is only meaningful with ``shedding=False`` (or as if its
        starting vortex were at infinity).
        """
        circulation = check_real("circulation", circulation)
        n = self.n_panels
        t0 = 0.0 if kinematics is None else kinematics.t
        return FlowState(
            t=t0,
            step=0,
            wake_z=np.zeros(0, complex),
            wake_gamma=np.zeros(0),
            wake_velocity=np.zeros(0, complex),
            gamma=circulation / self.perimeter,
            sigma=np.zeros(n),
            phi=np.zeros(n),
            kutta_jump=0.0,
            wake_panel=0j,
            kinematics=kinematics,
        )

    # ------------------------------------------------------------------------------------------
    def _panels_at(self, z: np.ndarray, sigma: np.ndarray, gamma: float) -> np.ndarray:
        return panel_velocity(z, self.znodes, sigma, gamma)

    def _panels_at_expanded(self, z: np.ndarray, sigma: np.ndarray, gamma: float) -> np.ndarray:
        """:meth:`_panels_at` with the points beyond ``_mp_radius`` by the body's far-field
        series (:func:`~swimopt.foil.influence.panel_velocity` summed over the panels as
        ``sum_n C_n z^-n``, equal to the direct sum to about 1e-15 relative)."""
        out = np.empty(z.shape, dtype=complex)
        far = np.abs(z) >= self._mp_radius
        near = ~far
        if near.any():
            out[near] = panel_velocity(z[near], self.znodes, sigma, gamma)
        if far.any():
            coeffs = self._mp_powers @ (self._panel_weights_conj * (sigma - 1j * gamma))
            u = self._mp_scale / z[far]
            acc = np.full(u.shape, coeffs[-1])
            for c in coeffs[-2::-1]:  # Horner in u = scale / z
                acc = acc * u + c
            out[far] = np.conj(acc * u) / _TWO_PI
        return out

    def _panels_at_point(self, z: complex, sigma: np.ndarray, gamma: float) -> complex:
        """Velocity of the body panels at one point (the iteration's inner call, lean)."""
        dx = z.real - self._xn
        dy = z.imag - self._yn
        lr = 0.5 * np.log(dx * dx + dy * dy)
        ang = np.arctan2(dy, dx)
        da = ang[:-1] - ang[1:]
        da -= _TWO_PI * np.round(da / _TWO_PI)
        w = self._panel_weights_conj * (sigma - 1j * gamma)
        s = (lr[:-1] - lr[1:]) @ w + 1j * (da @ w)
        return complex(np.conj(s)) / _TWO_PI

    def _solve(self, rhs: np.ndarray) -> np.ndarray:
        """``An^-1 rhs`` with the stored LU factors (LAPACK getrs: no wrapper overhead)."""
        x, info = dgetrs(self._lu, self._piv, rhs)
        if info != 0:  # pragma: no cover
            raise SimulationError(f"LAPACK getrs failed (info={info})")
        return x

    def _wake_panel_unit(self, wp: complex) -> np.ndarray:
        """Velocity at the control points of a unit-density vortex panel ``z_te -> z_te + wp``."""
        e = wp / abs(wp)
        lg = panel_log(self.zc, np.array([self.z_te]), np.array([self.z_te + wp]))[:, 0]
        return 1j * np.conj(np.conj(e) * lg) / _TWO_PI

    def _kutta_root(self, qa, qb, qc, q1, qN, g_prev) -> tuple[float, bool]:
        """Solve ``qa g^2 + qb g + qc = 0`` with the root choice of the module docstring."""
        if qa == 0.0:  # exactly symmetric TE panels: the Kutta condition is linear
            return -qc / qb, False
        disc = qb * qb - 4 * qa * qc
        if disc < 0:
            return -qb / (2 * qa), True
        sq = math.sqrt(disc)
        r1 = -0.5 * (qb + math.copysign(sq, qb)) / qa  # the stable pair of formulas
        r2 = qc / (qa * r1) if r1 != 0 else -qb / qa
        roots = (r1, r2)
        ok = [r for r in roots if q1[0] + q1[1] * r < 0 < qN[0] + qN[1] * r]
        if len(ok) == 1:
            return ok[0], False
        best = min(roots, key=lambda r: abs(r - g_prev))
        return best, len(ok) == 0

    # ------------------------------------------------------------------------------------------
    def convection_velocity(
        self,
        z_body: np.ndarray,
        wake_gamma: np.ndarray,
        sigma: np.ndarray,
        gamma: float,
        *,
        wake_induced: np.ndarray | None = None,
    ) -> np.ndarray:
        """The velocity that convects free vortices at body-frame points ``z_body`` (step 7).

        The sum of the body's panels (source densities ``sigma``, uniform vortex density
        ``gamma``, m/s) and the vortices' mutual induction with the Gaussian core of
        :mod:`~swimopt.foil.wake` (circulations ``wake_gamma``, m^2/s; a vortex induces
        nothing on itself). Body-frame components (complex, m/s): the body is at rest in its
        frame, so no frame velocity is subtracted; :meth:`advance` rotates the result to the
        inertial frame and stores it as :attr:`FlowState.wake_velocity`.

        Parameters
        ----------
        wake_induced
            The mutual induction at ``z_body`` if already summed (:meth:`advance` passes the
            sum it made for the targets, plus the newly shed vortex); ``None``: summed here
            (direct or FMM by the solver's ``wake_method``).
        """
        z_body = np.atleast_1d(np.asarray(z_body, dtype=complex))
        if wake_induced is None:
            _, wake_induced = wake_velocity(
                np.zeros(0, complex),
                z_body,
                np.asarray(wake_gamma, dtype=float),
                self.core_radius,
                method=self.wake_method,
                fmm_threshold=self.fmm_threshold,
            )
        return wake_induced + self._panels_at(z_body, sigma, gamma)

    def with_convection(
        self, state: FlowState, *, mutual: HeldMutualInduction | None = None
    ) -> FlowState:
        """Complete a state from ``advance(..., convect=False)`` with its convection velocities.

        Equal to the state ``advance(..., convect=True)`` returns, up to round-off (the mutual
        induction is summed afresh at the shed positions rather than reused from the step).

        Parameters
        ----------
        mutual
            ``None``: the vortices' mutual induction summed in full (:meth:`convection_velocity`).
            A :class:`~swimopt.foil.wake.HeldMutualInduction`: summed by it (the old wake's
            self-induction held between its refreshes), and the body's panels at the distant
            vortices by their far-field series (exact to round-off).
        """
        kin = state.kinematics
        if not self.shedding or state.wake_z.size == 0 or kin is None:
            return replace(state, wake_velocity=np.zeros(state.wake_z.size, complex))
        if mutual is None:
            v = self.convection_velocity(
                kin.to_body(state.wake_z), state.wake_gamma, state.sigma, state.gamma
            )
            vel = kin.rotate_to_inertial(v)
        else:
            zb = kin.to_body(state.wake_z)
            vel = kin.rotate_to_inertial(self._panels_at_expanded(zb, state.sigma, state.gamma))
            vel += mutual.velocity(state.wake_z, state.wake_gamma)
        if not np.all(np.isfinite(vel)):
            raise SimulationError("non-finite free-vortex velocity", time=kin.t, step=state.step)
        return replace(state, wake_velocity=vel)

    def advance(
        self, state: FlowState, kinematics: BodyKinematics, dt: float, *, convect: bool = True
    ) -> tuple[FlowState, StepLoads]:
        """Advance the flow from ``state`` (at ``t_{k-1}``) to ``kinematics.t = t_{k-1} + dt``.

        Pure: ``state`` is not modified, so the step may be re-evaluated with trial kinematics.

        Parameters
        ----------
        convect
            False: skip step 7's convection velocities of the free vortices at the new time
            (the vortices' mutual induction, O(K^2) or an FMM, and the body's panels at every
            vortex), which the loads do not depend on. The returned state's ``wake_velocity``
            is NaN and must be completed by :meth:`with_convection` before it is advanced (a
            coupled solver's trial steps need only the loads and the final one needs them).

        Raises
        ------
        SimulationError
            If a free vortex is inside the body, or a non-finite value appears.
        ConvergenceError
            If the wake-panel iteration does not converge.
        """
        dt = check_positive("dt", dt)
        k = state.step + 1
        kin = kinematics
        if abs(kin.t - (state.t + dt)) > 1e-9 * max(1.0, abs(kin.t)):
            raise InvalidParameterError(
                "kinematics.t", kin.t, f"state.t + dt = {state.t + dt:.12g}"
            )
        zw, zwb = self._convect(state, kin, dt, k)
        gw = state.wake_gamma
        if convect:
            v_tg, v_src = self._wake_at_targets(zwb, gw)
        else:
            v_tg, v_src = self._trial_wake_at_targets(state, zw, zwb, gw, kin), None
        n = self.n_panels
        cw, cw_ray, cw_te = v_tg[:n], v_tg[n:-1], v_tg[-1]
        vb = kin.point_velocity(self.zc)
        history = self._history(state, dt)
        if self.shedding:
            sol = self._solve_shedding(
                state, kin, dt, k, zwb, gw, cw=cw, cw_te=cw_te, vb=vb, history=history
            )
        else:
            sol = self._solve_fixed_circulation(state, cw, vb)
        if not (math.isfinite(sol.gamma) and np.all(np.isfinite(sol.sigma))):
            raise SimulationError("non-finite singularity strengths", time=kin.t, step=k)
        phi, pressure, q, force_b, moment = self._loads(sol, cw_ray, vb, history, dt)
        force = complex(kin.rotate_to_inertial(force_b))
        if not (math.isfinite(force.real) and math.isfinite(force.imag) and math.isfinite(moment)):
            raise SimulationError("non-finite force", time=kin.t, step=k)
        if self.shedding:
            zw_all, gw_all, vel_inertial = self._shed(
                kin, k, zw, zwb, gw, v_src, sol=sol, convect=convect
            )
        else:
            zw_all, gw_all, vel_inertial = zw, gw, np.zeros(zw.size, complex)
        new_state = FlowState(
            t=kin.t,
            step=k,
            wake_z=zw_all,
            wake_gamma=gw_all,
            wake_velocity=vel_inertial,
            gamma=float(sol.gamma),
            sigma=sol.sigma,
            phi=phi,
            kutta_jump=float(self.kutta_weights_src @ sol.sigma + self.kutta_weights @ sol.u_vort),
            wake_panel=complex(sol.wp),
            kinematics=kin,
            phi_previous=state.phi,
            kutta_jump_previous=state.kutta_jump,
            dt_previous=dt,
        )
        loads = StepLoads(
            force=force,
            force_body=force_b,
            moment=moment,
            pressure=pressure,
            q_tangential=q,
            te_body_vy=float(kin.point_velocity(self.z_te).imag),
            te_wake_vy=float(cw_te.imag),
            iterations=sol.iterations,
            kutta_fallback=sol.fallback,
            panel_flow=sol.q_mid,
        )
        return new_state, loads

    # --- the named steps of advance -----------------------------------------------------------
    def _convect(
        self, state: FlowState, kin: BodyKinematics, dt: float, k: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """Step 1: the free vortices moved over ``dt`` with the stored velocities (explicit
        Euler); returns their inertial and body-frame positions."""
        zw = state.wake_z + dt * state.wake_velocity
        zwb = kin.to_body(zw)
        if not np.all(np.isfinite(zwb)):
            raise SimulationError("non-finite free-vortex position", time=kin.t, step=k)
        if self.check_body and zwb.size:
            inside = self.foil.contains(zwb)
            if np.any(inside):
                i = int(np.flatnonzero(inside)[0])
                raise SimulationError(
                    f"free vortex {i} (of {zwb.size}) entered the body at {zwb[i]:.6g} (body "
                    "frame); reduce dt or increase core_radius",
                    time=kin.t,
                    step=k,
                )
        return zw, zwb

    def _wake_at_targets(self, zwb: np.ndarray, gw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Velocities of the free vortices at the fixed targets (control points, the ray, the
        TE) and at the vortices themselves: one summation per step (the new vortex is added
        directly in :meth:`_shed`)."""
        return wake_velocity(
            self._targets,
            zwb,
            gw,
            self.core_radius,
            method=self.wake_method,
            fmm_threshold=self.fmm_threshold,
        )

    def _trial_wake_at_targets(self, state, zw, zwb, gw, kin: BodyKinematics) -> np.ndarray:
        """The free vortices' velocity at the targets alone (body components), for a trial
        step: the vortices near the body by direct summation, the far ones (beyond
        ``_far_radius`` of the body origin) through a :class:`~swimopt.foil.wake.FarWakeExpansion`
        about the origin's inertial position, built at the step's first trial and reused by the
        others (the far vortices' positions do not depend on the trial kinematics). Equal to
        the direct sum to about 1e-15 relative."""
        cache = self._far_cache
        key = (state.step, id(state.wake_z), state.wake_z.size)
        # within a step only the vortices about to enter the body (push_out, near it) change
        # their convection velocity, so the far ones' positions are those of the first trial;
        # the first of them is compared as a cheap guard
        if cache is None or cache[0] != key or (cache[2].size and zw[cache[2][0]] != cache[5]):
            z0 = complex(kin.x, kin.y)
            far = np.abs(zw - z0) >= self._far_radius
            i_near, i_far = np.flatnonzero(~far), np.flatnonzero(far)
            expansion = FarWakeExpansion(z0, zw[i_far], gw[i_far]) if i_far.size else None
            first = zw[i_far[0]] if i_far.size else 0j
            cache = (key, i_near, i_far, gw[i_near], gw[i_far], first, expansion)
            self._far_cache = cache
        _, i_near, i_far, g_near, g_far, _, expansion = cache
        v = direct_velocity(self._targets, zwb[i_near], g_near, self.core_radius)
        if expansion is not None:
            inner = self._expanded
            z_in = kin.to_inertial(self._targets[inner])
            v[inner] += expansion.velocity(z_in) * np.exp(-1j * kin.theta)
            if not inner.all():  # the far end of the ray: direct
                v[~inner] += direct_velocity(
                    self._targets[~inner], zwb[i_far], g_far, self.core_radius
                )
        return v

    def _history(self, state: FlowState, dt: float) -> tuple[float, float, np.ndarray]:
        """Backward difference ``d/dt X = (c0 X_k - X_hist)/dt``: first order, or second order
        (BDF2, ``3/2 X_k - 2 X_{k-1} + 1/2 X_{k-2}``) once two past steps of equal ``dt`` exist.
        Returns ``(c0, kutta_jump history, phi history)``."""
        bdf2 = (
            self.time_derivative == "bdf2"
            and state.step >= 1
            and state.phi_previous is not None
            and abs(state.dt_previous - dt) <= 1e-12 * dt
        )
        if bdf2:
            return (
                1.5,
                2.0 * state.kutta_jump - 0.5 * state.kutta_jump_previous,
                2.0 * state.phi - 0.5 * state.phi_previous,  # type: ignore[operator]  # bdf2 => set
            )
        return 1.0, state.kutta_jump, state.phi

    def _solve_fixed_circulation(
        self, state: FlowState, cw: np.ndarray, vb: np.ndarray
    ) -> _Strengths:
        """Step 2 without shedding: the bound circulation stays, the sources follow."""
        nrm, tan = self.nrm, self.tan
        vbn = (vb * np.conj(nrm)).real
        vbt = (vb * np.conj(tan)).real
        cn = (cw * np.conj(nrm)).real
        ct = (cw * np.conj(tan)).real
        gamma = state.gamma
        sigma = self.infl.solve(vbn - cn - gamma * self.infl.Bn)
        u_vort = gamma * self.infl.Bt + ct
        u = self.infl.At @ sigma + u_vort
        return _Strengths(
            sigma, gamma, 0.0, 0j, u_vort, u, vbt, 0, False, complex(math.nan, math.nan)
        )

    def _first_wake_panel(self, kin: BodyKinematics, cw_te: complex, dt: float) -> complex:
        """A first wake panel along the TE bisector with the relative speed there."""
        q_te = cw_te - kin.point_velocity(self.z_te)
        q_par = (q_te * np.conj(self.foil.te_bisector)).real
        return self.foil.te_bisector * max(abs(q_par), 1e-3 * abs(q_te) + 1e-12) * dt

    def _solve_shedding(
        self,
        state: FlowState,
        kin: BodyKinematics,
        dt: float,
        k: int,
        zwb: np.ndarray,
        gw: np.ndarray,
        *,
        cw: np.ndarray,
        cw_te: complex,
        vb: np.ndarray,
        history: tuple,
    ) -> _Strengths:
        """Steps 2-4: sources, the Kutta quadratic and the wake panel iterated to a fixed point.

        ``sigma = a - gamma b + f (gamma - gamma_prev) w`` with ``a = An^-1 (V.n - Cn)``,
        ``b = An^-1 Bn`` (per foil), ``w = An^-1 Wn`` and ``f = L/Delta`` (eq. 24-25); the
        tangential velocities at the two TE panels and ``phi_N - phi_1`` follow as affine in
        ``gamma``, so the Kutta condition is the quadratic of :meth:`_kutta_root`.
        """
        nrm, tan = self.nrm, self.tan
        vbn = (vb * np.conj(nrm)).real
        vbt = (vb * np.conj(tan)).real
        cn = (cw * np.conj(nrm)).real
        ct = (cw * np.conj(tan)).real
        c0, D_hist, _ = history
        L = self.perimeter
        g_prev = state.gamma
        vb2_jump = 0.5 * (abs(vb[-1]) ** 2 - abs(vb[0]) ** 2)
        wp = state.wake_panel
        if wp == 0:
            wp = self._first_wake_panel(kin, cw_te, dt)
            if not abs(wp) > 0.0:  # dt times the TE speed underflowed (dt = 5e-324)
                raise SimulationError(
                    f"the first wake panel has zero length (dt={dt:g} times the trailing "
                    "edge's relative speed underflows): use a larger dt",
                    time=kin.t,
                    step=k,
                )
        min_len = self._min_panel_length
        a_vec = self._solve(vbn - cn)
        kws, kw = self.kutta_weights_src, self.kutta_weights
        Ata_ct_e = self._At_e @ a_vec + ct[self._ends]
        kws_a = float(kws @ a_vec)
        kw_ct = float(kw @ ct)
        vbt_e = vbt[self._ends]
        for iterations in range(1, self.max_iterations + 1):  # noqa: B007
            Wc = self._wake_panel_unit(wp)
            Wn = (Wc * np.conj(nrm)).real
            Wt = (Wc * np.conj(tan)).real
            w_vec = self._solve(Wn)
            f = L / abs(wp)
            fg = f * g_prev
            dW_e = Wt[self._ends] - self._At_e @ w_vec
            u0_e = Ata_ct_e + fg * dW_e
            u1_e = self._Bt_Atb_e - f * dW_e
            kws_w = float(kws @ w_vec)
            kw_Wt = float(kw @ Wt)
            D0 = kws_a - fg * kws_w + fg * kw_Wt + kw_ct
            D1 = -self._kws_b + f * kws_w + self._kw_Bt - f * kw_Wt
            q1 = (u0_e[0] - vbt_e[0], u1_e[0])
            qN = (u0_e[1] - vbt_e[1], u1_e[1])
            qa = 0.5 * (qN[1] ** 2 - q1[1] ** 2)
            qb = qN[0] * qN[1] - q1[0] * q1[1] + c0 * D1 / dt
            qc = 0.5 * (qN[0] ** 2 - q1[0] ** 2) - vb2_jump + (c0 * D0 - D_hist) / dt
            gamma, fallback = self._kutta_root(qa, qb, qc, q1, qN, g_prev)
            gamma_w = -f * (gamma - g_prev)
            sigma = a_vec - gamma * self._b - gamma_w * w_vec
            wp_new, q_mid = self._aligned_panel(
                kin, dt, k, wp, sigma, gamma, zwb=zwb, gw=gw, min_len=min_len
            )
            moved = abs(wp_new - wp)
            if moved <= self.tol * abs(wp_new):
                break
            wp = wp_new
        else:
            raise ConvergenceError(
                f"wake-panel iteration at step {k} (t={kin.t:.6g})",
                status=f"not converged after {self.max_iterations} iterations, "
                f"last change {moved:.3g} m",
                hint="reduce dt or increase max_iterations",
            )
        u_vort = ct + gamma * self.infl.Bt + gamma_w * Wt
        u = self.infl.At @ sigma + u_vort
        return _Strengths(sigma, gamma, gamma_w, wp, u_vort, u, vbt, iterations, fallback, q_mid)

    def _aligned_panel(
        self,
        kin: BodyKinematics,
        dt: float,
        k: int,
        wp: complex,
        sigma: np.ndarray,
        gamma: float,
        *,
        zwb: np.ndarray,
        gw: np.ndarray,
        min_len: float,
    ) -> tuple[complex, complex]:
        """Eq. 33: the panel ``q_mid dt`` along the relative velocity at its midpoint; returns
        it and ``q_mid``."""
        zm = self.z_te + 0.5 * wp
        vm = self._panels_at_point(zm, sigma, gamma)
        if zwb.size:
            vm += point_velocity(zm, zwb, gw, self.core_radius)
        qm = vm - kin.point_velocity(zm)
        wp_new = qm * dt
        if abs(wp_new) < min_len:
            wp_new = wp_new / max(abs(wp_new), 1e-300) * min_len
        if not math.isfinite(abs(wp_new)):
            raise SimulationError("non-finite wake panel", time=kin.t, step=k)
        return wp_new, complex(qm)

    def _loads(self, sol: _Strengths, cw_ray, vb, history, dt):
        """Steps 5-6: surface potential, pressures (unsteady Bernoulli in the body frame) and
        their force and moment. Returns ``(phi, pressure, q, force_body, moment)``."""
        c0, _, phi_hist = history
        gamma, gamma_w, wp = sol.gamma, sol.gamma_w, sol.wp
        q = sol.u - sol.vbt
        # the vortical part of phi: along the ray to infinity (bound vortex, wake panel, free
        # vortices), then along the surface; the source part is evaluated directly
        v_ray = self.ray_log @ (self._panel_weights_conj * (-1j * gamma))
        v_ray = np.conj(v_ray) / _TWO_PI + cw_ray
        if self.shedding:
            lg = panel_log(self.ray_z, np.array([self.z_te]), np.array([self.z_te + wp]))[:, 0]
            v_ray += gamma_w * 1j * np.conj(np.conj(wp / abs(wp)) * lg) / _TWO_PI
        phi_ref = -float(np.sum(self.ray_w * (v_ray * np.conj(self.ray_n)).real))
        phi = self.Phi @ sol.sigma + self.P @ sol.u_vort + phi_ref
        dphi = (c0 * phi - phi_hist) / dt  # backward difference at the body-fixed points
        pressure = -self.density * (dphi + 0.5 * q**2 - 0.5 * np.abs(vb) ** 2)
        f_pan = -pressure * self.lengths * self.nrm
        force_b = complex(np.sum(f_pan))
        moment = float(np.sum((np.conj(self.zc) * f_pan).imag))
        return phi, pressure, q, force_b, moment

    def _shed(
        self,
        kin: BodyKinematics,
        k: int,
        zw: np.ndarray,
        zwb: np.ndarray,
        gw: np.ndarray,
        v_src: np.ndarray | None,
        *,
        sol: _Strengths,
        convect: bool,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Step 7: the wake panel becomes a point vortex at its midpoint; the velocities of all
        free vortices for the next convection (NaN without ``convect``)."""
        wp, gamma_w = sol.wp, sol.gamma_w
        z_new = kin.to_inertial(self.z_te + 0.5 * wp)
        zw_all = np.concatenate([zw, [z_new]])
        gw_all = np.concatenate([gw, [gamma_w * abs(wp)]])
        if not convect:
            return zw_all, gw_all, np.full(zw_all.size, complex(math.nan, math.nan))
        zb_new = self.z_te + 0.5 * wp
        zb_all = np.concatenate([zwb, [zb_new]])
        g_new = np.array([gamma_w * abs(wp)])
        # the new vortex's velocity at the others (Gaussian core) and theirs at it
        delta = self.core_radius
        dz = zwb - zb_new
        r2 = np.maximum(dz.real**2 + dz.imag**2, 1e-300)
        k_new = 1j * dz * (-np.expm1(-r2 / delta**2) / r2) / _TWO_PI
        v_self = np.concatenate([v_src + k_new * g_new[0], [-(k_new @ gw)]])
        v_all = self.convection_velocity(zb_all, gw_all, sol.sigma, sol.gamma, wake_induced=v_self)
        vel_inertial = kin.rotate_to_inertial(v_all)
        if not np.all(np.isfinite(vel_inertial)):
            raise SimulationError("non-finite free-vortex velocity", time=kin.t, step=k)
        return zw_all, gw_all, vel_inertial


class _Strengths(NamedTuple):
    """The singularity strengths of a step and what the loads need of them."""

    sigma: np.ndarray
    gamma: float
    gamma_w: float
    wp: complex
    u_vort: np.ndarray
    u: np.ndarray
    vbt: np.ndarray
    iterations: int
    fallback: bool
    q_mid: complex
