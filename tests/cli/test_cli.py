"""The hybridpm console script: kinematics sub-commands and bad input."""

import json
import subprocess
import sys

import numpy as np
import pytest

from hybridpm import Design, inverse_kinematics
from hybridpm.cli.main import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_ik_json_imidas_example(capsys):
    code, out, _ = run(capsys, "ik", "--inner-radius", "1500", "--outer-radius", "2000", "--stroke", "4000", "--pose", "0", "1", "2796", "0", "0", "0", "--json")
    data = json.loads(out)
    assert code == 0 and data["reachable"] is True
    assert [round(v, 2) for v in data["motors_deg"]] == [90.00, 89.98, 90.02]
    assert [round(v, 2) for v in data["pistons"]] == [2796.00] * 3


def test_ik_text_reports_unreachable_limits(capsys):
    code, out, _ = run(capsys, "ik", "--inner-radius", "1000", "--outer-radius", "1500", "--pose", "0", "0", "3500", "0", "0", "0")
    assert code == 0 and "unreachable" in out and "Piston 1" in out


def test_fk_json_round_trip(capsys):
    d = Design(1000, 1500, 2000)
    pose = np.array([30.0, -20.0, 1800.0, 3.0, -2.0, 10.0])
    rad = pose.copy()
    rad[3:] = np.radians(rad[3:])
    act = inverse_kinematics(d, rad)
    args = ["fk", "--inner-radius", "1000", "--outer-radius", "1500", "--motors", *map(str, np.degrees(act[:3])), "--pistons", *map(str, act[3:]), "--json"]
    code, out, _ = run(capsys, *args)
    data = json.loads(out)
    assert code == 0 and data["converged"] is True and data["iterations"] > 0
    np.testing.assert_allclose(data["pose"], pose, atol=1e-7)
    code, out, _ = run(capsys, *args, "--all", "--guess", *map(str, pose))
    poses = json.loads(out)["poses"]
    assert len(poses) >= 2
    np.testing.assert_allclose(poses[0], pose, atol=1e-7)


def test_fk_no_solution_is_reported(capsys):
    code, out, _ = run(capsys, "fk", "--inner-radius", "1000", "--outer-radius", "1500", "--motors", "90", "90", "90", "--pistons", "10", "10", "8000", "--json")
    data = json.loads(out)
    assert code == 1 and data["converged"] is False and data["pose"] is None


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["ik", "--inner-radius", "2000", "--outer-radius", "1500", "--pose", "0", "0", "1", "0", "0", "0"], "outer_radius"),
        (["ik", "--inner-radius", "1000", "--outer-radius", "1500", "--pose", "0", "0", "1"], "--pose"),
        (["ik", "--inner-radius", "abc", "--outer-radius", "1500", "--pose", "0", "0", "1", "0", "0", "0"], "--inner-radius"),
        (["ik", "--inner-radius", "1000", "--outer-radius", "1500", "--pose", "nan", "0", "1", "0", "0", "0"], "finite"),
        (["fk", "--inner-radius", "1000", "--outer-radius", "1500", "--motors", "90", "90", "90", "--pistons", "1", "-1", "1"], "positive"),
        (["nonsense"], "invalid choice"),
    ],
)
def test_bad_input_is_one_line_with_exit_code_2(capsys, argv, needle):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and needle in err


def test_console_script_runs_as_a_program():
    proc = subprocess.run(
        [sys.executable, "-m", "hybridpm.cli", "ik", "--inner-radius", "1000", "--outer-radius", "1500", "--pose", "0", "0", "2000", "0", "0", "0", "--json"],
        capture_output=True, text=True, check=True,
    )
    assert json.loads(proc.stdout)["pistons"] == [2000.0, 2000.0, 2000.0]
