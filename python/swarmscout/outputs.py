"""One policy for every file swarmscout writes.

A target that does not exist, or that exists as a regular file, may be written (an existing
file is replaced, atomically: a temporary name beside it, then a rename). Anything else is
refused before a byte is written: a symbolic link (links are never followed, so a write never
lands outside the path given), a device node, a FIFO, a socket or a folder. Two outputs of one
command given the same path are refused too.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from .errors import SwarmscoutError

_KINDS = {
    stat.S_IFDIR: "a folder",
    stat.S_IFCHR: "a character device",
    stat.S_IFBLK: "a block device",
    stat.S_IFIFO: "a FIFO (named pipe)",
    stat.S_IFSOCK: "a socket",
    stat.S_IFLNK: "a symbolic link",
}


def _kind(mode: int) -> str:
    return _KINDS.get(stat.S_IFMT(mode), "not a regular file")


def _check_existing(path: str | Path, option: str, allowed: int, what: str, policy: str) -> Path:
    """``path`` if nothing is there, or something of file type ``allowed`` (``stat.S_IFREG``,
    ``stat.S_IFDIR``) that is not a link; else a `SwarmscoutError` naming ``option``."""
    p = Path(path)
    try:
        st = os.lstat(p)
    except FileNotFoundError:
        return p
    except OSError as err:  # a path too long, a component that is a file, no permission
        raise SwarmscoutError(f"{option}: cannot write `{p}` ({err.strerror})", "give another path") from None
    if stat.S_IFMT(st.st_mode) != allowed:
        raise SwarmscoutError(f"{option}: `{p}` exists and is {_kind(st.st_mode)}{what}",
                              f"swarmscout writes {policy}, and never through a symbolic link: give another path")
    return p


def check_output(path: str | Path, option: str = "output") -> Path:
    """``path`` as a ``Path`` if it may be written; else a `SwarmscoutError` naming ``option``.

    Refused: a symbolic link (never followed), or anything that exists and is not a regular file.
    """
    return _check_existing(path, option, stat.S_IFREG, "", "only new paths or regular files")


def check_output_folder(path: str | Path, option: str = "--out") -> Path:
    """``path`` as a ``Path`` if it may be a results folder: one that does not exist yet, or
    that is a folder itself. A symbolic link (to a folder or not) is refused as for files,
    and so is anything else that is not a folder."""
    return _check_existing(path, option, stat.S_IFDIR, ", not a folder", "results into new folders or folders")


def make_output_folder(path: str | Path, option: str = "--out") -> Path:
    """``path`` checked with [`check_output_folder`][swarmscout.outputs.check_output_folder], then
    made (with its parents) if it is new: where a command writes its figures and tables, each of
    them then checked with [`check_output`][swarmscout.outputs.check_output]."""
    p = check_output_folder(path, option)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        from .errors import environment_error

        raise environment_error(err, f"{option}: cannot create the folder `{p}`", path=p) from None
    return p


def check_readable_file(path: str | Path, what: str) -> Path:
    """``path`` if it is a regular file (read without blocking: a FIFO would hang a reader)."""
    p = Path(path)
    try:
        st = os.stat(p)
    except OSError:
        return p  # the reader reports a missing or unreadable file in its own words
    if not stat.S_ISREG(st.st_mode):
        raise SwarmscoutError(f"{what}: `{p}` is {_kind(st.st_mode)}, not a regular file",
                              "give a path to a regular file")
    return p


def check_outputs(*outputs: tuple[str, str | Path | None]) -> None:
    """Check every ``(option, path)`` with `check_output`, and refuse two options given one path."""
    seen: dict[str, str] = {}
    for option, path in outputs:
        if path is None:
            continue
        p = check_output(path, option)
        key = os.path.normcase(os.path.abspath(p))
        if key in seen:
            raise SwarmscoutError(f"{seen[key]} and {option}: both are `{p}`",
                                  "give each output its own path")
        seen[key] = option
