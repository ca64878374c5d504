"""Stability maps: the periodic orbit and its Floquet multipliers over a grid of forcings.

Over ``A x Omega`` (and optionally a list of slip amplitudes), each grid point is a
collocation solve (:func:`~swimopt.periodic.collocation.periodic_orbit`) with its
monodromy. The grid is solved by natural-parameter continuation: a row is one
``Omega``, swept over ``A`` in increasing ``|A|``, each point warm-started from the
previous one of the row; the first point of a row starts from the first point of
the previous row. A point whose warm start fails is retried from harmonic balance
(and with IPOPT), and, failing that, is reported with ``converged = False``: never a
silent NaN among converged values.

Bifurcation flags: a Floquet multiplier crossing the unit circle between two
neighbouring grid points is flagged ``fold`` (a real multiplier through +1),
``period_doubling`` (a real multiplier through -1) or ``torus`` (a complex pair,
Neimark-Sacker), on the point of the pair outside the unit circle. For the sleigh's
orbits, symmetric under ``t -> t + T/2, omega -> -omega``, a real multiplier through +1
with the orbit continuing is a symmetry-breaking pitchfork rather than a fold: the
flag says which multiplier crossed, not which bifurcation it is. The harmonic-balance
error (distance of the ``K``-term limit cycle to the collocation orbit at the mesh
points) is mapped alongside.

Finished rows are written to a checkpoint store (:mod:`swimopt._checkpoint`) after each
row, so an interrupted map is resumed where it stopped when called again with the same
``store``; the map never opens a file itself (the caller chooses the store).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from tqdm.auto import tqdm

if TYPE_CHECKING:  # xarray is imported on first use (import cost)
    import xarray as xr
    from numpy.typing import ArrayLike

from .._checkpoint import CheckpointStore, read_arrays, write_arrays
from .._io import atomic_path, write_json
from .._settings import resolve_settings
from .._symbolic import physical_fields
from .._validation import (
    check_accuracy,
    check_array,
    check_bool,
    check_complex_array,
    check_int,
    enforce_accuracy,
    make_folder,
)
from ..errors import ConvergenceError, InvalidParameterError
from ..sleigh.params import CosineTorque, SleighParams, Slip, require, resolve_slip
from .balance import HarmonicLayout
from .collocation import (
    COLLOCATION_MAX_DEFECT,
    CollocationSettings,
    PeriodicOrbit,
    periodic_orbit,
    unknown_index,
)
from .grid import harmonic_balance_grid

__all__ = [
    "CHECKPOINT_KEY",
    "StabilityMap",
    "StabilityMapSettings",
    "bifurcation_flags",
    "stability_map",
]

#: multipliers whose imaginary part is below this are treated as real
REAL_TOL = 1e-9


# A real multiplier through +1 is a fold in general, but on the sleigh's symmetric
# orbits it is the symmetry-breaking pitchfork (studies/floquet_stability.py): say both.
CROSSING_LABELS = {
    "fold": "+1 crossing (fold or pitchfork)",
    "period_doubling": "-1 crossing (period doubling)",
    "torus": "complex pair (torus)",
}


#: the variables every map's dataset holds (what summary() and plot() read)
_MAP_VARIABLES = (
    "converged",
    "u_c",
    "mean_speed",
    "spectral_radius",
    "mu_real",
    "mu_imag",
    "hb_error",
    "defect",
    "fold",
    "period_doubling",
    "torus",
    "stable",
)


@dataclass(frozen=True)
class StabilityMap:
    """The result of :func:`stability_map`.

    Attributes
    ----------
    dataset
        ``xarray.Dataset`` with dimensions ``(slip_scale, Omega, A, multiplier)``:
        ``converged``, ``u_c``, ``mean_speed``, ``spectral_radius``, ``mu_real``,
        ``mu_imag`` (multipliers by decreasing modulus), ``max_floquet_exponent``
        (``log(rho) / T`` [1/time]), ``hb_error``, ``hb_mean_speed``, ``defect``,
        ``iterations``, ``fold``, ``period_doubling``, ``torus``, ``stable``, and the
        orbits' mesh values ``mesh_u_x``, ``mesh_omega`` (dimension ``mesh``); ``attrs``
        hold the sleigh, the slip direction, the discretization and the wall time.
    """

    dataset: xr.Dataset

    def __post_init__(self) -> None:
        import xarray as xr

        if not isinstance(self.dataset, xr.Dataset):
            raise InvalidParameterError("dataset", type(self.dataset).__name__, "an xarray.Dataset")
        missing = [v for v in _MAP_VARIABLES if v not in self.dataset]
        if missing or "wall_time_s" not in self.dataset.attrs:
            raise InvalidParameterError(
                "dataset",
                f"a Dataset without {', '.join(missing) or 'attrs wall_time_s'}",
                "the dataset of stability_map (its variables and attrs)",
            )

    @property
    def accuracy(self) -> float:
        """The map's accuracy estimate: the largest relative defect of its converged
        orbits (:func:`~swimopt.periodic.collocation.relative_defect`); NaN if none."""
        ds = self.dataset
        if "relative_defect" not in ds or not ds["converged"].values.any():
            return float("nan")
        return float(
            np.nanmax(np.where(ds["converged"].values, ds["relative_defect"].values, np.nan))
        )

    @property
    def wall_time_s(self) -> float:
        return float(self.dataset.attrs["wall_time_s"])

    @property
    def n_points(self) -> int:
        return int(self.dataset["converged"].size)

    @property
    def n_converged(self) -> int:
        return int(self.dataset["converged"].sum())

    def summary(self) -> dict:
        """JSON-ready scalars: counts, ranges and where stability is lost (if anywhere)."""
        ds = self.dataset
        ok = ds["converged"].values
        rho = ds["spectral_radius"].values[ok]
        out: dict[str, Any] = {
            "points": self.n_points,
            "converged": self.n_converged,
            "wall_time_s": self.wall_time_s,
            "max_spectral_radius": float(np.max(rho)) if rho.size else None,
            "min_spectral_radius": float(np.min(rho)) if rho.size else None,
            "unstable_points": int((~ds["stable"].values & ok).sum()),
            "fold_points": int(ds["fold"].values.sum()),
            "period_doubling_points": int(ds["period_doubling"].values.sum()),
            "torus_points": int(ds["torus"].values.sum()),
            "max_hb_error": float(np.nanmax(ds["hb_error"].values)) if ok.any() else None,
            "max_defect": float(np.nanmax(ds["defect"].values)) if ok.any() else None,
            "max_relative_defect": self.accuracy if ok.any() else None,
        }
        if ok.any():
            idx = np.unravel_index(
                np.nanargmax(np.where(ok, ds["spectral_radius"].values, -np.inf)), ok.shape
            )
            out["max_spectral_radius_at"] = {
                "slip_scale": float(ds["slip_scale"].values[idx[0]]),
                "Omega": float(ds["Omega"].values[idx[1]]),
                "A": float(ds["A"].values[idx[2]]),
            }
        return out

    def plot(
        self,
        ax=None,
        *,
        variable: str = "spectral_radius",
        slip_index: int = 0,
        log: bool | None = None,
    ):
        """A colour map of ``variable`` over ``(A, Omega)`` with the bifurcation flags."""
        import matplotlib.pyplot as plt
        from matplotlib.colors import LogNorm

        ds = self.dataset
        if variable not in ds:
            raise InvalidParameterError("variable", variable, f"one of {list(ds.data_vars)}")
        if ax is None:
            fig, ax = plt.subplots(figsize=(6, 4.5))
        else:
            fig = ax.figure
        v = ds[variable].isel(slip_scale=slip_index).values.astype(float)
        v = np.where(ds["converged"].isel(slip_scale=slip_index).values, v, np.nan)
        positive = np.nanmin(v) > 0 if np.isfinite(v).any() else False
        use_log = positive if log is None else log
        norm = LogNorm(vmin=np.nanmin(v), vmax=np.nanmax(v)) if use_log and positive else None
        A, W = ds["A"].values, ds["Omega"].values
        mesh = ax.pcolormesh(A, W, v, shading="nearest", norm=norm, cmap="viridis")
        fig.colorbar(mesh, ax=ax, label=variable.replace("_", " "))
        if variable == "spectral_radius" and np.isfinite(v).any() and np.nanmax(v) >= 1:
            ax.contour(A, W, v, levels=[1.0], colors="r", linewidths=1.5)
        markers = {"fold": ("s", "r"), "period_doubling": ("^", "m"), "torus": ("o", "w")}
        for name, (marker, colour) in markers.items():
            flag = ds[name].isel(slip_scale=slip_index).values
            jj, ii = np.nonzero(flag)
            if jj.size:
                ax.plot(
                    A[ii], W[jj], marker, color=colour, ms=4, ls="none", label=CROSSING_LABELS[name]
                )
        bad = ~ds["converged"].isel(slip_scale=slip_index).values
        jj, ii = np.nonzero(bad)
        if jj.size:
            ax.plot(A[ii], W[jj], "x", color="k", ms=4, ls="none", label="not converged")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="upper right", fontsize=8)
        ax.set_xlabel("torque amplitude $A$")
        ax.set_ylabel(r"forcing frequency $\Omega$")
        return fig

    def to_dict(self) -> dict:
        return self.summary() | {"attrs": {k: _plain(v) for k, v in self.dataset.attrs.items()}}

    def save(self, directory: str | Path, name: str = "stability_map") -> Path:
        """``<name>.nc`` (netCDF, the whole dataset) and ``<name>.json`` (summary)."""
        d = Path(directory)
        make_folder("directory", directory)
        ds = self.dataset.copy()
        for flag in ("converged", "fold", "period_doubling", "torus", "stable"):
            ds[flag] = ds[flag].astype("i1")  # netCDF has no bool
        with atomic_path(d / f"{name}.nc") as tmp:
            ds.to_netcdf(tmp)
        write_json(d / f"{name}.json", self.to_dict())
        return d


def _plain(v: Any) -> Any:
    if isinstance(v, np.generic):
        return v.item()
    return v


# --------------------------------------------------------------------------- flags
def bifurcation_flags(mu: np.ndarray, ok: np.ndarray) -> dict[str, np.ndarray]:
    """Flag neighbouring grid points between which a multiplier crosses the unit circle.

    Parameters
    ----------
    mu
        Complex multipliers, shape ``(*grid, n_multipliers)``; crossings are looked for
        between neighbours along every grid axis (``slip_scale``, ``Omega``, ``A``).
    ok
        Which points converged.

    Returns
    -------
    dict
        Boolean arrays ``fold``, ``period_doubling``, ``torus`` of the grid's shape:
        of each neighbouring pair with a crossing, the point beyond the critical value
        (outside the unit circle) is flagged.
    """
    mu = check_complex_array("mu", mu)  # "abc" gave an AttributeError
    ok = np.asarray(ok)
    if mu.ndim < 1 or mu.shape[-1] == 0:
        raise InvalidParameterError("mu", f"array of shape {mu.shape}", "at least 1 multiplier")
    if ok.dtype != bool or ok.shape != mu.shape[:-1]:
        raise InvalidParameterError(
            "ok",
            f"array of shape {ok.shape}, dtype {ok.dtype}",
            f"a boolean array of the grid's shape {mu.shape[:-1]} (mu less its last axis)",
        )
    is_real = np.abs(mu.imag) < REAL_TOL
    with np.errstate(invalid="ignore"):
        # signed distances from the critical points; NaN where no such multiplier
        r_plus = np.where(is_real, mu.real, -np.inf).max(axis=-1) - 1.0  # > 0: beyond +1
        r_minus = -1.0 - np.where(is_real, mu.real, np.inf).min(axis=-1)  # > 0: beyond -1
        modulus_c = np.where(~is_real, np.abs(mu), 0.0).max(axis=-1) - 1.0
        has_c = (~is_real).any(axis=-1)
    flags = {k: np.zeros(ok.shape, dtype=bool) for k in ("fold", "period_doubling", "torus")}
    for axis in range(ok.ndim):
        n = ok.shape[axis]
        if n < 2:
            continue
        a_list = [slice(None)] * ok.ndim
        b_list = [slice(None)] * ok.ndim
        a_list[axis], b_list[axis] = slice(0, n - 1), slice(1, n)
        a, b = tuple(a_list), tuple(b_list)
        both = ok[a] & ok[b]
        crossings = {
            "fold": (np.sign(r_plus[a]) != np.sign(r_plus[b]))
            & np.isfinite(r_plus[a])
            & np.isfinite(r_plus[b]),
            "period_doubling": (np.sign(r_minus[a]) != np.sign(r_minus[b]))
            & np.isfinite(r_minus[a])
            & np.isfinite(r_minus[b]),
            "torus": has_c[a] & has_c[b] & (np.sign(modulus_c[a]) != np.sign(modulus_c[b])),
        }
        beyond = {"fold": r_plus, "period_doubling": r_minus, "torus": modulus_c}
        for name, cross in crossings.items():
            c = cross & both
            # flag the point beyond the critical value (outside the unit circle)
            flags[name][a] |= c & (beyond[name][a] > 0)
            flags[name][b] |= c & (beyond[name][b] > 0)
    return flags


# --------------------------------------------------------------------------- the map
#: the store key of a map's checkpoint (:func:`stability_map` with a ``store``)
CHECKPOINT_KEY = "stability_map.npz"


@dataclass(frozen=True, kw_only=True)
class StabilityMapSettings:
    """The discretization and the accuracy contract of a stability map
    (:func:`stability_map`).

    Parameters
    ----------
    intervals, degree, scheme
        The collocation mesh of every point (as
        :class:`~swimopt.periodic.collocation.CollocationSettings`): ``intervals`` in
        [4, 2000], ``degree`` in [1, 9], ``scheme`` ``"legendre"`` or ``"radau"``.
    hb_harmonics
        ``K`` of the harmonic balance whose error is mapped (``hb_error``), in [1, 40].
    accuracy, max_defect
        The accuracy contract of the map (as in
        :func:`~swimopt.periodic.collocation.periodic_orbit`), applied once to the
        largest relative defect of its converged points (:attr:`StabilityMap.accuracy`;
        every point's is the variable ``relative_defect``); ``max_defect`` > 0.
    """

    intervals: int = 40
    degree: int = 4
    scheme: str = "legendre"
    hb_harmonics: int = 1
    accuracy: str = "warn"
    max_defect: float = COLLOCATION_MAX_DEFECT

    def __post_init__(self) -> None:
        mesh = self.collocation  # validates the mesh, naming its fields
        object.__setattr__(self, "intervals", mesh.intervals)
        object.__setattr__(self, "degree", mesh.degree)
        K = check_int("hb_harmonics", self.hb_harmonics, low=1, high=40)
        object.__setattr__(self, "hb_harmonics", K)
        _, max_defect = check_accuracy(self.accuracy, self.max_defect, name="max_defect")
        object.__setattr__(self, "max_defect", max_defect)

    @property
    def collocation(self) -> CollocationSettings:
        """The settings of one point's solve from harmonic balance (robust; the map
        applies its accuracy contract to all points at once, so none per point)."""
        return CollocationSettings(
            intervals=self.intervals, degree=self.degree, scheme=self.scheme, accuracy="ignore"
        )


def stability_map(
    params: SleighParams,
    A_values: ArrayLike,
    Omega_values: ArrayLike,
    settings: StabilityMapSettings | None = None,
    *,
    slip: Slip | None = None,
    slip_scales: ArrayLike | None = None,
    progress: bool = True,
    store: CheckpointStore | None = None,
    **shorthand: Any,
) -> StabilityMap:
    """Mean speed, Floquet multipliers and HB error over a grid of forcings.

    Parameters
    ----------
    params
        The sleigh.
    A_values
        Torque amplitudes [torque], finite, at least one (any order; swept in
        increasing ``|A|``, returned in the given order).
    Omega_values
        Forcing frequencies [rad/time], > 0, at least one.
    settings
        The mesh, the mapped balance and the accuracy contract
        (:class:`StabilityMapSettings`; default its defaults).
    slip
        The prescribed slip (12), or ``None`` for ``u_y = 0``.
    slip_scales
        Optional factors multiplying ``slip`` (a third grid axis, the slip amplitude);
        requires ``slip``. Default: ``[1.0]``.
    progress
        Show a tqdm progress bar over the rows.
    store
        Where finished rows are kept (under :data:`CHECKPOINT_KEY`), or None for no
        checkpoints: a map interrupted and called again with the same arguments and store
        resumes from it. The map never opens a file itself.
    **shorthand
        Fields of :class:`StabilityMapSettings` as keywords (``intervals=20``).

    Returns
    -------
    StabilityMap
        The dataset and its summary (:meth:`StabilityMap.summary`).

    Raises
    ------
    InvalidParameterError
        For bad arguments (also, naming ``store``, when its checkpoint belongs to a
        different map or cannot be read).
    AccuracyError
        With ``accuracy="raise"``, when a converged point's defect exceeds ``max_defect``.
    """
    st = resolve_settings(StabilityMapSettings, settings, shorthand, caller="stability_map")
    require("params", params, SleighParams)
    slip = resolve_slip(slip)
    A_arr = check_array("A_values", A_values, ndim=1, min_length=1)
    W_arr = check_array("Omega_values", Omega_values, ndim=1, min_length=1)
    if np.any(W_arr <= 0):
        raise InvalidParameterError("Omega_values", float(W_arr[W_arr <= 0][0]), "> 0 everywhere")
    if slip_scales is None:
        S_arr = np.array([1.0])
    else:
        if slip.is_homogeneous:
            raise InvalidParameterError(
                "slip_scales", slip_scales, "used only with a nonzero slip (its direction)"
            )
        S_arr = check_array("slip_scales", slip_scales, ndim=1, min_length=1)
    check_bool("progress", progress)
    if store is not None and not isinstance(store, CheckpointStore):
        raise InvalidParameterError("store", type(store).__name__, "a CheckpointStore or None")
    grid = _Grid(params, slip, S_arr, A_arr, W_arr)

    N = st.intervals
    arrays = _empty_arrays((S_arr.size, W_arr.size, A_arr.size), N)
    signature = _signature(grid, st)
    if store is not None:
        arrays = _load_checkpoint(store, signature, arrays)

    wall = _sweep(grid, st, arrays, store, signature, progress)
    _hb_errors(grid, st.hb_harmonics, N, arrays)
    elapsed = float(arrays["elapsed"][0] + time.perf_counter() - wall)

    attrs = {
        "intervals": N,
        "degree": st.degree,
        "scheme": st.scheme,
        "hb_harmonics": st.hb_harmonics,
    }
    result = StabilityMap(dataset=_dataset(grid, arrays, attrs | {"wall_time_s": elapsed}))
    if result.n_converged:
        above = int(np.sum(arrays["relative_defect"] > st.max_defect))
        enforce_accuracy(
            f"stability map ({above} of {result.n_converged} converged points)",
            result.accuracy,
            st.max_defect,
            st.accuracy,
            hint="more intervals or a higher degree resolve the orbits better",
        )
    return result


@dataclass(frozen=True)
class _Grid:
    """What a map is over: the sleigh, the slip direction and the three grid axes."""

    params: SleighParams
    slip: Slip
    S: np.ndarray
    A: np.ndarray
    W: np.ndarray


def _empty_arrays(shape: tuple[int, int, int], N: int) -> dict[str, np.ndarray]:
    """The map's result arrays over ``(slip_scale, Omega, A)``, unfilled."""
    nS, nW, _ = shape
    return {
        "converged": np.zeros(shape, bool),
        "u_c": np.full(shape, np.nan),
        "mean_speed": np.full(shape, np.nan),
        "spectral_radius": np.full(shape, np.nan),
        "mu_real": np.full((*shape, 2), np.nan),
        "mu_imag": np.full((*shape, 2), np.nan),
        "hb_error": np.full(shape, np.nan),
        "hb_mean_speed": np.full(shape, np.nan),
        "defect": np.full(shape, np.nan),
        "relative_defect": np.full(shape, np.nan),
        "iterations": np.full(shape, -1, np.int32),
        "mesh_u_x": np.full((*shape, N), np.nan),
        "mesh_omega": np.full((*shape, N), np.nan),
        "row_done": np.zeros((nS, nW), bool),
        "elapsed": np.zeros(1),
    }


def _sweep(
    grid: _Grid,
    st: StabilityMapSettings,
    arrays: dict[str, np.ndarray],
    store: CheckpointStore | None,
    signature: str,
    progress: bool,
) -> float:
    """Solve the rows not yet done (continuation along increasing ``|A|``), checkpointing
    each finished row; returns the wall clock at the last checkpoint."""
    slip, S_arr, A_arr, W_arr = grid.slip, grid.S, grid.A, grid.W
    nS, nW = S_arr.size, W_arr.size
    order = np.argsort(np.abs(A_arr), kind="stable")
    rows = [(s, j) for s in range(nS) for j in range(nW)]
    cold = st.collocation
    # a warm start that fails is retried from harmonic balance, so it need not be robust
    warm = dataclasses.replace(cold, robust=False)
    wall = time.perf_counter()
    bar = tqdm(
        total=len(rows),
        desc="stability map",
        unit="row",
        disable=not progress,
        initial=int(arrays["row_done"].sum()),
    )
    row_start: PeriodicOrbit | None = None
    try:
        for s, j in rows:
            if arrays["row_done"][s, j]:
                continue
            slip_s = Slip(A_y=S_arr[s] * slip.A_y, B_y=S_arr[s] * slip.B_y)
            prev = row_start
            for n_in_row, i in enumerate(order):
                torque = CosineTorque(A=float(A_arr[i]), Omega=float(W_arr[j]))
                orbit = _solve_point(grid.params, torque, slip_s, (cold, warm), prev)
                if orbit is None:
                    continue
                if n_in_row == 0:
                    row_start = orbit
                prev = orbit
                _record(arrays, (s, j, i), orbit)
            arrays["row_done"][s, j] = True
            if store is not None:
                arrays["elapsed"][0] += time.perf_counter() - wall
                wall = time.perf_counter()
                write_arrays(store, CHECKPOINT_KEY, arrays | {"signature": np.array(signature)})
            bar.update(1)
    finally:
        bar.close()
    return wall


def _dataset(grid: _Grid, arrays: dict[str, np.ndarray], attrs: dict[str, Any]) -> xr.Dataset:
    """The filled arrays, the bifurcation flags and the stability as an xarray Dataset."""
    import xarray as xr

    params, slip, S_arr, A_arr, W_arr = grid.params, grid.slip, grid.S, grid.A, grid.W
    N = attrs["intervals"]
    mu = arrays["mu_real"] + 1j * arrays["mu_imag"]
    ok = arrays["converged"]
    flags = bifurcation_flags(mu, ok)
    stable = ok & (arrays["spectral_radius"] < 1.0)
    # the slowest decay rate [1/time]: log(rho) / T, comparable across frequencies
    exponent = np.log(arrays["spectral_radius"]) * W_arr[None, :, None] / (2.0 * np.pi)
    dims = ("slip_scale", "Omega", "A")
    data: dict[str, tuple[tuple[str, ...], Any]] = {
        name: (dims, arrays[name])
        for name in (
            "converged",
            "u_c",
            "mean_speed",
            "spectral_radius",
            "hb_error",
            "hb_mean_speed",
            "defect",
            "relative_defect",
            "iterations",
        )
    }
    data |= {
        "mu_real": ((*dims, "multiplier"), arrays["mu_real"]),
        "mu_imag": ((*dims, "multiplier"), arrays["mu_imag"]),
        "mesh_u_x": ((*dims, "mesh"), arrays["mesh_u_x"]),
        "mesh_omega": ((*dims, "mesh"), arrays["mesh_omega"]),
        "max_floquet_exponent": (dims, exponent),
        "stable": (dims, stable),
    }
    data |= {name: (dims, flag) for name, flag in flags.items()}
    ds = xr.Dataset(
        data,
        coords={
            "slip_scale": S_arr,
            "Omega": W_arr,
            "A": A_arr,
            "multiplier": [0, 1],
            "mesh": np.arange(N),
        },
        attrs={
            **physical_fields(params, slip),
            **attrs,
        },
    )
    return ds


def _solve_point(
    params: SleighParams,
    torque: CosineTorque,
    slip: Slip,
    settings: tuple[CollocationSettings, CollocationSettings],
    prev: PeriodicOrbit | None,
) -> PeriodicOrbit | None:
    """Warm start from the neighbour; if that fails, from harmonic balance (and IPOPT).
    ``settings`` are the cold (robust) and the warm solve's."""
    cold, warm = settings
    if prev is not None:
        guess: PeriodicOrbit | np.ndarray = prev
        if prev.torque.A * torque.A < 0:
            guess = _mirrored(prev)  # A -> -A mirrors omega (exactly, without slip)
        try:
            return periodic_orbit(params, torque, warm, slip=slip, guess=guess)
        except ConvergenceError:
            pass
    try:
        return periodic_orbit(params, torque, cold, slip=slip)
    except ConvergenceError:
        return None


def _mirrored(orbit: PeriodicOrbit) -> np.ndarray:
    """The unknowns of ``orbit`` with ``omega`` negated (same mesh)."""
    Xi, Zi, _ = unknown_index(orbit.intervals, orbit.degree, orbit.dimension, orbit.heading)
    w = orbit.unknowns.copy()
    w[Xi[:, 1]] *= -1.0
    w[Zi[:, :, 1]] *= -1.0
    return w


def _record(arrays, idx, orbit: PeriodicOrbit) -> None:
    mu = orbit.multipliers
    arrays["converged"][idx] = True
    arrays["u_c"][idx] = orbit.u_c
    arrays["mean_speed"][idx] = orbit.mean_speed
    arrays["spectral_radius"][idx] = orbit.spectral_radius
    arrays["mu_real"][idx] = mu.real
    arrays["mu_imag"][idx] = mu.imag
    arrays["defect"][idx] = orbit.stats["defect"]
    arrays["relative_defect"][idx] = orbit.stats["relative_defect"]
    arrays["iterations"][idx] = orbit.stats["iterations"]
    arrays["mesh_u_x"][idx] = orbit.mesh_states[:-1, 0]
    arrays["mesh_omega"][idx] = orbit.mesh_states[:-1, 1]


def _hb_errors(grid: _Grid, K: int, N: int, arrays: dict[str, np.ndarray]) -> None:
    """HB over the whole grid at once (vectorized Newton, :mod:`.grid`), compared with the
    collocation orbits at their mesh points, the phases ``2 pi k / N`` for every ``Omega``."""
    params, slip, S_arr, A_arr, W_arr = grid.params, grid.slip, grid.S, grid.A, grid.W
    L = HarmonicLayout(K)
    Ux, _, Wb, _ = L.basis(2.0 * np.pi * np.arange(N) / N)
    for s, scale in enumerate(S_arr):
        slip_s = Slip(A_y=scale * slip.A_y, B_y=scale * slip.B_y)
        # the HB error is what is mapped here (hb_error): no contract on the HB itself
        hb = harmonic_balance_grid(
            params, A_arr, W_arr, slip=slip_s, harmonics=K, accuracy="ignore"
        )
        Z = hb["coefficients"].values.transpose(1, 0, 2)  # (Omega, A, coefficient)
        ok = hb["converged"].values.T
        hb_u = np.einsum("mc,jic->jim", Ux, Z[..., : 2 * K + 1])
        hb_w = np.einsum("mc,jic->jim", Wb, Z[..., 2 * K + 1 :])
        err = np.maximum(
            np.abs(hb_u - arrays["mesh_u_x"][s]).max(axis=-1),
            np.abs(hb_w - arrays["mesh_omega"][s]).max(axis=-1),
        )
        arrays["hb_error"][s] = np.where(ok & arrays["converged"][s], err, np.nan)
        arrays["hb_mean_speed"][s] = np.where(ok, hb["mean_speed"].values.T, np.nan)


def _signature(grid: _Grid, st: StabilityMapSettings) -> str:
    """A hash of everything a map's numbers depend on (a checkpoint of another map is
    refused)."""
    h = hashlib.sha256()
    key: list[Any] = [grid.params.to_dict(), grid.slip.to_dict()]
    key += [st.intervals, st.degree, st.scheme, st.hb_harmonics]
    h.update(json.dumps(key).encode())
    for arr in (grid.A, grid.W, grid.S):
        h.update(np.ascontiguousarray(arr, float).tobytes())
    return h.hexdigest()


def _load_checkpoint(
    store: CheckpointStore, signature: str, arrays: dict[str, np.ndarray]
) -> dict[str, np.ndarray]:
    """The arrays of the map's checkpoint in ``store``, or ``arrays`` if it has none."""
    # an unreadable blob (truncated, foreign) raises, naming the store, with the way out
    loaded = read_arrays(store, CHECKPOINT_KEY)
    if loaded is None:
        return arrays
    if "signature" not in loaded or any(k not in loaded for k in arrays):
        raise InvalidParameterError(
            "store",
            f"{store!r}[{CHECKPOINT_KEY!r}]",
            "a stability-map checkpoint (delete it to start over)",
        )
    if str(loaded["signature"]) != signature:
        raise InvalidParameterError(
            "store",
            f"{store!r}[{CHECKPOINT_KEY!r}]",
            "a checkpoint of the same map (same grid and settings; delete it to start over)",
        )
    if any(loaded[k].shape != arrays[k].shape for k in arrays):
        raise InvalidParameterError(
            "store",
            f"{store!r}[{CHECKPOINT_KEY!r}]",
            "a checkpoint of this map's shape (delete it to start over)",
        )
    return {k: loaded[k].copy() for k in arrays}
