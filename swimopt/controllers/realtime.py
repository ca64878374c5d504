"""Real-time MPC: one QP per sample from the measurement, the SQP done in preparation.

The same optimal control problem as :class:`~swimopt.controllers.mpc.MPCController`
(the period-averaged heading and mean-speed errors, the torque's deviation from the
feedforward, the hard torque bound, the soft rotor-speed limit, the same weights and
horizon), solved the way acados does on an embedded target (Diehl's real-time iteration):

* **Preparation** (before the measurement arrives): the previous plan is shifted by one
  sample (the new last move repeats the one a period earlier), the next state is
  predicted from the last measurement and the applied torque, the plan is iterated to
  convergence for the predicted state (Gauss-Newton SQP with a line search, at most
  ``preparation_iterations``; 1 is the pure real-time iteration), and the cost residuals
  are linearized around the rollout of that plan from the predicted state. The
  dynamics are eliminated (condensing): the QP is posed in the ``n`` torque moves only
  (plus ``n`` rotor slacks with a rotor), its Hessian ``2 J_U' J_U`` (Gauss-Newton),
  gradient and the sensitivity ``2 J_U' J_s`` of the gradient to the initial state are
  formed here.
* **Feedback** (once the state ``s`` is measured): the gradient is corrected by
  ``2 J_U' J_s (s - s_pred)`` and one small dense box-constrained QP is solved; the first
  move is applied at once. That is the latency the robot sees.

Why condensing, and why ``daqp`` (``qrqp`` for the C export)
------------------------------------------------------------
The period-window averages of the cost couple the nodes ``k-N .. k``. Written
stage-wise (``qp_form="banded"``: the window's ``N`` past headings and positions carried
as delay states, the reference formulation of the Riccati test) the QP is block-banded:
``5 + 3N`` states per stage (29 for N = 8), the stage Hessians ``2 J_k' J_k`` of the
node residuals, the gap rows ``[A_k B_k -I]``; 480 variables and 464 equality rows over
the Fig. 3 horizon of 16 moves, solved by hpipm (the wheel's Riccati-based interior
point, called with the stage dimensions) or by a sparse solver on the same matrices.
Condensed (the default, ``qp_form="condensed"``) the dynamics are eliminated in the
preparation phase, off the critical path, leaving 16 variables and box bounds only.
Both give the same step (tested on the Fig. 3 loop: qrqp banded vs daqp condensed
< 1e-8; hpipm 3.6e-7, its interior point stalls there because CasADi passes the
unbounded states as boxes at +-1e8). Measured feedback QP at the same 77 prepared points
of the Fig. 3 turn, 3 passes, the candidates in random order at each point
(``benchmarks/bench_realtime_mpc.py --qp-table``; Python, CasADi ``conic``; 2 cores
shared, load 12, so absolute times are inflated, the ratios are the point):

==========  ========  ==============  =========  ================================
form        solver    median / p95    ratio      note
==========  ========  ==============  =========  ================================
condensed   daqp      0.24 / 0.42 ms  1          exact (dual active set): default
condensed   qrqp      0.26 / 8.3 ms   1.1        exact; self-contained C (export)
banded      hpipm     18 / 33 ms      74         interior point, step 3.6e-7 off
banded      qrqp      26 / 43 ms      107        sparse QR active set, exact
banded      proxqp    66 / 145 ms     274        step 1.6e-8 off
==========  ========  ==============  =========  ================================

(osqp on the banded QP, in a separate run of the same procedure: ~1700x, and it failed
53 of the 77 QPs at eps 1e-9.)

So the condensed daqp QP is the default: with one control per stage the condensed
Hessian is 16 x 16, while the Riccati recursion runs on 29 x 29 stage blocks and
CasADi's hpipm interface rebuilds its stage matrices from the sparse ones at every
call; the banded form stays as a setting (a longer horizon or more controls per stage
shift the balance). ``qrqp`` is the one whose generated C
is self-contained (daqp's includes the daqp library), so the C export takes it; but it
was measured to declare convergence with a primal infeasibility of 0.24 on a QP of the
trust region below (a bound exactly at its start point), and to stop with ``qp_failed``
on the rotor QP: the feedback therefore checks every solution against its bounds and
counts a violation as a failed QP (the shifted plan is applied).

With the Gauss-Newton Hessian and no active bounds the feedback law is the
time-varying LQR of the linearization (tested against a Riccati recursion on the
stage-wise delay-state system).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import casadi as ca
import numpy as np

from .._symbolic import SLEIGH, ParameterLayout
from .._validation import check_int, check_positive
from ..errors import ConvergenceError, InvalidParameterError
from ..sleigh.model import parameter_vector
from ..sleigh.params import CosineTorque, SleighParams, Slip, require
from ..torque import PlantState, TorqueCommand
from ._ccache import compile_functions
from .heading import HeadingSchedule
from .mpc import SAFETY_BOUND, MPCSettings, MPCWeights, _check_inputs, _rk4, resolve_mpc_settings

__all__ = [
    "BANDED_QP_SOLVERS",
    "QP_FORMS",
    "QP_SOLVERS",
    "SQP_STEP_TOL",
    "RTIStats",
    "RealTimeMPC",
    "RealTimeSettings",
]

#: QP solvers of the CasADi wheel accepted for the condensed QP (exact active-set ones
#: first; osqp and proxqp are iterative and only approximate)
QP_SOLVERS = ("qrqp", "daqp", "osqp", "proxqp")
_QP_OPTIONS: dict[str, dict[str, Any]] = {
    "qrqp": {"print_iter": False, "print_header": False, "print_info": False},
    "daqp": {},
    "osqp": {"osqp": {"verbose": False, "eps_abs": 1e-9, "eps_rel": 1e-9, "polish": True}},
    "proxqp": {"proxqp": {"eps_abs": 1e-9}},
}

#: the SQP iterations stop once the Gauss-Newton step is below this in every move [torque]
SQP_STEP_TOL = 1e-8

#: the two formulations of the same QP (see the module docstring)
QP_FORMS = ("condensed", "banded")

#: a QP solution off its bounds by more than this counts as a failed QP [torque]
VIOLATION_TOL = 1e-8

#: the constant inputs of the preparation: the sleigh (:data:`SLEIGH`), the target speed,
#: the inverse squared weight scales, the feedforward amplitude, the torque bound and the
#: rotor's inertia, speed limit and slack penalty (unused without a rotor)
_SCALARS = ("v_ref", "wth", "wv", "wu", "A_ff", "tau_bound", "du_max", "Ir", "rmax", "ws")
CONSTANTS = ParameterLayout((("model", SLEIGH.size), *((name, 1) for name in _SCALARS)))


@dataclass(frozen=True)
class _RTIFunctions:
    """The CasADi Functions of one structure (shared by all controllers of it).

    ``prepare(t0, s, U, hist, ref, cst) -> (qp, J)``: the flat QP data and the cost at the
    linearization point; ``feedback(qp, ds) -> z``: the QP's solution (raises / returns
    nonzero in C when the QP fails); ``guess(t0, cst) -> U``: the clipped feedforward.
    """

    prepare: ca.Function
    feedback: Any  # a ca.Function, or a _BandedFeedback
    guess: ca.Function
    n_z: int


def _feedforward_sx(t0, q, n: int, h):
    """:func:`~swimopt.controllers.mpc.feedforward_torque` on CasADi symbols."""
    half = 0.5 * SLEIGH.unpack(q.model).Omega * h
    Om = SLEIGH.unpack(q.model).Omega
    k = np.arange(n) + 0.5
    return q.A_ff * half / ca.sin(half) * ca.cos(Om * (t0 + ca.DM(k) * h))


def _node_residuals(
    t0: ca.SX, X: list, U: ca.SX, hist: ca.SX, ref: ca.SX, q: Any, *, n_per: int, n: int
) -> tuple[ca.SX, ca.SX | None]:
    """The cost residuals ``r`` (``J = r'r``, the cost of :func:`mpc_objective`) and the
    rotor speeds of nodes ``1 .. n-1`` (``None`` without a rotor) from the nodes ``X``
    (a list of ``n + 1`` state columns) and the moves ``U``."""
    N = n_per
    Om = SLEIGH.unpack(q.model).Omega
    h = 2 * ca.pi / Om / N
    theta = [hist[i] for i in range(N)] + [x[4] for x in X]
    px = [hist[N + i] for i in range(N)] + [x[2] for x in X]
    py = [hist[2 * N + i] for i in range(N)] + [x[3] for x in X]
    T = N * h
    res = []
    for k in range(1, n + 1):
        j = k + N
        window = theta[j - N : j + 1]
        th_bar = (sum(window[1:-1]) + 0.5 * (window[0] + window[-1])) / N
        v_bar = ((px[j] - px[j - N]) ** 2 + (py[j] - py[j - N]) ** 2 + 1e-12) ** 0.5 / T
        res.append(ca.sqrt(q.wth / N) * (th_bar - ref[k - 1]))
        res.append(ca.sqrt(q.wv / N) * (v_bar - q.v_ref))
    r = ca.vertcat(*res, ca.sqrt(q.wu / N) * (U - _feedforward_sx(t0, q, n, h)))
    # nodes 1 .. n-1: node 0 is the measurement, its slack is decoupled from the moves
    # (and its constraint rows, with no move in them, are degenerate for the QP)
    rotor = ca.vertcat(*(x[5] / q.Ir - x[1] for x in X[1:n])) if X[0].shape[0] == 6 else None
    return r, rotor


@lru_cache(maxsize=8)
def _pieces(n_per: int, n: int, substeps: int, rotor: bool) -> tuple[ca.Function, ca.Function]:
    """Two small SX Functions the condensing chains (kept apart so that the generated C
    stays small: the expanded rollout's Jacobians are ~80,000 lines of C, 3 min of cc):
    ``lin(t, s, u, p) -> (s_next, A, B)`` of one interval, and ``res(t0, Xf, U, hist,
    ref, cst) -> (r, dr/dXf, dr/dU, rr, drr/dXf)`` of the cost on the stacked nodes."""
    nx = 6 if rotor else 5
    F = _rk4(n_per, substeps, rotor)
    t, s, u, p = ca.SX.sym("t"), ca.SX.sym("s", nx), ca.SX.sym("u"), SLEIGH.symbol()
    s_next = F(t, s, u, p)
    lin = ca.Function(
        "rti_lin", [t, s, u, p], [s_next, ca.jacobian(s_next, s), ca.jacobian(s_next, u)]
    )
    t0, Xf, U = ca.SX.sym("t0"), ca.SX.sym("Xf", (n + 1) * nx), ca.SX.sym("U", n)
    hist, ref = ca.SX.sym("hist", 3 * n_per), ca.SX.sym("ref", n)
    cst = CONSTANTS.symbol("cst")
    X = [Xf[k * nx : (k + 1) * nx] for k in range(n + 1)]
    r, rr = _node_residuals(t0, X, U, hist, ref, CONSTANTS.unpack(cst), n_per=n_per, n=n)
    rr = ca.SX(0, 1) if rr is None else rr
    res = ca.Function(
        "rti_res",
        [t0, Xf, U, hist, ref, cst],
        [r, ca.jacobian(r, Xf), ca.jacobian(r, U), rr, ca.jacobian(rr, Xf)],
    )
    return lin, res


def _feedback_function(n_z: int, n_a: int, nx: int, qp_solver: str) -> ca.Function:
    """``feedback(qp, ds) -> z``: the prepared QP, its gradient and constraint bounds
    corrected by the measurement's deviation ``ds``, solved by ``qp_solver``."""
    sizes = [n_z * n_z, n_z, n_z * nx, n_z, n_z, n_a * n_z, n_a, n_a * nx]
    qp_in, ds = ca.MX.sym("qp", sum(sizes)), ca.MX.sym("ds", nx)
    parts, i = [], 0
    for size in sizes:
        parts.append(qp_in[i : i + size])
        i += size
    Hm = ca.reshape(parts[0], n_z, n_z)
    gm = parts[1] + ca.reshape(parts[2], n_z, nx) @ ds
    Am = ca.reshape(parts[5], n_a, n_z)
    ubA = parts[6] + ca.reshape(parts[7], n_a, nx) @ ds
    qp = ca.conic(
        "rti_qp",
        qp_solver,
        {"h": ca.Sparsity.dense(n_z, n_z), "a": ca.Sparsity.dense(n_a, n_z)},
        {"error_on_fail": True, **_QP_OPTIONS[qp_solver]},
    )
    sol = qp(h=Hm, g=gm, a=Am, lba=-ca.inf, uba=ubA, lbx=parts[3], ubx=parts[4])
    z = sol["x"]
    # the solution's bound violation: qrqp was measured to report success at 0.24
    viol = ca.mmax(ca.vertcat(0, parts[3] - z, z - parts[4], Am @ z - ubA))
    return ca.Function("rti_feedback", [qp_in, ds], [z, viol], ["qp", "ds"], ["z", "viol"])


@lru_cache(maxsize=8)
def _build(n_per: int, n: int, substeps: int, rotor: bool, qp_solver: str) -> _RTIFunctions:
    nx = 6 if rotor else 5
    lin, resfn = _pieces(n_per, n, substeps, rotor)
    t0, s, U = ca.MX.sym("t0"), ca.MX.sym("s", nx), ca.MX.sym("U", n)
    hist, ref = ca.MX.sym("hist", 3 * n_per), ca.MX.sym("ref", n)
    cst = ca.MX.sym("cst", CONSTANTS.size)
    q = CONSTANTS.unpack(cst)
    h = 2 * ca.pi / SLEIGH.unpack(q.model).Omega / n_per
    # condensing: the rollout and its sensitivities to s and U, interval by interval
    X, Sx, Su = [s], [ca.MX.eye(nx)], [ca.MX(nx, n)]
    for k in range(n):
        s_next, Ak, Bk = lin(t0 + k * h, X[k], U[k], q.model)
        ek = ca.DM.zeros(1, n)
        ek[k] = 1.0
        X.append(s_next)
        Sx.append(Ak @ Sx[k])
        Su.append(Ak @ Su[k] + Bk @ ek)
    r, drX, drU, rr, drrX = resfn(t0, ca.vertcat(*X), U, hist, ref, cst)
    SX_all, SU_all = ca.vertcat(*Sx), ca.vertcat(*Su)
    Ju, Js = drX @ SU_all + drU, drX @ SX_all
    # Gauss-Newton: H = 2 J_U'J_U, g = 2 J_U' r, and the gradient's sensitivity to s
    H, g, Fm = 2 * Ju.T @ Ju, 2 * Ju.T @ r, 2 * Ju.T @ Js
    # the torque bound, and the trust region |du| <= du_max of the Gauss-Newton step
    lbz = ca.fmax(-q.tau_bound - U, -q.du_max)
    ubz = ca.fmin(q.tau_bound - U, q.du_max)
    if rotor:
        # slacks sigma >= 0 with the penalty ws (sigma + sigma^2) / N, as in the NLP:
        # |r0 + Jr_U du + Jr_s ds| - sigma <= rmax at nodes 1 .. n-1
        m = n - 1
        eye = ca.DM.eye(m)
        H = ca.diagcat(H, 2 * q.ws / n_per * eye)
        g = ca.vertcat(g, q.ws / n_per * ca.DM.ones(m))
        Fm = ca.vertcat(Fm, ca.DM.zeros(m, nx))
        lbz = ca.vertcat(lbz, ca.DM.zeros(m))
        ubz = ca.vertcat(ubz, ca.inf * ca.DM.ones(m))
        Jru, Jrs = drrX @ SU_all, drrX @ SX_all
        A = ca.vertcat(ca.horzcat(Jru, -eye), ca.horzcat(-Jru, -eye))
        ubA0 = ca.vertcat(q.rmax - rr, q.rmax + rr)
        GA = ca.vertcat(-Jrs, Jrs)
    else:
        A, ubA0, GA = ca.MX(0, n), ca.MX(0, 1), ca.MX(0, nx)
    n_z, n_a = H.shape[0], A.shape[0]
    pieces = [ca.densify(ca.vec(x)) for x in (H, g, Fm, lbz, ubz, A, ubA0, GA)]
    prepare = ca.Function(
        "rti_prepare",
        [t0, s, U, hist, ref, cst],
        [ca.vertcat(*pieces), ca.sumsqr(r)],
        ["t0", "s", "U", "hist", "ref", "cst"],
        ["qp", "J"],
    )
    feedback = _feedback_function(n_z, n_a, nx, qp_solver)
    uff = _feedforward_sx(t0, q, n, h)
    guess = ca.Function(
        "rti_guess",
        [t0, cst],
        [ca.fmin(ca.fmax(uff, -q.tau_bound), q.tau_bound)],
        ["t0", "cst"],
        ["U"],
    )
    return _RTIFunctions(prepare=prepare, feedback=feedback, guess=guess, n_z=n_z)


# --------------------------------------------------------------------------- banded QP
#: QP solvers accepted for the banded (stage-wise) QP: hpipm (Riccati-based interior
#: point of the OCP structure), and sparse general-purpose ones on the same matrices
BANDED_QP_SOLVERS = ("hpipm", "qrqp", "osqp", "proxqp")
_BANDED_OPTIONS: dict[str, dict[str, Any]] = {
    "hpipm": {"hpipm": {"mode": "balance", "iter_max": 100}},
    "qrqp": _QP_OPTIONS["qrqp"],
    "osqp": _QP_OPTIONS["osqp"],
    "proxqp": _QP_OPTIONS["proxqp"],
}


def _stage_residual(n_per: int) -> ca.Function:
    """``res_k(z, ref, cst) -> (r, dr/dz)``: the heading and speed residuals of one node
    from its augmented state ``z = (s, theta_{k-1..k-N}, x_{k-1..k-N}, y_{k-1..k-N})``
    (the same terms as :func:`_node_residuals`)."""
    N = n_per
    z, ref, cst = ca.SX.sym("z", 5 + 3 * N), ca.SX.sym("ref"), CONSTANTS.symbol("cst")
    q = CONSTANTS.unpack(cst)
    T = 2 * ca.pi / SLEIGH.unpack(q.model).Omega
    th, px, py = z[5 : 5 + N], z[5 + N : 5 + 2 * N], z[5 + 2 * N :]
    th_bar = (ca.sum1(th[: N - 1]) + 0.5 * (th[N - 1] + z[4])) / N
    v_bar = ((z[2] - px[N - 1]) ** 2 + (z[3] - py[N - 1]) ** 2 + 1e-12) ** 0.5 / T
    r = ca.vertcat(ca.sqrt(q.wth / N) * (th_bar - ref), ca.sqrt(q.wv / N) * (v_bar - q.v_ref))
    return ca.Function("rti_stage_res", [z, ref, cst], [r, ca.jacobian(r, z)])


def _delay_shift(n_per: int) -> np.ndarray:
    """The constant part of the augmented dynamics: each delay line takes the node's
    heading / position and drops its oldest entry, ``(3N, 5 + 3N)``."""
    N = n_per
    D = np.zeros((3 * N, 5 + 3 * N))
    for line, state in enumerate((4, 2, 3)):
        D[line * N, state] = 1.0
        for i in range(1, N):
            D[line * N + i, 5 + line * N + i - 1] = 1.0
    return D


def _nonzeros(x: ca.MX) -> ca.MX:
    """The structural nonzeros of ``x`` as a column (in its sparsity's order)."""
    return ca.vertcat(*x.nonzeros())


@lru_cache(maxsize=8)
def _build_banded(n_per: int, n: int, substeps: int, qp_solver: str) -> _RTIFunctions:
    """The stage-wise formulation (no rotor): variables ``[u_0, z_1, u_1, .., z_n]``
    (``z_0 = (s, history)`` is the measurement, eliminated), the gap rows
    ``B_k du_k - dz_{k+1} = -A_k dz_k`` (``dz_0 = (ds, 0)`` enters the right-hand side
    of gap 0 only), Gauss-Newton stage Hessians ``2 J_k' J_k`` of the node residuals and
    the torque term. The same QP as the condensed one, in ``n (6 + 3N)`` variables."""
    nx, nz = 5, 5 + 3 * n_per
    lin, _ = _pieces(n_per, n, substeps, False)
    stage = _stage_residual(n_per)
    D = ca.sparsify(ca.DM(_delay_shift(n_per)))  # structural zeros out
    t0, s, U = ca.MX.sym("t0"), ca.MX.sym("s", nx), ca.MX.sym("U", n)
    hist, ref = ca.MX.sym("hist", 3 * n_per), ca.MX.sym("ref", n)
    cst = ca.MX.sym("cst", CONSTANTS.size)
    q = CONSTANTS.unpack(cst)
    h = 2 * ca.pi / SLEIGH.unpack(q.model).Omega / n_per
    N = n_per
    # the oldest entry last in each delay line (z's order), from the history (oldest first)
    z = ca.vertcat(s, *(hist[(line + 1) * N - 1 - i] for line in range(3) for i in range(N)))
    wu = q.wu / N
    uff = _feedforward_sx(t0, q, n, h)
    Hb, gb, Ab, r_all = [], [], [], []
    for k in range(n):
        s_next, Ak, Bk = lin(t0 + k * h, z[:nx], U[k], q.model)
        Aaug = ca.vertcat(ca.horzcat(Ak, ca.MX(nx, nz - nx)), D)
        Baug = ca.vertcat(Bk, ca.MX(nz - nx, 1))
        z = ca.vertcat(s_next, D @ z)
        rk, Jk = stage(z, ref[k], cst)
        ru = ca.sqrt(wu) * (U[k] - uff[k])
        r_all += [rk, ru]
        Hb += [2 * wu * ca.DM.ones(1, 1), 2 * Jk.T @ Jk]
        gb += [2 * ca.sqrt(wu) * ru, 2 * Jk.T @ rk]
        Ab.append((Aaug, Baug))
    H = ca.diagcat(*Hb)
    # the gap rows: [B_0 -I], then [A_k B_k -I] (hpipm's layout)
    rows = [ca.horzcat(Ab[0][1], -ca.MX.eye(nz), ca.MX(nz, (n - 1) * (nz + 1)))]
    for k in range(1, n):
        left = 1 + (k - 1) * (nz + 1)
        blocks = [ca.MX(nz, left), Ab[k][0], Ab[k][1], -ca.MX.eye(nz)]
        blocks.append(ca.MX(nz, (n - 1 - k) * (nz + 1)))
        rows.append(ca.horzcat(*blocks))
    Am = ca.vertcat(*rows)
    iu = [k * (nz + 1) for k in range(n)]
    lbu = ca.fmax(-q.tau_bound - U, -q.du_max)
    ubu = ca.fmin(q.tau_bound - U, q.du_max)
    n_w = Am.shape[1]
    lbw, ubw = -ca.inf * ca.MX.ones(n_w), ca.inf * ca.MX.ones(n_w)
    lbw[iu], ubw[iu] = lbu, ubu
    # the gap-0 right-hand side's sensitivity to ds: -A_0 on the measured states
    pieces = [_nonzeros(H), ca.vertcat(*gb), _nonzeros(Am), lbw, ubw, ca.vec(-Ab[0][0][:, :nx])]
    prepare = ca.Function(
        "rti_prepare_banded",
        [t0, s, U, hist, ref, cst],
        [ca.densify(ca.vertcat(*pieces)), ca.sumsqr(ca.vertcat(*r_all))],
        ["t0", "s", "U", "hist", "ref", "cst"],
        ["qp", "J"],
    )
    feedback = _BandedFeedback(H.sparsity(), Am.sparsity(), n, nz, iu, qp_solver)
    _, _, guess, _ = _build(n_per, n, substeps, False, "qrqp").__dict__.values()
    return _RTIFunctions(prepare=prepare, feedback=feedback, guess=guess, n_z=n)


def qp_unknowns(n: int, n_z: int) -> ParameterLayout:
    """The unknowns of the real-time QP: the ``n`` torque moves ``du``, then (with the rotor
    bound) the ``n_z - n`` slacks."""
    slack = (("slack", n_z - n),) if n_z > n else ()
    return ParameterLayout((("du", n), *slack))


class _BandedFeedback:
    """``feedback(qp, ds) -> (du, viol)`` of the banded QP: ``ds`` enters the right-hand
    side of gap 0; ``du`` are the ``n`` moves of the solution, ``viol`` their bound
    violation. The conic is called from Python: wrapped in an MX Function (as the
    condensed feedback is), the hpipm plugin of CasADi 3.8.2 was measured to segfault."""

    def __init__(
        self, Hs: ca.Sparsity, As: ca.Sparsity, n: int, nz: int, iu: list[int], qp_solver: str
    ) -> None:
        opts: dict[str, Any] = {"error_on_fail": True, **_BANDED_OPTIONS[qp_solver]}
        if qp_solver == "hpipm":
            # the stages: no state variable at node 0 (it is the measurement)
            opts |= {"N": n, "nx": [0] + [nz] * n, "nu": [1] * n + [0], "ng": [0] * (n + 1)}
        self.solver = ca.conic("rti_qp_banded", qp_solver, {"h": Hs, "a": As}, opts)
        self.Hs, self.As, self.nz, self.iu = Hs, As, nz, np.asarray(iu)
        n_w = As.size2()
        self.cuts = np.cumsum([Hs.nnz(), n_w, As.nnz(), n_w, n_w])
        self.n_g = As.size1()

    def __call__(self, qp, ds) -> tuple[np.ndarray, float]:
        v = np.asarray(qp, dtype=float).ravel()
        h, g, a, lbx, ubx, G0 = np.split(v, self.cuts)
        b = np.zeros(self.n_g)
        b[: self.nz] = G0.reshape(self.nz, -1, order="F") @ np.asarray(ds, dtype=float).ravel()
        sol = self.solver(
            h=ca.DM(self.Hs, h), g=g, a=ca.DM(self.As, a), lba=b, uba=b, lbx=lbx, ubx=ubx
        )
        du = np.asarray(sol["x"]).ravel()[self.iu]
        lo, hi = lbx[self.iu], ubx[self.iu]
        return du, float(max(0.0, np.max(lo - du), np.max(du - hi)))


@dataclass(frozen=True)
class RTIStats:
    """Per-step statistics of a closed-loop run of a :class:`RealTimeMPC`.

    Attributes
    ----------
    t
        Sample times [time].
    tau
        The torque applied from each sample [torque].
    feedback_time
        Wall time from the measurement to the torque (the QP solve) [s].
    preparation_time
        Wall time of the preparation for the next sample (shift, prediction,
        linearization, condensing) [s].
    success
        Whether each QP was solved (on failure the shifted plan is applied).
    objective
        The cost at each step's linearization point.
    rotor_speed
        Rotor speed relative to the body at each sample (``nan`` without a rotor)
        [rad/time].
    rotor_violation
        ``max(0, |rotor_speed| - rotor_speed_max)`` at each sample.
    """

    t: np.ndarray
    tau: np.ndarray
    feedback_time: np.ndarray
    preparation_time: np.ndarray
    success: np.ndarray
    objective: np.ndarray
    rotor_speed: np.ndarray
    rotor_violation: np.ndarray

    def summary(self) -> dict:
        fb, pr = self.feedback_time, self.preparation_time
        if not fb.size:
            return {"steps": 0}
        return {
            "steps": int(fb.size),
            "feedback_time_median_ms": float(np.median(fb) * 1e3),
            "feedback_time_p95_ms": float(np.percentile(fb, 95) * 1e3),
            "feedback_time_max_ms": float(np.max(fb) * 1e3),
            "preparation_time_median_ms": float(np.median(pr) * 1e3),
            "failed_qps": int(np.sum(~self.success)),
            "peak_abs_tau": float(np.max(np.abs(self.tau))),
            "max_rotor_violation": float(np.max(self.rotor_violation)),
        }


@dataclass(frozen=True, kw_only=True)
class RealTimeSettings(MPCSettings):
    """The settings of a :class:`RealTimeMPC`: the problem (:class:`MPCSettings`, the same
    fields, defaults and ranges as an :class:`~swimopt.controllers.mpc.MPCController`'s, so
    the two solve the same problem) and the real-time iteration's own options.

    Parameters
    ----------
    tau_max, samples_per_period, horizon_periods, substeps, rotor_inertia, rotor_speed_max,
    weights, preview, max_failures
        As in :class:`~swimopt.controllers.mpc.MPCSettings` (``max_failures``: consecutive
        failed QPs).
    qp_solver
        The QP solver: of the condensed QP one of :data:`QP_SOLVERS`, ``None``:
        ``"daqp"`` (exact, the fastest measured); ``"qrqp"`` for
        :func:`~swimopt.controllers.export.export_controller` (self-contained C; no
        rotor: it fails on the rotor QP's slack rows). Of the banded QP one of
        :data:`BANDED_QP_SOLVERS`, ``None``: ``"hpipm"``. See the module docstring.
    qp_form
        ``"condensed"`` (default: the dynamics eliminated in the preparation, a
        16-variable box QP in the feedback) or ``"banded"`` (the stage-wise QP with the
        window as delay states, no rotor), one of :data:`QP_FORMS`; the same QP, the
        same step. The measured table is in the module docstring (condensed daqp 74x
        faster than banded hpipm).
    initial_iterations
        SQP iterations (with a line search) at the first sample: there is no previous
        plan to warm-start from (a robot does these before it starts); in [1, 200], they
        stop early once the step is below 1e-10.
    preparation_iterations
        Most SQP iterations of the preparation phase at the predicted state, in [1, 200]
        (they stop once every move's step is below :data:`SQP_STEP_TOL`): they converge
        the plan for the predicted state before the measurement arrives (an
        advanced-step controller), so the feedback is the tangential predictor of the
        converged NMPC; the feedback phase is one QP either way, and a QP that fails in
        the preparation ends its iterations at the last accepted plan. 1 is the pure
        real-time iteration (one linearization per sample). Why the default 100: on the
        Fig. 3 turn against the NMPC solved tightly (IPOPT tol 1e-10), the largest gap of
        the period-averaged heading / mean speed over the whole loop was, by the cap,
        1: 1.45 deg / 6.8% (all of it in the turn's periods: the Gauss-Newton iterations
        converge linearly on the large residuals of the previewed 90 deg step, ~50-160
        cost evaluations per sample there), 10: 0.19 / 2.0%, 30: 0.024 / 0.33%,
        100: 0.0014 / 0.015%, 200: < 1e-4 / < 1e-5; the preparation's wall time (Python,
        CasADi VM) median 2.8 ms, p95 59 ms, max 160 ms at 100 (0.5 ms at 1). The prediction
        model, the trust region, the rotor limit, the shift and the preview were
        identical in both: the gap was only the unconverged preparation.
    step_limit
        Trust region of each Gauss-Newton step, ``|du_k| <= step_limit * A`` (relative to
        the feedforward amplitude), > 0, or ``None`` (only the torque bound). Measured:
        without it (and without ``tau_max``, so only the safety bound ``5 A``) the full
        steps diverge on 5 of 14 sleighs of the Monte Carlo draw (the heading off by up
        to 58 deg); 0.5 keeps all on target, and on the Fig. 3 turn it halves the
        transient gap to the full NMPC (2.7 -> 1.4 deg); 0.25 and 0.1 were worse.
    compiled
        Evaluate the preparation from C compiled with ``cc`` (CasADi's code generation,
        cached on disk across processes by the hash of the C: ~2-5 s once per structure),
        not CasADi's virtual machine; the feedback is unchanged.
    """

    qp_solver: str | None = None
    qp_form: str = "condensed"
    initial_iterations: int = 30
    preparation_iterations: int = 100
    step_limit: float | None = 0.5
    compiled: bool = False

    def __post_init__(self) -> None:
        super().__post_init__()
        set_ = object.__setattr__
        if self.qp_form not in QP_FORMS:
            raise InvalidParameterError("qp_form", self.qp_form, f"one of {QP_FORMS}")
        if self.qp_form == "banded" and self.rotor_inertia is not None:
            raise InvalidParameterError("qp_form", self.qp_form, "'condensed' with a rotor")
        allowed = QP_SOLVERS if self.qp_form == "condensed" else BANDED_QP_SOLVERS
        if self.qp_solver is not None and self.qp_solver not in allowed:
            raise InvalidParameterError(
                "qp_solver", self.qp_solver, f"one of {allowed} or None (qp_form={self.qp_form!r})"
            )
        if self.qp_solver == "qrqp" and self.rotor_inertia is not None:
            # measured: qrqp stops with qp_failed on the slack rows of the rotor QP at once
            raise InvalidParameterError(
                "qp_solver", self.qp_solver, "not 'qrqp' with a rotor (use daqp)"
            )
        set_(
            self,
            "initial_iterations",
            check_int("initial_iterations", self.initial_iterations, low=1, high=200),
        )
        set_(
            self,
            "preparation_iterations",
            check_int("preparation_iterations", self.preparation_iterations, low=1, high=200),
        )
        if self.step_limit is not None:
            set_(self, "step_limit", check_positive("step_limit", self.step_limit))
        if not isinstance(self.compiled, bool):
            raise InvalidParameterError("compiled", self.compiled, "True or False")

    @property
    def solver_of_form(self) -> str:
        """``qp_solver``, or the form's default for ``None`` (condensed: ``"daqp"``, banded:
        ``"hpipm"``)."""
        if self.qp_solver is not None:
            return self.qp_solver
        return "daqp" if self.qp_form == "condensed" else "hpipm"


class RealTimeMPC:
    """Real-time iteration MPC of the mean heading and mean speed (see the module docstring).

    Implements the controller interface of :mod:`swimopt.torque`; the problem's settings
    (:class:`~swimopt.controllers.mpc.MPCSettings`) and the inputs mean the same as for
    :class:`~swimopt.controllers.mpc.MPCController` (same defaults, ranges, weights, torque
    and rotor limits), so the two solve the same problem.

    Parameters
    ----------
    params, torque, v_ref, schedule, slip
        As for :class:`~swimopt.controllers.mpc.MPCController`.
    settings
        The problem and the real-time iteration's options (:class:`RealTimeSettings`; a
        plain :class:`~swimopt.controllers.mpc.MPCSettings` takes the real-time defaults);
        ``None``: the defaults. Its fields may be given as keywords instead
        (``**shorthand``), replacing the object's.
    **shorthand
        Fields of :class:`RealTimeSettings`.

    Attributes
    ----------
    options
        The :class:`RealTimeSettings` it runs with (its fields are also attributes;
        ``qp_solver`` is the one chosen, :attr:`RealTimeSettings.solver_of_form`).

    Examples
    --------
    >>> lc = amplitude_for_speed(params, 0.2, Omega=1.0)                  # doctest: +SKIP
    >>> rti = RealTimeMPC(params, lc.torque, v_ref=0.2, tau_max=1.1 * lc.torque.A)  # doctest: +SKIP
    >>> traj = simulate(params, rti, 150.0)                               # doctest: +SKIP
    >>> rti.stats.summary()["feedback_time_median_ms"]                    # doctest: +SKIP
    """

    # the inputs and the settings' fields, set by mpc._check_inputs (as MPCController's)
    options: RealTimeSettings
    torque: CosineTorque
    A: float
    Omega: float
    v_ref: float
    schedule: HeadingSchedule
    slip: Slip
    tau_max: float | None
    samples_per_period: int
    horizon_periods: int
    substeps: int
    rotor_inertia: float | None
    rotor_speed_max: float | None
    weights: MPCWeights
    preview: bool
    max_failures: int
    qp_solver: str
    qp_form: str
    initial_iterations: int
    preparation_iterations: int
    step_limit: float | None
    compiled: bool
    A_ff: float

    def __init__(
        self,
        params: SleighParams,
        torque: CosineTorque,
        settings: MPCSettings | None = None,
        *,
        v_ref: float,
        schedule: HeadingSchedule | float = 0.0,
        slip: Slip | None = None,
        **shorthand: Any,
    ) -> None:
        require("params", params, SleighParams)
        self.params = params
        self.options = resolve_mpc_settings(
            RealTimeSettings, settings, shorthand, caller="RealTimeMPC"
        )
        _check_inputs(self, torque, v_ref, schedule, slip)
        self.qp_solver = self.options.solver_of_form
        self.period = 2 * math.pi / self.Omega
        self.sample_time = self.period / self.samples_per_period
        self._n = self.horizon_periods * self.samples_per_period
        self._rotor = self.rotor_inertia is not None
        if self.qp_form == "banded":
            self._fn = _build_banded(
                self.samples_per_period, self._n, self.substeps, self.qp_solver
            )
        else:
            self._fn = _build(
                self.samples_per_period, self._n, self.substeps, self._rotor, self.qp_solver
            )
        self._prepare_fn = self._fn.prepare
        # where the torque moves sit in a QP solution (read once: this runs every sample)
        self._du = qp_unknowns(self._n, self._fn.n_z).slice("du")
        self.compile_seconds = 0.0
        if self.compiled:
            # the preparation (the expensive phase) from C, cached on disk by its hash
            (self._prepare_fn,), self.compile_seconds = compile_functions(
                [self._fn.prepare],
                f"rti_prepare_{self.samples_per_period}_{self._n}"
                f"_{self.substeps}_{int(self._rotor)}"
                + ("_banded" if self.qp_form == "banded" else ""),
            )
        self._F = _rk4(self.samples_per_period, self.substeps, self._rotor)
        self._tau_bound = self.tau_max if self.tau_max is not None else SAFETY_BOUND * self.A
        self.set_model(params)
        self.reset()

    def set_model(self, params: SleighParams, *, feedforward: float | None = None) -> None:
        """Predict with the sleigh ``params`` from the next preparation on (e.g. an
        estimator's update); the slip, forcing frequency, weights and limits stay.

        ``feedforward``: a new amplitude [torque] > 0 of the feedforward the torque cost
        is measured from (the speed-tracking amplitude of the new sleigh); ``None``
        keeps the current one (at first ``torque.A``)."""
        require("params", params, SleighParams)
        self.model_params = params
        if feedforward is not None:
            self.A_ff = check_positive("feedforward", feedforward)
        elif not hasattr(self, "A_ff"):
            self.A_ff = self.A
        w = self.weights
        w_speed = w.speed if w.speed is not None else 0.05 * self.v_ref
        w_torque = w.torque if w.torque is not None else 0.3 * self.A
        rmax = self.rotor_speed_max if self.rotor_speed_max is not None else 1e9
        self._cst = CONSTANTS.pack(
            model=parameter_vector(params, self.slip, self.Omega),
            v_ref=self.v_ref,
            wth=w.heading**-2,
            wv=w_speed**-2,
            wu=w_torque**-2,
            A_ff=self.A_ff,
            tau_bound=self._tau_bound,
            du_max=math.inf if self.step_limit is None else self.step_limit * self.A,
            Ir=self.rotor_inertia if self._rotor else 1.0,
            rmax=rmax,
            ws=w.rotor_slack,
        )
        # the line-searched SQP iterations (first sample, preparation_iterations > 1)
        # take no trust region: the line search is their globalization
        self._cst_free = self._cst.copy()
        self._cst_free[CONSTANTS.position("du_max")] = math.inf

    # ------------------------------------------------------------------ interface
    def reset(self) -> None:
        # None until the first sample; Any: CasADi's stubs take no Optional
        self._hist: Any = None  # theta, x, y of the last N samples
        self._U: Any = None  # the plan the prepared QP linearizes around
        self._s_pred: Any = None
        self._qp: Any = None  # the flat QP data (a DM)
        self._J = math.nan
        self._t_prep = math.nan
        self._h_rotor: float | None = None
        self._last_t: float | None = None
        self._last_u = 0.0
        self._failures = 0
        self._log: dict[str, list] = {k: [] for k in RTIStats.__dataclass_fields__}
        self.last_plan: dict[str, np.ndarray] | None = None

    def command(self, state: PlantState) -> TorqueCommand:
        t0 = float(state.t)
        s = self._measured(state)
        if self._hist is None:
            N = self.samples_per_period
            self._hist = np.repeat([state.theta, state.x, state.y], N)  # at rest before t=0
        if self._U is None:
            U0 = np.asarray(self._fn.guess(t0, self._cst)).ravel()
            self._sqp(t0, s, U0, self.initial_iterations)
        elif not abs(t0 - self._t_prep) <= 1e-9 * max(1.0, abs(t0)):
            # off the predicted sampling instant: prepare now from the measurement
            self._prepare(t0, s, self._U)
        u, ok, feedback_time, U_new = self._feedback(t0, s)
        self._record(t0, s, u, feedback_time, ok)
        self._last_t, self._last_u = t0, u
        self.last_plan = {"t": t0 + self.sample_time * np.arange(self._n), "u": U_new}
        # preparation for the next sample, before its measurement arrives
        wall = time.perf_counter()
        N, n = self.samples_per_period, self._n
        hist = self._hist.reshape(3, N)
        self._hist = np.column_stack([hist[:, 1:], [state.theta, state.x, state.y]]).ravel()
        # shift; the new last move repeats the one a period before (near-periodic plan)
        U_next = np.append(U_new[1:], U_new[n - N])
        s_pred = np.asarray(self._F(t0, s, u, self._cst[CONSTANTS.slice("model")])).ravel()
        if self.preparation_iterations > 1:
            self._sqp(t0 + self.sample_time, s_pred, U_next, self.preparation_iterations, False)
        else:
            self._prepare(t0 + self.sample_time, s_pred, U_next)
        self._log["preparation_time"].append(time.perf_counter() - wall)
        return TorqueCommand(0.0, self.Omega, u)

    def feedback_gain(self) -> np.ndarray:
        """The gain ``d tau / d s`` of the prepared feedback when no bound is active:
        the first row of ``-H^-1 F`` of the condensed QP, ``(nx,)`` [torque per state
        unit]. Before the first :meth:`command` there is no prepared QP."""
        if self._qp is None:
            raise InvalidParameterError("state", "unprepared", "a controller that has run")
        H, _, Fm = self._qp_matrices()
        return -np.linalg.solve(H, Fm)[0]

    # ------------------------------------------------------------------ parts
    def _measured(self, state: PlantState) -> np.ndarray:
        s = np.array([state.u_x, state.omega, state.x, state.y, state.theta])
        if not self._rotor:
            return s
        if self._h_rotor is None:
            self._h_rotor = self.rotor_inertia * state.omega  # type: ignore[operator]  # _rotor => set
        elif self._last_t is not None:
            # dh/dt = -tau with the held torque: exact dead reckoning
            self._h_rotor -= self._last_u * (float(state.t) - self._last_t)
        return np.append(s, self._h_rotor)

    def _sqp(
        self, t0: float, s: np.ndarray, U: np.ndarray, iterations: int, strict: bool = True
    ) -> None:
        """Gauss-Newton SQP iterations at ``(t0, s)`` from the plan ``U``, with a
        backtracking line search on the cost (full steps can cycle on the large residuals
        of a far reference), leaving the QP prepared at the last iterate. A failed QP
        raises if ``strict`` (the first sample: there is no plan to fall back on), else
        ends the iterations at the last accepted iterate (the preparation)."""
        zero = np.zeros(s.size)
        free = self._cst_free
        self._prepare(t0, s, U, free)
        for _ in range(iterations):
            try:
                z, viol = self._fn.feedback(self._qp, zero)
                if float(viol) > VIOLATION_TOL:
                    raise RuntimeError(f"the solution violates its bounds by {float(viol):.3g}")
                du = np.asarray(z).ravel()[self._du]
            except RuntimeError as err:
                if not strict:
                    break
                raise ConvergenceError(
                    f"RTI: the QP failed in the SQP iterations at t={t0:.6g}: {err}",
                    status="qp_failed",
                    hint="relax tau_max or the weights",
                ) from None
            if np.max(np.abs(du)) < SQP_STEP_TOL:
                break  # converged: no line search (its trials would not lower J)
            J0, alpha = self._J, 1.0
            while alpha > 1e-3:
                self._prepare(t0, s, U + alpha * du, free)  # the bounds are convex
                if self._J < J0:
                    break
                alpha *= 0.5
            if alpha <= 1e-3:
                break  # no descent: U is (numerically) stationary
            U = self._U
            if alpha * np.max(np.abs(du)) < 1e-10:
                break
        self._prepare(t0, s, U)  # the online QP (with the trust region) at the last iterate

    def _prepare(self, t0: float, s_pred: np.ndarray, U: np.ndarray, cst=None) -> None:
        cst = self._cst if cst is None else cst
        qp, J = self._prepare_fn(t0, s_pred, U, self._hist, self._references(t0), cst)
        self._qp, self._J = qp, float(J)
        self._t_prep, self._s_pred, self._U = t0, s_pred, U

    def _feedback(self, t0: float, s: np.ndarray):
        """Solve the prepared QP at the measurement ``s``: ``(u, ok, wall time, plan)``."""
        assert self._U is not None and self._s_pred is not None
        ds = s - self._s_pred
        wall = time.perf_counter()
        try:
            z, viol = self._fn.feedback(self._qp, ds)
            ok = float(viol) <= VIOLATION_TOL
        except RuntimeError:
            ok = False
        feedback_time = time.perf_counter() - wall
        if ok:
            self._failures = 0
            U_new = self._U + np.asarray(z).ravel()[self._du]
        else:
            self._failures += 1
            if self._failures > self.max_failures:
                raise ConvergenceError(
                    f"RTI QP failed {self._failures} times in a row at t={t0:.6g}",
                    status="qp_failed",
                    hint="relax tau_max or the weights, or lengthen the horizon",
                )
            U_new = self._U.copy()  # apply the shifted previous plan
        # the QP's bound is exact up to rounding; the limit is hard
        u = min(max(float(U_new[0]), -self._tau_bound), self._tau_bound)
        return u, ok, feedback_time, U_new

    def _qp_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(H, g, F)`` of the condensed QP prepared at the current point (for the banded
        form: the condensed QP evaluated at the same point, the same QP)."""
        n_z, nx = self._fn.n_z, 6 if self._rotor else 5
        qp = self._qp
        if self.qp_form == "banded":
            fn = _build(self.samples_per_period, self._n, self.substeps, False, "daqp")
            args = (self._t_prep, self._s_pred, self._U, self._hist)
            qp, _ = fn.prepare(*args, self._references(self._t_prep), self._cst)
        v = np.asarray(qp).ravel()
        head = (("H", n_z * n_z), ("g", n_z), ("F", n_z * nx))
        # the prepared QP's vector: H, g, F, then the bounds and constraints (not read here)
        parts = ParameterLayout((*head, ("rest", v.size - sum(k for _, k in head)))).unpack(v)
        H = parts.H.reshape(n_z, n_z, order="F")
        Fm = parts.F.reshape(n_z, nx, order="F")
        return H, parts.g, Fm

    def _references(self, t0: float) -> np.ndarray:
        tk = t0 + self.sample_time * np.arange(1, self._n + 1)
        if self.preview:
            return np.asarray(self.schedule(tk), dtype=float)
        return np.full(self._n, float(self.schedule(t0)))

    def _record(self, t0: float, s: np.ndarray, u: float, feedback_time: float, ok: bool):
        log = self._log
        log["t"].append(t0)
        log["tau"].append(u)
        log["feedback_time"].append(feedback_time)
        log["success"].append(ok)
        log["objective"].append(self._J)
        if self._rotor:
            r = s[5] / self.rotor_inertia - s[1]
            lim = self.rotor_speed_max
            log["rotor_speed"].append(r)
            log["rotor_violation"].append(0.0 if lim is None else max(0.0, abs(r) - lim))
        else:
            log["rotor_speed"].append(math.nan)
            log["rotor_violation"].append(0.0)

    # ------------------------------------------------------------------ results
    @property
    def stats(self) -> RTIStats:
        """Statistics of the steps since the last :meth:`reset` (``preparation_time``
        has one entry per step: the preparation that followed it)."""
        log = self._log
        return RTIStats(
            t=np.asarray(log["t"], dtype=float),
            tau=np.asarray(log["tau"], dtype=float),
            feedback_time=np.asarray(log["feedback_time"], dtype=float),
            preparation_time=np.asarray(log["preparation_time"], dtype=float),
            success=np.asarray(log["success"], dtype=bool),
            objective=np.asarray(log["objective"], dtype=float),
            rotor_speed=np.asarray(log["rotor_speed"], dtype=float),
            rotor_violation=np.asarray(log["rotor_violation"], dtype=float),
        )

    def settings(self) -> dict:
        """The controller's settings (JSON-ready)."""
        return {
            "method": "rti",
            "A": self.A,
            "Omega": self.Omega,
            "v_ref": self.v_ref,
            "tau_max": self.tau_max,
            "samples_per_period": self.samples_per_period,
            "horizon_periods": self.horizon_periods,
            "substeps": self.substeps,
            "rotor_inertia": self.rotor_inertia,
            "rotor_speed_max": self.rotor_speed_max,
            "weights": self.weights.to_dict(),
            "preview": self.preview,
            "qp_solver": self.qp_solver,
            "qp_form": self.qp_form,
            "step_limit": self.step_limit,
            "preparation_iterations": self.preparation_iterations,
            "compiled": self.compiled,
            "schedule": self.schedule.to_dict(),
        }

    def __repr__(self) -> str:
        return (
            f"RealTimeMPC(A={self.A:.6g}, Omega={self.Omega:.6g}, v_ref={self.v_ref:.6g}, "
            f"tau_max={self.tau_max}, samples_per_period={self.samples_per_period}, "
            f"horizon_periods={self.horizon_periods}, qp_solver={self.qp_solver!r}, "
            f"qp_form={self.qp_form!r})"
        )
