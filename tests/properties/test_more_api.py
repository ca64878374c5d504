"""More property-based tests of issue 11: the controller interface's dataclasses, the
coefficient layout, collocation orbits and the surrogate identification. Each generated
case ends as a named error or a result that passes its own accuracy check (and, for the
identification of a sleigh's own limit cycle, recovers that sleigh: an independent
reference)."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from swimopt.identify import identify_surrogate
from swimopt.periodic import HarmonicLayout, harmonic_balance, periodic_orbit
from swimopt.periodic.collocation import COLLOCATION_MAX_DEFECT
from swimopt.sleigh import CosineTorque, SleighParams
from swimopt.torque import PlantState, TorqueCommand

from ._outcomes import classify
from .test_public_api import P, _finite, anything, junk

state = st.one_of(st.floats(-100, 100), anything)


@given(values=st.lists(state, min_size=6, max_size=6), cmd=st.lists(state, min_size=3, max_size=3))
def test_plant_state_and_torque_command(values, cmd):
    classify("PlantState", lambda: PlantState(*values), lambda s: _finite(*vars_of(s)))
    classify(
        "TorqueCommand",
        lambda: TorqueCommand(*cmd),
        lambda c: _finite(c(np.linspace(0, 1, 5))) and c.Omega >= 0,
    )


def vars_of(s) -> list[float]:
    return [getattr(s, k) for k in ("t", "u_x", "omega", "x", "y", "theta")]


@given(K=st.one_of(st.integers(-3, 50), st.integers(10**5, 10**9), anything))
def test_harmonic_layout(K):
    classify(
        "HarmonicLayout",
        lambda: HarmonicLayout(K),
        lambda L: L.size == 4 * L.K + 1 and L.join(*L.split(np.arange(L.size))).size == L.size,
    )


@given(
    case=st.one_of(
        # all four in range (else a valid case is rare: each argument is often junk)
        st.tuples(st.floats(-5, 5), st.floats(0.2, 5.0), st.integers(4, 60), st.integers(1, 9)),
        st.tuples(
            st.one_of(st.floats(-5, 5), anything),
            st.one_of(st.floats(0.2, 5.0), anything),
            st.one_of(st.integers(0, 60), junk),
            st.one_of(st.integers(0, 10), junk),
        ),
    )
)
def test_periodic_orbit(case):
    A, Omega, intervals, degree = case

    def ok(orbit) -> bool:
        return (
            _finite(orbit.mesh_states, orbit.multipliers.real)
            and orbit.accuracy <= COLLOCATION_MAX_DEFECT
        )

    classify(
        "periodic_orbit",
        lambda: periodic_orbit(
            P, CosineTorque(A=A, Omega=Omega), intervals=intervals, degree=degree
        ),
        ok,
    )


sleigh_value = st.floats(0.05, 20.0)


@given(
    m=sleigh_value,
    b=sleigh_value,
    c=sleigh_value,
    I=sleigh_value,
    A=st.floats(0.05, 3.0),
    Omega=st.floats(0.3, 5.0),
)
def test_identify_recovers_the_sleigh_of_its_limit_cycle(m, b, c, I, A, Omega):
    true = SleighParams(m=m, b=b, c=c, I=I)

    def call():
        lc = harmonic_balance(true, CosineTorque(A=A, Omega=Omega), accuracy="ignore")
        return identify_surrogate(lc)

    def ok(fit) -> bool:
        # a degenerate/unidentifiable fit is not a sleigh: it must say so by its status
        if fit.status != "optimal":
            return fit.params is None
        rel = [abs(getattr(fit, k) - getattr(true, k)) / getattr(true, k) for k in ("m", "c")]
        # the conic solver's tolerance (~1e-8) amplified by the fit's conditioning: at small
        # amplitudes (A = 0.055, Omega = 5 on m=13, b=17, c=15, I=1: condition 6.6e4) m and
        # c come out 1.0e-4 off with a residual of 1e-16 (found by the ci profile; issue 19)
        return fit.accuracy <= 0.5 and max(rel) < max(1e-4, 1e-8 * fit.condition_number)

    classify("identify_surrogate", call, ok)
