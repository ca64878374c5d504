"""The results of continuation: :class:`SpecialPoint`, :class:`Branch`, :class:`BifurcationCurve`.

All three are frozen. A :class:`Branch` holds its points in an xarray Dataset (dimension
``point``; the multipliers along ``multiplier``; the collocation unknowns along
``unknown``, so a branch can be resumed or switched from after loading), its special
points and the status saying why it ended.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._io import atomic_path, write_json
from .._validation import check_file_name
from ..errors import InvalidParameterError
from ..sleigh.params import CosineTorque, SleighParams, Slip
from .arclength import ContinuationProblem

if TYPE_CHECKING:
    import xarray as xr
    from matplotlib.figure import Figure

__all__ = ["BifurcationCurve", "Branch", "SpecialPoint"]

#: the special points' kinds: fold, branch point, period doubling, Neimark-Sacker (torus)
KINDS = ("LP", "BP", "PD", "NS")


@dataclass(frozen=True)
class SpecialPoint:
    """A located bifurcation on a branch.

    Attributes
    ----------
    kind
        ``"LP"`` (fold: a real multiplier at +1, the parameter turns back), ``"BP"``
        (branch point: a real multiplier at +1, the branch goes on; ``symmetry`` says
        whether it breaks the half-period symmetry, a pitchfork), ``"PD"`` (a
        multiplier at -1), ``"NS"`` (a complex pair on the unit circle).
    parameter, value
        The continuation parameter and its value at the point (located to
        ``locate_tol``).
    multipliers
        The Floquet multipliers there, by decreasing modulus.
    index
        The branch point after which it lies.
    u_c, turning_rate, mean_speed
        The orbit's mean ``u_x`` [length/time], mean ``omega`` [rad/time] and mean speed.
    symmetry
        ``"symmetry-breaking"``, ``"symmetric"`` (the critical eigenvector keeps the
        half-period symmetry) or ``"asymmetric orbit"`` (the orbit itself is not symmetric).
    half_map_eigenvalue
        The eigenvalue (real part) of the symmetric half-period map along the critical
        direction: -1 for a symmetry-breaking pitchfork, +1 for a symmetric fold; NaN
        for an asymmetric orbit.
    unknowns, tangent
        The collocation unknowns and the branch's unit tangent there (for switching).
    """

    kind: str
    parameter: str
    value: float
    multipliers: np.ndarray
    index: int
    u_c: float
    turning_rate: float
    mean_speed: float
    symmetry: str
    half_map_eigenvalue: float
    unknowns: np.ndarray = field(repr=False)
    tangent: np.ndarray = field(repr=False)

    def to_dict(self) -> dict[str, Any]:
        mu = np.asarray(self.multipliers)
        return {
            "kind": self.kind,
            "parameter": self.parameter,
            "value": self.value,
            "multipliers_real": [float(v) for v in mu.real],
            "multipliers_imag": [float(v) for v in mu.imag],
            "index": self.index,
            "u_c": self.u_c,
            "turning_rate": self.turning_rate,
            "mean_speed": self.mean_speed,
            "symmetry": self.symmetry,
            "half_map_eigenvalue": self.half_map_eigenvalue,
        }


def problem_attrs(problem: ContinuationProblem) -> dict[str, Any]:
    """The attributes that describe ``problem`` (JSON-ready; :func:`problem_from_attrs`)."""
    return {
        "parameter": problem.parameter,
        "params": json.dumps(problem.params.to_dict()),
        "torque": json.dumps(problem.torque.to_dict()),
        "slip": json.dumps(problem.slip.to_dict()),
        "intervals": problem.intervals,
        "degree": problem.degree,
        "scheme": problem.scheme,
        "offset": problem.offset,
        "periods": problem.periods,
    }


def problem_from_attrs(attrs: dict[str, Any]) -> ContinuationProblem:
    """The :class:`ContinuationProblem` saved in a branch's attributes."""
    sleigh = json.loads(attrs["params"])
    params = SleighParams(m=sleigh["m"], b=sleigh["b"], c=sleigh["c"], I=sleigh["I"])
    return ContinuationProblem(
        params,
        CosineTorque(**json.loads(attrs["torque"])),
        Slip(**json.loads(attrs["slip"])),
        str(attrs["parameter"]),
        int(attrs["intervals"]),
        int(attrs["degree"]),
        str(attrs["scheme"]),
        float(attrs.get("offset", 0.0)),
        int(attrs.get("periods", 1)),
    )


@dataclass(frozen=True)
class Branch:
    """A continued branch of periodic orbits.

    Attributes
    ----------
    problem
        The problem and mesh (:class:`~swimopt.periodic.arclength.ContinuationProblem`).
    dataset
        ``point``-indexed: ``parameter`` (the continuation parameter's value),
        ``period`` [time], ``u_c``, ``mean_speed`` [length/time], ``turning_rate``
        [rad/time], ``radius`` [length] (of the circle the gait swims; inf when straight),
        ``norm`` (RMS of ``(u_x, omega)``), ``mu_real``/``mu_imag`` (``multiplier``),
        ``spectral_radius``, ``stable``, ``step``, ``newton_iterations``, and the
        ``unknowns`` and ``tangent`` (``unknown``, ``tangent_component``).
    special_points
        Located bifurcations, in branch order.
    status
        Why the branch ended (a bound, ``max_points``, or a failed minimum step).
    wall_time_s
        Wall time of the continuation [s].
    """

    problem: ContinuationProblem
    dataset: xr.Dataset
    special_points: tuple[SpecialPoint, ...]
    status: str
    wall_time_s: float = 0.0

    @property
    def parameter(self) -> str:
        return self.problem.parameter

    @property
    def values(self) -> np.ndarray:
        """The parameter along the branch."""
        return np.asarray(self.dataset.parameter.values)

    def __len__(self) -> int:
        return int(self.dataset.sizes["point"])

    @property
    def multipliers(self) -> np.ndarray:
        """``(points, n)`` complex multipliers along the branch."""
        ds = self.dataset
        return np.asarray(ds.mu_real.values + 1j * ds.mu_imag.values)

    def points_of(self, kind: str) -> tuple[SpecialPoint, ...]:
        """The special points of one kind."""
        if kind not in KINDS:
            raise InvalidParameterError("kind", kind, f"one of {KINDS}")
        return tuple(sp for sp in self.special_points if sp.kind == kind)

    def orbit(self, i: int):
        """The :class:`~swimopt.periodic.collocation.PeriodicOrbit` of point ``i`` (re-solved
        from its stored unknowns: a few milliseconds)."""
        from .collocation import periodic_orbit

        if self.problem.offset != 0.0 or self.problem.periods != 1:
            raise InvalidParameterError(
                "branch",
                f"offset {self.problem.offset:g}, periods {self.problem.periods}",
                "offset 0 and periods 1 (PeriodicOrbit has neither a torque offset nor "
                "a doubled period)",
            )
        n = len(self)
        if not isinstance(i, int | np.integer) or not -n <= int(i) < n:
            raise InvalidParameterError("i", i, f"an integer in [-{n}, {n})")
        lam = float(self.values[i])
        params, torque, slip = self.problem.at(**{self.parameter: lam})
        return periodic_orbit(
            params,
            torque,
            slip=slip,
            intervals=self.problem.intervals,
            degree=self.problem.degree,
            scheme=self.problem.scheme,
            guess=np.asarray(self.dataset.unknowns.values[i]),
            tol=1e-10,
        )

    def summary(self) -> dict[str, Any]:
        v = self.values
        return {
            "parameter": self.parameter,
            "points": len(self),
            "range": [float(v.min()), float(v.max())],
            "status": self.status,
            "wall_time_s": self.wall_time_s,
            "special_points": [sp.to_dict() for sp in self.special_points],
        }

    def plot(self, ax=None, y: str = "mean_speed", **style):
        """The bifurcation diagram: ``y`` (a dataset variable) against the parameter;
        stable solid, unstable dashed, special points marked and labelled. Returns the
        figure."""
        import matplotlib.pyplot as plt

        if y not in self.dataset.data_vars or self.dataset[y].ndim != 1:
            raise InvalidParameterError("y", y, "a per-point variable of the dataset")
        if ax is None:
            fig, ax = plt.subplots(figsize=(6, 4))
        else:
            fig = ax.figure
        x, val = self.values, np.asarray(self.dataset[y].values, float)
        stable = np.asarray(self.dataset.stable.values, bool)
        color = style.pop("color", "k")
        for flag, ls in ((True, "-"), (False, "--")):
            masked = np.where(stable == flag, val, np.nan)
            # join each run to its neighbour so the line is continuous across a change
            edge = np.zeros_like(stable)
            edge[:-1] |= (stable[1:] == flag) & (stable[:-1] != flag)
            masked = np.where(edge, val, masked)
            ax.plot(x, masked, ls=ls, color=color, **style)
        for sp in self.special_points:
            yv = _special_value(sp, y, self)
            ax.plot(sp.value, yv, "o", color="C3", ms=5)
            ax.annotate(sp.kind, (sp.value, yv), textcoords="offset points", xytext=(4, 4))
        ax.set_xlabel(self.parameter)
        ax.set_ylabel(y)
        return fig

    def save(self, directory: str | Path, name: str = "branch") -> Path:
        """``<name>.nc`` (the dataset) and ``<name>.json`` (summary and special points)
        in ``directory``, each written atomically."""
        name = check_file_name("name", name)
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        ds = self.dataset.assign_attrs(status=self.status, wall_time_s=self.wall_time_s)
        with atomic_path(d / f"{name}.nc") as tmp:
            ds.to_netcdf(tmp)
        write_json(d / f"{name}.json", self.summary())
        with atomic_path(d / f"{name}_special.npz") as tmp:
            np.savez(tmp, **_special_arrays(self.special_points))  # type: ignore[arg-type]
        return d

    @classmethod
    def load(cls, directory: str | Path, name: str = "branch") -> Branch:
        """A branch written by :meth:`save`."""
        import xarray as xr

        name = check_file_name("name", name)
        d = Path(directory)
        if not (d / f"{name}.nc").is_file():
            raise InvalidParameterError("directory", str(d), f"a folder holding {name}.nc")
        with xr.open_dataset(d / f"{name}.nc") as ds:
            ds = ds.load()
        summary = json.loads((d / f"{name}.json").read_text())
        arrays = dict(np.load(d / f"{name}_special.npz"))
        points = [
            special_point(sp, arrays[f"w{i}"], arrays[f"t{i}"])
            for i, sp in enumerate(summary["special_points"])
        ]
        return cls(
            problem_from_attrs(ds.attrs),
            ds,
            tuple(points),
            summary["status"],
            float(summary["wall_time_s"]),
        )


def special_point(sp: dict[str, Any], unknowns: np.ndarray, tangent: np.ndarray) -> SpecialPoint:
    """The :class:`SpecialPoint` of its :meth:`SpecialPoint.to_dict` and its arrays."""
    mu = np.asarray(sp["multipliers_real"]) + 1j * np.asarray(sp["multipliers_imag"])
    return SpecialPoint(
        sp["kind"],
        sp["parameter"],
        sp["value"],
        mu,
        sp["index"],
        sp["u_c"],
        sp["turning_rate"],
        sp["mean_speed"],
        sp["symmetry"],
        sp["half_map_eigenvalue"],
        unknowns,
        tangent,
    )


def _special_value(sp: SpecialPoint, y: str, branch: Branch) -> float:
    if y in ("u_c", "turning_rate", "mean_speed"):
        return float(getattr(sp, y))
    return float(np.interp(sp.value, *_sorted(branch.values, branch.dataset[y].values)))


def _sorted(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    order = np.argsort(x)
    return np.asarray(x)[order], np.asarray(y, float)[order]


def _special_arrays(points) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for i, sp in enumerate(points):
        out[f"w{i}"], out[f"t{i}"] = sp.unknowns, sp.tangent
    return out


def branch_dataset(problem: ContinuationProblem, rows: list[dict], unknowns, tangents):
    """The Dataset of a branch from its per-point rows (dicts of scalars and ``mu``)."""
    import xarray as xr

    mu = np.array([r["mu"] for r in rows])
    scalars = [k for k in rows[0] if k != "mu"]
    data: dict[str, Any] = {k: ("point", np.array([r[k] for r in rows])) for k in scalars}
    rho = np.max(np.abs(mu), axis=1)
    data |= {
        "mu_real": (("point", "multiplier"), mu.real),
        "mu_imag": (("point", "multiplier"), mu.imag),
        "spectral_radius": ("point", rho),
        "stable": ("point", rho < 1.0),
        "unknowns": (("point", "unknown"), np.asarray(unknowns)),
        "tangent": (("point", "tangent_component"), np.asarray(tangents)),
    }
    return xr.Dataset(data, attrs=problem_attrs(problem))


@dataclass(frozen=True)
class BifurcationCurve:
    """A curve of special points in two parameters (a stability boundary).

    Attributes
    ----------
    kind
        The special point continued (``"BP"`` or ``"PD"``).
    parameters
        ``(first, second)``: the branch's parameter and the second one.
    first, second
        Their values along the curve.
    multipliers
        ``(points, n)`` multipliers along the curve.
    status
        Why the curve ended.
    """

    kind: str
    parameters: tuple[str, str]
    first: np.ndarray
    second: np.ndarray
    multipliers: np.ndarray
    status: str
    wall_time_s: float = 0.0

    def __len__(self) -> int:
        return int(self.first.size)

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "parameters": list(self.parameters),
            self.parameters[0]: self.first.tolist(),
            self.parameters[1]: self.second.tolist(),
            "multipliers_real": self.multipliers.real.tolist(),
            "multipliers_imag": self.multipliers.imag.tolist(),
            "status": self.status,
            "wall_time_s": self.wall_time_s,
        }

    def plot(self, ax=None, flags=None, **style) -> Figure:
        """The curve in the ``(first, second)`` plane; ``flags`` (a
        :class:`~swimopt.periodic.stability_map.StabilityMap`) draws its grid's crossing
        flags underneath. Returns the figure."""
        import matplotlib.pyplot as plt

        if ax is None:
            fig, ax = plt.subplots(figsize=(5, 4))
        else:
            fig = ax.figure
        if flags is not None:
            ds = flags.dataset.isel(slip_scale=0)
            AA, WW = np.meshgrid(ds.A.values, ds.Omega.values)
            for name, marker in (("fold", "s"), ("period_doubling", "^"), ("torus", "D")):
                f = np.asarray(ds[name].values, bool)
                if f.any():
                    ax.plot(
                        AA[f],
                        WW[f],
                        marker,
                        color="C1",
                        ms=4,
                        ls="none",
                        label=f"grid flag: {name}",
                    )
        style = {"color": "k", "lw": 1.5, "label": f"{self.kind} curve"} | style
        x, yv = self.first, self.second
        if self.parameters == ("Omega", "A"):
            x, yv = yv, x
        ax.plot(x, yv, **style)
        ax.set_xlabel("A" if "A" in self.parameters else self.parameters[0])
        ax.set_ylabel("Omega" if "Omega" in self.parameters else self.parameters[1])
        ax.legend(fontsize=8)
        return fig

    def save(self, directory: str | Path, name: str = "bifurcation_curve") -> Path:
        """``<name>.json`` (the curve and its multipliers) in ``directory``, atomically."""
        name = check_file_name("name", name)
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        write_json(d / f"{name}.json", self.to_dict())
        return d
