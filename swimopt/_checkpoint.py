"""Checkpoint stores: where a long computation keeps its finished work (issue 20: library
functions compute; the caller decides where, and whether, anything is written).

A library function that can be interrupted and resumed (the stability map, the robustness
Monte Carlo, the free-swimming foil, the pipelines, the steering study) takes a
``store: CheckpointStore | None``. It reads and writes its finished work through the store by
key, and never opens a file itself. The app layer passes a :class:`DirectoryStore` in the run's
folder; a test or a notebook may pass a :class:`MemoryStore`, or None for no checkpoints.

A store holds named blobs (``read``/``write``: replaced atomically), append-only logs of
text records (``append``/``records``) and can drop a key (``delete``). :func:`write_json`,
:func:`read_json`, :func:`write_arrays` and :func:`read_arrays` are the formats the library
uses on top of it (strict JSON; ``.npz`` without pickles).
"""

from __future__ import annotations

import io
import json
import re
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from ._io import strict_json, write_bytes
from .errors import InvalidParameterError

__all__ = [
    "CheckpointStore",
    "DirectoryStore",
    "MemoryStore",
    "as_store",
    "read_arrays",
    "read_json",
    "write_arrays",
    "write_json",
]

_KEY = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,120}$")


def _check_key(key: str) -> str:
    if not isinstance(key, str) or not _KEY.match(key) or ".." in key:
        raise InvalidParameterError(
            "key", key, "a file-name-like key (letters, digits, '_', '-', '.'; <= 121 chars)"
        )
    return key


@runtime_checkable
class CheckpointStore(Protocol):
    """Where a resumable computation keeps its finished work, by key."""

    def read(self, key: str) -> bytes | None:
        """The blob stored under ``key``, or None."""
        ...

    def write(self, key: str, data: bytes) -> None:
        """Store ``data`` under ``key``, replacing the old blob atomically."""
        ...

    def append(self, key: str, record: str) -> None:
        """Append one line of text to the log ``key`` (durable when the call returns)."""
        ...

    def records(self, key: str) -> list[str]:
        """The lines of the log ``key`` (empty if none); a torn last line is dropped."""
        ...

    def delete(self, key: str) -> None:
        """Forget ``key`` (blob or log); nothing if absent."""
        ...


class DirectoryStore:
    """A :class:`CheckpointStore` in a folder: one file per key (created on first write).

    Parameters
    ----------
    root
        The folder (created when first written to).
    """

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)

    def __repr__(self) -> str:
        return f"DirectoryStore({str(self.root)!r})"

    def path(self, key: str) -> Path:
        """The file that holds ``key``."""
        return self.root / _check_key(key)

    def read(self, key: str) -> bytes | None:
        path = self.path(key)
        return path.read_bytes() if path.is_file() else None

    def write(self, key: str, data: bytes) -> None:
        path = self.path(key)
        path.parent.mkdir(parents=True, exist_ok=True)
        write_bytes(path, data)

    def append(self, key: str, record: str) -> None:
        if "\n" in record:
            raise InvalidParameterError("record", record[:40], "one line of text")
        path = self.path(key)
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("a", encoding="utf-8") as fh:
            fh.write(record + "\n")
            fh.flush()

    def records(self, key: str) -> list[str]:
        path = self.path(key)
        if not path.is_file():
            return []
        text = path.read_text(encoding="utf-8")
        lines = text.split("\n")
        # a log killed mid-write ends without its newline: that record never finished
        return [line for line in lines[:-1] if line]

    def delete(self, key: str) -> None:
        self.path(key).unlink(missing_ok=True)


class MemoryStore:
    """A :class:`CheckpointStore` in memory (tests, notebooks)."""

    def __init__(self) -> None:
        self.blobs: dict[str, bytes] = {}
        self.logs: dict[str, list[str]] = {}

    def read(self, key: str) -> bytes | None:
        return self.blobs.get(_check_key(key))

    def write(self, key: str, data: bytes) -> None:
        self.blobs[_check_key(key)] = bytes(data)

    def append(self, key: str, record: str) -> None:
        if "\n" in record:
            raise InvalidParameterError("record", record[:40], "one line of text")
        self.logs.setdefault(_check_key(key), []).append(record)

    def records(self, key: str) -> list[str]:
        return list(self.logs.get(_check_key(key), []))

    def delete(self, key: str) -> None:
        self.blobs.pop(key, None)
        self.logs.pop(key, None)


def as_store(
    store: CheckpointStore | str | Path | None, name: str = "store"
) -> CheckpointStore | None:
    """``store`` as a :class:`CheckpointStore`: a folder path becomes a
    :class:`DirectoryStore`; None stays None (no checkpoints)."""
    if store is None or isinstance(store, CheckpointStore):
        return store
    if isinstance(store, str | Path):
        return DirectoryStore(store)
    raise InvalidParameterError(name, type(store).__name__, "a CheckpointStore, a folder or None")


def write_json(store: CheckpointStore, key: str, data: Any) -> None:
    """Store ``data`` as strict JSON under ``key``."""
    store.write(key, strict_json(data).encode("utf-8"))


def read_json(store: CheckpointStore, key: str) -> Any | None:
    """The JSON stored under ``key``, or None; an unreadable blob raises
    :class:`~swimopt.errors.InvalidParameterError` naming the store and the key."""
    blob = store.read(key)
    if blob is None:
        return None
    try:
        return json.loads(blob.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise InvalidParameterError(
            "store", f"{store!r}[{key!r}]", "a readable checkpoint (delete it to start over)"
        ) from None


def write_arrays(store: CheckpointStore, key: str, arrays: dict[str, Any]) -> None:
    """Store named arrays under ``key`` (``.npz`` format, no pickles)."""
    buffer = io.BytesIO()
    named = {name: np.asarray(a) for name, a in arrays.items()}
    np.savez(buffer, **named)  # type: ignore[arg-type]  # numpy's stub mistypes **kwds
    store.write(key, buffer.getvalue())


def read_arrays(store: CheckpointStore, key: str) -> dict[str, np.ndarray] | None:
    """The arrays stored under ``key`` by :func:`write_arrays`, or None; an unreadable blob
    raises :class:`~swimopt.errors.InvalidParameterError` naming the store and the key."""
    blob = store.read(key)
    if blob is None:
        return None
    try:
        with np.load(io.BytesIO(blob), allow_pickle=False) as data:
            return {name: data[name] for name in data.files}
    except Exception:  # a truncated or foreign blob
        raise InvalidParameterError(
            "store", f"{store!r}[{key!r}]", "a readable checkpoint (delete it to start over)"
        ) from None
