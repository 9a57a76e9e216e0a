"""``hybridpm stiffness``: JSON keys in SI, loads, units, singular poses and bad input."""

import json
import math

import numpy as np
import pytest
from support import DEFAULT, first_kind_pose

from hybridpm.analysis.compliance import compliance
from hybridpm.analysis.deflection import deflection
from hybridpm.analysis.elastic import ActuatorStiffness, PlatformLoad
from hybridpm.analysis.stiffness import stiffness_matrix
from hybridpm.cli.common import pose_to_degrees
from hybridpm.cli.main import main
from hybridpm.dynamics import MassProperties

BASE = ["stiffness", "--inner-radius", "1000", "--outer-radius", "1500", "--stroke", "2000"]
SPRINGS = ["--motor-stiffness", "4e8", "--piston-stiffness", "1e8"]
ACTUATORS = ActuatorStiffness(motor=4e8, piston=1e8)
POSE_DEG = [50.0, -80.0, 2100.0, 3.0, -2.0, 10.0]


def _pose(values=POSE_DEG):
    return np.array(values[:3] + [math.radians(v) for v in values[3:]])


def _run(capsys, *args, base=BASE):
    code = main([*base, *SPRINGS, *args])
    out, err = capsys.readouterr()
    return code, out, err


def _json(capsys, *args, base=BASE):
    code, out, err = _run(capsys, *args, "--json", base=base)
    return code, json.loads(out), err


def test_unloaded_json_gives_the_stiffness_and_its_weakest_values(capsys):
    code, data, err = _json(capsys, "--pose", *map(str, POSE_DEG))
    assert code == 0 and err == ""
    K = np.array(data["stiffness"])
    np.testing.assert_allclose(K, stiffness_matrix(DEFAULT, _pose(), ACTUATORS), rtol=1e-12)
    c = compliance(DEFAULT, _pose(), ACTUATORS)
    assert data["min_translational_stiffness_N_per_m"] == pytest.approx(float(c.min_translational))
    assert data["min_rotational_stiffness_Nm_per_rad"] == pytest.approx(float(c.min_rotational))
    assert data["singularity"] == "none" and data["loaded"] is False and data["reachable"] is True
    assert "deflection" not in data and "deflection_linear" not in data


def test_loaded_json_gives_the_deflections_of_the_weight_and_the_tool_force(capsys):
    code, data, _ = _json(
        capsys,
        "--pose",
        *map(str, POSE_DEG),
        "--mass",
        "150",
        "--payload",
        "50",
        "--payload-offset",
        "100",
        "0",
        "200",
        "--force",
        "0",
        "800",
        "-300",
        "--at",
        "0",
        "0",
        "400",
    )
    assert code == 0 and data["loaded"] is True
    # The load is the 200 kg weight and the tool force.
    np.testing.assert_allclose(data["load_wrench"][:3], [0.0, 800.0, -300.0 - 200 * 9.81])
    mass = MassProperties.uniform(150.0, 1.5, payload=50.0, payload_com=[0.1, 0.0, 0.2])
    load = PlatformLoad.weight(mass) + PlatformLoad.force([0.0, 800.0, -300.0], [0.0, 0.0, 0.4])
    d = deflection(DEFAULT, _pose(), ACTUATORS, load)
    np.testing.assert_allclose(data["deflection"], d.exact, rtol=1e-9, atol=1e-18)
    np.testing.assert_allclose(data["deflection_linear"], d.linear, rtol=1e-9, atol=1e-18)
    np.testing.assert_allclose(data["stiffness"], d.stiffness, rtol=1e-9)
    diff = np.array(data["deflection"]) - np.array(data["deflection_linear"])
    np.testing.assert_allclose(data["deflection_difference"], diff, atol=1e-20)


def test_mm_cm_and_m_give_the_same_si_results(capsys):
    results = []
    for unit, f in (("mm", 1.0), ("cm", 0.1), ("m", 1e-3)):
        base = ["stiffness", "--inner-radius", f"{1000 * f}", "--outer-radius", f"{1500 * f}"]
        base += ["--stroke", f"{2000 * f}", "--length-unit", unit]
        pose = [v * f for v in POSE_DEG[:3]] + POSE_DEG[3:]
        args = ["--pose", *map(str, pose), "--mass", "120", "--force", "30", "0", "0"]
        args += ["--at", *(str(v * f) for v in (0, 100, 300))]
        code, data, _ = _json(capsys, *args, base=base)
        assert code == 0
        results.append(data)
    for other in results[1:]:
        for key in ("stiffness", "min_translational_stiffness_N_per_m", "deflection"):
            np.testing.assert_allclose(other[key], results[0][key], rtol=1e-9, atol=1e-18)


def test_text_output_names_the_parts(capsys):
    code, out, _ = _run(capsys, "--pose", *map(str, POSE_DEG), "--mass", "100")
    assert code == 0
    for text in ("stiffness matrix", "translational stiffness (N/m)", "deflection, exact"):
        assert text in out


@pytest.mark.parametrize(
    "pose, kind",
    [
        (None, "first kind"),
        ([0.0, 400.0, 500.0, -30.0, 0.0, 0.0], "second kind"),
        ([0.0, 300.0, 0.0, 0.0, 0.0, 0.0], "combined"),
    ],
)
def test_singular_poses_say_so_with_exit_code_1(capsys, pose, kind):
    pose = pose_to_degrees(first_kind_pose()) if pose is None else pose
    code, data, _ = _json(capsys, "--pose", *(repr(v) for v in pose))
    assert code == 1 and data["singularity"] == kind
    if kind in ("first kind", "combined"):
        # The locked motion costs nothing: zero stiffness in the parts it moves.
        assert data["infinite_compliance_direction"] is not None
        assert data["min_translational_stiffness_N_per_m"] == 0.0
    if kind in ("second kind", "combined"):
        assert list(data["infinite_stiffness_directions"]) == ["Motor 1"]
    code, out, err = _run(capsys, "--pose", *(repr(v) for v in pose), "--mass", "100")
    assert code == 1 and f"singular pose ({kind})" in out and err == ""


def test_a_degenerate_pose_is_singular_without_warnings(capsys):
    # Every leg of zero length: no Jacobian, no directions, no numpy warning on stderr.
    code, data, err = _json(capsys, "--pose", "0", "0", "0", "0", "0", "0", "--mass", "100")
    assert code == 1 and err == "" and data["singularity"] == "combined"
    assert data["deflection"] == [None] * 6


@pytest.mark.parametrize(
    "args, message",
    [
        (
            ["--pose", "0", "0", "2000", "0", "0", "0", "--piston-stiffness", "0"],
            "piston-stiffness",
        ),
        (["--pose", "0", "0", "2000", "0", "0", "0", "--payload", "10"], "--payload needs --mass"),
        (["--pose", "0", "0", "2000", "0", "0", "0", "--at", "0", "0", "1"], "--at needs --force"),
        (["--pose", "0", "0", "2000", "0", "0", "nan"], "finite"),
        (["--pose", "0", "0", "2000", "0", "0", "0", "--length-unit", "km"], "length-unit"),
        (["--pose", "0", "0", "2000"], "pose"),
        (["--pose", "0", "0", "2000", "0", "0", "0", "--mass", "-1"], "mass"),
    ],
)
def test_bad_input_exits_with_code_2_and_one_line(capsys, args, message):
    code, out, err = _run(capsys, *args)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and message in err


def test_a_pose_outside_the_limits_warns(capsys):
    code, out, _ = _run(capsys, "--pose", "0", "0", "3500", "0", "0", "0")
    assert code == 0 and "outside the limits" in out
