"""``hybridpm export-mjcf`` and ``hybridpm simulate``: files that load, JSON summaries, CSV
series, saturation, and one-line errors."""

import csv
import json

import mujoco
import numpy as np
import pytest

from hybridpm.cli.main import main

DESIGN = ["--inner-radius", "1000", "--outer-radius", "1500", "--stroke", "2000"]
KEYS = {
    "max_position_error_mm",
    "max_orientation_error_deg",
    "peak_torque_Nm",
    "peak_force_N",
    "realtime_factor",
    "saturated",
}


def _run(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_export_writes_a_model_that_loads_alone(capsys, tmp_path):
    path = tmp_path / "machine.xml"
    code, out, _ = _run(
        capsys, "export-mjcf", *DESIGN, "--payload", "20", "--payload-offset", "0", "0", "100",
        "-o", str(path),
    )  # fmt: skip
    assert code == 0 and f"wrote {path}" in out and "stand-ins" in out
    model = mujoco.MjModel.from_xml_path(str(path))
    assert [model.actuator(k).name for k in range(model.nu)] == [
        "motor1", "motor2", "motor3", "piston1", "piston2", "piston3",
    ]  # fmt: skip
    platform = model.body("platform")
    assert platform.mass[0] == pytest.approx(120.0)
    # The payload 100 mm above the platform moves the centre of mass 100 * 20 / 120 mm up.
    assert platform.ipos[2] == pytest.approx(0.1 * 20 / 120)


def test_the_length_unit_gives_the_same_model_in_metres(capsys, tmp_path):
    mm, m = tmp_path / "mm.xml", tmp_path / "m.xml"
    assert _run(capsys, "export-mjcf", *DESIGN, "-o", str(mm))[0] == 0
    metres = ["--inner-radius", "1", "--outer-radius", "1.5", "--stroke", "2", "--length-unit", "m"]
    assert _run(capsys, "export-mjcf", *metres, "-o", str(m))[0] == 0
    a, b = (mujoco.MjModel.from_xml_path(str(p)) for p in (mm, m))
    np.testing.assert_allclose(a.body_pos, b.body_pos, atol=1e-12)
    np.testing.assert_allclose(a.qpos0, b.qpos0, atol=1e-12)


def test_simulate_json_summarises_the_run(capsys):
    code, out, _ = _run(capsys, "simulate", *DESIGN, "--trajectory", "circle:200:1", "--json")
    assert code == 0
    data = json.loads(out)
    assert KEYS <= set(data)
    assert data["saturated"] is False and data["complete"] is True and data["events"] == []
    assert data["max_position_error_mm"] < 0.5
    assert len(data["peak_torque_Nm"]) == 3 and len(data["peak_force_N"]) == 3
    assert data["realtime_factor"] > 0 and data["samples"] == 1001


def test_saturated_motors_are_reported_with_exit_code_1(capsys):
    args = ["simulate", *DESIGN, "--trajectory", "circle:200:1", "--json"]
    free = json.loads(_run(capsys, *args)[1])
    limit = 0.6 * max(free["peak_torque_Nm"])
    code, out, _ = _run(capsys, *args, "--max-torque", str(limit))
    capped = json.loads(out)
    assert code == 1 and capped["saturated"] is True
    assert max(capped["peak_torque_Nm"]) <= limit * (1 + 1e-9)
    assert capped["max_position_error_mm"] > 10 * free["max_position_error_mm"]
    assert any(e["kind"] == "saturation" for e in capped["events"])
    code, text, _ = _run(capsys, *args[:-1], "--max-torque", str(limit))
    assert "saturation: Motor" in text


def test_simulate_writes_the_series_and_says_where(capsys, tmp_path):
    path = tmp_path / "run.csv"
    code, out, _ = _run(
        capsys, "simulate", *DESIGN, "--trajectory", "sine:yaw:10:1:0.5", "--controller", "pd",
        "--kp", "400", "--kd", "40", "--csv", str(path),
    )  # fmt: skip
    assert code == 0 and f"wrote {path}" in out and out.startswith("pd: 0.5 s simulated")
    with open(path) as fh:
        rows = list(csv.reader(fh))
    header, table = rows[0], np.array(rows[1:], dtype=float)
    assert header[:2] == ["time_s", "commanded_x_mm"] and "orientation_error_deg" in header
    assert table.shape == (501, len(header))
    yaw = table[:, header.index("commanded_yaw_deg")]
    assert yaw.max() == pytest.approx(10.0, abs=1e-3)


def test_a_recorded_file_can_be_simulated(capsys, tmp_path):
    from hybridpm import Design, inverse_kinematics
    from hybridpm.io.ikd import sample_rows, write_ikd
    from hybridpm.kinematics.trajectory import quintic

    design = Design(1000.0, 1500.0, 2000.0)
    goal = design.reset_pose + np.array([100.0, 50.0, 150.0, 0.05, 0.0, 0.1])
    traj = quintic(design.reset_pose, goal, 1.0, 201)
    path = tmp_path / "move.ikd"
    write_ikd(
        path, design, sample_rows(traj.times, traj.poses, inverse_kinematics(design, traj.poses))
    )
    code, out, _ = _run(capsys, "simulate", *DESIGN, "--trajectory", f"file:{path}", "--json")
    data = json.loads(out)
    assert code == 0 and data["warnings"] == [] and data["max_position_error_mm"] < 0.1


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--trajectory", "spiral:1:2"], "unknown kind 'spiral'"),
        (["--trajectory", "quintic:0,0,3200,0,0,0:1"], "leaves the design's limits"),
        (["--trajectory", "rest:1", "--kp", "1", "2"], "--kp takes one value or six"),
        (["--trajectory", "rest:1", "--samples", "1"], "--samples must be from 2 to 100,000"),
        (["--trajectory", "rest:1", "--mass", "0"], "need a positive mass"),
        (["--trajectory", "rest:1", "--rate", "-5"], "rate must be positive"),
        (["--trajectory", "rest:1", "--controller", "lqr"], "invalid choice: 'lqr'"),
        (["--trajectory", "file:/no/such.ikd"], "cannot read /no/such.ikd"),
    ],
)
def test_bad_simulations_give_one_line_and_exit_2(capsys, args, message):
    code, out, err = _run(capsys, "simulate", *DESIGN, *args)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("hybridpm: error: ") and message in err


def test_an_unwritable_model_file_gives_one_line(capsys, tmp_path):
    code, _, err = _run(capsys, "export-mjcf", *DESIGN, "-o", str(tmp_path / "no" / "m.xml"))
    assert code == 2 and err.count("\n") == 1 and "cannot write" in err


@pytest.mark.parametrize("command", ["export-mjcf", "simulate"])
def test_help_gives_an_example(capsys, command):
    with pytest.raises(SystemExit) as info:
        main([command, "--help"])
    out = capsys.readouterr().out
    assert info.value.code == 0 and f"hybridpm {command} --inner-radius" in out
    if command == "simulate":
        assert "circle:RADIUS:PERIOD" in out and "computed-torque" in out
