"""The slip (12) is written once (swimopt._symbolic.slip_velocity): no other module of the
package spells ``A_y sin + B_y cos``, and the one formula agrees with its own derivative
(a central difference) and between numpy, math and CasADi."""

from __future__ import annotations

import math
import re
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import swimopt
from swimopt._symbolic import slip_velocity
from swimopt.sleigh import Slip

PACKAGE = Path(swimopt.__file__).resolve().parent
# `A_y * np.sin(`, `q.A_y * ca.sin(`, `P_["A_y"] * ca.sin(`, `Ay * math.sin(` ...
SPELLED = re.compile(r"A_?y\W{0,3}\s*\*\s*(?:\w+\.)?(?:sin|cos)\(")


def test_no_module_spells_the_slip_formula_but_symbolic():
    hits = [
        f"{path.relative_to(PACKAGE)}:{i}"
        for path in sorted(PACKAGE.rglob("*.py"))
        if path.name != "_symbolic.py"
        for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        if SPELLED.search(line)
    ]
    assert not hits, "use swimopt._symbolic.slip_velocity: " + ", ".join(hits)
    # the pattern finds the spellings it replaced
    for old in ('u_y = P_["A_y"] * ca.sin(wt) + P_["B_y"] * ca.cos(wt)',
                "u_y = Ay * math.sin(wt) + By * math.cos(wt)",
                "return self.A_y * np.sin(wt) + self.B_y * np.cos(wt)"):  # fmt: skip
        assert SPELLED.search(old), old


def test_slip_derivative_is_the_derivative_of_the_slip():
    slip, Omega = Slip(A_y=0.03, B_y=-0.02), 1.7
    t = np.linspace(0.0, 10.0, 101)
    _u, du = slip.velocity(t, Omega)
    h = 1e-5
    fd = (slip.u_y(t + h, Omega) - slip.u_y(t - h, Omega)) / (2 * h)
    np.testing.assert_allclose(du, fd, atol=1e-10)
    # closed form at wt = pi/2: u_y = A_y, du_y = -Omega B_y
    u0, du0 = slip.velocity(math.pi / 2 / Omega, Omega)
    assert u0 == pytest.approx(0.03, abs=1e-15) and du0 == pytest.approx(0.02 * Omega)


def test_one_formula_on_numbers_and_symbols():
    A_y, B_y, wt, rate = 0.03, -0.02, 0.77, 1.7
    want = slip_velocity(A_y, B_y, np.sin(wt), np.cos(wt), rate)
    got_math = slip_velocity(A_y, B_y, math.sin(wt), math.cos(wt), rate)
    s = ca.SX.sym("s")
    f = ca.Function("slip", [s], list(slip_velocity(A_y, B_y, ca.sin(s), ca.cos(s), rate)))
    got_ca = [float(v) for v in f(wt)]
    np.testing.assert_allclose(got_math, want, rtol=0, atol=0)
    np.testing.assert_allclose(got_ca, want, rtol=1e-15, atol=1e-17)
