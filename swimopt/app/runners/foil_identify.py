"""Kind ``foil_identify``: one free-swimming foil identified by a surrogate sleigh (paper, Sect. 5,
eq. (39), Fig. 12), the base problem of the foil sweep (``problems/foil_sweep.toml``).

The foil (the ``[swimmer]`` table, as in kind ``foil``) swims from rest under ``[forcing]``;
:func:`swimopt.pipeline.identify_foil` (its settings: the ``[foil_identify]`` table) fits its
limit cycle, identifies the surrogate by the QP (39) and simulates the surrogate under the same
torque. ``run`` writes the identification and Fig. 12; ``sweep_point`` returns the numbers of
one point of a sweep (no files); ``sweep_report`` draws the maps of a sweep over ``forcing.A``
x ``forcing.Omega``. The quick run: at most 8 periods (the last 2 fitted) on at most 32
panels.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ...errors import InvalidParameterError
from ...foil.analysis import spectrum
from ...foil.free_swimming import JoukowskiSwimmer
from ...pipeline import IdentifyFoilSettings
from ...torque import CosineTorque
from ..io import write_json
from .base import ProblemLike, Runner, RunOutput, pyplot, run_folder, save_figure
from .foil import SWIMMER_TABLES, checkpoint_store, swimmer_of

if TYPE_CHECKING:  # annotations only: xarray and matplotlib are imported on first use
    import xarray as xr
    from matplotlib.figure import Figure

    from ...pipeline import FoilIdentification

KIND = "foil_identify"
#: The limit-cycle harmonics reported per point: amplitudes of k Omega, k = 0..6.
HARMONICS = 7
#: The quick run at most: periods, fitted periods, panels (a coarse, short run for sweeps).
QUICK_PERIODS, QUICK_FIT_PERIODS, QUICK_PANELS = 8, 2, 32


def _identify(
    problem: ProblemLike,
    *,
    out_dir: Path | None = None,
    quick: bool = False,
    resume: bool = False,
    progress: bool = False,
) -> FoilIdentification:
    """The identification of ``problem`` (its quick transform already applied); checkpoints
    in ``out_dir`` (none without)."""
    from ...pipeline import identify_foil

    if not isinstance(problem.forcing, CosineTorque):
        raise InvalidParameterError("problem", problem.name, "a problem with a [forcing] table")
    store = None if out_dir is None else checkpoint_store(out_dir, "checkpoints", quick=quick)
    return identify_foil(
        swimmer_of(problem),
        problem.forcing,
        problem.settings,
        store=store,
        resume=resume,
        progress=progress,
    )


def point_values(ident: FoilIdentification) -> dict[str, Any]:
    """The numbers of one identification: speeds, limit-cycle harmonics, surrogate, errors."""
    L = ident.run.chord
    f, lc = ident.fit, ident.limit_cycle
    sp = spectrum(ident.run, periods=1)
    slip_a, slip_b = (float(np.atleast_1d(v)[0]) for v in (f.slip.A_y, f.slip.B_y))
    return {
        "foil_mean_speed_bl_per_s": ident.foil_mean_speed / L,
        "sleigh_mean_speed_bl_per_s": ident.sleigh_mean_speed / L,
        "speed_error": ident.speed_error,
        "orbit_mismatch": ident.orbit_mismatch,
        "u_c": lc.u_c,
        "A_x": lc.A_x,
        "B_x": lc.B_x,
        "A_w": lc.A_w,
        "B_w": lc.B_w,
        "u_x_harmonics_bl_per_s": (("harmonic",), sp["u_x"][:HARMONICS] / L),
        "omega_harmonics": (("harmonic",), sp["omega"][:HARMONICS]),
        "m": f.m,
        "b": f.b,
        "c": f.c,
        "alpha": f.alpha,
        "I": f.I,
        "slip_A_y": slip_a,
        "slip_B_y": slip_b,
        "slip_amplitude": math.hypot(slip_a, slip_b),
        "fit_relative_residual": f.relative_residual,
        "fit_drift": float(lc.stats.get("drift", np.nan)),
        "foil_orbit_repeatability": ident.run.orbit_repeatability(),
        "foil_wall_time_s": float(ident.run.stats.get("wall_time_s", np.nan)),
    }


def _run(
    problem: ProblemLike, out_dir: Path, *, quick: bool, progress: bool, resume: bool
) -> RunOutput:
    """The run of ``problem`` (its quick transform already applied) into ``out_dir``."""
    assert isinstance(problem.forcing, CosineTorque)  # NEEDS forcing: load_problem checked A
    out_dir = run_folder(problem, out_dir, needs=("forcing",))
    ident = _identify(problem, out_dir=out_dir, quick=quick, resume=resume, progress=progress)
    ident.save(out_dir / "identification")
    figures = {"fig12_identification": save_figure(ident.plot(), out_dir / "fig12.png")}
    values = point_values(ident)
    summary = {k: (v[1].tolist() if isinstance(v, tuple) else v) for k, v in values.items()}
    write_json(out_dir / "summary_foil_identify.json", summary)
    md = (
        f"### Foil identification ({'quick' if quick else 'full'})\n\n"
        f"A = {problem.forcing.A:g} N, f = {problem.forcing.Omega / 2 / math.pi:g} Hz: foil "
        f"{values['foil_mean_speed_bl_per_s']:.4f} BL/s, surrogate "
        f"{values['sleigh_mean_speed_bl_per_s']:.4f} BL/s ({100 * values['speed_error']:+.3f}%);"
        f" m = {values['m']:.4g}, b = {values['b']:.4g}, c = {values['c']:.4g}, alpha = "
        f"{values['alpha']:.4g}, slip amplitude {values['slip_amplitude']:.3g} m/s.\n"
    )
    return RunOutput(summary=summary, figures=figures, markdown=md)


MAP_PANELS = (
    ("foil_mean_speed_bl_per_s", "foil mean speed [BL/s]"),
    ("speed_error", "surrogate speed error [%]"),
    ("orbit_mismatch", "limit-cycle mismatch [%]"),
    ("m", "m [kg/m]"),
    ("b", "b [m]"),
    ("c", "c [N s/m^2]"),
    ("alpha", "alpha [kg m]"),
    ("slip_amplitude", "slip amplitude [m/s]"),
    ("u_x_2Omega", "u_x at 2 Omega [BL/s]"),
    ("omega_Omega", "omega at Omega [deg/s]"),
)


def _map_data(ds, name: str) -> np.ndarray:
    if name == "u_x_2Omega":
        return ds["u_x_harmonics_bl_per_s"].isel(harmonic=2).values
    if name == "omega_Omega":
        return np.degrees(ds["omega_harmonics"].isel(harmonic=1).values)
    v = ds[name].values
    return 100 * v if name in ("speed_error", "orbit_mismatch") else v


def plot_maps(ds: xr.Dataset) -> Figure:
    """Maps over (A, f) of the quantities of :data:`MAP_PANELS`; returns the figure."""
    plt = pyplot()
    A = ds["forcing_A"].values
    f = ds["forcing_Omega"].values / (2 * math.pi)
    fig, axs = plt.subplots(2, 5, figsize=(19, 7), constrained_layout=True)
    for ax, (name, label) in zip(axs.flat, MAP_PANELS, strict=True):
        z = _map_data(ds, name)
        mesh = ax.pcolormesh(f, A, z, shading="nearest", cmap="viridis")
        fig.colorbar(mesh, ax=ax)
        for i in range(len(A)):
            for j in range(len(f)):
                if np.isfinite(z[i, j]):
                    ax.text(
                        f[j],
                        A[i],
                        f"{z[i, j]:.3g}",
                        ha="center",
                        va="center",
                        fontsize=7,
                        color="w",
                    )
        ax.set_title(label, fontsize=10)
        ax.set_xlabel("f [Hz]")
        ax.set_ylabel("A [N]")
    fig.suptitle("Free-swimming foil over (A, f): limit cycle and surrogate sleigh (39)")
    return fig


def sweep_report(ds, out_dir: Path, *, spec=None) -> tuple[dict[str, Path], str]:
    """The report section of a foil sweep over ``forcing.A`` x ``forcing.Omega``: the map
    figure (written into ``out_dir``) and a markdown snippet with the ranges (``spec``, the
    sweep, is not needed)."""
    if tuple(ds["status"].dims) != ("forcing_A", "forcing_Omega"):
        raise InvalidParameterError(
            "sweep", tuple(ds["status"].dims), "a grid over forcing.A x forcing.Omega"
        )
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    ok = ds["status"].values == "ok"
    n, nf = int(ok.sum()), int((ds["status"].values == "failed").sum())
    figures = {}
    if n:
        figures["foil_sweep_maps"] = save_figure(plot_maps(ds), out_dir / "foil_sweep_maps.png")

    def rng(name: str, scale: float = 1.0) -> str:
        if not n:
            return "n/a"
        v = scale * _map_data(ds, name)[ok]
        return f"{v.min():.4g} to {v.max():.4g}"

    A = ds["forcing_A"].values
    f = ds["forcing_Omega"].values / (2 * math.pi)
    md = (
        f"#### Foil sweep: {len(A)} x {len(f)} grid, A = {A.min():g}-{A.max():g} N, "
        f"f = {f.min():.3g}-{f.max():.3g} Hz\n\n"
        f"{n} points identified, {nf} failed. Foil mean speed {rng('foil_mean_speed_bl_per_s')}"
        f" BL/s; surrogate speed error {rng('speed_error')} %; limit-cycle mismatch "
        f"{rng('orbit_mismatch')} %; surrogate m {rng('m')} kg/m, b {rng('b')} m, c {rng('c')} "
        f"N s/m^2, alpha {rng('alpha')} kg m, slip amplitude {rng('slip_amplitude')} m/s.\n\n"
        + (f"![foil sweep maps]({figures['foil_sweep_maps'].name})\n" if figures else "")
    )
    errors = sorted({e for e in ds["error"].values.ravel() if e})
    if errors:
        md += "\nFailed points: " + "; ".join(errors[:5]) + "\n"
    return figures, md


class FoilIdentifyRunner(Runner):
    """Kind ``foil_identify``: its runner (the contract: :class:`~.base.Runner`). The
    ``[foil_identify]`` table is :class:`~swimopt.pipeline.IdentifyFoilSettings`, the swimmer
    the ``[swimmer]`` table (:class:`~swimopt.foil.free_swimming.JoukowskiSwimmer`)."""

    KIND = KIND
    Settings = IdentifyFoilSettings
    TABLES = SWIMMER_TABLES
    NEEDS = ("forcing",)

    def quick(self, settings: IdentifyFoilSettings) -> IdentifyFoilSettings:
        """The ``--quick`` run: at most :data:`QUICK_PERIODS` periods, the last
        :data:`QUICK_FIT_PERIODS` fitted."""
        return dataclasses.replace(
            settings,
            periods=min(settings.periods, QUICK_PERIODS),
            fit_periods=min(settings.fit_periods, QUICK_FIT_PERIODS),
        )

    def quick_tables(self, tables: Mapping[str, Any]) -> Mapping[str, Any]:
        """The quick run's swimmer: at most :data:`QUICK_PANELS` panels."""
        swimmer = tables.get("swimmer") or JoukowskiSwimmer()
        n = min(swimmer.n_panels, QUICK_PANELS)
        return {**tables, "swimmer": dataclasses.replace(swimmer, n_panels=n)}

    def execute(
        self, problem: ProblemLike, out_dir: Path, *, quick: bool, progress: bool, resume: bool
    ) -> RunOutput:
        return _run(problem, out_dir, quick=quick, progress=progress, resume=resume)

    def sweep_warm(self) -> None:
        """Import what a point loads lazily (the pipeline, the identification with
        scipy.signal, scipy.stats and cvxpy: ~1-3 s), once per worker before the first
        point."""
        import swimopt.identify.markers  # scipy.signal (swimopt.identify itself is lazy)
        import swimopt.identify.surrogate  # cvxpy
        import swimopt.pipeline
        import swimopt.sleigh  # noqa: F401

    def sweep_point(self, problem: ProblemLike, *, quick: bool) -> dict[str, Any]:
        """One point of a sweep: the identification's numbers (no files, no progress)."""
        if quick:
            settings = self.quick(problem.settings)
            tables = dict(self.quick_tables(problem.tables))
            problem = dataclasses.replace(problem, settings=settings, tables=tables)  # type: ignore[type-var]
        return point_values(_identify(problem))

    def sweep_report(
        self, ds: Any, out_dir: Path, *, spec: Any = None
    ) -> tuple[dict[str, Path], str]:
        return sweep_report(ds, out_dir, spec=spec)


settings_from_table = FoilIdentifyRunner.settings_from_table
#: ``run(problem, out_dir, *, quick=False, progress=True, resume=False)``: the quick variant applied
run = FoilIdentifyRunner().run
