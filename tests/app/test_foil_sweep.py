"""The foil sweep: its problem files, one point against a direct identification, the report."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from swimopt.app.runners.foil_identify import sweep_report
from swimopt.app.sweeps import load_sweep, run_sweep, sweep_spec
from swimopt.errors import ProblemFileError
from swimopt.foil import joukowski_foil
from swimopt.foil.free_swimming import FreeSwimmer
from swimopt.pipeline import identify_foil
from swimopt.torque import CosineTorque

PROBLEMS_DIR = Path(__file__).resolve().parents[2] / "problems"


def test_foil_sweep_problem_files():
    quick = load_sweep(PROBLEMS_DIR / "foil_sweep.toml", quick=True)
    full = load_sweep(PROBLEMS_DIR / "foil_sweep.toml")
    assert quick.shape == (3, 3) and full.shape[0] >= 8 and full.shape[1] >= 8
    assert quick.quick and not full.quick
    f = [p.forcing.Omega / (2 * math.pi) for p in quick.problems[:3]]
    np.testing.assert_allclose(f, [0.75, 1.0, 1.25], rtol=1e-14)
    assert [p.forcing.A for p in quick.problems[::3]] == [6.0, 8.1, 10.0]
    # everything but the forcing is the base problem's
    assert {p.settings for p in full.problems} == {full.base.settings}
    with pytest.raises(ProblemFileError, match="quick_periods"):
        sweep_spec(full.base, {"foil_identify.quick_periods": [3]})


@pytest.mark.slow
def test_foil_sweep_point_is_the_direct_identification(tmp_path):
    """A 2-point sweep on one local worker against identify_foil on a swimmer built by hand."""
    # the quick transform of kind foil_identify: at most 8 periods, 2 fitted, 32 panels
    grid = {"forcing.A": [8.1, 10.0], "foil_identify.periods": [6]}
    spec = sweep_spec(PROBLEMS_DIR / "foil_identify.toml", grid, quick=True)
    ds = run_sweep(spec, tmp_path / "s", n_workers=1, progress=False).dataset.squeeze()
    foil = joukowski_foil(epsilon=0.445, n_panels=32, chord=0.36)
    sw = FreeSwimmer(foil=foil, density=1000.0, mass=1000.0 * foil.area, drag_linear=20.0,
                     core_radius=0.05 * 0.36)  # fmt: skip
    for A in grid["forcing.A"]:
        ref = identify_foil(
            sw, CosineTorque(A=A, Omega=2 * math.pi), periods=6, fit_periods=2, steps_per_period=32
        )
        got = ds.sel(forcing_A=A)
        assert got["status"].item() == "ok"
        np.testing.assert_allclose(got["foil_mean_speed_bl_per_s"].item(),
                                   ref.foil_mean_speed / 0.36, rtol=1e-10)  # fmt: skip
        np.testing.assert_allclose(got["speed_error"].item(), ref.speed_error, rtol=1e-8)
        for k in ("m", "b", "c", "alpha"):
            np.testing.assert_allclose(got[k].item(), getattr(ref.fit, k), rtol=1e-8, err_msg=k)


def test_sweep_report_maps_and_ranges(tmp_path):
    A, Om = [6.0, 8.0], [2 * math.pi, 3 * math.pi]
    shape = (2, 2)
    speed = np.array([[0.2, 0.3], [0.25, np.nan]])
    status = np.array([["ok", "ok"], ["ok", "failed"]], dtype=object)
    data = {name: (("forcing_A", "forcing_Omega"), np.full(shape, 1.0))
            for name in ("speed_error", "orbit_mismatch", "m", "b", "c", "alpha",
                         "slip_amplitude")}  # fmt: skip
    data["speed_error"] = (("forcing_A", "forcing_Omega"), np.array([[0.01, -0.02], [0.0, 1]]))
    data["foil_mean_speed_bl_per_s"] = (("forcing_A", "forcing_Omega"), speed)
    data["status"] = (("forcing_A", "forcing_Omega"), status)
    data["error"] = (("forcing_A", "forcing_Omega"),
                     np.array([["", ""], ["", "ConvergenceError: x"]], dtype=object))  # fmt: skip
    harm = np.ones((2, 2, 7))
    data["u_x_harmonics_bl_per_s"] = (("forcing_A", "forcing_Omega", "harmonic"), harm)
    data["omega_harmonics"] = (("forcing_A", "forcing_Omega", "harmonic"), harm)
    ds = xr.Dataset(data, coords={"forcing_A": A, "forcing_Omega": Om})
    figures, md = sweep_report(ds, tmp_path)
    assert figures["foil_sweep_maps"].is_file()
    assert "3 points identified, 1 failed" in md
    assert "Foil mean speed 0.2 to 0.3 BL/s" in md
    assert "speed error -2 to 1 %" in md  # the failed point's value is not counted
    assert "ConvergenceError: x" in md
