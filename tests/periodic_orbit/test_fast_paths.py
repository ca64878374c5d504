"""The fast paths of a warm periodic orbit (issue 22) keep its numbers: the one-term start
by Newton alone is IPOPT's root, the float form of the closed-form guess is the batch form,
the buffer evaluation of a CasADi Function is its ordinary call, and an orbit from the new
default start has the multipliers of one from the former start (the IPOPT balance)."""

from __future__ import annotations

import importlib

import casadi as ca
import numpy as np
import pytest

import swimopt as so
from swimopt._symbolic import evaluate
from swimopt.errors import InvalidParameterError

HB = importlib.import_module("swimopt.periodic.harmonic_balance")
P = so.SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
SLIPS = [so.Slip(), so.Slip(A_y=0.03, B_y=0.03), so.Slip(A_y=-0.2, B_y=0.1)]
FORCINGS = [(0.05, 0.1), (1.0, 1.0), (5.0, 0.2), (10.0, 6.0), (3.0, 2.5)]


@pytest.mark.parametrize("slip", SLIPS)
@pytest.mark.parametrize(("A", "Omega"), FORCINGS)
def test_start_cycle_is_the_ipopt_balance(A, Omega, slip):
    tq = so.CosineTorque(A=A, Omega=Omega)
    ref = so.harmonic_balance(P, tq, slip=slip, harmonics=1, accuracy="ignore")
    start = HB.start_cycle(P, tq, slip)
    np.testing.assert_allclose(start.coefficients, ref.coefficients, rtol=0, atol=1e-13)


def test_initial_guess_is_the_batch_form_bit_for_bit():
    A, W = np.meshgrid(np.linspace(0.01, 20, 9), np.linspace(0.05, 8, 7), indexing="ij")
    for slip in SLIPS:
        batch = HB.initial_guess_batch(P, A.ravel(), W.ravel(), slip)
        one = [
            HB.initial_guess(P, so.CosineTorque(A=a, Omega=w), slip)
            for a, w in zip(A.ravel(), W.ravel(), strict=True)
        ]
        assert np.array_equal(np.array(one), batch)


def test_evaluate_is_the_function_call_and_checks_sizes():
    x, y = ca.SX.sym("x", 3), ca.SX.sym("y", 2, 2)
    f = ca.Function("f", [x, y], [ca.jacobian(ca.sin(x) * y[0, 1], x), ca.vertcat(x, ca.vec(y)).T])
    xv, yv = np.array([0.1, -2.0, 3.0]), np.array([[1.0, 2.0], [3.0, 4.0]])
    out = evaluate(f, xv, yv)
    ref = [np.asarray(v) for v in f(xv, yv)]
    assert [o.shape for o in out] == [r.shape for r in ref]
    for o, r in zip(out, ref, strict=True):
        assert np.array_equal(o, r)
    with pytest.raises(InvalidParameterError, match="input 0"):
        evaluate(f, xv[:2], yv)


@pytest.mark.parametrize(
    "options",
    [{}, {"slip": SLIPS[1]}, {"heading": True}, {"scheme": "radau", "intervals": 30, "degree": 3}],
)
def test_orbit_from_the_default_start_has_the_former_multipliers(options):
    slip = options.get("slip")
    for A, Omega in [(1.0, 1.0), (4.5, 0.3), (0.2, 4.0)]:
        tq = so.CosineTorque(A=A, Omega=Omega)
        former = so.harmonic_balance(P, tq, slip=slip, harmonics=1, accuracy="ignore")
        a = so.periodic_orbit(P, tq, **options)
        b = so.periodic_orbit(P, tq, guess=former, **options)
        np.testing.assert_allclose(
            np.sort(np.abs(a.multipliers)), np.sort(np.abs(b.multipliers)), rtol=0, atol=1e-9
        )
        np.testing.assert_allclose(a.mesh_states, b.mesh_states, rtol=0, atol=1e-9)
