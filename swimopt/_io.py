"""How swimopt writes files: atomically, and JSON strictly.

Every file the runners, the reports and the results' ``.save`` methods write goes through
:func:`write_text`, :func:`write_bytes` or :func:`write_json`: the content goes to a
temporary file in the same folder, is flushed and fsynced, and replaces the target with
:func:`os.replace`, so a killed run leaves either the old file or the new one, never half of
one. JSON is written with ``allow_nan=False``: a NaN or infinite number becomes ``null`` and
its place is listed under the key ``"_non_finite"`` (e.g. ``{"settle_time": "inf"}``), so
strict parsers read every file and nothing is lost silently.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "FILE_MODE",
    "NON_FINITE_KEY",
    "atomic_path",
    "jsonable_items",
    "strict_json",
    "write_bytes",
    "write_json",
    "write_text",
]

#: the process's umask (read once: os.umask can only be read by setting it)
_UMASK = os.umask(0)
os.umask(_UMASK)
#: the mode an ordinary ``open(path, "w")`` gives a new file
FILE_MODE = 0o666 & ~_UMASK

#: the key under which :func:`write_json` lists the non-finite numbers it wrote as null
NON_FINITE_KEY = "_non_finite"


def write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file in the same folder, fsync,
    :func:`os.replace`); the folder must exist."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            # mkstemp makes the file private (0600): give it the permissions an ordinary
            # open() would, so reports are as readable as any other file the user writes
            os.fchmod(fh.fileno(), FILE_MODE)
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path in ``path``'s folder (same suffix) for a writer that takes a file name
    (``np.savetxt``, ``np.savez``, ``to_netcdf``, ``savefig``); when the block ends without an
    exception the file is fsynced, given an ordinary file's mode and moved onto ``path`` with
    :func:`os.replace`; otherwise it is removed and ``path`` is untouched."""
    path = Path(path)
    fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=path.suffix)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.chmod(tmp, FILE_MODE)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text(path: str | Path, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically (see :func:`write_bytes`)."""
    return write_bytes(path, text.encode("utf-8"))


def _plain(value: Any, where: str, notes: dict[str, str], default=None) -> Any:
    """``value`` as JSON-ready Python with non-finite floats replaced by None (noted);
    ``default`` converts what is not JSON (as in :func:`json.dumps`)."""
    if isinstance(value, Mapping):
        return {
            str(k): _plain(v, f"{where}.{k}" if where else str(k), notes, default)
            for k, v in value.items()
        }
    if isinstance(value, list | tuple):
        return [_plain(v, f"{where}[{i}]", notes, default) for i, v in enumerate(value)]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist(), where, notes, default)
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        v = float(value)
        if not math.isfinite(v):
            notes[where] = str(v)
            return None
        return v
    if isinstance(value, complex | np.complexfloating):
        return _plain([value.real, value.imag], where, notes)
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, Path):
        return str(value)
    if default is not None:
        return _plain(default(value), where, notes)
    raise TypeError(f"{where or 'value'}: {type(value).__name__} is not JSON-serializable")


def strict_json(data: Any, *, default=None) -> str:
    """``data`` as indented, strictly valid JSON (no NaN or Infinity).

    Non-finite numbers become ``null``; if there are any and ``data`` is a mapping, their
    places are listed under :data:`NON_FINITE_KEY`. ``default`` converts objects JSON does
    not know (e.g. ``str``), as in :func:`json.dumps`.
    """
    notes: dict[str, str] = {}
    plain = _plain(data, "", notes, default)
    if notes and isinstance(plain, dict):
        plain[NON_FINITE_KEY] = notes
    return json.dumps(plain, indent=2, allow_nan=False)


def write_json(path: str | Path, data: Any, *, default=None) -> Path:
    """Write ``data`` as strict JSON (:func:`strict_json`) to ``path``, atomically."""
    return write_text(path, strict_json(data, default=default))


def jsonable_items(mapping: Mapping[str, Any]) -> dict[str, Any]:
    """The entries of ``mapping`` that :func:`json.dumps` can write, in order.

    A result's ``stats`` mixes numbers and text with solver objects (a CasADi Function, a
    scipy result); its ``to_dict`` keeps what JSON can hold and drops the rest. A value that
    is not serializable (``TypeError``) or holds a circular reference (``ValueError``) is left
    out; NaN and inf are kept (:func:`write_json` writes them as null and lists them).
    """
    out = {}
    for key, value in mapping.items():
        try:
            json.dumps(value)
        except (TypeError, ValueError):
            continue
        out[key] = value
    return out
