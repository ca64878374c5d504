"""Property-based tests of issue 11: random wrong types, non-finite and extreme values
into the public constructors, entry points and file readers. Each case must end in a
named swimopt error or a result that passes its own accuracy check, within the
profile's deadline (see conftest.py); outcomes are tallied and printed."""

from __future__ import annotations

import math
import os
import tempfile

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from swimopt.foil import load_foil, naca4
from swimopt.identify import fit_limit_cycle, load_marker_csv
from swimopt.periodic import LimitCycle, amplitude_for_speed, harmonic_balance
from swimopt.sleigh import CosineTorque, SleighParams, Slip, simulate

from ._outcomes import classify

P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)


@pytest.fixture(scope="module")
def warm_harmonic_balance():
    """Build the balance's solvers and accuracy kernels for K = 1..4 once, before the timed
    cases: the deadline bounds a call, not the one-time build its first call triggers (a
    cold first case took 15 s in a fresh CI clone, its rerun well under the deadline)."""
    for K in range(1, 5):
        harmonic_balance(P, CosineTorque(A=1.0, Omega=1.0), harmonics=K, accuracy="ignore")


#: the default accuracy tolerance of harmonic_balance (HB_MAX_RESIDUAL)
HB_TOL = 1.5

extreme = st.sampled_from([0.0, -0.0, 1e-300, -1e-300, 1e300, -1e300, 5e-324, 1e12, 1e-12])
number = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), extreme, st.integers(-(10**20), 10**20)
)
junk = st.one_of(st.none(), st.booleans(), st.text(max_size=4), st.lists(st.floats(), max_size=3))
anything = st.one_of(number, number, junk)
moderate = st.floats(min_value=-10, max_value=10, allow_nan=False)


def _finite(*xs) -> bool:
    return all(np.all(np.isfinite(np.asarray(x, dtype=float))) for x in xs)


plausible = st.floats(1e-3, 1e3)


@given(
    case=st.one_of(
        st.tuples(plausible, plausible, plausible, plausible),
        st.tuples(*[st.one_of(plausible, anything)] * 4),
    )
)
def test_sleigh_params(case):
    m, b, c, I = case
    classify(
        "SleighParams",
        lambda: SleighParams(m=m, b=b, c=c, I=I),
        lambda p: _finite(p.m, p.b, p.c, p.alpha, p.I) and p.alpha > 0,
    )


@given(A=anything, Omega=anything, A_y=anything, B_y=anything)
def test_torque_and_slip(A, Omega, A_y, B_y):
    classify("CosineTorque", lambda: CosineTorque(A=A, Omega=Omega), lambda t: t.Omega > 0)
    classify("Slip", lambda: Slip(A_y=A_y, B_y=B_y), lambda s: _finite(s.A_y, s.B_y))


@given(
    z=st.one_of(st.lists(number, min_size=0, max_size=10), junk),
    K=st.one_of(st.integers(-2, 3), junk),
    Omega=anything,
)
def test_limit_cycle_constructor(z, K, Omega):
    classify(
        "LimitCycle",
        lambda: LimitCycle(coefficients=z, harmonics=K, torque=None, slip=Slip(), Omega=Omega),
        lambda lc: _finite(lc.coefficients, lc.u_x(0.0)) and lc.coefficients.size == 4 * K + 1,
    )


def _hb_ok(lc) -> bool:
    return (
        _finite(lc.coefficients)
        and lc.stats["balance_residual"] <= 1e-10
        and lc.ode_residual() <= HB_TOL
    )


@given(
    A=st.one_of(moderate, anything),
    Omega=st.one_of(st.floats(1e-4, 50), anything),
    K=st.one_of(st.integers(1, 4), anything),
)
def test_harmonic_balance(A, Omega, K, warm_harmonic_balance):
    classify(
        "harmonic_balance",
        lambda: harmonic_balance(P, CosineTorque(A=A, Omega=Omega), harmonics=K),
        _hb_ok,
    )


# a huge finite amplitude (|A| = 1.5e70) made CVODES step for minutes before it failed; it
# is now refused at once (swimopt.torque.MAX_AMPLITUDE), so any number is generated
@given(
    A=st.one_of(moderate, anything, st.sampled_from([math.nan, math.inf, 1.5e70, -1e9])),
    t_final=st.one_of(st.floats(-1, 5), anything),
    atol=st.one_of(st.sampled_from([1e-12, 1e-8, 1e-6]), anything),
)
def test_simulate_short(A, t_final, atol):
    torque = CosineTorque(A=1.0, Omega=1.0) if not isinstance(A, float) else None

    def call():
        tq = torque or CosineTorque(A=A, Omega=1.0)
        if isinstance(t_final, int | float) and not isinstance(t_final, bool) and t_final > 5:
            return None  # long horizons are not "short": out of this test's time bound
        return simulate(P, tq, t_final, atol=atol)

    classify("simulate", call, lambda tr: tr is None or _finite(tr.u_x, tr.omega, tr.x))


@given(
    v_ref=st.one_of(st.floats(1e-4, 2.0), anything),
    Omega=st.one_of(st.floats(0.3, 5.0), anything),
)
def test_amplitude_for_speed(v_ref, Omega):
    def ok(lc):
        return abs(lc.mean_speed - v_ref) <= 1e-6 * v_ref and lc.ode_residual() <= HB_TOL

    classify("amplitude_for_speed", lambda: amplitude_for_speed(P, v_ref, Omega=Omega), ok)


_T = np.linspace(0, 4 * 2 * np.pi, 401)
_GOOD = (0.5 + 0.1 * np.sin(2 * _T), 0.3 * np.cos(_T))


@given(
    n=st.integers(0, 401),
    bad=st.sampled_from(["none", "nan", "inf", "huge", "reverse", "const"]),
    Omega=st.one_of(st.just(1.0), anything),
)
def test_fit_limit_cycle(n, bad, Omega):
    t, u, w = _T[:n].copy(), _GOOD[0][:n].copy(), _GOOD[1][:n].copy()
    if n and bad == "nan":
        u[n // 2] = np.nan
    elif n and bad == "inf":
        w[0] = np.inf
    elif bad == "huge":
        u = u * 1e300
    elif bad == "reverse":
        t = t[::-1]
    elif bad == "const":
        t = np.zeros_like(t)
    classify(
        "fit_limit_cycle",
        lambda: fit_limit_cycle(t, u, w, Omega),
        lambda lc: _finite(lc.coefficients),
    )


def _marker_text(n=80) -> str:
    t = np.arange(n) / 20.0
    x, th = 0.1 * t, 0.2 * np.sin(t)
    rows = ["t,front_x,front_y,rear_x,rear_y"] + [
        f"{a:.6f},{b + 0.1 * math.cos(c):.6f},{0.1 * math.sin(c):.6f},"
        f"{b - 0.1 * math.cos(c):.6f},{-0.1 * math.sin(c):.6f}"
        for a, b, c in zip(t, x, th, strict=True)
    ]
    return "\n".join(rows) + "\n"


def _foil_text() -> str:
    f = naca4("0012", n_panels=40)
    pts = f.nodes if hasattr(f, "nodes") else f.points
    pts = np.asarray(pts)
    if np.iscomplexobj(pts):
        pts = np.column_stack([pts.real, pts.imag])
    return "NACA 0012\n" + "\n".join(f"{a:.6f} {b:.6f}" for a, b in pts) + "\n"


def _mutate(data: bytes, edits) -> bytes:
    b = bytearray(data)
    for pos, val in edits:
        if b:
            b[pos % len(b)] = val
    return bytes(b)


def _read_file(reader, name: str, data: bytes):
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, name)
        with open(path, "wb") as fh:
            fh.write(data)
        return reader(path)


file_bytes = st.one_of(
    st.binary(max_size=200),
    st.builds(
        lambda e, cut: (e, cut),
        st.lists(st.tuples(st.integers(0, 10**6), st.integers(0, 255)), max_size=8),
        st.integers(0, 10**6),
    ),
)


@given(src=file_bytes)
def test_load_marker_csv(src):
    data = src if isinstance(src, bytes) else _mutate(_marker_text().encode(), src[0])
    if not isinstance(src, bytes) and src[1] % 3 == 0:
        data = data[: src[1] % max(1, len(data))]
    classify(
        "load_marker_csv",
        lambda: _read_file(load_marker_csv, "m.csv", data),
        lambda tr: _finite(tr.t),
    )


@given(src=file_bytes)
def test_load_foil(src):
    data = src if isinstance(src, bytes) else _mutate(_foil_text().encode(), src[0])
    if not isinstance(src, bytes) and src[1] % 3 == 0:
        data = data[: src[1] % max(1, len(data))]
    classify("load_foil", lambda: _read_file(load_foil, "f.dat", data), lambda f: f.n_panels > 2)
