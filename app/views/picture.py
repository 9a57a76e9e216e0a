"""The Picture tab of the Data mode: the 3D view saved as a PNG, or animated as a GIF.

The browser renders the view from its camera at the asked size (the surface's ``render``,
viser's ``get_render``), so a picture is what the user sees, at any size up to
:data:`~hybridpm.render.images.MAX_SIDE`.  A render waits for the browser: it runs in a
background job, never holding the session lock, so the sliders stay free.  An animation's
job puts the session at each frame's time (:class:`~app.state.animation.Animation`: the
scene is updated, its atomic batch sent, and only then the render asked for, which the
browser answers after applying what came before it), renders it, and at the end restores
the pose; its GIF is the download.  A tab that closes or stalls makes a message, not a
crash.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import viser

from hybridpm.render.images import (
    MAX_FPS,
    MAX_FRAMES,
    MAX_SIDE,
    MIN_FPS,
    MIN_SIDE,
    check_fps,
    check_frames,
    check_size,
    gif_bytes,
    gif_frame,
    png_bytes,
)

from ..state.animation import Animation, sources
from ..text import plain
from .running import RunView

NOT_AVAILABLE = (
    "**Not available**: pictures are rendered by the browser tab that shows this session, "
    "and none does here."
)
PICTURE_INTRO = (
    f"The 3D view as you see it, as a PNG file: {MIN_SIDE} to {MAX_SIDE} px a side (the "
    "aspect ratio of the size asked widens or narrows the view)."
)
ANIMATION_INTRO = (
    "The demonstration, the replay (the file opened in the Replay tab) or the simulation "
    "(the Simulate mode's result), from its start, as a looping GIF: every frame is the "
    f"3D view at its time. 2 to {MAX_FRAMES} frames, {MIN_FPS:g} to {MAX_FPS:g} fps; the "
    "pose comes back when it is done."
)


def file_name(suffix: str) -> str:
    """``hybridpm-<date>-<time><suffix>``: a name that sorts by when it was saved."""
    return f"hybridpm-{time.strftime('%Y%m%d-%H%M%S')}{suffix}"


@dataclass
class Shot:
    """One picture or animation asked for: its size, the surface's render, the file."""

    label: str
    width: int
    height: int
    render: object
    name: str
    animation: Animation | None = None
    fps: float = 0.0


def take_picture(shot: Shot, progress) -> bytes:
    """The PNG of one render of ``shot``."""
    progress(0.0, 1.0)
    return png_bytes(shot.render(shot.width, shot.height))


def take_animation(shot: Shot, progress) -> bytes:
    """The GIF of ``shot.animation``: each frame shown on the session, then rendered;
    the session's pose is restored however it ends."""
    animation, n = shot.animation, len(shot.animation.times)
    frames = []
    try:
        animation.prepare()
        for k in range(n):
            progress(k, n)
            animation.show(k)
            frames.append(gif_frame(shot.render(shot.width, shot.height)))
        progress(n, n)
    finally:
        animation.restore()
    return gif_bytes(frames, shot.fps)


class MediaView(RunView):
    """What the picture and the animation share: the size boxes, the render check, the
    download of the result."""

    what = "Picture"
    refusal = "Not saved"
    suffix = ".png"
    default_size = (1280, 800)

    def add_size(self, width_label: str, height_label: str) -> None:
        width, height = self.default_size
        self.width = self.gui.add_number(width_label, width, step=1, min=MIN_SIDE, max=MAX_SIDE)
        self.height = self.gui.add_number(height_label, height, step=1, min=MIN_SIDE, max=MAX_SIDE)

    def add_controls(self, compute, name: str) -> None:
        self.add_run_controls(compute, name)
        if self.ctx.surface.render is None:
            self.run_button.disabled = True
            self.status.content = NOT_AVAILABLE

    def shot(self, label: str) -> Shot:
        """The size asked and the render; ValueError for a bad size or no browser."""
        render = self.ctx.surface.render
        if render is None:
            raise ValueError("no browser tab renders this session")
        width, height = check_size(self.width.value, self.height.value)
        return Shot(f"{label} ({width} x {height} px)", width, height, render, "")

    def _reject(self, why: str) -> None:
        self.status.content = f"**{self.refusal}**: {plain(why)}."
        self.state.warn(f"{self.what} not saved", why)

    def _done(self, args, result: bytes) -> None:
        (shot,) = args
        self._idle()
        self.ctx.surface.download(shot.name, result)
        self.status.content = f"**Saved** {plain(shot.name)}: {plain(shot.label)}."
        self.state.say(f"{self.what} saved: {shot.name}, {shot.label}, {len(result):,} bytes")


class PictureView(MediaView):
    """``Width (px)``, ``Height (px)`` and ``Save picture`` (a PNG download)."""

    title = "Picture"
    icon = viser.Icon.PHOTO
    run_label = "Save picture"
    run_icon = viser.Icon.PHOTO_DOWN

    def build(self) -> None:
        with self.gui.add_folder("Picture"):
            self.gui.add_markdown(PICTURE_INTRO)
            self.add_size("Width (px)", "Height (px)")
            self.add_controls(take_picture, "picture")

    def make_request(self) -> Shot:
        shot = self.shot("the 3D view")
        shot.name = file_name(self.suffix)
        return shot

    def running_text(self, shot: Shot) -> str:
        return f"**Rendering** {plain(shot.label)} in the browser ..."


class AnimationView(MediaView):
    """``Source``, ``Frames``, ``Frame rate (fps)``, the frame size and ``Save animation``
    (a GIF download), with its progress and ``Cancel``."""

    what = "Animation"
    suffix = ".gif"
    default_size = (480, 300)
    run_label = "Save animation"
    run_icon = viser.Icon.GIF

    def build(self) -> None:
        gui = self.gui
        with gui.add_folder("Animation"):
            gui.add_markdown(ANIMATION_INTRO)
            available = sources(self.state)
            self.source = gui.add_dropdown("Source", available, initial_value=available[0])
            self.frames = gui.add_number("Frames", 40, step=1, min=2, max=MAX_FRAMES)
            self.fps = gui.add_number("Frame rate (fps)", 10.0, step=1.0, min=MIN_FPS, max=MAX_FPS)
            self.add_size("Frame width (px)", "Frame height (px)")
            self.add_controls(take_animation, "animation")
        for kind in ("replay", "simulation", "design"):
            self.on(kind, lambda _: self.show_sources())

    def show_sources(self) -> None:
        """Offer the sources there are now, keeping the one chosen when it still is."""
        available = tuple(sources(self.state))
        if tuple(self.source.options) == available:
            return
        with self.bind.quietly():
            chosen = self.source.value
            self.source.options = available
            self.source.value = chosen if chosen in available else available[0]

    def make_request(self) -> Shot:
        last = self.request
        if last is not None and not last.animation.ended.is_set():
            raise ValueError("the last animation is still ending; try again in a moment")
        shot = self.shot(self.source.value.lower())
        fps = check_fps(self.fps.value)
        frames = check_frames(self.frames.value, shot.width, shot.height)
        shot.animation = Animation(self.state, self.source.value, frames, fps)
        shot.label = f"{shot.label}, {frames} frames at {fps:g} fps"
        shot.name, shot.fps = file_name(self.suffix), fps
        return shot

    def running_text(self, shot: Shot) -> str:
        return f"**Rendering** {plain(shot.label)} ..."

    def _on_progress(self, fraction: float) -> None:
        shot = self.request
        if shot is None or not self.job.busy:
            return
        n = len(shot.animation.times)
        self.progress.value = 100.0 * fraction
        self.status.content = f"**Rendering** frame {min(round(fraction * n) + 1, n)} of {n} ..."
