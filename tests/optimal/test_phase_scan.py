"""The ``"auto"`` phase scan of the max-speed gait under a prescribed slip (issue 22): every
fourth square-wave phase, then the phases about the best. It must find the optimum of the
full scan of every phase (``starts=64``: the first 64 starts, all 31 shifted square waves
among them), on the shipped problem (best phase 4/32) and on slips that move the best phase
to 27/32 (between coarse phases) and 16/32; the choice of the fine phases, across the
wrap-around at phase 0 and for a tie, on its own."""

from __future__ import annotations

import importlib
import math

import pytest

from swimopt.optimal import optimize_gait
from swimopt.sleigh import SleighParams, Slip

OPT = importlib.import_module("swimopt.optimal.optimize")
FIG2 = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)


@pytest.mark.parametrize(
    ("slip", "intervals"),
    [
        (Slip(A_y=0.03, B_y=0.03), 32),  # problems/gait_max_speed.toml: the best phase 4/32
        (Slip(A_y=-0.04, B_y=0.02), 32),  # 27/32
        (Slip(A_y=0.0, B_y=-0.05), 32),  # 16/32
        (Slip(A_y=-0.04, B_y=0.02), 12),  # 3 coarse phases of 12; the best 10/12
    ],
)
def test_auto_scan_finds_the_full_scans_optimum(slip, intervals):
    kw = {"Omega": 1.0, "tau_max": 1.0, "slip": slip, "compare": False, "intervals": intervals}
    auto = optimize_gait(FIG2, **kw)
    full = optimize_gait(FIG2, **kw, starts=64)
    names = [s["start"] for s in full.stats["starts"]]
    assert sum(n.startswith("square shifted") for n in names) == intervals - 1  # every phase
    assert auto.mean_speed >= full.mean_speed * (1 - 1e-9)
    n_auto = len(auto.stats["starts"])
    assert n_auto <= 2 + 7 + 2 * 6  # first, square, 7 coarse, at most two peaks' fine phases
    assert n_auto < len(names) * 0.6


def _fake(value: float):
    return type("G", (), {"objective_value": value})()


@pytest.mark.parametrize(
    ("peak", "expected"),
    [
        (4, [1, 2, 3, 5, 6, 7]),
        (0, [1, 2, 3, 29, 30, 31]),  # about phase 0: across the wrap-around
        (28, [25, 26, 27, 29, 30, 31]),
    ],
)
def test_refined_phases_are_the_neighbours_of_the_best_coarse_phase(peak, expected):
    pb = OPT._problem(FIG2, 1.0, OPT.GaitSettings(tau_max=1.0), Slip(A_y=0.03, B_y=0.03))
    found = [("first", _fake(0.5))]  # not a phase: never refined about
    for k in range(0, 32, 4):
        name = "square" if k == 0 else f"square shifted {k}/32"
        found.append((name, _fake(0.4 - 0.01 * math.cos(2 * math.pi * (k - peak) / 32 + math.pi))))
    starts = OPT._refined_phases(pb, None, found)
    assert [int(n.split()[-1].split("/")[0]) for n, _ in starts] == expected


def test_a_tie_refines_about_both_peaks():
    pb = OPT._problem(FIG2, 1.0, OPT.GaitSettings(tau_max=1.0), Slip(A_y=0.03, B_y=0.03))
    found = [("square", _fake(0.3))]
    found += [(f"square shifted {k}/32", _fake(0.3)) for k in range(4, 32, 4)]
    found[2] = ("square shifted 8/32", _fake(0.39))
    found[5] = ("square shifted 20/32", _fake(0.39 * (1 + 1e-9)))  # the same optimum
    phases = [int(n.split()[-1].split("/")[0]) for n, _ in OPT._refined_phases(pb, None, found)]
    assert phases == [5, 6, 7, 9, 10, 11, 17, 18, 19, 21, 22, 23]


def test_no_scan_without_a_slip_or_with_a_pinned_phase():
    for slip, anchor in ((Slip(), False), (Slip(A_y=0.03, B_y=0.03), True)):
        s = OPT.GaitSettings(tau_max=1.0, anchor_phase=anchor)
        pb = OPT._problem(FIG2, 1.0, s, slip)
        assert OPT._phase_count(pb) == 0
        assert OPT._refined_phases(pb, None, [("square", _fake(0.3))]) == []
