"""Reading the project's files: only regular files, at most a documented size."""

import os

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hybridpm.io.textfile import (
    MAX_FILE_BYTES,
    TextDecodeError,
    chunks_of,
    file_chunks,
    line_blocks,
    read_capped,
    read_parsed,
)


def test_a_regular_file_is_read_whole_up_to_the_limit(tmp_path):
    path = tmp_path / "data.txt"
    path.write_bytes(b"x" * 100)
    assert read_capped(path, limit=100) == b"x" * 100
    with pytest.raises(ValueError, match="larger than the limit of 99 bytes"):
        read_capped(path, limit=99)
    assert MAX_FILE_BYTES == 50_000_000


def test_devices_and_named_pipes_are_refused_before_they_are_read(tmp_path):
    with pytest.raises(ValueError, match="not a regular file"):
        read_capped("/dev/zero")
    if hasattr(os, "mkfifo"):
        fifo = tmp_path / "pipe"
        os.mkfifo(fifo)
        with pytest.raises(ValueError, match="not a regular file"):
            read_capped(fifo)  # opening it would wait for a writer forever
    with pytest.raises(ValueError, match=f"^{tmp_path}: not a regular file$"):
        read_parsed(tmp_path, str)
    with pytest.raises(FileNotFoundError):
        read_capped(tmp_path / "missing")


def test_parsed_text_may_start_with_a_byte_order_mark(tmp_path):
    path = tmp_path / "data.json"
    path.write_bytes(b'\xef\xbb\xbf{"a": 1}')
    assert read_parsed(path, str) == '{"a": 1}'


def test_a_file_is_read_in_chunks_up_to_the_limit(tmp_path):
    path = tmp_path / "data.txt"
    path.write_bytes(b"0123456789" * 10)
    assert b"".join(file_chunks(path, limit=100, size=7)) == b"0123456789" * 10
    assert max(map(len, file_chunks(path, size=7))) == 7
    with pytest.raises(ValueError, match="larger than the limit of 99 bytes"):
        next(file_chunks(path, limit=99))  # refused by its size before it is read
    with pytest.raises(ValueError, match="not a regular file"):
        next(file_chunks("/dev/zero"))


@settings(max_examples=100, deadline=None)
@given(
    st.lists(st.sampled_from(["a", "\n", "\r\n", "\u00e9", "\u20ac", " "]), max_size=40),
    st.integers(1, 9),
)
def test_line_blocks_cut_whole_lines_and_number_them(pieces, size):
    text = "".join(pieces)
    data = ("\ufeff" + text).encode()
    for chunks in (chunks_of(data, size), chunks_of(bytearray(data), size), chunks_of(text, size)):
        blocks = list(line_blocks(chunks))
        expected = text.replace("\r\n", "\n")
        assert "".join(block for _, block in blocks) == expected
        assert all(block.endswith("\n") for _, block in blocks[:-1])
        # Independent route: a block's first line is one plus the line ends before it.
        start = 0
        for first, block in blocks:
            assert first == expected[:start].count("\n") + 1
            start += len(block)


def test_a_byte_that_is_not_utf8_is_named_by_its_line():
    data = b"one\ntwo\nth\xe2\x82ree\nfour\n"
    for size in (1, 2, 5, 100):
        with pytest.raises(TextDecodeError) as info:
            list(line_blocks(chunks_of(data, size)))
        assert info.value.line == 3
