"""The settings objects of the MPCs and the turn designs (issue 20): validated once, the
keyword shorthand the same call, one MPCSettings handing one problem to both MPCs, the
problem files' tables, and the deprecated ``design_turn(heading_schedule=...)``.

References: the torque limit itself, a second solver (the real-time MPC's SQP converged at
the first sample against IPOPT's NLP), the defaults the constructors had before.
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from swimopt.controllers.design import (
    IntegralGainSettings,
    TurnDesignSettings,
    design_turn,
    integral_gain,
)
from swimopt.controllers.mpc import MPCController, MPCSettings, MPCWeights, NMPCSettings
from swimopt.controllers.realtime import RealTimeMPC, RealTimeSettings
from swimopt.errors import InvalidParameterError, ProblemFileError
from swimopt.torque import CosineTorque, PlantState

ROOT = Path(__file__).parents[2]


@pytest.mark.parametrize(
    ("cls", "fields", "name"),
    [
        (MPCSettings, {"tau_max": 0.0}, "tau_max"),
        (MPCSettings, {"samples_per_period": 65}, "samples_per_period"),
        (MPCSettings, {"horizon_periods": 11}, "horizon_periods"),
        (MPCSettings, {"substeps": 9}, "substeps"),
        (MPCSettings, {"rotor_speed_max": 1.0}, "rotor_speed_max"),
        (MPCSettings, {"weights": "heavy"}, "weights"),
        (MPCSettings, {"preview": 1}, "preview"),
        (MPCSettings, {"max_failures": -1}, "max_failures"),
        (NMPCSettings, {"solver": "snopt"}, "solver"),
        (NMPCSettings, {"max_iter": 10**12}, "max_iter"),
        (NMPCSettings, {"solver_options": 1.0}, "solver_options"),
        (NMPCSettings, {"speed_tol": 1.0}, "speed_tol"),
        (RealTimeSettings, {"qp_form": "sparse"}, "qp_form"),
        (RealTimeSettings, {"qp_form": "banded", "rotor_inertia": 0.1}, "qp_form"),
        (RealTimeSettings, {"qp_solver": "qrqp", "rotor_inertia": 0.1}, "qp_solver"),
        (RealTimeSettings, {"qp_form": "banded", "qp_solver": "daqp"}, "qp_solver"),
        (RealTimeSettings, {"initial_iterations": 0}, "initial_iterations"),
        (RealTimeSettings, {"preparation_iterations": 201}, "preparation_iterations"),
        (RealTimeSettings, {"step_limit": -0.5}, "step_limit"),
        (RealTimeSettings, {"compiled": "yes"}, "compiled"),
        (RealTimeSettings, {"horizon_periods": 1}, "horizon_periods"),  # the shared check
        (IntegralGainSettings, {"criterion": "fast"}, "criterion"),
        (IntegralGainSettings, {"phase_margin": 90.0}, "phase_margin"),
        (IntegralGainSettings, {"samples_per_period": 3}, "samples_per_period"),
        (TurnDesignSettings, {"method": "pid"}, "method"),
        (TurnDesignSettings, {"harmonics": 0}, "harmonics"),
        (TurnDesignSettings, {"samples_per_period": 2}, "samples_per_period"),
    ],
)
def test_settings_are_validated_once_in_their_constructor(cls, fields, name):
    with pytest.raises(InvalidParameterError) as info:
        cls(**fields)
    assert info.value.name == name


def test_the_defaults_are_the_former_constructors_and_the_objects_are_frozen():
    s = RealTimeSettings()
    assert (s.tau_max, s.samples_per_period, s.horizon_periods, s.substeps) == (None, 8, 2, 2)
    assert (s.rotor_inertia, s.rotor_speed_max, s.preview, s.max_failures) == (None, None, True, 8)
    assert s.weights == MPCWeights()
    assert (s.qp_form, s.initial_iterations, s.preparation_iterations) == ("condensed", 30, 100)
    assert (s.step_limit, s.compiled, s.solver_of_form) == (0.5, False, "daqp")
    assert RealTimeSettings(qp_form="banded").solver_of_form == "hpipm"
    n = NMPCSettings()
    assert (n.solver, n.max_iter, n.solver_options, n.jit, n.speed_tol) == (
        "ipopt",
        100,
        None,
        False,
        0.005,
    )
    assert MPCSettings(weights=None).weights == MPCWeights()  # None: the defaults, as before
    with pytest.raises(dataclasses.FrozenInstanceError):
        n.horizon_periods = 3  # type: ignore[misc]
    # the problem alone, to hand to the other controller
    assert NMPCSettings(tau_max=2.0, solver="sqpmethod").problem() == MPCSettings(tau_max=2.0)


def test_shorthand_and_settings_object_are_one_call(fig3):
    torque = CosineTorque(A=fig3["A"], Omega=1.0)
    by_keywords = MPCController(fig3["params"], torque, v_ref=0.2, horizon_periods=3, substeps=1)
    by_object = MPCController(
        fig3["params"], torque, NMPCSettings(horizon_periods=3, substeps=1), v_ref=0.2
    )
    assert by_keywords.options == by_object.options == NMPCSettings(horizon_periods=3, substeps=1)
    assert by_object.horizon_periods == 3 and by_object.substeps == 1
    assert by_object._n == 3 * 8  # the NLP's horizon was built from the object
    # a keyword replaces the object's field
    mixed = RealTimeMPC(
        fig3["params"], torque, RealTimeSettings(horizon_periods=3), v_ref=0.2, horizon_periods=4
    )
    assert mixed.horizon_periods == 4 and mixed._n == 32
    with pytest.raises(TypeError, match="horizon"):
        MPCController(fig3["params"], torque, v_ref=0.2, horizon=3)
    with pytest.raises(TypeError, match="solver"):  # an NMPC field is not the RTI's
        RealTimeMPC(fig3["params"], torque, v_ref=0.2, solver="ipopt")
    with pytest.raises(InvalidParameterError) as info:
        MPCController(fig3["params"], torque, RealTimeSettings(), v_ref=0.2)
    assert info.value.name == "settings"
    with pytest.raises(InvalidParameterError) as info:  # the cross-check with the forcing
        MPCController(fig3["params"], torque, MPCSettings(tau_max=0.7 * fig3["A"]), v_ref=0.2)
    assert info.value.name == "tau_max"


def test_one_mpc_settings_object_gives_both_mpcs_the_same_problem(fig3):
    """One MPCSettings to both controllers: the same problem (the RTI's SQP converged at
    the first sample is a second solver of the NMPC's NLP, IPOPT at tol 1e-12), 5 s before
    a previewed 90 degree turn; the shared torque limit binds in both."""
    A = fig3["A"]
    torque = CosineTorque(A=A, Omega=1.0)
    problem = MPCSettings(tau_max=1.1 * A)
    inputs = {"v_ref": 0.2, "schedule": fig3["schedule"], "slip": fig3["slip"]}
    tight = {"ipopt.tol": 1e-12}
    nmpc = MPCController(fig3["params"], torque, problem, solver_options=tight, **inputs)
    rti = RealTimeMPC(fig3["params"], torque, problem, initial_iterations=100, **inputs)
    assert nmpc.options.problem() == rti.options.problem() == problem
    state = PlantState(t=55.0, u_x=0.15, omega=0.1, x=3.0, y=0.2, theta=0.05)
    nmpc.command(state)
    rti.command(state)
    assert np.max(np.abs(rti.last_plan["u"] - nmpc.last_plan["u"])) < 1e-5
    for plan in (nmpc.last_plan["u"], rti.last_plan["u"]):
        # the shared limit binds in both (IPOPT's bound_relax_factor: 1e-8 outside)
        assert np.max(np.abs(plan)) == pytest.approx(1.1 * A, abs=1e-7)


def test_design_turn_takes_settings_objects(fig3):
    p, sl, sch, A = fig3["params"], fig3["slip"], fig3["schedule"], fig3["A"]
    turn = design_turn(
        p,
        0.2,
        sch,
        TurnDesignSettings(method="mpc", samples_per_period=12),
        Omega=1.0,
        slip=sl,
        tau_max=1.2 * A,
        mpc=NMPCSettings(horizon_periods=3, tau_max=2.0 * A, samples_per_period=16),
        preview=False,
    )
    m = turn.controller
    assert isinstance(m, MPCController)
    # this call's limit, sampling and keywords replace the MPC settings' own
    assert (m.tau_max, m.samples_per_period, m.horizon_periods, m.preview) == (
        pytest.approx(1.2 * A),
        12,
        3,
        False,
    )
    # without them the MPC settings' own stay
    own = design_turn(p, 0.2, sch, Omega=1.0, method="mpc", mpc=MPCSettings(tau_max=2 * A))
    assert own.controller.tau_max == pytest.approx(2 * A)
    assert own.controller.samples_per_period == 8
    with pytest.raises(InvalidParameterError) as info:
        design_turn(p, 0.2, sch, Omega=1.0, mpc=NMPCSettings())  # integral: no MPC settings
    assert info.value.name == "mpc_options"
    with pytest.raises(InvalidParameterError) as info:
        design_turn(p, 0.2, sch, Omega=1.0, method="mpc", horizon=3)
    assert info.value.name == "mpc_options"


def test_design_turn_heading_schedule_is_deprecated_for_schedule(fig3):
    p, sl, sch = fig3["params"], fig3["slip"], fig3["schedule"]
    with pytest.warns(DeprecationWarning, match="schedule"):
        old = design_turn(p, 0.2, heading_schedule=sch, Omega=1.0, slip=sl)
    new = design_turn(p, 0.2, schedule=sch, Omega=1.0, slip=sl)
    assert old.controller.schedule == new.controller.schedule == sch
    assert old.K_I == new.K_I
    with pytest.raises(InvalidParameterError) as info, pytest.warns(DeprecationWarning):
        design_turn(p, 0.2, sch, heading_schedule=sch, Omega=1.0)
    assert info.value.name == "heading_schedule"
    with pytest.raises(InvalidParameterError) as info:
        design_turn(p, 0.2, Omega=1.0)
    assert info.value.name == "schedule"


def test_integral_gain_settings_object_and_shorthand(fig3):
    lc = fig3["lc"]
    by_object = integral_gain(lc, IntegralGainSettings(criterion="phase_margin", phase_margin=50.0))
    by_keywords = integral_gain(lc, criterion="phase_margin", phase_margin=50.0)
    assert by_object.K_I == by_keywords.K_I
    # the object's fields were used: the margin it asked for (an independent property)
    assert by_object.phase_margin_deg == pytest.approx(50.0, abs=0.01)
    assert by_object.criterion == "phase_margin" and by_object.target_phase_margin_deg == 50.0
    with pytest.raises(TypeError, match="criterion"):
        integral_gain(lc, citerion="settling")


def test_turn_comparison_file_maps_mpc_table_onto_nmpc_settings(tmp_path):
    from swimopt.app.kinds import KINDS
    from swimopt.app.problems import load_problem
    from swimopt.controllers.comparison import ComparisonSettings

    path = ROOT / "problems" / "turn_comparison.toml"
    problem = load_problem(path)
    assert isinstance(problem.settings, ComparisonSettings)
    assert problem.tables["mpc"] == NMPCSettings(samples_per_period=8, horizon_periods=2)
    assert problem.settings.t_final == 300.0
    quick = KINDS["turn_comparison"]().quick(problem.settings)
    assert quick.t_final == 220.0 and quick.limits == problem.settings.limits
    bad = tmp_path / "bad.toml"
    bad.write_text(path.read_text().replace("horizon_periods = 2", "horizon_periods = 1"))
    with pytest.raises(ProblemFileError) as info:
        load_problem(bad)
    assert info.value.key == "mpc.horizon_periods"
    from swimopt.controllers.comparison import compare_controllers

    with pytest.raises(InvalidParameterError) as err:  # the rows' limits are `limits`
        compare_controllers(problem.sleigh, Omega=1.0, mpc=NMPCSettings(tau_max=2.0))
    assert err.value.name == "mpc.tau_max"
    bad.write_text(path.read_text().replace("[mpc]", "[mpc]\nhorizon = 3"))
    with pytest.raises(ProblemFileError) as info:
        load_problem(bad)
    assert info.value.key == "mpc.horizon"


def test_the_kinds_settings_are_the_library_classes():
    from swimopt.app.kinds import KINDS
    from swimopt.app.problems import load_problem
    from swimopt.controllers.comparison import ComparisonSettings, ManeuverSettings

    assert KINDS["maneuver"].Settings is ManeuverSettings
    assert KINDS["turn_comparison"].Settings is ComparisonSettings
    assert KINDS["turn_comparison"].TABLES == {"mpc": NMPCSettings}
    fig3 = load_problem(ROOT / "problems" / "fig3_turn.toml").settings
    assert fig3 == ManeuverSettings(
        v_ref=0.2, schedule=((0.0, 0.0), (150.0, 90.0)), t_final=450.0, samples_per_period=32
    )
    assert fig3.turn_deg == 90.0 and fig3.schedule.final == pytest.approx(np.pi / 2)
    for cls, fields, name in [
        (ManeuverSettings, {"v_ref": 0.2, "t_final": 0.0}, "t_final"),
        (ManeuverSettings, {"v_ref": 0.2, "K_I": -1.0}, "K_I"),
        (ComparisonSettings, {"limits": (1.0,)}, "limits"),
        (ComparisonSettings, {"controllers": ("mpc", "mpc")}, "controllers"),
    ]:
        with pytest.raises(InvalidParameterError) as info:
            cls(**fields)
        assert info.value.name == name
