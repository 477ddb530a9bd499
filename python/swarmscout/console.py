"""Consoles: data on stdout, messages and progress on stderr; NO_COLOR respected.

rich is imported on the first call, so that commands that print no table or bar do not load it.
"""

from __future__ import annotations

import os
from functools import lru_cache
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover
    from rich.console import Console


@lru_cache(maxsize=1)
def out_console() -> "Console":
    """The console of data (stdout); 160 columns wide when not a terminal."""
    from rich.console import Console

    console = Console(no_color=bool(os.environ.get("NO_COLOR")), soft_wrap=True)
    if not console.is_terminal:
        console.width = 160  # tables piped to a file or a log keep one line per row
    return console


@lru_cache(maxsize=1)
def err_console() -> "Console":
    """The console of messages and progress bars (stderr)."""
    from rich.console import Console

    return Console(stderr=True, no_color=bool(os.environ.get("NO_COLOR")), soft_wrap=True)


def _neutral(ch: str) -> str:
    """A control character as its escape (``\\x1b``), so that a name cannot drive the terminal."""
    return ch if ch in "\n\t" else ch.encode("unicode_escape").decode("ascii")


def plain(text: object) -> str:
    """User-provided text for a terminal: control characters (escape sequences, hyperlinks) and
    characters that cannot be encoded (a non-UTF-8 file name's surrogates) shown as escapes."""
    import unicodedata

    return "".join(_neutral(c) if unicodedata.category(c) in ("Cc", "Cs") else c for c in str(text))


def safe(text: object) -> str:
    """User-provided text for a rich console: [`plain`][swarmscout.console.plain], markup escaped."""
    from rich.markup import escape

    return escape(plain(text))
