"""Continuation of the sleigh's periodic orbits against independent references.

The references are scipy integrations of eqs. (7)-(11) written out again in numpy
(``sleigh_reference.py``): symmetric shooting on the half-period map for the
pitchfork, variational equations for the multipliers, direct simulation of the pose for
the turning gait. No expected number here comes from swimopt's own output.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import sleigh_reference as ref

from swimopt import CosineTorque, InvalidParameterError, SleighParams, Slip
from swimopt._checkpoint import DirectoryStore
from swimopt.periodic.arclength import ContinuationSettings
from swimopt.periodic.bifurcation import bifurcation_curve
from swimopt.periodic.branch import Branch
from swimopt.periodic.continuation import CHECKPOINT_KEY, continuation, switch_branch

SLEIGH = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
P = (SLEIGH.m, SLEIGH.b, SLEIGH.c, SLEIGH.alpha)
FIG2C = Slip(A_y=0.03, B_y=0.03)


@pytest.fixture(scope="module")
def slip_branch() -> Branch:
    """The symmetric Fig. 2c-slip branch in A at Omega = 1, from A = 0.3 down to 0.01."""
    return continuation(
        SLEIGH, CosineTorque(A=0.3, Omega=1.0), "A", (0.01, 0.5), slip=FIG2C, direction=-1
    )


def test_pitchfork_matches_symmetric_shooting(slip_branch):
    (bp,) = slip_branch.points_of("BP")
    assert bp.symmetry == "symmetry-breaking"
    assert bp.half_map_eigenvalue == pytest.approx(-1.0, abs=1e-8)
    x0 = bp.unknowns[:2]
    A_c, _, M = ref.pitchfork(x0, P, (0.02, 0.05), 1.0, FIG2C.A_y, FIG2C.B_y)
    assert abs(bp.value - A_c) < 1e-8 * A_c
    mu_ref = np.sort(np.linalg.eigvals(M).real)[::-1]
    np.testing.assert_allclose(bp.multipliers.real, mu_ref, atol=1e-8)
    assert abs(bp.turning_rate) < 1e-12  # the symmetric orbit does not turn


def test_multipliers_along_the_branch_match_variational_integration(slip_branch):
    ds = slip_branch.dataset
    for i in np.linspace(0, len(slip_branch) - 1, 5).astype(int):
        A = float(ds.parameter.values[i])
        x0 = ds.unknowns.values[i][:2]
        M = ref.monodromy(x0, P, A, 1.0, FIG2C.A_y, FIG2C.B_y)
        mu_ref = np.linalg.eigvals(M)
        mu_ref = mu_ref[np.argsort(-np.abs(mu_ref))]
        mu = ds.mu_real.values[i] + 1j * ds.mu_imag.values[i]
        np.testing.assert_allclose(mu, mu_ref, atol=1e-8)
    # the stability flag follows the multipliers: unstable below the pitchfork only
    (bp,) = slip_branch.points_of("BP")
    stable = ds.stable.values
    assert np.all(stable[ds.parameter.values > bp.value + 1e-9])
    assert not np.any(stable[ds.parameter.values < bp.value - 1e-9])


def test_branch_switching_lands_on_turning_gaits_confirmed_by_simulation(slip_branch):
    (bp,) = slip_branch.points_of("BP")
    rates = []
    for direction in (1, -1):
        new = switch_branch(slip_branch, bp, direction=direction, bounds=(0.02, 0.1))
        assert new.values[-1] == pytest.approx(0.02, abs=1e-8)  # ended on the bound
        ds = new.dataset.isel(point=-1)
        rate, R, speed = float(ds.turning_rate), float(ds.radius), float(ds.mean_speed)
        assert abs(rate) > 1e-3
        rates.append(rate)
        # direct simulation of the pose from the orbit's initial state
        x0, T, k = np.asarray(ds.unknowns.values[:2]), 2 * math.pi, 30
        sol = ref.simulate(
            x0, k * T, P, 0.02, 1.0, FIG2C.A_y, FIG2C.B_y, t_eval=np.arange(k + 1) * T
        )
        assert sol.y[4, -1] / (k * T) == pytest.approx(rate, rel=1e-7)
        np.testing.assert_allclose(sol.y[:2, -1], x0, atol=1e-7)  # it is periodic
        # the contact point at t = kT lies on a circle of radius R
        z = sol.y[2] + 1j * sol.y[3]
        centre = _circle_centre(z[0], z[k // 3], z[2 * k // 3])
        np.testing.assert_allclose(np.abs(z - centre), R, rtol=1e-7)
        arc = R * abs(sol.y[4, -1]) / (k * T)
        assert abs(speed) == pytest.approx(arc, rel=1e-7)
    assert rates[0] == pytest.approx(-rates[1], rel=1e-8)  # mirror images


def _circle_centre(a: complex, b: complex, c: complex) -> complex:
    w = (c - a) / (b - a)
    return (b - a) * (w - abs(w) ** 2) / (2j * w.imag) + a


def test_fold_of_the_imperfect_pitchfork_is_traversed(slip_branch):
    (bp,) = slip_branch.points_of("BP")
    turning = switch_branch(slip_branch, bp, direction=1, bounds=(0.02, 0.1))
    start = turning.orbit(len(turning) - 1)
    # a bias torque 1e-7 breaks the symmetry: the turning branch folds back near A_c
    folded = continuation(
        SLEIGH, start.torque, "A", (0.0, 0.2), slip=FIG2C, start=start, offset=1e-7, direction=1
    )
    (lp,) = folded.points_of("LP")
    values = folded.values
    i = int(np.argmax(values))
    assert 0 < i < len(values) - 1 and values[-1] < values[i] - 0.01  # it turned back
    assert values[i] <= lp.value + 1e-12 and lp.value < bp.value
    # an independent monodromy at the fold's orbit has the multiplier +1
    M = ref.monodromy(lp.unknowns[:2], P, lp.value, 1.0, FIG2C.A_y, FIG2C.B_y, offset=1e-7)
    assert np.min(np.abs(np.linalg.eigvals(M) - 1.0)) < 1e-7
    assert lp.multipliers[0].real == pytest.approx(1.0, abs=1e-8)


def test_two_parameter_curve_meets_shooting_and_the_grid_flags(slip_branch):
    from swimopt import stability_map

    (bp,) = slip_branch.points_of("BP")
    curve = bifurcation_curve(slip_branch, bp, "Omega", (0.5, 2.0), step=0.1, max_points=60)
    assert curve.status.count("reached the bounds") == 2
    # a point of the curve against symmetric shooting at its Omega
    j = len(curve) // 2
    W, A = float(curve.second[j]), float(curve.first[j])
    x0 = ref.symmetric_orbit([0.0, 0.0], P, A, W, FIG2C.A_y, FIG2C.B_y)[0]
    A_c, _, _ = ref.pitchfork(x0, P, (0.9 * A, 1.1 * A), W, FIG2C.A_y, FIG2C.B_y)
    assert abs(A - A_c) < 1e-7 * A_c
    # the grid's crossing flags lie within one cell of the curve
    A_grid, W_grid = np.linspace(0.01, 0.1, 10), np.array([0.6, 1.0, 1.4, 1.8])
    grid = stability_map(SLEIGH, A_grid, W_grid, slip=FIG2C, progress=False)
    flags = grid.dataset.isel(slip_scale=0).fold.values
    assert flags.any()
    # (a flag marks the point beyond the crossing of a neighbouring pair along either
    # axis: within one cell means a grid-metric distance <= 1 to the curve)
    dA, dW = A_grid[1] - A_grid[0], W_grid[1] - W_grid[0]
    s = np.linspace(0.0, 1.0, 2001)
    knots = np.linspace(0.0, 1.0, len(curve))
    cA, cW = np.interp(s, knots, curve.first), np.interp(s, knots, curve.second)
    for jj, ii in zip(*np.nonzero(flags), strict=True):
        dist = np.maximum(np.abs(cA - A_grid[ii]) / dA, np.abs(cW - W_grid[jj]) / dW)
        assert dist.min() <= 1.0
    # and every grid pair straddling the curve along A is flagged
    for jj, W in enumerate(W_grid):
        A_c = np.interp(W, curve.second, curve.first)
        assert flags[jj, np.searchsorted(A_grid, A_c) - 1]


def test_save_load_plot_and_resume(slip_branch, tmp_path):
    slip_branch.save(tmp_path)
    back = Branch.load(tmp_path)
    np.testing.assert_array_equal(back.values, slip_branch.values)
    assert [sp.value for sp in back.special_points] == [
        sp.value for sp in slip_branch.special_points
    ]
    fig = slip_branch.plot()
    styles = {line.get_linestyle() for line in fig.axes[0].lines}
    assert {"-", "--"} <= styles
    # resume: a short checkpointed branch, then the same call with more points
    store = DirectoryStore(tmp_path / "ck")
    settings = ContinuationSettings(max_points=4)
    first = continuation(
        SLEIGH,
        CosineTorque(A=0.3, Omega=1.0),
        "A",
        (0.01, 0.5),
        settings,
        slip=FIG2C,
        direction=-1,
        store=store,
    )
    # the store's one blob: the branch opened no file of its own
    assert [f.name for f in (tmp_path / "ck").iterdir()] == [CHECKPOINT_KEY]
    more = continuation(
        SLEIGH,
        CosineTorque(A=0.3, Omega=1.0),
        "A",
        (0.01, 0.5),
        slip=FIG2C,
        direction=-1,
        max_points=8,  # the shorthand of ContinuationSettings(max_points=8)
        store=store,
        resume=True,
    )
    assert len(first) == 4 and len(more) == 8
    np.testing.assert_array_equal(more.values[:4], first.values)
    assert more.dataset.newton_iterations.dtype == first.dataset.newton_iterations.dtype
    # a store of another problem's branch is refused, naming the store
    with pytest.raises(InvalidParameterError, match="same problem") as err:
        continuation(
            SLEIGH, CosineTorque(A=0.3, Omega=1.0), "Omega", (0.5, 1.5), store=store, resume=True
        )
    assert err.value.name == "store"


@pytest.mark.parametrize(
    "kwargs,name",
    [
        ({"parameter": "Q"}, "parameter"),
        ({"bounds": (0.5, 2.0)}, "bounds"),
        ({"bounds": (2.0, 0.5)}, "bounds"),
        ({"direction": 0}, "direction"),
        ({"intervals": 41}, "intervals"),
        ({"resume": True}, "resume"),
        ({"checkpoint_every": 0}, "checkpoint_every"),
        ({"store": "ck"}, "store"),
        ({"degree": 0}, "degree"),
    ],
)
def test_invalid_arguments_are_named(kwargs, name):
    args = {"parameter": "A", "bounds": (0.1, 2.0)} | kwargs
    parameter, bounds = args.pop("parameter"), args.pop("bounds")
    with pytest.raises(InvalidParameterError, match=name):
        continuation(SLEIGH, CosineTorque(A=0.3, Omega=1.0), parameter, bounds, **args)


def test_invalid_settings_and_points_are_named(slip_branch):
    with pytest.raises(InvalidParameterError, match="max_angle"):
        ContinuationSettings(max_angle=2.0)
    with pytest.raises(InvalidParameterError, match="min_step"):
        ContinuationSettings(min_step=1.0)
    with pytest.raises(InvalidParameterError, match="point"):
        switch_branch(slip_branch, None)  # type: ignore[arg-type]
    (bp,) = slip_branch.points_of("BP")
    with pytest.raises(InvalidParameterError, match="second"):
        bifurcation_curve(slip_branch, bp, "A", (0.0, 1.0))
    with pytest.raises(InvalidParameterError, match="kind"):
        slip_branch.points_of("XX")


@pytest.mark.parametrize(
    "name,end",
    [("b", 1.3), ("m", 1.2), ("I", 1.4), ("alpha", 2.5), ("c", 0.7), ("Omega", 1.3), ("B_y", 0.1)],
)
def test_any_parameter_lands_on_the_orbit_of_that_problem(name, end):
    """Continued in any scalar, the branch's last orbit is the orbit of the problem built
    with that value (the sleigh objects: I fixed for m and b), multipliers included."""
    branch = continuation(
        SLEIGH,
        CosineTorque(A=0.8, Omega=1.0),
        name,
        (-10.0, end),
        slip=FIG2C,
        settings=ContinuationSettings(max_points=60),
    )
    assert branch.values[-1] == pytest.approx(end, abs=1e-8)
    sleigh = {"m": 1.0, "b": 1.0, "c": 0.5, "I": 1.0}
    torque = {"A": 0.8, "Omega": 1.0}
    slip = {"A_y": 0.03, "B_y": 0.03}
    value = float(branch.values[-1])
    for table in (sleigh, torque, slip):
        if name in table:
            table[name] = value
    if name == "alpha":
        params = SleighParams(m=1.0, b=1.0, c=0.5, alpha=value)
    else:
        params = SleighParams(**sleigh)
    from swimopt import periodic_orbit

    orbit = periodic_orbit(params, CosineTorque(**torque), slip=Slip(**slip))
    np.testing.assert_allclose(branch.multipliers[-1], orbit.multipliers, atol=1e-9)
    np.testing.assert_allclose(branch.dataset.unknowns.values[-1], orbit.unknowns, atol=1e-8)


def test_detection_classifies_synthetic_crossings():
    """The test functions on closed-form multipliers: which kind each crossing is."""
    from swimopt.periodic.arclength import _Point
    from swimopt.periodic.bifurcation import detect

    t_up, t_down = np.array([0.0, 1.0]), np.array([0.0, -1.0])
    w = np.zeros(1)

    def point(mu, t, det=1.0):
        return _Point(w, 0.0, t, np.asarray(mu, complex), det=(det, 0.0))

    # a real multiplier through +1 with the parameter turning back: a fold
    assert detect(point([0.9, 0.1], t_up), point([1.1, 0.1], t_down)) == ["LP"]
    # through +1 with the bordered determinant changing sign: a branch point
    assert detect(point([0.9, 0.1], t_up), point([1.1, 0.1], t_up, -1.0)) == ["BP"]
    # through -1: period doubling; a complex pair through the unit circle: Neimark-Sacker
    assert detect(point([-0.9, 0.1], t_up), point([-1.1, 0.1], t_up)) == ["PD"]
    z = np.exp(0.7j)
    assert detect(point([0.95 * z, 0.95 / z], t_up), point([1.05 * z, 1.05 / z], t_up)) == ["NS"]
    assert detect(point([0.5, 0.1], t_up), point([0.6, 0.1], t_up)) == []


def test_save_and_load_validate_their_arguments(slip_branch, tmp_path):
    with pytest.raises(InvalidParameterError, match="name"):
        slip_branch.save(tmp_path, "../escape")
    with pytest.raises(InvalidParameterError, match="directory"):
        Branch.load(tmp_path / "empty")
    with pytest.raises(InvalidParameterError, match="y"):
        slip_branch.plot(y="no_such_variable")
    with pytest.raises(InvalidParameterError, match="i"):
        slip_branch.orbit(10_000)


def test_imperfect_pitchfork_folds_follow_the_cusp_law(slip_branch):
    """Closed form: unfolding a pitchfork by a bias eps (normal form x^3 - mu x + eps = 0)
    puts the fold at mu = 3 (eps / 2)^(2/3): A_BP - A_LP scales as eps^(2/3), the local
    exponent tending to 2/3 with corrections O(mu) (measured: 0.6768, 0.6688, 0.6671 for
    eps = 1e-7 .. 1e-10)."""
    (bp,) = slip_branch.points_of("BP")
    turning = switch_branch(slip_branch, bp, direction=1, bounds=(0.02, 0.1))
    start = turning.orbit(len(turning) - 1)
    gaps = []
    for eps in (1e-8, 1e-9, 1e-10):
        folded = continuation(
            SLEIGH, start.torque, "A", (0.0, 0.2), slip=FIG2C, start=start, offset=eps, direction=1
        )
        (lp,) = folded.points_of("LP")
        gaps.append(bp.value - lp.value)
    exponents = np.log10(np.array(gaps[:-1]) / np.array(gaps[1:]))
    errors = np.abs(exponents - 2.0 / 3.0)
    assert errors[-1] < 1e-3 and errors[-1] < 0.4 * errors[0]


def test_fold_curve_in_the_bias_meets_the_one_parameter_folds(slip_branch):
    """The LP continued in (A, offset) on the extended fold system, against folds located
    by one-parameter continuation at the curve's two ends (measured: 6e-9 and 4e-8
    relative; the latter next to the cusp, where both systems grow singular)."""
    (bp,) = slip_branch.points_of("BP")
    turning = switch_branch(slip_branch, bp, direction=1, bounds=(0.02, 0.1))
    start = turning.orbit(len(turning) - 1)

    def fold_at(eps):
        branch = continuation(
            SLEIGH, start.torque, "A", (0.0, 0.2), slip=FIG2C, start=start, offset=eps, direction=1
        )
        return branch, branch.points_of("LP")[0]

    branch, lp = fold_at(1e-8)
    curve = bifurcation_curve(branch, lp, "offset", (1e-10, 1e-7), step=2e-9)
    assert curve.kind == "LP" and curve.status.count("reached the bounds") == 2
    assert curve.second[0] == 1e-10 and curve.second[-1] == 1e-7
    for eps, A in ((1e-7, curve.first[-1]), (1e-10, curve.first[0])):
        assert A == pytest.approx(fold_at(eps)[1].value, rel=1e-7)
    np.testing.assert_allclose(curve.multipliers[:, 0], 1.0, atol=1e-8)  # on the fold
    assert np.all(np.diff(curve.first) < 0)  # the fold recedes from the pitchfork


def test_the_doubled_period_problem_holds_the_orbit_twice(slip_branch):
    """The machinery of PD switching (the sleigh has no PD to switch at: its multipliers
    stay real and positive over the Fig. 2 ranges): the T-periodic orbit repeated on the
    2T mesh solves the doubled collocation exactly, with the squared multipliers."""
    from swimopt.periodic.arclength import ContinuationSettings, _Solver

    doubled = dataclasses.replace(slip_branch.problem, intervals=80, periods=2)
    solver = _Solver(doubled, ContinuationSettings(), False)
    i = len(slip_branch) // 2
    w = np.asarray(slip_branch.dataset.unknowns.values[i])
    lam = float(slip_branch.values[i])
    g, _, _ = solver.evaluate(np.concatenate([w, w]), lam)
    assert np.max(np.abs(g)) < 1e-10
    mu2 = solver.multipliers(np.concatenate([w, w]), lam)
    np.testing.assert_allclose(mu2, slip_branch.multipliers[i] ** 2, atol=1e-10)


def test_curve_meets_the_flags_of_the_shipped_map_grid(slip_branch):
    """On the shipped Floquet map's own grid (problems/floquet_fig2.toml: 50 x 50 over A in
    [0.1, 5], Omega in [0.2, 5]) the BP curve enters at Omega ~ 2.6: every flag of that
    corner lies within one cell of the curve, and the curve crosses no cell unflagged."""
    from swimopt import stability_map

    (bp,) = slip_branch.points_of("BP")
    curve = bifurcation_curve(slip_branch, bp, "Omega", (0.5, 5.0), step=0.2, direction=1)
    A_all, W_all = np.linspace(0.1, 5.0, 50), np.linspace(0.2, 5.0, 50)
    A_grid, W_grid = A_all[:3], W_all[W_all > 2.4]
    flags = stability_map(SLEIGH, A_grid, W_grid, slip=FIG2C, progress=False)
    fold = flags.dataset.isel(slip_scale=0).fold.values
    assert fold.any()
    dA, dW = A_all[1] - A_all[0], W_all[1] - W_all[0]
    s = np.linspace(0.0, 1.0, 4001)
    knots = np.linspace(0.0, 1.0, len(curve))
    cA, cW = np.interp(s, knots, curve.first), np.interp(s, knots, curve.second)
    for jj, ii in zip(*np.nonzero(fold), strict=True):
        dist = np.maximum(np.abs(cA - A_grid[ii]) / dA, np.abs(cW - W_grid[jj]) / dW)
        assert dist.min() <= 1.0
    for jj, W in enumerate(W_grid):  # each row the curve crosses inside the corner
        A_c = np.interp(W, curve.second, curve.first)
        if A_grid[0] < A_c < A_grid[-1]:
            assert fold[
                jj, np.searchsorted(A_grid, A_c) - 1 : np.searchsorted(A_grid, A_c) + 1
            ].any()
