"""What a runner returns, and the helpers runners share for their settings tables."""

from __future__ import annotations

from dataclasses import fields
from pathlib import Path
from typing import Any

from ...errors import InvalidParameterError, ProblemFileError
from ..plotting import pyplot, save_figure
from ..results import Comparison, RunOutput

__all__ = [
    "Comparison",
    "RunOutput",
    "build_from_table",
    "pyplot",
    "run_folder",
    "save_figure",
    "settings_from_table",
]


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
