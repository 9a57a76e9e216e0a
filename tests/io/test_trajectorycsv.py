"""Trajectory and setpoint CSV files: units in the header, clear errors."""

import numpy as np
import pytest

from hybridpm.io.trajectorycsv import (
    HEADER,
    format_setpoints,
    format_trajectory_csv,
    parse_trajectory_csv,
    read_trajectory_csv,
)


def test_units_and_column_order_from_the_header():
    text = "# from the CAM system\nyaw_rad,time_ms,x_m,y_cm,z_mm,roll_deg,pitch_deg\n0.5,0,1.5,2,3,90,0\n0.6,500,1.5,2,3,90,0\n"
    t, poses = parse_trajectory_csv(text)
    np.testing.assert_allclose(t, [0.0, 0.5])
    np.testing.assert_allclose(poses[0], [1500.0, 20.0, 3.0, np.pi / 2, 0.0, 0.5])
    t2, poses2 = parse_trajectory_csv(text, length_unit="m")
    np.testing.assert_allclose(poses2[0, :3], [1.5, 0.02, 0.003])


def test_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    times, poses = np.arange(5) * 0.1, rng.normal(size=(5, 6))
    text = format_trajectory_csv(times, poses)
    assert text.startswith(HEADER + "\n")
    t, p = parse_trajectory_csv(text)
    np.testing.assert_allclose(p, poses, rtol=1e-15)
    path = tmp_path / "t.csv"
    path.write_text(text)
    assert np.array_equal(read_trajectory_csv(path)[0], t)


@pytest.mark.parametrize(
    "text, needle",
    [
        ("", "no header line"),
        ("time_s,x_mm,y_mm,z_mm,roll_deg,pitch_deg\n", "missing column 'yaw'"),
        (
            "time_s,x_in,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg\n",
            "column 'x_in' has no unit of m, cm, mm",
        ),
        (
            "time,x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg\n",
            "column 'time' needs its unit, e.g. time_s",
        ),
        (
            "time_s,x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg,speed_mm\n",
            "unknown column 'speed_mm'",
        ),
        (HEADER + "\n0,0,0,2000,0,0,0\n", "at least 2 samples, found 1"),
        (HEADER + "\n0,0,0,2000,0,0,0\n1,0,0\n", "line 3: expected 7 values, found 3"),
        (
            HEADER + "\n0,0,0,2000,0,0,0\n1,0,0,abc,0,0,0\n",
            "line 3: column 4 is not a number: 'abc'",
        ),
        (HEADER + "\n1,0,0,2000,0,0,0\n0.5,0,0,2000,0,0,0\n", "line 3: time 0.5 s is before"),
        (HEADER + "\n0,0,0,2000,0,0,0\n1,nan,0,2000,0,0,0\n", "line 3: values must be finite"),
    ],
)
def test_bad_files_name_the_line_and_the_column(text, needle):
    with pytest.raises(ValueError, match=needle):
        parse_trajectory_csv(text)


def test_setpoint_file_columns():
    text = format_setpoints([0.0, 0.001], np.full((2, 6), np.pi / 2), np.zeros((2, 6)))
    header, first = text.splitlines()[:2]
    assert header.split(",")[:7] == [
        "time_s",
        "motor1_deg",
        "motor2_deg",
        "motor3_deg",
        "piston1_mm",
        "piston2_mm",
        "piston3_mm",
    ]
    assert header.split(",")[7] == "motor1_deg_s" and len(header.split(",")) == 13
    assert first.split(",")[1] == "90.0"
    assert len(format_setpoints([0.0], np.zeros((1, 6))).splitlines()[0].split(",")) == 7
