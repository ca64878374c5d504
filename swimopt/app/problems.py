"""Problem files: TOML definitions of named problems, loaded into validated dataclasses.

A problem file has the top-level keys ``name``, ``kind``, ``description`` and
``reproduce`` (part of ``swimopt reproduce``), the optional tables ``[sleigh]``
(``m``, ``b``, ``c`` and ``I`` or ``alpha``), ``[forcing]`` (``A``, ``Omega``; ``Omega``
alone for a kind whose method chooses the torque, as its runner's ``NEEDS`` says),
``[slip]`` (``A_y``, ``B_y``), ``[paper]`` (printed reference values), and one table
named after the kind with the kind's own settings (see :mod:`swimopt.app.runners`).
An unknown key or a bad value is a :class:`~swimopt.errors.ProblemFileError` that
names the file and the key.
"""

from __future__ import annotations

import importlib.resources
import importlib.util
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .._validation import check_bool, check_file_name, check_real
from ..errors import InvalidParameterError, ProblemFileError, SwimoptError
from ..sleigh.params import CosineTorque, SleighParams, Slip
from .kinds import KINDS, runner_for
from .runners.base import ForcingFrequency, KindSettings, Runner, build_from_table

__all__ = ["PROBLEMS_DIR", "Problem", "load_problem", "problem_paths"]

TOP_KEYS = {"name", "kind", "description", "reproduce", "sleigh", "forcing", "slip", "paper"}

_PAPER_LOW = {"finite": None, "positive": 0.0, "nonnegative": 0.0}


def _shipped_problems_dir() -> Path:
    """The paper's problem files: the package ``swimopt.problems`` of an installed swimopt
    (the top-level ``problems/`` mapped by setup.py), else the checkout's ``problems/``."""
    if importlib.util.find_spec("swimopt.problems") is not None:
        return Path(str(importlib.resources.files("swimopt.problems")))
    return Path(__file__).resolve().parents[2] / "problems"


PROBLEMS_DIR = _shipped_problems_dir()


def default_problems_dir() -> Path:
    """``./problems`` when run from a checkout, else the problems shipped with swimopt."""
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
        The physical set-up, where the kind has one (``forcing`` a
        :class:`~swimopt.app.runners.base.ForcingFrequency`, without ``A``, for a kind whose
        method chooses the torque).
    paper
        Printed reference values, by name.
    settings
        The kind's own validated settings (an instance of its runner's ``Settings``).
    tables
        The settings of the further tables the kind declares
        (:attr:`~swimopt.app.runners.base.Runner.TABLES`): name -> instance, or None where
        the file has no such table.
    """

    name: str
    kind: str
    description: str
    path: Path
    reproduce: bool = False
    sleigh: SleighParams | None = None
    forcing: CosineTorque | ForcingFrequency | None = None
    slip: Slip | None = None
    paper: dict[str, float] = field(default_factory=dict)
    settings: KindSettings | None = None  # a KINDS[kind].Settings (checked)
    tables: dict[str, Any] = field(default_factory=dict)  # KINDS[kind].TABLES (checked)

    def __post_init__(self) -> None:
        # the name becomes a folder under runs/: a plain file name, never a path out of it
        check_file_name("name", self.name)
        for key in ("kind", "description"):
            if not isinstance(getattr(self, key), str):
                raise InvalidParameterError(key, getattr(self, key), "a string")
        if self.kind not in KINDS:  # it selects a module: never a path ("../../x")
            raise InvalidParameterError("kind", self.kind, f"one of {', '.join(sorted(KINDS))}")
        if not isinstance(self.path, str | Path):
            raise InvalidParameterError("path", self.path, "a file path")
        object.__setattr__(self, "path", Path(self.path))
        check_bool("reproduce", self.reproduce)
        kinds = (
            ("sleigh", (SleighParams,)),
            ("forcing", (CosineTorque, ForcingFrequency)),
            ("slip", (Slip,)),
        )
        for key, classes in kinds:
            value = getattr(self, key)
            if value is not None and not isinstance(value, classes):
                names = " or a ".join(c.__name__ for c in classes)
                raise InvalidParameterError(key, value, f"a {names} or None")
        if not isinstance(self.paper, dict):
            raise InvalidParameterError("paper", self.paper, "a dict of printed values")
        expected = KINDS[self.kind].Settings
        if self.settings is not None and not isinstance(self.settings, expected):
            raise InvalidParameterError(
                "settings", self.settings, f"a {expected.__qualname__} of kind {self.kind}"
            )
        declared = KINDS[self.kind].TABLES
        if not isinstance(self.tables, dict):
            raise InvalidParameterError("tables", self.tables, "a dict of settings")
        for name, value in self.tables.items():
            if name not in declared:
                allowed = ", ".join(sorted(declared)) or "none"
                raise InvalidParameterError(
                    f"tables.{name}", value, f"a table of kind {self.kind} ({allowed})"
                )
            if value is not None and not isinstance(value, declared[name]):
                raise InvalidParameterError(
                    f"tables.{name}", value, f"a {declared[name].__qualname__} or None"
                )
        known = KINDS[self.kind].PAPER_KEYS
        for k, v in self.paper.items():
            if k not in known:
                allowed = ", ".join(sorted(known)) or "none"
                raise InvalidParameterError(
                    f"paper.{k}", v, f"a printed value of kind {self.kind} ({allowed})"
                )
            low = _PAPER_LOW[known[k]]
            check_real(f"paper.{k}", v, low=low, low_open=known[k] == "positive")

    @property
    def runner(self) -> Runner:
        """The runner of the problem's kind (:data:`swimopt.app.kinds.KINDS`)."""
        return runner_for(self.kind)


def _table(doc: dict, key: str, path: Path) -> dict | None:
    if key not in doc:
        return None
    value = doc[key]
    if not isinstance(value, dict):
        raise ProblemFileError(str(path), key, "must be a table")
    return value


#: problem files larger than this are rejected unread (the paper's are about 2 KB)
MAX_FILE_BYTES = 1_000_000


#: the longest list a problem file may hold (a mesh-size or harmonics list has a handful;
#: a 100,000-item list ran without end); raise it for a legitimately longer one
MAX_LIST_ITEMS = 1000


#: the deepest nesting of tables and lists a problem file may hold (the paper's have 2;
#: a 5,000-deep one gave RecursionError, an internal error)
MAX_NESTING = 20


def _check_list_sizes(value, path: Path, key: str = "", depth: int = 0) -> None:
    """A ProblemFileError naming the first list longer than :data:`MAX_LIST_ITEMS` or
    the first value nested deeper than :data:`MAX_NESTING`."""
    if depth > MAX_NESTING:
        raise ProblemFileError(str(path), key, f"nested deeper than {MAX_NESTING} levels")
    if isinstance(value, dict):
        for k, v in value.items():
            _check_list_sizes(v, path, f"{key}.{k}" if key else str(k), depth + 1)
    elif isinstance(value, list):
        if len(value) > MAX_LIST_ITEMS:
            raise ProblemFileError(
                str(path),
                key,
                f"a list of {len(value)} items, more than {MAX_LIST_ITEMS} "
                "(raise swimopt.app.problems.MAX_LIST_ITEMS for a longer one)",
            )
        for i, v in enumerate(value):
            _check_list_sizes(v, path, f"{key}[{i}]", depth + 1)


def _read_toml(path: Path) -> dict:
    """The TOML document of ``path``; a clear ProblemFileError for an oversized file,
    undecodable bytes or invalid TOML."""
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise ProblemFileError(
                str(path), "", f"{size} bytes, more than a problem file's {MAX_FILE_BYTES}"
            )
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ProblemFileError(
            str(path), "", f"not UTF-8 text (byte {exc.start}: {exc.object[exc.start]:#04x})"
        ) from None
    except OSError as exc:
        raise ProblemFileError(str(path), "", f"cannot be read ({exc.strerror})") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ProblemFileError(str(path), "", f"invalid TOML: {exc}") from None
    except RecursionError:  # tomllib parses nested arrays and inline tables recursively
        raise ProblemFileError(
            str(path), "", f"nested deeper than {MAX_NESTING} levels (too deep to parse)"
        ) from None
    _check_list_sizes(doc, path)
    return doc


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
    path = Path(path)
    if not path.suffix and not path.exists():
        path = default_problems_dir() / f"{path}.toml"
    if not path.is_file():
        raise ProblemFileError(str(path), "", "no such file")
    doc = _read_toml(path)
    for key in ("name", "kind"):
        if not isinstance(doc.get(key), str) or not doc[key]:
            raise ProblemFileError(str(path), key, "required, a non-empty string")
    try:
        # the name becomes the run's folder: one plain component, never a path out of runs/
        check_file_name("name", doc["name"])
    except InvalidParameterError as exc:
        raise ProblemFileError(str(path), "name", str(exc)) from None
    kind = doc["kind"]
    try:
        runner = runner_for(kind)
    except KeyError as exc:
        raise ProblemFileError(str(path), "kind", str(exc.args[0])) from None
    unknown = set(doc) - TOP_KEYS - {kind} - set(runner.TABLES)
    if unknown:
        raise ProblemFileError(str(path), sorted(unknown)[0], "unknown key")
    if not isinstance(doc.get("description", ""), str):
        raise ProblemFileError(str(path), "description", "must be a string")
    reproduce = doc.get("reproduce", False)
    if not isinstance(reproduce, bool):
        raise ProblemFileError(str(path), "reproduce", "must be true or false")
    sleigh = forcing = slip = None
    if (t := _table(doc, "sleigh", path)) is not None:
        sleigh = build_from_table(SleighParams, t, path, "sleigh")
    if (t := _table(doc, "forcing", path)) is not None:
        forcing = _forcing(runner, t, path)
    if (t := _table(doc, "slip", path)) is not None:
        slip = build_from_table(Slip, t, path, "slip")
    paper = _table(doc, "paper", path) or {}
    for k, v in paper.items():
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise ProblemFileError(str(path), f"paper.{k}", "must be a finite number")
    table = _nested_problems(runner, _table(doc, kind, path) or {}, path)
    settings = runner.settings_from_table(table, str(path))
    tables: dict[str, Any] = {}
    for name, cls in runner.TABLES.items():
        t = _table(doc, name, path)
        tables[name] = None if t is None else build_from_table(cls, t, path, name)
    try:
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
            tables=tables,
        )
    except InvalidParameterError as exc:  # the [paper] values: name the file and key
        raise ProblemFileError(str(path), exc.name, str(exc)) from None


def _forcing(runner: Runner, table: dict, path: Path) -> CosineTorque | ForcingFrequency:
    """The ``[forcing]`` table: a :class:`CosineTorque` for a kind that runs the given torque
    (``NEEDS`` ``forcing``), the frequency alone for one whose method chooses the torque
    (``NEEDS`` ``Omega``): there ``A`` would be a dummy, so it is refused, as its absence is
    where the kind needs it."""
    if "Omega" in runner.NEEDS:
        if "A" in table:
            raise ProblemFileError(
                str(path),
                "forcing.A",
                f"not used by kind {runner.KIND}: its method chooses "
                "the torque (give [forcing] Omega only)",
            )
        return build_from_table(ForcingFrequency, table, path, "forcing")
    if "forcing" in runner.NEEDS and "A" not in table:
        raise ProblemFileError(
            str(path), "forcing.A", f"required by kind {runner.KIND} (the torque amplitude)"
        )
    return build_from_table(CosineTorque, table, path, "forcing")


def _nested_problem(path: Path, key: str, name: Any) -> Problem:
    """The problem file named by ``key`` (``kind.base``) of the file ``path``: a file of its
    own folder (with or without ``.toml``) or a shipped problem's name, loaded."""
    if not isinstance(name, str) or not name:
        raise ProblemFileError(str(path), key, "required: a problem file or name")
    # reads are confined like writes: a file of the file's own folder or a shipped
    # problem, never a path out of them (``../x.toml``, ``/etc/...``, a symlink out)
    try:
        check_file_name(key, name)
    except InvalidParameterError as exc:
        raise ProblemFileError(str(path), key, str(exc)) from None
    here, shipped = path.parent, default_problems_dir()
    candidates = [here / name, here / f"{name}.toml", shipped / f"{name}.toml"]
    found = next((p for p in candidates if p.is_file()), None)
    if found is None:
        raise ProblemFileError(str(path), key, f"no such problem file '{name}'")
    if found.resolve().parent not in (here.resolve(), shipped.resolve()):
        raise ProblemFileError(str(path), key, f"'{name}' leads out of the sweep's folder (a link)")
    if found.resolve() == path.resolve():
        raise ProblemFileError(str(path), key, "a sweep cannot be its own base")
    try:
        return load_problem(found)
    except SwimoptError as exc:
        raise ProblemFileError(str(path), key, f"the base problem is invalid: {exc}") from None


def _nested_problems(runner: Runner, table: dict, path: Path) -> dict:
    """The kind's table with each key of its runner's ``PROBLEM_KEYS`` (a sweep's ``base``)
    loaded into a :class:`Problem`: the runner then needs no problem loader of its own."""
    if not runner.PROBLEM_KEYS:
        return table
    loaded = {
        k: _nested_problem(path, f"{runner.KIND}.{k}", table.get(k)) for k in runner.PROBLEM_KEYS
    }
    return {**table, **loaded}


def problem_paths(directory: str | Path | None = None) -> list[Path]:
    """The problem files of a folder (default: the project's ``problems/``), sorted."""
    return sorted(Path(directory or default_problems_dir()).glob("*.toml"))
