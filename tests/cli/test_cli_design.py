"""--design FILE in place of the radii, and --tool / --pivot on ik and fk."""

import json

import numpy as np
import pytest
from support import DEFAULT, perturbed

from hybridpm import forward_kinematics, inverse_kinematics
from hybridpm.cli.main import main
from hybridpm.io.designfile import write_design
from hybridpm.io.ikd import sample_rows, write_ikd
from hybridpm.model.toolframe import ToolFrame, platform_from_commands
from hybridpm.model.units import actuators_to_display, pose_from_display

POSE = ["20", "-30", "2100", "3", "-2", "10"]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def machine(tmp_path):
    design = perturbed(DEFAULT, 7)
    path = tmp_path / "machine.json"
    write_design(path, design)
    return design, str(path)


def test_a_design_file_gives_the_same_answers_as_the_core(capsys, machine, tmp_path):
    design, path = machine
    code, out, _ = run(capsys, "ik", "--design", path, "--pose", *POSE, "--json")
    expected = actuators_to_display(
        inverse_kinematics(design, pose_from_display(np.array(POSE, float)))
    )
    assert code == 0
    np.testing.assert_allclose(
        json.loads(out)["motors_deg"] + json.loads(out)["pistons"], expected, rtol=1e-14
    )
    ikd = tmp_path / "run.ikd"
    write_ikd(
        ikd,
        design,
        sample_rows([0.0], [design.reset_pose], [inverse_kinematics(design, design.reset_pose)]),
    )
    code, out2, _ = run(capsys, "ik", "--design", str(ikd), "--pose", *POSE, "--json")
    assert code == 0 and out2 == out
    # the thesis design from a file equals the radii
    small = tmp_path / "small.json"
    small.write_text('{"inner_radius": 1000, "outer_radius": 1500, "stroke": 2000}')
    a = run(capsys, "ik", "--design", str(small), "--pose", *POSE, "--json")[1]
    b = run(
        capsys,
        "ik",
        "--inner-radius",
        "1000",
        "--outer-radius",
        "1500",
        "--stroke",
        "2000",
        "--pose",
        *POSE,
        "--json",
    )[1]
    assert a == b


@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--inner-radius", "1000"], "not both"),
        ([], None),
    ],
)
def test_design_and_radii_together_or_neither(capsys, machine, extra, needle):
    _, path = machine
    argv = ["ik", "--pose", *POSE] + (["--design", path] + extra if needle else [])
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert (needle or "required: --inner-radius, --outer-radius (or --design FILE)") in err


def test_stroke_is_required_with_the_radii_where_a_command_needs_it(capsys):
    code, _, err = run(
        capsys,
        "dynamics",
        "--inner-radius",
        "1000",
        "--outer-radius",
        "1500",
        "--mass",
        "10",
        "--trajectory",
        "rest:1",
    )
    assert code == 2 and "--stroke" in err


def test_bad_design_file_is_one_line(capsys, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"inner_radius": 1000, "outer_radius": 1500, "joint_axes": 3}')
    home = ["--motors", "90", "90", "90", "--pistons", "2000", "2000", "2000"]
    code, out, err = run(capsys, "fk", "--design", str(bad), *home)
    assert code == 2 and "joint_axes" in err and "bad.json" in err
    assert len(err.strip().splitlines()) == 1
    code, _, err = run(capsys, "fk", "--design", str(tmp_path / "none.json"), *home)
    assert code == 2 and "cannot read" in err


def test_tool_and_pivot_on_ik_and_fk(capsys, machine):
    design, path = machine
    tool = ["5", "-5", "150", "0", "10", "30"]
    pivot = ["0", "0", "-50"]
    code, out, _ = run(
        capsys,
        "ik",
        "--design",
        path,
        "--pose",
        *POSE,
        "--tool",
        *tool,
        "--pivot",
        *pivot,
        "--json",
    )
    data = json.loads(out)
    frame = ToolFrame.from_display(np.array(tool, float), np.array(pivot, float))
    platform = platform_from_commands(frame, pose_from_display(np.array(POSE, float)))
    np.testing.assert_allclose(
        data["motors_deg"] + data["pistons"],
        actuators_to_display(inverse_kinematics(design, platform)),
        rtol=1e-13,
    )
    code, out, _ = run(
        capsys,
        "fk",
        "--design",
        path,
        "--motors",
        *map(repr, data["motors_deg"]),
        "--pistons",
        *map(repr, data["pistons"]),
        "--tool",
        *tool,
        "--pivot",
        *pivot,
        "--guess",
        *POSE,
        "--json",
    )
    back = json.loads(out)
    assert code == 0 and back["converged"]
    np.testing.assert_allclose(back["pose"], np.array(POSE, float), atol=1e-7)
    np.testing.assert_allclose(
        back["platform_pose"][:3],
        forward_kinematics(design, inverse_kinematics(design, platform), platform).pose[:3],
        atol=1e-7,
    )
