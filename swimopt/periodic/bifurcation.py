"""Special points of periodic-orbit branches: test functions, location, branch switching,
and curves of special points in two parameters.

**Test functions** (on the collocation's Floquet multipliers ``mu_i`` and the tangent):

* ``LP``: the parameter component of the unit tangent, ``t_lambda``;
* ``BP``: the determinant of the bordered matrix ``[g_w g_lambda; (W t)^T]`` (its sign
  from the sparse LU, scaled by its size at the bracket's start to locate): it changes
  sign where two branches cross and not at a fold, where the bordered matrix is regular;
* ``P1 = Re prod (mu_i - 1)``: zero when a real multiplier is at +1. For a forced system
  there is no trivial multiplier, so a zero of ``P1`` is a fold (``LP``: ``t_lambda``
  changes sign, the bordered determinant does not) or a branch point (``BP``: the
  bordered determinant changes sign). On the sleigh's symmetric orbits (``omega ->
  -omega`` with a half-period shift) the BP is the symmetry-breaking pitchfork: the
  critical eigenvector is reversed by the half-period map (``half_map_eigenvalue =
  -1``). ``P1`` is the test function of BP curves in two parameters;
* ``PD = Re prod (mu_i + 1)``: a multiplier at -1;
* ``NS = Re prod_{i<j} (mu_i mu_j - 1)``: a pair with ``mu_i mu_j = 1``; a zero is
  reported only when that pair is complex (on the unit circle), a real pair being a
  neutral saddle, no bifurcation.

For the two-dimensional velocity system ``mu_1 mu_2 = det M = exp(-int (c/m + m b
u_x / alpha) dt)`` (Liouville), below 1 whenever ``u_c > -alpha c / (m^2 b)``: the
sleigh has no NS there.

A sign change between two accepted points is **located** by the Illinois (modified
regula falsi) iteration on the arclength from the first point, each trial corrected
back onto the branch, until the bracket is below ``locate_tol (1 + |lambda|)``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.sparse.linalg as spla

from .._validation import check_int, check_real
from ..errors import ConvergenceError, InvalidParameterError
from .arclength import (
    CONTINUATION_PARAMETERS,
    ContinuationSettings,
    _Point,
    _Solver,
    gait_motion,
    symmetry_defect,
)
from .branch import KINDS, BifurcationCurve, Branch, SpecialPoint
from .collocation import transition_matrices

__all__ = ["bifurcation_curve", "detect", "locate", "test_functions"]

#: a located NS whose multipliers' imaginary parts are below this is a neutral saddle
NS_IMAG_TOL = 1e-8


def test_functions(mu: np.ndarray, tangent_lam: float) -> dict[str, float]:
    """The values of the module docstring's test functions at one point."""
    mu = np.asarray(mu, complex)
    pairs = [mu[i] * mu[j] - 1.0 for i in range(mu.size) for j in range(i + 1, mu.size)]
    return {
        "LP": float(tangent_lam),
        "P1": float(np.prod(mu - 1.0).real),
        "PD": float(np.prod(mu + 1.0).real),
        "NS": float(np.prod(pairs).real) if pairs else 1.0,
    }


def detect(previous: _Point, current: _Point, solver: _Solver | None = None) -> list[str]:
    """The kinds whose test function changes sign between two neighbouring points.

    Where ``P1`` or ``t_lambda`` changes sign (a multiplier +1 in between), the bordered
    determinant decides: BP when its sign changes (both points bordered by the first
    one's tangent, two extra LUs only in such an interval), else LP. Without a
    ``solver`` the points' own determinants (``_Point.det``) are compared."""
    a = test_functions(previous.mu, previous.t_lam)
    b = test_functions(current.mu, current.t_lam)
    changed = {k: a[k] * b[k] < 0 or (b[k] == 0.0 and a[k] != 0.0) for k in a}
    out = []
    if changed["P1"] or changed["LP"]:
        if solver is None:
            da, db = previous.det, current.det
        else:
            da = _det_or_zero(solver, previous.w, previous.lam, previous.t)
            db = _det_or_zero(solver, current.w, current.lam, previous.t)
        out.append("BP" if da[0] * db[0] <= 0 else "LP")
    out += [k for k in ("PD", "NS") if changed[k]]
    return out


def _det_or_zero(solver: _Solver, w, lam, t) -> tuple[float, float]:
    try:
        return solver.bordered_det(w, lam, t)
    except RuntimeError:  # exactly singular: on the branch point
        return (0.0, 0.0)


def _test_value(solver: _Solver, kind: str, y: np.ndarray, t_ref: np.ndarray, log_ref: float = 0.0):
    """The test function of ``kind`` at a corrected point (and the point)."""
    if kind == "LP":
        t = solver.tangent(*solver.split(y), t_ref)
        if float(np.sum(solver.weights * t * t_ref)) < 0:
            t = -t
        point = solver.point(y, t)
        return solver.split(t)[1], point
    point = solver.point(y, t_ref)
    if kind == "BP":  # the bordered determinant, scaled by its size at the bracket's start
        try:
            sign, log_abs = solver.bordered_det(*solver.split(y), t_ref)
        except RuntimeError:  # an exactly zero pivot: on the branch point itself
            return 0.0, point
        return sign * math.exp(min(log_abs - log_ref, 700.0)), point
    return test_functions(point.mu, solver.split(t_ref)[1])[kind], point


def locate(
    solver: _Solver, previous: _Point, current: _Point, kind: str, index: int
) -> SpecialPoint | None:
    """The special point of ``kind`` between two points (module docstring), or ``None``
    for a neutral saddle (``NS`` on a real pair)."""
    if kind not in KINDS:
        raise InvalidParameterError("kind", kind, f"one of {KINDS}")
    tol = solver.settings.locate_tol
    w8 = solver.weights
    s_b = float(np.sum(w8 * (current.y - previous.y) * previous.t))
    a, b = 0.0, s_b
    log_ref = solver.bordered_det(previous.w, previous.lam, previous.t)[1]
    fa, pa = _test_value(solver, kind, previous.y, previous.t, log_ref)
    fb, pb = _test_value(solver, kind, current.y, previous.t, log_ref)
    best = pb if abs(fb) < abs(fa) else pa
    side = 0
    for _ in range(100):
        if abs(b - a) < tol * (1.0 + abs(best.lam)) or fa == fb:
            break
        s = (a * fb - b * fa) / (fb - fa)
        y, _, status = solver.correct(previous.y + s * previous.t, previous.t, strict=False)
        if status != "converged":
            raise ConvergenceError(
                f"locating the {kind} point of the branch in {solver.problem.parameter}",
                status=status,
                hint="a smaller max_step brackets the point more closely",
            )
        fs, ps = _test_value(solver, kind, y, previous.t, log_ref)
        best = ps
        if fs == 0.0:
            break
        if fs * fb > 0:
            b, fb = s, fs
            if side == -1:
                fa *= 0.5
            side = -1
        else:
            a, fa = s, fs
            if side == 1:
                fb *= 0.5
            side = 1
    return _special_point(solver, best, kind, index)


def _special_point(solver: _Solver, point: _Point, kind: str, index: int):
    mu = point.mu
    if kind == "NS" and np.max(np.abs(mu.imag)) < NS_IMAG_TOL:
        return None
    motion = gait_motion(point.w, solver.problem, point.lam)
    symmetry, e = half_map_test(solver, point, -1.0 if kind == "PD" else 1.0)
    return SpecialPoint(
        kind,
        solver.problem.parameter,
        point.lam,
        mu,
        index,
        motion["u_c"],
        motion["turning_rate"],
        motion["mean_speed"],
        symmetry,
        e,
        point.w.copy(),
        point.t.copy(),
    )


def critical_direction(solver: _Solver, w: np.ndarray, lam: float, target: float):
    """The real eigenvector ``v`` of the monodromy for the multiplier nearest ``target``,
    the transition matrices, the ``dZ/dX`` blocks and the parameter vector."""
    p = solver.problem.p(**(solver.fixed | {solver.problem.parameter: lam}))
    Phi, dZ = transition_matrices(solver.system, w, p)
    M = np.eye(2)
    for P in Phi:
        M = P @ M
    mu, V = np.linalg.eig(M)
    k = int(np.argmin(np.abs(mu - target)))
    v = V[:, k].real
    return v / np.linalg.norm(v), Phi, dZ


def half_map_test(solver: _Solver, point: _Point, target: float) -> tuple[str, float]:
    """``(symmetry, e)``: ``e = v . S Phi_{T/2} v`` for the critical eigenvector ``v``
    (``S = diag(1, -1)``): -1 when the critical direction breaks the symmetry."""
    N, d = solver.problem.intervals, solver.problem.degree
    scale = 1.0 + float(np.max(np.abs(point.w)))
    if symmetry_defect(point.w, N, d) > 1e-7 * scale:
        return "asymmetric orbit", math.nan
    v, Phi, _ = critical_direction(solver, point.w, point.lam, target)
    half = np.eye(2)
    for P in Phi[: N // 2]:
        half = P @ half
    e = float(v @ (np.diag([1.0, -1.0]) @ half @ v))
    return ("symmetry-breaking" if e < 0 else "symmetric"), e


def null_vector(solver: _Solver, w: np.ndarray, lam: float) -> np.ndarray:
    """The kernel of ``g_w`` at a point with a multiplier +1, in the unknowns' layout:
    the critical eigenvector propagated through every interval (``X_{k+1} = Phi_k X_k``,
    ``Z_k = dZ_k/dX_k X_k``). The second direction at a branch point."""
    v, Phi, dZ = critical_direction(solver, w, lam, 1.0)
    N, d, n = solver.problem.intervals, solver.problem.degree, 2
    out = np.zeros(solver.n)
    x = v
    block = (d + 1) * n
    for k in range(N):
        out[k * block : k * block + n] = x
        out[k * block + n : (k + 1) * block] = dZ[k] @ x
        x = Phi[k] @ x
    return out


def refine_on_symmetric(solver: _Solver, point: SpecialPoint) -> SpecialPoint | None:
    """A BP found on an asymmetric branch, where it meets the symmetric branch, located
    again on that symmetric branch: the orbit is symmetrized and solved at
    ``lambda -+ delta`` on the symmetric subspace (``delta = 1e-5 (1 + |lambda|)``, widened
    tenfold up to twice until the bordered determinant brackets a sign change), then
    :func:`locate` between the two. ``None`` when that fails (the caller keeps the
    asymmetric-side point). On the asymmetric branch the pitchfork is a singular turning
    point of the parameter, so the direct location there is good to about 1e-7 only."""
    from .arclength import initial_point

    sym = _Solver(solver.problem, solver.settings, True, dict(solver.fixed))
    w0 = sym.project(point.unknowns)
    delta = 1e-5 * (1.0 + abs(point.value))
    for _ in range(3):
        ends = []
        for lam in (point.value - delta, point.value + delta):
            w = _natural_solve(sym, w0, lam, sym.settings.tol)
            if w is None:
                return None
            ends.append(initial_point(_at(sym, lam), w, 1))
        if ends[0].det[0] * ends[1].det[0] < 0:
            try:
                return locate(sym, ends[0], ends[1], "BP", point.index)
            except ConvergenceError:
                return None
        delta *= 10.0
    return None


def _at(solver: _Solver, lam: float) -> _Solver:
    """The solver with its problem's parameter value moved to ``lam`` (the start of
    :func:`~swimopt.periodic.arclength.initial_point`)."""
    import dataclasses

    problem = solver.problem
    moved = dataclasses.replace(problem, **_moved(problem, lam))
    out = _Solver(moved, solver.settings, solver.symmetric, dict(solver.fixed))
    return out


def _moved(problem, lam: float) -> dict:
    params, torque, slip = problem.at(**{problem.parameter: lam})
    if problem.parameter == "offset":
        return {"offset": lam}
    return {"params": params, "torque": torque, "slip": slip}


# --------------------------------------------------------------------------- curves
def _natural_solve(solver: _Solver, w0: np.ndarray, lam: float, tol: float):
    """Newton in the unknowns only, both parameters fixed; ``w`` or ``None``."""
    w = solver.project(w0.copy())
    for _ in range(12):
        try:
            g, jw, _ = solver.evaluate(w, lam)
        except InvalidParameterError:
            return None
        res = float(np.max(np.abs(g)))
        if not np.isfinite(res):
            return None
        if res <= tol:
            return w
        try:
            w = solver.project(w - spla.splu(solver.jacobian(jw)).solve(g))
        except RuntimeError:
            return None
    return None


def _psi(solver: _Solver, second: str, kind: str, first: float, value: float, w0: np.ndarray):
    """The test function of ``kind`` at ``(first, second = value)`` and ``(w, mu)``."""
    solver.fixed[second] = value
    # a tight orbit: the test function's noise sets how closely the curve is located
    w = _natural_solve(solver, w0, first, min(solver.settings.tol, 1e-12))
    if w is None:
        return None, None
    mu = solver.multipliers(w, first)
    return test_functions(mu, 1.0)["P1" if kind == "BP" else "PD"], (w, mu)


def _curve_corrector(ev, c_pred: np.ndarray, normal: np.ndarray, w0, h: float, tol: float):
    """Secant on ``psi(c_pred + sigma n) = 0``; ``(point, (w, mu), iterations)`` or None."""
    s0, s1 = 0.0, 1e-3 * h
    f0, _ = ev(c_pred, w0)
    f1, sol1 = ev(c_pred + s1 * normal, w0)
    if f0 is None or f1 is None:
        return None
    for it in range(1, 30):
        if f1 == f0:
            break
        s2 = s1 - f1 * (s1 - s0) / (f1 - f0)
        if abs(s2) > 2.0 * h:
            return None
        f2, sol2 = ev(c_pred + s2 * normal, sol1[0])
        if f2 is None:
            return None
        s0, f0, s1, f1, sol1 = s1, f1, s2, f2, sol2
        # converged, or the test function is at the level of its own rounding noise
        if abs(s1 - s0) < tol or abs(f1) < 1e-15:
            return c_pred + s1 * normal, sol1, it
    return None


def bifurcation_curve(
    branch: Branch,
    point: SpecialPoint,
    second: str,
    bounds,
    *,
    first_bounds=None,
    step: float = 0.05,
    max_points: int = 200,
    direction: int | None = None,
    tol: float = 1e-10,
) -> BifurcationCurve:
    """Continue a special point of ``branch`` in ``(branch.parameter, second)``: the curve
    ``psi(first, second) = 0`` of its test function (``P1`` for BP, ``PD`` for PD), or
    for an LP the fold curve of the extended system (:mod:`swimopt.periodic.folds`,
    stepped in the second parameter).

    Pseudo-arclength in the parameter plane: predictor along the secant (the first
    tangent from a central-difference gradient of ``psi``), corrector by the secant
    method along the normal through the prediction, each ``psi`` an orbit solved with
    both parameters fixed (on the symmetric subspace for a symmetry-breaking BP) and its
    multipliers; the curve may turn in either parameter. Each corrected point lies on
    ``psi = 0`` to 1e-11 in the normal coordinate (or where ``|psi| < 1e-15``, its
    rounding noise, each orbit solved to a residual 1e-12). Steps halve on a failed
    corrector or a secant turning by more than 0.3 rad, and grow by 1.3 (up to twice
    ``step``) after one of at most 6 secant iterations.

    Parameters
    ----------
    branch, point
        The branch and one of its ``BP``, ``PD`` or ``LP`` points.
    second
        The second parameter (of :data:`CONTINUATION_PARAMETERS`, not the branch's).
    bounds
        ``(low, high)`` of the second parameter; the curve ends on leaving it.
    first_bounds
        Optional ``(low, high)`` of the first parameter.
    step
        First step in the plane, > 0 (parameter units).
    max_points
        Most points, >= 2.
    direction
        +1 or -1: trace only the sense of the second parameter at the start; ``None``
        (default) traces both and joins them (``max_points`` each).
    tol
        Collocation residual of each orbit, in (0, 1e-6].

    Returns
    -------
    BifurcationCurve
    """
    from .arclength import check_bounds, check_direction

    if not isinstance(branch, Branch):
        raise InvalidParameterError("branch", branch, "a Branch")
    if not isinstance(point, SpecialPoint) or point.kind not in ("BP", "PD", "LP"):
        raise InvalidParameterError("point", point, "a BP, PD or LP SpecialPoint of the branch")
    if second not in CONTINUATION_PARAMETERS or second == branch.parameter:
        raise InvalidParameterError(
            "second", second, f"one of {CONTINUATION_PARAMETERS} other than {branch.parameter}"
        )
    problem = branch.problem
    second0 = problem.value_of(second)
    lo, hi = check_bounds(bounds, second0)
    flo, fhi = (
        (-math.inf, math.inf)
        if first_bounds is None
        else check_bounds(first_bounds, point.value, "first_bounds")
    )
    step = check_real("step", step, low=0.0, low_open=True)
    max_points = check_int("max_points", max_points, low=2, high=100_000)
    senses = (-1, 1) if direction is None else (check_direction(direction),)
    tol = check_real("tol", tol, low=0.0, high=1e-6, low_open=True)
    symmetric = point.symmetry == "symmetry-breaking"
    solver = _Solver(problem, ContinuationSettings(tol=tol), symmetric, fixed={second: second0})

    def ev(
        c: np.ndarray, w0: np.ndarray
    ) -> tuple[float | None, tuple[np.ndarray, np.ndarray] | None]:
        return _psi(solver, second, point.kind, float(c[0]), float(c[1]), w0)

    ranges = (second0, (lo, hi), (flo, fhi))
    if point.kind == "LP":
        null = null_vector(solver, point.unknowns, point.value)
        fold_solver = _Solver(problem, ContinuationSettings(tol=tol), False, {second: second0})
        parts = _fold_parts(
            fold_solver,
            point,
            second,
            (second0, (lo, hi)),
            senses,
            step=step,
            max_points=max_points,
            null=null,
        )
    else:
        parts = [
            _trace_curve(
                ev,
                point,
                ranges,
                step=step,
                max_points=max_points,
                direction=s,
                names=(branch.parameter, second),
            )
            for s in senses
        ]
    if len(parts) == 1:
        return parts[0]
    down, up = parts  # join: the downward part reversed, then the upward one
    return BifurcationCurve(
        point.kind,
        up.parameters,
        np.concatenate([down.first[::-1], up.first[1:]]),
        np.concatenate([down.second[::-1], up.second[1:]]),
        np.concatenate([down.multipliers[::-1], up.multipliers[1:]]),
        f"{down.status}; {up.status}",
        down.wall_time_s + up.wall_time_s,
    )


def _fold_parts(
    solver: _Solver,
    point: SpecialPoint,
    second: str,
    ranges: tuple[float, tuple[float, float]],
    senses: tuple[int, ...],
    *,
    step: float,
    max_points: int,
    null: np.ndarray,
) -> list[BifurcationCurve]:
    """The fold curve of an LP in each of ``senses``
    (:func:`~swimopt.periodic.folds.trace_fold`)."""
    from .folds import trace_fold

    return [
        trace_fold(
            solver,
            point,
            second,
            ranges,
            step=step,
            max_points=max_points,
            direction=sense,
            null=null,
        )
        for sense in senses
    ]


def _trace_curve(
    ev: Callable[[np.ndarray, Any], tuple[float | None, Any]],
    point: SpecialPoint,
    ranges: tuple[float, tuple[float, float], tuple[float, float]],
    *,
    step: float,
    max_points: int,
    direction: int,
    names: tuple[str, str],
) -> BifurcationCurve:
    """The stepping loop of :func:`bifurcation_curve`: ``ev`` the test function at a point
    of the plane, ``ranges`` the second parameter's start value and both bounds, ``names``
    the ``(first, second)`` parameters."""
    first, second = names
    second0, (lo, hi), (flo, fhi) = ranges
    wall = time.perf_counter()
    c = np.array([point.value, second0])
    w: Any = point.unknowns
    delta = 1e-6
    grad = []
    for e in np.eye(2):
        fp, _ = ev(c + delta * e, w)
        fm, _ = ev(c - delta * e, w)
        if fp is None or fm is None:
            raise ConvergenceError(
                "the gradient of the test function at the start",
                status="orbit solve failed",
                hint="start off a bound",
            )
        grad.append((fp - fm) / (2 * delta))
    tau = np.array([-grad[1], grad[0]])
    tau /= np.linalg.norm(tau)
    if tau[1] * direction < 0:
        tau = -tau
    mu0 = np.asarray(point.multipliers)
    pts, mus, h, status = [c.copy()], [mu0], step, "max_points reached"
    while len(pts) < max_points:
        out = _curve_corrector(ev, c + h * tau, np.array([-tau[1], tau[0]]), w, h, 1e-11)
        new_tau = tau if out is None else (out[0] - c) / np.linalg.norm(out[0] - c)
        if out is None or float(new_tau @ tau) < math.cos(0.3):
            h *= 0.5
            if h < 1e-8:
                status = "step below 1e-8 in the parameter plane"
                break
            continue
        c_new, solved, its = out
        w, mu = solved
        if not (lo <= c_new[1] <= hi and flo <= c_new[0] <= fhi):
            status = f"reached the bounds of ({first}, {second})"
            break
        pts.append(c_new)
        mus.append(mu)
        c, tau = c_new, new_tau
        h = min(h * 1.3, 2 * step) if its <= 6 else h
    arr = np.array(pts)
    return BifurcationCurve(
        point.kind,
        (first, second),
        arr[:, 0],
        arr[:, 1],
        np.array(mus),
        status,
        time.perf_counter() - wall,
    )
