"""Measurement CSV files: exact round trip, errors naming the line and the column."""

import numpy as np
import pytest
from support import DEFAULT, random_poses

from hybridpm import inverse_kinematics
from hybridpm.io.measurements import (
    HEADER,
    format_measurements,
    parse_measurements,
    read_measurements,
    write_measurements,
)


def test_round_trip_and_comments(tmp_path):
    poses = random_poses(DEFAULT, 7)
    readings = inverse_kinematics(DEFAULT, poses)
    text = format_measurements(poses, readings)
    assert text.splitlines()[0] == HEADER
    x, q = parse_measurements("# tracker run 3\n\n" + text)
    np.testing.assert_allclose(x, poses, rtol=1e-15)
    np.testing.assert_allclose(q, readings, rtol=1e-15)
    path = tmp_path / "m.csv"
    write_measurements(path, poses, readings)
    assert np.array_equal(read_measurements(path)[0], x)


@pytest.mark.parametrize(
    "text, needle",
    [
        ("", "no header line"),
        ("x,y,z\n1,2,3\n", "line 1: the header must be"),
        (HEADER + "\n", "no measurements"),
        (HEADER + "\n1,2,3\n", "line 2: expected 12 values, found 3"),
        (
            HEADER + "\n" + ",".join(["1"] * 7 + ["abc"] + ["1"] * 4) + "\n",
            "line 2: motor2 is not a number: 'abc'",
        ),
        (HEADER + "\n" + ",".join(["1"] * 11 + ["inf"]) + "\n", "line 2: piston3 is not finite"),
    ],
)
def test_bad_files_name_line_and_column(text, needle):
    with pytest.raises(ValueError, match=needle):
        parse_measurements(text)


def test_unreadable_file_names_the_path(tmp_path):
    with pytest.raises(ValueError, match="cannot read"):
        read_measurements(tmp_path / "none.csv")
