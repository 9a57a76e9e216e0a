"""Reading the project's files: only regular files, at most a documented size."""

import os

import pytest

from hybridpm.io.textfile import MAX_FILE_BYTES, read_capped, read_parsed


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
