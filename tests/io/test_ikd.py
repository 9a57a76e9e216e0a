"""The .ikd format and the recording: exact round trips and clear rejections."""

import functools
import io

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from support import DEFAULT, perturbed, random_poses

from hybridpm import Design, inverse_kinematics
from hybridpm.io.ikd import IKDError, format_ikd, parse_ikd, read_ikd, sample_rows, write_ikd
from hybridpm.io.recording import Recording
from hybridpm.io.textfile import BLOCK_SIZE, chunks_of, line_blocks
from hybridpm.model.toolframe import ToolFrame, platform_from_commands

finite = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)


@given(arrays(float, st.tuples(st.integers(0, 20), st.just(13)), elements=finite))
def test_round_trip_is_exact(rows):
    rows[:, 0] = np.sort(rows[:, 0])
    back = parse_ikd(format_ikd(DEFAULT, rows))
    assert np.array_equal(back.samples, rows)
    assert (back.inner_radius, back.outer_radius, back.stroke) == (1000.0, 1500.0, 2000.0)


def test_file_is_readable_by_numpy_and_people(tmp_path):
    poses = random_poses(DEFAULT, 5)
    rows = sample_rows(np.arange(5) * 0.1, poses, inverse_kinematics(DEFAULT, poses))
    path = tmp_path / "run.ikd"
    write_ikd(path, DEFAULT, rows)
    text = path.read_text()
    assert text.splitlines()[0] == "# hybridpm ikd 1"
    assert "# inner_radius: 1000.0 mm" in text and "# max_stroke: 2000.0 mm" in text
    assert np.array_equal(np.loadtxt(path), rows)
    data = read_ikd(path)
    np.testing.assert_allclose(data.poses, poses, rtol=1e-15)
    np.testing.assert_allclose(data.actuators, inverse_kinematics(DEFAULT, poses), rtol=1e-15)
    assert data.design() == DEFAULT
    assert read_ikd(path.read_bytes()).samples.shape == (5, 13)
    assert read_ikd(io.StringIO(text)).samples.shape == (5, 13)


def _valid_text():
    return format_ikd(
        DEFAULT, sample_rows([0.0, 1.0], [DEFAULT.reset_pose] * 2, [[1.5] * 3 + [2000.0] * 3] * 2)
    )


@pytest.mark.parametrize(
    "mutate, line, reason",
    [
        (lambda t: "", 1, "empty"),
        (lambda t: t.replace("# hybridpm ikd 1", "hello"), 1, "header"),
        (lambda t: t.replace("# hybridpm ikd 1", "# hybridpm ikd 7"), 1, "version"),
        (
            lambda t: t.replace("# inner_radius: 1000.0 mm", "# inner_radius: abc mm"),
            2,
            "not a number",
        ),
        (
            lambda t: t.replace("# outer_radius: 1500.0 mm", "# outer_radius: 900.0 mm"),
            2,
            "outer_radius",
        ),
        (lambda t: t.replace("# max_stroke: 2000.0 mm\n", ""), 5, "max_stroke"),
        (lambda t: t.replace("# time x y z", "# t x y z"), 6, "column names must be"),
        (lambda t: t.replace("# time x y z", "# a note: x y z"), 7, "missing the column-name line"),
        (lambda t: t + "1.0 2.0\n", 9, "expected 13 numbers, found 2"),
        (lambda t: t + "2.0" + " nan" * 12 + "\n", 9, "not finite"),
        (lambda t: t + "2.0" + " x" * 12 + "\n", 9, "x is not a number"),
        (lambda t: t + "0.5" + " 1" * 12 + "\n", 9, "before the previous"),
        (lambda t: t + "# late comment\n", 9, "header line after the samples"),
    ],
)
def test_malformed_files_name_the_line_and_the_reason(mutate, line, reason):
    with pytest.raises(IKDError) as info:
        parse_ikd(mutate(_valid_text()))
    assert info.value.line == line and reason in info.value.reason
    assert str(info.value).startswith(f"line {line}:")


def test_binary_garbage_is_rejected():
    with pytest.raises(IKDError, match="line 2: not UTF-8"):
        read_ikd(b"# hybridpm ikd 1\n\xff\xfe")


def test_recording_grows_keeps_order_and_stops_at_its_capacity():
    rec = Recording(capacity=3000)
    poses = random_poses(DEFAULT, 3000, seed=2)
    act = inverse_kinematics(DEFAULT, poses)
    for i in range(3000):
        assert rec.add(i * 0.01, poses[i], act[i])
    assert rec.full and not rec.add(99.0, poses[0], act[0]) and len(rec) == 3000
    rows = rec.rows()
    assert np.array_equal(rows, sample_rows(np.arange(3000) * 0.01, poses, act))
    assert np.array_equal(parse_ikd(format_ikd(Design(1000, 1500, 2000), rows)).samples, rows)
    rec.clear()
    assert len(rec) == 0 and rec.rows().shape == (0, 13)


def test_a_file_without_samples_reads_as_empty(recwarn):
    data = parse_ikd(format_ikd(DEFAULT, np.empty((0, 13))))
    assert data.samples.shape == (0, 13)
    assert not [w for w in recwarn if "no data" in str(w.message)]


def test_todays_files_are_written_and_read_as_before():
    text = _valid_text()
    assert "# design:" not in text and "# tool:" not in text
    data = parse_ikd(text)
    assert data.full_design is None and data.tool is None and data.design() == DEFAULT
    assert format_ikd(data.design(), data.samples) == text


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_the_full_geometry_and_the_tool_round_trip_exactly(seed):
    design = perturbed(DEFAULT, seed).with_changes(motor_range=(0.25, 2.9))
    tool = ToolFrame((1.5, -2.0, 150.0), (0.1, -0.2, 0.3), (0.0, 0.0, -20.0))
    rows = sample_rows([0.0, 0.5], [DEFAULT.reset_pose] * 2, [[1.5] * 3 + [2000.0] * 3] * 2)
    text = format_ikd(design, rows, tool)
    data = parse_ikd(text)
    assert data.design() == design and data.tool == tool
    np.testing.assert_array_equal(data.design().derived.base_points, design.derived.base_points)
    assert format_ikd(data.design(), data.samples, data.tool) == text
    np.testing.assert_allclose(
        data.platform_poses, platform_from_commands(tool, data.poses), rtol=0, atol=0
    )


@pytest.mark.parametrize(
    "line, reason",
    [
        ('# design: {"inner_radius": 1000', "bad design line: "),
        ('# design: {"inner_radius": 1000, "outer_radius": 1600, "stroke": 2000}', "differ"),
        ('# tool: {"tcp": [1, 2]}', "bad tool line: tcp must be 3"),
    ],
)
def test_bad_design_and_tool_lines_name_the_line(line, reason):
    lines = _valid_text().splitlines()
    lines.insert(4, line)
    with pytest.raises(IKDError) as info:
        parse_ikd("\n".join(lines))
    assert info.value.line == 5 and reason in info.value.reason


#: The characters of the documented number syntax.
NUMBER_CHARS = "0123456789+-.eE"


def _with_field(text: str, field: str) -> str:
    """The valid file with the z of its first sample replaced by ``field``."""
    lines = text.splitlines()
    values = lines[6].split()
    values[3] = field
    lines[6] = " ".join(values)
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize(
    "field, reason",
    [
        ("2_000.0", "z is not a number: '2_000.0'"),
        ("\u0662\u0660\u0660\u0660", "z is not a number"),  # Arabic-Indic digits
        ("\uff12\uff10\uff10\uff10", "z is not a number"),  # full-width digits
        ("0x7d0", "z is not a number"),
        ("2000\u00a0", "z is not a number"),  # a no-break space is not a separator
        ("inf", "z is not finite"),
        ("NaN", "z is not finite"),
        ("1e999", "z is not finite"),
    ],
)
def test_numbers_outside_the_documented_syntax_name_the_line(field, reason):
    with pytest.raises(IKDError) as info:
        parse_ikd(_with_field(_valid_text(), field))
    assert info.value.line == 7 and reason in info.value.reason


@pytest.mark.parametrize("value", ["1_000", "\u0661\u0660\u0660\u0660", "nan", "1e400"])
def test_header_numbers_follow_the_same_syntax(value):
    text = _valid_text().replace("# inner_radius: 1000.0 mm", f"# inner_radius: {value} mm")
    with pytest.raises(IKDError) as info:
        parse_ikd(text)
    assert info.value.line == 2 and "inner_radius is not" in info.value.reason


def test_header_radii_go_through_the_design_ranges():
    text = _valid_text().replace("# inner_radius: 1000.0 mm", "# inner_radius: 1e300 mm")
    text = text.replace("# outer_radius: 1500.0 mm", "# outer_radius: 1e301 mm")
    with pytest.raises(IKDError, match=r"inner_radius must lie within \[1e-09, 1e\+09\]"):
        parse_ikd(text)


def test_a_byte_order_mark_and_crlf_line_ends_are_accepted():
    text = _valid_text()
    expected = parse_ikd(text).samples
    assert np.array_equal(read_ikd(b"\xef\xbb\xbf" + text.encode()).samples, expected)
    assert np.array_equal(parse_ikd("\ufeff" + text.replace("\n", "\r\n")).samples, expected)


@settings(max_examples=200, deadline=None)
@given(st.text(alphabet=NUMBER_CHARS + "_a\u0663\u00a0", min_size=1, max_size=8))
def test_a_field_is_read_exactly_when_python_reads_it_as_an_ascii_float(field):
    # Independent route: float() on text of the documented characters, finite.
    try:
        expected = float(field)
        ok = set(field) <= set(NUMBER_CHARS) and np.isfinite(expected)
    except ValueError:
        ok = False
    text = _with_field(_valid_text(), field)
    if ok:
        assert parse_ikd(text).samples[0, 3] == expected
    else:
        with pytest.raises(IKDError) as info:
            parse_ikd(text)
        assert info.value.line == 7


@settings(max_examples=100, deadline=None)
@given(st.text(max_size=60))
def test_any_line_of_text_is_read_or_refused_with_its_line(line):
    try:
        parse_ikd(_valid_text() + line + "\n")
    except IKDError as exc:
        assert exc.line >= 1


@functools.cache
def _large_text(rows: int = 9000, seed: int = 3) -> tuple[str, np.ndarray]:
    """A valid file of about 2 MB (three blocks) and its sample rows (do not change them)."""
    rng = np.random.default_rng(seed)
    samples = rng.normal(0.0, 1000.0, (rows, 13))
    samples[:, 0] = np.sort(rng.uniform(0.0, 100.0, rows))
    return format_ikd(DEFAULT, samples), samples


def _block_starts(text: str) -> list[int]:
    """The first line numbers of the blocks the reader parses ``text`` in."""
    return [first for first, _ in line_blocks(chunks_of(text.encode()))]


def test_a_large_file_reads_the_same_from_every_source(tmp_path):
    text, samples = _large_text()
    assert len(text) > 2 * BLOCK_SIZE and len(_block_starts(text)) >= 3
    path = tmp_path / "large.ikd"
    path.write_text(text)
    # Independent route: numpy's own reader of the whole file, and the written rows.
    assert np.array_equal(np.loadtxt(path), samples)
    crlf = ("\ufeff" + text.replace("\n", "\r\n")).encode()
    for source in (text.encode(), bytearray(crlf), path, str(path), io.StringIO(text)):
        assert np.array_equal(read_ikd(source).samples, samples)
    assert np.array_equal(parse_ikd(text).samples, samples)


@pytest.mark.parametrize(
    "where, bad, reason",
    [
        (where, bad, reason)
        for where in ("first", "last", "boundary", "after_boundary")
        for bad, reason in [
            ("2_000.0", "not a number"),
            ("1e999", "not finite"),
            ("# note", "header line after"),
        ]
        if not (where == "first" and bad == "# note")  # that is a header comment
    ],
)
def test_a_bad_line_in_a_large_file_is_named_exactly(where, bad, reason):
    text, _ = _large_text()
    lines = text.split("\n")
    header = 6  # lines before the first sample
    boundary = _block_starts(text)[1]
    number = {
        "first": header + 1,
        "last": len(lines) - 1,
        "boundary": boundary - 1,
        "after_boundary": boundary,
    }[where]
    fields = lines[number - 1].split()
    lines[number - 1] = bad if bad.startswith("#") else " ".join([*fields[:5], bad, *fields[6:]])
    with pytest.raises(IKDError) as info:
        read_ikd("\n".join(lines).encode())
    assert info.value.line == number and reason in info.value.reason


def test_time_going_back_across_a_block_boundary_is_refused():
    text, samples = _large_text()
    lines = text.split("\n")
    number = _block_starts(text)[1]
    fields = lines[number - 1].split()
    earlier = samples[number - 8, 0] - 1.0  # before the last sample of the block ahead
    lines[number - 1] = " ".join([repr(float(earlier)), *fields[1:]])
    with pytest.raises(IKDError) as info:
        read_ikd("\n".join(lines).encode())
    assert info.value.line == number and "before the previous" in info.value.reason


def test_text_that_is_not_utf8_is_named_by_its_line_in_a_later_block():
    text, _ = _large_text()
    data = text.encode()
    lines = data.split(b"\n")
    number = len(lines) - 5
    lines[number - 1] = b"\xe2\x82" + lines[number - 1]
    with pytest.raises(IKDError, match=f"line {number}: not UTF-8"):
        read_ikd(b"\n".join(lines))
