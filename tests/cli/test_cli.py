"""The hybridpm console script: kinematics sub-commands and bad input."""

import json
import shlex
import subprocess
import sys

import numpy as np
import pytest
from support import DEFAULT, perturbed, subcommands

from hybridpm import Design, inverse_kinematics, leg_joints
from hybridpm.cli.main import COMMANDS, build_parser, main
from hybridpm.io.designfile import write_design
from hybridpm.kinematics.inverse import LIMIT_NAMES, sphere_angles
from hybridpm.model.units import actuators_to_display, pose_from_display


def sh(line: str) -> list[str]:
    """The words of a command line (as a shell splits it)."""
    return shlex.split(line)


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_ik_json_imidas_example(capsys):
    code, out, _ = run(
        capsys,
        *sh(
            "ik --inner-radius 1500 --outer-radius 2000 --stroke 4000 --pose 0 1 2796 0 0 0 --json"
        ),
    )
    data = json.loads(out)
    assert code == 0 and data["reachable"] is True
    assert [round(v, 2) for v in data["motors_deg"]] == [90.00, 89.98, 90.02]
    assert [round(v, 2) for v in data["pistons"]] == [2796.00] * 3


def test_ik_text_reports_unreachable_limits_with_exit_code_1(capsys):
    code, out, _ = run(
        capsys,
        *sh("ik --inner-radius 1000 --outer-radius 1500 --pose 0 0 3500 0 0 0"),
    )
    assert (
        code == 1
        and "unreachable" in out
        and "Piston 1: 3500.00 is above the maximum 3000.00" in out
    )


def _expected_value(design, pose, name):
    """A limit's value in display units by the leg model (an independent route)."""
    act = actuators_to_display(inverse_kinematics(design, pose))
    joints = leg_joints(design, pose)
    kind, number = name.split()[0], int(name.split()[1])
    if kind == "Motor":
        return act[number - 1]
    if kind == "Piston":
        return act[number + 2]
    if name.endswith("length"):
        return joints[number - 1, 2]
    if name.endswith("U-joint"):
        return np.degrees(joints[number - 1, 1])
    return np.degrees(sphere_angles(design, pose)[number - 1])


@pytest.mark.parametrize(
    "pose",
    [[400, -300, 2900, 25, -10, 40], [2000, 0, 500, 0, 0, 0], [0, 2500, 900, 0, 0, 0]],
)
def test_ik_json_lists_the_violated_limits_in_display_units(capsys, tmp_path, pose):
    design = perturbed(DEFAULT, 4)
    path = tmp_path / "machine.json"
    write_design(path, design)
    code, out, _ = run(capsys, "ik", "--design", str(path), "--pose", *map(str, pose), "--json")
    data = json.loads(out)
    assert code == 1 and data["reachable"] is False and data["violations"]
    rad = pose_from_display(np.array(pose, dtype=float))
    lo, hi = design.derived.limit_bounds
    for v in data["violations"]:
        col = LIMIT_NAMES.index(v["name"])
        angle = v["name"].startswith("Motor") or "joint" in v["name"]
        allowed = np.degrees([lo[col], hi[col]]) if angle else [lo[col], hi[col]]
        assert v["value"] == pytest.approx(_expected_value(design, rad, v["name"]), rel=1e-10)
        assert v["allowed"] == pytest.approx(allowed, rel=1e-10)
        assert not v["allowed"][0] <= v["value"] <= v["allowed"][1]
    # Every limit outside its range is listed, none inside.
    listed = {v["name"] for v in data["violations"]}
    for col, name in enumerate(LIMIT_NAMES):
        value = _expected_value(design, rad, name)
        angle = name.startswith("Motor") or "joint" in name
        low, high = np.degrees([lo[col], hi[col]]) if angle else (lo[col], hi[col])
        assert (name in listed) == (not low - 1e-9 <= value <= high + 1e-9)


def test_ik_json_of_a_reachable_pose_lists_no_violation(capsys):
    code, out, _ = run(
        capsys,
        *sh("ik --inner-radius 1000 --outer-radius 1500 --pose 0 0 2000 0 0 0 --json"),
    )
    assert code == 0 and json.loads(out)["violations"] == []


def test_fk_json_round_trip(capsys):
    d = Design(1000, 1500, 2000)
    pose = np.array([30.0, -20.0, 1800.0, 3.0, -2.0, 10.0])
    rad = pose.copy()
    rad[3:] = np.radians(rad[3:])
    act = inverse_kinematics(d, rad)
    args = [
        *sh("fk --inner-radius 1000 --outer-radius 1500 --motors"),
        *map(str, np.degrees(act[:3])),
        "--pistons",
        *map(str, act[3:]),
        "--json",
    ]
    code, out, _ = run(capsys, *args)
    data = json.loads(out)
    assert code == 0 and data["converged"] is True and data["iterations"] > 0
    np.testing.assert_allclose(data["pose"], pose, atol=1e-7)
    code, out, _ = run(capsys, *args, "--all", "--guess", *map(str, pose))
    poses = json.loads(out)["poses"]
    assert len(poses) >= 2
    np.testing.assert_allclose(poses[0], pose, atol=1e-7)


def test_fk_no_solution_is_reported(capsys):
    code, out, _ = run(
        capsys,
        *sh(
            "fk --inner-radius 1000 --outer-radius 1500 --motors 90 90 90 --pistons 10 10 8000 --json"
        ),
    )
    data = json.loads(out)
    assert code == 1 and data["converged"] is False and data["pose"] is None


@pytest.mark.parametrize(
    "argv, needle",
    [
        (
            sh("ik --inner-radius 2000 --outer-radius 1500 --pose 0 0 1 0 0 0"),
            "outer_radius",
        ),
        (
            sh("ik --inner-radius 1000 --outer-radius 1500 --pose 0 0 1"),
            "--pose",
        ),
        (
            sh("ik --inner-radius abc --outer-radius 1500 --pose 0 0 1 0 0 0"),
            "--inner-radius",
        ),
        (
            sh("ik --inner-radius 1000 --outer-radius 1500 --pose nan 0 1 0 0 0"),
            "finite",
        ),
        (
            sh("fk --inner-radius 1000 --outer-radius 1500 --motors 90 90 90 --pistons 1 -1 1"),
            "positive",
        ),
        (["nonsense"], "invalid choice"),
    ],
)
def test_bad_input_is_one_line_with_exit_code_2(capsys, argv, needle):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and needle in err


def test_console_script_runs_as_a_program():
    proc = subprocess.run(
        [
            sys.executable,
            *sh(
                "-m hybridpm.cli ik --inner-radius 1000 --outer-radius 1500 --pose 0 0 2000 0 0 0 --json"
            ),
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    assert json.loads(proc.stdout)["pistons"] == [2000.0, 2000.0, 2000.0]


def test_the_command_table_names_the_module_that_registers_each_command():
    assert list(subcommands(build_parser())) == list(COMMANDS)  # the help's order is the table's
    for command, module in COMMANDS.items():
        siblings = [c for c, m in COMMANDS.items() if m == module]
        assert list(subcommands(build_parser(command))) == siblings, command


def test_a_command_imports_only_its_own_module():
    # The optimiser's and the calibration's modules (numba, pymoo) and scipy.optimize would
    # cost every ik about a second.
    script = (
        "import sys; from hybridpm.cli.main import main; main(sys.argv[1:]); print(*sys.modules)"
    )
    argv = sh("ik --inner-radius 1000 --outer-radius 1500 --pose 0 0 2000 0 0 0 --json")
    proc = subprocess.run(
        [sys.executable, "-c", script, *argv], capture_output=True, text=True, check=True
    )
    *answer, loaded = proc.stdout.strip().split("\n")
    assert json.loads("\n".join(answer))["pistons"] == [2000.0, 2000.0, 2000.0]
    loaded = set(loaded.split())
    assert "hybridpm.cli.kinematics" in loaded
    others = {f"hybridpm.cli.{m}" for m in COMMANDS.values()} - {"hybridpm.cli.kinematics"}
    assert not others & loaded and not {"numba", "pymoo", "scipy.optimize"} & loaded
