"""What only a browser shows of the user's input: a slider dragged, boxes typed into key by
key, keys pressed, the demonstration started by a key and stopped by a double-click on the
3D view.  Headless Chromium driven by Playwright, on the page the browser tests' files share
(tests/app/conftest.py)."""

from __future__ import annotations

import numpy as np
from browser import (
    body,
    drag_right,
    number_box,
    open_tab,
    readout,
    scene_in_sight,
    scene_point,
    slider_thumb,
    type_keys,
    wait_for,
)
from support import DEFAULT

from hybridpm import inverse_kinematics


def test_dragging_a_slider_and_typing_key_by_key_move_the_platform(ui):
    page, session = ui
    before = [readout(page, f"Piston {k}") for k in (1, 2, 3)]
    drag_right(page, slider_thumb(page, "x"), 25)
    wait_for(lambda: session.state.pose[0] > 100.0, what="x to move")

    def readouts_of_the_pose() -> bool:
        # The drag's last moves may still be landing: the readouts follow the state.
        shown = [readout(page, f"Piston {k}") for k in (1, 2, 3)]
        expected = np.round(inverse_kinematics(DEFAULT, session.state.pose)[3:], 2)
        return (
            shown != before
            and None not in shown
            and np.allclose(shown, expected, rtol=0, atol=1e-9)
        )

    wait_for(readouts_of_the_pose, what="the readouts of the pose")
    # A construction box typed into at a human pace: only the finished value is applied.
    open_tab(page, "Construction")
    log_before = len(session.state.log)
    type_keys(number_box(page, "Outer radius"), "1200")
    wait_for(lambda: session.state.design.outer_radius == 1200.0, what="the typed outer radius")
    page.wait_for_timeout(800)
    assert session.state.design.outer_radius == 1200.0
    assert float(number_box(page, "Outer radius").input_value()) == 1200.0
    new_lines = list(session.state.log)[log_before:]
    assert not any("Invalid construction" in line for line in new_lines)
    assert [line for line in new_lines if "Outer radius changed" in line][-1].endswith("1200 mm")
    # A refused value comes back to the old one and the page says why.
    type_keys(number_box(page, "Outer radius"), "900")
    wait_for(
        lambda: "outer_radius (900) must be greater than inner_radius (1000)" in body(page),
        what="the refusal",
    )
    wait_for(
        lambda: float(number_box(page, "Outer radius").input_value()) == 1200.0,
        what="the old value back",
    )


def test_a_pose_box_typed_into_with_sampling_on_records_only_the_applied_pose(ui):
    page, session = ui
    state = session.state
    state.clear_recording()
    state.start_sampling()
    try:
        # Typed at a human pace: "1", "15" and "150" are not poses the user asked for.
        type_keys(number_box(page, "z"), "1500")
        wait_for(lambda: state.pose[2] == 1500.0, what="the typed z")
        page.wait_for_timeout(500)
    finally:
        state.stop_sampling()
    assert len(state.recording) >= 1
    assert set(state.recording.rows()[:, 3]) == {1500.0}


def test_a_number_box_refuses_what_is_not_a_plain_number_and_keeps_its_value(ui):
    page, session = ui
    open_tab(page, "Construction")
    box = number_box(page, "Outer radius")
    for text in ("1e308", "1,5", "-1e9"):
        type_keys(box, text)
        wait_for(lambda text=text: f'"{text}" is not a number' in body(page), what="the refusal")
        wait_for(lambda: box.input_value() == "1500", what="the old value back")
        assert session.state.design.outer_radius == 1500.0
    type_keys(box, "1400")
    wait_for(lambda: session.state.design.outer_radius == 1400.0, what="a plain number applied")
    assert "is not a number" not in body(page)


def test_sliders_show_the_pose_after_quick_key_presses_during_a_demonstration(ui):
    page, session = ui
    state = session.state
    state.start_demo()
    page.wait_for_timeout(1000)
    slider_thumb(page, "x").focus()
    for _ in range(20):
        page.keyboard.press("ArrowRight")
    wait_for(lambda: not state.demo_running, what="the presses to stop the demonstration")
    # What the page shows converges to the state, whatever crossed on the way.
    wait_for(
        lambda: abs(float(number_box(page, "x").input_value()) - state.pose[0]) < 0.051,
        timeout=10,
        what="the x box to show the pose",
    )
    # Every press has landed once the pose stays put: none is left for the next test.
    seen = [state.pose.copy()]
    page.wait_for_timeout(300)
    wait_for(
        lambda: np.array_equal(seen[-1], state.pose) or seen.append(state.pose.copy()),
        interval=0.3,
        what="the pose to stay put",
    )


def test_keys_nudge_the_pose_by_the_step_shown_and_start_and_stop_the_demonstration(ui):
    page, session = ui
    state = session.state
    type_keys(number_box(page, "Key step"), "2")
    wait_for(lambda: state.keys.step == (2.0, 1.0), what="the typed key step")
    with scene_in_sight(page):
        page.mouse.click(*scene_point(page))  # the keys are no longer a box's
    for key in ("ArrowRight", "ArrowRight", "ArrowRight", "Shift+ArrowDown", "Control+ArrowLeft"):
        page.keyboard.press(key)
    expected = DEFAULT.reset_pose + [6.0, 0, -2.0, -np.radians(1.0), 0, 0]
    wait_for(lambda: np.allclose(state.pose, expected, atol=1e-12), what="the nudged pose")
    page.keyboard.press(" ")
    wait_for(lambda: state.demo_running, what="Space to start the demonstration")
    page.keyboard.press("Escape")
    wait_for(lambda: not state.demo_running, what="Escape to stop it")
    wait_for(lambda: "Stop demonstration (Escape)" in body(page), what="the log line")


def test_the_demonstration_moves_the_platform_and_a_double_click_stops_it(ui):
    page, session = ui
    page.get_by_role("checkbox", name="Demonstration").check()
    wait_for(lambda: session.state.demo_running, what="the demonstration to start")
    wait_for(
        lambda: np.linalg.norm(session.state.pose[:3] - DEFAULT.reset_pose[:3]) > 5.0,
        what="the platform to move",
    )
    wait_for(
        lambda: abs(float(number_box(page, "x").input_value())) > 0.05,
        what="the x slider to follow",
    )
    # A double-click on the 3D view, left of the control panel; its two clicks a little
    # apart, as the browser throttles what it sends.  A browser short of CPU may deliver
    # them further apart than a double-click: then, as a person would, double-click again.
    with scene_in_sight(page):
        point = scene_point(page)
        for _ in range(3):
            page.mouse.click(*point)
            page.wait_for_timeout(250)
            page.mouse.click(*point)
            try:
                wait_for(lambda: not session.state.demo_running, timeout=8, what="the double-click")
                break
            except AssertionError:
                continue
    assert not session.state.demo_running, "three double-clicks did not stop the demonstration"
    wait_for(
        lambda: not page.get_by_role("checkbox", name="Demonstration").is_checked(), what="the box"
    )
    stopped = session.state.pose.copy()
    page.wait_for_timeout(400)
    np.testing.assert_array_equal(session.state.pose, stopped)
    wait_for(lambda: "Stop demonstration (double-click)" in body(page), what="the log line")
