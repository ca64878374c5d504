"""Fig. 13 on the paper's own timeline: turn at t = 50 s of the 70 s maneuver.

The integral law (19)-(20) with one ``K_I`` for both plants (swimopt.robust_gain: the shortest
worst-case settling over the foil's identified steering response, slow mode included, and the
surrogate simulated directly) must bring the foil within 2 degrees of the target heading and of
the surrogate sleigh (the paper: about 1 degree) at t = 70 s, at the target mean speed within 2%.
The references are the target itself and the surrogate sleigh's independent simulation (CVODES)
under the same law. Minutes of foil simulation: marked slow, but in the default suite.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from swimopt.app.problems import load_problem
from swimopt.app.runners.foil import swimmer_of
from swimopt.pipeline import identify_foil, tracking_limit_cycle, turn_foil
from swimopt.steering import averaged_steering_gain, identify_steering
from swimopt.torque import CosineTorque

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_paper_timeline_with_the_robust_gain():
    p = load_problem(ROOT / "problems" / "foil_pipeline.toml")
    s, si, st = p.settings, p.tables["identify"], p.tables["turn"]
    assert (st.t_turn, st.t_final) == (50.0, 70.0)  # the paper's timeline is the default
    sw = swimmer_of(p)
    A, Omega = p.forcing.A, p.forcing.Omega
    ident = identify_foil(sw, CosineTorque(A=A, Omega=Omega), si)
    v_ref = s.v_ref_bl * sw.chord
    lc, _, _ = tracking_limit_cycle(
        ident.params, v_ref, Omega, slip=ident.fit.slip, slip_reference_A=A
    )
    steering = p.tables["steering"]  # the file's experiment: slow mode, [identify]'s steps
    assert steering.slow_mode and steering.steps_per_period == si.steps_per_period
    steer = identify_steering(sw, CosineTorque(A=float(lc.torque.A), Omega=Omega), steering)
    # the finding: the foil turns markedly slower per unit bias than its surrogate predicts
    assert steer.gain < 0.8 * averaged_steering_gain(lc)
    turn = turn_foil(
        sw,
        ident.params,
        v_ref,
        st,
        Omega=Omega,
        slip=ident.fit.slip,
        slip_reference_A=A,
        gain="robust",
        criterion=None,
        phase_margin=None,
        steering=steer,
    )
    m = turn.metrics()
    assert m["target_heading_deg"] == pytest.approx(90.0)
    assert abs(m["foil_minus_target_heading_deg"]) < 2.0
    assert abs(m["foil_minus_sleigh_heading_deg"]) < 2.0
    assert abs(m["foil_speed_error"]) < 0.02
    # the foil's early gain is its surrogate's, its steady one markedly lower (the slow mode)
    assert steer.gain_initial > 1.4 * steer.gain
    assert math.isfinite(turn.stats["K_I"])
    assert turn.stats["design"]["worst_settling_time"] <= st.t_final - st.t_turn
