"""Fixtures of the panel-method tests.

The panel method does many small dense products per step; a multi-threaded BLAS on a shared
2-core machine makes them 5-10x slower. ``simulate_prescribed`` pins the bundled OpenBLAS to one
thread itself (``swimopt.foil._blas``); the variables below also cover direct calls of the
solver, but only if numpy has not been loaded yet (the top-level conftest may load it first).
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from pathlib import Path  # noqa: E402

import matplotlib  # noqa: E402
import pytest  # noqa: E402

matplotlib.use("Agg")


#: the digitized validation data, shipped with the tests (see tests/data/README.md)
VALIDATION_DIR = Path(__file__).resolve().parents[1] / "data" / "validation"


def validation_dir() -> Path:
    """The validation data: ``$SWIMOPT_VALIDATION_DIR`` if set, else ``tests/data/validation``."""
    env = os.environ.get("SWIMOPT_VALIDATION_DIR")
    return Path(env) if env else VALIDATION_DIR


@pytest.fixture(scope="session")
def validation() -> Path:
    """The validation data folder (in the repository: a missing folder is an error, not a skip)."""
    d = validation_dir()
    assert d.is_dir(), f"validation data not found at {d}"
    return d
