"""hybridpm tolerance: the report against the core study, clear errors."""

import json
import math

import numpy as np

from hybridpm import Design
from hybridpm.analysis.parameters import GeometryParameters
from hybridpm.analysis.tolerance import tolerance_study, tolerance_vector
from hybridpm.cli.main import main
from hybridpm.kinematics import trajectory as tr
from hybridpm.model.toolframe import ToolFrame, platform_from_commands

RADII = ["--inner-radius", "1000", "--outer-radius", "1500", "--stroke", "2000"]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_tolerance_report_matches_the_core_study(capsys):
    argv = ["tolerance", *RADII, "--base", "0.05", "--motor-offset", "0.01", "--samples", "1024"]
    code, out, err = run(
        capsys,
        *argv,
        "--trajectory",
        "circle:200:2",
        "--tool",
        "0",
        "0",
        "100",
        "0",
        "0",
        "0",
        "--json",
    )
    data = json.loads(out)
    assert code == 0 and err == "" and data["poses"] == 501 and len(data["sensitivities"]) == 10
    design = Design(1000, 1500, 2000)
    tool = ToolFrame((0, 0, 100))
    poses = platform_from_commands(tool, tr.circle(design.reset_pose, 200.0, 2.0, 501).poses)
    tol = tolerance_vector(GeometryParameters(design), base=0.05, motor_offset=math.radians(0.01))
    core = tolerance_study(design, poses, tol, 1024, tool=tool)
    np.testing.assert_allclose(data["position_p95_mm"], core.position_pct, rtol=1e-9)
    np.testing.assert_allclose(
        data["orientation_worst_deg"], math.degrees(core.orientation_worst), rtol=1e-9
    )
    assert data["sensitivities"][0]["name"] == core.sensitivities[0]["name"]
    assert data["validation"]["max_difference"] < 0.01
    code, out, _ = run(capsys, *argv, "--poses", "30")
    assert code == 0 and "95th percentile" in out and "largest contributions" in out


def test_bad_tolerance_input_is_one_line(capsys):
    for argv, needle in (
        (["tolerance", *RADII], "give at least one tolerance"),
        (["tolerance", *RADII, "--base", "0.1", "--samples", "0"], "samples must be an integer"),
        (["tolerance", *RADII, "--base", "-0.1"], "tolerances must be finite numbers >= 0"),
        (["tolerance", *RADII, "--base", "0.1", "--workers", "0"], "--workers must be at least 1"),
    ):
        code, out, err = run(capsys, *argv)
        assert code == 2 and out == "" and len(err.strip().splitlines()) == 1 and needle in err
