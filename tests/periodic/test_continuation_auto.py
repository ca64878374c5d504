"""swimopt's continuation against the AUTO-07p reference in tests/data/auto07p/.

The reference (made on the auto-ref branch, see that folder's README): AUTO-07p 0.9.2 on
the same equations made autonomous with the appended oscillator, NTST = 100, NCOL = 4;
its four symmetry-breaking pitchforks refined on AUTO's BP-locus extended system (and
checked against scipy shooting to 1e-12). AUTO's multipliers include the oscillator's
trivial +1 and its radial ``exp(-4 pi / Omega)``; the sleigh's two are the others.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
import sleigh_reference as ref
from scipy.interpolate import CubicSpline

from swimopt import CosineTorque, SleighParams, Slip, periodic_orbit
from swimopt.periodic.bifurcation import bifurcation_curve
from swimopt.periodic.continuation import continuation, switch_branch

DATA = Path(__file__).resolve().parents[1] / "data/auto07p/parsed"
SLEIGH = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
P = (SLEIGH.m, SLEIGH.b, SLEIGH.c, SLEIGH.alpha)
FIG2C = Slip(A_y=0.03, B_y=0.03)
REFERENCE = {p["key"]: p for p in json.loads((DATA / "reference_points.json").read_text())}


def _rows(run: str) -> list[dict]:
    with open(DATA / f"{run}.csv") as fh:
        return [r for r in csv.DictReader(fh) if r["uncorrected_start"] != "True"]


def sleigh_multipliers(mu: list, Omega: float) -> np.ndarray:
    """AUTO's four multipliers without the trivial one (first) and the oscillator's."""
    z = np.array([complex(*m) if isinstance(m, list) else m for m in mu])[1:]
    osc = math.exp(-4 * math.pi / Omega)
    z = np.delete(z, int(np.argmin(np.abs(z - osc))))
    return z[np.argsort(-np.abs(z))]


def _row_multipliers(row: dict, Omega: float) -> np.ndarray:
    mu = [complex(float(row[f"mu{k}_re"]), float(row[f"mu{k}_im"])) for k in range(1, 5)]
    return sleigh_multipliers(mu, Omega)


@pytest.fixture(scope="module")
def slip_branches() -> dict:
    """The symmetric slip branch at Omega = 1 and 2, A from 1 down through both
    pitchforks to -1."""
    return {
        W: continuation(
            SLEIGH, CosineTorque(A=1.0, Omega=W), "A", (-1.0, 1.0), slip=FIG2C, direction=-1
        )
        for W in (1.0, 2.0)
    }


@pytest.mark.parametrize(
    "key", ["slip_W1_BP_plus", "slip_W1_BP_minus", "slip_W2_BP_plus", "slip_W2_BP_minus"]
)
def test_pitchforks_match_auto(slip_branches, key):
    ref = REFERENCE[key]
    branch = slip_branches[ref["Omega"]]
    (sp,) = [p for p in branch.special_points if abs(p.value - ref["A"]) < 1e-3]
    assert sp.kind == "BP" and sp.symmetry == "symmetry-breaking"
    assert abs(sp.value - ref["A"]) <= 1e-6 * abs(ref["A"])
    assert abs(sp.value - ref["A"]) <= 1e-8 * abs(ref["A"])  # measured: <= 1.1e-9
    np.testing.assert_allclose(
        sp.multipliers, sleigh_multipliers(ref["multipliers"], ref["Omega"]), atol=1e-6
    )
    assert sp.u_c == pytest.approx(ref["mean_u_x"], abs=1e-9)


def test_no_special_point_auto_does_not_find(slip_branches):
    # AUTO on the symmetric branches: two BPs per Omega with the slip, nothing else
    auto = json.loads((DATA / "special_points.json").read_text())
    for W, tag in ((1.0, "W1"), (2.0, "W2")):
        found = {
            round(p["values"]["A"], 5)
            for p in auto
            if p["run"].startswith(f"slip_{tag}_")
            and p["TY"] in ("BP", "LP", "PD", "TR")
            and "asym" not in p["run"]
            and "locus" not in p["run"]
        }
        ours = slip_branches[W].special_points
        assert {round(sp.value, 5) for sp in ours} == found
        assert [sp.kind for sp in ours] == ["BP", "BP"]
    # and none without the slip, as AUTO (A from 5 down to 0.01)
    for W in (1.0, 2.0):
        hom = continuation(SLEIGH, CosineTorque(A=1.0, Omega=W), "A", (0.01, 5.0), direction=-1)
        assert hom.special_points == ()


@pytest.mark.parametrize(
    "run,W,slip",
    [("slip_W1_up", 1.0, FIG2C), ("slip_W1_sym", 1.0, FIG2C), ("hom_W2_up", 2.0, None)],
)
def test_multipliers_along_auto_branches(run, W, slip):
    rows = _rows(run)
    # every eighth of the branch, and every third point of its unstable stretch (the
    # symmetric orbit between the pitchforks, with a multiplier above 1)
    unstable = [i for i, r in enumerate(rows) if r["stable"] == "False"]
    picks = sorted(set(range(0, len(rows), len(rows) // 8)) | set(unstable[::3]))
    guess = None
    for row in (rows[i] for i in picks):
        orbit = periodic_orbit(
            SLEIGH, CosineTorque(A=float(row["A"]), Omega=W), slip=slip, guess=guess
        )
        guess = orbit
        np.testing.assert_allclose(orbit.multipliers, _row_multipliers(row, W), atol=1e-6)
        assert orbit.u_c == pytest.approx(float(row["mean_u_x"]), abs=1e-8)


def test_turning_branch_matches_auto(slip_branches):
    branch = slip_branches[1.0]
    bp = max(branch.points_of("BP"), key=lambda p: p.value)
    rates = {}
    for direction in (1, -1):
        turning = switch_branch(branch, bp, direction=direction, bounds=(-0.5, 0.5))
        assert turning.status.startswith("rejoined the symmetric branch")
        end = turning.special_points[-1]  # the other pitchfork, from this branch
        assert abs(end.value - REFERENCE["slip_W1_BP_minus"]["A"]) <= 1e-8 * 0.0404
        rates[direction] = turning
    # AUTO's asymmetric branch: its mean omega at its own A values, against our orbits
    for row in _rows("slip_W1_asym_a")[2:-2:6]:
        A, target = float(row["A"]), float(row["mean_omega"])
        side = (
            rates[1]
            if np.sign(rates[1].dataset.turning_rate.values[5]) == np.sign(target)
            else rates[-1]
        )
        i = int(np.argmin(np.abs(side.values - A)))
        orbit = periodic_orbit(
            SLEIGH,
            CosineTorque(A=A, Omega=1.0),
            slip=FIG2C,
            guess=np.asarray(side.dataset.unknowns.values[i]),
        )
        # AUTO within 1e-7; it is off by 5.5e-8 at its point nearest the pitchfork (A =
        # 0.03148, where its EPSL = 1e-8 correction meets a nearly singular Jacobian),
        # and there a direct simulation sides with swimopt to 1e-11:
        assert orbit.mean_omega == pytest.approx(target, abs=1e-7)
        assert orbit.u_c == pytest.approx(float(row["mean_u_x"]), abs=1e-8)
        sol = ref.simulate(orbit.mesh_states[0], 2 * math.pi, P, A, 1.0, FIG2C.A_y, FIG2C.B_y)
        assert sol.y[4, -1] / (2 * math.pi) == pytest.approx(orbit.mean_omega, abs=1e-10)


def test_two_parameter_curve_matches_auto_locus(slip_branches):
    branch = slip_branches[1.0]
    bp = max(branch.points_of("BP"), key=lambda p: p.value)
    curve = bifurcation_curve(branch, bp, "Omega", (0.5, 2.0), step=0.05)
    rows = _rows("slip_bp_locus_a") + _rows("slip_bp_locus_b")
    W = np.array([float(r["Omega"]) for r in rows])
    A = np.array([float(r["A"]) for r in rows])
    order = np.argsort(W)
    W, A = W[order], A[order]
    keep = np.concatenate([[True], np.diff(W) > 1e-9])
    spline = CubicSpline(W[keep], A[keep])
    inside = (curve.second > W.min()) & (curve.second < W.max())
    assert inside.sum() >= 10
    np.testing.assert_allclose(curve.first[inside], spline(curve.second[inside]), rtol=1e-6)
