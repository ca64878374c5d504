"""Study: how well is a surrogate recovered from a filmed experiment (60 fps, 1 mm noise)?

Question: a sleigh-like robot is filmed at 60 frames per second; two markers on its chord
are tracked with 1 mm (standard deviation, each coordinate) of noise. How accurately do
the pipeline's steps (eq. (21) with Savitzky-Golay derivatives, the least-squares
limit-cycle fit, problem (39)) recover the limit cycle's harmonics and the surrogate's
mean speed, and how does that change with the noise and the record length?

The robot (SI units), chosen to be representative of the paper's: a 36 cm body with the
markers 20 cm apart on the chord around the centre of mass; m = 2.0 kg (body and
surge added mass), b = 0.08 m, c = 8.0 kg/s, I = 0.03 kg m^2 (alpha = 0.0428 kg m^2),
driven at 1 Hz (Omega = 2 pi rad/s, inside the paper's 0.5-1.25 Hz) with
A = 0.67 N m. It swims at about 6 cm/s (0.17 body lengths per second) with the angular
velocity oscillating by about 140 deg/s, the heading by about 23 deg, and a clearly
visible figure-8 (the 2 Omega harmonic of u_x is about 30 % of its mean), converging from
rest in about 45 s (transient below 1e-4), which is dropped from each record. The
reference harmonics are those of a noise-free converged simulation; the reference mean
speed is the original sleigh's (simulation).

Errors per harmonic: ``|du_c| / u_c``; for the pairs, the vector error
``|(dA, dB)| / |(A, B)|`` (amplitude and phase together). Each setting is repeated over
independent noise realizations; the table reports the largest error.

Writes runs/synthetic_experiment/: summary.json, grid.csv, errors_vs_length.png,
errors_vs_noise.png, synthetic_markers.csv and the full ``swimopt identify`` report of the
stated experiment under report/.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from swimopt.app.io import strict_json, write_json
from swimopt.app.plotting import pyplot, save_figure
from swimopt.app.reports.identify import write_identify_report
from swimopt.identify import fit_limit_cycle, identify_from_markers, synthetic_marker_track
from swimopt.identify.roundtrip import simulate_to_limit_cycle
from swimopt.sleigh import CosineTorque, SleighParams, simulate

NAME = "synthetic_experiment"
OUT = Path("runs") / NAME
ROBOT = SleighParams(m=2.0, b=0.08, c=8.0, I=0.03)
TORQUE = CosineTorque(A=0.67, Omega=2 * math.pi)
FPS = 60
SEPARATION = 0.20  # m, markers on the chord, centre of mass at their midpoint
BODY_LENGTH = 0.36  # m
NOISE = 1e-3  # m
SETTLE = 45.0  # s dropped at the start of each record (transient from rest)
HARMONIC_TOL = 0.02
SPEED_TOL = 0.01


def harmonic_errors(z: np.ndarray, ref: np.ndarray) -> dict[str, float]:
    return {
        "u_c": abs(z[0] / ref[0] - 1.0),
        "x_2W": float(np.hypot(*(z[1:3] - ref[1:3])) / np.hypot(*ref[1:3])),
        "w_W": float(np.hypot(*(z[3:5] - ref[3:5])) / np.hypot(*ref[3:5])),
    }


def experiment(traj, record: float, noise: float, seed: int) -> dict:
    """One filmed record of ``record`` seconds (after the settling time)."""
    n = round((SETTLE + record) * FPS)
    sl = slice(0, n + 1)
    track = synthetic_marker_track(
        traj.t[sl],
        traj.x[sl],
        traj.y[sl],
        traj.theta[sl],
        separation=SEPARATION,
        noise=noise,
        rng=seed,
    )
    periods = math.floor(record * TORQUE.Omega / (2 * math.pi) + 1e-9)
    res = identify_from_markers(track, TORQUE.A, TORQUE.Omega, periods=periods)
    return {"z": res.limit_cycle.coefficients, "fit": res.fit, "res": res}


def main(quick: bool = False, out: Path | str = OUT, progress: bool = True) -> dict:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    lengths = (15.0, 30.0, 60.0, 120.0) if quick else (15.0, 30.0, 60.0, 120.0, 240.0)
    noises = (0.0, 0.5e-3, 1e-3, 2e-3) if quick else (0.0, 0.25e-3, 0.5e-3, 1e-3, 2e-3, 4e-3)
    repeats = 4 if quick else 10
    stated_length = 120.0

    # the robot, long enough for every record, sampled at the camera's frames
    t_total = SETTLE + max(lengths)
    traj = simulate(ROBOT, TORQUE, t_total, points_per_period=FPS)  # T = 1 s: 60 fps
    ref_traj = simulate_to_limit_cycle(ROBOT, TORQUE, points_per_period=FPS)
    ref_lc = fit_limit_cycle(
        ref_traj.t, ref_traj.u_x, ref_traj.omega, TORQUE.Omega, periods=4, A=TORQUE.A
    )
    ref = ref_lc.coefficients
    v_ref = ref_traj.mean_speed(1)

    settings = [(L, NOISE) for L in lengths] + [(stated_length, s) for s in noises if s != NOISE]
    rows = []
    for L, s in tqdm(settings, desc=NAME, disable=not progress):
        reps = 1 if s == 0.0 else repeats
        errs, dvs, fits = [], [], []
        for r in range(reps):
            e = experiment(traj, L, s, seed=1000 * r + round(L))
            errs.append(harmonic_errors(e["z"], ref))
            dvs.append(e["res"].surrogate_mean_speed / v_ref - 1.0)
            fits.append(e["fit"])
        row = {"record_s": L, "noise_m": s, "repeats": reps}
        for k in ("u_c", "x_2W", "w_W"):
            row[f"err_{k}_max"] = max(x[k] for x in errs)
            row[f"err_{k}_median"] = float(np.median([x[k] for x in errs]))
        row["speed_err_max"] = float(max(abs(d) for d in dvs))
        row["speed_err_median"] = float(np.median(np.abs(dvs)))
        for p in ("m", "b", "c", "alpha"):
            row[f"err_{p}_max"] = float(
                max(abs(getattr(f, p) / getattr(ROBOT, p) - 1) for f in fits)
            )
        rows.append(row)

    stated = next(r for r in rows if r["record_s"] == stated_length and r["noise_m"] == NOISE)
    shortest_ok = next(
        (
            r["record_s"]
            for r in rows
            if r["noise_m"] == NOISE
            and max(r["err_u_c_max"], r["err_x_2W_max"], r["err_w_W_max"]) <= HARMONIC_TOL
            and r["speed_err_max"] <= SPEED_TOL
        ),
        None,
    )
    result = {
        "robot": ROBOT.to_dict(),
        "torque": TORQUE.to_dict(),
        "fps": FPS,
        "noise_m": NOISE,
        "marker_separation_m": SEPARATION,
        "body_length_m": BODY_LENGTH,
        "reference": {
            "u_c": ref_lc.u_c,
            "A_x": ref_lc.A_x,
            "B_x": ref_lc.B_x,
            "A_w": ref_lc.A_w,
            "B_w": ref_lc.B_w,
            "mean_speed": v_ref,
            "mean_speed_bl_per_s": v_ref / BODY_LENGTH,
        },
        "stated_experiment": {"record_s": stated_length, **stated},
        "harmonics_within_2pct": max(
            stated["err_u_c_max"], stated["err_x_2W_max"], stated["err_w_W_max"]
        )
        <= HARMONIC_TOL,
        "mean_speed_within_1pct": stated["speed_err_max"] <= SPEED_TOL,
        "shortest_record_meeting_both_s": shortest_ok,
        "grid": rows,
        "notes": (
            "u_c and the Omega harmonics of omega are recovered far better than the 2 Omega "
            "pair of u_x: a least-squares harmonic of a velocity seen through positions with "
            "white noise sigma has a standard error of about k Omega sigma sqrt(2 / N) (k the "
            "order of the harmonic, N the frames), largest relative to its size for the small "
            "2 Omega pair. Errors fall about as 1/sqrt(record length) and grow linearly with "
            "the noise. m, and c with it, rest on that pair (the inertia m du_x/dt of "
            "(15b)-(15c)) and carry the largest errors; alpha and the mean speed, set by well-"
            "determined combinations, stay accurate."
        ),
    }
    _write(out, rows)
    _plots(out, rows, lengths, noises, stated_length)
    # the full report of the stated experiment, as `swimopt identify` writes it
    n = round((SETTLE + stated_length) * FPS)
    track = synthetic_marker_track(
        traj.t[: n + 1],
        traj.x[: n + 1],
        traj.y[: n + 1],
        traj.theta[: n + 1],
        separation=SEPARATION,
        noise=NOISE,
        rng=7,
    )
    csv = track.save_csv(out / "synthetic_markers.csv")
    report = write_identify_report(
        csv, TORQUE.A, TORQUE.Omega, out / "report", periods=int(stated_length)
    )
    result["report"] = str(report)
    write_json(out / "summary.json", result, default=float)
    (out / "study.md").write_text(_markdown(result))
    return result


def _markdown(res: dict) -> str:
    keys = (
        "err_u_c_max",
        "err_x_2W_max",
        "err_w_W_max",
        "speed_err_max",
        "err_m_max",
        "err_b_max",
        "err_c_max",
        "err_alpha_max",
    )
    head = (
        "| record [s] | noise [mm] | u_c | (A_x, B_x) | (A_w, B_w) | mean speed | m | b | "
        "c | alpha |\n|" + "---|" * 10
    )
    rows = [
        f"| {r['record_s']:g} | {r['noise_m'] * 1e3:g} | "
        + " | ".join(f"{r[k] * 100:.2g} %" for k in keys)
        + " |"
        for r in res["grid"]
    ]
    st = res["stated_experiment"]
    return (
        "# Synthetic experiment: 60 fps, markers 20 cm apart on a 36 cm body\n\n"
        f"Robot {res['robot']}, torque {res['torque']}; reference mean speed "
        f"{res['reference']['mean_speed']:.4g} m/s "
        f"({res['reference']['mean_speed_bl_per_s']:.3g} body lengths/s). Largest errors "
        "over the noise realizations:\n\n" + head + "\n" + "\n".join(rows) + "\n\n"
        f"Stated experiment ({st['record_s']:g} s after settling, {NOISE * 1e3:g} mm): "
        f"harmonics within 2 %: {res['harmonics_within_2pct']}; surrogate mean speed within "
        f"1 %: {res['mean_speed_within_1pct']}. Shortest tested record meeting both: "
        f"{res['shortest_record_meeting_both_s']} s.\n\n" + res["notes"] + "\n\n"
        "![](errors_vs_length.png)\n\n![](errors_vs_noise.png)\n"
    )


def _write(out: Path, rows: list[dict]) -> None:
    cols = list(rows[0])
    np.savetxt(
        out / "grid.csv",
        np.array([[r[c] for c in cols] for r in rows], float),
        delimiter=",",
        header=",".join(cols),
        comments="",
    )


def _plots(out, rows, lengths, noises, stated_length) -> None:
    plt = pyplot()

    labels = {
        "err_u_c_max": "u_c",
        "err_x_2W_max": "(A_x, B_x)",
        "err_w_W_max": "(A_w, B_w)",
        "speed_err_max": "surrogate mean speed",
    }
    for name, sel, xkey, xlabel in (
        (
            "errors_vs_length",
            [r for r in rows if r["noise_m"] == NOISE],
            "record_s",
            f"record length after settling [s] (noise {NOISE * 1e3:g} mm)",
        ),
        (
            "errors_vs_noise",
            sorted(
                [r for r in rows if r["record_s"] == stated_length and r["noise_m"] > 0],
                key=lambda r: r["noise_m"],
            ),
            "noise_m",
            f"marker noise [m] (record {stated_length:g} s)",
        ),
    ):
        sel = sorted(sel, key=lambda r: r[xkey])
        fig, ax = plt.subplots(figsize=(6, 4.2))
        x = [r[xkey] for r in sel]
        for key, lab in labels.items():
            ax.loglog(x, [max(r[key], 1e-12) for r in sel], "o-", ms=4, label=lab)
        ax.axhline(HARMONIC_TOL, color="k", ls=":", lw=0.8, label="2 %")
        ax.axhline(SPEED_TOL, color="r", ls="--", lw=0.8, label="1 %")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("largest relative error over noise realizations")
        ax.legend(fontsize=7)
        fig.tight_layout()
        save_figure(fig, out / f"{name}.png", dpi=110, tight=False)
        plt.close(fig)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    res = main(quick=args.quick)
    print(strict_json({k: v for k, v in res.items() if k != "grid"}, default=float))
