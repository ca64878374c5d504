"""swimopt.metrics: the settling time against closed forms and hand-made records, the lead
time and the sliding mean likewise, and a package-wide check that no module outside
swimopt/metrics.py measures a band crossing of its own (every caller holds to the one
definition)."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np
import pytest

import swimopt
from swimopt.errors import InvalidParameterError
from swimopt.metrics import lead_time, settling_time, sliding_period_mean

PACKAGE = Path(swimopt.__file__).resolve().parent


def test_first_order_step_settles_at_tau_ln_50():
    """``1 - exp(-t / tau)`` enters the 2 % band at ``tau ln(1 / 0.02) = tau ln 50``."""
    tau, dt = 0.7, 1e-4
    t = np.arange(0.0, 10 * tau, dt)
    y = 1.0 - np.exp(-t / tau)
    s = settling_time(t, y, target=1.0, band=0.02)
    assert s == pytest.approx(tau * math.log(50.0), abs=dt)
    # 5 %: tau ln 20; a step at t0 shifts the record, not the answer
    assert settling_time(t + 3.0, y, target=1.0, band=0.05, t_start=3.0) == pytest.approx(
        tau * math.log(20.0), abs=dt
    )


def test_underdamped_response_counts_the_last_entry_not_the_first():
    """``1 - exp(-z w t) cos(w_d t)`` (an envelope crossing the band several times): the
    settling time is where ``|y - 1|`` last exceeds the band, which lies on a peak of the
    cosine, so it is checked against the peaks of the closed form."""
    z, w = 0.1, 2.0
    wd = w * math.sqrt(1 - z * z)
    dt = 1e-4
    t = np.arange(0.0, 60.0, dt)
    y = 1.0 - np.exp(-z * w * t) * np.cos(wd * t)
    band = 0.05
    first_entry = t[np.argmax(np.abs(y - 1.0) <= band)]
    s = settling_time(t, y, target=1.0, band=band)
    # the envelope exp(-z w t) meets the band at ln(1/band)/(z w); the last peak of
    # |cos(w_d t)| (at k pi / w_d) that is still above the band is the last exit
    peaks = np.arange(1, 200) * math.pi / wd
    last_peak = peaks[np.exp(-z * w * peaks) > band][-1]
    assert s > first_entry + 1.0
    assert last_peak < s < last_peak + math.pi / (2 * wd)
    assert s < math.log(1 / band) / (z * w)


def test_ramp_and_the_edge_cases():
    t = np.arange(1.0, 11.0)  # period ends 1 ... 10
    y = np.minimum(t / 5.0, 1.0)  # 0.2, 0.4, ..., 1 from t = 5
    # |y - 1| <= 0.2 (inclusive) from t = 4 on
    assert settling_time(t, y, target=1.0, band=0.2) == pytest.approx(4.0)
    assert settling_time(t, y, target=1.0, band=0.2, t_start=2.0) == pytest.approx(2.0)
    # samples at or before t_start are not looked at: never outside after it -> 0
    assert settling_time(t, y, target=1.0, band=0.2, t_start=5.0) == 0.0
    # leaves the band again at t = 7: settled from t = 8
    y2 = y.copy()
    y2[6] = 0.5
    assert settling_time(t, y2, target=1.0, band=0.2) == pytest.approx(8.0)
    # outside at the end: inf; a NaN counts as outside
    y3 = y.copy()
    y3[-1] = 0.0
    assert math.isinf(settling_time(t, y3, target=1.0, band=0.2))
    y4 = y.copy()
    y4[-1] = np.nan
    assert math.isinf(settling_time(t, y4, target=1.0, band=0.2))
    y5 = y.copy()
    y5[6] = np.nan
    assert settling_time(t, y5, target=1.0, band=0.2) == pytest.approx(8.0)


def test_batch_rows_are_the_one_dimensional_answers():
    t = np.arange(1.0, 11.0)
    rng = np.random.default_rng(3)
    Y = 1.0 + rng.uniform(-0.3, 0.3, size=(50, t.size))
    Y[::7, -1] = 2.0
    got = settling_time(t, Y, target=1.0, band=0.2, t_start=1.5)
    assert isinstance(got, np.ndarray) and got.shape == (50,)
    want = [settling_time(t, row, target=1.0, band=0.2, t_start=1.5) for row in Y]
    np.testing.assert_array_equal(got, want)
    assert np.all(np.isinf(got[::7]))
    # t given per row broadcasts the same way
    np.testing.assert_array_equal(
        settling_time(np.broadcast_to(t, Y.shape), Y, target=1.0, band=0.2, t_start=1.5), got
    )


def test_switch_at_a_period_end_despite_rounding():
    """A period end computed as ``k T`` one ulp past the switch ``k T`` is the window
    before the switch, not a sample after it."""
    T = 0.3
    t_end = T * np.arange(1, 31)
    t_switch = sum([T] * 10)  # the switch after ten periods, summed
    assert t_end[9] > t_switch  # 3.0 > 2.9999999999999996
    y = np.where(t_end <= t_end[9], 0.0, 1.0)
    assert settling_time(t_end, y, target=1.0, band=0.1, t_start=t_switch) == 0.0


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"band": 0.0}, "band"),
        ({"band": -1.0}, "band"),
        ({"target": math.nan}, "target"),
        ({"t_start": math.inf}, "t_start"),
        ({"t_start": 10.0}, "t"),
        ({"t": np.arange(3.0)}, "t"),
        ({"t": [0.0, math.nan, 2.0, 3.0]}, "t"),
        ({"y": "abc"}, "y"),
        ({"y": [1j, 2, 3, 4]}, "y"),
    ],
)
def test_settling_time_refuses_bad_input(kwargs, name):
    args = {"t": np.arange(4.0), "y": np.ones(4), "target": 1.0, "band": 0.1} | kwargs
    with pytest.raises(InvalidParameterError, match=name):
        settling_time(args.pop("t"), args.pop("y"), **args)


def test_lead_time_of_an_early_ramp():
    """Leaving a band of 0.1012 around 0 on ``y = (t - 8) / 4`` (from t = 8, outside past
    t = 8.4048): first outside on a grid of 0.01 at t = 8.41, so 1.59 before a switch at
    10."""
    t = np.round(np.arange(0.0, 12.0, 0.01), 10)
    y = np.maximum(t - 8.0, 0.0) / 4.0
    assert lead_time(t, y, reference=0.0, band=0.1012, t_start=10.0) == pytest.approx(1.59)
    assert lead_time(t, y, reference=0.0, band=0.1012, t_start=10.0, since=9.0) == pytest.approx(
        0.99
    )
    assert lead_time(t, y, reference=0.0, band=0.1012, t_start=8.2) == 0.0
    with pytest.raises(InvalidParameterError, match="band"):
        lead_time(t, y, reference=0.0, band=0.0, t_start=10.0)


def test_sliding_mean_of_a_sinusoid_is_its_offset():
    """Over a whole period the trapezoid mean of ``c + a sin`` on a uniform grid is ``c``
    (exactly, up to rounding)."""
    n, T = 32, 2.0
    t = np.arange(0, 10 * n + 1) * T / n
    tm, mean = sliding_period_mean(t, 0.3 + 2.0 * np.sin(2 * math.pi * t / T + 0.4), n)
    np.testing.assert_array_equal(tm, t[n:])
    np.testing.assert_allclose(mean, 0.3, atol=1e-13)
    with pytest.raises(InvalidParameterError, match="samples_per_period"):
        sliding_period_mean(t, t, 1)
    with pytest.raises(InvalidParameterError, match="t/y"):
        sliding_period_mean(t[:5], t[:5], 8)


# -- every caller holds to the one definition --------------------------------------------

#: the modules that report a settling time, and the name through which each gets it
CALLERS = {
    "app/runners/maneuver.py": "settling_time",
    "optimal/turn_tracking.py": "settling_time",
    "optimal/turn_comparison.py": "settling_time",
    "controllers/comparison.py": "settling_time",
    "controllers/robustness.py": "settling_time",
    "controllers/design.py": "settling_time",
    "robust_gain.py": "turn_metrics_batch",  # robustness's, i.e. metrics.settling_time
}


def _band_comparisons(tree: ast.AST) -> list[int]:
    """Lines that compare something with a band (``x > band_deg``, ``err <= band`` ...)."""

    def is_band(node: ast.AST) -> bool:
        return any(
            (isinstance(n, ast.Name) and "band" in n.id.lower())
            or (isinstance(n, ast.Attribute) and "band" in n.attr.lower())
            for n in ast.walk(node)
        )

    return [
        node.lineno
        for node in ast.walk(tree)
        if isinstance(node, ast.Compare)
        and any(isinstance(op, ast.Lt | ast.LtE | ast.Gt | ast.GtE) for op in node.ops)
        and any(is_band(x) for x in [node.left, *node.comparators])
    ]


def test_no_module_measures_a_band_crossing_of_its_own():
    """A settling (or lead) time is a comparison of a signal with a band: outside
    swimopt/metrics.py there is none (input validation goes through _validation)."""
    offenders = []
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE).as_posix()
        if rel == "metrics.py":
            continue
        for line in _band_comparisons(ast.parse(path.read_text(encoding="utf-8"))):
            offenders.append(f"{rel}:{line}")
    assert not offenders, "use swimopt.metrics: " + ", ".join(offenders)


def test_the_check_finds_the_definitions_it_replaced():
    """The check above is not vacuous: it flags the old definitions' shapes."""
    old = [
        "bad = np.nonzero(window & (err > band_deg))[0]",
        "inside = np.abs(mean_heading_deg - target_deg) <= band_deg",
        "outside = np.nonzero(np.abs(y - 1.0) > band)[0]",
        "outside = (np.abs(h - target_deg) > band_deg) & (t_end > t_switch)",
        "left = np.nonzero(~after & (np.degrees(np.abs(mean)) > self.band_deg))[0]",
    ]
    for src in old:
        assert _band_comparisons(ast.parse(src)), src


@pytest.mark.parametrize(("module", "name"), sorted(CALLERS.items()))
def test_every_caller_imports_the_one_definition(module, name):
    tree = ast.parse((PACKAGE / module).read_text(encoding="utf-8"))
    source = {
        alias.name: node.module
        for node in ast.walk(tree)
        if isinstance(node, ast.ImportFrom)
        for alias in node.names
    }
    assert name in source, f"{module} does not import {name}"
    expected = "metrics" if name == "settling_time" else "controllers.robustness"
    assert source[name].lstrip(".").endswith(expected), (module, source[name])
