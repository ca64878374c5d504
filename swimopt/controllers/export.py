"""C export of a :class:`~swimopt.controllers.realtime.RealTimeMPC`: no Python, no CasADi
library at run time.

:func:`export_controller` writes a folder with

* ``rti_functions.c/.h``: CasADi's code generation of the controller's Functions (the
  preparation, the feedback with the ``qrqp`` QP solver, the first guess, the RK4
  prediction), self-contained C that includes only the C standard library;
* ``swimopt_rti.c/.h``: the real-time step around them, the same bookkeeping as
  :meth:`RealTimeMPC.command` line for line (history window, shift, prediction, the
  line-searched SQP at the first sample, failure count), with static memory only and the
  controller's constants (sleigh, weights, limits, schedule) written in as literals;
* ``harness.c``: reads ``t u_x omega x y theta`` lines on stdin, writes the torque and the
  step's times; ``Makefile`` and ``README.md`` with the one-line build command.

:func:`build_shared` compiles the folder to a shared library for ctypes, cached on disk
under the user cache folder, keyed by a hash of the sources and the command.
"""

from __future__ import annotations

import hashlib
import math
import os
import shutil
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path
from string import Template

import casadi as ca

from .._symbolic import SLEIGH
from ..errors import InvalidParameterError, SwimoptError
from ._ccache import CFLAGS, cache_root
from .realtime import SQP_STEP_TOL, VIOLATION_TOL, RealTimeMPC, _build

__all__ = ["CFLAGS", "ExportedController", "build_shared", "export_controller"]

SOURCES = ("swimopt_rti.c", "rti_functions.c")
_HERE = Path(__file__).with_name("export_templates")


@dataclass(frozen=True)
class ExportedController:
    """The files :func:`export_controller` wrote.

    Attributes
    ----------
    folder
        The export folder.
    files
        The files written, relative to ``folder``.
    build_command
        The one-line build command of the harness (run in ``folder``).
    """

    folder: Path
    files: tuple[str, ...]
    build_command: str


def _literal(x: float) -> str:
    """A C double literal that round-trips exactly."""
    x = float(x)
    if math.isinf(x):
        return "HUGE_VAL" if x > 0 else "(-HUGE_VAL)"  # <math.h>: a constant expression
    if math.isnan(x):
        raise InvalidParameterError("constant", x, "finite or infinite, not nan")
    return repr(x)


def _array(values) -> str:
    return "{" + ", ".join(_literal(v) for v in values) + "}"


def export_controller(mpc: RealTimeMPC, folder: str | os.PathLike) -> ExportedController:
    """Write the self-contained C of ``mpc`` (see the module docstring) into ``folder``.

    Parameters
    ----------
    mpc
        A :class:`RealTimeMPC` without a rotor; its current model
        (:meth:`~swimopt.controllers.realtime.RealTimeMPC.set_model`) is written in. The
        C solves the QPs with ``qrqp`` (the solver whose generated C needs no library)
        whatever ``mpc.qp_solver`` is, and the condensed form whatever ``mpc.qp_form`` is
        (the same QP): it gives the torques of the same controller with
        ``qp_solver="qrqp"`` (condensed) to rounding. The preparation's SQP iterations
        (``preparation_iterations``, the default 100) and their stop are the same in C.
    folder
        Created if missing; existing files of the same names are replaced.

    Returns
    -------
    ExportedController
    """
    if not isinstance(mpc, RealTimeMPC):
        raise InvalidParameterError("mpc", type(mpc).__name__, "a RealTimeMPC")
    if mpc.rotor_inertia is not None:
        raise InvalidParameterError("mpc", repr(mpc), "a RealTimeMPC without a rotor")
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    # the C solves its QPs with qrqp whatever mpc uses (daqp's C needs the daqp library):
    # both are exact, so the torques agree while qrqp passes its bound check
    fn = _build(mpc.samples_per_period, mpc._n, mpc.substeps, False, "qrqp")
    functions = (fn.prepare, fn.feedback, fn.guess, mpc._F)
    cg = ca.CodeGenerator("rti_functions.c", {"with_header": True})
    for f in functions:
        cg.add(f)
    cg.generate(str(out) + os.sep)
    sizes = [f.sz_arg() for f in functions], [f.sz_res() for f in functions]
    work = [f.sz_iw() for f in functions], [f.sz_w() for f in functions]
    sched = mpc.schedule
    values = {
        "N": mpc.samples_per_period,
        "NH": mpc._n,
        "NQP": fn.prepare.size1_out(0),
        "NZ": fn.n_z,
        "SZ_ARG": max(sizes[0]),
        "SZ_RES": max(sizes[1]),
        "SZ_IW": max(work[0]),
        "SZ_W": max(work[1]),
        "NCST": mpc._cst.size,
        "NMODEL": SLEIGH.size,
        "CST": _array(mpc._cst),
        "CST_FREE": _array(mpc._cst_free),
        "VIOLATION_TOL": _literal(VIOLATION_TOL),
        "SQP_STEP_TOL": _literal(SQP_STEP_TOL),
        "H": _literal(mpc.sample_time),
        "TAU_BOUND": _literal(mpc._tau_bound),
        "INITIAL_ITERATIONS": mpc.initial_iterations,
        "PREPARATION_ITERATIONS": mpc.preparation_iterations,
        "MAX_FAILURES": mpc.max_failures,
        "NSCHED": len(sched.times),
        "SCHED_T": _array(sched.times),
        "SCHED_H": _array(sched.headings),
        "PREVIEW": int(mpc.preview),
        "SETTINGS": repr(mpc),
    }
    for name in ("swimopt_rti.h", "swimopt_rti.c", "harness.c", "Makefile", "README.md"):
        text = Template((_HERE / (name + ".in")).read_text()).substitute(values)
        (out / name).write_text(text)
    command = f"cc {' '.join(CFLAGS)} -o harness harness.c {' '.join(SOURCES)} -lm"
    files: tuple[str, ...] = ("rti_functions.c", "rti_functions.h", "swimopt_rti.h")
    files = (*files, "swimopt_rti.c", "harness.c", "Makefile", "README.md")
    return ExportedController(folder=out, files=files, build_command=command)


def build_shared(folder: str | os.PathLike, *, cc: str = "cc") -> tuple[Path, float]:
    """Compile an export folder to a shared library for ctypes, cached across processes.

    The library goes to ``<user cache>/swimopt/rti/<sha256 of the sources and the
    command>/libswimopt_rti.so``; an existing one is reused.

    Returns
    -------
    (path, seconds)
        The library and the compilation's wall time (0 when cached) [s].
    """
    src = Path(folder)
    missing = [name for name in (*SOURCES, "rti_functions.h", "swimopt_rti.h")]
    missing = [name for name in missing if not (src / name).is_file()]
    if missing:
        raise InvalidParameterError("folder", str(src), f"an export folder (missing {missing})")
    exe = shutil.which(cc)
    if exe is None:
        raise InvalidParameterError("cc", cc, "a C compiler on the PATH")
    args = [*CFLAGS, "-fPIC", "-shared"]
    digest = hashlib.sha256(" ".join([cc, *args]).encode())
    for name in (*SOURCES, "rti_functions.h", "swimopt_rti.h"):
        digest.update((src / name).read_bytes())
    target = cache_root() / digest.hexdigest()[:32] / "libswimopt_rti.so"
    if target.is_file():
        return target, 0.0
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_suffix(f".{os.getpid()}.tmp")
    wall = time.perf_counter()
    proc = subprocess.run(
        [exe, *args, "-o", str(tmp), *(str(src / s) for s in SOURCES), "-lm"],
        capture_output=True,
        text=True,
    )
    seconds = time.perf_counter() - wall
    if proc.returncode != 0:
        raise SwimoptError(f"cc failed on {src}: {proc.stderr[-2000:]}")
    os.replace(tmp, target)  # atomic: concurrent builders never see half a library
    return target, seconds
