"""What only a browser shows of files: a recording downloaded, a recording uploaded and
replayed, a malformed or oversized upload refused, a hostile file name shown as text.
Headless Chromium driven by Playwright, on the page the browser tests' files share
(tests/app/conftest.py)."""

from __future__ import annotations

import numpy as np
from browser import (
    body,
    number_box,
    open_tab,
    upload,
    wait_for,
)
from support import DEFAULT

from app import viser_hooks
from app.views.file import FileView
from hybridpm import inverse_kinematics
from hybridpm.io.ikd import IKDError, format_ikd, parse_ikd, read_ikd, sample_rows


def test_sample_data_and_save_download_an_ikd_file(ui, tmp_path):
    page, session = ui
    session.state.clear_recording()
    open_tab(page, "Data")
    page.get_by_role("checkbox", name="Sample data").check()
    wait_for(lambda: session.state.sampling, what="sampling to start")
    for x in (120.0, 240.0, 360.0):
        session.state.set_pose(DEFAULT.reset_pose + [x, 0, 0, 0, 0, 0])
    with page.expect_download() as info:
        page.get_by_role("button", name="Save", exact=True).click()
    path = tmp_path / "saved.ikd"
    info.value.save_as(path)
    assert info.value.suggested_filename == "untitled.ikd"
    data = parse_ikd(path.read_text())
    np.testing.assert_allclose(data.samples[:, 1], [120, 240, 360])
    wait_for(lambda: "Data saved to: untitled.ikd (3 samples)" in body(page), what="the log line")
    assert session.view(FileView).sample_count.value == 3
    page.get_by_role("checkbox", name="Sample data").uncheck()


def test_an_uploaded_recording_replays_and_a_malformed_one_is_refused(ui, tmp_path):
    page, session = ui
    open_tab(page, "Data", "Replay")
    poses = np.array(
        [DEFAULT.reset_pose + [20.0 * i, -10.0 * i, 0, 0, 0, 0.01 * i] for i in range(8)]
    )
    rows = sample_rows(np.arange(8) * 0.05, poses, inverse_kinematics(DEFAULT, poses))
    bad = tmp_path / "broken.ikd"
    bad.write_text(format_ikd(DEFAULT, rows) + "0.5 0 abc 2000 0 0 0 90 90 90 2000 2000 2000\n")
    try:
        read_ikd(bad)
    except IKDError as exc:
        expected = f"broken.ikd: line {exc.line}: {exc.reason}"
    upload(page, bad)
    wait_for(lambda: expected in body(page), what="the error with its line and reason")
    assert session.state.replay is None
    good = tmp_path / "recorded.ikd"
    good.write_text(format_ikd(DEFAULT, rows))
    upload(page, good)
    wait_for(lambda: "recorded.ikd" in body(page) and "8 samples" in body(page), what="opened")
    page.get_by_role("button", name="Play", exact=True).click()
    wait_for(
        lambda: any("Replay of recorded.ikd finished" in line for line in session.state.log),
        what="the end",
    )
    np.testing.assert_allclose(session.state.pose, poses[-1], atol=1e-12)
    wait_for(
        lambda: abs(float(number_box(page, "Time (s)").input_value()) - 0.35) < 0.006,
        what="time slider",
    )


def test_a_hostile_file_name_is_shown_as_text_and_inline_script_is_blocked(ui, open_session):
    page, session = ui
    errors = open_session[2]
    open_tab(page, "Data", "Replay")
    rows = sample_rows(
        np.zeros(1), DEFAULT.reset_pose[None], inverse_kinematics(DEFAULT, DEFAULT.reset_pose)[None]
    )
    name = '<iframe srcdoc="<script>parent.pwned=1</script>"></iframe>ok.ikd'
    upload(
        page, {"name": name, "mimeType": "text/plain", "buffer": format_ikd(DEFAULT, rows).encode()}
    )
    wait_for(lambda: name in body(page), what="the name, as text")
    assert page.locator("iframe").count() == 0
    # Even markup that got into the page could not run script: the policy forbids inline.
    with page.expect_console_message(lambda m: "Content Security Policy" in m.text):
        page.evaluate(
            """() => document.body.insertAdjacentHTML('beforeend',
            '<iframe srcdoc="<script>parent.pwned=1</script>"></iframe>')"""
        )
    assert page.evaluate("() => window.pwned") is None
    page.evaluate("() => document.querySelectorAll('iframe').forEach(f => f.remove())")
    errors.clear()  # the block, reported on the console, was the point


def test_an_upload_over_the_cap_is_refused_before_the_server_holds_it(ui, app, tmp_path):
    page, session = ui
    open_tab(page, "Data", "Replay")
    huge = tmp_path / "huge.ikd"
    with huge.open("wb") as f:
        f.truncate(60 * 2**20)
    held, before = [], session.state.replay
    upload(page, huge)
    wait_for(
        lambda: (
            held.append(app.uploads.in_flight(viser_hooks._all_transfers(app.uploads)))
            or "huge.ikd has 60.0 MB, more than the 50 MB accepted" in body(page)
        ),
        what="the refusal",
    )
    assert max(held) == 0  # no byte of it was ever buffered
    assert session.state.replay is before
