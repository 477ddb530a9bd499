"""Consoles: data on stdout, messages and progress on stderr; NO_COLOR respected."""

from __future__ import annotations

import os
from functools import lru_cache

from rich.console import Console


@lru_cache(maxsize=1)
def out_console() -> Console:
    console = Console(no_color=bool(os.environ.get("NO_COLOR")), soft_wrap=True)
    if not console.is_terminal:
        console.width = 160  # tables piped to a file or a log keep one line per row
    return console


@lru_cache(maxsize=1)
def err_console() -> Console:
    return Console(stderr=True, no_color=bool(os.environ.get("NO_COLOR")), soft_wrap=True)
