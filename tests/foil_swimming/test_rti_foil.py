"""The real-time MPC on the foil (issue 21, the Fig. 13 timeline): ``turn_foil(method="rti")``
and the ``foil_pipeline`` kind's ``rti`` / ``rti_c`` options.

References: the turn's targets (90 deg, the torque limit) on the foil's own run, and the
exported C controller (``export_controller``, built with ``cc``, through ctypes), fed the
foil run's measured states, against the Python controller's torques."""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest

from swimopt.app.runners import foil_pipeline as pipe_runner
from swimopt.errors import InvalidParameterError, ProblemFileError
from swimopt.foil.free_swimming import default_swimmer
from swimopt.pipeline import turn_foil
from swimopt.sleigh import SleighParams, Slip

OMEGA = 2 * math.pi
A = 8.1
#: a surrogate identified from the 48-panel foil under A = 8.1 N m, 1 Hz (identify_foil,
#: 16 periods): the model the MPC predicts with; the foil is the plant
SURROGATE = SleighParams(m=30.53, b=0.24859, c=22.531, I=0.11262)
SLIP = Slip(A_y=-0.27432, B_y=-0.25423)
needs_cc = pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")


def test_rti_settings_of_the_kind():
    s = pipe_runner.settings_from_table({"rti": True, "rti_c": True}, "x.toml")
    assert s.rti and s.rti_c and not pipe_runner.FoilPipelineRunner.Settings().rti
    with pytest.raises(ProblemFileError, match=r"foil_pipeline\.rti_c"):
        pipe_runner.settings_from_table({"rti_c": True}, "x.toml")
    with pytest.raises(ProblemFileError, match=r"foil_pipeline\.rti"):
        pipe_runner.settings_from_table({"rti": "yes"}, "x.toml")
    sw = default_swimmer(n_panels=16)
    with pytest.raises(InvalidParameterError) as info:
        turn_foil(sw, SURROGATE, 0.1, Omega=OMEGA, t_turn=1.0, t_final=2.0, method="nlp")
    assert info.value.name == "method"
    with pytest.raises(InvalidParameterError) as info:
        turn_foil(sw, SURROGATE, 0.1, Omega=OMEGA, t_turn=1.0, t_final=2.0, method="rti",
                  gain="robust")  # fmt: skip
    assert info.value.name == "gain"


@needs_cc
def test_short_rti_turn_on_the_foil_and_its_c_export(tmp_path):
    """4 periods on 16 panels, the turn at 2.5 (beyond the first sample's horizon of 2;
    the slip taken as identified, not iterated to the new amplitude: seconds, not a
    minute): the torque within its limit on the foil, and the C controller through ctypes
    gives the Python torques on the foil run's states."""
    sw = default_swimmer(n_panels=16)
    tau_max = 1.25 * A
    turn = turn_foil(sw, SURROGATE, 0.385 * sw.chord, Omega=OMEGA, slip=SLIP,
                     t_turn=2.5, t_final=4.0, method="rti", tau_max=tau_max,
                     preparation_iterations=1)  # fmt: skip  # the pure RTI: seconds
    st = turn.stats["rti"]
    assert st["steps"] == 64 and turn.method == "rti" and turn.label == "rti"  # 16 a period
    assert np.max(np.abs(turn.foil.tau)) <= tau_max * (1 + 1e-12)
    assert st["peak_abs_tau"] <= tau_max
    # the foil has turned (its preview starts the turn a horizon early): the last period's
    # mean heading nearer the new target than the old one
    assert math.degrees(turn.averages()["foil"]["heading"][-1]) > 45.0
    c = pipe_runner.c_export_check(turn, tmp_path / "rti_c")
    assert c["steps"] == 64 and c["same_qp_outcomes"]
    assert c["max_abs_torque_difference"] < 1e-9
    assert (tmp_path / "rti_c" / "swimopt_rti.c").is_file()


@needs_cc
@pytest.mark.slow  # the 70 s foil run at 16 samples a period, its identification first (minutes)
def test_fig13_timeline_with_the_real_time_mpc(tmp_path):
    """Fig. 13's timeline (turn at 50 s of 70 s) on the 48-panel foil, the surrogate
    identified from it (16 periods): within 0.5 deg of the target at the end, the period
    means on both straights within 0.5 deg (no chatter), the torque within its limit
    (1.25 A), and the exported C controller through ctypes gives the same torques."""
    from swimopt.controllers import OpenLoop
    from swimopt.foil.free_swimming import simulate_free
    from swimopt.pipeline import identify_foil
    from swimopt.torque import CosineTorque

    sw = default_swimmer(n_panels=48)
    run = simulate_free(sw, OpenLoop(A=A, Omega=OMEGA), 16.0, steps_per_period=32)
    ident = identify_foil(sw, CosineTorque(A=A, Omega=OMEGA), periods=16, run=run,
                          sleigh_periods=200)  # fmt: skip
    tau_max = 1.25 * A
    turn = turn_foil(sw, ident.params, 0.385 * sw.chord, Omega=OMEGA, slip=ident.fit.slip,
                     slip_reference_A=A, t_turn=50.0, t_final=70.0, method="rti",
                     tau_max=tau_max)  # fmt: skip
    m = turn.metrics()
    sh = pipe_runner.straight_headings(turn)
    print(m, sh, turn.stats["rti"])  # the figures, for the report (pytest -s)
    assert abs(m["foil_minus_target_heading_deg"]) <= 0.5
    assert abs(sh["before_max_abs_deg"]) <= 0.5
    assert abs(sh["after_max_abs_deg"]) <= 0.5
    assert np.max(np.abs(turn.foil.tau)) <= tau_max * (1 + 1e-12)
    c = pipe_runner.c_export_check(turn, tmp_path / "rti_c")
    assert c["same_qp_outcomes"] and c["max_abs_torque_difference"] < 1e-9
