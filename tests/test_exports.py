"""The flat public API: every name of ``swimopt.__all__`` resolves, ``from swimopt import *``
works, and ``import swimopt`` loads neither the app layer nor the groups whose import cost was
measured to matter (cvxpy, python-control, the panel method)."""

from __future__ import annotations

import subprocess
import sys

import swimopt


def test_every_name_of_all_resolves():
    missing = [name for name in swimopt.__all__ if not hasattr(swimopt, name)]
    assert missing == []
    assert len(set(swimopt.__all__)) == len(swimopt.__all__)


def test_star_import():
    namespace: dict = {}
    exec("from swimopt import *", namespace)
    assert set(swimopt.__all__) <= set(namespace)


def test_unknown_name_is_an_attribute_error():
    try:
        swimopt.no_such_name  # noqa: B018
    except AttributeError as exc:
        assert "no_such_name" in str(exc)
    else:
        raise AssertionError("no AttributeError")


def test_import_swimopt_leaves_the_app_and_the_lazy_groups_unloaded():
    code = (
        "import sys, swimopt; "
        "print(sorted(m for m in sys.modules if m.startswith(('swimopt.app', 'swimopt.foil')) "
        "or m in ('cvxpy', 'control', 'dask')))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    ).stdout.strip()
    assert out == "[]"
