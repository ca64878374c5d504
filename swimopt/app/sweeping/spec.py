"""The grid of a sweep: its axes, the validated :class:`SweepSpec` and every point's problem."""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import math
import tomllib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..._validation import check_bool, check_int
from ...errors import InvalidParameterError, ProblemFileError
from ...sleigh.params import SleighParams
from ..runners.base import ProblemLike

__all__ = [
    "KIND",
    "MAX_POINTS",
    "GridAxis",
    "PointFunction",
    "SweepSettings",
    "SweepSpec",
    "make_spec",
]

#: the kind name of a sweep (a sweep's base problem cannot be one)
KIND = "sweep"
#: The most points one sweep may have (each point is a Dask task and a file in the store).
MAX_POINTS = 10_000
PointFunction = Callable[..., Mapping[str, Any]]
_TABLES = ("sleigh", "forcing", "slip")


@dataclass(frozen=True)
class GridAxis:
    """One axis of a sweep's grid.

    Attributes
    ----------
    key
        The dotted key into the base problem (``"forcing.A"``).
    name
        The dimension's name in the store (the key with ``.`` -> ``_``: ``"forcing_A"``).
    values
        The values, distinct.
    """

    key: str
    name: str
    values: tuple

    def to_dict(self) -> dict:
        return {"key": self.key, "name": self.name, "values": list(self.values)}


@dataclass(frozen=True, kw_only=True)
class SweepSpec:
    """A validated sweep: the base problem, the grid and every point's problem.

    Attributes
    ----------
    name
        The sweep's name.
    base
        The base problem.
    axes
        The grid, one axis per swept key (points in C order: the last axis varies fastest).
    problems
        The problem of every point, validated.
    quick
        Whether each point runs its base problem's quick version.
    retries
        Dask retries of a point whose task raises, before it is recorded as failed.
    path
        The sweep file (``None`` for a sweep built in Python).
    """

    name: str
    base: ProblemLike
    axes: tuple[GridAxis, ...]
    problems: tuple[ProblemLike, ...]
    quick: bool = False
    retries: int = 0
    path: Path | None = None

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(a.values) for a in self.axes)

    @property
    def n_points(self) -> int:
        return len(self.problems)

    def point(self, index: int) -> dict[str, Any]:
        """The swept values of point ``index``, by key."""
        ijk = np.unravel_index(index, self.shape)
        return {a.key: a.values[i] for a, i in zip(self.axes, ijk, strict=True)}

    def fingerprint(self, point_name: str = "") -> str:
        """A hash of everything that determines the points' results (checked on resume)."""
        text = json.dumps(
            {
                "axes": [a.to_dict() for a in self.axes],
                "base": repr(
                    (
                        self.base.kind,
                        self.base.sleigh,
                        self.base.forcing,
                        self.base.slip,
                        self.base.settings,
                    )
                ),
                "quick": self.quick,
                "point": point_name,
            },
            sort_keys=True,
            default=repr,
        )
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def _axis(key: str, values: Any, where: Path | str, label: str) -> GridAxis:
    if not isinstance(key, str) or not key or key.count(".") < 1:
        raise ProblemFileError(where, f"{label}.{key}", "a dotted key 'table.field'")
    if isinstance(values, str | bytes) or not isinstance(values, Sequence) or not values:
        raise ProblemFileError(where, f"{label}.{key}", "a non-empty list of values")
    vals = []
    for v in values:
        if isinstance(v, float) and not math.isfinite(v):
            raise ProblemFileError(where, f"{label}.{key}", f"finite values (got {v!r})")
        if not isinstance(v, bool | int | float | str):
            raise ProblemFileError(where, f"{label}.{key}", f"numbers or strings (got {v!r})")
        vals.append(v.item() if isinstance(v, np.generic) else v)
    if len(set(vals)) != len(vals):
        raise ProblemFileError(where, f"{label}.{key}", f"distinct values (got {vals})")
    return GridAxis(key=key, name=key.replace(".", "_"), values=tuple(vals))


def _sleigh_given(base: ProblemLike) -> str:
    """``"I"`` or ``"alpha"``: which one the base file gives (kept fixed when m or b is swept)."""
    with contextlib.suppress(OSError, tomllib.TOMLDecodeError):
        table = tomllib.loads(Path(base.path).read_text()).get("sleigh", {})
        if "I" in table:
            return "I"
    return "alpha"


def _replace_path(obj: Any, parts: list[str], value: Any, given: str) -> Any:
    """``obj`` with the field ``parts[0]`` (recursively ``parts[1:]``) set to ``value``."""
    name, rest = parts[0], parts[1:]
    if isinstance(obj, dict):
        if name not in obj:
            raise KeyError(name)
        return {**obj, name: _replace_path(obj[name], rest, value, given) if rest else value}
    if not dataclasses.is_dataclass(obj):
        raise KeyError(name)
    names = {f.name for f in dataclasses.fields(obj) if f.init}
    if name not in names:
        raise KeyError(name)
    new = _replace_path(getattr(obj, name), rest, value, given) if rest else value
    if isinstance(obj, SleighParams):
        # I and alpha are two views of one inertia: sweeping one drops the other; sweeping
        # m or b keeps the one the file gave fixed
        if name in ("I", "alpha"):
            drop = "alpha" if name == "I" else "I"
        else:
            drop = "alpha" if given == "I" else "I"
        changes: dict[str, Any] = {name: new, drop: None}
        return dataclasses.replace(obj, **changes)
    # is_dataclass narrows obj to instance-or-class; here it is an instance
    return dataclasses.replace(obj, **{name: new})  # type: ignore[type-var]


def _point_problem(base: ProblemLike, values: Mapping[str, Any], where, label: str) -> ProblemLike:
    given = _sleigh_given(base)
    problem = base
    for key, value in values.items():
        table, *parts = key.split(".")
        declared = tuple(base.runner.TABLES)  # the kind's further tables ([swimmer], [mpc], ...)
        if table in _TABLES:
            obj = getattr(problem, table)
        elif table == base.kind:
            obj = problem.settings
        elif table in declared:
            obj = problem.tables.get(table)
        else:
            tables = ", ".join([*_TABLES, base.kind, *declared])
            raise ProblemFileError(
                where,
                f"{label}.{key}",
                f"no table '{table}' in a {base.kind} problem "
                f"({base.path}); sweepable tables: {tables}",
            )
        if obj is None:
            raise ProblemFileError(where, f"{label}.{key}", f"{base.path} has no [{table}] table")
        try:
            new = _replace_path(obj, parts, value, given)
        except KeyError as exc:
            raise ProblemFileError(
                where, f"{label}.{key}", f"no key '{exc.args[0]}' in [{table}] of {base.path}"
            ) from None
        except (InvalidParameterError, TypeError) as exc:
            raise ProblemFileError(where, f"{label}.{key}", f"value {value!r}: {exc}") from None
        if table in _TABLES:
            changes: dict[str, Any] = {table: new}
        elif table == base.kind:
            changes = {"settings": new}
        else:
            changes = {"tables": {**problem.tables, table: new}}
        # a Problem (a dataclass) behind the protocol a runner receives
        problem = dataclasses.replace(problem, **changes)  # type: ignore[type-var]
    return problem


def make_spec(
    base: ProblemLike,
    grid: Mapping[str, Sequence],
    *,
    name: str | None = None,
    quick: bool = False,
    retries: int = 0,
    max_points: int = MAX_POINTS,
    path: Path | None = None,
    label: str = "grid",
) -> SweepSpec:
    """Validate a grid over a base problem and build every point's problem.

    Parameters
    ----------
    base
        The base problem (:func:`swimopt.app.sweeps.sweep_spec` also takes its file).
    grid
        Dotted key -> values (see the module docstring). Keys and values are checked against
        the base problem: every point is built and validated here, before anything runs.
    name
        The sweep's name (default ``<base>_sweep``).
    quick
        Run each point's quick version.
    retries
        Dask retries of a point whose task raises (0-10).
    max_points
        The most points allowed (at most :data:`MAX_POINTS`).
    path, label
        The sweep file and the table of the grid, for error messages.

    Raises
    ------
    ProblemFileError
        A key that the base problem does not have, a bad value, an empty grid or axis, or more
        than ``max_points`` points (naming the file and the key).
    """
    where = path or base.path
    if base.kind == KIND:
        raise ProblemFileError(where, "base", "a sweep's base problem cannot be a sweep")
    max_points = check_int("max_points", max_points, low=1, high=MAX_POINTS)
    retries = check_int("retries", retries, low=0, high=10)
    if not isinstance(grid, Mapping) or not grid:
        raise ProblemFileError(where, label, "an empty grid: give at least one key and values")
    axes = tuple(_axis(k, v, where, label) for k, v in grid.items())
    if len({a.name for a in axes}) != len(axes):
        raise ProblemFileError(where, label, "two keys give the same dimension name")
    n = math.prod(len(a.values) for a in axes)
    if n > max_points:
        raise ProblemFileError(where, label, f"{n} points, more than the limit of {max_points}")
    problems = []
    for ijk in np.ndindex(*(len(a.values) for a in axes)):
        values = {a.key: a.values[i] for a, i in zip(axes, ijk, strict=True)}
        problems.append(_point_problem(base, values, where, label))
    return SweepSpec(
        name=name or f"{base.name}_sweep",
        base=base,
        axes=axes,
        problems=tuple(problems),
        quick=bool(quick),
        retries=retries,
        path=Path(path) if path else None,
    )


def _grid(name: str, grid: object, where: Path | str) -> dict[str, tuple]:
    """A grid as given (a TOML table or a mapping): dotted key -> tuple of values."""
    if not isinstance(grid, Mapping) or not grid:
        raise ProblemFileError(where, f"sweep.{name}", "an empty grid: give at least one key")
    return {
        k: tuple(v) if isinstance(v, Sequence) and not isinstance(v, str | bytes) else v
        for k, v in grid.items()
    }


@dataclass(frozen=True, kw_only=True)
class SweepSettings:
    """Settings of a sweep (table ``[sweep]`` of a problem file of kind ``sweep``): its base
    problem and grid, validated once here (every point of both grids is built); the sweep of
    ``swimopt sweep`` and ``swimopt run`` alike
    (:meth:`~swimopt.app.sweeping.spec.SweepSettings.spec`).

    Parameters
    ----------
    base
        The base problem (from ``base = "file.toml"``, relative to the sweep file's folder, or
        the name of a problem in ``problems/``); not itself a sweep.
    grid
        ``[sweep.grid]``: dotted key -> list of values (stored as tuples).
    quick_grid
        ``[sweep.quick_grid]``: the grid of ``--quick`` runs; None: ``grid``.
    retries
        Dask retries of a point whose task raises, in [0, 10].
    max_points
        Upper bound on the points of each grid, in
        [1, :data:`~swimopt.app.sweeping.spec.MAX_POINTS`].
    name
        The sweep's name (a sweep file: its ``name``); None: ``<base>_sweep``.
    path
        The sweep file, for error messages; None for a sweep built in Python.
    quick
        Each point runs its base problem's quick version (the ``--quick`` transform,
        :meth:`~swimopt.app.sweeping.kind.SweepRunner.quick`, sets it with the quick grid).
    """

    base: ProblemLike
    grid: Mapping[str, Sequence[Any]]
    quick_grid: Mapping[str, Sequence[Any]] | None = None
    retries: int = 0
    max_points: int = MAX_POINTS
    name: str | None = None
    path: Path | None = None
    quick: bool = False

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        where: Path | str = self.path or getattr(self.base, "path", None) or "sweep"
        if self.path is not None:
            set_(self, "path", Path(self.path))
        set_(self, "retries", check_int("retries", self.retries, low=0, high=10))
        set_(self, "max_points", check_int("max_points", self.max_points, low=1, high=MAX_POINTS))
        set_(self, "quick", check_bool("quick", self.quick))
        set_(self, "grid", _grid("grid", self.grid, where))
        if self.quick_grid is not None:
            set_(self, "quick_grid", _grid("quick_grid", self.quick_grid, where))
            self._spec(self.quick_grid, "sweep.quick_grid")  # validate it now, before any run
        self.spec()

    def _spec(self, grid: Mapping[str, Sequence[Any]], label: str) -> SweepSpec:
        return make_spec(
            self.base,
            grid,
            name=self.name,
            quick=self.quick,
            retries=self.retries,
            max_points=self.max_points,
            path=self.path,
            label=label,
        )

    def spec(self) -> SweepSpec:
        """The validated sweep of :attr:`grid` (every point's problem built)."""
        return self._spec(self.grid, "sweep.grid")
