"""Image files: a browser's transparent render laid on white, PNG and GIF round trips."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from hybridpm.render.images import check_size, gif_bytes, opaque, png_bytes, sequence_paths


def test_an_rgba_image_is_laid_on_white_by_its_alpha():
    image = np.zeros((2, 2, 4), dtype=np.uint8)
    image[0, 0] = (200, 100, 0, 255)  # opaque: itself
    image[0, 1] = (200, 100, 0, 0)  # transparent: white
    image[1, 0] = (0, 0, 0, 51)  # a fifth black: 255 * 4 / 5
    rgb = opaque(image)
    assert rgb.shape == (2, 2, 3)
    np.testing.assert_array_equal(rgb[0, 0], (200, 100, 0))
    np.testing.assert_array_equal(rgb[0, 1], (255, 255, 255))
    np.testing.assert_array_equal(rgb[1, 0], (204, 204, 204))
    decoded = np.asarray(Image.open(io.BytesIO(png_bytes(image))))
    np.testing.assert_array_equal(decoded, rgb)


def test_a_gif_keeps_its_frames_and_rate_but_merges_identical_neighbours():
    colours = [(255, 0, 0), (0, 255, 0), (0, 255, 0), (0, 0, 255)]
    frames = [np.full((8, 6, 3), c, dtype=np.uint8) for c in colours]
    gif = Image.open(io.BytesIO(gif_bytes(frames, 10.0)))
    assert gif.size == (6, 8) and gif.n_frames == 3  # the two green frames are one, 0.2 s
    shown = []
    for k in range(gif.n_frames):
        gif.seek(k)
        shown.append((tuple(np.asarray(gif.convert("RGB"))[0, 0]), gif.info["duration"]))
    assert shown == [((255, 0, 0), 100), ((0, 255, 0), 200), ((0, 0, 255), 100)]


@pytest.mark.parametrize("bad", [(63, 100), (100, 4097), (True, 100), ("100", 100), (100.5, 100)])
def test_sizes_outside_the_caps_are_refused_naming_the_side(bad):
    with pytest.raises(ValueError, match="width|height"):
        check_size(*bad)


def test_a_sequence_path_needs_exactly_one_number_field():
    assert [str(p) for p in sequence_paths("f/%03d.png", 2)] == ["f/000.png", "f/001.png"]
    for bad in ("f/x.png", "f/%d_%d.png", "f/%s.png", "f/100%.png"):
        with pytest.raises(ValueError, match="frame-number field"):
            sequence_paths(bad, 2)
