"""The continuation section of the Floquet report: where along the forcing amplitude the
limit cycle loses stability, of which kind, and what it becomes (computed by
:func:`swimopt.periodic.floquet_study.compute_bifurcations`; rendered here).

At the problem's ``Omega`` the orbit is continued in ``A`` (pseudo-arclength,
:func:`swimopt.continuation`) from the problem's amplitude down to a twentieth of the
report's lowest ``A`` (below the map's first grid line, where the slip's pitchfork
lies), with ``u_y = 0`` and with the problem's slip; at the first branch point the
turning branch is followed (:func:`swimopt.switch_branch`) and its circle reported.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..plotting import pyplot, save_figure

__all__ = ["figures", "plot_bifurcations", "section"]


def plot_bifurcations(res: dict[str, Any]):
    """Mean speed and turning rate against ``A`` for every branch."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for (name, branch), color in zip(res["branches"].items(), ("k", "C0"), strict=False):
        branch.plot(axes[0], y="mean_speed", color=color, label=name)
        branch.plot(axes[1], y="turning_rate", color=color)
    if res["turning"] is not None:
        res["turning"].plot(axes[0], y="mean_speed", color="C2")
        res["turning"].plot(axes[1], y="turning_rate", color="C2")
    axes[0].set_xscale("log")
    axes[1].set_xscale("log")
    axes[0].set_title("mean speed (solid stable, dashed unstable)")
    axes[1].set_title("mean turning rate")
    return fig


def figures(res: dict[str, Any], out: Path) -> dict[str, Path]:
    """The section's figure, saved into ``out``."""
    return {"bifurcations": save_figure(plot_bifurcations(res), out / "bifurcations.png", dpi=110)}


def section(res: dict[str, Any], L: list[str]) -> None:
    """The report's Markdown section."""
    lo, hi = res["bounds"]
    L.append("## Continuation and bifurcations\n")
    L.append(
        f"Pseudo-arclength continuation in A over [{lo:.4g}, {hi:.4g}] at the problem's "
        "Omega (collocation with CasADi Jacobians; special points located to 1e-11 in A "
        "by test functions on the multipliers and the bordered determinant).\n"
    )
    L.append("![bifurcation diagram](bifurcations.png)\n")
    L.append("| branch | points | wall time [s] | special points |")
    L.append("|---|---|---|---|")
    for name, b in res["branches"].items():
        sps = "; ".join(
            f"{sp.kind} at A = {sp.value:.10g} ({sp.symmetry}, multipliers "
            + ", ".join(f"{m.real:.8g}" for m in sp.multipliers)
            + ")"
            for sp in b.special_points
        )
        L.append(f"| {name} | {len(b)} | {b.wall_time_s:.2f} | {sps or 'none'} |")
    t = res["turning"]
    if t is not None:
        last = t.dataset.isel(point=-1)
        L.append(
            f"\nAt the branch point the symmetric gait becomes unstable and two mirror-image "
            f"turning gaits are born. At A = {float(last.parameter):.4g} the turning gait "
            f"turns at {float(last.turning_rate):.5g} rad/time, its contact point sweeping "
            f"a circle of radius {float(last.radius):.5g} at {abs(float(last.mean_speed)):.5g} "
            f"({'stable' if bool(last.stable) else 'unstable'}, spectral radius "
            f"{float(last.spectral_radius):.6f}).\n"
        )
    else:
        L.append("\nNo branch point on these branches: the gait keeps its symmetry.\n")
