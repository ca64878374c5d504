"""The Monte Carlo of the Fig. 3 turn with the real-time MPC and the sleigh EKF
(``turn_robustness(mpc="rti")``, kind ``monte_carlo_turn`` with ``mpc = "rti"``).

References, independent of the controller: the turn's own targets (90 deg, v_ref = 0.2),
and the committed 1,000-sleigh NMPC Monte Carlo (docs/results/monte_carlo_turn_1000/, a
full NMPC run without an estimator): on the slow-corner sleigh it misses the target speed by
more than 10%, the offset the estimator removes."""

import math
from pathlib import Path

import pytest

from swimopt.app.runners import monte_carlo_turn as runner
from swimopt.app.sweeps import load_sweep
from swimopt.controllers import HeadingSchedule
from swimopt.controllers.mpc import SAFETY_BOUND
from swimopt.controllers.robustness import MPC_METHODS, turn_robustness
from swimopt.errors import InvalidParameterError
from swimopt.sleigh import SleighParams, Slip

ROOT = Path(__file__).resolve().parents[2]
NOMINAL = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
SLIP = Slip(A_y=0.03, B_y=0.03)
FIG3 = HeadingSchedule.from_degrees([(0.0, 0.0), (100.0, 90.0)])
#: sleigh 5 of the seed-0 draw: m = 0.811, b = 0.850, the slow corner of the NMPC run
CORNER = 5


def _rti(sleigh_range, **kw):
    return turn_robustness(
        NOMINAL,
        0.2,
        Omega=1.0,
        schedule=FIG3,
        t_final=350.0,
        slip=SLIP,
        n=1000,
        n_mpc=1000,
        controllers=("mpc",),
        sleigh_range=sleigh_range,
        mpc="rti",
        **kw,
    )


def test_rti_with_the_ekf_removes_the_nmpc_offset_on_the_slow_corner_sleigh():
    import xarray as xr

    with xr.open_dataset(ROOT / "docs/results/monte_carlo_turn_1000/monte_carlo.nc") as ds:
        nmpc_speed = float(ds["mpc_speed_error"].values[CORNER])
        assert ds["b"].values[CORNER] == pytest.approx(0.850, abs=1e-3)  # the same draw
    assert abs(nmpc_speed) > 0.10  # the reference: the full NMPC, no estimator, is off

    r = _rti((CORNER, CORNER + 1))
    m = r.metrics["mpc"]
    assert r.samples[0, 1] == pytest.approx(0.850, abs=1e-3)
    # the targets for the whole draw, here on its worst corner
    assert abs(m["heading_error_deg"][0]) <= 0.05
    assert abs(m["speed_error"][0]) <= 0.01
    assert m["settling_time"][0] <= 30.0
    assert r.settings["mpc"]["method"] == "rti"
    assert r.settings["mpc"]["estimator"]["kind"] == "SleighEKF"
    # the torque bound of the NMPC Monte Carlo (no tau_max: the safety bound 5 A)
    assert r.stats["mpc_peak_abs_tau"] <= SAFETY_BOUND * r.settings["mpc"]["A"] + 1e-12
    assert math.isfinite(r.stats["mpc_cpu_s"]) and r.stats["mpc_cpu_s"] > 0


def test_mpc_method_is_validated():
    assert MPC_METHODS == ("nmpc", "rti")
    with pytest.raises(InvalidParameterError) as info:
        turn_robustness(NOMINAL, 0.2, Omega=1.0, schedule=FIG3, t_final=350.0, n=2, mpc="acados")
    assert info.value.name == "mpc"
    with pytest.raises(InvalidParameterError) as info:
        runner.Settings(mpc="RTI")
    assert info.value.name == "mpc"


def test_the_shipped_rti_sweep_is_the_nmpc_sweeps_draw():
    rti = load_sweep(ROOT / "problems/monte_carlo_turn_rti_sweep.toml")
    nmpc = load_sweep(ROOT / "problems/monte_carlo_turn_sweep.toml")
    assert len(rti.problems) == 50
    assert sorted(p.settings.chunk for p in rti.problems) == list(range(50))
    for a, b in zip(rti.problems, nmpc.problems, strict=True):
        sa, sb = a.settings, b.settings
        assert sa.mpc == "rti" and sb.mpc == "nmpc"
        assert sa.controllers == ("mpc",)  # the integral law's runs are the NMPC sweep's
        assert a.sleigh == b.sleigh and a.slip == b.slip and a.forcing == b.forcing
        keys = ("n", "n_mpc", "spread", "seed", "chunk", "chunk_size", "schedule", "v_ref")
        for key in (*keys, "t_final", "mpc_options"):
            assert getattr(sa, key) == getattr(sb, key), key
    assert rti.problems[0].settings.n == 1000 and rti.problems[0].settings.n_mpc == 1000
    quick = load_sweep(ROOT / "problems/monte_carlo_turn_rti_sweep.toml", quick=True)
    assert [p.settings.mpc for p in quick.problems] == ["rti"]
