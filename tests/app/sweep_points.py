"""Test-only point functions of the sweep tests (importable by the Dask workers).

:func:`hb_point` is a cheap harmonic balance of the sleigh made slow by ``delay`` seconds, and
logs every start and end of a computation (``log``: one line each, appended: small appends are
atomic on a local file system) so that the tests can count computations independently of the
store.
"""

from __future__ import annotations

import os
import time
import uuid

from swimopt.errors import ConvergenceError
from swimopt.periodic import harmonic_balance


def hb_point(problem, *, quick=False, delay=0.0, log=None, tag="", fail_A=None):
    """The K = 3 harmonic balance: mean u_x, first harmonics and the mean speed (18)."""
    A, Omega = problem.forcing.A, problem.forcing.Omega
    me = uuid.uuid4().hex[:8]
    if log is not None:
        with open(log, "a") as f:
            f.write(f"start {me} {os.getpid()} {A!r} {Omega!r} {tag}\n")
    if fail_A is not None and A == fail_A:
        raise ConvergenceError("test failure", status="forced", hint="none")
    time.sleep(delay)
    lc = harmonic_balance(problem.sleigh, problem.forcing, slip=problem.slip, harmonics=3)
    out = {
        "u_c": lc.u_c,
        "A_x": lc.A_x,
        "B_x": lc.B_x,
        "A_w": lc.A_w,
        "B_w": lc.B_w,
        "mean_speed": lc.mean_speed,
        "coefficients": (("coefficient",), lc.coefficients),
    }
    if log is not None:
        with open(log, "a") as f:
            f.write(f"end {me} {os.getpid()} {A!r} {Omega!r} {tag}\n")
    return out


BASE_TOML = """
name = "sweep_test_base"
kind = "limit_cycle"
description = "the sleigh of Fig. 2 (base problem of the sweep tests)"

[sleigh]
m = 1.0
b = 1.0
c = 0.5
I = 1.0

[forcing]
A = 1.0
Omega = 1.0

[limit_cycle]
periods = 20
harmonics = 3
"""

GRID = {"forcing.A": [0.5, 1.0, 1.5, 2.0], "forcing.Omega": [0.8, 1.2]}


def write_base(directory) -> str:
    """Write the base problem into ``directory``; its path."""
    path = os.path.join(directory, "base.toml")
    with open(path, "w") as f:
        f.write(BASE_TOML)
    return path


def read_log(log):
    """``[(event, id, pid, A, Omega, tag)]`` of a computation log."""
    rows = []
    if not os.path.exists(log):
        return rows
    with open(log) as f:
        for line in f:
            parts = line.split()
            if line.endswith("\n") and len(parts) >= 5:
                tag = parts[5] if len(parts) > 5 else ""
                rows.append(
                    (parts[0], parts[1], int(parts[2]), float(parts[3]), float(parts[4]), tag)
                )
    return rows


def uneven_point(problem, *, quick=False, at=(0.5, 0.8), slow=4.0, fast=0.3):
    """A point that sleeps ``slow`` seconds at ``(A, Omega) == at`` and ``fast`` elsewhere."""
    here = (problem.forcing.A, problem.forcing.Omega) == tuple(at)
    time.sleep(slow if here else fast)
    return {"A": problem.forcing.A, "pid": float(os.getpid())}


def one_term_point(problem, *, quick=False):
    """The one-term harmonic balance (its accuracy contract warns where it is poor)."""
    lc = harmonic_balance(problem.sleigh, problem.forcing, slip=problem.slip, harmonics=1)
    return {"u_c": lc.u_c, "ode_residual": lc.accuracy}
