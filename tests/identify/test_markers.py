"""Markers -> body velocities (eq. (21)) against closed forms and a simulated sleigh."""

import math

import numpy as np
import pytest

from swimopt.errors import InvalidParameterError
from swimopt.identify import (
    MarkerDataError,
    MarkerTrack,
    body_velocities_from_markers,
    load_marker_csv,
    synthetic_marker_track,
)
from swimopt.sleigh import CosineTorque, SleighParams, simulate


def _analytic(t):
    """A body with closed-form pose and body velocities (independent of the code)."""
    W = 2 * math.pi
    theta = 3.0 + 0.4 * np.sin(W * t) + 0.5 * t  # crosses +-pi: tests the unwrapping
    u_x = 0.3 + 0.05 * np.cos(2 * W * t)  # body-frame longitudinal velocity
    v_y = 0.02 * np.sin(W * t)
    omega = 0.4 * W * np.cos(W * t) + 0.5
    # world velocity = R(theta) (u_x, v_y); integrate the position spectrally-accurately
    dense = np.linspace(t[0], t[-1], 40 * t.size)
    th_d = 3.0 + 0.4 * np.sin(W * dense) + 0.5 * dense
    ux_d = 0.3 + 0.05 * np.cos(2 * W * dense)
    vy_d = 0.02 * np.sin(W * dense)
    Vx = ux_d * np.cos(th_d) - vy_d * np.sin(th_d)
    Vy = ux_d * np.sin(th_d) + vy_d * np.cos(th_d)
    from scipy.integrate import cumulative_simpson

    X = np.interp(t, dense, cumulative_simpson(Vx, x=dense, initial=0.0))
    Y = np.interp(t, dense, cumulative_simpson(Vy, x=dense, initial=0.0))
    return theta, X, Y, u_x, v_y, omega


def test_closed_form_motion():
    t = np.arange(0, 6, 1 / 60)
    theta, X, Y, u_x, v_y, omega = _analytic(t)
    track = synthetic_marker_track(t, X, Y, theta, separation=0.18)
    np.testing.assert_allclose(track.separation, 0.18, rtol=1e-12)
    bv = body_velocities_from_markers(track, window_time=1 / 8)
    inner = slice(20, -20)
    assert np.max(np.abs(bv.omega - omega)[inner]) < 2e-3 * np.max(np.abs(omega))
    assert np.max(np.abs(bv.u_x - u_x)[inner]) < 2e-3 * 0.35
    assert np.max(np.abs(bv.v_y - v_y)[inner]) < 2e-3 * 0.35
    assert np.max(np.abs(bv.theta - theta)) < 1e-4  # unwrapped: no 2 pi jumps


def test_simulated_sleigh_and_csv_round_trip(tmp_path):
    P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
    tq = CosineTorque(A=1.0, Omega=2 * math.pi)
    tr = simulate(P, tq, 10.0, points_per_period=60)  # 60 frames per second
    track = synthetic_marker_track(tr.t, tr.x, tr.y, tr.theta, separation=0.5)
    path = track.save_csv(tmp_path / "track.csv")
    loaded = load_marker_csv(path)
    np.testing.assert_allclose(loaded.front, track.front, rtol=1e-8, atol=1e-9)
    bv = body_velocities_from_markers(loaded, window=7)
    inner = slice(10, -10)
    scale_u, scale_w = np.max(np.abs(tr.u_x)), np.max(np.abs(tr.omega))
    assert np.max(np.abs(bv.u_x - tr.u_x)[inner]) < 5e-3 * scale_u
    assert np.max(np.abs(bv.omega - tr.omega)[inner]) < 5e-3 * scale_w
    # the transverse velocity of the centre of mass is u_y + b omega, eq. (9)-(10)
    assert np.max(np.abs(bv.v_y - P.b * tr.omega)[inner]) < 5e-3 * scale_w * P.b


def test_jittered_timestamps_are_resampled():
    rng = np.random.default_rng(3)
    t = np.arange(0, 6, 1 / 60)
    tj = np.round(t + rng.uniform(-2e-3, 2e-3, t.size), 3)  # millisecond timestamps
    theta, X, Y, _, _, _ = _analytic(tj)
    bv = body_velocities_from_markers(
        synthetic_marker_track(tj, X, Y, theta, separation=0.18), window_time=1 / 8
    )
    assert bv.stats["resampled"]
    *_, om_u = _analytic(bv.t)
    inner = slice(20, -20)
    assert np.max(np.abs(bv.omega - om_u)[inner]) < 2e-2 * np.max(np.abs(om_u))


def _write(tmp_path, text, name="m.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _rows(n=40, dt=1 / 60):
    return "\n".join(f"{k * dt:.6f},{0.1 + 0.01 * k},0,{0.01 * k},0" for k in range(n))


def test_header_in_any_order_and_comments(tmp_path):
    text = "# tracked\nrear_x,rear_y,time,front_x,front_y\n" + "\n".join(
        f"{0.01 * k},0,{k / 60:.6f},{0.1 + 0.01 * k},0" for k in range(30)
    )
    tr = load_marker_csv(_write(tmp_path, text))
    assert tr.t.size == 30 and tr.front[0, 0] == pytest.approx(0.1)
    assert tr.heading[0] == pytest.approx(0.0)


@pytest.mark.parametrize(
    ("text", "problem", "name"),
    [
        ("time,front_x,front_y,rear_x,rear_y\n0,1,0,0,0\n0.1,,0,0,0\n", "nan", "front_x"),
        ("0,1,0,0,0\n0.1,nan,0,0,0\n", "nan", "front_x"),
        ("0,1,0,0,0\n0.1,1,abc,0,0\n", "format", "front_y"),
        ("0,1,0,0,0\n0.1,1,0\n", "format", "path"),
        ("t,fx,fy,rx\n0,1,0,0\n", "format", "rear_y"),
        ("0,1,0,0,0\n0.2,1,0,0,0\n0.1,1,0,0,0\n", "non_monotonic", "t"),
        ("0,1,0,0,0\n0.1,0,0,0,0\n", "coincident_markers", "front"),
        ("", "too_few_samples", "path"),
    ],
)
def test_csv_errors_are_named(tmp_path, text, problem, name):
    with pytest.raises(MarkerDataError) as err:
        load_marker_csv(_write(tmp_path, text))
    assert err.value.problem == problem and err.value.name == name


def test_missing_file(tmp_path):
    with pytest.raises(MarkerDataError) as err:
        load_marker_csv(tmp_path / "none.csv")
    assert err.value.name == "path"


def test_gap_and_too_few_samples(tmp_path):
    lines = _rows(60).splitlines()
    del lines[20:25]  # five dropped frames
    track = load_marker_csv(_write(tmp_path, "\n".join(lines)))
    with pytest.raises(MarkerDataError, match="gap") as err:
        body_velocities_from_markers(track)
    assert err.value.problem == "gap"
    short = load_marker_csv(_write(tmp_path, _rows(8), "short.csv"))
    with pytest.raises(MarkerDataError) as err:
        body_velocities_from_markers(short)
    assert err.value.problem == "too_few_samples"


def test_array_validation_and_settings():
    t = np.arange(30) / 60
    front = np.column_stack([0.1 + t, 0 * t])
    rear = np.column_stack([t, 0 * t])
    with pytest.raises(MarkerDataError) as err:
        MarkerTrack(t=t, front=front[:-1], rear=rear)
    assert err.value.name == "front"
    bad = front.copy()
    bad[3, 1] = np.nan
    with pytest.raises(MarkerDataError) as err:
        MarkerTrack(t=t, front=bad, rear=rear)
    assert err.value.problem == "nan"
    track = MarkerTrack(t=t, front=front, rear=rear)
    for kwargs, name in (
        ({"window": 8}, "window"),
        ({"polyorder": 1}, "polyorder"),
        ({"window": 3}, "window"),
        ({"window_time": -1.0}, "window_time"),
    ):
        with pytest.raises(InvalidParameterError) as err:
            body_velocities_from_markers(track, **kwargs)
        assert err.value.name == name
    with pytest.raises(InvalidParameterError):
        body_velocities_from_markers("track.csv")
