"""The runner contract of a problem kind (:class:`Runner`), what a runner returns, and the
helpers runners share for their settings tables."""

from __future__ import annotations

import dataclasses
import math
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import fields
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar, Protocol

from ...errors import InvalidParameterError, ProblemFileError
from ...torque import check_frequency
from ..plotting import pyplot, save_figure
from ..results import Comparison, RunOutput

if TYPE_CHECKING:  # the physical inputs a problem carries (types only)
    from ...sleigh.params import CosineTorque, SleighParams, Slip

__all__ = [
    "Comparison",
    "ForcingFrequency",
    "KindSettings",
    "ProblemLike",
    "RunOutput",
    "Runner",
    "build_from_table",
    "pyplot",
    "run_folder",
    "save_figure",
    "settings_from_table",
]


@dataclasses.dataclass(frozen=True)
class ForcingFrequency:
    """A ``[forcing]`` table without ``A``: the frequency of a method that chooses the torque
    (an optimal gait's waveform, the speed-tracking amplitude (18) of a turn).

    Parameters
    ----------
    Omega
        Angular frequency [rad/time], in ``(0, MAX_OMEGA]`` (as
        :class:`~swimopt.torque.CosineTorque`'s).
    """

    Omega: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "Omega", check_frequency("Omega", self.Omega))

    @property
    def period(self) -> float:
        """The forcing period ``T = 2 pi / Omega``."""
        return 2.0 * math.pi / self.Omega


class KindSettings(Protocol):
    """A kind's settings: an instance of its runner's ``Settings`` dataclass (what
    :attr:`swimopt.app.problems.Problem.settings` holds)."""

    __dataclass_fields__: ClassVar[dict[str, Any]]


class ProblemLike(Protocol):
    """What a runner receives: a :class:`swimopt.app.problems.Problem` (declared here, below
    the problems module, which needs the registry of runners)."""

    @property
    def name(self) -> str: ...
    @property
    def kind(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def path(self) -> Path: ...
    @property
    def sleigh(self) -> SleighParams | None: ...
    @property
    def forcing(self) -> CosineTorque | ForcingFrequency | None: ...
    @property
    def slip(self) -> Slip | None: ...
    @property
    def paper(self) -> dict[str, float]: ...
    @property
    def settings(self) -> Any: ...
    @property
    def tables(self) -> Mapping[str, Any]: ...
    @property
    def runner(self) -> Runner: ...


class Runner(ABC):
    """The contract of a problem kind: what ``swimopt run``, ``reproduce`` and ``sweep`` call.

    A kind is a subclass registered by name in :data:`swimopt.app.kinds.KINDS`. It declares
    its name (``KIND``, also the name of its settings table), its settings dataclass
    (``Settings``: frozen, validated in its constructor, documented in a numpydoc
    ``Parameters`` section, which the problem-file reference shows), the printed values its
    files may give under ``[paper]`` and the physical tables it needs, and implements
    :meth:`execute`. Everything else has a default.

    Attributes
    ----------
    KIND
        The kind's name.
    Settings
        The settings dataclass of the kind's table.
    PAPER_KEYS
        Printed value name -> ``"finite"``, ``"positive"`` or ``"nonnegative"`` (another key
        under ``[paper]`` is refused as a typo).
    NEEDS
        What a run needs of the physical tables: ``sleigh``, ``forcing`` (``A`` and ``Omega``),
        ``Omega`` (``[forcing]`` with ``Omega`` only: the method chooses the torque, so ``A``
        would be a dummy and is refused), ``slip``. :func:`~swimopt.app.problems.load_problem`
        checks the ``[forcing]`` table against it, naming ``forcing.A``.
    PROBLEM_KEYS
        Keys of the kind's table that name another problem file (a sweep's ``base``):
        :func:`~swimopt.app.problems.load_problem` loads each into a problem before
        :meth:`settings_from_table` sees the table.
    TABLES
        Further optional top-level tables of the kind's files, each the settings of another
        library method the kind also runs (e.g. ``[mpc]`` -> an MPC's settings dataclass):
        table name -> settings dataclass, mapped by field name like the kind's own table.
        :attr:`~swimopt.app.problems.Problem.tables` holds them (None where a file has no
        such table); :meth:`quick_tables` is their quick transform.

    Notes
    -----
    ``Settings`` is the library method's own settings dataclass (e.g.
    :class:`~swimopt.optimal.GaitSettings`), not a copy: the kind's table maps onto it by
    field name, and :meth:`execute` hands it to the library call unchanged.
    """

    KIND: ClassVar[str]
    Settings: ClassVar[type[Any]]
    PAPER_KEYS: ClassVar[Mapping[str, str]] = {}
    NEEDS: ClassVar[tuple[str, ...]] = ("sleigh", "forcing")
    PROBLEM_KEYS: ClassVar[tuple[str, ...]] = ()
    TABLES: ClassVar[Mapping[str, type[Any]]] = {}

    @classmethod
    def settings_from_table(cls, table: dict[str, Any], path: str) -> Any:
        """The validated ``Settings`` of the problem file's ``[KIND]`` table; unknown keys and
        bad values raise :class:`~swimopt.errors.ProblemFileError` naming ``KIND.key``."""
        return build_from_table(cls.Settings, table, path, cls.KIND)

    def quick(self, settings: Any) -> Any:
        """The settings of the ``--quick`` run (default: the same settings).

        A kind whose quick run is smaller says so here, as a transform of its settings,
        rather than with ``if quick`` branches in :meth:`execute`.
        """
        return settings

    def quick_tables(self, tables: Mapping[str, Any]) -> Mapping[str, Any]:
        """The :attr:`TABLES` settings of the ``--quick`` run (default: the same)."""
        return tables

    def run(
        self,
        problem: ProblemLike,
        out_dir: str | Path,
        *,
        quick: bool = False,
        progress: bool = True,
        resume: bool = False,
    ) -> RunOutput:
        """Run ``problem`` (its :meth:`Runner.quick` variant with ``quick``) into ``out_dir``.

        ``resume`` asks a kind with checkpoints to continue them (others ignore it).
        """
        if quick:
            settings = self.quick(problem.settings)
            tables = dict(self.quick_tables(problem.tables))
            if settings is not problem.settings or tables != dict(problem.tables):
                problem = dataclasses.replace(  # type: ignore[type-var]
                    problem, settings=settings, tables=tables
                )
        return self.execute(problem, Path(out_dir), quick=quick, progress=progress, resume=resume)

    @abstractmethod
    def execute(
        self, problem: ProblemLike, out_dir: Path, *, quick: bool, progress: bool, resume: bool
    ) -> RunOutput:
        """The run itself, on settings already transformed by :meth:`Runner.quick` (``quick`` only
        labels the output and names checkpoints)."""

    # -- the sweep hooks (swimopt.app.sweeping): each has a default -------------------------
    def sweep_warm(self) -> None:
        """On each worker before the first point: import what the points load lazily."""
        return None

    def sweep_cost(self, problem: ProblemLike, *, quick: bool) -> float | None:
        """A relative cost estimate of one point (points start longest first), or None."""
        return None

    def sweep_point(self, problem: ProblemLike, *, quick: bool) -> Mapping[str, Any] | None:
        """The numbers of one point without files, or None: the sweep then runs :meth:`run`
        into a temporary folder and keeps its summary's numbers."""
        return None

    def sweep_report(
        self, ds: Any, out_dir: Path, *, spec: Any = None
    ) -> tuple[dict[str, Path], str]:
        """Figures and a markdown section of a finished sweep's dataset ``ds`` (default: none)."""
        return {}, ""


def build_from_table(cls: type, table: dict[str, Any], path, key: str):
    """Build the dataclass ``cls`` from a problem file's ``[key]`` table.

    Unknown keys and values ``cls`` rejects become :class:`ProblemFileError`
    naming ``key.field``.
    """
    allowed = {f.name for f in fields(cls)}
    for name in table:
        if name not in allowed:
            raise ProblemFileError(
                path, f"{key}.{name}", f"unknown key (allowed: {', '.join(sorted(allowed))})"
            )
    try:
        return cls(**table)
    except InvalidParameterError as exc:
        raise ProblemFileError(path, f"{key}.{exc.name}", str(exc)) from None
    except TypeError as exc:
        raise ProblemFileError(path, key, str(exc)) from None


def settings_from_table(cls: type, table: dict[str, Any], path: str, kind: str):
    """The settings dataclass ``cls`` of a kind from the problem file's ``[kind]`` table."""
    return build_from_table(cls, table, path, kind)


def run_folder(problem, out_dir, *, needs: tuple[str, ...] = ("sleigh", "forcing")) -> Path:
    """Check that a problem has the tables a runner needs (``needs``); make ``out_dir``."""
    missing = [name for name in needs if getattr(problem, name) is None]
    if missing:
        tables = " and ".join(f"[{name}]" for name in needs)
        raise InvalidParameterError("problem", problem.name, f"a problem with {tables} tables")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    return out_dir
