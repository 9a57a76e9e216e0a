"""The command line as people use it and as hostile input tries it: plain help with an
example for every sub-command, --version, negative numbers in exponent form, every bad
input one line with exit code 2 (never a traceback, a hang or a MemoryError), valid JSON
and no numpy warning (RuntimeWarnings are errors in this module)."""

import json
import os
from importlib.metadata import version

import numpy as np
import pytest
from support import subcommands

from hybridpm import Design, inverse_kinematics
from hybridpm.cli import kinematics
from hybridpm.cli.main import build_parser, main
from hybridpm.model.units import actuators_to_display, pose_from_display

pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")

RADII = ["--inner-radius", "1000", "--outer-radius", "1500"]
HOME = ["0", "0", "2000", "0", "0", "0"]
MASS = ["--stroke", "2000", "--mass", "10"]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def strict_json(text: str):
    """JSON as the standard has it: NaN and Infinity are not numbers."""

    def refuse(constant):
        raise ValueError(f"{constant} is not JSON")

    return json.loads(text, parse_constant=refuse)


@pytest.mark.parametrize("name", sorted(subcommands(build_parser())))
def test_every_subcommand_has_plain_help_a_description_and_an_example(name, capsys):
    sub = subcommands(build_parser())[name]
    if name == "serve":  # its options and help are the app's own
        with pytest.raises(SystemExit):
            main(["serve", "--help"])
        text = capsys.readouterr().out
        assert "Start the hybridpm browser app" in text
    else:
        text = sub.format_help()
        assert sub.description
    assert "`" not in text
    assert "example" in text.lower() and f"hybridpm {name} " in text


def test_the_top_level_help_is_plain_and_lists_examples_and_exit_codes(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--help"])
    out = capsys.readouterr().out
    assert info.value.code == 0 and "`" not in out
    assert "examples:" in out and "Exit codes" in out and "--version" in out


def test_version_comes_from_the_package_metadata(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0 and capsys.readouterr().out == f"hybridpm {version('hybridpm')}\n"


@pytest.mark.parametrize(
    "pose", [["-1e3", "0", "2000", "0", "0", "0"], ["0", "0", "2000", "-.5", "-2.5E+1", "-1e1"]]
)
def test_negative_numbers_in_exponent_form_are_values(capsys, pose):
    code, out, err = run(capsys, "ik", *RADII, "--pose", *pose, "--json")
    expected = inverse_kinematics(Design(1000, 1500), pose_from_display(np.array(pose, float)))
    assert code == 0 and err == ""
    data = strict_json(out)
    np.testing.assert_allclose(
        data["motors_deg"] + data["pistons"], actuators_to_display(expected), rtol=1e-13
    )


def test_negative_motors_in_exponent_form_reach_the_solver(capsys):
    code, out, err = run(
        capsys, "fk", *RADII, "--motors", "-1e1", "90", "90", "--pistons", "2e3", "2e3", "2e3", "--json"
    )  # fmt: skip
    assert code == 1 and err == "" and strict_json(out)["converged"] is False


def test_a_degenerate_start_is_not_converged(capsys):
    # At the guess 0 every piston leg has zero length: no direction, no Newton step.
    code, out, err = run(
        capsys, "fk", *RADII, "--motors", "90", "90", "90", "--pistons", "2000", "2000", "2000",
        "--guess", "0", "0", "0", "0", "0", "0", "--json",
    )  # fmt: skip
    data = strict_json(out)
    assert code == 1 and err == "" and data["status"] == "not converged" and data["pose"] is None


def test_a_pose_with_legs_of_zero_length_is_valid_json_naming_the_limits(capsys):
    code, out, err = run(capsys, "ik", *RADII, "--pose", "0", "0", "0", "0", "0", "0", "--json")
    data = strict_json(out)
    assert code == 1 and err == ""
    cones = [v for v in data["violations"] if v["name"].endswith("spherical joint")]
    assert len(cones) == 6 and all(v["value"] is None for v in cones)
    code, out, _ = run(capsys, "ik", *RADII, "--pose", "0", "0", "0", "0", "0", "0")
    assert "Leg 1 spherical joint: undefined (the leg has zero length)" in out


def test_a_workspace_without_reachable_positions_is_valid_json(capsys):
    code, out, err = run(capsys, "workspace", *RADII, "--leg-radius", "1e6", "--resolution", "8", "--json")  # fmt: skip
    data = strict_json(out)
    assert code == 0 and err == "" and data["volume"] == 0.0
    assert data["bounds"] == [[None, None]] * 3


@pytest.fixture
def a_file(tmp_path):
    path = tmp_path / "a_file"
    path.write_text("not a directory\n")
    return str(path)


BAD = [
    (["fk", *RADII, "--motors", "90", "90", "90", "--pistons", "1e308", "1e308", "1e308", "--all"], "piston lengths must be at most 1.5e+09"),
    (["fk", *RADII, "--motors", "90", "90", "90", "--pistons", "2000", "2000", "2000", "--guess", "1e308", "0", "2000", "0", "0", "0", "--json"], "the position of --guess must be at most"),
    (["ik", *RADII, "--pose", "1e308", "0", "2000", "0", "0", "0"], "the position of --pose must be at most"),
    (["ik", *RADII, "--pose", *HOME, "--tool", "1e308", "0", "0", "0", "0", "0"], "the --tool point must be at most"),
    (["ik", *RADII, "--pose", *HOME, "--pivot", "0", "0", "1e30"], "--pivot must be at most"),
    (["ik", "--inner-radius", "1e307", "--outer-radius", "1e308", "--pose", *HOME], "inner_radius must lie within [1e-09, 1e+09]"),
    (["ik", "--inner-radius", "1e-3", "--outer-radius", "1e4", "--pose", *HOME], "outer_radius (10000) must be at most 1e+06 times inner_radius"),
    (["workspace", *RADII, "--leg-radius", "1e308", "--json"], "leg_radius must be at most"),
    (["workspace", *RADII, "--resolution", "2000"], "resolution must be an integer from 4 to 256"),
    (["dynamics", *RADII, *MASS, "--trajectory", "rest:1", "--samples", "100000000"], "--samples must be from 2 to 100,000"),
    (["dynamics", *RADII, *MASS, "--trajectory", "file:/dev/zero"], "/dev/zero: not a regular file"),
    (["dynamics", *RADII, *MASS, "--trajectory", "csv:/dev/zero"], "/dev/zero: not a regular file"),
    (["dynamics", *RADII, "--stroke", "2000", "--mass", "1e308", "--trajectory", "rest:1"], "mass must be at most 1e+12"),
    (["dynamics", *RADII, *MASS, "--gravity", "0", "0", "-1e308", "--trajectory", "rest:1"], "gravity must be at most 1e+12"),
    (["ik", "--design", "/dev/zero", "--pose", *HOME], "/dev/zero: not a regular file"),
    (["calibrate", "missing.csv", *RADII, "--sigma-piston", "1e308"], "noise piston must be at most"),
    (["check-trajectory", *RADII, "--trajectory", "rest:1", "--rate", "1e308"], "setpoints are allowed"),
    (["tolerance", *RADII, "--base", "1e30"], "tolerance of leg1.base.axial must be at most 1500"),
    (["synth", "--lambda", "6", "--dof", "6", "--hexagons", "100000000000"], "hexagons must be from 0 to 1000"),
    (["synth", "--lambda", "6", "--dof", "100000000000000000000", "--hexagons", "3"], "dof must be from 0 to 6000"),
    (["synth", "--lambda", "6", "--dof", "6", "--hexagons", "600", "--pentagons", "600"], "at most 1000 platforms in all"),
    (["design-study", "--inner-radii", "1000", "--outer-radii", "1500", "--motor-sigma", "1e308", "--workers", "1", "--out", "{tmp}"], "motor_sigma must be a number from 0 to pi"),
    (["design-study", "--inner-radii", "1000", "--outer-radii", "1500", "--out", "{file}"], "is a file, not a directory"),
    (["design-study", "--inner-radii", "1000", "--outer-radii", "1500", "--out", "{file}/sub"], "cannot write to"),
    (["optimize", "/dev/zero"], "/dev/zero: not a regular file"),
]  # fmt: skip


@pytest.mark.parametrize("argv, needle", BAD, ids=[f"{a[0]}-{n[:24]}" for a, n in BAD])
def test_bad_input_is_one_line_with_exit_code_2(capsys, tmp_path, a_file, argv, needle):
    argv = [a.format(tmp=tmp_path / "out", file=a_file) for a in argv]
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == "", err
    assert len(err.strip().splitlines()) == 1 and needle in err and "Traceback" not in err


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="named pipes are POSIX")
def test_a_named_pipe_is_refused_without_waiting_for_a_writer(capsys, tmp_path):
    fifo = tmp_path / "pipe.ikd"
    os.mkfifo(fifo)
    code, _, err = run(capsys, "dynamics", *RADII, *MASS, "--trajectory", f"file:{fifo}")
    assert code == 2 and "not a regular file" in err


def test_an_os_error_or_memory_error_of_any_command_is_one_line(capsys, monkeypatch):
    for error, message in (
        (PermissionError(13, "Permission denied", "/some/file"), "/some/file: Permission denied"),
        (MemoryError(), "out of memory"),
    ):

        def fail(args, error=error):
            raise error

        monkeypatch.setattr(kinematics, "_run_ik", fail)
        code, out, err = run(capsys, "ik", *RADII, "--pose", *HOME)
        assert code == 2 and out == "" and err.startswith(f"hybridpm: error: {message}")
        assert len(err.splitlines()) == 1


def test_dynamics_csv_says_where_it_wrote(capsys, tmp_path):
    path = tmp_path / "efforts.csv"
    args = [
        "dynamics",
        *RADII,
        *MASS,
        "--trajectory",
        "rest:1",
        "--samples",
        "11",
        "--csv",
        str(path),
    ]
    code, out, _ = run(capsys, *args)
    assert code == 0 and f"wrote {path} (11 samples)" in out and path.exists()
    code, out, _ = run(capsys, *args, "--json")
    assert code == 0 and strict_json(out)["written"] == [str(path)]
