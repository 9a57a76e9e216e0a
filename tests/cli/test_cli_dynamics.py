"""``hybridpm dynamics``: JSON peaks, CSV time series, limits, and one-line errors."""

import csv
import json

import numpy as np
import pytest

from hybridpm.cli.main import main

BASE = ["dynamics", "--inner-radius", "1000", "--outer-radius", "1500", "--stroke", "2000"]


def _run(capsys, *args):
    code = main([*BASE, *args])
    out, err = capsys.readouterr()
    return code, out, err


def test_rest_json_gives_the_weight_on_the_pistons(capsys):
    code, out, _ = _run(
        capsys, "--mass", "150", "--payload", "30", "--trajectory", "rest:2", "--json"
    )
    assert code == 0
    data = json.loads(out)
    assert data["peak_torque_Nm"] == pytest.approx([0, 0, 0], abs=1e-9)
    assert data["peak_force_N"] == pytest.approx([9.81 * 180 / 3] * 3)
    assert data["peak_motor_speed_rad_s"] == [0, 0, 0] and data["peak_piston_speed_m_s"] == [
        0,
        0,
        0,
    ]
    assert data["samples"] == 501 and data["duration_s"] == 2.0
    assert data["reachable"] is True and data["exceedances"] == []


def test_text_output_lists_every_actuator(capsys):
    code, out, _ = _run(capsys, "--mass", "100", "--trajectory", "circle:200:2")
    assert code == 0
    for name in ("Motor 1", "Motor 3", "Piston 1", "Piston 3"):
        assert name in out
    assert "501 samples over 2 s (newton-euler)" in out


def test_csv_holds_the_time_series(capsys, tmp_path):
    path = tmp_path / "series.csv"
    code, out, _ = _run(
        capsys,
        "--mass",
        "100",
        "--trajectory",
        "quintic:0,0,2300,0,0,20:1.5",
        "--samples",
        "101",
        "--csv",
        str(path),
        "--json",
    )
    assert code == 0
    peaks = json.loads(out)
    with open(path) as fh:
        rows = list(csv.reader(fh))
    header, table = rows[0], np.array(rows[1:], dtype=float)
    assert header[:7] == ["time_s", "x_mm", "y_mm", "z_mm", "roll_deg", "pitch_deg", "yaw_deg"]
    assert table.shape == (101, 25)
    col = {name: i for i, name in enumerate(header)}
    np.testing.assert_allclose(table[:, col["time_s"]], np.linspace(0, 1.5, 101))
    np.testing.assert_allclose(table[-1, col["z_mm"]], 2300)
    np.testing.assert_allclose(table[-1, col["yaw_deg"]], 20)
    torques = table[:, [col[f"torque_{k}_Nm"] for k in (1, 2, 3)]]
    forces = table[:, [col[f"force_{k}_N"] for k in (1, 2, 3)]]
    speeds = table[:, [col[f"piston_speed_{k}_m_s"] for k in (1, 2, 3)]]
    np.testing.assert_allclose(np.abs(torques).max(axis=0), peaks["peak_torque_Nm"])
    np.testing.assert_allclose(np.abs(forces).max(axis=0), peaks["peak_force_N"])
    np.testing.assert_allclose(np.abs(speeds).max(axis=0), peaks["peak_piston_speed_m_s"])
    # The motion ends at rest at 2300 mm: piston lengths of the end pose, in metres.
    lengths = table[-1, [col[f"piston_{k}_m"] for k in (1, 2, 3)]]
    assert np.all((lengths > 2.2) & (lengths < 2.4))


def test_methods_agree_on_the_command_line(capsys):
    args = [
        "--mass",
        "80",
        "--payload",
        "20",
        "--payload-offset",
        "100",
        "0",
        "50",
        "--trajectory",
        "sine:roll:5:1:1",
        "--json",
    ]
    ne = json.loads(_run(capsys, *args)[1])
    la = json.loads(_run(capsys, *args, "--method", "lagrange")[1])
    np.testing.assert_allclose(ne["peak_torque_Nm"], la["peak_torque_Nm"], rtol=1e-9)
    np.testing.assert_allclose(ne["peak_force_N"], la["peak_force_N"], rtol=1e-9)


def test_exceeded_limits_are_reported_with_exit_code_1(capsys):
    code, out, _ = _run(
        capsys,
        "--mass",
        "100",
        "--trajectory",
        "sine:yaw:20:1:1",
        "--max-torque",
        "50",
        "--max-piston-speed",
        "10",
    )
    assert code == 1
    lines = [line for line in out.splitlines() if line.startswith("limit exceeded: ")]
    assert lines and all("torque" in line and "exceeds the limit 50 N m" in line for line in lines)
    assert {line.split()[2] + " " + line.split()[3] for line in lines} == {
        "Motor 1",
        "Motor 2",
        "Motor 3",
    }


def test_unreachable_samples_are_warned_about(capsys):
    code, out, _ = _run(
        capsys, "--mass", "100", "--trajectory", "quintic:0,0,3500,0,0,0:1", "--json"
    )
    data = json.loads(out)
    assert code == 0 and data["reachable"] is False and data["unreachable_from_s"] > 0
    _, text, _ = _run(capsys, "--mass", "100", "--trajectory", "quintic:0,0,3500,0,0,0:1")
    assert "warning:" in text and "Piston" in text


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("spiral:1:2", "unknown kind 'spiral'"),
        ("circle:abc:2", "RADIUS must be a number, got 'abc'"),
        ("circle:100:-2", "period must be positive"),
        ("circle:100", "circle takes 2 or 3 ':'-separated fields, got 1"),
        ("quintic:1,2,3:1", "a pose needs 6 comma-separated numbers"),
        ("sine:w:1:1:1", "unknown coordinate 'w'"),
        ("sine:x:1:0:1", "frequency must be positive"),
        ("rest:0", "duration must be positive"),
        ("rest:nan", "T must be finite"),
        ("file:", "file needs a PATH"),
    ],
)
def test_bad_specs_give_one_line_and_exit_2(capsys, spec, message):
    code, out, err = _run(capsys, "--mass", "100", "--trajectory", spec)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("hybridpm: error: ") and message in err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--mass", "-1", "--trajectory", "rest:1"], "mass must be finite and >= 0"),
        (
            ["--mass", "1", "--samples", "1", "--trajectory", "rest:1"],
            "--samples must be from 2 to 100,000",
        ),
        (["--mass", "1", "--max-force", "0", "--trajectory", "rest:1"], "force must be positive"),
        (["--trajectory", "rest:1"], "--mass"),
    ],
)
def test_bad_options_give_one_line_and_exit_2(capsys, args, message):
    code, _, err = _run(capsys, *args)
    assert code == 2 and err.count("\n") == 1 and message in err


def test_help_documents_the_spec_language(capsys):
    with pytest.raises(SystemExit) as info:
        main(["dynamics", "--help"])
    out = capsys.readouterr().out
    assert info.value.code == 0
    for word in (
        "rest:T",
        "quintic:X,Y,Z,R,P,W:T",
        "circle:RADIUS:PERIOD",
        "sine:COORD:AMPL:FREQ:T",
        "file:PATH",
    ):
        assert word in out


def _write_recording(path, design, traj):
    from hybridpm import inverse_kinematics
    from hybridpm.io.ikd import sample_rows, write_ikd

    write_ikd(
        path, design, sample_rows(traj.times, traj.poses, inverse_kinematics(design, traj.poses))
    )


def test_a_recorded_file_gives_the_efforts_of_the_motion_it_samples(capsys, tmp_path):
    from hybridpm import Design
    from hybridpm.kinematics.trajectory import quintic

    design = Design(1000.0, 1500.0, 2000.0)
    goal = design.reset_pose + np.array([150.0, -100.0, 200.0, 0.1, -0.05, 0.2])
    path = tmp_path / "move.ikd"
    _write_recording(path, design, quintic(design.reset_pose, goal, 2.0, 801))
    args = ["--mass", "120", "--payload", "30", "--json"]
    code, out, _ = _run(capsys, *args, "--trajectory", f"file:{path}")
    assert code == 0
    recorded = json.loads(out)
    spec = "quintic:150,-100,2200,{},{},{}:2".format(*np.degrees(goal[3:]))
    exact = json.loads(_run(capsys, *args, "--trajectory", spec)[1])
    assert recorded["samples"] == 801 and recorded["warnings"] == []
    # The spline through the samples differentiates the recorded motion closely.
    np.testing.assert_allclose(recorded["peak_force_N"], exact["peak_force_N"], rtol=1e-4)
    np.testing.assert_allclose(recorded["peak_torque_Nm"], exact["peak_torque_Nm"], rtol=1e-3)
    np.testing.assert_allclose(
        recorded["peak_piston_speed_m_s"], exact["peak_piston_speed_m_s"], rtol=1e-4
    )
    # The same file read with metres as the design unit: its millimetres are converted.
    metres = ["--inner-radius", "1", "--outer-radius", "1.5", "--stroke", "2", "--length-unit", "m"]
    code = main(["dynamics", *metres, *args, "--trajectory", f"file:{path}"])
    in_metres = json.loads(capsys.readouterr().out)
    assert code == 0 and in_metres["warnings"] == []
    np.testing.assert_allclose(in_metres["peak_force_N"], recorded["peak_force_N"], rtol=1e-10)


def test_a_recording_of_another_design_is_warned_about(capsys, tmp_path):
    from hybridpm import Design
    from hybridpm.kinematics.trajectory import sine

    design = Design(1000.0, 1600.0, 2000.0)
    path = tmp_path / "other.ikd"
    _write_recording(path, design, sine(design.reset_pose, "z", 50.0, 1.0, 1.0, 101))
    code, out, _ = _run(capsys, "--mass", "100", "--trajectory", f"file:{path}")
    assert code == 0 and "warning:" in out and "1600" in out


def test_bad_recordings_give_one_line_and_exit_2(capsys, tmp_path):
    missing = tmp_path / "missing.ikd"
    code, _, err = _run(capsys, "--mass", "100", "--trajectory", f"file:{missing}")
    assert code == 2 and err.count("\n") == 1 and "cannot read" in err
    broken = tmp_path / "broken.ikd"
    broken.write_text("# hybridpm ikd 1\nnot numbers\n")
    code, _, err = _run(capsys, "--mass", "100", "--trajectory", f"file:{broken}")
    assert code == 2 and err.count("\n") == 1 and "broken.ikd: line" in err


def test_a_motion_through_a_near_singular_pose_is_warned_about(capsys):
    # Yawing the home pose by about -117 degrees brings J_x close to singular.
    args = ["--mass", "100", "--trajectory", "sine:yaw:-130:0.25:1"]
    data = json.loads(_run(capsys, *args, "--json")[1])
    assert data["min_inverse_condition"] < 1e-3
    text = _run(capsys, *args)[1]
    assert "warning: near a singularity" in text
    calm = json.loads(
        _run(capsys, "--mass", "100", "--trajectory", "sine:yaw:20:0.5:1", "--json")[1]
    )
    assert calm["min_inverse_condition"] > 1e-2
