"""Design files: the smallest file, the full geometry round trip, errors naming the field."""

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from support import DEFAULT, perturbed

from hybridpm import Design
from hybridpm.io.designfile import (
    design_from_dict,
    design_to_dict,
    format_design,
    parse_design,
    read_design,
    write_design,
)
from hybridpm.model.design import LegGeometry


def test_the_smallest_file_is_the_thesis_design():
    assert parse_design('{"inner_radius": 1000, "outer_radius": 1500, "stroke": 2000}') == DEFAULT
    assert format_design(DEFAULT).count("\n") == 7  # format, version, radii, stroke, braces


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1), st.booleans())
def test_a_perturbed_machine_round_trips_exactly(seed, offsets):
    design = perturbed(DEFAULT, seed, offsets=offsets).with_changes(
        motor_range=(0.3 + seed % 7 * 1e-3, 2.8), sphere_cone=1.1, platform_outer_radius=1499.5
    )
    back = parse_design(format_design(design))
    assert back == design
    np.testing.assert_array_equal(back.derived.joint_axes, design.derived.joint_axes)
    np.testing.assert_array_equal(back.derived.offsets, design.derived.offsets)


def test_file_on_disk_and_degree_forms(tmp_path):
    path = tmp_path / "machine.json"
    design = perturbed(DEFAULT, 5)
    write_design(path, design)
    assert read_design(path) == design
    data = json.loads(path.read_text())
    assert data["format"] == "hybridpm design" and len(data["base_points"]) == 6
    by_hand = {
        "inner_radius": 1000,
        "outer_radius": 1500,
        "motor_range_deg": [20, 160],
        "sphere_cone_deg": 45,
        "actuator_offsets_deg": [1, 2, 3, 4, 5, 6],
    }
    d = design_from_dict(by_hand)
    assert d.motor_range == (math.radians(20), math.radians(160))
    assert d.sphere_cone == math.radians(45)
    np.testing.assert_array_equal(
        d.derived.offsets, np.radians([1, 2, 3, 0, 0, 0]) + [0, 0, 0, 4, 5, 6]
    )
    assert design_from_dict(design_to_dict(d)) == d


@pytest.mark.parametrize(
    "data, needle",
    [
        ([1, 2], "JSON object"),
        ({"outer_radius": 1500}, "missing field 'inner_radius'"),
        ({"inner_radius": 1000, "outer_radius": 1500, "stroek": 2}, "unknown field 'stroek'"),
        ({"inner_radius": "big", "outer_radius": 1500}, "inner_radius must be a number"),
        ({"inner_radius": 1000, "outer_radius": 900}, "outer_radius"),
        (
            {"inner_radius": 1000, "outer_radius": 1500, "motor_range": [1]},
            "motor_range must be a list of 2",
        ),
        (
            {
                "inner_radius": 1000,
                "outer_radius": 1500,
                "motor_range": [0.2, 2],
                "motor_range_deg": [20, 160],
            },
            "not both",
        ),
        (
            {"inner_radius": 1000, "outer_radius": 1500, "base_points": [[0, 0, 0]] * 5},
            "base_points must be a list of 6 x 3",
        ),
        (
            {"inner_radius": 1000, "outer_radius": 1500, "joint_axes": [[0, 0, 0]] * 6},
            "joint_axes must be non-zero",
        ),
        (
            {"inner_radius": 1000, "outer_radius": 1500, "actuator_offsets": [0, 0, 0, 0, 0, True]},
            "actuator_offsets must be a number",
        ),
        ({"inner_radius": 1000, "outer_radius": 1500, "version": 9}, "version"),
    ],
)
def test_bad_files_name_the_field(data, needle):
    with pytest.raises(ValueError, match=needle):
        parse_design(json.dumps(data))


def test_unreadable_files_name_the_path(tmp_path):
    with pytest.raises(ValueError, match="cannot read .*missing.json"):
        read_design(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{inner_radius: 1}")
    with pytest.raises(ValueError, match=r"bad\.json: not valid JSON"):
        read_design(bad)


def test_unit_axes_are_kept_bit_for_bit():
    rng = np.random.default_rng(3)
    axes = rng.normal(size=(6, 3))
    once = LegGeometry(joint_axes=axes)
    assert LegGeometry(joint_axes=once.joint_axes) == once
    assert Design(1000, 1500, geometry=once) == parse_design(
        format_design(Design(1000, 1500, geometry=once))
    )
