"""The Picture tab without a browser: a stub stands in for the browser's render and paints
each image in a colour that names the pose the session was at when it rendered, so a GIF
frame shows which pose it was rendered at."""

from __future__ import annotations

import hashlib
import io
import threading

import numpy as np
import pytest
from browser import wait_for
from PIL import Image
from sessions import press, wait
from support import DEFAULT

from app.session import Session
from app.state.animation import DEMO_SEED
from app.views.picture import NOT_AVAILABLE, AnimationView, PictureView
from hybridpm import inverse_kinematics
from hybridpm.dynamics.simulate import Simulation
from hybridpm.io.ikd import format_ikd, parse_ikd, sample_rows
from hybridpm.kinematics.motion import safe_poses
from hybridpm.kinematics.trajectory_spec import parse_spec


def colour_of(pose) -> tuple[int, int, int]:
    """A colour that names a pose (distinct poses: distinct colours, but by chance)."""
    # + 0.0: -0.0 and 0.0 are one pose.
    digest = hashlib.sha256((np.asarray(pose, dtype=float) + 0.0).tobytes()).digest()
    return tuple(digest[:3])


class StubBrowser:
    """The surface's render: an RGBA image of the size asked, opaque, in the colour of the
    session's pose at the time of the call; ``seen`` lists those poses.  ``before(k)``
    runs before the k-th render (from 1), ``fail`` is raised instead of rendering."""

    def __init__(self):
        self.session: Session | None = None
        self.seen: list[np.ndarray] = []
        self.sizes: list[tuple[int, int]] = []
        self.before = None
        self.fail: Exception | None = None

    def __call__(self, width: int, height: int) -> np.ndarray:
        pose = np.array(self.session.state.pose)
        self.seen.append(pose)
        self.sizes.append((width, height))
        if self.before is not None:
            self.before(len(self.seen))
        if self.fail is not None:
            raise self.fail
        image = np.empty((height, width, 4), dtype=np.uint8)
        image[..., :3] = colour_of(pose)
        image[..., 3] = 255
        return image


@pytest.fixture
def studio(make_session, recorded):
    """A session whose surface renders through a :class:`StubBrowser`."""
    browser = StubBrowser()
    browser.session = make_session(render=browser)
    return browser.session, browser, recorded


def finished(view) -> None:
    wait(view.job, timeout=20, what="the render job")


def gif_frames(data: bytes) -> list[np.ndarray]:
    gif = Image.open(io.BytesIO(data))
    frames = []
    for k in range(gif.n_frames):
        gif.seek(k)
        frames.append(np.asarray(gif.convert("RGB")))
    return frames


def open_recording(session, poses, times) -> None:
    rows = sample_rows(times, poses, inverse_kinematics(DEFAULT, poses))
    session.state.open_replay("run.ikd", parse_ikd(format_ikd(DEFAULT, rows)))


# ------------------------------------------------------------------ pictures


def test_save_picture_downloads_a_png_of_the_asked_size_and_refuses_bad_sizes(studio):
    session, browser, recorded = studio
    view = session.view(PictureView)
    pose = DEFAULT.reset_pose + [150.0, -80.0, 0.0, 0.05, 0.0, 0.1]
    session.state.set_pose(pose)
    view.width.value, view.height.value = 320, 200
    press(view.run_button)
    finished(view)
    name, data = recorded.downloads[-1]
    assert name.startswith("hybridpm-") and name.endswith(".png")
    image = Image.open(io.BytesIO(data))
    assert image.format == "PNG" and image.size == (320, 200)
    assert browser.sizes == [(320, 200)]
    np.testing.assert_array_equal(np.asarray(image.convert("RGB"))[0, 0], colour_of(pose))
    assert "Saved" in view.status.content and session.state.log[-1].count(name) == 1
    # Refused sizes, then a failed render.
    recorded.downloads.clear()
    browser.seen.clear()
    browser.sizes.clear()
    for width, height, why in [
        (10, 200, "width (px) must be a whole number from 64 to 4096, got 10"),
        (320, 5000, "height (px) must be a whole number from 64 to 4096, got 5000"),
    ]:
        view.width.value, view.height.value = width, height
        press(view.run_button)
        assert not view.job.busy and browser.seen == [] and recorded.downloads == []
        title, text, color = recorded.notices[-1]
        assert title == "Picture not saved" and why in text and color == "red"
        assert "Not saved" in view.status.content
    view.width.value, view.height.value = 200, 100
    browser.fail = RuntimeError("Render request failed: the client disconnected")
    press(view.run_button)
    finished(view)
    assert recorded.downloads == [] and browser.sizes == [(200, 100)]
    title, text, _ = recorded.notices[-1]
    assert title == "Picture not saved" and "client disconnected" in text
    assert view.cancel_button.disabled and not view.progress.visible


def test_without_a_browser_the_tab_says_rendering_is_not_available(session, recorded):
    for cls in (PictureView, AnimationView):
        view = session.view(cls)
        assert view.run_button.disabled and view.status.content == NOT_AVAILABLE
        assert view.run() is False
        assert "no browser tab renders this session" in recorded.notices[-1][1]


# ------------------------------------------------------------------ animations


def test_a_replay_animation_has_one_frame_per_time_each_rendered_at_its_sample(studio):
    session, browser, recorded = studio
    state, view = session.state, session.view(AnimationView)
    times = np.arange(11) / 8.0  # exact in binary and in the file
    poses = np.tile(DEFAULT.reset_pose, (11, 1))
    poses[:, 0] = np.linspace(0.0, 300.0, 11)
    open_recording(session, poses, times)
    state.seek(0.55)  # sample 4 shown
    before = state.pose.copy()
    assert view.source.options == ("Demonstration", "Replay")
    view.source.value = "Replay"
    view.frames.value, view.fps.value = 6, 4.0
    view.width.value, view.height.value = 96, 64
    press(view.run_button)
    finished(view)
    name, data = recorded.downloads[-1]
    assert name.endswith(".gif")
    frames = gif_frames(data)
    assert len(frames) == 6 and all(f.shape == (64, 96, 3) for f in frames)
    # Frame k at k / 4 s shows the last sample at or before it: sample 2 k.
    for k, frame in enumerate(frames):
        expected = max(i for i, t in enumerate(state.replay.times) if t <= k / 4.0)
        assert expected == 2 * k
        np.testing.assert_array_equal(frame[0, 0], colour_of(state.replay.poses[expected]))
    assert Image.open(io.BytesIO(data)).info["duration"] == 250
    # Back where it was: the sample shown before.
    wait_for(lambda: np.allclose(state.pose, before), what="the pose to come back")
    assert state.replay_index == 4


def test_a_demonstration_animation_renders_each_frame_at_its_own_pose_and_restores(studio):
    session, browser, recorded = studio
    state, view = session.state, session.view(AnimationView)
    start = DEFAULT.reset_pose + [100.0, 50.0, 0.0, 0.0, 0.0, 0.0]
    state.set_pose(start)
    view.frames.value, view.fps.value = 8, 2.0
    view.width.value, view.height.value = 80, 64
    press(view.run_button)
    finished(view)
    frames = gif_frames(recorded.downloads[-1][1])
    assert len(frames) == 8 and len(browser.seen) == 8
    for frame, pose in zip(frames, browser.seen, strict=True):
        np.testing.assert_array_equal(frame[0, 0], colour_of(pose))
    seen = np.array(browser.seen)
    assert len({colour_of(p) for p in seen}) == 8  # the platform moved between frames
    assert safe_poses(DEFAULT, seen).all()
    np.testing.assert_allclose(seen[0], start)  # the motion starts where the platform is
    np.testing.assert_allclose(state.pose, start)
    assert not state.demo_running
    # The same start pose gives the same frames (the motion's seed is fixed).
    first, browser.seen = seen, []
    press(view.run_button)
    finished(view)
    np.testing.assert_array_equal(np.array(browser.seen), first)
    assert DEMO_SEED == 0


def test_a_simulation_animation_seeks_the_result_and_shows_its_poses(studio):
    session, browser, recorded = studio
    state, view = session.state, session.view(AnimationView)
    traj, _ = parse_spec("circle:100:0.4", DEFAULT, 41)
    result = Simulation(DEFAULT, state.massprops, traj).run()
    state.simulation.open(result, DEFAULT, "circle")
    state.simulation.seek(result.times[0] + 0.2)
    before = state.pose.copy()
    assert "Simulation" in view.source.options
    view.source.value = "Simulation"
    view.frames.value, view.fps.value = 5, 10.0
    view.width.value, view.height.value = 64, 64
    press(view.run_button)
    finished(view)
    frames = gif_frames(recorded.downloads[-1][1])
    assert len(frames) == 5
    for k, pose in enumerate(browser.seen):
        np.testing.assert_array_equal(pose, result.pose_at(result.times[0] + k / 10.0)[0])
    wait_for(lambda: np.allclose(state.pose, before), what="the pose to come back")
    assert state.simulation.shown and state.simulation.time == pytest.approx(result.times[0] + 0.2)


def test_cancel_stops_an_animation_and_restores_the_pose_and_bad_inputs_are_refused(studio):
    session, browser, recorded = studio
    state, view = session.state, session.view(AnimationView)
    start = state.pose.copy()
    third, go_on = threading.Event(), threading.Event()

    def before(k):
        if k == 3:
            third.set()
            go_on.wait(10.0)

    browser.before = before
    view.frames.value, view.fps.value = 50, 10.0
    view.width.value, view.height.value = 64, 64
    press(view.run_button)
    assert third.wait(10.0)
    assert view.job.busy and view.progress.visible
    press(view.cancel_button)
    go_on.set()
    wait_for(lambda: view.request.animation.ended.is_set(), what="the animation to end")
    assert len(browser.seen) == 3 and recorded.downloads == []
    np.testing.assert_allclose(state.pose, start)
    assert "Cancelled" in view.status.content and view.cancel_button.disabled
    # Bad inputs are refused with a message.
    browser.seen.clear()
    browser.before = None
    for frames, fps, size, why in [
        (1, 10.0, (64, 64), "frames must be a whole number from 2 to 300, got 1"),
        (301, 10.0, (64, 64), "from 2 to 300, got 301"),
        (200, 10.0, (4096, 4096), "at most 2 at this size"),
        (10, 0.5, (64, 64), "frame rate must be from 1 to 50 fps"),
        (10, 60.0, (64, 64), "frame rate must be from 1 to 50 fps"),
    ]:
        view.frames.value, view.fps.value = frames, fps
        view.width.value, view.height.value = size
        assert view.run() is False
        assert browser.seen == [] and why in recorded.notices[-1][1]
        assert recorded.notices[-1][0] == "Animation not saved"
    # Frames lasting longer than the replay: the most there is room for is named.
    poses = np.tile(DEFAULT.reset_pose, (3, 1))
    poses[:, 1] = [0.0, 50.0, 100.0]
    open_recording(session, poses, [0.0, 0.5, 1.0])
    view.source.value = "Replay"
    view.frames.value, view.fps.value = 20, 10.0
    assert view.run() is False and browser.seen == []
    assert "at most 11 frames at this rate" in recorded.notices[-1][1]
