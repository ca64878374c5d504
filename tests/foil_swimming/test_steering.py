"""The steering identification (swimopt.steering) and the gain it designs.

References: the sleigh's steady mean turning rate under a small torque offset from a *long*
direct simulation (80 periods, no model fitted: the change of the period-mean heading over the
last period), against which the short experiment's fit must agree; the closed-form averaged
model (controllers/design.py) as a second, approximate reference; the exact scaling of the
phase-margin design with the plant's gain.
"""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from swimopt.controllers.design import averaged_heading_loop, integral_gain
from swimopt.errors import ConvergenceError, InvalidParameterError
from swimopt.periodic import harmonic_balance
from swimopt.sleigh import SleighParams, simulate
from swimopt.steering import (
    SteeringResponse,
    SteeringStep,
    averaged_steering_gain,
    fit_steering,
    identify_steering,
    steering_integral_gain,
)
from swimopt.torque import CosineTorque

P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)  # the sleigh of Figs. 2-3
TORQUE = CosineTorque(A=1.0, Omega=1.0)
T = TORQUE.period
OFFSET = 0.005


@pytest.fixture(scope="module")
def on_cycle():
    """A state on the straight limit cycle at a period boundary (60 periods from rest)."""
    x0 = simulate(P, TORQUE, 60 * T).state()[-1].copy()
    x0[2:] = 0.0
    return x0


@pytest.fixture(scope="module")
def reference_rate(on_cycle):
    """Steady mean turning rate per unit offset: 80 periods under the bias, last period."""
    tr = simulate(P, SteeringStep(A=1.0, Omega=1.0, offset=OFFSET, t_on=0.0), 80 * T, x0=on_cycle)
    th = tr.period_averages().mean_heading
    rates = np.diff(th[-3:]) / T / OFFSET
    assert abs(rates[1] / rates[0] - 1) < 1e-6  # settled
    return float(rates[1])


@pytest.fixture(scope="module")
def response(on_cycle):
    return identify_steering(P, TORQUE, offset=OFFSET, t_on=4 * T, t_final=16 * T, x0=on_cycle)


def test_short_experiment_recovers_the_steady_turning_rate(response, reference_rate):
    # 12 periods of bias (about two lags) against the 80-period steady state
    assert response.gain == pytest.approx(reference_rate, rel=1e-3)
    assert response.gain_stderr < 1e-3 * response.gain
    assert response.relative_residual < 1e-3
    assert response.turning_rate == pytest.approx(OFFSET * reference_rate, rel=1e-3)


def test_the_sign_of_the_offset_matters(on_cycle, reference_rate):
    r = identify_steering(P, TORQUE, offset=-OFFSET, t_on=4 * T, t_final=16 * T, x0=on_cycle)
    assert r.gain == pytest.approx(reference_rate, rel=1e-3)
    assert r.turning_rate < 0
    # the record of a negative bias read as a positive one: no positive gain explains it
    with pytest.raises(ConvergenceError):
        fit_steering(r.record, TORQUE, offset=OFFSET, t_on=4 * T, fit_from=0.0)


def test_start_from_rest_is_absorbed_by_the_free_response(reference_rate):
    """From rest the heading still drifts when the bias starts; the fitted free response
    of the averaged model separates it (a linear drift would not)."""
    r = identify_steering(P, TORQUE, offset=OFFSET, t_on=10 * T, t_final=24 * T)
    assert r.gain == pytest.approx(reference_rate, rel=1e-2)


def test_closed_form_averaged_model_is_close(reference_rate, response):
    """The averaged model's D (correlation term included) predicts the steady rate within
    3%, and its lag alpha/D the fitted lag within 5%."""
    lc = harmonic_balance(P, TORQUE)
    g_cf = averaged_steering_gain(lc)
    assert g_cf == pytest.approx(reference_rate, rel=3e-2)
    assert P.alpha * g_cf == pytest.approx(response.lag, rel=5e-2)


@pytest.mark.slow  # python-control margins: about 10 s idle, minutes on a loaded machine
def test_steering_design_reuses_integral_gain(response):
    lc = harmonic_balance(P, TORQUE)
    D = 1.0 / averaged_steering_gain(lc)
    # the model override: D and alpha equal to the sleigh's give the sleigh's loop exactly
    L0, _ = averaged_heading_loop(lc, 0.01, samples_per_period=4)
    L1, _ = averaged_heading_loop(lc, 0.01, samples_per_period=4, damping=D, inertia=P.alpha)
    np.testing.assert_allclose(L1.num[0][0], L0.num[0][0], rtol=1e-12)
    np.testing.assert_allclose(L1.den[0][0], L0.den[0][0], rtol=1e-12)
    # half the gain at the same lag: the loop is L / 2, so the phase-margin gain doubles
    b = integral_gain(lc, criterion="phase_margin", phase_margin=45.0, samples_per_period=4)
    half = replace(response, gain=0.5 / D, lag=P.alpha / D)
    c = steering_integral_gain(half, lc, phase_margin=45.0, samples_per_period=4)
    assert c.K_I == pytest.approx(2 * b.K_I, rel=1e-4)
    assert c.damping == pytest.approx(2 * D)
    assert c.phase_margin_deg == pytest.approx(45.0, abs=1e-3)


def test_result_contract(response, tmp_path):
    assert isinstance(response, SteeringResponse)
    with pytest.raises(AttributeError):
        response.gain = 1.0  # frozen
    d = response.to_dict()
    assert d["gain_rad_per_s_per_Nm"] == response.gain
    assert response.damping * response.gain == pytest.approx(1.0)
    out = response.save(tmp_path)
    assert (out / "steering.json").is_file() and (out / "steering.csv").is_file()
    import matplotlib

    matplotlib.use("Agg")
    fig = response.plot()
    assert fig is not None


def test_steering_step_validation():
    with pytest.raises(InvalidParameterError) as exc:
        SteeringStep(A=1.0, Omega=1.0, offset=0.0, t_on=0.0)
    assert exc.value.name == "offset"
    with pytest.raises(InvalidParameterError) as exc:
        SteeringStep(A=1.0, Omega=1.0, offset=0.1, t_on=1.0)  # not a whole period
    assert exc.value.name == "t_on"
    with pytest.raises(InvalidParameterError) as exc:
        SteeringStep(A=1.0, Omega=-1.0, offset=0.1, t_on=0.0)
    assert exc.value.name == "Omega"


def test_identify_steering_validation(response):
    with pytest.raises(InvalidParameterError) as exc:
        identify_steering("sleigh", TORQUE, offset=0.1, t_on=2 * T, t_final=8 * T)
    assert exc.value.name == "plant"
    with pytest.raises(InvalidParameterError) as exc:
        identify_steering(P, (1.0, 1.0), offset=0.1, t_on=2 * T, t_final=8 * T)
    assert exc.value.name == "torque"
    with pytest.raises(InvalidParameterError) as exc:
        identify_steering(P, TORQUE, offset=0.1, t_on=2 * T, t_final=5 * T)
    assert exc.value.name == "t_final"
    with pytest.raises(InvalidParameterError) as exc:
        identify_steering(P, TORQUE, offset=0.1, t_on=2 * T, t_final=8 * T, record="x")
    assert exc.value.name == "record"
    with pytest.raises(InvalidParameterError) as exc:
        fit_steering(response.record, TORQUE, offset=OFFSET, t_on=1 * T, fit_from=0.0)
    assert exc.value.name == "record"  # one period before t_on
    with pytest.raises(InvalidParameterError) as exc:
        fit_steering(response.record, TORQUE, offset=OFFSET, t_on=4 * T, fit_from=5 * T)
    assert exc.value.name == "fit_from"
    with pytest.raises(InvalidParameterError) as exc:
        steering_integral_gain("r", harmonic_balance(P, TORQUE))
    assert exc.value.name == "response"
    other = harmonic_balance(P, CosineTorque(A=1.0, Omega=1.5))
    with pytest.raises(InvalidParameterError) as exc:
        steering_integral_gain(response, other)
    assert exc.value.name == "response.torque.Omega"
    with pytest.raises(InvalidParameterError) as exc:
        averaged_steering_gain(SimpleNamespace(params=None))
    assert exc.value.name == "limit_cycle"


def test_integral_gain_model_overrides_validated():
    lc = harmonic_balance(P, TORQUE)
    with pytest.raises(InvalidParameterError) as exc:
        integral_gain(lc, criterion="phase_margin", damping=-1.0)
    assert exc.value.name == "damping"
    with pytest.raises(InvalidParameterError) as exc:
        integral_gain(lc, criterion="phase_margin", inertia=0.0)
    assert exc.value.name == "inertia"


def test_turn_foil_steering_gain_rejects_other_design_options(response):
    from swimopt.foil.free_swimming import default_swimmer
    from swimopt.pipeline import turn_foil

    sw = default_swimmer(n_panels=24)
    with pytest.raises(InvalidParameterError) as exc:
        turn_foil(
            sw,
            P,
            0.1,
            Omega=1.0,
            t_turn=1.0,
            t_final=2.0,
            gain="steering",
            steering=response,
            tau_max=2.0,
        )
    assert exc.value.name == "design_options"


def test_settings_object_and_shorthand_are_one_experiment(response, on_cycle):
    """SteeringSettings and its fields as keywords: the same identified response."""
    from swimopt.steering import SteeringSettings

    s = SteeringSettings(offset=OFFSET, t_on=4 * T, t_final=16 * T)
    again = identify_steering(P, TORQUE, s, x0=on_cycle)
    assert again.gain == response.gain and again.lag == response.lag
    with pytest.raises(InvalidParameterError) as exc:
        SteeringSettings(offset=0.0, t_on=0.0, t_final=1.0)
    assert exc.value.name == "offset"
    with pytest.raises(InvalidParameterError) as exc:
        SteeringSettings(offset=0.1, t_on=2.0, t_final=9.0, fit_from=3.0)
    assert exc.value.name == "fit_from"
    with pytest.raises(TypeError, match="offset"):  # no default: the experiment must be given
        identify_steering(P, TORQUE, t_on=4 * T, t_final=16 * T)


def test_the_foil_run_checkpoints_through_the_store(monkeypatch):
    """identify_steering hands its store (and the interval) to the foil's run and opens no
    file itself; checkpoint_dir is the deprecated spelling of a DirectoryStore there."""
    import swimopt.steering as steering
    from swimopt._checkpoint import DirectoryStore, MemoryStore
    from swimopt.foil.free_swimming import FreeSwimmer

    seen = {}

    class Stop(Exception):
        pass

    def fake_simulate_free(plant, step, t_final, **options):
        seen.update(options, t_final=t_final, offset=step.offset)
        raise Stop

    monkeypatch.setattr(steering, "simulate_free", fake_simulate_free)
    foil = object.__new__(FreeSwimmer)  # never simulated: the run is the fake's
    store = DirectoryStore("/nonexistent/steering")
    args = dict(offset=0.5, t_on=4 * T, t_final=10 * T, checkpoint_every=30.0)
    with pytest.raises(Stop):
        identify_steering(foil, TORQUE, **args, store=store, resume=True)
    assert seen["checkpoint_every"] == 30.0 and seen["resume"] is True
    assert seen["t_final"] == 10 * T and seen["offset"] == 0.5
    assert seen["store"] is store and "checkpoint_dir" not in seen
    seen.clear()
    with pytest.raises(Stop), pytest.deprecated_call(match="checkpoint_dir"):
        identify_steering(foil, TORQUE, **args, checkpoint_dir="/nonexistent/old")
    assert str(seen["store"].root) == "/nonexistent/old"
    seen.clear()
    memory = MemoryStore()  # any store will do: the foil's run reads and writes through it
    with pytest.raises(Stop):
        identify_steering(foil, TORQUE, **args, store=memory)
    assert seen["store"] is memory
    with pytest.raises(InvalidParameterError) as exc:  # a sleigh has no run to checkpoint
        identify_steering(P, TORQUE, offset=0.1, t_on=4 * T, t_final=10 * T, store=store)
    assert exc.value.name == "store"


def test_the_sleigh_variant_of_an_experiment_keeps_its_window():
    """SteeringSettings.for_sleigh: the same offset and window with the foil-only settings at
    the sleigh's values (so identify_steering accepts it for a sleigh), no slow mode."""
    from swimopt.steering import _FOIL_ONLY, SteeringSettings

    foil = SteeringSettings(
        offset=0.5, t_on=4 * T, t_final=10 * T, slow_mode=True, steps_per_period=16
    )
    sleigh = foil.for_sleigh()
    assert (sleigh.offset, sleigh.t_on, sleigh.t_final) == (0.5, 4 * T, 10 * T)
    assert not sleigh.slow_mode
    assert {k: getattr(sleigh, k) for k in _FOIL_ONLY} == _FOIL_ONLY
    direct = identify_steering(P, TORQUE, offset=0.5, t_on=4 * T, t_final=10 * T)
    assert identify_steering(P, TORQUE, sleigh).gain == direct.gain
