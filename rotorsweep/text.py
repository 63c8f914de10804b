"""Text from a case or a file made safe to print: no character of it may drive the terminal."""

from __future__ import annotations


def printable(text: object) -> str:
    r"""``str(text)`` with every character that is not printable written as its escape (``\x1b``, ``\u202e``).

    A title, key, message or path read from someone else's case or result file could otherwise set the
    terminal's title, clear the screen or reorder what follows (ESC sequences, bidirectional overrides,
    line separators).

    >>> printable("x\x1b]0;title\x07y\nz\u202e")
    'x\\x1b]0;title\\x07y\\nz\\u202e'
    """
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(text))
