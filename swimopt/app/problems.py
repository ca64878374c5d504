"""Problem files: TOML definitions of named problems, loaded into validated dataclasses.

A problem file has the top-level keys ``name``, ``kind``, ``description`` and
``reproduce`` (part of ``swimopt reproduce``), the optional tables ``[sleigh]``
(``m``, ``b``, ``c`` and ``I`` or ``alpha``), ``[forcing]`` (``A``, ``Omega``),
``[slip]`` (``A_y``, ``B_y``), ``[paper]`` (printed reference values), and one table
named after the kind with the kind's own settings (see :mod:`swimopt.runners`).
An unknown key or a bad value is a :class:`~swimopt.errors.ProblemFileError` that
names the file and the key.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import ProblemFileError
from ..sleigh.params import CosineTorque, SleighParams, Slip
from .runners.base import build_from_table

__all__ = ["PROBLEMS_DIR", "Problem", "load_problem", "problem_paths"]

TOP_KEYS = {"name", "kind", "description", "reproduce", "sleigh", "forcing", "slip", "paper"}
PROBLEMS_DIR = Path(__file__).resolve().parent.parent / "problems"


def default_problems_dir() -> Path:
    """``./problems`` when run from a checkout, else the one beside the package."""
    here = Path.cwd() / "problems"
    return here if here.is_dir() else PROBLEMS_DIR


@dataclass(frozen=True, kw_only=True)
class Problem:
    """A named problem.

    Attributes
    ----------
    name, kind, description
        Identity and what is computed (``kind`` selects the runner).
    path
        The file it came from.
    reproduce
        Whether ``swimopt reproduce`` runs it.
    sleigh, forcing, slip
        The physical set-up, where the kind has one.
    paper
        Printed reference values, by name.
    settings
        The kind's own validated settings.
    """

    name: str
    kind: str
    description: str
    path: Path
    reproduce: bool = False
    sleigh: SleighParams | None = None
    forcing: CosineTorque | None = None
    slip: Slip | None = None
    paper: dict[str, float] = field(default_factory=dict)
    settings: Any = None


def _table(doc: dict, key: str, path: Path) -> dict | None:
    if key not in doc:
        return None
    value = doc[key]
    if not isinstance(value, dict):
        raise ProblemFileError(path, key, "must be a table")
    return value


def load_problem(path: str | Path) -> Problem:
    """Read and validate a problem file.

    Parameters
    ----------
    path
        A ``.toml`` file, or the name of a problem in ``problems/``.

    Raises
    ------
    ProblemFileError
        For a missing file, invalid TOML, an unknown key or a bad value.
    """
    from .runners import runner_for

    path = Path(path)
    if not path.suffix and not path.exists():
        path = default_problems_dir() / f"{path}.toml"
    if not path.is_file():
        raise ProblemFileError(path, "", "no such file")
    try:
        doc = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ProblemFileError(path, "", f"invalid TOML: {exc}") from None
    for key in ("name", "kind"):
        if not isinstance(doc.get(key), str) or not doc[key]:
            raise ProblemFileError(path, key, "required, a non-empty string")
    kind = doc["kind"]
    try:
        runner = runner_for(kind)
    except KeyError as exc:
        raise ProblemFileError(path, "kind", str(exc.args[0])) from None
    unknown = set(doc) - TOP_KEYS - {kind}
    if unknown:
        raise ProblemFileError(path, sorted(unknown)[0], "unknown key")
    if not isinstance(doc.get("description", ""), str):
        raise ProblemFileError(path, "description", "must be a string")
    reproduce = doc.get("reproduce", False)
    if not isinstance(reproduce, bool):
        raise ProblemFileError(path, "reproduce", "must be true or false")
    sleigh = forcing = slip = None
    if (t := _table(doc, "sleigh", path)) is not None:
        sleigh = build_from_table(SleighParams, t, path, "sleigh")
    if (t := _table(doc, "forcing", path)) is not None:
        forcing = build_from_table(CosineTorque, t, path, "forcing")
    if (t := _table(doc, "slip", path)) is not None:
        slip = build_from_table(Slip, t, path, "slip")
    paper = _table(doc, "paper", path) or {}
    for k, v in paper.items():
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise ProblemFileError(path, f"paper.{k}", "must be a finite number")
    settings = runner.settings_from_table(_table(doc, kind, path) or {}, str(path))
    return Problem(
        name=doc["name"],
        kind=kind,
        description=doc.get("description", ""),
        path=path,
        reproduce=reproduce,
        sleigh=sleigh,
        forcing=forcing,
        slip=slip,
        paper={k: float(v) for k, v in paper.items()},
        settings=settings,
    )


def problem_paths(directory: str | Path | None = None) -> list[Path]:
    """The problem files of a folder (default: the project's ``problems/``), sorted."""
    return sorted(Path(directory or default_problems_dir()).glob("*.toml"))
