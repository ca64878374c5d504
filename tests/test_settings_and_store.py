"""The shared rules of issue 20: settings objects with keyword shorthand
(:func:`swimopt._settings.resolve_settings`) and checkpoint stores
(:mod:`swimopt._checkpoint`)."""

import dataclasses

import numpy as np
import pytest

from swimopt._checkpoint import (
    DirectoryStore,
    MemoryStore,
    as_store,
    read_arrays,
    read_json,
    write_arrays,
    write_json,
)
from swimopt._settings import resolve_settings
from swimopt._validation import check_positive
from swimopt.errors import InvalidParameterError


@dataclasses.dataclass(frozen=True, kw_only=True)
class _Demo:
    tau_max: float
    harmonics: int = 5

    def __post_init__(self) -> None:
        object.__setattr__(self, "tau_max", check_positive("tau_max", self.tau_max))


def test_shorthand_replaces_fields_and_is_validated():
    base = _Demo(tau_max=2.0)
    assert resolve_settings(_Demo, None, {"tau_max": 1.0}, caller="f") == _Demo(tau_max=1.0)
    assert resolve_settings(_Demo, base, {}, caller="f") is base
    assert resolve_settings(_Demo, base, {"harmonics": 3}, caller="f").harmonics == 3
    with pytest.raises(InvalidParameterError, match="tau_max"):
        resolve_settings(_Demo, base, {"tau_max": -1.0}, caller="f")
    with pytest.raises(TypeError, match=r"'tau_mx'.*tau_max, harmonics"):
        resolve_settings(_Demo, base, {"tau_mx": 1.0}, caller="f")
    with pytest.raises(InvalidParameterError, match="settings"):
        resolve_settings(_Demo, {"tau_max": 1.0}, {}, caller="f")  # type: ignore[arg-type]


@pytest.mark.parametrize("kind", ["dir", "memory"])
def test_store_round_trips_blobs_logs_and_arrays(tmp_path, kind):
    store = DirectoryStore(tmp_path / "ck") if kind == "dir" else MemoryStore()
    assert store.read("a.json") is None and store.records("log") == []
    write_json(store, "a.json", {"x": 1.5, "bad": float("nan")})
    assert read_json(store, "a.json")["x"] == 1.5
    store.append("log", '{"i": 0}')
    store.append("log", '{"i": 1}')
    assert store.records("log") == ['{"i": 0}', '{"i": 1}']
    write_arrays(store, "z.npz", {"u": np.arange(3.0)})
    np.testing.assert_array_equal(read_arrays(store, "z.npz")["u"], [0.0, 1.0, 2.0])
    store.delete("log")
    assert store.records("log") == []
    with pytest.raises(InvalidParameterError, match="key"):
        store.write("../escape", b"")
    with pytest.raises(InvalidParameterError, match="record"):
        store.append("log", "two\nlines")


def test_directory_log_drops_a_torn_last_record(tmp_path):
    store = DirectoryStore(tmp_path)
    store.append("log", "done")
    with open(tmp_path / "log", "a") as fh:
        fh.write('{"half')  # killed mid-write
    assert store.records("log") == ["done"]


def test_unreadable_blob_raises_naming_the_key(tmp_path):
    store = MemoryStore()
    store.write("a.json", b"\xff{")
    with pytest.raises(InvalidParameterError, match=r"a\.json"):
        read_json(store, "a.json")
    store.write("z.npz", b"not npz")
    with pytest.raises(InvalidParameterError, match=r"z\.npz"):
        read_arrays(store, "z.npz")
    assert isinstance(as_store(tmp_path), DirectoryStore)
    assert as_store(None) is None
    with pytest.raises(InvalidParameterError, match="store"):
        as_store(3)  # type: ignore[arg-type]
