"""Study: does identification (39) recover a known sleigh from its own simulated limit cycle?

Question: for random sleighs, simulate to the limit cycle, fit its harmonics, identify the
surrogate by (39), simulate the surrogate: how close are its mean speed (18) and its
parameters to the original's, inside the range where the one-term ansatz is accurate to
1 % (the one-term harmonic balance's mean speed and its orbit, RMS over a period, both
within 1 % of the simulation's), and how do
the errors grow outside it, with K = 1 and with K = 2, 3 harmonics?

Sleighs: m ~ logU(0.5, 5), b ~ U(0.2, 2), c/m ~ logU(0.1, 3), I/m ~ logU(0.2, 3);
forcing A ~ logU(0.3, 10), Omega ~ logU(0.5, 3) (seeded). Draws continue until the
target counts inside and outside the 1 % range are reached; sleighs whose transient needs
more than 1500 periods to decay by 1e-13 are skipped (weak forcing: tiny speeds, and the
2 Omega harmonics that carry m sink towards the integrator's tolerance).

Writes runs/identify_roundtrip/: summary.json, samples.csv, samples.jsonl (resumable
cache), param_errors.png, speed_errors.png.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from swimopt._checkpoint import DirectoryStore
from swimopt.app.io import json_line, strict_json, write_json
from swimopt.app.plotting import pyplot, save_figure
from swimopt.identify.roundtrip import round_trip, settling_periods, simulate_to_limit_cycle
from swimopt.sleigh import CosineTorque, SleighParams

NAME = "identify_roundtrip"
OUT = Path("runs") / NAME
CACHE = "samples.jsonl"  # the config, then one JSON record per draw (append-only)
ANSATZ_TOL = 0.01  # "the one-term ansatz is accurate to 1 %"
SPEED_TOL = 0.005  # acceptance: surrogate mean speed within 0.5 %
MAX_PERIODS = 1500  # sleighs that settle slower are skipped (weak forcing, tiny speeds)


def draw(rng: np.random.Generator) -> tuple[SleighParams, CosineTorque]:
    lu = lambda a, b: math.exp(rng.uniform(math.log(a), math.log(b)))  # noqa: E731
    m = lu(0.5, 5.0)
    b = rng.uniform(0.2, 2.0)
    c = m * lu(0.1, 3.0)
    inertia = m * lu(0.2, 3.0)
    return (
        SleighParams(m=m, b=b, c=c, I=inertia),
        CosineTorque(A=lu(0.3, 10.0), Omega=lu(0.5, 3.0)),
    )


def sample_record(params, torque, harmonics=(1, 2, 3)) -> dict:
    tr = simulate_to_limit_cycle(params, torque, max_periods=MAX_PERIODS)
    rec = {"params": params.to_dict(), "torque": torque.to_dict(), "periods": tr.n_periods}
    for K in harmonics:
        rt = round_trip(params, torque, harmonics=K, trajectory=tr, max_periods=MAX_PERIODS)
        d = rt.to_dict()
        rec[f"K{K}"] = {
            k: d[k]
            for k in (
                "status",
                "identified",
                "parameter_errors",
                "surrogate_mean_speed",
                "speed_error",
                "condition_number",
                "relative_residual",
            )
        }
        rec["mean_speed"], rec["hb1_mismatch"] = rt.mean_speed, rt.hb1_mismatch
        rec["hb1_orbit_mismatch"] = rt.hb1_orbit_mismatch
        rec["one_term_accuracy"] = rt.one_term_accuracy
        rec["ode_residual"], rec["fit_drift"] = rt.ode_residual, rt.stats["fit_drift"]
    return rec


def _load_cache(store: DirectoryStore, config: dict) -> list[dict]:
    lines = store.records(CACHE)
    if not lines or json.loads(lines[0]) != config:
        return []
    return [json.loads(x) for x in lines[1:]]


def main(quick: bool = False, out: Path | str = OUT, progress: bool = True) -> dict:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    n_in, n_out = (10, 4) if quick else (30, 15)
    config = {
        "version": 2,
        "seed": 20261214,
        "n_in": n_in,
        "n_out": n_out,
        "max_draws": 6 * (n_in + n_out),
    }
    cache = DirectoryStore(out)  # samples.jsonl: the config, then one record per draw
    records = _load_cache(cache, config)
    if not records:
        cache.delete(CACHE)
        cache.append(CACHE, json_line(config))
    rng = np.random.default_rng(config["seed"])
    bar = tqdm(total=n_in + n_out, desc=NAME, disable=not progress)
    count_in = count_out = 0
    for draw_index in range(config["max_draws"]):
        params, torque = draw(rng)  # always draw, so a resumed run sees the same sleighs
        if draw_index < len(records):
            rec = records[draw_index]
        elif settling_periods(params, torque) > MAX_PERIODS:
            rec = {"draw": draw_index, "skipped": "slow transient"}
            records.append(rec)
            cache.append(CACHE, json_line(rec))
        else:
            rec = sample_record(params, torque)
            rec["draw"] = draw_index
            records.append(rec)
            cache.append(CACHE, json_line(rec))
        rec["used"] = False
        if "skipped" in rec:
            continue
        inside = rec["one_term_accuracy"] <= ANSATZ_TOL
        if rec["K1"]["status"] == "optimal":
            if inside and count_in < n_in:
                count_in += 1
                rec["used"] = True
            elif not inside and count_out < n_out:
                count_out += 1
                rec["used"] = True
            bar.update(int(rec["used"]))
        if count_in >= n_in and count_out >= n_out:
            break
    bar.close()
    records = records[: draw_index + 1]
    used = [r for r in records if r["used"]]
    inside = [r for r in used if r["one_term_accuracy"] <= ANSATZ_TOL]
    outside = [r for r in used if r["one_term_accuracy"] > ANSATZ_TOL]

    def worst(rs, K, key):
        vals = [
            abs(r[f"K{K}"]["parameter_errors"][key])
            if key != "speed"
            else abs(r[f"K{K}"]["speed_error"])
            for r in rs
            if r[f"K{K}"]["status"] == "optimal"
        ]
        return float(max(vals)) if vals else math.nan

    keys = ("speed", "m", "b", "c", "alpha", "mb")
    result = {
        "n_inside": len(inside),
        "n_outside": len(outside),
        "draws": draw_index + 1,
        "skipped_slow": sum("skipped" in r for r in records),
        "inside": {f"K{K}": {k: worst(inside, K, k) for k in keys} for K in (1, 2, 3)},
        "outside": {f"K{K}": {k: worst(outside, K, k) for k in keys} for K in (1, 2, 3)},
        "inside_speed_within_tol": all(abs(r["K1"]["speed_error"]) <= SPEED_TOL for r in inside),
        "acceptance_met": len(inside) >= 10
        and all(abs(r["K1"]["speed_error"]) <= SPEED_TOL for r in inside),
        "m_b_anticorrelation": float(
            np.corrcoef(
                [r["K1"]["parameter_errors"]["m"] for r in used],
                [r["K1"]["parameter_errors"]["b"] for r in used],
            )[0, 1]
        ),
        "explanation": (
            "With K = 1 the identified m and b carry equal and opposite errors while m b, c "
            "and alpha are an order of magnitude more accurate: the omega balances (15d)-(15e) "
            "fix m b and alpha from the large Omega harmonics of omega, (15a) fixes c / (m b), "
            "and only the small 2 Omega harmonics of u_x, through the inertia m du_x/dt in "
            "(15b)-(15c), split m b into m and b. Those harmonics are exactly what the one-term "
            "ansatz truncates (the neglected 4 Omega terms feed back into the 2 Omega balance), "
            "so the split absorbs the ansatz error; the mean speed depends on the well-"
            "determined combinations and stays accurate. With K harmonics the fitted orbit "
            "and the balance are consistent to the truncation of order K, and the errors "
            "fall geometrically."
        ),
    }

    if outside:
        worst = max(outside, key=lambda r: abs(r["K1"]["speed_error"]))
        result["outside_worst_K1_speed_case"] = {
            "draw": worst["draw"],
            "mean_speed": worst["mean_speed"],
            "surrogate_mean_speed_K1": worst["K1"]["surrogate_mean_speed"],
            "surrogate_mean_speed_K3": worst["K3"]["surrogate_mean_speed"],
            "one_term_accuracy": worst["one_term_accuracy"],
        }
    _write_csv(out / "samples.csv", used)
    _plots(out, inside, outside)
    write_json(out / "summary.json", result)
    (out / "report.md").write_text(_markdown(result))
    return result


def _markdown(res: dict) -> str:
    head = "| range | K | mean speed | m | b | c | alpha | m b |\n|---|---|---|---|---|---|---|---|"
    rows = []
    for rng, label in (
        ("inside", f"one-term accurate to 1 % ({res['n_inside']} sleighs)"),
        ("outside", f"beyond ({res['n_outside']} sleighs)"),
    ):
        for K in (1, 2, 3):
            e = res[rng][f"K{K}"]
            rows.append(
                f"| {label} | {K} | "
                + " | ".join(f"{e[k]:.2e}" for k in ("speed", "m", "b", "c", "alpha", "mb"))
                + " |"
            )
    return (
        "# Round trip: known sleigh -> simulation -> fit -> (39) -> surrogate\n\n"
        "Largest relative errors (surrogate vs original) over the sleighs of each range.\n\n"
        + head
        + "\n"
        + "\n".join(rows)
        + "\n\n"
        f"Correlation of the m and b errors (K = 1): {res['m_b_anticorrelation']:.3f}. "
        f"Acceptance (>= 10 sleighs inside, mean speed within 0.5 %): "
        f"{'met' if res['acceptance_met'] else 'NOT met'}.\n\n"
        + (
            f"The worst mean-speed error beyond the range is a sleigh swimming slowly "
            f"(v = {w['mean_speed']:.3g}; one-term mismatch {w['one_term_accuracy']:.2g}), "
            f"whose K = 1 surrogate swims at {w['surrogate_mean_speed_K1']:.3g} and K = 3 "
            f"surrogate at {w['surrogate_mean_speed_K3']:.3g}.\n\n"
            if (w := res.get("outside_worst_K1_speed_case"))
            else ""
        )
        + res["explanation"]
        + "\n\n![](param_errors.png)\n\n![](speed_errors.png)\n"
    )


def _write_csv(path: Path, recs: list[dict]) -> None:
    cols = [
        "draw",
        "m",
        "b",
        "c",
        "alpha",
        "A",
        "Omega",
        "mean_speed",
        "hb1_mismatch",
        "hb1_orbit_mismatch",
        "ode_residual",
    ]
    for K in (1, 2, 3):
        cols += [
            f"K{K}_{k}"
            for k in ("speed_error", "err_m", "err_b", "err_c", "err_alpha", "err_mb", "cond")
        ]
    rows = []
    for r in recs:
        row = [
            r["draw"],
            *(r["params"][k] for k in ("m", "b", "c", "alpha")),
            r["torque"]["A"],
            r["torque"]["Omega"],
            r["mean_speed"],
            r["hb1_mismatch"],
            r["hb1_orbit_mismatch"],
            r["ode_residual"],
        ]
        for K in (1, 2, 3):
            e = r[f"K{K}"]
            pe = e["parameter_errors"]
            row += [
                e["speed_error"],
                pe["m"],
                pe["b"],
                pe["c"],
                pe["alpha"],
                pe["mb"],
                e["condition_number"],
            ]
        rows.append(row)
    np.savetxt(path, np.array(rows, dtype=float), delimiter=",", header=",".join(cols), comments="")


def _plots(out: Path, inside, outside) -> None:
    plt = pyplot()

    recs = inside + outside
    x = np.array([r["one_term_accuracy"] for r in recs])
    fig, axes = plt.subplots(1, 4, figsize=(16, 3.8), sharey=True)
    for ax, key in zip(axes, ("m", "b", "c", "alpha"), strict=True):
        for K, mk in ((1, "o"), (2, "s"), (3, "^")):
            y = np.array([abs(r[f"K{K}"]["parameter_errors"][key]) for r in recs])
            ax.loglog(x, np.maximum(y, 1e-16), mk, ms=4, label=f"K={K}")
        ax.axvline(ANSATZ_TOL, color="0.5", ls=":")
        ax.set_xlabel("one-term HB mismatch (speed, orbit)")
        ax.set_title(f"|relative error| of {key}")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, out / "param_errors.png", dpi=110, tight=False)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(5.5, 4))
    for K, mk in ((1, "o"), (2, "s"), (3, "^")):
        y = np.array([abs(r[f"K{K}"]["speed_error"]) for r in recs])
        ax.loglog(x, np.maximum(y, 1e-16), mk, ms=4, label=f"K={K}")
    ax.axvline(ANSATZ_TOL, color="0.5", ls=":")
    ax.axhline(SPEED_TOL, color="r", ls="--", lw=0.8, label="0.5 %")
    ax.set_xlabel("one-term HB mismatch (speed, orbit) of the original")
    ax.set_ylabel("|surrogate / original mean speed - 1|")
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, out / "speed_errors.png", dpi=110, tight=False)
    plt.close(fig)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    print(strict_json(main(quick=args.quick)))
