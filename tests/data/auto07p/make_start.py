"""Write AUTO's starting orbits starts/<name>.dat.gz: a periodic orbit of the forced sleigh from
scipy shooting (shooting.py), sampled at NPTS times of AUTO's scaled time s in [0, 1]
(t = s T, T = 2 pi / Omega), columns s, u_x, omega, X = sin(Omega t), Y = cos(Omega t).

The orbit is the symmetric one (u_x(t + T/2) = u_x(t), omega(t + T/2) = -omega(t)),
found by half-period shooting, which converges whether it is stable or not; its
starting guess comes from simulating 60 periods at A_guess (a stable point).

    python make_start.py NAME A Omega A_y B_y [A_guess]
    python make_start.py --all      (the starting orbits run.sh needs)
"""

from __future__ import annotations

import gzip
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import shooting  # noqa: E402
import sleigh_ode  # noqa: E402

NPTS = 401

#: name: (A, Omega, A_y, B_y, A_guess)
STARTS = {
    "slip_W1_A1": (1.0, 1.0, 0.03, 0.03, 1.0),
    "slip_W1_A0": (0.0, 1.0, 0.03, 0.03, 0.1),
    "slip_W1_Am1": (-1.0, 1.0, 0.03, 0.03, -1.0),
    "slip_W2_A1": (1.0, 2.0, 0.03, 0.03, 1.0),
    "slip_W2_A0": (0.0, 2.0, 0.03, 0.03, 0.3),
    "slip_W2_Am1": (-1.0, 2.0, 0.03, 0.03, -1.0),
    "hom_W1_A1": (1.0, 1.0, 0.0, 0.0, 1.0),
    "hom_W2_A1": (1.0, 2.0, 0.0, 0.0, 1.0),
}


def write(name, A, Omega, A_y, B_y, A_guess, out=HERE):
    P = dict(sleigh_ode.FIG2, A=A_guess, Omega=Omega, A_y=A_y, B_y=B_y)
    v, _, _ = shooting.periodic_orbit(P, (0.0, 0.0), transient_periods=60)
    # homotopy in A from the guess to the target, on the symmetric orbit
    for a in np.linspace(A_guess, A, 1 + int(np.ceil(abs(A - A_guess) / 0.05))):
        v, _, mu, _ = shooting.symmetric_orbit(dict(P, A=a), v)
    P["A"] = A
    _, _, sol = shooting.flow(v, P, dense=True)
    T = 2 * np.pi / Omega
    s = np.linspace(0.0, 1.0, NPTS)
    y = sol.sol(s * T)[:2]
    rows = np.column_stack([s, y[0], y[1], np.sin(Omega * s * T), np.cos(Omega * s * T)])
    with gzip.open(Path(out) / f"{name}.dat.gz", "wt") as f:
        np.savetxt(f, rows, fmt="%.16e")
    print(f"{name}.dat: A={A} Omega={Omega} A_y={A_y} B_y={B_y} v(0)={v} multipliers={mu}")


def main(argv):
    out = HERE / "starts"
    if argv and argv[0] == "--all":
        for name, args in STARTS.items():
            write(name, *args, out=out)
        return
    name, *nums = argv
    nums = [float(x) for x in nums]
    if len(nums) == 4:
        nums.append(nums[0])
    write(name, *nums, out=out)


if __name__ == "__main__":
    main(sys.argv[1:])
