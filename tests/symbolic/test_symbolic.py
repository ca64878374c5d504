"""The CasADi boundary: the named layout, the solver constructor and its failure policy."""

import casadi as ca
import numpy as np
import pytest

from swimopt._symbolic import (
    SLEIGH,
    ParameterLayout,
    SolveStatus,
    nlp_solver,
    sleigh_functions,
    sleigh_parameters,
)
from swimopt.errors import ConvergenceError, InvalidParameterError
from swimopt.sleigh import SleighParams, Slip


def test_pack_unpack_round_trip_by_name():
    L = ParameterLayout((("t0", 1), ("hist", 3), ("v_ref", 1)))
    v = L.pack(v_ref=0.2, hist=[1, 2, 3], t0=5.0)  # keyword order does not matter
    assert v.tolist() == [5.0, 1.0, 2.0, 3.0, 0.2]
    q = L.unpack(v)
    assert q.t0 == 5.0 and q.v_ref == 0.2 and q.hist.tolist() == [1, 2, 3]
    # the same layout on symbols
    P = L.symbol()
    assert str(L.unpack(P).v_ref) == str(P[4])


def test_pack_rejects_unknown_missing_and_misshaped():
    L = ParameterLayout.scalars("a", "b")
    with pytest.raises(InvalidParameterError, match="parameters"):
        L.pack(a=1, b=2, c=3)
    with pytest.raises(InvalidParameterError, match="parameters"):
        L.pack(a=1)
    with pytest.raises(InvalidParameterError, match="a"):
        L.pack(a=[1, 2], b=2)
    with pytest.raises(InvalidParameterError, match="vector"):
        L.unpack(np.zeros(3))
    with pytest.raises(InvalidParameterError, match="fields"):
        ParameterLayout.scalars("a", "a")


def test_without_and_extend():
    L = SLEIGH.without("A", "offset").extend(("v_ref", 1))
    assert "A" not in L.names and L.names[-1] == "v_ref" and L.size == SLEIGH.size - 1


def test_forced_model_reads_the_named_fields():
    """ds/dt from the symbolic model against eqs. (7)-(8) written out by hand."""
    P = SleighParams(m=1.3, b=0.7, c=0.4, I=0.9)
    slip = Slip(A_y=0.05, B_y=-0.02)
    A, Om, off = 0.8, 1.7, 0.1
    p = sleigh_parameters(P, slip, A=A, Omega=Om, offset=off)
    t, s = 0.4, np.array([0.3, -0.2, 0.0, 0.0, 0.5])
    ds = np.asarray(sleigh_functions().forced(t, s, p)).ravel()
    u_y = slip.A_y * np.sin(Om * t) + slip.B_y * np.cos(Om * t)
    du_y = Om * (slip.A_y * np.cos(Om * t) - slip.B_y * np.sin(Om * t))
    tau = A * np.cos(Om * t) + off
    du_x = P.b * s[1] ** 2 + s[1] * u_y - P.c / P.m * s[0]
    dw = (tau - P.m * P.b * s[1] * s[0] - P.m * P.b * du_y) / P.alpha
    assert ds[0] == pytest.approx(du_x, abs=1e-15)
    assert ds[1] == pytest.approx(dw, abs=1e-15)


def test_status_classification_and_messages():
    assert SolveStatus.from_return_status("Solve_Succeeded") is SolveStatus.SUCCEEDED
    assert SolveStatus.from_return_status("Solved_To_Acceptable_Level").success
    assert not SolveStatus.from_return_status("Maximum_Iterations_Exceeded").success
    assert SolveStatus.from_return_status("nonsense") is SolveStatus.UNKNOWN
    assert all(isinstance(m.message, str) and m.message for m in SolveStatus)


def test_failed_solve_raises_convergence_error_with_status_and_hint():
    x = ca.MX.sym("x")
    # x^2 = -1 has no real solution: IPOPT must fail
    solver = nlp_solver("infeasible_test", {"x": x, "f": 0, "g": x**2 + 1}, max_iter=20)
    sol = solver.solve(x0=1.0, lbg=0, ubg=0)
    assert not sol.ok
    with pytest.raises(ConvergenceError) as err:
        sol.require("the test problem", hint="there is no solution")
    assert err.value.status == sol.return_status
    assert err.value.hint == "there is no solution"


def test_a_solver_that_cannot_report_its_stats_gives_an_unknown_failed_status():
    """CasADi's stats() raised a RuntimeError after some sqpmethod solves: the solution
    is returned with an unknown status (not ok), not the RuntimeError."""
    x = ca.SX.sym("x")
    solver = nlp_solver("stats_test", {"x": x, "f": (x - 1) ** 2})

    class NoStats:
        def __init__(self, f):
            self.f = f

        def __call__(self, **args):
            return self.f(**args)

        def stats(self):
            raise RuntimeError("Error in Function::stats\nbasic_string: construction from null")

    solver.function = NoStats(solver.function)
    sol = solver.solve(x0=0.0)
    assert sol.status is SolveStatus.UNKNOWN and not sol.ok
    assert "construction from null" in sol.return_status
    assert sol.x == pytest.approx([1.0])
    with pytest.raises(ConvergenceError, match="unrecognized status"):
        sol.require("the test solve", hint="none")


def test_solver_solves_and_reports():
    x = ca.MX.sym("x", 2)
    solver = nlp_solver("quad_test", {"x": x, "f": ca.sumsqr(x - ca.DM([1, 2])), "g": x[0]})
    sol = solver.solve(x0=[0, 0], lbg=-10, ubg=10).require("quadratic", hint="-")
    assert np.allclose(sol.x, [1, 2], atol=1e-8) and sol.status.success
    sqp = nlp_solver(
        "quad_sqp", {"x": x, "f": ca.sumsqr(x - ca.DM([1, 2])), "g": x[0]}, plugin="sqpmethod"
    )
    assert np.allclose(sqp.solve(x0=[0, 0], lbg=-10, ubg=10).x, [1, 2], atol=1e-8)
    with pytest.raises(InvalidParameterError, match="plugin"):
        nlp_solver("bad", {"x": x, "f": 0}, plugin="snopt")


def test_jit_solver_solves_and_keeps_its_files_out_of_the_working_directory(tmp_path, monkeypatch):
    # CasADi's shell compiler writes its C source and objects into the working directory by
    # default; a process killed before their destructors ran left them in the user's folder
    monkeypatch.chdir(tmp_path)
    x = ca.SX.sym("x", 2)
    nlp = {"x": x, "f": ca.sumsqr(x - ca.DM([1, 2])), "g": x[0] * x[1]}
    solver = nlp_solver("quad_jit_test", nlp, jit=True)
    sol = solver.solve(x0=[0.5, 0.5], lbg=-10, ubg=1.0).require("quadratic", hint="-")
    # closed form: the constrained minimum of |x - (1, 2)|^2 on x0 x1 = 1 (x1 = 1/x0 with
    # x0^4 - x0^3 + 2 x0 - 1 = 0), not the unconstrained (1, 2) where x0 x1 = 2
    root = next(r.real for r in np.roots([1, -1, 0, 2, -1]) if abs(r.imag) < 1e-12 and r > 0)
    assert np.allclose(sol.x, [root, 1 / root], atol=1e-7)
    assert list(tmp_path.iterdir()) == []
