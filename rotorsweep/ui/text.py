"""Text from a case or a file made safe to print: no character of it may drive the terminal."""

from __future__ import annotations

import unicodedata


def printable(text: object) -> str:
    """``str(text)`` with every control and format character escaped as Python writes it (``\\x1b``, ``\\u202e``).

    A title, key, message or path read from someone else's case or result file could otherwise set the
    terminal's title, clear the screen or reorder what follows (ESC sequences, bidirectional overrides).
    """
    return "".join(_escaped(c) if unicodedata.category(c)[0] == "C" else c for c in str(text))


def _escaped(char: str) -> str:
    code = ord(char)
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}" if code < 0x10000 else f"\\U{code:08x}"
