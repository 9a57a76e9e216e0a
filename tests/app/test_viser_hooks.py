"""The speed-ups of app.viser_hooks give what viser's own code gives: the icons' text and
the cast of a value assigned to a handle's property."""

from __future__ import annotations

import dataclasses
import typing

import numpy as np
import viser._assignable_props_api
import viser._gui_api
import viser._gui_handles
import viser._icons
import viser._messages
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import array_shapes, arrays

from app import viser_hooks


def _hints() -> list[tuple[str, object]]:
    """(property name, type hint) of every property of viser's props classes."""
    found = {}
    for name, cls in vars(viser._messages).items():
        if name.endswith("Props") and dataclasses.is_dataclass(cls):
            for prop, hint in typing.get_type_hints(cls).items():
                found[(prop, repr(hint))] = (prop, hint)
    return list(found.values())


HINTS = _hints()
NUMBERS = st.floats(allow_nan=False, width=32) | st.integers(-300, 300)
VALUES = st.one_of(
    st.text(max_size=5),
    NUMBERS,
    st.booleans(),
    st.none(),
    st.tuples(NUMBERS, NUMBERS, NUMBERS),
    st.lists(NUMBERS, max_size=4).map(tuple),
    arrays(
        st.sampled_from([np.float64, np.float32, np.int64, np.uint8]),
        array_shapes(max_dims=2),
        elements=st.integers(0, 255),
    ),
    st.tuples(arrays(np.float64, 3, elements=st.floats(-1, 1))),
)


def _same(a, b) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return type(a) is type(b) and a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return type(a) is type(b) and a == b


@given(st.sampled_from(HINTS), VALUES)
def test_an_assigned_value_is_cast_as_viser_casts_it(named, value):
    prop, hint = named
    props = viser._assignable_props_api.AssignablePropsBase
    assert props._cast_value_recursive is viser_hooks.cast_assigned
    try:
        expected = viser_hooks._cast(None, hint, value, prop)
    except Exception as exc:  # viser refuses it: so must the cast
        try:
            viser_hooks.cast_assigned(None, hint, value, prop)
        except type(exc):
            return
        raise AssertionError(f"{prop}: viser raised {exc!r}, the hook did not") from None
    assert _same(viser_hooks.cast_assigned(None, hint, value, prop), expected), (prop, hint)


def test_colors_and_arrays_are_cast_to_the_hinted_dtype():
    colors = [(p, h) for p, h in HINTS if h == viser_hooks._COLOR_HINT and "color" in p]
    assert colors  # the branch is exercised
    out = viser_hooks.cast_assigned(None, colors[0][1], np.array([[0.5, 1.0, 0.0]]), colors[0][0])
    assert out.dtype == np.uint8 and out.tolist() == [[127, 255, 0]]
    half = viser_hooks.cast_assigned(None, viser_hooks.npt.NDArray[np.float16], [1.0, 2.0], "x")
    assert half.dtype == np.float16


def test_icons_come_from_one_read_of_visers_archive_with_visers_text(make_session, monkeypatch):
    """viser's own icon reader re-opens its archive past 32 icons; the app's cache gives the
    same SVG text and opens the archive at most once, however many sessions are built."""
    names = ["arrows-move", "chart-line", "settings", "player-play"]
    for name in names:
        assert viser_hooks.svg_from_icon(name) == viser._icons.svg_from_icon.__wrapped__(name)
    assert (
        viser._gui_api.svg_from_icon
        is viser._gui_handles.svg_from_icon
        is viser_hooks.svg_from_icon
    )
    opened = []
    original = viser_hooks.zipfile.ZipFile
    monkeypatch.setattr(viser_hooks.zipfile, "ZipFile", lambda *a: opened.append(a) or original(*a))
    viser_hooks.svg_from_icon.cache_clear()
    viser_hooks._icon_archive.cache_clear()
    make_session()
    make_session()
    assert len(opened) == 1
