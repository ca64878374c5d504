"""The entry points of gait optimization: :func:`optimize_gait`, :func:`cosine_baseline`,
and the independent replay :func:`simulate_gait`.

Globalization (``optimize_gait(starts=...)``). The gait NLP is not convex and IPOPT's path
depends on the last bits of its start (they differ between BLAS kernels, issue 19), so
every solve runs from several deterministic starts, each to IPOPT's tolerance, and keeps
the best optimum that passes the post-checks (the earliest start among optima within
:data:`SAME_OPTIMUM`). ``"auto"``: the first start (the guess, else the best cosine, else
a cosine at ``0.7 tau_max``) and the square wave (the bang-bang shape of the max-speed
optimum), and for the maximum speed under a prescribed slip (not autonomous: the phase
matters) a scan of square-wave phases on the mesh's resolution (``min(N, 32)`` phases):
every fourth, then the phases within four of the best (:func:`_refined_phases`; 13
solves instead of 31 on 32 intervals); with a stability margin instead the first
start, continuation from the unconstrained optimum and a homotopy in the margin
(:data:`HOMOTOPY_STEP`). An int ``n``: the first ``n`` of (the first start, [margin:
continuation, homotopy], the square wave, cosines at ``1, 0.5, 0.25, 0.75 tau_max``, the
full phase scan (every phase) or a quarter-period-shifted square wave).

Accuracy. A converged collocation can still be a poor approximation (at Omega = 0.02 the
intervals are 10 time units long against the sleigh's ``m / c = 2``: 9.6 % off). The
gait's estimate is ``(|v - v_2| + |v_2 - v_1|) / v_2``, ``v_k`` the mean speed of the
``k``-th period of the replay (:func:`simulate_gait`) from the orbit's state: the
collocation's error against the exact waveform plus what is left of a start off the true
limit cycle.
"""

from __future__ import annotations

import itertools
import math
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._compat import DictReads
from .._settings import resolve_settings
from .._symbolic import GAIT_PARAMETERS, physical_fields, slip_velocity
from .._validation import (
    check_array,
    check_positive,
    check_real,
    check_size,
    check_tolerance,
    enforce_accuracy,
)
from ..errors import ConvergenceError, InvalidParameterError
from ..periodic.balance import HarmonicLayout, mean_speed_equation, newton_batch
from ..periodic.collocation import PeriodicOrbit, collocation_mesh, periodic_orbit
from ..periodic.grid import _continue_failed
from ..periodic.harmonic_balance import initial_guess_batch
from ..sleigh.model import pose_rhs, velocity_rhs
from ..sleigh.params import CosineTorque, SleighParams, Slip, require, resolve_slip
from ._nlp import _solve, replay_interval, replay_layout
from ._transcription import (
    Structure,
    Transcription,
    arc_factor,
    monodromy,
    transcribe,
    variational_points,
)
from .gait import GAIT_MAX_ERROR, MAX_STARTS, Gait, GaitSettings

# (GAIT_MAX_ERROR, MAX_STARTS: read here by callers of this module since before issue 20)
_ = (GAIT_MAX_ERROR, MAX_STARTS)

__all__ = ["GaitProblem", "GaitReplay", "cosine_baseline", "optimize_gait", "simulate_gait"]

#: a free period ranges over [T / 4, 4 T] around the one of ``Omega``
PERIOD_RANGE = 4.0
#: the most square-wave phases scanned (max speed under a prescribed slip)
PHASE_SCAN = 32
#: the ``"auto"`` scan solves every PHASE_STRIDE-th phase, then the phases about the best
#: (:func:`_refined_phases`)
PHASE_STRIDE = 4
#: the smoothing factors of the continuation in ``max(P, 0)`` (negative power lost)
LOST_CONTINUATION = (100.0, 10.0, 3.0)
#: the branches the sharpening of the lost-power continuation is started on (intervals)
LOST_BRANCH_SHIFTS = (0.0, 0.5, -0.5)
#: the homotopy in the margin shrinks the radius by at most this factor per step
HOMOTOPY_STEP = 0.98
#: objective values within this relative distance are one local optimum
SAME_OPTIMUM = 1e-7
#: CVODES's (rtol, atol) of the accuracy check's replay (see :func:`_check_replay`)
CHECK_TOLERANCES = (1e-13, 1e-15)
#: keywords renamed by issue 20 (old -> new), accepted with a DeprecationWarning for a release
RENAMED = {"v_target": "v_ref"}


@dataclass(frozen=True, kw_only=True)
class GaitProblem:
    """A validated gait problem (what :func:`optimize_gait` was asked): the physical inputs
    and the :class:`GaitSettings`."""

    params: SleighParams
    slip: Slip
    Omega: float
    settings: GaitSettings

    def with_settings(self, **changes: Any) -> GaitProblem:
        """This problem with some settings replaced (validated again)."""
        return replace(self, settings=replace(self.settings, **changes))

    def structure(self, control: str | None = None) -> Structure:
        s = self.settings
        control = control or s.control
        return Structure(
            N=s.intervals,
            d=s.degree,
            scheme=s.scheme,
            control=control,
            K=s.harmonics if control == "fourier" else 0,
            objective=s.objective,
            free_period=s.free_period,
            rotor=s.rotor_inertia is not None,
            rotor_bound=s.rotor_speed_max is not None,
            lost=s.negative_power == "lost",
            homogeneous=self.slip.is_homogeneous,
            anchored=s.anchor_phase and control != "cosine",
            stability=s.stability_margin is not None,
        )

    def p(self, T: float | None = None) -> np.ndarray:
        """The NLP's parameter vector (:data:`swimopt._symbolic.GAIT_PARAMETERS`)."""
        P, slip, s = self.params, self.slip, self.settings
        return GAIT_PARAMETERS.pack(
            **physical_fields(P, slip),
            T=T if T is not None else 2 * math.pi / self.Omega,
            tau_max=s.tau_max,
            v_ref=s.v_ref or 0.0,
            turn_rate=s.turn_rate,
            I_r=s.rotor_inertia or 1.0,
            rotor_speed_max=s.rotor_speed_max or 1.0,
            # smoothing of max(P, 0): 1e-3 of the power scale tau_max * Omega
            eps_lost=1e-3 * s.tau_max * self.Omega,
            # the radius the multipliers must stay within (used with a stability margin)
            rho=1.0 - (s.stability_margin or 0.0),
        )


def _settings(
    settings: GaitSettings | None, shorthand: dict[str, Any], caller: str
) -> GaitSettings:
    """The call's :class:`GaitSettings`; renamed keywords (:data:`RENAMED`) still work, warned."""
    for old, new in RENAMED.items():
        if old in shorthand:
            warnings.warn(
                f"{caller}({old}=...) is now {caller}({new}=...)", DeprecationWarning, stacklevel=3
            )
            if new in shorthand:
                raise InvalidParameterError(old, shorthand[old], f"not given together with {new}")
            shorthand[new] = shorthand.pop(old)
    return resolve_settings(GaitSettings, settings, shorthand, caller=caller)


def _problem(
    params: SleighParams, Omega: float, settings: GaitSettings, slip: Slip | None
) -> GaitProblem:
    """Validate the physical inputs and the checks that need ``Omega`` (raises
    InvalidParameterError)."""
    require("params", params, SleighParams)
    slip = resolve_slip(slip)
    Omega = check_positive("Omega", Omega)
    check_real("turn_rate", settings.turn_rate, low=-Omega / 2, high=Omega / 2)
    return GaitProblem(params=params, slip=slip, Omega=Omega, settings=settings)


def optimize_gait(
    params: SleighParams,
    Omega: float,
    settings: GaitSettings | None = None,
    *,
    slip: Slip | None = None,
    guess: Gait | None = None,
    **shorthand: Any,
) -> Gait:
    """The periodic torque waveform that is best for ``settings.objective`` under
    ``|tau| <= tau_max``.

    The solve is globalized (several deterministic starts, the best feasible optimum kept;
    see the module's docstring).

    Parameters
    ----------
    params
        The sleigh.
    Omega
        The gait frequency [rad/time] (the start of the search with ``free_period``).
    settings
        What to optimize, the limits, the mesh and the effort (:class:`GaitSettings`; its
        ``tau_max`` is required).
    slip
        The slip (12) at the gait frequency, or ``None`` (homogeneous).
    guess
        A gait to start from (else the baseline cosine, else a cosine at ``0.7 tau_max``):
        the first start.
    **shorthand
        Fields of :class:`GaitSettings` as keywords (``optimize_gait(params, 1.0,
        tau_max=1.0)``), replacing those of ``settings``. ``v_target`` (now ``v_ref``) is
        accepted with a ``DeprecationWarning``.

    Returns
    -------
    Gait
        ``stats``: ``starts`` (per start: name, IPOPT status, objective, iterations,
        post-check), ``local_optima``, ``optima_spread`` (relative), ``start`` (the best).

    Raises
    ------
    InvalidParameterError
        For a bad argument (named, with its allowed range).
    ConvergenceError
        When IPOPT fails.
    """
    s = _settings(settings, shorthand, "optimize_gait")
    pb = _problem(params, Omega, s, slip)
    if guess is not None:
        require("guess", guess, Gait)
    return _optimize(pb, guess)


def _optimize(pb: GaitProblem, guess: Gait | None) -> Gait:
    """The baseline, the globalized solve and the accuracy contract of :func:`optimize_gait`."""
    s = pb.settings
    baseline = None
    if s.compare and s.control != "cosine" and s.turn_rate == 0.0:
        try:
            baseline = _cosine(pb)
        except ConvergenceError:
            baseline = None  # e.g. a target the cosine cannot reach: no baseline
    gait = _global_gait(pb, guess or baseline, s.n_starts)
    gait = _with_accuracy(replace(gait, baseline=baseline), s.max_error)
    enforce_accuracy(
        f"optimize_gait (Omega={pb.Omega:g}, {s.intervals} intervals): mean speed vs replay",
        gait.accuracy,
        s.max_error,
        s.accuracy,
        hint="more intervals (each should be short against the sleigh's time scale m/c)",
    )
    return gait


def cosine_baseline(
    params: SleighParams,
    Omega: float,
    settings: GaitSettings | None = None,
    *,
    slip: Slip | None = None,
    **shorthand: Any,
) -> Gait:
    """The best pure cosine ``A cos(Omega t)``, ``0 < A <= tau_max``, for ``objective``.

    A harmonic-balance grid (``harmonic_balance_grid``, 6 harmonics, 41 amplitudes, and
    13 frequencies over ``[Omega/4, 4 Omega]`` when ``free_period``) finds the best
    candidate; a local solve of the same collocation as :func:`optimize_gait`, with the
    cosine's amplitude (and period) as the only controls, refines it, so the cosine and
    the optimized gait are measured identically. Arguments as :func:`optimize_gait`; of the
    settings, the control, turning rate, anchor and margin are those of a cosine (the
    torque ``A cos(Omega t)``, straight, unconstrained).
    """
    s = _settings(settings, shorthand, "cosine_baseline")
    s = replace(
        s, control="cosine", harmonics=1, turn_rate=0.0, anchor_phase=False, stability_margin=None
    )
    return _cosine(_problem(params, Omega, s, slip))


def _cosine(pb: GaitProblem) -> Gait:
    """Grid (harmonic balance) then the cosine-only collocation solve, started on the
    grid's balance (:func:`_guess_from_balance`)."""
    A, Om, z = _cosine_grid_best(pb)
    pb = replace(pb, Omega=Om).with_settings(control="cosine", harmonics=1, stability_margin=None)
    return _solve_gait(pb, _guess_from_balance(pb, z, A))


def _guess_from_balance(pb: GaitProblem, z: np.ndarray, A: float) -> _Guess:
    """The start of the cosine ``A cos(Omega t)`` on its ``K``-term balance ``z`` (13)-(14)
    (``K = (len(z) - 1) / 4``): ``u_x`` and ``omega`` of the ansatz, the heading its
    zero-mean integral turned so that the mean displacement is along ``+x``.

    Why not the collocated orbit (:func:`_guess_from_orbit`): the 6-term balance of the
    grid is already within ~1e-6 of it (the solve converges from either in as few
    iterations), and a first orbit builds its CasADi functions (80 ms of a cold
    :func:`optimize_gait`).
    """
    K, Om, b = (z.size - 1) // 4, pb.Omega, pb.params.b
    L, n1 = HarmonicLayout(K), 2 * K + 1

    def ansatz(tt: np.ndarray) -> np.ndarray:
        ph = Om * np.asarray(tt, dtype=float).ravel()
        Ux, _, W, _ = L.basis(ph)
        return np.column_stack([Ux @ z[:n1], W @ z[n1:], L.heading_basis(ph) @ z[n1:] / Om])

    T = 2 * math.pi / Om
    t = np.linspace(0.0, T, 16 * pb.settings.intervals + 1)
    rot = _heading_turn(t, ansatz(t), pb.slip.u_y(t, Om), b)

    def state(tt: np.ndarray) -> np.ndarray:
        out = ansatz(tt)
        out[:, 2] += rot
        return out

    return _Guess(T, state, lambda tt: A * np.cos(Om * np.asarray(tt)))


def _cosine_grid_best(pb: GaitProblem) -> tuple[float, float, np.ndarray]:
    s = pb.settings
    n_A = 41
    A = np.linspace(pb.settings.tau_max / n_A, pb.settings.tau_max, n_A)
    W = (
        pb.Omega * np.geomspace(1 / PERIOD_RANGE, PERIOD_RANGE, 13)
        if pb.settings.free_period
        else np.array([pb.Omega])
    )
    # only a starting point for the optimizer, whose own result is checked
    v, Z = _balance_grid(pb, A, W, 6)  # (A, Omega)
    B_w = Z[..., 2 * 6 + 2]
    if pb.settings.objective == "max_speed":
        score = np.where(np.isfinite(v), v, -np.inf)
        i, j = map(int, np.unravel_index(np.argmax(score), score.shape))
        return float(A[i]), float(W[j]), Z[i, j]
    # a target: on each frequency the smallest amplitude that reaches it (first branch)
    best, arg = math.inf, None
    for j in range(W.size):
        ok = np.nonzero(np.isfinite(v[:, j]) & (v[:, j] >= pb.settings.v_ref))[0]
        if ok.size == 0:
            continue
        i = int(ok[0])
        if pb.settings.objective == "min_torque_rms":
            J = A[i]
        else:  # mean(tau omega) = A B_w / 2 (B_w: cos amplitude of omega)
            J = A[i] * B_w[i, j] / 2 / pb.settings.v_ref
        if J < best:
            best, arg = J, (float(A[i]), float(W[j]), Z[i, j])
    if arg is None:
        raise ConvergenceError(
            f"no cosine with A <= tau_max={s.tau_max:g} reaches v_ref={s.v_ref:g}",
            status="infeasible",
            hint="raise tau_max, lower v_ref or allow free_period",
        )
    return arg


def _balance_grid(
    pb: GaitProblem, A: np.ndarray, W: np.ndarray, K: int
) -> tuple[np.ndarray, np.ndarray]:
    """Mean speeds (18) ``(nA, nW)`` and coefficients ``(nA, nW, 4K+1)`` of the ``K``-term
    balance on the grid ``A x W``, NaN where unconverged: the numbers of
    ``harmonic_balance_grid(..., accuracy="ignore")`` (the same batch Newton and
    continuation) without its accuracy estimates and its xarray Dataset, whose import
    (with the array libraries xarray probes, dask among them) was a third of a cold
    :func:`optimize_gait`."""
    L, x, slip = HarmonicLayout(K), pb.params.as_vector(), pb.slip
    AA, WW = np.meshgrid(A, W, indexing="ij")
    f = np.column_stack(
        [AA.ravel(), WW.ravel(), np.full(AA.size, slip.A_y), np.full(AA.size, slip.B_y)]
    )
    z0 = initial_guess_batch(pb.params, f[:, 0], f[:, 1], slip)
    z0 = np.array([HarmonicLayout(1).resize(g, K) for g in z0])
    z, res, ok = newton_batch(z0, x, f, K)
    Z, R, OK = (
        z.reshape(A.size, W.size, L.size),
        res.reshape(A.size, W.size),
        ok.reshape(A.size, W.size),
    )
    _continue_failed(pb.params, slip, K, A, W, grid=(Z, R, OK))
    zs = np.nan_to_num(Z.reshape(-1, L.size)).T
    speed = mean_speed_equation(zs, pb.params.b, f[:, 1:].T, K).reshape(A.size, W.size)
    speed[~OK] = np.nan
    return speed, np.where(OK[..., None], Z, np.nan)


@dataclass(frozen=True)
class _Guess:
    """A start: time -> state ``(u_x, omega, theta)`` on ``[0, T]``, torque, period."""

    T: float
    state: Callable[[np.ndarray], np.ndarray]
    torque: Callable[[np.ndarray], np.ndarray]
    controls: np.ndarray | None = None


def _guess_from_orbit(orbit: PeriodicOrbit, A: float) -> _Guess:
    T = orbit.period
    # rotate theta so that the displacement of the orbit is along +x
    t = np.linspace(0.0, T, 16 * orbit.intervals + 1)
    rot = _heading_turn(t, orbit.state(t), orbit.slip.u_y(t, orbit.Omega), orbit.params.b)

    def state(tt: np.ndarray) -> np.ndarray:
        s = orbit.state(tt)
        s[:, 2] += rot
        return s

    return _Guess(T, state, lambda tt: A * np.cos(2 * np.pi * np.asarray(tt) / T))


def _heading_turn(t: np.ndarray, states: np.ndarray, u_y: np.ndarray | float, b: float) -> float:
    """The angle [rad] to add to a guess's heading so that its displacement over the period
    ``t[0] .. t[-1]`` is along ``+x`` (the NLP's rotation symmetry fixed as in the
    transcription): eqs. (9)-(10) integrated on the samples ``states`` ``(n, 3)`` =
    ``(u_x, omega, theta)``, ``u_y`` the slip (12) there, ``b`` [length]."""
    u, v, th = states[:, 0], u_y + b * states[:, 1], states[:, 2]
    dx = np.trapezoid(u * np.cos(th) - v * np.sin(th), t)
    dy = np.trapezoid(u * np.sin(th) + v * np.cos(th), t)
    return -math.atan2(dy, dx)


def _guess_from_gait(g: Gait) -> _Guess:
    return _Guess(g.period, lambda tt: g.state(tt)[:, :3], g.torque, g.controls)


def _initial(pb: GaitProblem, tr: Transcription, start: _Guess) -> np.ndarray:
    S = tr.S
    T = start.T
    mesh = collocation_mesh(S.scheme, S.d)
    phase = (np.arange(S.N)[:, None] + mesh.tau[None, :]) / S.N  # (N, d+1)
    st = start.state(phase.ravel() * T).reshape(S.N, S.d + 1, 3)
    w = np.zeros(tr.size)
    if S.rotor:  # Omega_r = -(1/I_r) int tau, its mean that of omega
        fine = np.linspace(0.0, T, 64 * S.N + 1)
        tq = start.torque(fine)
        cum = np.concatenate([[0.0], np.cumsum(0.5 * (tq[1:] + tq[:-1]) * np.diff(fine))])
        rot = -cum / pb.settings.rotor_inertia
        rot_pts = np.interp(phase.ravel() * T, fine, rot).reshape(S.N, S.d + 1, 1)
        rot_pts += np.mean(st[:, :, 1]) - np.mean(rot)
        st = np.concatenate([st, rot_pts], axis=2)
    w[tr.Xi] = st[:, 0, :]
    w[tr.Zi] = st[:, 1:, :]
    if S.free_period:
        w[tr.i_T] = T
    w[tr.i_u] = _initial_controls(S, start, T, pb.settings.tau_max)
    if S.stability:  # the guess orbit's own sensitivities: the variational rows hold at w0
        t_col = (phase[:, 1:] * T).ravel()
        taus = np.clip(start.torque(t_col), -pb.settings.tau_max, pb.settings.tau_max).reshape(
            S.N, S.d
        )
        X0, Zc = st[:, 0, :], st[:, 1:, :]
        PX, PZ = variational_points(S.scheme, S.d, X0, Zc, taus, T=T, p=pb.p(T))
        w[tr.PXi] = PX[1:-1].transpose(0, 2, 1).reshape(S.N - 1, 4)  # vec: column-major
        w[tr.PZi] = PZ.transpose(0, 1, 3, 2).reshape(S.N, S.d, 4)
    return w


def _initial_controls(S: Structure, start: _Guess, T: float, tau_max: float) -> np.ndarray:
    fine = (np.arange(S.N)[:, None] + (np.arange(16)[None, :] + 0.5) / 16) / S.N
    tq = np.clip(start.torque(fine.ravel() * T), -tau_max, tau_max).reshape(S.N, 16)
    if S.control == "piecewise":
        u = tq.mean(axis=1)
        return np.clip(u - u.mean(), -tau_max, tau_max)
    if S.control == "cosine":
        s = fine.ravel()
        return np.array([max(1e-3 * tau_max, 2 * np.mean(tq.ravel() * np.cos(2 * np.pi * s)))])
    s = fine.ravel()
    i = np.arange(1, S.K + 1)[None, :]
    a = 2 * np.mean(tq.ravel()[:, None] * np.cos(2 * np.pi * i * s[:, None]), axis=0)
    b = 2 * np.mean(tq.ravel()[:, None] * np.sin(2 * np.pi * i * s[:, None]), axis=0)
    return np.concatenate([a, b])


def _bounds(pb: GaitProblem, tr: Transcription) -> tuple[np.ndarray, np.ndarray]:
    S = tr.S
    lbx, ubx = np.full(tr.size, -np.inf), np.full(tr.size, np.inf)
    T0 = 2 * math.pi / pb.Omega
    if S.free_period:
        lbx[tr.i_T], ubx[tr.i_T] = T0 / PERIOD_RANGE, T0 * PERIOD_RANGE
    if S.control == "piecewise":
        lbx[tr.i_u], ubx[tr.i_u] = -pb.settings.tau_max, pb.settings.tau_max
    elif S.control == "cosine":
        lbx[tr.i_u], ubx[tr.i_u] = 0.0, pb.settings.tau_max
    elif S.homogeneous or S.anchored:  # b_1 = 0: the time shift of the autonomous
        lbx[tr.i_u[S.K]] = ubx[tr.i_u[S.K]] = 0.0  # problem, or the anchored phase
        if S.anchored:
            lbx[tr.i_u[0]] = 0.0  # a_1 >= 0
    return lbx, ubx


# --------------------------------------------------------------------------- globalization
def _cosine_guess(pb: GaitProblem, A: float) -> _Guess:
    orbit = periodic_orbit(
        pb.params,
        CosineTorque(A=A, Omega=pb.Omega),
        slip=pb.slip,
        intervals=pb.settings.intervals,
        degree=pb.settings.degree,
        scheme=pb.settings.scheme,
        heading=True,
        accuracy="ignore",  # only a start: the optimum's own accuracy is checked
    )
    return _guess_from_orbit(orbit, A)


def _square(start: _Guess, A: float, shift: float = 0.0) -> _Guess:
    """The start's states with the square wave ``A sign(cos(2 pi (t / T - shift)))``
    (the bang-bang shape of the max-speed optimum)."""
    T = start.T

    def torque(tt: np.ndarray) -> np.ndarray:
        return A * np.sign(np.cos(2 * np.pi * (np.asarray(tt) / T - shift)))

    return _Guess(T, start.state, torque)


def _start_plan(pb: GaitProblem, first: _Guess, n: int | None) -> list[tuple[str, Callable]]:
    """The starts of the globalized solve, cheap ones first: (name, () -> Gait)."""
    plan: list[tuple[str, Callable]] = [("first", lambda: _solve_gait(pb, first))]
    if pb.settings.stability_margin is not None:
        free: dict[str, Gait] = {}

        def unconstrained() -> Gait:
            if "g" not in free:
                free["g"] = _global_gait(pb.with_settings(stability_margin=None), first, None)
            return free["g"]

        plan += [
            ("continuation", lambda: _solve_gait(pb, _guess_from_gait(unconstrained()))),
            ("homotopy", lambda: _homotopy(pb, unconstrained())),
        ]
    A = max(float(np.max(np.abs(first.torque(np.linspace(0, first.T, 257))))), 1e-3)
    A = pb.settings.tau_max if pb.settings.objective == "max_speed" else min(A, pb.settings.tau_max)
    if n is None and pb.settings.stability_margin is not None:
        return plan  # the square wave is far from a margin's optimum (measured: infeasible)
    plan.append((_phase_name(0, 1), lambda: _solve_gait(pb, _square(first, A))))
    # a prescribed slip makes the phase of the waveform matter, and on the mesh each phase
    # of a bang-bang gait is its own local optimum (Fig. 2 sleigh, affine slip: 0.3566 to
    # 0.3919 over the phases): a scan of square-wave phases at the mesh's resolution
    m = _phase_count(pb)
    scan = [_phase_start(pb, first, A, k, m) for k in range(1, m)]
    if n is None:  # "auto": the coarse phases; _refined_phases adds the fine ones
        stride = _phase_stride(m)
        return plan + scan[stride - 1 :: stride]
    for frac in (1.0, 0.5, 0.25, 0.75):
        name = f"cosine {frac:g} tau_max"
        plan.append(
            (name, lambda f=frac: _solve_gait(pb, _cosine_guess(pb, f * pb.settings.tau_max)))
        )
    plan += scan or [("square shifted 1/4", lambda: _solve_gait(pb, _square(first, A, 0.25)))]
    return plan[:n]


def _phase_count(pb: GaitProblem) -> int:
    """The phases of the square-wave scan (the square itself the first): 0 where there is
    no scan (autonomous: a shift is a symmetry; or the phase is pinned)."""
    if pb.settings.objective != "max_speed" or pb.slip.is_homogeneous or pb.settings.anchor_phase:
        return 0
    return min(pb.settings.intervals, PHASE_SCAN)


def _phase_name(k: int, m: int) -> str:
    """The name of the start at phase ``k / m``: "square" (``k = 0``), "square shifted k/m"."""
    return "square" if k == 0 else f"square shifted {k}/{m}"


def _phase_start(pb: GaitProblem, first: _Guess, A: float, k: int, m: int) -> tuple[str, Callable]:
    """The start "square shifted k/m": the square wave delayed by ``k / m`` of a period."""
    return _phase_name(k, m), lambda: _solve_gait(pb, _square(first, A, k / m))


def _refined_phases(
    pb: GaitProblem, first: _Guess, found: list[tuple[str, Gait]]
) -> list[tuple[str, Callable]]:
    """The fine phases of the ``"auto"`` scan: every phase of the mesh within
    :data:`PHASE_STRIDE` of the best coarse phase (of each coarse phase at the best optimum,
    within :data:`SAME_OPTIMUM`: a tie decided by the last bits would otherwise pick the
    phases to refine).

    Why a coarse-to-fine scan finds the optimum of the full one: the slip (12) is one
    harmonic, so the best speed over a start's phase is a smooth function of it, one peak
    a period (Fig. 2 sleigh, affine slip: the optima 0.3861, 0.3919, 0.3873, 0.3624 ... from
    the phases 0, 1/8, 2/8, 3/8 ...); the 8 coarse phases bracket the peak and the fine ones
    about it find it on the mesh's resolution, with 13 solves instead of 31 (the same
    optimum as the full scan's on three slips: ``tests/optimal/test_phase_scan.py``).
    """
    m = _phase_count(pb)
    stride = _phase_stride(m)
    if stride == 1:  # every phase is coarse
        return []
    solved = dict(found)
    coarse = ((k, _phase_name(k, m)) for k in range(0, m, stride))
    by_phase = {k: solved[name] for k, name in coarse if name in solved}
    if not by_phase:
        return []
    top = max(g.objective_value for g in by_phase.values())  # max speed: the larger
    peaks = [k for k, g in by_phase.items() if g.objective_value >= top - SAME_OPTIMUM * abs(top)]
    near = {(k + j) % m for k in peaks for j in range(1 - stride, stride)}
    fine = sorted(near - set(range(0, m, stride)))
    return [_phase_start(pb, first, pb.settings.tau_max, k, m) for k in fine]


def _phase_stride(m: int) -> int:
    """The coarse scan's stride over ``m`` phases: :data:`PHASE_STRIDE`, or 1 (every phase)
    on a mesh of at most twice that."""
    return PHASE_STRIDE if m > 2 * PHASE_STRIDE else 1


def _homotopy(pb: GaitProblem, free: Gait) -> Gait:
    """From the unconstrained optimum, the margin raised in geometric steps of the radius
    at ``T0`` (``exp(exponent T0)`` of the free optimum to ``1 - margin``), each at most
    :data:`HOMOTOPY_STEP` smaller (larger steps from the free optimum can end in IPOPT's
    local infeasibility near the edge of the feasible margins)."""
    assert pb.settings.stability_margin is not None
    T0 = 2 * math.pi / pb.Omega
    rho_free, rho = math.exp(free.floquet_exponent * T0), 1.0 - pb.settings.stability_margin
    if rho_free <= rho:  # the margin is inactive at the free optimum
        return _solve_gait(pb, _guess_from_gait(free))
    g = free
    n = min(16, max(2, math.ceil(math.log(rho_free / rho) / -math.log(HOMOTOPY_STEP))))
    for s in np.arange(1, n + 1) / n:
        r = rho_free ** (1 - s) * rho**s
        g = _solve_gait(pb.with_settings(stability_margin=1.0 - r), _guess_from_gait(g))
    return g


def _global_gait(pb: GaitProblem, start: Gait | _Guess | None, n: int | None) -> Gait:
    """Solve from every start of :func:`_start_plan`, keep the best feasible optimum."""
    if start is None:
        first = _cosine_guess(pb, 0.7 * pb.settings.tau_max)
    elif isinstance(start, Gait):
        first = _guess_from_gait(start)
    else:
        first = start
    outcomes: list[dict[str, Any]] = []
    found: list[tuple[str, Gait]] = []
    _run_starts(_start_plan(pb, first, n), outcomes, found)
    if n is None:
        _run_starts(_refined_phases(pb, first, found), outcomes, found)
    if not found:
        raise ConvergenceError(
            f"gait optimization {_label(pb)}: "
            f"no start converged ({', '.join(o['start'] + ': ' + o['status'] for o in outcomes)})",
            status=outcomes[-1]["status"],
            hint="try another control parameterization, more intervals, more starts or a guess",
            stats={"starts": outcomes},
        )
    name, best = _best(pb, found)
    values = sorted(g.objective_value for _, g in found)
    optima = [
        v
        for i, v in enumerate(values)
        if i == 0 or abs(v - values[i - 1]) > SAME_OPTIMUM * max(abs(v), 1e-300)
    ]
    spread = (values[-1] - values[0]) / max(abs(best.objective_value), 1e-300)
    return replace(
        best,
        stats=best.stats
        | {
            "start": name,
            "starts": outcomes,
            "local_optima": optima,
            "optima_spread": spread,
            "effort": "auto" if n is None else n,
        },
    )


def _run_starts(
    plan: list[tuple[str, Callable]],
    outcomes: list[dict[str, Any]],
    found: list[tuple[str, Gait]],
) -> None:
    """Solve from each start of ``plan``; a row per start to ``outcomes`` (name, IPOPT
    status, objective, iterations, post-check, wall time), each converged gait to ``found``."""
    for name, run in plan:
        wall = time.perf_counter()
        row: dict[str, Any] = {"start": name}
        try:
            g = run()
        except ConvergenceError as exc:
            row |= {
                "status": str(exc.status),
                "objective": None,
                "iterations": exc.stats.get("iterations"),
            }
        else:
            row |= {
                "status": g.stats["status"],
                "objective": g.objective_value,
                "iterations": g.stats["iterations"],
                "post_check": g.status,
            }
            found.append((name, g))
        outcomes.append(row | {"wall_time_s": time.perf_counter() - wall})


def _label(pb: GaitProblem) -> str:
    """``(objective, control, tau_max=...)``: a solve's name in messages."""
    s = pb.settings
    return f"({s.objective}, {s.control}, tau_max={s.tau_max:g})"


def _best(pb: GaitProblem, found: list[tuple[str, Gait]]) -> tuple[str, Gait]:
    """The best optimum: those that pass the margin post-check first, then by objective;
    within :data:`SAME_OPTIMUM` the earliest start (a deterministic choice)."""
    ok = [(n, g) for n, g in found if g.status != "below margin"] or found
    sign = -1.0 if pb.settings.objective == "max_speed" else 1.0
    top = min(sign * g.objective_value for _, g in ok)
    for n, g in ok:
        if sign * g.objective_value <= top + SAME_OPTIMUM * max(abs(top), 1e-300):
            return n, g
    raise AssertionError("unreachable")  # pragma: no cover


def _with_accuracy(g: Gait, max_error: float) -> Gait:
    """The accuracy estimate of the gait's mean speed: its relative difference to the
    replay's (the second of two periods from the orbit's state, CasADi's CVODES:
    :func:`_check_replay`), plus the replay's own change from the first period to
    the second (what is left of a start off the true limit cycle: a bound, not an estimate,
    for a stable gait)."""
    try:
        v_one, end = _check_replay(g, g.initial_state())
        v_rep, _ = _check_replay(g, end)
        err = (abs(g.mean_speed - v_rep) + abs(v_rep - v_one)) / max(abs(v_rep), 1e-12 * g.tau_max)
    except ConvergenceError:
        v_rep, err = math.nan, math.inf
    if not math.isfinite(err):
        v_rep, err = math.nan, math.inf
    stats = {"replay_mean_speed": v_rep, "accuracy": err, "max_error": max_error}
    return replace(g, stats=g.stats | stats)


def _check_replay(g: Gait, x0: np.ndarray) -> tuple[float, np.ndarray]:
    """One period of the gait's exact waveform from ``x0 = (u_x, omega, x, y, theta)``,
    interval by interval (:func:`~swimopt.optimal._nlp.replay_interval`): its mean speed (as
    :func:`simulate_gait`'s) and the end state. Independent of the collocation.

    Why CVODES at :data:`CHECK_TOLERANCES`: the check needs no scipy (whose import was 0.6 s
    CPU of a cold gait); Adams at rtol 1e-10 left 2.4e-10 in the mean speed of the Fig. 2
    max-speed gait, at 1e-13 2e-14 (the former DOP853 check at 1e-10: 2e-13), 26 ms."""
    K = g.settings.harmonics if g.control == "fourier" else 0
    F = replay_interval(g.control, K, *CHECK_TOLERANCES)
    L = replay_layout(g.control, K)
    T, N = g.period, g.intervals
    P, slip = g.params, g.slip
    y = np.asarray(x0, dtype=float)
    for k in range(N):
        coef = g.controls[k] if g.control == "piecewise" else g.controls
        q = L.pack(
            **physical_fields(P, slip),
            Omega=g.Omega,
            t_start=k * T / N,
            h=T / N,
            coef=coef,
        )
        try:
            y = np.asarray(F(x0=y, p=q)["xf"]).ravel()
        except RuntimeError as exc:  # CVODES's failure (too many steps, a NaN)
            raise ConvergenceError("replay of the gait", status=str(exc)[:200]) from None
    first = np.asarray(x0, dtype=float)
    chord = math.hypot(y[2] - first[2], y[3] - first[3]) / T
    return chord * arc_factor(g.turn_rate * T / 2), y


def _shifted_controls(tr: Transcription, w: np.ndarray, shift: float) -> np.ndarray:
    """``w`` with the waveform delayed by ``shift`` mesh intervals (piecewise: blended with
    the neighbouring interval; Fourier: its phases rotated); the states are unchanged."""
    S, w = tr.S, w.copy()
    U = w[tr.i_u]
    if S.control == "piecewise":
        w[tr.i_u] = (1 - abs(shift)) * U + abs(shift) * np.roll(U, 1 if shift > 0 else -1)
    elif S.control == "fourier":
        ph = 2 * np.pi * np.arange(1, S.K + 1) * shift / S.N
        a, b = U[: S.K], U[S.K :]
        w[tr.i_u] = np.concatenate(
            [a * np.cos(ph) - b * np.sin(ph), a * np.sin(ph) + b * np.cos(ph)]
        )
    return w


def _lost_continuation(
    pb: GaitProblem,
    tr: Transcription,
    w0: np.ndarray,
    p: np.ndarray,
    *,
    what: str,
    hint: str,
    **bounds: np.ndarray,
) -> tuple[np.ndarray, dict[str, Any]]:
    """Negative power lost: continuation in the smoothing of ``max(P, 0)``.

    Blunt corners first (:data:`LOST_CONTINUATION`; those optima are unique: measured the
    same from every perturbed start). Sharpening breaks a symmetry: the partial interval of
    each pulse goes to its leading or its trailing edge, two local optima (0.809426 and
    0.809530 on the Fig. 2 sleigh, issue 19) that the last bits of the start chose between.
    So the rest of the continuation runs from the blunt optimum and from it delayed and
    advanced by a quarter interval (the two branches, chosen on purpose), the best kept.
    """
    eps = GAIT_PARAMETERS.slice("eps_lost")
    for factor in LOST_CONTINUATION[:-1]:
        p_blunt = p.copy()
        p_blunt[eps] *= factor
        w0, _ = _solve(tr.solver, what=what, hint=hint, x0=w0, p=p_blunt, **bounds)
    best, error = None, None
    for shift in LOST_BRANCH_SHIFTS if tr.S.control != "cosine" else (0.0,):
        try:
            w = _shifted_controls(tr, w0, shift)
            p_last = p.copy()
            p_last[eps] *= LOST_CONTINUATION[-1]
            w, _ = _solve(tr.solver, what=what, hint=hint, x0=w, p=p_last, **bounds)
            w, st = _solve(tr.solver, what=what, hint=hint, x0=w, p=p, **bounds)
        except ConvergenceError as exc:
            error = exc
            continue
        if best is None or st["objective"] < best[1]["objective"] - 1e-12:
            best = (w, st | {"lost_branch_shift": shift})
    if best is None:
        assert error is not None
        raise error
    return best


def _solve_gait(pb: GaitProblem, start: Gait | _Guess) -> Gait:
    """Transcribe, start, solve, evaluate: one gait (one local solve)."""
    tr = transcribe(pb.structure())
    if isinstance(start, Gait):
        start = _guess_from_gait(start)
    w0 = _initial(pb, tr, start)
    lbx, ubx = _bounds(pb, tr)
    p = pb.p()
    wall = time.perf_counter()
    what = f"gait optimization {_label(pb)}"
    hint = "try another control parameterization, more intervals, or a guess gait"
    bounds = {"lbx": lbx, "ubx": ubx, "lbg": tr.lbg, "ubg": tr.ubg}
    if pb.settings.negative_power == "lost" and pb.settings.objective == "min_cost_of_transport":
        w, stats = _lost_continuation(pb, tr, w0, p, what=what, hint=hint, **bounds)
    else:
        w, stats = _solve(tr.solver, what=what, hint=hint, x0=w0, p=p, **bounds)
    stats = stats | {
        "total_wall_time_s": time.perf_counter() - wall,
        "anchor_phase": pb.settings.anchor_phase,
    }
    return _gait(pb, tr, w, p, stats)


def _gait(pb: GaitProblem, tr: Transcription, w: np.ndarray, p: np.ndarray, stats: dict) -> Gait:
    S = tr.S
    T = float(w[tr.i_T]) if S.free_period else float(GAIT_PARAMETERS.unpack(p).T)
    p = p.copy()
    p[GAIT_PARAMETERS.slice("T")] = T
    v, P, Pp, T2, _, _ = (float(x) for x in tr.metrics(w, p))
    X, Z = w[tr.Xi], w[tr.Zi]
    last = X[0].copy()
    last[2] += pb.settings.turn_rate * T
    U = w[tr.i_u]
    g = Gait(
        params=pb.params,
        slip=pb.slip,
        settings=pb.settings,
        period=T,
        controls=U,
        mesh_states=np.vstack([X, last]),
        collocation_states=Z,
        mean_speed=v,
        mean_power=P,
        mean_positive_power=Pp,
        torque_rms=math.sqrt(max(T2, 0.0)),
        peak_torque=0.0,
        monodromy=np.eye(2),
        margin_period=2 * math.pi / pb.Omega,
        stats=stats,
    )
    mesh = collocation_mesh(S.scheme, S.d)
    pts = np.vstack([X[-1][None, :], Z[-1]])
    drift = float(mesh.D @ pts[:, 2] - X[0, 2] - pb.settings.turn_rate * T)
    g = replace(g, stats=g.stats | {"heading_drift_error": drift})
    t_col = ((np.arange(S.N)[:, None] + mesh.tau[None, 1:]) / S.N) * T
    taus = g.torque(t_col.ravel()).reshape(S.N, S.d)
    M = monodromy(S.scheme, S.d, X, Z, taus, T=T, p=p)
    if tr.monodromy is not None:
        M_nlp = np.asarray(tr.monodromy(w, p)).reshape(2, 2, order="F")
        g = replace(g, stats=g.stats | {"nlp_monodromy": M_nlp.tolist()})
    fine = np.linspace(0.0, T, 64 * S.N, endpoint=False)
    return replace(g, monodromy=M, peak_torque=float(np.max(np.abs(g.torque(fine)))))


# --------------------------------------------------------------------------- replay
def _replay_rhs(gait: Gait) -> Callable[[float, np.ndarray, float | None], list[float]]:
    """Scalar right-hand side of eqs. (7)-(11), the rotor and the energy integrals."""
    P, slip, W = gait.params, gait.slip, gait.Omega
    m, b, c, alpha, I_r = P.m, P.b, P.c, P.alpha, gait.rotor_inertia
    Ay, By = slip.A_y, slip.B_y
    K = gait.harmonics
    coef = gait.controls

    def torque(t: float) -> float:
        if gait.control == "cosine":
            return coef[0] * math.cos(W * t)
        return sum(
            coef[i] * math.cos((i + 1) * W * t) + coef[K + i] * math.sin((i + 1) * W * t)
            for i in range(K)
        )

    def rhs(t: float, y: np.ndarray, U: float | None) -> list[float]:
        tau = U if U is not None else torque(t)
        wt = W * t
        u_y, du_y = slip_velocity(Ay, By, math.sin(wt), math.cos(wt), W)
        du_x, dom = velocity_rhs(y[0], y[1], tau, u_y, du_y, m=m, b=b, c=c, alpha=alpha)
        dx, dy, dth = pose_rhs(y[0], y[1], y[4], u_y, b=b, cos=math.cos, sin=math.sin)
        power = tau * (y[1] - y[5]) if I_r else tau * y[1]
        d_rot = -tau / I_r if I_r else 0.0
        return [du_x, dom, dx, dy, dth, d_rot, power, max(power, 0.0), tau * tau]

    return rhs


#: the most periods :func:`simulate_gait` replays (each is ``intervals`` DOP853 solves; a
#: million periods ran for hours, ten million ran out of memory). Raise it
#: (``swimopt.optimal.optimize.MAX_REPLAY_PERIODS = ...``) for a longer replay.
MAX_REPLAY_PERIODS = 10_000
#: the most right-hand-side evaluations of one mesh interval of :func:`simulate_gait`
#: (hundreds on a gait's own scale even at rtol 1e-16; an initial speed of 1e12 made the
#: turning rate's dynamics so fast that DOP853 stepped 1e-11 time units at a time, without
#: end). Raise it (``swimopt.optimal.optimize.MAX_INTERVAL_EVALUATIONS = ...``) if needed.
MAX_INTERVAL_EVALUATIONS = 200_000


class _ReplayBudget(Exception):
    """An interval of the replay used up :data:`MAX_INTERVAL_EVALUATIONS`."""


@dataclass(frozen=True)
class GaitReplay(DictReads):
    """The direct replay of a gait's waveform (:func:`simulate_gait`).

    Attributes
    ----------
    mean_speed
        Distance over the last period / ``T``, arc-corrected when circling [length/time].
    mean_power, mean_positive_power
        Mean of ``tau omega`` and of ``max(tau omega, 0)`` over the last period [power].
    torque_rms
        Of the last period [torque].
    periodicity_error
        Max-norm of the change of ``(u_x, omega)`` over the last period.
    final_state
        ``(u_x, omega, x, y, theta)`` at the end.
    t, states
        The mesh-interval ends [time] and the states there, ``(len(t), 5)``.
    max_rotor_relative_speed
        The largest ``|omega_r - omega|`` (rotor model), ``None`` without a rotor.

    ``replay["mean_speed"]`` (the former dict) still reads, deprecated, for one round.
    """

    mean_speed: float
    mean_power: float
    mean_positive_power: float
    torque_rms: float
    periodicity_error: float
    final_state: np.ndarray = field(repr=False)
    t: np.ndarray = field(repr=False)
    states: np.ndarray = field(repr=False)
    max_rotor_relative_speed: float | None = None

    def to_dict(self) -> dict:
        """The numbers (JSON-ready, without the arrays ``t`` and ``states``)."""
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in ("t", "states")}
        out["final_state"] = [float(v) for v in self.final_state]
        return out


def simulate_gait(
    gait: Gait,
    *,
    periods: int = 1,
    x0: ArrayLike | None = None,
    rtol: float = 1e-12,
    atol: float = 1e-13,
) -> GaitReplay:
    """Replay the gait's waveform by direct integration (scipy DOP853, interval by interval).

    Independent of the collocation: the exact waveform drives eqs. (7)-(11) and the
    rotor, integrated piece by piece (the torque is smooth within a mesh interval).

    Parameters
    ----------
    gait
        The gait.
    periods
        Periods to simulate, in ``[1, MAX_REPLAY_PERIODS]``.
    x0
        ``(u_x, omega, x, y, theta)`` at ``t = 0``; default the orbit's own initial state.
    rtol, atol
        Integrator tolerances, in ``[MIN_TOLERANCE, 1e-3]`` (``MIN_TOLERANCE`` = 1e-16,
        :mod:`swimopt._validation`).

    Returns
    -------
    GaitReplay
    """
    require("gait", gait, Gait)
    periods = check_size(
        "periods",
        periods,
        low=1,
        high=MAX_REPLAY_PERIODS,
        setting="swimopt.optimal.optimize.MAX_REPLAY_PERIODS",
    )
    rtol, atol = check_tolerance("rtol", rtol), check_tolerance("atol", atol)
    if x0 is not None:
        x0 = check_array("x0", x0, ndim=1)
        if x0.shape != (5,):
            raise InvalidParameterError("x0", x0.tolist(), "5 numbers (u_x, omega, x, y, theta)")
    from scipy.integrate import solve_ivp  # here: its import is most of a cold gait's replay

    unbounded_rhs, evaluations = _replay_rhs(gait), [0]

    def rhs(t: float, y: np.ndarray, U: float | None) -> list[float]:
        evaluations[0] += 1
        if evaluations[0] > MAX_INTERVAL_EVALUATIONS:
            raise _ReplayBudget
        return unbounded_rhs(t, y, U)

    I_r = gait.rotor_inertia
    s0 = gait.initial_state() if x0 is None else x0
    om_r0 = gait.mesh_states[0, 3] if I_r else 0.0
    y = np.concatenate([s0, [om_r0, 0.0, 0.0, 0.0]])
    T, N = gait.period, gait.intervals
    edges = np.linspace(0.0, T * periods, N * periods + 1)
    ys, rel = [y], 0.0
    for k, (a, b) in enumerate(itertools.pairwise(edges)):
        U = float(gait.controls[k % N]) if gait.control == "piecewise" else None
        evaluations[0] = 0
        try:
            sol = solve_ivp(
                rhs,
                (a, b),
                ys[-1],
                method="DOP853",
                rtol=rtol,
                atol=atol,
                args=(U,),
                dense_output=I_r is not None,
            )
        except _ReplayBudget:
            raise ConvergenceError(
                f"replay of the gait: mesh interval {k} took more than "
                f"{MAX_INTERVAL_EVALUATIONS} right-hand-side evaluations",
                status="evaluation budget exceeded",
                hint="an initial state x0 far from the gait's scale makes the dynamics stiff: "
                "start on the orbit (x0=None) or nearer it; or raise "
                "swimopt.optimal.optimize.MAX_INTERVAL_EVALUATIONS",
            ) from None
        if not sol.success:
            raise ConvergenceError("replay of the gait", status=sol.message)
        if I_r:
            tt = np.linspace(a, b, 9)
            yy = sol.sol(tt)
            rel = max(rel, float(np.max(np.abs(yy[5] - yy[1]))))
        ys.append(sol.y[:, -1])
    Y = np.array(ys)
    first, end = Y[-N - 1], Y[-1]
    chord = math.hypot(end[2] - first[2], end[3] - first[3]) / T
    return GaitReplay(
        mean_speed=chord * arc_factor(gait.turn_rate * T / 2),
        mean_power=(end[6] - first[6]) / T,
        mean_positive_power=(end[7] - first[7]) / T,
        torque_rms=math.sqrt((end[8] - first[8]) / T),
        periodicity_error=float(np.max(np.abs(end[:2] - first[:2]))),
        final_state=end[:5],
        t=edges,
        states=Y[:, :5],
        max_rotor_relative_speed=rel if I_r else None,
    )
