"""State codes: exact round trips of any design and pose, URL-safe, and clear refusals."""

import base64
import json
import re
import zlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from support import DEFAULT, perturbed, random_poses

from hybridpm.io.designfile import design_to_dict
from hybridpm.io.statecode import MAX_CODE, MAX_JSON, PREFIX, decode_state, encode_state
from hybridpm.model.toolframe import ToolFrame


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_a_design_and_pose_round_trip_exactly_in_a_url_safe_code(seed):
    design = perturbed(DEFAULT, seed)
    pose = random_poses(design, 1, seed)[0]
    code = encode_state(design, pose)
    assert re.fullmatch(r"1\.[A-Za-z0-9_-]+", code)
    back, back_pose, tool = decode_state(code)
    assert back == design and tool is None
    np.testing.assert_array_equal(back_pose, pose)
    made = ToolFrame.from_display(random_poses(design, 1, seed + 1)[0], pose[:3] / 10)
    assert decode_state(encode_state(design, pose, made))[2] == made


def test_the_thesis_design_makes_a_short_code():
    assert len(encode_state(DEFAULT, DEFAULT.reset_pose)) < 200


def _code(payload: bytes) -> str:
    return PREFIX + base64.urlsafe_b64encode(zlib.compress(payload)).decode().rstrip("=")


@pytest.mark.parametrize(
    "code, message",
    [
        ("", "not a hybridpm state code"),
        ("2.abc", "not a hybridpm state code"),
        ("1.@@@@", "not a readable state code"),
        (PREFIX + "A" * (MAX_CODE + 1), f"at most {MAX_CODE} characters"),
        (_code(b"[" * 50_000), "not a readable state code"),
        (_code(b" " * (MAX_JSON + 10)), f"at most {MAX_JSON} bytes"),
        (_code(b'{"design": 1, "pose": []}'), "design of a state code"),
        (_code(b'{"pose": []}'), "holds a design, a pose"),
        (
            _code(
                json.dumps({"design": design_to_dict(DEFAULT), "pose": [0] * 6, "x": 1}).encode()
            ),
            "holds a design, a pose",
        ),
        (
            _code(
                json.dumps({"design": design_to_dict(DEFAULT), "pose": [0] * 6, "tool": 3}).encode()
            ),
            "a tool frame is an object",
        ),
        (
            _code(json.dumps({"design": design_to_dict(DEFAULT), "pose": [0] * 5}).encode()),
            "six finite numbers",
        ),
        (
            _code(b'{"design": {"inner_radius": 1, "outer_radius": 1e999}, "pose": [0,0,0,0,0,0]}'),
            "outer_radius",
        ),
    ],
)
def test_anything_else_is_refused_with_a_reason(code, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        decode_state(code)


def test_a_pose_must_be_six_finite_numbers():
    with pytest.raises(ValueError, match="six finite numbers"):
        encode_state(DEFAULT, [0, 0, np.nan, 0, 0, 0])
