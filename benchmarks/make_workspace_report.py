"""Figures and numbers of ``docs/workspace.md``: regenerate with
``python benchmarks/make_workspace_report.py`` (about a minute on two cores).

Writes small PNGs under ``docs/img/`` and prints the numbers quoted in the report.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from hybridpm import Design, inverse_kinematics  # noqa: E402
from hybridpm.analysis.accuracy import (
    DEFAULT_MOTOR_SIGMA,
    DEFAULT_PISTON_SIGMA,
    dexterity,
    error_ellipsoid,
)
from hybridpm.analysis.limits import check_limits, default_leg_radius
from hybridpm.analysis.orientation import orientation_workspace, tilt_limits, yaw_range
from hybridpm.analysis.reachable import reachable_mask
from hybridpm.analysis.study import design_study
from hybridpm.analysis.workspace import constant_orientation_workspace
from hybridpm.cli.workspace import plot_design_study, write_study_csv  # noqa: E402

IMG = Path(__file__).resolve().parent.parent / "docs" / "img"
DESIGNS = {
    "default 1000/1500/2000": Design(1000, 1500, 2000),
    "iMIDAS 1500/2000/4000": Design(1500, 2000, 4000),
}
deg = math.degrees


def _save(fig, name: str) -> None:
    fig.tight_layout()
    fig.savefig(IMG / name, dpi=80)
    plt.close(fig)
    print(f"  wrote docs/img/{name}")


def summary(name: str, d: Design) -> np.ndarray:
    print(f"\n## {name} (leg radius {default_leg_radius(d):g})")
    for label, rpy, n in (
        ("orientation 0", (0, 0, 0), 100),
        ("roll 15 deg", (math.radians(15), 0, 0), 64),
    ):
        for stewart in (False, True):
            ws = constant_orientation_workspace(d, rpy, n, stewart=stewart)
            b = ws.bounds
            print(
                f"{'Stewart' if stewart else 'hybrid '} volume at {label}: {ws.volume / 1e9:.3f} +- "
                f"{ws.volume_error / 1e9:.3f} m^3; x {b[0, 0]:.0f}..{b[0, 1]:.0f}, "
                f"y {b[1, 0]:.0f}..{b[1, 1]:.0f}, z {b[2, 0]:.0f}..{b[2, 1]:.0f}"
            )
    reset = d.reset_pose
    for radius in (None, 0.0):
        yr = yaw_range(d, leg_radius=radius)
        why = check_limits(d, reset + [0, 0, 0, 0, 0, yr.high + 1e-4], radius).reasons(0)
        print(
            f"yaw range at reset (leg radius {'default' if radius is None else radius}): "
            f"{deg(yr.low):.2f}..{deg(yr.high):.2f} deg, full turn {yr.full}; "
            f"stops on: {why[0] if why else '-'}"
        )
    for stewart in (False, True):
        ow = orientation_workspace(d, resolution=24, stewart=stewart)
        print(
            f"{'Stewart' if stewart else 'hybrid '} at reset: orientation share {ow.fraction:.4f}, "
            f"largest tilt {deg(np.min(ow.max_tilt)):.1f}..{deg(np.max(ow.max_tilt)):.1f} deg"
        )
    e = error_ellipsoid(d, reset)
    print(
        f"errors at reset (motor {deg(DEFAULT_MOTOR_SIGMA):g} deg, piston {DEFAULT_PISTON_SIGMA:g}): "
        f"position axes {np.round(e.position_axes, 4).tolist()}, worst {e.position_worst:.4f}; "
        f"orientation axes (mdeg) {np.round(np.degrees(e.orientation_axes) * 1e3, 3).tolist()}, "
        f"worst {deg(e.orientation_worst) * 1e3:.3f} mdeg"
    )
    # 6-D reach by Monte Carlo over one box of poses, hybrid against Stewart.
    rng = np.random.default_rng(0)
    s, m = d.stroke, 400_000
    poses = np.zeros((m, 6))
    poses[:, :3] = rng.uniform([-1.3 * s, -1.3 * s, 0], [1.3 * s, 1.3 * s, 1.5 * s], (m, 3))
    poses[:, 3:] = rng.uniform(-math.pi / 2, math.pi / 2, (m, 3))
    hyb, stw = reachable_mask(d, poses), reachable_mask(d, poses, stewart=True)
    print(
        f"6-D Monte Carlo ({m:,} poses, |angles| < 90 deg): hybrid {hyb.sum()}, Stewart {stw.sum()}, "
        f"hybrid-only {np.sum(hyb & ~stw)}"
    )
    sample = poses[hyb][:3000]
    dh, ds = dexterity(d, sample), dexterity(d, sample, stewart=True)
    print(
        f"dexterity over {len(sample)} reachable poses: hybrid median {np.median(dh):.3f} "
        f"(min {dh.min():.3f}), Stewart median {np.median(ds):.2e} (max {ds.max():.2e})"
    )
    return sample


def figure_sections() -> None:
    fig, axes = plt.subplots(2, 2, figsize=(7.5, 5.6))
    for row, (name, d) in enumerate(DESIGNS.items()):
        for col, (label, rpy) in enumerate(
            (("orientation 0", (0, 0, 0)), ("roll 15 deg", (math.radians(15), 0, 0)))
        ):
            ws = constant_orientation_workspace(d, rpy, 64)
            x, y, z = ws.axes
            j = int(np.argmin(np.abs(y)))
            ax = axes[row, col]
            ax.imshow(
                ws.inside[:, j, :].T,
                origin="lower",
                extent=[x[0], x[-1], z[0], z[-1]],
                cmap="Blues",
            )
            ax.set_title(f"{name}, {label}: y = 0 section", fontsize=8)
            ax.set_xlabel("x (mm)", fontsize=8)
            ax.set_ylabel("z (mm)", fontsize=8)
            ax.tick_params(labelsize=7)
    _save(fig, "workspace_sections.png")


def figure_height() -> None:
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.4))
    for name, d in DESIGNS.items():
        s = d.stroke
        z = np.linspace(0.55 * s, 1.45 * s, 19)
        yaw = [deg(yaw_range(d, [0, 0, h]).high) for h in z]
        yaw_thin = [deg(yaw_range(d, [0, 0, h], leg_radius=0).high) for h in z]
        tilt = [tilt_limits(d, [0, 0, h], directions=36, samples=90, steps=20)[1] for h in z]
        axes[0].plot(z / s, yaw, label=name)
        axes[0].plot(z / s, yaw_thin, "--", label=f"{name}, thin legs")
        axes[1].plot(z / s, [deg(np.min(t)) for t in tilt], label=f"{name}, worst direction")
        axes[1].plot(z / s, [deg(np.max(t)) for t in tilt], ":", label=f"{name}, best direction")
        poses = np.zeros((len(z), 6))
        poses[:, 2] = z
        motors = error_ellipsoid(d, poses, DEFAULT_MOTOR_SIGMA, 0.0)
        pistons = error_ellipsoid(d, poses, 0.0, DEFAULT_PISTON_SIGMA)
        axes[2].plot(z / s, motors.position_axes[:, 0], label=f"{name}, motors")
        axes[2].plot(z / s, pistons.position_axes[:, 0], ":", label=f"{name}, pistons")
    axes[0].set_ylabel("largest yaw (deg)")
    axes[1].set_ylabel("largest tilt (deg)")
    axes[2].set_ylabel("1-sigma position error (mm)")
    axes[2].set_yscale("log")
    for ax in axes:
        ax.set_xlabel("platform height z / stroke")
        ax.legend(fontsize=6)
        ax.tick_params(labelsize=7)
    _save(fig, "height.png")


def figure_ik() -> None:
    # As the thesis's figures 4.17 and 4.18 (iMIDAS design): actuators against roll and z.
    d = DESIGNS["iMIDAS 1500/2000/4000"]
    fig, axes = plt.subplots(1, 2, figsize=(8.5, 3.2))
    roll = np.radians(np.linspace(-30, 30, 61))
    poses = np.zeros((roll.size, 6))
    poses[:, 2], poses[:, 3] = d.stroke, roll
    act = inverse_kinematics(d, poses)
    for k in range(3):
        axes[0].plot(np.degrees(roll), act[:, 3 + k], label=f"piston {k + 1}")
        axes[0].plot(
            np.degrees(roll),
            10 * np.degrees(act[:, k]) + 3000,
            ":",
            label=f"motor {k + 1} (x10 deg + 3000)",
        )
    axes[0].set_xlabel("roll (deg) at z = 4000")
    z = np.linspace(2500, 5500, 61)
    poses = np.zeros((z.size, 6))
    poses[:, 2], poses[:, 3] = z, math.radians(10)
    act = inverse_kinematics(d, poses)
    for k in range(3):
        axes[1].plot(z, act[:, 3 + k], label=f"piston {k + 1}")
        axes[1].plot(z, 10 * np.degrees(act[:, k]), ":", label=f"motor {k + 1} (x10 deg)")
    axes[1].set_xlabel("z (mm) at roll 10 deg")
    for ax in axes:
        ax.legend(fontsize=6)
        ax.tick_params(labelsize=7)
    _save(fig, "ik_roll_height.png")


def figure_dexterity(samples: dict) -> None:
    fig, ax = plt.subplots(figsize=(5.5, 3.2))
    bins = np.logspace(-10, 0, 41)
    for name, poses in samples.items():
        d = DESIGNS[name]
        ax.hist(dexterity(d, poses), bins=bins, histtype="step", label=f"hybrid, {name}")
        ax.hist(
            np.maximum(dexterity(d, poses, stewart=True), 1e-10),
            bins=bins,
            histtype="step",
            ls="--",
            label=f"Stewart, {name}",
        )
    ax.set_xscale("log")
    ax.set_xlabel("dexterity (inverse condition number) at reachable poses")
    ax.legend(fontsize=6)
    _save(fig, "stewart_dexterity.png")


def study() -> None:
    rows = design_study(
        [600, 800, 1000, 1200, 1400],
        [1000, 1250, 1500, 1750, 2000, 2250],
        2000,
        resolution=24,
        workers=None,
    )
    out = IMG / "study"
    out.mkdir(exist_ok=True)
    write_study_csv(rows, out / "design_study.csv")
    for path in plot_design_study(rows, out):
        print(f"  wrote {path.relative_to(IMG.parent.parent)}")
    print(
        "\ninner outer volume(m^3) roll15(m^3) share yaw_span tilt piston_pos piston_rot(mdeg) motor_pos motor_rot(mdeg) dex"
    )
    for r in rows:
        print(
            f"{r['inner_radius']:5.0f} {r['outer_radius']:5.0f} {r['volume'] / 1e9:7.3f} {r['volume_roll15'] / 1e9:7.3f} "
            f"{r['orientation_fraction']:.4f} {r['yaw_span_deg']:6.1f} {r['min_tilt_deg']:5.1f} "
            f"{r['piston_position_error']:.4f} {r['piston_orientation_error_deg'] * 1e3:.3f} "
            f"{r['motor_position_error']:.3f} {r['motor_orientation_error_deg'] * 1e3:.2f} {r['dexterity_reset']:.3f}"
        )


def main() -> None:
    IMG.mkdir(parents=True, exist_ok=True)
    samples = {name: summary(name, d) for name, d in DESIGNS.items()}
    print("\nfigures")
    figure_sections()
    figure_height()
    figure_ik()
    figure_dexterity(samples)
    study()


if __name__ == "__main__":
    main()
