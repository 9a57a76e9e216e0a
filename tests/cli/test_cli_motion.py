"""hybridpm check-trajectory and setpoints; csv: trajectories in every SPEC."""

import json

import numpy as np
from support import DEFAULT

from hybridpm.cli.main import main
from hybridpm.io.trajectorycsv import format_trajectory_csv
from hybridpm.kinematics import trajectory as tr
from hybridpm.kinematics.setpoints import setpoints
from hybridpm.model.toolframe import ToolFrame
from hybridpm.model.units import actuators_to_display

RADII = ["--inner-radius", "1000", "--outer-radius", "1500", "--stroke", "2000"]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _csv(tmp_path, top=2300.0):
    times = np.linspace(0.0, 2.0, 21)
    poses = np.tile(DEFAULT.reset_pose, (21, 1))
    poses[:, 2] = np.linspace(2000.0, top, 21)
    poses[:, 5] = np.linspace(0.0, 0.2, 21)
    path = tmp_path / "path.csv"
    path.write_text(format_trajectory_csv(times, poses))
    return path, times, poses


def test_setpoints_of_a_csv_trajectory_in_a_tool_frame(capsys, tmp_path):
    path, times, poses = _csv(tmp_path)
    out = tmp_path / "sp.csv"
    args = ["setpoints", *RADII, "--trajectory", f"csv:{path}", "--rate", "250", "--out", str(out)]
    code, text, err = run(capsys, *args, "--tool", "0", "0", "100", "0", "0", "0", "--velocities")
    assert code == 0 and err == "" and f"wrote {out}" in text
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    expected = setpoints(DEFAULT, tr.from_samples(times, poses), 250.0, ToolFrame((0, 0, 100)))
    assert table.shape == (501, 13)
    np.testing.assert_allclose(table[:, 0], expected.times)
    np.testing.assert_allclose(table[:, 1:7], actuators_to_display(expected.positions), rtol=1e-12)
    np.testing.assert_allclose(
        table[:, 7:], actuators_to_display(expected.velocities), rtol=1e-9, atol=1e-9
    )


def test_a_bad_motion_is_reported_and_nothing_is_written(capsys, tmp_path):
    path, _, _ = _csv(tmp_path, top=3600.0)
    code, text, _ = run(capsys, "check-trajectory", *RADII, "--trajectory", f"csv:{path}", "--json")
    data = json.loads(text)
    assert code == 1 and data["ok"] is False and data["first_bad"] > 0
    assert any("Piston" in r for r in data["reasons"]) and data["time_s"] > 0
    out = tmp_path / "sp.csv"
    argv = ["setpoints", *RADII, "--trajectory", f"csv:{path}", "--rate", "100", "--out", str(out)]
    code, text, _ = run(capsys, *argv)
    assert code == 1 and not out.exists() and "first bad sample" in text
    assert "nothing written" in text
    code, text, _ = run(capsys, *argv, "--no-check")
    assert code == 1 and out.exists()


def test_every_spec_command_takes_csv_and_errors_are_one_line(capsys, tmp_path):
    path, _, _ = _csv(tmp_path)
    code, text, _ = run(
        capsys, "dynamics", *RADII, "--mass", "100", "--trajectory", f"csv:{path}", "--json"
    )
    assert code == 0 and json.loads(text)["samples"] == 21
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s,x_mm\n0,1\n")
    for argv, needle in (
        (["check-trajectory", *RADII, "--trajectory", f"csv:{bad}"], "missing column 'y'"),
        (
            [
                "check-trajectory",
                *RADII,
                "--trajectory",
                "file:x.ikd",
                "--tool",
                "0",
                "0",
                "1",
                "0",
                "0",
                "0",
            ],
            "own tool frame",
        ),
        (
            [
                "setpoints",
                *RADII,
                "--trajectory",
                "rest:1",
                "--rate",
                "-5",
                "--out",
                str(tmp_path / "x.csv"),
            ],
            "rate must be a positive",
        ),
    ):
        code, out, err = run(capsys, *argv)
        assert code == 2 and out == "" and len(err.strip().splitlines()) == 1 and needle in err
