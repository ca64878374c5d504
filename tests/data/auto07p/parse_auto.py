"""Parse AUTO-07p's raw output (raw/b.<run>.gz, raw/d.<run>.gz) into plain files a
Python test reads without AUTO (standard library only):

* parsed/<run>.csv: one row per computed point of the run's b-file: run, BR, PT,
  TY (type name), TY_code (AUTO's number), LAB, stable (AUTO's sign of PT: all
  multipliers but the trivial one inside the unit circle), uncorrected_start (the
  first point of a run started from a data file: AUTO's uncorrected input), then
  the b-file's columns by AUTO's names: A, L2-NORM, T, mean_u_x, mean_omega,
  max_u_x, min_u_x, mu1_re, mu1_im, ..., mu4_re, mu4_im for the one-parameter runs;
  A, L2-NORM, MAX u_x, MAX omega, Omega, T, mean_u_x, mean_omega for the
  two-parameter runs. Values as AUTO printed them (11 digits).
* parsed/special_points.json: every BP/LP/PD/TR (and the UZ/EP labels) of every run
  with the values of its b-file row and its multipliers, both from the b-file (PVLS,
  11 digits) and from the d-file (AUTO's diagnostic print, 6 digits).

    python3 parse_auto.py
"""

from __future__ import annotations

import csv
import gzip
import json
import re
from pathlib import Path

HERE = Path(__file__).resolve().parent
RAW = HERE / "raw"
OUT = HERE / "parsed"

#: AUTO's numeric solution types in the b-file (periodic solutions and algebraic)
TYPES = {
    0: "",
    1: "BP",
    2: "LP",
    3: "HB",
    4: "",
    -4: "UZ",
    5: "LP",
    6: "BP",
    7: "PD",
    8: "TR",
    9: "EP",
    -9: "MX",
}
SPECIAL = {"BP", "LP", "PD", "TR", "HB"}


def _open(path: Path):
    if path.exists():
        return open(path, encoding="ascii")
    return gzip.open(str(path) + ".gz", "rt", encoding="ascii")


def _float(s: str) -> float:
    # AUTO writes 3-digit exponents without 'E' when they overflow, e.g. 1.7976+308
    if re.fullmatch(r"[-+]?\d\.\d+[-+]\d{3}", s):
        s = s[:-4] + "E" + s[-4:]
    return float(s)


def read_b(run: str):
    names, rows = None, []
    from_data = "dat=" in (HERE / f"c.{run}").read_text()
    with _open(RAW / f"b.{run}") as f:
        for line in f:
            tok = line.split()
            if not tok:
                continue
            if tok[0] == "0":
                if len(tok) > 4 and tok[1:4] == ["PT", "TY", "LAB"]:
                    # names may contain one space ("MAX u_x", "L2-NORM")
                    head = line.split("LAB", 1)[1]
                    names = [n.strip() for n in re.split(r"\s{2,}", head.strip())]
                continue
            br, pt, ty, lab = (int(x) for x in tok[:4])
            vals = [_float(x) for x in tok[4:]]
            rows.append(
                {
                    "run": run,
                    "BR": abs(br),
                    "PT": abs(pt),
                    # types of an extended system (ISW=2) carry a tens digit (69: EP)
                    "TY": TYPES.get(
                        ty if abs(ty) < 10 else (abs(ty) % 10) * (1 if ty > 0 else -1), str(ty)
                    ),
                    "TY_code": ty,
                    "LAB": lab,
                    "stable": pt < 0,
                    # a run started from a data file (IRS=0) writes the data as its
                    # first point, not corrected by AUTO: skip it in comparisons
                    "uncorrected_start": abs(pt) == 1 and from_data,
                    **dict(zip(names, vals, strict=True)),
                }
            )
    return names, rows


def read_d_multipliers(run: str):
    """{(BR, PT): [[re, im], ...]} from the last multiplier block printed for a point."""
    out, cur, key = {}, [], None
    pat = re.compile(r"^\s*(-?\d+)\s+(-?\d+)\s+Multiplier\s+(\d+)\s+(\S+)\s+(\S+)\s+Abs\. Val\.")
    with _open(RAW / f"d.{run}") as f:
        for line in f:
            m = pat.match(line)
            if m:
                k = (abs(int(m.group(1))), abs(int(m.group(2))))
                if int(m.group(3)) == 1:
                    cur, key = [], k
                cur.append([_float(m.group(4)), _float(m.group(5))])
                out[key] = cur
    return out


def main():
    OUT.mkdir(exist_ok=True)
    runs = [r.strip() for r in (HERE / "RUNS").read_text().split() if r.strip()]
    special = []
    for run in runs:
        if not (RAW / f"b.{run}.gz").exists() and not (RAW / f"b.{run}").exists():
            continue
        names, rows = read_b(run)
        dmult = read_d_multipliers(run)
        cols = ["run", "BR", "PT", "TY", "TY_code", "LAB", "stable", "uncorrected_start", *names]
        with open(OUT / f"{run}.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=cols)
            w.writeheader()
            for r in rows:
                w.writerow(r)
        for r in rows:
            if r["TY"] in SPECIAL or r["TY"] in ("UZ", "EP"):
                rec = {k: r[k] for k in ("run", "TY", "LAB", "BR", "PT", "stable")}
                rec["values"] = {n: r[n] for n in names if not n.startswith("mu")}
                if "mu1_re" in names:
                    rec["multipliers_b"] = [[r[f"mu{i}_re"], r[f"mu{i}_im"]] for i in range(1, 5)]
                if (r["BR"], r["PT"]) in dmult:
                    rec["multipliers_d"] = dmult[(r["BR"], r["PT"])]
                rec["special"] = r["TY"] in SPECIAL
                special.append(rec)
    (OUT / "special_points.json").write_text(json.dumps(special, indent=1) + "\n")
    reference(special)
    n = sum(s["special"] for s in special)
    print(f"parsed {len(runs)} runs; {n} special points -> {OUT}")


#: the pitchforks: (key, Omega, the runs that detect it on a one-parameter branch,
#: the ISW=2 runs whose corrected starting point is the refined BP (NTST 100, 200))
PITCHFORKS = [
    (
        "slip_W1_BP_plus",
        1.0,
        ["slip_W1_down", "slip_W1_mid_up", "slip_W1_down_n200"],
        ["slip_W1_bp_start", "slip_W1_bp_start_n200"],
    ),
    (
        "slip_W1_BP_minus",
        1.0,
        ["slip_W1_neg", "slip_W1_mid_down", "slip_W1_asym_a", "slip_W1_asym_b", "slip_W1_neg_n200"],
        ["slip_W1_bpneg_start", "slip_W1_bpneg_start_n200"],
    ),
    (
        "slip_W2_BP_plus",
        2.0,
        ["slip_W2_down", "slip_W2_mid_up", "slip_W2_down_n200"],
        ["slip_W2_bp_start", "slip_W2_bp_start_n200"],
    ),
    (
        "slip_W2_BP_minus",
        2.0,
        ["slip_W2_neg", "slip_W2_mid_down", "slip_W2_asym_a", "slip_W2_asym_b", "slip_W2_neg_n200"],
        ["slip_W2_bpneg_start", "slip_W2_bpneg_start_n200"],
    ),
]


def reference(special):
    """parsed/reference_points.json: the special points, one entry each, with AUTO's
    detections on the one-parameter branches and its refined value."""
    by_run = {}
    for rec in special:
        by_run.setdefault(rec["run"], []).append(rec)
    out = []
    for key, Omega, detect_runs, refine_runs in PITCHFORKS:
        det = []
        for r in detect_runs:
            for rec in by_run.get(r, []):
                if rec["TY"] in ("BP", "LP"):
                    det.append(
                        {
                            "run": r,
                            "TY": rec["TY"],
                            "A": rec["values"]["A"],
                            "mean_u_x": rec["values"]["mean_u_x"],
                            "mean_omega": rec["values"]["mean_omega"],
                            "multipliers": rec.get("multipliers_b"),
                        }
                    )
        ref = {}
        for r in refine_runs:
            _, rows = read_b(r)
            last = rows[-1]
            ref[r] = {
                "A": last["A"],
                "Omega": last["Omega"],
                "T": last["T"],
                "mean_u_x": last["mean_u_x"],
                "mean_omega": last["mean_omega"],
            }
        first_bp = next(d for d in det if d["TY"] == "BP" and d["run"] == detect_runs[0])
        out.append(
            {
                "key": key,
                "type": "BP",
                "kind": "symmetry-breaking pitchfork of the symmetric orbit (a real multiplier "
                "through +1 besides the trivial one)",
                "Omega": Omega,
                "A_y": 0.03,
                "B_y": 0.03,
                "A": ref[refine_runs[0]]["A"],
                "A_source": f"{refine_runs[0]}: AUTO's BP-locus extended system (ISW=2) "
                "corrected at fixed Omega, "
                "EPSL=EPSU=1e-10, regular there (the one-parameter detections below are "
                "limited by Newton's linear convergence at the singular point)",
                "A_fine_mesh": ref[refine_runs[1]]["A"],
                "mean_u_x": ref[refine_runs[0]]["mean_u_x"],
                "multipliers": first_bp["multipliers"],
                "multipliers_source": f"{detect_runs[0]} (PVLS, AUTO's order: 1 = trivial +1 "
                "of the "
                "appended oscillator, 4 = the oscillator's exp(-4 pi / Omega))",
                "detections": det,
                "refinements": ref,
            }
        )
    (OUT / "reference_points.json").write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
