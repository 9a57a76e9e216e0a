"""What only a browser shows of the Picture tab: the 3D view rendered by the page and
downloaded as a PNG of the asked size, and an animation's GIF with the asked frames.  The
page's 3D view stays out of sight (see tests/browser.py): the page renders a picture on
request whether the view is drawn on screen or not."""

from __future__ import annotations

import numpy as np
import pytest
from browser import number_box, open_tab, set_number, wait_for
from PIL import Image

from app.views.picture import AnimationView, PictureView


@pytest.fixture
def picture_tab(page_at_rest):
    """The shared page at rest (see ``page_at_rest``), on the Picture tab."""
    open_tab(page_at_rest[0], "Data", "Picture")
    return page_at_rest


def test_save_picture_downloads_the_rendered_view_as_a_png_of_the_asked_size(picture_tab, tmp_path):
    page, session = picture_tab
    view = session.view(PictureView)
    set_number(page, "Width (px)", 320)  # typed once; the other boxes are set from here
    view.height.value = 200
    wait_for(lambda: view.width.value == 320, what="the typed width")
    wait_for(lambda: number_box(page, "Height (px)").input_value() == "200", what="height")
    with page.expect_download(timeout=20000) as info:
        page.get_by_role("button", name="Save picture").click()
    path = tmp_path / "picture.png"
    info.value.save_as(path)
    assert info.value.suggested_filename.endswith(".png")
    image = Image.open(path)
    assert image.format == "PNG" and image.size == (320, 200)
    # The mechanism is drawn (the capture sees the scene, not an empty clip range): the
    # green platform plate is in the picture.
    pixels = np.asarray(image.convert("RGB"), dtype=int)
    green = (pixels[..., 1] > 130) & (pixels[..., 1] > pixels[..., 0] + 30)
    assert green.sum() > 100


def test_save_animation_downloads_a_gif_with_the_asked_frames(picture_tab, tmp_path):
    page, session = picture_tab
    view = session.view(AnimationView)
    view.frames.value, view.fps.value = 4, 2.0
    view.width.value, view.height.value = 160, 120
    wait_for(lambda: number_box(page, "Frames").input_value() == "4", what="the frames shown")
    before = session.state.pose.copy()
    with page.expect_download(timeout=30000) as info:
        page.get_by_role("button", name="Save animation").click()
    path = tmp_path / "animation.gif"
    info.value.save_as(path)
    gif = Image.open(path)
    assert gif.format == "GIF" and gif.size == (160, 120) and gif.n_frames == 4
    wait_for(lambda: np.allclose(session.state.pose, before), what="the pose to come back")
