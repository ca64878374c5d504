"""Trade-off curves: cost of transport against mean speed, optimized gaits and cosines.

For each torque limit ``tau_max`` and each target speed ``v``, the minimum cost-of-
transport gait (:func:`optimize_gait`, ``objective="min_cost_of_transport"``) and the
cosine that swims at ``v`` (at fixed ``Omega`` the cosine is fixed by its speed; with
``free_period`` the best over the frequency) are solved, each point warm-started from
its neighbour at the next lower speed, and every point is replayed by
:func:`simulate_gait` (the independent check). The optimized curve is the Pareto front
of (speed up, cost down) within the torque limit.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from tqdm.auto import tqdm

from .._io import atomic_path, write_json
from .._settings import resolve_settings
from .._validation import check_array, check_bool, check_choice, check_int
from ..errors import ConvergenceError, InvalidParameterError
from ..sleigh.params import SleighParams, Slip, require
from .gait import CONTROLS, MAX_STARTS, NEGATIVE_POWER, GaitSettings
from .optimize import optimize_gait, simulate_gait

if TYPE_CHECKING:  # annotations only: xarray is imported where the dataset is built
    import xarray as xr
    from matplotlib.figure import Figure

__all__ = ["TradeOff", "TradeoffSettings", "tradeoff_curves"]

GAITS = ("optimized", "cosine")
FIELDS = ("mean_speed", "cost_of_transport", "mean_power", "torque_rms", "peak_torque")


@dataclass(frozen=True)
class TradeOff:
    """Cost of transport against speed (an ``xarray.Dataset`` with dims ``(gait, tau_max, v)``).

    Variables: ``mean_speed``, ``cost_of_transport``, ``mean_power``, ``torque_rms``,
    ``peak_torque`` (the optimizer's), ``sim_mean_speed`` and ``sim_cost_of_transport``
    (the replay's), ``spectral_radius``, ``optima_spread`` (of the globalized solve),
    ``converged``.
    """

    dataset: xr.Dataset

    def plot(self, ax=None) -> Figure:
        """Cost of transport against mean speed; optimized solid, cosine dashed."""
        import matplotlib.pyplot as plt

        if ax is None:
            fig, ax = plt.subplots(figsize=(6, 4.2))
        fig = ax.figure
        ds = self.dataset
        for i, tm in enumerate(ds["tau_max"].values):
            for g, ls, mk in (("optimized", "-", "o"), ("cosine", "--", "s")):
                sel = ds.sel(gait=g, tau_max=tm)
                ok = sel["converged"].values
                ax.plot(
                    sel["sim_mean_speed"].values[ok],
                    sel["sim_cost_of_transport"].values[ok],
                    ls,
                    marker=mk,
                    ms=4,
                    color=f"C{i}",
                    label=f"{g}, tau_max={tm:g}",
                )
        ax.set(xlabel="mean speed", ylabel="cost of transport (mean power / speed)")
        ax.set_title("trade-off: cost of transport vs speed (replayed)")
        ax.legend(fontsize=8)
        fig.tight_layout()
        return fig

    def save(self, directory: str | Path, name: str = "tradeoff") -> Path:
        """``<name>.nc`` (the dataset) and ``<name>.json`` (its attributes) in ``directory``."""
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        with atomic_path(d / f"{name}.nc") as tmp:
            self.dataset.to_netcdf(tmp)
        write_json(d / f"{name}.json", dict(self.dataset.attrs))
        return d

    def is_monotone(self, gait: str = "optimized") -> bool:
        """Cost of transport rising with speed along each converged curve (the replay's)."""
        ds = self.dataset.sel(gait=gait)
        for tm in ds["tau_max"].values:
            sel = ds.sel(tau_max=tm)
            ok = sel["converged"].values
            c = sel["sim_cost_of_transport"].values[ok]
            if np.any(np.diff(c) <= 0):
                return False
        return True


@dataclass(frozen=True, kw_only=True)
class TradeoffSettings:
    """The settings of the trade-off curves (:func:`tradeoff_curves`; the ``[tradeoff]``
    table of a ``gait`` problem file).

    Parameters
    ----------
    tau_max_values
        Torque limits [torque], each > 0: one curve each.
    v_targets
        Target mean speeds [length/time], increasing, each > 0: the points of a curve.
    control, free_period, negative_power, intervals
        As :class:`~swimopt.optimal.GaitSettings` (``control`` ``"piecewise"`` or
        ``"fourier"``).
    starts
        The effort of each point's globalized solve (:func:`~swimopt.optimal.optimize_gait`);
        the point's first start is its neighbour at the next lower speed.
    """

    tau_max_values: tuple[float, ...]
    v_targets: tuple[float, ...]
    control: str = "piecewise"
    free_period: bool = False
    negative_power: str = "counts"
    intervals: int = 32
    starts: str | int = "auto"

    def __post_init__(self) -> None:
        set_ = object.__setattr__  # frozen: the validated values replace the given ones
        for name in ("tau_max_values", "v_targets"):
            if isinstance(getattr(self, name), str):  # "" would iterate as no value
                raise InvalidParameterError(name, getattr(self, name), "a list of numbers > 0")
        taus = check_array("tau_max_values", self.tau_max_values, ndim=1, min_length=1)
        vs = check_array("v_targets", self.v_targets, ndim=1, min_length=1)
        if np.any(taus <= 0):
            raise InvalidParameterError("tau_max_values", taus.tolist(), "each > 0")
        if np.any(vs <= 0) or np.any(np.diff(vs) <= 0):
            raise InvalidParameterError("v_targets", vs.tolist(), "increasing and > 0")
        set_(self, "tau_max_values", tuple(float(x) for x in taus))
        set_(self, "v_targets", tuple(float(x) for x in vs))
        check_choice("control", self.control, CONTROLS)
        set_(self, "free_period", check_bool("free_period", self.free_period))
        check_choice("negative_power", self.negative_power, NEGATIVE_POWER)
        set_(self, "intervals", check_int("intervals", self.intervals, low=8, high=400))
        if self.starts != "auto":
            if isinstance(self.starts, str):
                raise InvalidParameterError(
                    "starts", self.starts, f"'auto' or an int in [1, {MAX_STARTS}]"
                )
            set_(self, "starts", check_int("starts", self.starts, low=1, high=MAX_STARTS))

    def point(self, tau_max: float, v_ref: float) -> GaitSettings:
        """The :class:`~swimopt.optimal.GaitSettings` of one point of a curve."""
        return GaitSettings(
            tau_max=tau_max,
            objective="min_cost_of_transport",
            v_ref=v_ref,
            control=self.control,
            free_period=self.free_period,
            negative_power=self.negative_power,
            intervals=self.intervals,
            starts=self.starts,
        )


def tradeoff_curves(
    params: SleighParams,
    Omega: float,
    settings: TradeoffSettings | None = None,
    *,
    slip: Slip | None = None,
    progress: bool = False,
    **shorthand: Any,
) -> TradeOff:
    """Minimum cost of transport against mean speed, optimized and cosine gaits.

    Parameters
    ----------
    params
        The sleigh.
    Omega
        The gait frequency [rad/time] (the start with ``free_period``).
    settings
        The torque limits, target speeds, control and mesh (:class:`TradeoffSettings`).
    slip
        The slip (12) at the gait frequency, or ``None`` (homogeneous).
    progress
        Show a progress bar.
    **shorthand
        Fields of :class:`TradeoffSettings` as keywords (``tau_max_values=[1.0],
        v_targets=[0.1, 0.2]``), replacing those of ``settings``.

    Returns
    -------
    TradeOff
        Points a solver could not reach (beyond the limit) are NaN with ``converged``
        False. The spread of the local optima each point found is the variable
        ``optima_spread``.
    """
    import xarray as xr

    require("params", params, SleighParams)
    s = resolve_settings(TradeoffSettings, settings, shorthand, caller="tradeoff_curves")
    taus, vs = np.array(s.tau_max_values), np.array(s.v_targets)
    shape = (len(GAITS), taus.size, vs.size)
    data = {
        k: np.full(shape, np.nan)
        for k in (
            *FIELDS,
            "sim_mean_speed",
            "sim_cost_of_transport",
            "spectral_radius",
            "optima_spread",
        )
    }
    conv = np.zeros(shape, dtype=bool)
    bar = tqdm(total=taus.size * vs.size, desc="trade-off", disable=not progress)
    for i, tm in enumerate(taus):
        guess = None
        for j, v in enumerate(vs):
            bar.update()
            try:
                g = optimize_gait(
                    params, Omega, s.point(float(tm), float(v)), slip=slip, guess=guess
                )
            except ConvergenceError:
                continue
            guess = g
            for k, gait in enumerate((g, g.baseline)):
                if gait is None:
                    continue
                rep = simulate_gait(gait)
                for name in FIELDS:
                    data[name][k, i, j] = getattr(gait, name)
                lost = s.negative_power == "lost"
                power = rep.mean_positive_power if lost else rep.mean_power
                data["sim_mean_speed"][k, i, j] = rep.mean_speed
                data["sim_cost_of_transport"][k, i, j] = power / rep.mean_speed
                data["spectral_radius"][k, i, j] = gait.spectral_radius
                data["optima_spread"][k, i, j] = gait.stats.get("optima_spread", 0.0)
                conv[k, i, j] = True
    bar.close()
    dims = ("gait", "tau_max", "v")
    ds = xr.Dataset(
        {name: (dims, arr) for name, arr in data.items()} | {"converged": (dims, conv)},
        coords={"gait": list(GAITS), "tau_max": taus, "v": vs},
        attrs={
            **{f"sleigh_{k}": float(x) for k, x in params.to_dict().items()},
            "A_y": 0.0 if slip is None else slip.A_y,
            "B_y": 0.0 if slip is None else slip.B_y,
            "Omega": float(Omega),
            "control": s.control,
            "free_period": int(s.free_period),
            "negative_power": s.negative_power,
            "intervals": s.intervals,
            "starts": str(s.starts),
            "cost_of_transport": "mean motor power / mean speed (swimopt.optimal._nlp)",
        },
    )
    return TradeOff(ds)
