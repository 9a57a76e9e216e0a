"""``hybridpm render``: a recording drawn as a GIF or an image sequence, without a browser."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from ..io.ikd import IKDData, read_ikd
from ..render.images import (
    MAX_ANIMATION_PIXELS,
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
    sequence_paths,
)
from .common import UsageError, add_design_arguments, design_from

#: Frames drawn unless --frames says otherwise, and their size (px).
DEFAULT_FRAMES = 60
DEFAULT_SIZE = (640, 480)
#: GIF frame rate of a recording whose samples all share one time.
STILL_FPS = 10.0

_EPILOG = f"""The recording's poses are sampled at --frames evenly spaced times over its
duration (the last sample at or before each, as the app's replay shows it) and drawn
with matplotlib, seen from the front right as the app's view starts, legs out of their
limits in red.  OUT ending in .gif writes an animation played at the recording's speed
(or at --fps); a path with a frame-number field such as frames/%04d.png writes one PNG
a frame, numbered from 0 (its folders are made).  The construction is the recording's
own unless --design or the radii are given.  Caps: {MIN_SIDE} to {MAX_SIDE} px a side, 2 to
{MAX_FRAMES} frames, {MAX_ANIMATION_PIXELS:,} pixels in all, {MIN_FPS:g} to {MAX_FPS:g} fps.

examples:
  hybridpm render run.ikd -o run.gif --frames 40 --size 480 360
  hybridpm render run.ikd -o frames/%04d.png --design machine.json"""


def register(sub) -> None:
    """Add the ``render`` sub-command."""
    p = sub.add_parser(
        "render",
        help="draw a recording as a GIF or a PNG sequence (headless, no browser)",
        description="Draw the mechanism along an .ikd recording, without a browser.",
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("recording", metavar="RECORDING.ikd", help="the recording to draw")
    p.add_argument(
        "-o", "--output", required=True, metavar="OUT", help="out.gif or frames/%%04d.png"
    )
    p.add_argument(
        "--frames", type=int, default=DEFAULT_FRAMES, metavar="N", help="frames drawn (60)"
    )
    p.add_argument(
        "--size",
        type=int,
        nargs=2,
        default=DEFAULT_SIZE,
        metavar=("W", "H"),
        help="frame width and height in pixels (640 480)",
    )
    p.add_argument(
        "--fps", type=float, default=None, help="GIF frame rate (default: the recording's speed)"
    )
    add_design_arguments(p)
    p.set_defaults(run=_run)


def _recording(path: str) -> IKDData:
    try:
        data = read_ikd(path)
    except ValueError as exc:
        raise UsageError(f"{path}: {exc}") from None
    if len(data.samples) == 0:
        raise UsageError(f"{path}: the file holds no samples")
    return data


def frame_indices(times: np.ndarray, frames: int) -> tuple[np.ndarray, np.ndarray]:
    """The sample shown at each of ``frames`` evenly spaced times over ``times`` (M,): the
    last one at or before it.  Returns (frame times from the first sample (frames,),
    sample indices (frames,))."""
    t = times - times[0]
    at = np.linspace(0.0, float(t[-1]), frames)
    index = np.clip(np.searchsorted(t, at, side="right") - 1, 0, len(t) - 1)
    return at, index


def _run(args) -> int:
    try:
        width, height = check_size(*args.size)
        frames = check_frames(args.frames, width, height)
        fps = check_fps(args.fps) if args.fps is not None else None
    except ValueError as exc:
        raise UsageError(f"--size, --frames or --fps: {exc}") from None
    out = str(args.output)
    gif = out.lower().endswith(".gif")
    if not gif and not out.lower().endswith(".png"):
        raise UsageError(f"-o must end in .gif, or be a numbered .png path such as "
                         f"frames/%04d.png, got {out!r}")  # fmt: skip
    paths = None if gif else sequence_paths(out, frames)
    data = _recording(args.recording)
    given = (args.design, args.inner_radius, args.outer_radius, args.stroke)
    design = design_from(args) if any(v is not None for v in given) else data.design()
    at, index = frame_indices(data.times, frames)
    duration = float(at[-1])
    if fps is None:
        fps = STILL_FPS if duration == 0 else min(max((frames - 1) / duration, MIN_FPS), MAX_FPS)
    from ..render.drawing import draw_poses  # trimesh and matplotlib: slow to import

    images = draw_poses(
        design, data.platform_poses[index], width, height, [f"t = {t:.2f} s" for t in at]
    )
    if gif:
        target = Path(out)
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(gif_bytes([gif_frame(im) for im in images], fps))
        print(
            f"wrote {target}: {frames} frames of {width} x {height} px at {fps:.3g} fps "
            f"({duration:.3g} s of the recording)"
        )
        return 0
    for path, image in zip(paths, images, strict=True):
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(png_bytes(image))
    print(f"wrote {frames} frames of {width} x {height} px: {paths[0]} .. {paths[-1]}")
    return 0
