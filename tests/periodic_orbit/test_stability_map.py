"""Stability maps: closed forms over the grid, a point against scipy, the flags on
synthetic multipliers, netCDF output, resuming from a checkpoint, and bad input."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr
from periodic_references import scipy_monodromy

import swimopt.periodic.stability_map as smod
from swimopt._checkpoint import DirectoryStore, MemoryStore, read_arrays
from swimopt.errors import InvalidParameterError
from swimopt.periodic.stability_map import (
    StabilityMap,
    StabilityMapSettings,
    bifurcation_flags,
    stability_map,
)
from swimopt.sleigh import CosineTorque, Slip

A_VALUES = np.array([0.2, 1.0, 2.5, 4.0])
OMEGA_VALUES = np.array([0.4, 1.0, 2.5])


@pytest.fixture(scope="module")
def small_map(fig2):
    return stability_map(fig2, A_VALUES, OMEGA_VALUES, progress=False)


def test_map_against_closed_form_and_scipy(fig2, small_map):
    ds = small_map.dataset
    assert small_map.n_converged == A_VALUES.size * OMEGA_VALUES.size
    mu = (ds.mu_real + 1j * ds.mu_imag).isel(slip_scale=0).values
    T = 2 * np.pi / OMEGA_VALUES[:, None]
    u_c = ds.u_c.isel(slip_scale=0).values
    liouville = np.exp(-T * (fig2.c / fig2.m + fig2.mb * u_c / fig2.alpha))
    assert np.allclose(np.prod(mu, axis=-1).real, liouville, rtol=1e-7, atol=1e-14)
    # one point against a scipy integration of the variational equations
    j, i = 1, 2
    x0 = [ds.mesh_u_x.values[0, j, i, 0], ds.mesh_omega.values[0, j, i, 0]]
    _, M = scipy_monodromy(fig2, CosineTorque(A=A_VALUES[i], Omega=OMEGA_VALUES[j]), None, x0)
    ref = np.sort(np.abs(np.linalg.eigvals(M)))[::-1]
    assert np.allclose(np.abs(mu[j, i]), ref, atol=1e-6)
    # the stable orbits of the sleigh in this range: no flags
    assert ds.stable.all() and not ds.fold.any() and not ds.period_doubling.any()
    # one-term HB is an approximation; it is worst at low frequency and large amplitude
    hb = ds.hb_error.isel(slip_scale=0).values
    assert np.all(hb > 0) and hb[0, -1] > hb[-1, 0]
    s = small_map.summary()
    assert s["unstable_points"] == 0 and s["points"] == 12
    assert small_map.plot().axes and small_map.plot(variable="hb_error").axes


def test_slip_axis(fig2):
    m = stability_map(
        fig2, [1.0], [1.0], slip=Slip(A_y=0.03, B_y=0.03), slip_scales=[0.0, 1.0], progress=False
    )
    u_c = m.dataset.u_c.values[:, 0, 0]
    assert abs(u_c[0] - 0.2532158) < 1e-7 and abs(u_c[1] - 0.2543917) < 1e-7


def test_flags_on_synthetic_multipliers():
    ok = np.ones((1, 1, 4), bool)
    fold = np.array([[[[0.5, 0.1], [0.9, 0.1], [1.2, 0.1], [1.3, 0.1]]]], complex)
    flags = bifurcation_flags(fold, ok)
    assert flags["fold"][0, 0].tolist() == [False, False, True, False]
    assert not flags["period_doubling"].any() and not flags["torus"].any()
    pd = -fold[..., ::-1, :]  # -1.3, -1.2, -0.9, -0.5: leaving the circle backwards in A
    flags = bifurcation_flags(pd, ok)
    assert flags["period_doubling"][0, 0].tolist() == [False, True, False, False]
    z = np.array([0.8, 0.95, 1.05, 1.1])[:, None] * np.exp(1j * np.array([[0.5, -0.5]]))
    flags = bifurcation_flags(z[None, None], ok)
    assert flags["torus"][0, 0].tolist() == [False, False, True, False]
    # a point that did not converge never makes a crossing
    ok[0, 0, 2] = False
    assert not bifurcation_flags(fold, ok)["fold"].any()


def test_save_netcdf(small_map, tmp_path):
    small_map.save(tmp_path)
    ds = xr.open_dataset(tmp_path / "stability_map.nc")
    assert set(ds.dims) >= {"A", "Omega", "slip_scale", "multiplier", "mesh"}
    assert np.allclose(ds.spectral_radius.values, small_map.dataset.spectral_radius.values)
    ds.close()
    assert (tmp_path / "stability_map.json").exists()


@pytest.mark.parametrize("kind", ["memory", "directory"])
def test_resume_after_interruption(fig2, small_map, tmp_path, monkeypatch, kind):
    store = MemoryStore() if kind == "memory" else DirectoryStore(tmp_path / "checkpoints")
    calls = {"n": 0}
    original = smod._solve_point

    def interrupted(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 2 * A_VALUES.size + 1:  # in the third row
            raise KeyboardInterrupt
        return original(*args, **kwargs)

    monkeypatch.setattr(smod, "_solve_point", interrupted)
    with pytest.raises(KeyboardInterrupt):
        stability_map(fig2, A_VALUES, OMEGA_VALUES, progress=False, store=store)
    saved = read_arrays(store, smod.CHECKPOINT_KEY)
    assert saved is not None and saved["row_done"].tolist() == [[True, True, False]]
    if kind == "directory":  # the store's only file: the map opened none of its own
        assert [f.name for f in tmp_path.rglob("*") if f.is_file()] == [smod.CHECKPOINT_KEY]
    calls["n"] = -1000  # no more interruptions; count the points solved on resume
    resumed = stability_map(fig2, A_VALUES, OMEGA_VALUES, progress=False, store=store)
    assert calls["n"] == -1000 + A_VALUES.size  # only the unfinished row
    assert isinstance(resumed, StabilityMap)
    assert np.allclose(
        resumed.dataset.spectral_radius.values, small_map.dataset.spectral_radius.values, rtol=1e-9
    )
    with pytest.raises(InvalidParameterError, match="same map") as err:
        stability_map(fig2, A_VALUES, OMEGA_VALUES[:2], progress=False, store=store)
    assert err.value.name == "store"
    # another mesh is another map too (the settings are part of its signature)
    with pytest.raises(InvalidParameterError, match="same map"):
        stability_map(fig2, A_VALUES, OMEGA_VALUES, progress=False, store=store, intervals=20)


def test_settings_object_and_shorthand_are_one_call(fig2):
    settings = StabilityMapSettings(intervals=20, degree=3)
    a = stability_map(fig2, [1.0], [1.0], settings, progress=False)
    b = stability_map(fig2, [1.0], [1.0], progress=False, intervals=20, degree=3)
    assert a.dataset.attrs["intervals"] == 20 and a.dataset.attrs["degree"] == 3
    assert a.dataset.u_c.values == b.dataset.u_c.values
    # the closed form (Liouville) holds on the coarse mesh too
    mu = (a.dataset.mu_real + 1j * a.dataset.mu_imag).values[0, 0, 0]
    T, u_c = 2 * np.pi, float(a.dataset.u_c.values[0, 0, 0])
    assert (
        abs(np.prod(mu).real - np.exp(-T * (fig2.c / fig2.m + fig2.mb * u_c / fig2.alpha))) < 1e-7
    )
    with pytest.raises(TypeError, match="checkpoint"):
        stability_map(fig2, [1.0], [1.0], checkpoint="map.npz")  # the old keyword: a store now
    with pytest.raises(InvalidParameterError) as err:
        stability_map(fig2, [1.0], [1.0], store="map.npz")
    assert err.value.name == "store"
    with pytest.raises(InvalidParameterError) as err:
        StabilityMapSettings(max_defect=0.0)
    assert err.value.name == "max_defect"


@pytest.mark.parametrize(
    ("args", "kwargs", "name"),
    [
        (([1.0], [0.0]), {}, "Omega_values"),
        (([], [1.0]), {}, "A_values"),
        (([1.0], [[1.0]]), {}, "Omega_values"),
        (([np.nan], [1.0]), {}, "A_values"),
        (([1.0], [1.0]), {"slip_scales": [1.0]}, "slip_scales"),
        (([1.0], [1.0]), {"scheme": "gauss"}, "scheme"),
        (([1.0], [1.0]), {"hb_harmonics": 0}, "hb_harmonics"),
        (([1.0], [1.0]), {"intervals": 1}, "intervals"),
        (([1.0], [1.0]), {"progress": 1}, "progress"),
        (([1.0], [1.0]), {"accuracy": "loud"}, "accuracy"),
        (([1.0], [1.0]), {"degree": 10}, "degree"),
    ],
)
def test_bad_input(fig2, args, kwargs, name):
    with pytest.raises(InvalidParameterError) as err:
        stability_map(fig2, *args, **kwargs)
    assert err.value.name == name
    with pytest.raises(InvalidParameterError):
        stability_map(None, [1.0], [1.0])


def test_flags_along_the_slip_axis():
    mu = np.array([0.9, 0.99, 1.01, 1.1])[:, None, None, None] * np.ones((4, 1, 1, 2))
    mu[..., 1] = 0.1
    flags = bifurcation_flags(mu.astype(complex), np.ones((4, 1, 1), bool))
    assert flags["fold"][:, 0, 0].tolist() == [False, False, True, False]


def test_negative_amplitudes_mirror(fig2):
    m = stability_map(fig2, [-2.0, -1.0, 1.0, 2.0], [1.0], progress=False).dataset
    u_c = m.u_c.values[0, 0]
    assert np.allclose(u_c[:2][::-1], u_c[2:], atol=1e-12)
    assert np.allclose(m.mesh_omega.values[0, 0, 1], -m.mesh_omega.values[0, 0, 2], atol=1e-12)
    assert abs(u_c[2] - 0.2532158) < 1e-7


def test_failed_points_are_reported_not_nan(fig2, monkeypatch):
    original = smod._solve_point

    def failing(params, torque, *args):
        if torque.A == 2.5 and torque.Omega == 1.0:
            return None  # as when Newton, HB and IPOPT all fail
        return original(params, torque, *args)

    monkeypatch.setattr(smod, "_solve_point", failing)
    m = stability_map(fig2, A_VALUES, OMEGA_VALUES, progress=False)
    ds = m.dataset.isel(slip_scale=0)
    assert m.n_converged == A_VALUES.size * OMEGA_VALUES.size - 1
    assert not ds.converged.values[1, 2] and np.isnan(ds.spectral_radius.values[1, 2])
    assert not ds.stable.values[1, 2] and not ds.fold.values.any()
    assert np.isnan(ds.hb_error.values[1, 2])
    assert m.summary()["converged"] == m.n_converged
    assert m.plot().axes  # the failed point is drawn as such
