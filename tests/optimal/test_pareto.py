"""The cost-of-transport trade-off curves: monotone, below the cosine's, confirmed by replay."""

import numpy as np
import pytest
import xarray as xr

from swimopt.errors import InvalidParameterError
from swimopt.optimal import tradeoff_curves
from swimopt.sleigh import SleighParams

FIG2 = SleighParams(m=1, b=1, c=0.5, I=1)


@pytest.fixture(scope="module")
def curves():
    return tradeoff_curves(FIG2, Omega=1.0, tau_max_values=[1.0], v_targets=[0.1, 0.2, 0.3])


def test_front_is_monotone_and_confirmed_by_simulation(curves):
    ds = curves.dataset
    # the optimized front reaches 0.3; no cosine with A <= 1 does (its best is 0.238)
    assert ds["converged"].sel(gait="optimized").values.all()
    assert ds["converged"].sel(gait="cosine").values.tolist() == [[True, True, False]]
    assert curves.is_monotone("optimized") and curves.is_monotone("cosine")
    # every point replayed by direct integration: speed on target, cost as predicted
    ok = ds["converged"].values
    np.testing.assert_allclose(
        ds["sim_mean_speed"].values[ok], ds["mean_speed"].values[ok], rtol=1e-6
    )
    np.testing.assert_allclose(
        ds["sim_cost_of_transport"].values[ok], ds["cost_of_transport"].values[ok], rtol=1e-6
    )
    np.testing.assert_allclose(
        ds["sim_mean_speed"].sel(gait="optimized"), [[0.1, 0.2, 0.3]], rtol=1e-6
    )
    opt = ds["sim_cost_of_transport"].sel(gait="optimized").values[0, :2]
    cos = ds["sim_cost_of_transport"].sel(gait="cosine").values[0, :2]
    assert np.all(opt <= cos * (1 + 1e-9))
    assert np.all(ds["spectral_radius"].values[ok] < 1)


def test_saved_dataset_reopens(curves, tmp_path):
    curves.save(tmp_path)
    back = xr.open_dataset(tmp_path / "tradeoff.nc")
    np.testing.assert_allclose(
        back["cost_of_transport"].values, curves.dataset["cost_of_transport"].values
    )
    assert len(curves.plot().axes) == 1


def test_bad_targets():
    with pytest.raises(InvalidParameterError, match="v_targets"):
        tradeoff_curves(FIG2, Omega=1.0, tau_max_values=[1.0], v_targets=[0.2, 0.1])
    with pytest.raises(InvalidParameterError, match="tau_max_values"):
        tradeoff_curves(FIG2, Omega=1.0, tau_max_values=[-1.0], v_targets=[0.1])
