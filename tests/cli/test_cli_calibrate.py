"""hybridpm calibrate: the JSON keys, the calibrated design file, clear errors."""

import json

import numpy as np
from support import DEFAULT, perturbed

from hybridpm import inverse_kinematics
from hybridpm.analysis.calibration import candidate_poses
from hybridpm.cli.main import main
from hybridpm.io.designfile import read_design, write_design
from hybridpm.io.measurements import HEADER, write_measurements
from hybridpm.model.design import LegGeometry


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_calibrate_writes_the_machine_and_reports(capsys, tmp_path):
    g = perturbed(DEFAULT, 2).geometry
    truth = DEFAULT.with_changes(
        geometry=LegGeometry(g.base_points, g.platform_points, None, g.actuator_offsets)
    )
    poses = candidate_poses(DEFAULT, 40, seed=2)
    meas, nominal, out = tmp_path / "m.csv", tmp_path / "nominal.json", tmp_path / "cal.json"
    write_measurements(meas, poses, inverse_kinematics(truth, poses))
    write_design(nominal, DEFAULT)
    code, text, err = run(
        capsys, "calibrate", str(meas), "--design", str(nominal), "--out", str(out), "--json"
    )
    assert code == 0 and err == ""
    data = json.loads(text)
    assert {"parameters", "rms_before", "rms_after", "identifiable", "condition_number"} <= set(
        data
    )
    assert len(data["parameters"]) == 42 and len(data["identifiable"]) == 39
    assert set(data["parameters"][0]) >= {"name", "nominal", "estimate", "std_error"}
    assert data["redundant"] == ["leg1.base.axial", "leg3.base.axial", "leg5.base.axial"]
    assert data["rms_after"]["position_mm"] < 1e-6 < data["rms_before"]["position_mm"]
    assert set(data["rms_after"]) >= {"position_mm", "orientation_deg"}
    cal = read_design(out)
    np.testing.assert_allclose(
        inverse_kinematics(cal, poses), inverse_kinematics(truth, poses), atol=1e-7
    )
    code, text, _ = run(
        capsys,
        "calibrate",
        str(meas),
        "--inner-radius",
        "1000",
        "--outer-radius",
        "1500",
        "--out",
        str(out),
    )
    assert code == 0 and f"wrote {out}" in text and "redundant (fixed): leg1.base.axial" in text


def test_bad_and_short_files_are_one_line(capsys, tmp_path):
    nominal = tmp_path / "nominal.json"
    write_design(nominal, DEFAULT)
    poses = candidate_poses(DEFAULT, 5, seed=0)
    short = tmp_path / "short.csv"
    write_measurements(short, poses, inverse_kinematics(DEFAULT, poses))
    bad = tmp_path / "bad.csv"
    bad.write_text(HEADER + "\n1,2,3\n")
    for path, needle in (
        (short, "needs at least 7 measurements"),
        (bad, "line 2: expected 12 values"),
        (tmp_path / "no.csv", "cannot read"),
    ):
        code, out, err = run(capsys, "calibrate", str(path), "--design", str(nominal))
        assert (
            code == 2
            and out == ""
            and len(err.strip().splitlines()) == 1
            and needle in err
            and str(path) in err
        )
