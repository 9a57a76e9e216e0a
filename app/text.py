"""Text shown in markdown handles: what users typed or uploaded is shown as text, never markup.

viser renders markdown as MDX, where ``<`` starts an element (script-running HTML
included) and ``{`` a JavaScript expression.  :func:`plain` backslash-escapes every ASCII
punctuation character (CommonMark and MDX both read ``\\x`` as the character itself) and
keeps a string on one line; :func:`code_block` fences text with more backticks than any run
inside it, so no line can close the block.
"""

from __future__ import annotations

import re
import string

_PUNCTUATION = re.compile("([" + re.escape(string.punctuation) + "])")


def plain(text: object) -> str:
    """``text`` as literal markdown text on one line."""
    one_line = " ".join(str(text).split())
    return _PUNCTUATION.sub(r"\\\1", one_line)


def code_block(lines: list[str]) -> str:
    """A fenced code block showing ``lines`` literally."""
    body = "\n".join(lines)
    runs = [len(m) for m in re.findall(r"`+", body)]
    fence = "`" * max(3, max(runs, default=0) + 1)
    return f"{fence}\n{body}\n{fence}"
