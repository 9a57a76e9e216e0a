"""Figures and numbers of ``docs/stiffness.md``: regenerate with
``python benchmarks/make_stiffness_report.py`` (about a minute on two cores).

Writes PNGs under ``docs/img/`` and prints the numbers quoted in the report.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from hybridpm import Design  # noqa: E402
from hybridpm.analysis.compliance import compliance, weakest_stiffness  # noqa: E402
from hybridpm.analysis.deflection import deflection  # noqa: E402
from hybridpm.analysis.elastic import ActuatorStiffness, PlatformLoad  # noqa: E402
from hybridpm.analysis.reachable import reachable_mask  # noqa: E402
from hybridpm.analysis.stiffness import equal_motor_stiffness  # noqa: E402
from hybridpm.analysis.stiffness_views import stiffness_map  # noqa: E402
from hybridpm.analysis.workspace import constant_orientation_workspace  # noqa: E402
from hybridpm.dynamics import MassProperties  # noqa: E402

IMG = Path(__file__).resolve().parent.parent / "docs" / "img"
DESIGNS = {
    "default 1000/1500/2000": Design(1000, 1500, 2000),
    "iMIDAS 1500/2000/4000": Design(1500, 2000, 4000),
}
PISTON = 1e8  # N/m
GEARBOX = 1e7  # N m/rad: a large industrial reducer
MM = 1e-3


def _save(fig, name: str) -> None:
    fig.tight_layout()
    fig.savefig(IMG / name, dpi=80)
    plt.close(fig)
    print(f"  wrote docs/img/{name}")


def equal_springs(design: Design) -> ActuatorStiffness:
    """k_p = PISTON and the motors as stiff at their anchors at the reset pose."""
    return ActuatorStiffness(motor=equal_motor_stiffness(design, PISTON), piston=PISTON)


def on_the_axis(design: Design, heights: np.ndarray, rpy=(0.0, 0.0, 0.0)) -> np.ndarray:
    return np.column_stack([np.zeros((len(heights), 2)), heights, np.tile(rpy, (len(heights), 1))])


def axis_table(name: str, design: Design) -> None:
    springs = equal_springs(design)
    s = design.stroke
    print(f"\n## {name}: k_p = {PISTON:.3g} N/m, k_theta = {springs.motor[0]:.4g} N m/rad")
    ra, rb = design.inner_radius * MM, design.outer_radius * MM
    heights = np.array([0.6, 0.8, 1.0, 1.2, 1.4]) * s
    c = compliance(design, on_the_axis(design, heights), springs)
    for h, t, r in zip(heights, c.translational_stiffness, c.rotational_stiffness, strict=True):
        hm = h * MM
        closed = (
            1.5 * springs.motor[0] / hm**2,
            3 * PISTON,
            3 * springs.motor[0] * ra**2 / hm**2,
            1.5 * PISTON * rb**2,
        )
        print(
            f"z = {h:5.0f}: translational {t[0]:.4g} {t[1]:.4g} {t[2]:.4g} N/m; rotational "
            f"{r[0]:.4g} {r[1]:.4g} {r[2]:.4g} N m/rad; closed forms lateral {closed[0]:.4g}, "
            f"vertical {closed[1]:.4g}, yaw {closed[2]:.4g}, tilt {closed[3]:.4g}"
        )
    reset = compliance(design, design.reset_pose, ActuatorStiffness(motor=GEARBOX, piston=PISTON))
    t = reset.translational_stiffness
    print(
        f"with k_theta = {GEARBOX:.0e} N m/rad at reset: translational {t[0]:.4g}, {t[1]:.4g}, "
        f"{t[2]:.4g} N/m; a 1 kN sideways force gives {1e3 / t[0] * 1e3:.3f} mm"
    )


def loaded_effects(name: str, design: Design) -> None:
    springs = equal_springs(design)
    mass = MassProperties.uniform(150.0, design.platform_outer * MM, payload=50.0)
    load = PlatformLoad.weight(mass) + PlatformLoad.force([1000.0, 0.0, 0.0], [0.0, 0.0, 0.3])
    pose = design.reset_pose + np.array([0.2 * design.stroke, 0.0, 0.0, 0.15, 0.0, 0.3])
    for label, p in (("reset", design.reset_pose), ("off-centre, tilted, turned", pose)):
        free = compliance(design, p, springs)
        d = deflection(design, p, springs, load)
        held = compliance(design, d.equilibrium, springs, load)
        change = (
            held.translational_stiffness[0] - free.translational_stiffness[0]
        ) / free.translational_stiffness[0]
        print(
            f"{name}, {label}: 200 kg + 1 kN sideways 0.3 m up: |dp| {np.linalg.norm(d.exact[:3]) * 1e6:.3f} um, "
            f"|dphi| {np.linalg.norm(d.exact[3:]) * 1e6:.3f} urad; |exact - linear| / |exact| "
            f"{np.linalg.norm(d.difference) / np.linalg.norm(d.exact):.2e}; weakest translational "
            f"stiffness changes by {change:+.2e}"
        )


#: A general orientation for the Stewart comparison: any pure tilt (or pure yaw) keeps the
#: congruent Stewart platform singular on the axis.
TILT = tuple(math.radians(a) for a in (10.0, 5.0, 20.0))


def height_figure() -> None:
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.6))
    for row, (name, design) in enumerate(DESIGNS.items()):
        springs = equal_springs(design)
        z = np.linspace(0.55, 1.45, 60) * design.stroke
        c = compliance(design, on_the_axis(design, z), springs)
        tilted = on_the_axis(design, z, TILT)
        outside = ~reachable_mask(design, tilted)
        hybrid = np.array(weakest_stiffness(design, tilted, springs))
        stewart = np.array(weakest_stiffness(design, tilted, springs, stewart=True))
        hybrid[:, outside] = stewart[:, outside] = np.nan
        for col, values in enumerate((c.translational_stiffness, c.rotational_stiffness)):
            ax = axes[row, col]
            h = z / design.stroke
            ax.semilogy(h, values[:, 0], "C0", label="hybrid, orientation 0, weakest")
            ax.semilogy(h, values[:, 2], "C0:", label="hybrid, orientation 0, stiffest")
            ax.semilogy(h, hybrid[col], "C2-.", label="hybrid at (10, 5, 20) deg, weakest")
            ax.semilogy(h, stewart[col], "C1--", label="Stewart at (10, 5, 20) deg, weakest")
            ax.set_xlabel("height z / stroke (x = y = 0)")
            ax.set_ylabel(["translational (N/m)", "rotational (N m/rad)"][col])
            ax.set_title(name, fontsize=9)
            ax.grid(True, which="both", alpha=0.3)
    axes[0, 1].legend(fontsize=7)
    _save(fig, "stiffness_height.png")
    for name, design in DESIGNS.items():
        pose = on_the_axis(design, np.array([design.stroke]), TILT)
        h = weakest_stiffness(design, pose, equal_springs(design))
        st = weakest_stiffness(design, pose, equal_springs(design), stewart=True)
        print(
            f"{name} at (0, 0, S, 10, 5, 20 deg): hybrid {h[0][0]:.3g} N/m, {h[1][0]:.3g} N m/rad; "
            f"Stewart {st[0][0]:.3g} N/m, {st[1][0]:.3g} N m/rad"
        )


def map_figure() -> None:
    design = DESIGNS["default 1000/1500/2000"]
    springs = equal_springs(design)
    s = design.stroke
    xs, zs = np.linspace(-1.4 * s, 1.4 * s, 141), np.linspace(0.25 * s, 1.6 * s, 81)
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.4))
    for row, (label, rpy) in enumerate(
        (("orientation 0", (0, 0, 0)), ("roll 15 deg", (math.radians(15), 0, 0)))
    ):
        m = stiffness_map(design, springs, (xs, [0.0], zs), rpy)
        for col, (values, unit) in enumerate(((m.translational, "N/m"), (m.rotational, "N m/rad"))):
            ax = axes[row, col]
            image = ax.imshow(
                np.log10(values[:, 0].T),
                origin="lower",
                extent=(xs[0], xs[-1], zs[0], zs[-1]),
                aspect="equal",
                cmap="viridis",
            )
            kind = "translational" if col == 0 else "rotational"
            ax.set_title(f"weakest {kind} stiffness, y = 0, {label}", fontsize=9)
            ax.set_xlabel("x (mm)")
            ax.set_ylabel("z (mm)")
            fig.colorbar(image, ax=ax, label=f"log10 ({unit})")
        inside = m.reachable[:, 0]
        print(
            f"map y = 0, {label}: weakest translational {np.nanmin(m.translational):.3g} .. "
            f"{np.nanmax(m.translational):.3g} N/m, rotational {np.nanmin(m.rotational):.3g} .. "
            f"{np.nanmax(m.rotational):.3g} N m/rad over {inside.sum()} nodes"
        )
    _save(fig, "stiffness_map.png")


def radii_figure() -> None:
    inner = [600.0, 800.0, 1000.0, 1200.0, 1400.0]
    outer = [1000.0, 1250.0, 1500.0, 1750.0, 2000.0, 2250.0]
    springs = ActuatorStiffness(
        motor=equal_motor_stiffness(Design(1000, 1500, 2000), PISTON), piston=PISTON
    )
    grids = np.full((4, len(outer), len(inner)), np.nan)
    for i, a in enumerate(inner):
        for j, b in enumerate(outer):
            if b <= a:
                continue
            design = Design(a, b, 2000.0)
            reset = weakest_stiffness(design, design.reset_pose, springs)
            poses = constant_orientation_workspace(design, resolution=24).poses()
            grids[:2, j, i] = reset
            if len(poses):
                worst = weakest_stiffness(design, poses, springs)
                grids[2:, j, i] = [np.min(w) for w in worst]
    titles = [
        "weakest translational at reset (N/m)",
        "weakest rotational at reset (N m/rad)",
        "worst translational over the workspace (N/m)",
        "worst rotational over the workspace (N m/rad)",
    ]
    fig, axes = plt.subplots(2, 2, figsize=(9, 6.4))
    for ax, grid, title in zip(axes.flat, grids, titles, strict=True):
        image = ax.imshow(grid, origin="lower", aspect="auto")
        ax.set_xticks(range(len(inner)), [f"{v:g}" for v in inner])
        ax.set_yticks(range(len(outer)), [f"{v:g}" for v in outer])
        ax.set_xlabel("inner radius (mm)")
        ax.set_ylabel("outer radius (mm)")
        ax.set_title(title, fontsize=9)
        fig.colorbar(image, ax=ax)
    _save(fig, "stiffness_radii.png")
    print("\n## radii (stroke 2000, k_theta 4e8, k_p 1e8); rows r_b, columns r_a")
    for title, grid in zip(titles, grids, strict=True):
        print(title)
        for b, row in zip(outer, grid, strict=True):
            print(f"  r_b {b:6.0f}: " + " ".join(f"{v:10.4g}" for v in row))


def stewart_figure() -> None:
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    for (name, design), ax in zip(DESIGNS.items(), axes, strict=True):
        springs = equal_springs(design)
        rng = np.random.default_rng(0)
        s = design.stroke
        hi = np.array([1.5 * s, 1.5 * s, 1.6 * s, math.pi / 2, math.pi / 2, math.pi / 2])
        lo = -hi
        lo[2] = 0.0
        poses = rng.uniform(lo, hi, (400_000, 6))
        poses = poses[reachable_mask(design, poses)]
        hybrid = weakest_stiffness(design, poses, springs)
        stewart = weakest_stiffness(design, poses, springs, stewart=True)
        bins = np.logspace(-2, 9.5, 60)
        ax.hist(np.abs(hybrid[0]), bins, alpha=0.6, label="hybrid")
        ax.hist(np.abs(stewart[0]), bins, alpha=0.6, label="Stewart counterpart")
        ax.set_xscale("log")
        ax.set_xlabel("weakest translational stiffness (N/m)")
        ax.set_ylabel("reachable poses")
        ax.set_title(name, fontsize=9)
        ax.legend(fontsize=8)
        for label, (t, r) in (("hybrid", hybrid), ("Stewart", stewart)):
            print(
                f"{name}, {label} over {len(poses)} reachable random poses: weakest translational "
                f"median {np.median(t):.3g} (max {np.max(t):.3g}) N/m, rotational median "
                f"{np.median(r):.3g} (max {np.max(r):.3g}) N m/rad"
            )
        print(
            f"  Stewart stiffer in translation at {np.mean(stewart[0] > hybrid[0]) * 100:.2f} % "
            f"of them, in rotation at {np.mean(stewart[1] > hybrid[1]) * 100:.2f} %; median ratio "
            f"hybrid / Stewart {np.median(hybrid[0] / np.abs(stewart[0])):.3g} (translation), "
            f"{np.median(hybrid[1] / np.abs(stewart[1])):.3g} (rotation)"
        )
    _save(fig, "stiffness_stewart.png")


def main() -> None:
    IMG.mkdir(parents=True, exist_ok=True)
    for name, design in DESIGNS.items():
        axis_table(name, design)
        loaded_effects(name, design)
    print()
    height_figure()
    map_figure()
    stewart_figure()
    radii_figure()


if __name__ == "__main__":
    main()
