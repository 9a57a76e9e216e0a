"""The page script's messages: totals of key presses applied once whatever order they
arrive in, nudges by the key step, Space and Escape, share links, malformed messages."""

from __future__ import annotations

import json

import numpy as np
import pytest
from support import DEFAULT

from app.state.shortcuts import MAX_MESSAGE, key_step
from hybridpm.io.statecode import encode_state
from hybridpm.model.toolframe import ToolFrame


def message(seq, nudge=(0,) * 6, space=0, escape=0, **extra) -> str:
    return json.dumps({"seq": seq, "nudge": list(nudge), "space": space, "escape": escape, **extra})


def test_totals_are_applied_once_in_whatever_order_messages_arrive(state):
    state.keys.set_step(2.0, 0.5)
    # Presses 1..3 on x, then one on yaw; the message of press 2 is never seen, the one of
    # press 1 arrives last.
    state.keys.receive(message(3, (3, 0, 0, 0, 0, 0)))
    state.keys.receive(message(4, (3, 0, 0, 0, 0, -1)))
    state.keys.receive(message(1, (1, 0, 0, 0, 0, 0)))
    expected = DEFAULT.reset_pose + [6.0, 0, 0, 0, 0, -np.radians(0.5)]
    np.testing.assert_allclose(state.pose, expected, atol=1e-12)


def test_space_toggles_the_demonstration_and_escape_stops_every_motion(state):
    state.keys.receive(message(1, space=1))
    assert state.demo_running
    state.keys.receive(message(2, space=3))  # two presses: off and on again
    assert state.demo_running
    state.keys.receive(message(3, space=3, escape=1))
    assert not state.demo_running
    assert any("Stop demonstration (Escape)" in line for line in state.log)


def test_a_nudge_out_of_the_pose_ranges_is_refused_and_said(state):
    state.keys.set_step(100.0, 1.0)
    state.keys.receive(message(1, (0, 0, 30, 0, 0, 0)))  # z 2000 + 3000 > 4000
    np.testing.assert_array_equal(state.pose, DEFAULT.reset_pose)
    assert any("Key nudge refused" in line and "z must lie within" in line for line in state.log)


@pytest.mark.parametrize(
    "text",
    [
        "not json",
        "[1, 2]",
        message(1, (1, 2, 3)),
        message(1, (0.5, 0, 0, 0, 0, 0)),
        message(True),
        message(1, space=-1),
        message(1, (10**6, 0, 0, 0, 0, 0)),
        "[" * 10_000,
        " " * (MAX_MESSAGE + 1),
    ],
)
def test_a_malformed_message_changes_nothing(state, text):
    with pytest.raises(ValueError):
        state.keys.receive(text)
    np.testing.assert_array_equal(state.pose, DEFAULT.reset_pose)
    assert not state.demo_running


def test_a_share_link_opens_its_design_pose_and_tool_once(state):
    design = DEFAULT.with_changes(stroke=1800.0)
    pose = np.array([100.0, -50.0, 1700.0, 0.1, -0.05, 0.2])
    tool = ToolFrame.from_display([10, 0, 150, 0, 5, 0], [0, 0, 40])
    query = f"?state={encode_state(design, pose, tool)}&mode=Analyse"
    state.keys.receive(message(1, open=query))
    assert state.design == design and state.tool == tool
    np.testing.assert_array_equal(state.pose, pose)
    state.set_pose(design.reset_pose)
    state.keys.receive(message(2, open=query))  # a page opens its link only once
    np.testing.assert_array_equal(state.pose, design.reset_pose)


@pytest.mark.parametrize(
    "query, reason",
    [
        ("?state=2.abc", "not a hybridpm state code"),
        (f"?state={encode_state(DEFAULT, [0, 0, 9000.0, 0, 0, 0])}", "outside the pose ranges"),
    ],
)
def test_a_bad_share_link_is_said_and_the_session_keeps_its_start(state, query, reason):
    state.keys.receive(message(1, open=query))
    assert state.design == DEFAULT
    np.testing.assert_array_equal(state.pose, DEFAULT.reset_pose)
    assert any("Share link not opened" in line and reason in line for line in state.log)


@pytest.mark.parametrize("mm, deg", [(0.0, 1.0), (1.0, -1.0), (float("nan"), 1.0), (1e3, 1.0)])
def test_a_key_step_must_be_positive_and_at_most_the_largest(mm, deg):
    with pytest.raises(ValueError, match="key step"):
        key_step(mm, deg)
