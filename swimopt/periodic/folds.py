"""Folds (LP) of periodic orbits continued in a second parameter, on the extended system.

At a fold of the collocation equations ``g(w, lambda) = 0`` the Jacobian ``g_w`` has a
null vector ``v``. The fold curve in ``(lambda, mu)`` solves, at each value of the
second parameter ``mu``,

    g(w, lambda; mu) = 0,    g_w(w, lambda; mu) v = 0,    v0 . v = 1

for ``(w, v, lambda)`` (``v0`` the null vector at the starting fold): ``2 n + 1``
equations and unknowns, regular at a simple fold. Newton uses the exact sparse second
derivatives of the collocation residual (CasADi,
:func:`~swimopt.periodic.collocation.fold_function`); the second parameter is stepped
(predictor: linear extrapolation from the last two points; the step halves on a failed
Newton and grows by 1.5 after one of at most 4 iterations, up to 4 times the first), so the
curve must be single-valued in ``mu`` (it ends with a status if it turns).
"""

from __future__ import annotations

import time
from functools import lru_cache

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .._symbolic import ParameterLayout
from ..errors import ConvergenceError
from .arclength import _Solver
from .branch import BifurcationCurve, SpecialPoint
from .collocation import fold_function

__all__ = ["trace_fold"]


def _csc(dm) -> sp.csc_matrix:
    """A CasADi sparse matrix (DM) as scipy CSC."""
    colind, row = dm.sparsity().get_ccs()
    return sp.csc_matrix((np.array(dm.nonzeros()), row, colind), shape=dm.shape)


@lru_cache(maxsize=16)
def fold_layout(n: int) -> ParameterLayout:
    """The unknowns of the extended fold system: the orbit's ``n`` collocation unknowns
    ``w``, the null vector ``v`` of ``g_w``, then the first parameter ``lam``."""
    return ParameterLayout((("w", n), ("v", n), ("lam", 1)))


def _multipliers(solver: _Solver, layout: ParameterLayout, z: np.ndarray) -> np.ndarray:
    """The Floquet multipliers of the orbit of a fold point ``z``."""
    parts = layout.unpack(z)
    return solver.multipliers(parts.w, float(parts.lam))


def _fold_newton(solver: _Solver, F, z: np.ndarray, v0: np.ndarray, tol: float):
    """Newton on the extended fold system at the solver's fixed second parameter;
    ``(z, iterations)`` or ``(None, iterations)``."""
    layout = fold_layout(solver.n)
    name = solver.problem.parameter
    for it in range(1, 16):
        parts = layout.unpack(z)
        w, v, lam = parts.w, parts.v, float(parts.lam)
        g, jw, gl = solver.evaluate(w, lam)
        p, dp = solver.problem._vector(solver.fixed | {name: lam}, name)
        jv, H, Hl = F(w, v, p, dp)
        jv, Hl = np.array(jv.full()).ravel(), np.array(Hl.full()).ravel()
        r = np.concatenate([g, jv, [float(v0 @ v) - 1.0]])
        res = float(np.max(np.abs(r)))
        if not np.isfinite(res):
            return None, it
        if res <= tol:
            return z, it - 1
        Jw = solver.jacobian(jw)
        J = sp.bmat(
            [
                [Jw, None, sp.csc_matrix(gl[:, None])],
                [_csc(H), Jw, sp.csc_matrix(Hl[:, None])],
                [None, sp.csr_matrix(v0[None, :]), None],
            ],
            format="csc",
        )
        try:
            z = z - spla.splu(J).solve(r)
        except RuntimeError:
            return None, it
    return None, 15


def trace_fold(
    solver: _Solver,
    point: SpecialPoint,
    second: str,
    ranges: tuple[float, tuple[float, float]],
    *,
    step: float,
    max_points: int,
    direction: int,
    null: np.ndarray,
) -> BifurcationCurve:
    """One sense of the fold curve of ``point`` in ``(solver's parameter, second)``;
    ``solver.fixed[second]`` holds the second parameter's value. ``ranges`` is the
    second parameter's start value and bounds, ``null`` the kernel of ``g_w`` at the
    point (:func:`~swimopt.periodic.bifurcation.null_vector`)."""
    wall = time.perf_counter()
    s0, (lo, hi) = ranges
    problem = solver.problem
    F = fold_function(problem.intervals, problem.degree, problem.scheme, problem.periods)
    solver.fixed[second] = s0
    v0 = null / float(null @ null)  # then v0 . null = 1: the normalization
    layout = fold_layout(solver.n)
    z, _ = _fold_newton(
        solver, F, layout.pack(w=point.unknowns, v=null, lam=point.value), v0, solver.settings.tol
    )
    if z is None:
        raise ConvergenceError(
            "the fold's extended system at the start",
            status="Newton failed",
            hint="locate the LP with a smaller locate_tol",
        )
    pts, values, mus = [z], [s0], [_multipliers(solver, layout, z)]
    h, status = step, "max_points reached"
    while len(pts) < max_points:
        s_new = min(max(values[-1] + direction * h, lo), hi)
        if len(pts) >= 2:  # linear extrapolation along the curve
            slope = (pts[-1] - pts[-2]) / (values[-1] - values[-2])
            guess = pts[-1] + slope * (s_new - values[-1])
        else:
            guess = pts[-1]
        solver.fixed[second] = s_new
        z, its = _fold_newton(solver, F, guess, v0, solver.settings.tol)
        if z is None:
            h *= 0.5
            if h < 1e-6 * step:
                status = "fold curve: Newton failed at the smallest step (the curve turns or ends)"
                break
            continue
        pts.append(z)
        values.append(s_new)
        mus.append(_multipliers(solver, layout, z))
        if s_new in (lo, hi):
            status = f"reached the bounds of {second}"
            break
        h = min(h * 1.5, 4 * step) if its <= 4 else h
    first = np.array([float(layout.unpack(p).lam) for p in pts])
    return BifurcationCurve(
        "LP",
        (solver.problem.parameter, second),
        first,
        np.array(values),
        np.array(mus),
        status,
        time.perf_counter() - wall,
    )
