"""The gait method on the settings pattern (issue 20): GaitSettings validated once, the
keyword shorthand, the renamed v_ref with its deprecated alias, the runner's tables; and the
disk cache of built NLPs (issue 22): a cached and an uncached solve reach the same optimum,
a corrupt or foreign entry is rebuilt; the accuracy check's replay against scipy's DOP853."""

from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path

import numpy as np
import pytest

import swimopt.optimal._nlp as nlp
import swimopt.optimal._transcription as tx
import swimopt.optimal.optimize as opt
from swimopt.app.kinds import runner_for
from swimopt.app.problems import load_problem
from swimopt.errors import InvalidParameterError
from swimopt.optimal import (
    FoilCheckSettings,
    GaitSettings,
    TradeoffSettings,
    optimize_gait,
    simulate_gait,
)
from swimopt.sleigh import SleighParams, Slip

FIG2 = SleighParams(m=1, b=1, c=0.5, I=1)
AFFINE = Slip(A_y=0.03, B_y=0.03)
ROOT = Path(__file__).parents[2]
#: a small, cheap problem: min torque rms at 0.15 on 8 intervals, one start
SMALL = GaitSettings(
    tau_max=1.0, objective="min_torque_rms", v_ref=0.15, intervals=8, compare=False, starts=1
)


# ----------------------------------------------------------------------- settings
@pytest.mark.parametrize(
    ("kw", "name"),
    [
        ({"tau_max": 0.0}, "tau_max"),
        ({"objective": "fastest"}, "objective"),
        ({"harmonics": 31}, "harmonics"),
        ({"objective": "min_torque_rms"}, "v_ref"),
        ({"v_ref": 0.2}, "v_ref"),  # max speed takes no target
        ({"rotor_speed_max": 1.0}, "rotor_speed_max"),
        ({"stability_margin": 1.0}, "stability_margin"),
        ({"negative_power": "ignored"}, "negative_power"),
        ({"intervals": 7}, "intervals"),
        ({"degree": 8}, "degree"),
        ({"scheme": "gauss"}, "scheme"),
        ({"starts": "many"}, "starts"),
        ({"starts": 65}, "starts"),
        ({"accuracy": "loose"}, "accuracy"),
        ({"max_error": -1.0}, "max_error"),
        ({"free_period": 1}, "free_period"),
    ],
)
def test_gait_settings_name_the_bad_field(kw, name):
    with pytest.raises(InvalidParameterError, match=name):
        GaitSettings(**({"tau_max": 1.0} | kw))


def test_tau_max_is_required_and_settings_are_frozen():
    with pytest.raises(TypeError, match="tau_max"):
        GaitSettings()  # type: ignore[call-arg]
    s = GaitSettings(tau_max=2)
    assert s.tau_max == 2.0 and isinstance(s.tau_max, float) and s.n_starts is None
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.tau_max = 1.0  # type: ignore[misc]


def test_turn_rate_is_checked_against_omega():
    with pytest.raises(InvalidParameterError, match="turn_rate"):
        optimize_gait(FIG2, 1.0, dataclasses.replace(SMALL, turn_rate=0.6))


def test_unknown_keyword_is_a_type_error_naming_the_fields():
    with pytest.raises(TypeError, match="tau_max"):
        optimize_gait(FIG2, 1.0, tau_max=1.0, tau_limit=2.0)


@pytest.fixture(scope="module")
def small():
    return optimize_gait(FIG2, 1.0, SMALL)


def test_shorthand_settings_object_and_deprecated_alias_are_one_call(small):
    fields = {f.name: getattr(SMALL, f.name) for f in dataclasses.fields(SMALL)}
    by_keywords = optimize_gait(FIG2, Omega=1.0, **fields)
    assert by_keywords.settings == small.settings == SMALL
    np.testing.assert_array_equal(by_keywords.controls, small.controls)
    old = dict(fields)
    old["v_target"] = old.pop("v_ref")
    with pytest.warns(DeprecationWarning, match="v_ref"):
        renamed = optimize_gait(FIG2, 1.0, **old)
    np.testing.assert_array_equal(renamed.controls, small.controls)
    with pytest.warns(DeprecationWarning, match="v_ref"):
        assert small.v_target == small.v_ref == 0.15
    with pytest.warns(DeprecationWarning), pytest.raises(InvalidParameterError, match="v_target"):
        optimize_gait(FIG2, 1.0, SMALL, v_target=0.1, v_ref=0.1)


def test_the_gait_reads_its_settings(small):
    g = small
    assert (g.objective, g.control, g.intervals, g.degree) == ("min_torque_rms", "piecewise", 8, 4)
    assert g.harmonics == 0 and g.tau_max == 1.0 and g.stability_margin is None
    # the mean speed reached is the target (the replay by scipy's DOP853: independent)
    assert simulate_gait(g, periods=3).mean_speed == pytest.approx(0.15, rel=1e-3)


# ----------------------------------------------------------------------- the runner
def test_runner_settings_are_the_library_settings():
    gait = load_problem(ROOT / "problems" / "gait_max_speed.toml")
    cot = load_problem(ROOT / "problems" / "gait_cost_of_transport.toml")
    runner = runner_for("gait")
    assert runner.Settings is GaitSettings and isinstance(gait.settings, GaitSettings)
    assert gait.settings == GaitSettings(tau_max=1.0)  # the file's values are the defaults
    assert cot.settings == GaitSettings(tau_max=1.0, objective="min_cost_of_transport", v_ref=0.2)
    assert gait.tables == {"tradeoff": None, "foil_check": FoilCheckSettings(A=8.1, periods=16)}
    curves = cot.tables["tradeoff"]
    assert curves == TradeoffSettings(
        tau_max_values=(1.0, 0.6), v_targets=(0.05, 0.1, 0.15, 0.2, 0.25, 0.3)
    )
    quick = runner.quick_tables(cot.tables)["tradeoff"]
    assert quick.tau_max_values == (1.0,) and quick.v_targets == (0.05, 0.1, 0.15)
    assert runner.quick_tables(gait.tables)["foil_check"].periods == 14
    assert runner.quick(gait.settings) == gait.settings


@pytest.mark.parametrize(
    ("kw", "name"),
    [
        ({"tau_max_values": ()}, "tau_max_values"),
        ({"tau_max_values": (-1.0,)}, "tau_max_values"),
        ({"v_targets": (0.2, 0.1)}, "v_targets"),
        ({"v_targets": ""}, "v_targets"),
        ({"control": "spline"}, "control"),
        ({"intervals": 2}, "intervals"),
    ],
)
def test_tradeoff_settings_name_the_bad_field(kw, name):
    with pytest.raises(InvalidParameterError, match=name):
        TradeoffSettings(**({"tau_max_values": (1.0,), "v_targets": (0.1,)} | kw))


# ----------------------------------------------------------------------- the disk cache
def _solve(tr, pb):
    start = opt._cosine_guess(pb, 0.5)
    lbx, ubx = opt._bounds(pb, tr)
    bounds = {"lbx": lbx, "ubx": ubx, "lbg": tr.lbg, "ubg": tr.ubg}
    return nlp._solve(
        tr.solver, what="test", hint="", x0=opt._initial(pb, tr, start), p=pb.p(), **bounds
    )


def test_a_cached_nlp_reaches_the_same_optimum_and_a_bad_entry_is_rebuilt(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    pb = opt._problem(FIG2, 1.0, dataclasses.replace(SMALL, degree=2), AFFINE)
    S = pb.structure()
    build = tx.transcribe.__wrapped__  # the process's lru cache left out
    monkeypatch.setattr(nlp, "NLP_CACHE", False)
    x_ref, st_ref = _solve(build(S), pb)
    assert not (tmp_path / "swimopt").exists()
    monkeypatch.setattr(nlp, "NLP_CACHE", True)
    built = []
    real = tx._built
    monkeypatch.setattr(tx, "_built", lambda S: built.append(S) or real(S))
    build(S)  # built and stored
    (entry,) = (tmp_path / "swimopt" / "nlp").glob("gait_*.json")
    x, st = _solve(build(S), pb)  # loaded
    assert len(built) == 1
    # the same optimum to the solver's tolerance (1e-10): measured bit for bit
    assert st["objective"] == pytest.approx(st_ref["objective"], rel=1e-10, abs=1e-12)
    np.testing.assert_allclose(x, x_ref, rtol=1e-8, atol=1e-10)
    text = entry.read_text()
    for bad in (text[: len(text) // 2], "garbage", text.replace('"key": "', '"key": "x', 1)):
        entry.write_text(bad)  # truncated, corrupt, foreign (another key)
        x, st = _solve(build(S), pb)
        assert st["objective"] == pytest.approx(st_ref["objective"], rel=1e-10, abs=1e-12)
        assert entry.read_text() == text  # rebuilt and rewritten
    assert len(built) == 4


def test_a_body_changed_under_its_checksum_is_not_loaded(tmp_path, monkeypatch):
    """A flipped byte in the serialized NLP is caught by the checksum before CasADi reads it."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    x = nlp.cached_functions("t", "k", lambda: {"lbg": tx.ca.DM([1.0, 2.0])})
    (entry,) = (tmp_path / "swimopt" / "nlp").glob("t_*.json")
    head, body = entry.read_text().split("\n", 1)
    entry.write_text(head + "\n" + body.replace("1", "3", 1))
    assert nlp._read_entry(entry, "anything") is None
    again = nlp.cached_functions("t", "k", lambda: {"lbg": tx.ca.DM([1.0, 2.0])})
    np.testing.assert_array_equal(np.asarray(again["lbg"]), np.asarray(x["lbg"]))


def test_the_cache_keeps_its_size_by_removing_the_least_recently_used(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    entry = lambda name: nlp.cached_functions(name, "k", lambda: {"v": tx.ca.DM.ones(2000)})  # noqa: E731
    entry("a")
    folder = tmp_path / "swimopt" / "nlp"
    (a,) = folder.glob("a_*.json")
    size = a.stat().st_size
    monkeypatch.setattr(nlp, "NLP_CACHE_MAX_BYTES", int(2.5 * size))  # room for two entries
    for name, when in (("a", 1_000), ("b", 2_000)):
        entry(name)
        (f,) = folder.glob(f"{name}_*.json")
        os.utime(f, (when, when))
    entry("a")  # read: now the most recently used
    entry("c")  # written: b, the least recently used, goes
    assert sorted(f.name[0] for f in folder.glob("*.json")) == ["a", "c"]
    monkeypatch.setattr(nlp, "NLP_CACHE_MAX_BYTES", 0)
    entry("d")  # a cap below one entry keeps the entry just written
    assert [f.name[0] for f in folder.glob("*.json")] == ["d"]


# ----------------------------------------------------------------------- the check's replay
@pytest.mark.parametrize("control", ["piecewise", "fourier"])
def test_the_check_replay_is_scipys_replay(control):
    """CVODES (the accuracy check) against scipy's DOP853 (:func:`simulate_gait`) on the
    same waveform and start: the mean speed over a period and the end state agree to 1e-11."""
    g = optimize_gait(FIG2, 1.0, SMALL, slip=AFFINE, control=control, harmonics=3)
    v, end = opt._check_replay(g, g.initial_state())
    ref = simulate_gait(g, periods=1, rtol=1e-13, atol=1e-15)
    assert v == pytest.approx(ref.mean_speed, rel=1e-11)
    np.testing.assert_allclose(end, ref.final_state, rtol=1e-10, atol=1e-11)
    assert g.stats["accuracy"] < 1e-5 and math.isfinite(g.stats["replay_mean_speed"])
