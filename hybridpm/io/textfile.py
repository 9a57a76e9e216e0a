"""Reading and writing the project's text files with errors that name the path.

Files are read only when they are regular files of at most ``MAX_FILE_BYTES`` (a device
such as ``/dev/zero`` or a named pipe would never end); a UTF-8 byte-order mark at the
start is allowed.

Large files are read in blocks of whole lines (:func:`line_blocks`), so that a parser can
work through a file of tens of megabytes holding only a block of its text at a time.
"""

from __future__ import annotations

import os
import stat
from collections.abc import Callable, Iterable, Iterator
from typing import AnyStr, TypeVar

T = TypeVar("T")

#: Largest file read (bytes): 50 MB, the upload limit of the app.
MAX_FILE_BYTES = 50_000_000
#: Size (bytes or characters) of the pieces large texts are read and parsed in.
BLOCK_SIZE = 1 << 20


class TextDecodeError(ValueError):
    """Bytes that are not UTF-8 text, first found on ``line`` (1-based)."""

    def __init__(self, line: int):
        super().__init__(f"line {line}: not UTF-8 text")
        self.line = line


def read_capped(path: str | os.PathLike, limit: int = MAX_FILE_BYTES) -> bytes:
    """The bytes of the regular file at ``path``, at most ``limit`` of them.

    Raises
    ------
    OSError
        The file cannot be read.
    ValueError
        It is not a regular file, or it is larger than ``limit`` bytes (the message does
        not repeat the path).
    """
    # Checked before opening: opening a named pipe waits for a writer.
    if not stat.S_ISREG(os.stat(path).st_mode):
        raise ValueError("not a regular file")
    with open(path, "rb") as fh:
        data = fh.read(limit + 1)
    if len(data) > limit:
        raise ValueError(f"larger than the limit of {limit:,} bytes")
    return data


def file_chunks(
    path: str | os.PathLike, limit: int = MAX_FILE_BYTES, size: int = BLOCK_SIZE
) -> Iterator[bytes]:
    """The bytes of the regular file at ``path`` in chunks of ``size``, at most ``limit``
    bytes in all; the errors of :func:`read_capped`, raised by the first ``next``."""
    if not stat.S_ISREG(os.stat(path).st_mode):
        raise ValueError("not a regular file")
    with open(path, "rb") as fh:
        # The declared size refuses a large file before any of it is read; the count
        # catches one that grows while it is read.
        total = os.fstat(fh.fileno()).st_size
        while total <= limit and (chunk := fh.read(size)):
            total = max(total, fh.tell())
            yield chunk
        if total > limit:
            raise ValueError(f"larger than the limit of {limit:,} bytes")


def chunks_of(data: AnyStr, size: int = BLOCK_SIZE) -> Iterator[AnyStr]:
    """``data`` (bytes or text) in consecutive slices of ``size``."""
    return (data[start : start + size] for start in range(0, len(data), size))


def line_blocks(chunks: Iterable[bytes | str]) -> Iterator[tuple[int, str]]:
    """Re-cut ``chunks`` of a UTF-8 text (bytes or already text) into blocks of whole lines.

    Yields ``(first, text)``: the 1-based number of the block's first line and its text,
    with a byte-order mark at the very start dropped and CR LF line ends made LF. Every
    block but the last ends with a line end. Raises :class:`TextDecodeError` with the
    line of the first byte that is not UTF-8.
    """
    first = 1
    for block in _whole_lines(chunks):
        if not isinstance(block, str):
            try:
                text = block.decode("utf-8")
            except UnicodeDecodeError as exc:
                raise TextDecodeError(first + block.count(b"\n", 0, exc.start)) from None
        else:
            text = block
        if first == 1:
            text = text.removeprefix("\ufeff")
        # A block ends at a "\n", so no "\r\n" is cut in two.
        yield first, text.replace("\r\n", "\n")
        first += text.count("\n")


def _whole_lines(chunks: Iterable[AnyStr]) -> Iterator[AnyStr]:
    """The concatenation of ``chunks`` cut after line ends, about a chunk a piece."""
    pending: list = []  # the pieces since the last line end
    for chunk in chunks:
        end = chunk.rfind(b"\n" if isinstance(chunk, (bytes, bytearray)) else "\n") + 1
        if end:
            yield chunk[:0].join([*pending, chunk[:end]])
            pending = []
        pending.append(chunk[end:])
    if any(pending):
        yield pending[0][:0].join(pending)


def read_parsed(path: str | os.PathLike, parse: Callable[[str], T]) -> T:
    """``parse`` of the UTF-8 text at ``path`` (see :func:`read_capped`); ``ValueError``
    starting with the path for a file that cannot be read or parsed."""
    name = os.fspath(path)
    try:
        text = read_capped(path).decode("utf-8-sig")
    except OSError as exc:
        raise ValueError(f"cannot read {name}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise ValueError(f"{name}: not UTF-8 text") from None
    except ValueError as exc:
        raise ValueError(f"{name}: {exc}") from None
    try:
        return parse(text)
    except ValueError as exc:
        raise ValueError(f"{name}: {exc}") from None


def write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` as UTF-8 with newlines; ``ValueError`` naming the path on failure."""
    try:
        with open(path, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
    except OSError as exc:
        raise ValueError(f"cannot write {os.fspath(path)}: {exc.strerror or exc}") from None
