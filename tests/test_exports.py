"""The flat public API: every name of ``swimopt.__all__`` resolves, ``from swimopt import *``
works, and ``import swimopt`` loads neither the app layer nor the groups whose import cost was
measured to matter (cvxpy, python-control, the panel method)."""

from __future__ import annotations

import importlib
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


def _modules_after(code: str) -> set[str]:
    """The modules a fresh interpreter holds after running ``code``."""
    out = subprocess.run(
        [sys.executable, "-c", code + "; import sys; print(' '.join(sorted(sys.modules)))"],
        capture_output=True,
        text=True,
        check=True,
        timeout=120,
    ).stdout.split()
    return set(out)


HEAVY = ("cvxpy", "xarray", "dask", "matplotlib", "scipy", "control", "pandas")


def test_import_swimopt_imports_no_heavy_library_and_no_subpackage():
    # the cold-start budget (issue 22): every name of swimopt loads on first use
    loaded = _modules_after("import swimopt")
    assert not {m for m in loaded if m.split(".")[0] in HEAVY}
    assert not {m for m in loaded if m.startswith("swimopt.") and m != "swimopt._lazy"}


def test_a_periodic_orbit_needs_neither_scipy_nor_the_solver_stacks():
    # the orbit, its multipliers and its accuracy are numpy and CasADi (scipy's array-API
    # layer alone imports all of numpy's submodules: 0.3-0.5 s of a cold start here)
    loaded = _modules_after(
        "import swimopt as so; so.periodic_orbit(so.SleighParams(m=1, b=1, c=0.5, I=1), "
        "so.CosineTorque(A=1, Omega=1), slip=so.Slip(A_y=0.03, B_y=0.03))"
    )
    assert "casadi" in loaded and "swimopt.periodic.collocation" in loaded
    assert not {m for m in loaded if m.split(".")[0] in HEAVY}


def test_dir_lists_every_lazy_name_and_subpackages_keep_their_functions():
    assert set(swimopt.__all__) <= set(dir(swimopt))
    periodic = importlib.import_module("swimopt.periodic")
    sleigh = importlib.import_module("swimopt.sleigh")
    assert set(periodic.__all__) <= set(dir(periodic))
    # a submodule named like the function it defines: importing the module must not
    # rebind the package's name to it (the eager ``from .simulate import simulate`` did not)
    importlib.import_module("swimopt.sleigh.simulate")
    importlib.import_module("swimopt.periodic.continuation")
    assert callable(sleigh.simulate) and sleigh.simulate is swimopt.simulate
    assert callable(periodic.continuation)
    assert periodic.harmonic_balance is swimopt.harmonic_balance
