"""Reading and writing the project's text files with errors that name the path.

Files are read only when they are regular files of at most ``MAX_FILE_BYTES`` (a device
such as ``/dev/zero`` or a named pipe would never end); a UTF-8 byte-order mark at the
start is allowed.
"""

from __future__ import annotations

import os
import stat
from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")

#: Largest file read (bytes): 50 MB, the upload limit of the app.
MAX_FILE_BYTES = 50_000_000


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
