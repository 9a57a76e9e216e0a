"""Reading and writing the project's text files with errors that name the path."""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")


def read_parsed(path: str | os.PathLike, parse: Callable[[str], T]) -> T:
    """``parse`` of the UTF-8 text at ``path``; ``ValueError`` starting with the path for a
    file that cannot be read or parsed."""
    name = os.fspath(path)
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except OSError as exc:
        raise ValueError(f"cannot read {name}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise ValueError(f"{name}: not UTF-8 text") from None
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
