"""The exported C controller against the Python RealTimeMPC: compiled with cc (the
harness with the README's one-line command, and a shared library driven by ctypes),
fed the measured states of the Python closed loop of Fig. 3, it must give the same
torques to 1e-9."""

import ctypes
import shlex
import shutil
import subprocess

import numpy as np
import pytest

from swimopt.controllers.export import build_shared, export_controller
from swimopt.controllers.realtime import RealTimeMPC
from swimopt.errors import InvalidParameterError
from swimopt.sleigh import simulate
from swimopt.torque import CosineTorque

pytestmark = pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")


class Recorder:
    """Passes through to a controller and records the measured states it was given."""

    def __init__(self, inner):
        self.inner, self.Omega, self.sample_time = inner, inner.Omega, inner.sample_time
        self.rows: list[list[float]] = []

    def reset(self):
        self.inner.reset()
        self.rows = []

    def command(self, state):
        self.rows.append([state.t, state.u_x, state.omega, state.x, state.y, state.theta])
        return self.inner.command(state)


@pytest.fixture(scope="module")
def python_loop(fig3):
    kw = {"v_ref": 0.2, "schedule": fig3["schedule"], "slip": fig3["slip"]}
    rti = RealTimeMPC(
        fig3["params"],
        CosineTorque(A=fig3["A"], Omega=1.0),
        tau_max=1.1 * fig3["A"],
        qp_solver="qrqp",
        **kw,
    )
    rec = Recorder(rti)
    simulate(fig3["params"], rec, 150.0, slip=fig3["slip"])
    return rti, np.array(rec.rows), rti.stats.tau


def test_ctypes_library_gives_the_python_torques(python_loop, tmp_path):
    rti, rows, tau_py = python_loop
    exported = export_controller(rti, tmp_path / "c")
    lib_path, _ = build_shared(exported.folder)
    assert build_shared(exported.folder)[1] == 0.0  # cached on disk by the sources' hash
    lib = ctypes.CDLL(str(lib_path))
    lib.swimopt_rti_size.restype = ctypes.c_ulong
    lib.swimopt_rti_step.argtypes = [
        ctypes.c_void_p,
        ctypes.c_double,
        ctypes.POINTER(ctypes.c_double),
        ctypes.POINTER(ctypes.c_double),
    ]
    mem = ctypes.create_string_buffer(lib.swimopt_rti_size())
    lib.swimopt_rti_reset(mem)
    tau = ctypes.c_double()
    out, status = [], []
    for row in rows:
        s = (ctypes.c_double * 5)(*row[1:])
        status.append(lib.swimopt_rti_step(mem, ctypes.c_double(row[0]), s, ctypes.byref(tau)))
        out.append(tau.value)
    assert len(out) == 191
    # the same QP outcomes (1: a failed QP, the shifted plan applied) as in Python
    assert status == [0 if ok else 1 for ok in rti.stats.success]
    assert np.max(np.abs(np.array(out) - tau_py)) < 1e-9


def test_harness_builds_with_the_readme_command_and_runs(python_loop, tmp_path):
    rti, rows, tau_py = python_loop
    exported = export_controller(rti, tmp_path / "c")
    readme = (exported.folder / "README.md").read_text()
    assert exported.build_command in readme
    subprocess.run(shlex.split(exported.build_command), cwd=exported.folder, check=True)
    text = "\n".join(" ".join(f"{v:.17g}" for v in row) for row in rows[:40])
    proc = subprocess.run(
        [str(exported.folder / "harness")], input=text, capture_output=True, text=True, check=True
    )
    lines = [line.split() for line in proc.stdout.strip().splitlines()]
    assert len(lines) == 40
    assert [line[1] for line in lines] == ["0" if ok else "1" for ok in rti.stats.success[:40]]
    tau_c = np.array([float(line[0]) for line in lines])
    assert np.max(np.abs(tau_c - tau_py[:40])) < 1e-9
    # the generated C includes only the C standard library
    includes = {
        line.split()[1]
        for name in ("rti_functions.c", "swimopt_rti.c", "rti_functions.h")
        for line in (exported.folder / name).read_text().splitlines()
        if line.startswith("#include")
    }
    assert includes <= {
        "<math.h>",
        "<string.h>",
        "<stdio.h>",
        "<stdarg.h>",
        "<stdlib.h>",
        '"rti_functions.h"',
        '"swimopt_rti.h"',
    }


def test_export_refuses_what_it_cannot_generate(fig3, tmp_path):
    with pytest.raises(InvalidParameterError):
        export_controller("not a controller", tmp_path)  # type: ignore[arg-type]
    rti = RealTimeMPC(
        fig3["params"], CosineTorque(A=fig3["A"], Omega=1.0), v_ref=0.2, rotor_inertia=0.5
    )
    with pytest.raises(InvalidParameterError):
        export_controller(rti, tmp_path)
    with pytest.raises(InvalidParameterError):
        build_shared(tmp_path / "empty")


def test_compiled_preparation_gives_the_interpreted_torques(fig3, python_loop):
    # the preparation from cc-compiled C (cached on disk) against CasADi's VM: same torques
    _, _, tau_qrqp = python_loop
    kw = {"v_ref": 0.2, "schedule": fig3["schedule"], "slip": fig3["slip"]}
    rti = RealTimeMPC(
        fig3["params"],
        CosineTorque(A=fig3["A"], Omega=1.0),
        tau_max=1.1 * fig3["A"],
        qp_solver="qrqp",
        compiled=True,
        **kw,
    )
    simulate(fig3["params"], rti, 150.0, slip=fig3["slip"])
    assert np.max(np.abs(rti.stats.tau - tau_qrqp)) < 1e-9
    assert rti.compile_seconds < 10.0  # or 0: taken from the disk cache
