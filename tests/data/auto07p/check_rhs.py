"""Check that the ODE written out for AUTO (sleigh_ode.py and sleigh.f90) is the one
swimopt integrates: at random states, times and parameters the right-hand sides of
sleigh_ode.rhs, sleigh_ode.auto_rhs (on the oscillator's orbit) and the compiled
Fortran FUNC of sleigh.f90 (if gfortran is there) agree with swimopt's CasADi
model ``sleigh_functions().forced`` to 1e-12.

Run from the repository root in the project's venv:
    .venv/bin/python tests/data/auto07p/check_rhs.py
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import sleigh_ode  # noqa: E402

from swimopt._symbolic import sleigh_functions  # noqa: E402
from swimopt.sleigh import SleighParams, Slip  # noqa: E402
from swimopt.sleigh.model import parameter_vector  # noqa: E402

DRIVER = """
program check
  implicit none
  double precision :: U(4), PAR(36), F(4), DFDU(4,4), DFDP(4,36)
  integer :: i, n
  read(*,*) n
  do i = 1, n
    PAR = 0d0
    read(*,*) U(1), U(2), U(3), U(4), PAR(1), PAR(2), PAR(3), PAR(4), PAR(5), PAR(6), PAR(7), PAR(8)
    call FUNC(4, U, (/0/), PAR, 2, F, DFDU, DFDP)
    write(*,'(52ES25.16)') F, DFDU, DFDP(1:4,1:8)
  end do
end program

double precision function getp(code, ic, u)
  ! stand-in for AUTO's GETP (only PVLS calls it; not used here)
  character(len=*) :: code
  integer :: ic
  double precision :: u(*)
  getp = 0d0
end function getp
"""


def fortran_rhs(rows: np.ndarray) -> np.ndarray | None:
    fc = shutil.which("gfortran")
    if fc is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "driver.f90").write_text(DRIVER)
        exe = tmp / "check.exe"
        subprocess.run(
            [fc, "-O0", str(HERE / "sleigh.f90"), str(tmp / "driver.f90"), "-o", str(exe)],
            check=True,
            cwd=tmp,
        )
        inp = f"{len(rows)}\n" + "\n".join(" ".join(f"{x:.17e}" for x in r) for r in rows) + "\n"
        out = subprocess.run([str(exe)], input=inp, capture_output=True, text=True, check=True)
        return np.array([[float(x) for x in line.split()] for line in out.stdout.splitlines()])


def numeric_jacobians(row: np.ndarray) -> np.ndarray:
    """Central differences of sleigh_ode.auto_rhs in U and in PAR(1..8), column-major
    like Fortran's DFDU(4,4), DFDP(4,8)."""
    names = ["A", "Omega", "A_y", "B_y", "m", "b", "c", "I"]

    def f(z):
        return sleigh_ode.auto_rhs(z[:4], **dict(zip(names, z[4:], strict=True)))

    cols = []
    for k in range(12):
        h = 1e-6 * max(1.0, abs(row[k]))
        e = np.zeros(12)
        e[k] = h
        cols.append((f(row + e) - f(row - e)) / (2 * h))
    return np.concatenate(cols)


def main() -> int:
    rng = np.random.default_rng(23)
    forced = sleigh_functions().forced
    worst = {"numpy": 0.0, "auto_rhs": 0.0, "fortran": 0.0}
    rows, refs = [], []
    for _ in range(200):
        m, b, c, I = rng.uniform(0.3, 3.0, 4)
        A, Omega = rng.uniform(-5, 5), rng.uniform(0.1, 5)
        A_y, B_y = rng.uniform(-0.5, 0.5, 2)
        t = rng.uniform(-20, 20)
        v = rng.normal(size=2) * 2
        P = dict(m=m, b=b, c=c, I=I, A=A, Omega=Omega, A_y=A_y, B_y=B_y)
        p = parameter_vector(SleighParams(m=m, b=b, c=c, I=I), Slip(A_y=A_y, B_y=B_y), Omega, A=A)
        ref = np.asarray(forced(t, [v[0], v[1], 0.3, -0.2, 0.7], p)).ravel()[:2]
        scale = max(1.0, np.max(np.abs(ref)))
        worst["numpy"] = max(
            worst["numpy"], np.max(np.abs(sleigh_ode.rhs(t, v, **P) - ref)) / scale
        )
        U = [v[0], v[1], np.sin(Omega * t), np.cos(Omega * t)]
        fa = sleigh_ode.auto_rhs(U, **P)
        worst["auto_rhs"] = max(worst["auto_rhs"], np.max(np.abs(fa[:2] - ref)) / scale)
        # on the oscillator's orbit its own derivative is (Omega cos, -Omega sin)
        osc = np.array([Omega * np.cos(Omega * t), -Omega * np.sin(Omega * t)])
        worst["auto_rhs"] = max(worst["auto_rhs"], np.max(np.abs(fa[2:] - osc)))
        rows.append([*U, A, Omega, A_y, B_y, m, b, c, I])
        refs.append(np.concatenate([ref, osc]))
    F = fortran_rhs(np.array(rows))
    worst["fortran_jacobians_vs_differences"] = float("nan")
    if F is not None:
        J = np.array([numeric_jacobians(np.array(r)) for r in rows])
        worst["fortran_jacobians_vs_differences"] = float(
            np.max(np.abs(F[:, 4:] - J) / np.maximum(1.0, np.abs(J)))
        )
        F = F[:, :4]
        refs = np.array(refs)
        worst["fortran"] = float(
            np.max(np.abs(F - refs) / np.maximum(1.0, np.abs(refs).max(axis=1, keepdims=True)))
        )
    else:
        worst["fortran"] = float("nan")
    for k, e in worst.items():
        what = (
            "max relative difference to central differences"
            if k.endswith("differences")
            else "max relative difference to swimopt's forced model"
        )
        print(f"{k:33s} {what}: {e:.2e}")
    tol = {"fortran_jacobians_vs_differences": 1e-7}  # central differences, h = 1e-6
    ok = all(e <= tol.get(k, 1e-12) for k, e in worst.items() if e == e)
    print("OK" if ok else "MISMATCH")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
