"""The speed-ups of app.viser_hooks give what viser's own code gives: the icons' text, the
cast of a value assigned to a handle's property, a node's pose writes and several array
properties assigned at once."""

from __future__ import annotations

import dataclasses
import typing

import numpy as np
import pytest
import viser
import viser._assignable_props_api
import viser._gui_api
import viser._gui_handles
import viser._icons
import viser._messages
import viser._scene_handles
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


def test_every_handles_property_hints_are_its_props_classes_built_once(session):
    handles = [
        h
        for view in session.views.values()
        for h in vars(view).values()
        if isinstance(h, viser._assignable_props_api.AssignablePropsBase)
    ]
    assert len({type(h._impl.props) for h in handles}) >= 5  # sliders, buttons, nodes, ...
    for h in handles:
        assert h._prop_hints == typing.get_type_hints(type(h._impl.props))
    by_class = {}
    for h in handles:  # one dict per class of properties, not one per handle
        assert by_class.setdefault(type(h._impl.props), h._prop_hints) is h._prop_hints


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


#: Pose vectors near one another: equal, within np.allclose's tolerances, just outside,
#: apart, and not finite.
COMPONENTS = st.sampled_from(
    [0.0, 1.0, -2.5, 1e-9, 2000.0, 2000.0 + 1e-3, 2000.04, np.inf, -np.inf, np.nan]
)


@given(st.integers(3, 4).flatmap(lambda n: st.tuples(*[st.tuples(COMPONENTS, COMPONENTS)] * n)))
def test_a_nodes_pose_write_is_viser_s_own(pairs):
    current, value = (np.array(side, dtype=float) for side in zip(*pairs, strict=True))
    assert viser._scene_handles._set_pose_vector is viser_hooks.set_pose_vector
    results = []
    for write in (viser_hooks._set_pose, viser_hooks.set_pose_vector):
        stored, sent = current.copy(), []
        write(stored, value, current.size, sent.append, lambda v: ("message", v))
        results.append((stored, sent))
    (viser_stored, viser_sent), (stored, sent) = results
    np.testing.assert_array_equal(stored, viser_stored)
    assert len(sent) == len(viser_sent)  # the same message, or none
    if sent:
        assert all(type(v) is float for v in sent[0][1])
        np.testing.assert_array_equal(sent[0][1], viser_sent[0][1])  # NaN equal to NaN
    with pytest.raises(ValueError, match="shape"):
        viser_hooks.set_pose_vector(current, value[:2], current.size, sent.append, tuple)


@pytest.fixture
def server():
    s = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield s
    s.stop()


def _sent(server, run) -> list:
    """The scene update messages that ``run()`` queues on ``server``."""
    sent = []
    original = server._websock_server.queue_message
    server._websock_server.queue_message = lambda m: (sent.append(m), original(m))
    try:
        run()
    finally:
        server._websock_server.queue_message = original
    return [m for m in sent if isinstance(m, viser._messages.SceneNodeUpdateMessage)]


def test_arrays_assigned_at_once_are_one_message_with_what_one_by_one_would_send(server):
    start = dict(batched_wxyzs=np.tile([1.0, 0, 0, 0], (4, 1)), batched_positions=np.zeros((4, 3)))
    rng = np.random.default_rng(3)
    vertices, faces = rng.random((5, 3)), np.array([[0, 1, 2]])
    one, many = (
        server.scene.add_batched_meshes_simple(name, vertices, faces, **start) for name in "ab"
    )
    new = dict(
        batched_wxyzs=rng.random((4, 4)),
        batched_positions=[[1, 2, 3]] * 4,  # a list, cast as viser casts it
        batched_scales=rng.random((4, 3)),
        batched_colors=rng.random((4, 3)),  # intensities, made uint8
    )
    singles = _sent(server, lambda: [setattr(one, k, v) for k, v in new.items()])
    merged = _sent(server, lambda: viser_hooks.assign(many, **new))
    assert len(singles) == 4 and len(merged) == 1
    for name in new:
        np.testing.assert_array_equal(getattr(many, name), getattr(one, name))
        wire = merged[0].updates[name]
        np.testing.assert_array_equal(wire, singles[list(new).index(name)].updates[name])
        assert wire.dtype == getattr(one, name).dtype
        assert wire is not getattr(many._impl.props, name)  # a snapshot, not the stored array
    # Unchanged values are not sent; a shape change replaces the array.
    again = _sent(server, lambda: viser_hooks.assign(many, **new))
    assert again == []
    grown = rng.random((6, 3))
    [message] = _sent(
        server,
        lambda: viser_hooks.assign(
            many, batched_scales=new["batched_scales"], batched_positions=grown
        ),
    )
    assert list(message.updates) == ["batched_positions"]
    np.testing.assert_array_equal(many.batched_positions, grown.astype(np.float32))
    with pytest.raises(TypeError, match="array"):
        viser_hooks.assign(many, batched_scales=None)
    many.remove()
    with pytest.raises(RuntimeError, match="removed"):
        viser_hooks.assign(many, batched_positions=grown)
