"""Write the AUTO-07p constants files c.<run> used by run.sh (committed; regenerate
with ``python3 gen_constants.py`` after editing this file). Plain python, no numpy.

Runs, in the order run.sh executes them (RUNS below), per group G:
  slip_W1 / slip_W2 : Fig. 2c slip A_y = B_y = 0.03, Omega = 1 / 2
  hom_W1  / hom_W2  : no slip (u_y = 0),            Omega = 1 / 2
"""

from __future__ import annotations

from pathlib import Path

HERE = Path(__file__).resolve().parent

NTST = 100

#: the torque amplitude of each starting orbit <name>.dat (make_start.py)
START_A = {"A1": 1.0, "A0": 0.0, "Am1": -1.0}
START_A = {
    f"{g}_{k}": v for g in ("slip_W1", "slip_W2", "hom_W1", "hom_W2") for k, v in START_A.items()
}
NTST_FINE = 200

UNAMES = "{1: 'u_x', 2: 'omega', 3: 'X', 4: 'Y'}"
PARNAMES = (
    "{1: 'A', 2: 'Omega', 3: 'A_y', 4: 'B_y', 5: 'm', 6: 'b', 7: 'c', 8: 'I', 11: 'T', "
    "25: 'mean_u_x', 26: 'mean_omega', 27: 'max_u_x', 28: 'min_u_x', "
    "29: 'mu1_re', 30: 'mu1_im', 31: 'mu2_re', 32: 'mu2_im', "
    "33: 'mu3_re', 34: 'mu3_im', 35: 'mu4_re', 36: 'mu4_im'}"
)
ICP_1PAR = "[1, 11, 25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36]"
ICP_2PAR = "[1, 2, 11, 25, 26]"


def par(A, Omega, slip):
    a = 0.03 if slip else 0.0
    return (
        f"{{1: {A}, 2: {Omega}, 3: {a}, 4: {a}, 5: 1.0, 6: 1.0, 7: 0.5, 8: 1.0, "
        f"11: {6.283185307179586 / Omega!r}}}"
    )


def constants(
    name,
    *,
    start,
    Omega,
    slip,
    DS,
    ntst=NTST,
    irs=0,
    isw=1,
    icp=ICP_1PAR,
    stop=None,
    rl0=-1.5,
    rl1=5.0,
    uzr="{1: [0.1, 0.5, 1.0, 2.0, 3.0, 4.0]}",
    uzstop=None,
    nmx=2000,
    dsmax=0.02,
    eps="1e-8",
    isp=2,
    comment="",
):
    lines = [f"# {name}: {comment}"]
    if irs == 0:
        lines.append(f"e='sleigh', dat='{start}', sv='{name}'")
    else:
        lines.append(f"e='sleigh', s='{start}', sv='{name}'")
    lines += [
        f"unames = {UNAMES}",
        f"parnames = {PARNAMES}",
    ]
    if irs == 0:
        lines.append(f"PAR = {par(START_A[start], Omega, slip)}")
    irs_s = repr(irs) if isinstance(irs, str) else str(irs)
    lines += [
        f"NDIM=4, IPS=2, IRS={irs_s}, ILP=1",
        f"ICP={icp}",
        f"NTST={ntst}, NCOL=4, IAD=3, ISP={isp}, ISW={isw}, IPLT=0, NBC=0, NINT=0",
        f"NMX={nmx}, NPR=0, MXBF=10, IID=2, ITMX=20, ITNW=100, NWTN=100, JAC=1",
        f"EPSL={eps}, EPSU={eps}, EPSS=1e-8",
        f"DS={DS}, DSMIN=1e-12, DSMAX={dsmax}, IADS=1",
        "NPAR=36, THL={11: 0.0}, THU={}",
        f"RL0={rl0}, RL1={rl1}",
        f"UZR={uzr}",
    ]
    if uzstop:
        lines.append(f"UZSTOP={uzstop}")
    if stop:
        lines.append(f"STOP={stop}")
    return "\n".join(lines) + "\n"


def runs():
    out = []
    for g, Omega, slip in (("slip_W1", 1.0, True), ("slip_W2", 2.0, True)):
        kw = dict(Omega=Omega, slip=slip)
        out += [
            (
                f"{g}_up",
                constants(
                    f"{g}_up",
                    start=f"{g}_A1",
                    DS=0.01,
                    eps="1e-10",
                    comment="symmetric orbit, A from 1 up to 5 (the benchmark branch)",
                    **kw,
                ),
            ),
            (
                f"{g}_sym",
                constants(
                    f"{g}_sym",
                    start=f"{g}_A1",
                    DS=-0.01,
                    eps="1e-10",
                    isp=1,
                    rl0=-1.0,
                    dsmax=0.005,
                    uzr="{1: [0.5, 0.1, 0.05, 0.02, 0.0, -0.02, -0.05, -0.1, -0.5]}",
                    comment="symmetric orbit, A from 1 down to -1 through both pitchforks, "
                    "multipliers without detection (ISP=1) at EPSL=EPSU=1e-10: the branch "
                    "data for comparing multipliers",
                    **kw,
                ),
            ),
            (
                f"{g}_down",
                constants(
                    f"{g}_down",
                    start=f"{g}_A1",
                    DS=-0.01,
                    stop="['BP1']",
                    comment="symmetric orbit, A from 1 down to the first BP (pitchfork)",
                    **kw,
                ),
            ),
            (
                f"{g}_mid_up",
                constants(
                    f"{g}_mid_up",
                    start=f"{g}_A0",
                    DS=0.01,
                    stop="['BP1']",
                    comment="symmetric (unstable) orbit, A from 0 up to the BP",
                    **kw,
                ),
            ),
            (
                f"{g}_mid_down",
                constants(
                    f"{g}_mid_down",
                    start=f"{g}_A0",
                    DS=-0.01,
                    stop="['BP1']",
                    comment="symmetric (unstable) orbit, A from 0 down to the BP at A < 0",
                    **kw,
                ),
            ),
            (
                f"{g}_neg",
                constants(
                    f"{g}_neg",
                    start=f"{g}_Am1",
                    DS=0.01,
                    stop="['BP1']",
                    comment="symmetric orbit, A from -1 up to the BP at A < 0",
                    **kw,
                ),
            ),
            (
                f"{g}_asym_a",
                constants(
                    f"{g}_asym_a",
                    start=f"{g}_down",
                    irs="BP1",
                    isw=-1,
                    DS=0.001,
                    dsmax=0.002,
                    nmx=400,
                    rl0=-0.5,
                    rl1=0.5,
                    uzr="{1: [0.0]}",
                    stop="['BP1']",
                    comment=f"asymmetric branch: switch at the BP of {g}_down, one direction",
                    **kw,
                ),
            ),
            (
                f"{g}_asym_b",
                constants(
                    f"{g}_asym_b",
                    start=f"{g}_down",
                    irs="BP1",
                    isw=-1,
                    DS=-0.001,
                    dsmax=0.002,
                    nmx=400,
                    rl0=-0.5,
                    rl1=0.5,
                    uzr="{1: [0.0]}",
                    stop="['BP1']",
                    comment=f"asymmetric branch: switch at the BP of {g}_down, other direction "
                    "(mirror image)",
                    **kw,
                ),
            ),
            (
                f"{g}_bp_start",
                constants(
                    f"{g}_bp_start",
                    start=f"{g}_down",
                    irs="BP1",
                    isw=2,
                    icp=ICP_2PAR,
                    DS=0.01,
                    nmx=5,
                    eps="1e-10",
                    comment=f"BP-locus starting data at the BP of {g}_down (AUTO corrects the BP "
                    "on its regular extended system: the refined BP)",
                    **kw,
                ),
            ),
            (
                f"{g}_bpneg_start",
                constants(
                    f"{g}_bpneg_start",
                    start=f"{g}_neg",
                    irs="BP1",
                    isw=2,
                    icp=ICP_2PAR,
                    DS=0.01,
                    nmx=5,
                    eps="1e-10",
                    comment=f"BP-locus starting data at the BP (A < 0) of {g}_neg: the refined BP",
                    **kw,
                ),
            ),
            (
                f"{g}_down_n200",
                constants(
                    f"{g}_down_n200",
                    start=f"{g}_A1",
                    DS=-0.01,
                    stop="['BP1']",
                    ntst=NTST_FINE,
                    comment="as _down with NTST=200 (mesh convergence)",
                    **kw,
                ),
            ),
            (
                f"{g}_neg_n200",
                constants(
                    f"{g}_neg_n200",
                    start=f"{g}_Am1",
                    DS=0.01,
                    stop="['BP1']",
                    ntst=NTST_FINE,
                    comment="as _neg with NTST=200 (mesh convergence)",
                    **kw,
                ),
            ),
            (
                f"{g}_bpneg_start_n200",
                constants(
                    f"{g}_bpneg_start_n200",
                    start=f"{g}_neg_n200",
                    irs="BP1",
                    isw=2,
                    icp=ICP_2PAR,
                    DS=0.01,
                    nmx=5,
                    ntst=NTST_FINE,
                    eps="1e-10",
                    comment="as _bpneg_start with NTST=200",
                    **kw,
                ),
            ),
            (
                f"{g}_bp_start_n200",
                constants(
                    f"{g}_bp_start_n200",
                    start=f"{g}_down_n200",
                    irs="BP1",
                    isw=2,
                    icp=ICP_2PAR,
                    DS=0.01,
                    nmx=5,
                    ntst=NTST_FINE,
                    eps="1e-10",
                    comment="as _bp_start with NTST=200",
                    **kw,
                ),
            ),
        ]
    # two-parameter continuation of the pitchfork (BP) of slip_W1 in (A, Omega)
    kw = dict(Omega=1.0, slip=True)
    for which, start, label in (
        ("bp", "slip_W1_bp_start", "A > 0"),
        ("bpneg", "slip_W1_bpneg_start", "A < 0"),
    ):
        for sfx, ds in (("a", 0.01), ("b", -0.01)):
            out.append(
                (
                    f"slip_{which}_locus_{sfx}",
                    constants(
                        f"slip_{which}_locus_{sfx}",
                        start=start,
                        irs="EP1",
                        isw=2,
                        icp=ICP_2PAR,
                        DS=ds,
                        rl0=-1.5,
                        rl1=5.0,
                        uzr="{2: [0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0]}",
                        uzstop="{2: [0.2, 5.0]}",
                        dsmax=0.05,
                        eps="1e-10",
                        comment="two-parameter continuation (A, Omega) of the pitchfork BP "
                        f"({label}) of slip_W1, Omega in [0.2, 5]",
                        **kw,
                    ),
                )
            )
    for g, Omega in (("hom_W1", 1.0), ("hom_W2", 2.0)):
        kw = dict(Omega=Omega, slip=False)
        out += [
            (
                f"{g}_up",
                constants(
                    f"{g}_up",
                    start=f"{g}_A1",
                    DS=0.01,
                    eps="1e-10",
                    comment="no slip, A from 1 up to 5",
                    **kw,
                ),
            ),
            (
                f"{g}_down",
                constants(
                    f"{g}_down",
                    start=f"{g}_A1",
                    DS=-0.01,
                    rl0=0.01,
                    eps="1e-10",
                    comment="no slip, A from 1 down to 0.01 (A = 0 is degenerate: u = 0 with "
                    "a multiplier exactly 1)",
                    **kw,
                ),
            ),
        ]
    return out


RUNS = [name for name, _ in runs()]

if __name__ == "__main__":
    for name, text in runs():
        (HERE / f"c.{name}").write_text(text)
    (HERE / "RUNS").write_text("\n".join(RUNS) + "\n")
    print("\n".join(RUNS))
