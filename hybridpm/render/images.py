"""Pictures and animations as files: PNG, GIF and numbered PNG sequences (Pillow), and the
size caps that the app and the command line share.

Images are arrays (H, W, 3) RGB or (H, W, 4) RGBA of uint8; an RGBA image (a browser's
render has a transparent background) is laid on white first, as the view shows it.

A GIF's frame delay is a whole number of hundredths of a second and browsers play delays
under 0.02 s at 0.1 s, hence :data:`MAX_FPS`.  The GIF encoder merges identical consecutive
frames into one shown for their summed time: an animation of a still platform has fewer
frames than asked, and the same length.
"""

from __future__ import annotations

import io
import math
import re
from collections.abc import Iterable
from pathlib import Path

import numpy as np
from PIL import Image

#: Smallest and largest width or height of a picture or an animation frame (px).
MIN_SIDE = 64
MAX_SIDE = 4096
#: Most frames of an animation, and most pixels in all its frames together (the frames are
#: held until the GIF is written: one byte a pixel once quantised).
MAX_FRAMES = 300
MAX_ANIMATION_PIXELS = 40_000_000
#: Frame rates of an animation (frames per second).
MIN_FPS = 1.0
MAX_FPS = 50.0
#: A printf field for the frame number in an image-sequence path ("frames/%04d.png").
SEQUENCE_FIELD = re.compile(r"%0?\d*d")


def _whole(value, name: str, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a whole number from {low} to {high}, got {value!r}")
    if not (math.isfinite(value) and float(value).is_integer() and low <= value <= high):
        raise ValueError(f"{name} must be a whole number from {low} to {high}, got {value:g}")
    return int(value)


def check_size(width, height) -> tuple[int, int]:
    """(width, height) in whole pixels; ValueError naming the one outside
    :data:`MIN_SIDE` .. :data:`MAX_SIDE`."""
    return (
        _whole(width, "width (px)", MIN_SIDE, MAX_SIDE),
        _whole(height, "height (px)", MIN_SIDE, MAX_SIDE),
    )


def check_frames(frames, width: int, height: int) -> int:
    """The frame count of an animation of ``width`` x ``height`` frames; ValueError outside
    2 .. :data:`MAX_FRAMES` or above :data:`MAX_ANIMATION_PIXELS` in all."""
    n = _whole(frames, "frames", 2, MAX_FRAMES)
    if n * width * height > MAX_ANIMATION_PIXELS:
        most = max(MAX_ANIMATION_PIXELS // (width * height), 1)
        raise ValueError(
            f"frames: {n} frames of {width} x {height} px exceed the "
            f"{MAX_ANIMATION_PIXELS:,} pixels an animation holds; at most {most} at this size"
        )
    return n


def check_fps(fps) -> float:
    """The frame rate (frames per second); ValueError outside :data:`MIN_FPS` ..
    :data:`MAX_FPS`."""
    value = float(fps) if isinstance(fps, (int, float)) and not isinstance(fps, bool) else None
    if value is None or not MIN_FPS <= value <= MAX_FPS:
        raise ValueError(f"frame rate must be from {MIN_FPS:g} to {MAX_FPS:g} fps, got {fps!r}")
    return value


def opaque(image) -> np.ndarray:
    """``image`` (H, W, 3|4) uint8 as RGB (H, W, 3), an RGBA one laid on white."""
    arr = np.asarray(image)
    if arr.ndim != 3 or arr.shape[2] not in (3, 4) or arr.dtype != np.uint8:
        raise ValueError(f"an image must be (H, W, 3 or 4) uint8, got {arr.shape} {arr.dtype}")
    if arr.shape[2] == 3:
        return arr
    alpha = arr[..., 3:].astype(np.float32) / 255.0
    return np.rint(arr[..., :3] * alpha + 255.0 * (1.0 - alpha)).astype(np.uint8)


def png_bytes(image) -> bytes:
    """The PNG file of ``image`` (see :func:`opaque`)."""
    out = io.BytesIO()
    Image.fromarray(opaque(image)).save(out, format="PNG", optimize=False)
    return out.getvalue()


def gif_frame(image) -> Image.Image:
    """``image`` as a frame of :func:`gif_bytes`: quantised to its own 256-colour palette
    (one byte a pixel, so an animation's frames can be held until it is written)."""
    return Image.fromarray(opaque(image)).quantize(256, method=Image.Quantize.MEDIANCUT)


def gif_bytes(frames: Iterable, fps: float) -> bytes:
    """The looping GIF of ``frames`` (arrays or :func:`gif_frame` images, all one size)
    played at ``fps`` frames per second."""
    images = [f if isinstance(f, Image.Image) else gif_frame(f) for f in frames]
    if not images:
        raise ValueError("an animation needs at least one frame")
    if len({im.size for im in images}) != 1:
        raise ValueError("every frame of an animation must have the same size")
    out = io.BytesIO()
    images[0].save(
        out,
        format="GIF",
        save_all=True,
        append_images=images[1:],
        duration=1000.0 / check_fps(fps),
        loop=0,
    )
    return out.getvalue()


def sequence_paths(pattern: str, count: int) -> list[Path]:
    """The paths of ``count`` numbered frames (0, 1, ...) of ``pattern``, which holds one
    printf field for the number ("frames/%04d.png"); ValueError otherwise."""
    if len(SEQUENCE_FIELD.findall(pattern)) != 1 or "%" in SEQUENCE_FIELD.sub("", pattern):
        raise ValueError(
            f"an image sequence path needs one frame-number field such as %04d, got {pattern!r}"
        )
    return [Path(pattern % k) for k in range(count)]
