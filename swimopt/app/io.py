"""How the app layer writes files: the package's atomic writers and strict JSON
(:mod:`swimopt._io`, at ground level so that the library's own ``.save`` methods use them
too), and the output folder of a study (:func:`study_output`: ``studies/`` write through
these writers and :mod:`swimopt.app.plotting`, never with a JSON writer or a matplotlib
backend of their own)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from .._io import FILE_MODE, NON_FINITE_KEY, strict_json, write_bytes, write_json, write_text
from .._validation import check_bool, check_file_name, make_folder

__all__ = [
    "FILE_MODE",
    "NON_FINITE_KEY",
    "json_line",
    "strict_json",
    "study_output",
    "write_bytes",
    "write_json",
    "write_text",
]


def study_output(name: str, *, quick: bool = False, root: str | Path = "runs") -> Path:
    """The output folder of the study ``name``, made if missing.

    Parameters
    ----------
    name
        The study's folder name (a file name: no path separators).
    quick
        A quick run: the folder ``<name>_quick``, so that it never overwrites a full run's.
    root
        The folder of all runs (relative to the working directory by default).

    Returns
    -------
    Path
        ``root / name`` (or ``root / (name + "_quick")``).
    """
    name = check_file_name("name", name)
    quick = check_bool("quick", quick)
    return make_folder("root", Path(root) / (f"{name}_quick" if quick else name))


def json_line(data: Any, *, default: Any = None) -> str:
    """``data`` as one line of JSON, a record of an append-only JSON Lines cache (a study's
    finished samples; :meth:`swimopt._checkpoint.DirectoryStore.append` writes it).

    Unlike :func:`strict_json`, non-finite numbers stay ``NaN``/``Infinity``: the cache is
    read back by Python's :mod:`json`, which restores them, so a resumed run sees the values
    the first run computed. ``default`` converts objects JSON does not know.
    """
    return json.dumps(data, default=default)
