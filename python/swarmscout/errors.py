"""The exceptions swarmscout raises.

Every error a user can cause derives from [`SwarmscoutError`][swarmscout.errors.SwarmscoutError]; the CLI turns
each into a one-paragraph message on stderr and a non-zero exit, never a traceback.
"""

from __future__ import annotations

import re

#: The most characters of a value an error message echoes (the rest is counted, not shown).
ECHO_LIMIT = 200

_QUOTED = re.compile(r"`([^`]{%d,})`" % (ECHO_LIMIT + 1), re.S)
_SHORTENED = re.compile(r"[^`]{0,%d}\.\.\. \(\d+ characters\)" % ECHO_LIMIT, re.S)


def shorten(text: str, limit: int = ECHO_LIMIT) -> str:
    """``text`` cut to ``limit`` characters, saying how long it was: how a message echoes a
    value it was given."""
    if len(text) <= limit:
        return text
    return f"{text[:limit]}... ({len(text)} characters)"


def _short_quotes(text: str) -> str:
    """Every `quoted` value of a message cut with [`shorten`][swarmscout.errors.shorten], then
    the whole message cut too (a value echoed without quotes)."""
    text = _QUOTED.sub(lambda m: m.group(0) if _SHORTENED.fullmatch(m.group(1)) else f"`{shorten(m.group(1))}`", text)
    return shorten(text, 50 * ECHO_LIMIT)


class SwarmscoutError(Exception):
    """Base class of every error swarmscout raises on purpose. A value the message or hint
    quotes (between backticks) is cut to [`ECHO_LIMIT`][swarmscout.errors.ECHO_LIMIT] characters."""

    def __init__(self, message: str, hint: str | None = None) -> None:
        message = _short_quotes(str(message))
        hint = None if hint is None else _short_quotes(str(hint))
        super().__init__(message)
        self.message = message
        self.hint = hint

    def __str__(self) -> str:  # one paragraph: what was wrong, then what is allowed
        if self.hint:
            return f"{self.message}\n  hint: {self.hint}"
        return self.message


class ScenarioError(SwarmscoutError, ValueError):
    """A scenario (TOML file, ``--set`` override or API argument) or a run request is invalid.

    Raised by the engine's checks with the fields at fault: ``field`` (the one the user most
    likely set; None when not known), ``fields`` (all of them), ``value`` (as shown) and
    ``allowed`` (what is allowed, in words); ``hint`` says what to do.
    """

    def __init__(
        self,
        message: str,
        hint: str | None = None,
        *,
        fields: list[str] | tuple[str, ...] = (),
        value: str | None = None,
        allowed: str | None = None,
    ) -> None:
        super().__init__(message, hint)
        self.fields = tuple(fields)
        self.field = self.fields[0] if self.fields else None
        self.value = None if value is None else shorten(str(value))
        self.allowed = allowed


class ActionError(SwarmscoutError, ValueError):
    """An action given to a learning environment (``swarmscout.env``) is invalid, or the
    environment cannot be stepped now (not reset, or its episode is over)."""


class StateError(SwarmscoutError, ValueError):
    """A saved environment state (what pickling or copying a ``swarmscout.env`` environment
    stores) cannot be restored: it comes from another state format or engine version (the
    message names both), or its bytes are damaged or truncated."""


class EngineError(SwarmscoutError, RuntimeError):
    """The simulation engine refused or failed a request."""


class ResultsError(SwarmscoutError):
    """A results folder cannot be used (for example it holds another sweep)."""


class EnvironmentProblem(SwarmscoutError, OSError):
    """The machine refused an operation (a file system full or read-only, a missing folder,
    no permission, memory exhausted): the user's to fix, named with the path."""


class RequestTooLarge(SwarmscoutError, ValueError):
    """A request would not fit the machine's memory, or would take far longer than the
    stated limit (see [`swarmscout.limits`][swarmscout.limits])."""


class Interrupted(KeyboardInterrupt):
    """Ctrl-C stopped a long call; the message says what finished and was kept. A
    ``KeyboardInterrupt``, so that ``except Exception`` does not swallow it."""

    #: The message of the latest one (the CLI prints it: typer turns any KeyboardInterrupt
    #: into exit status 130 and drops the exception).
    last: str = ""

    def __init__(self, message: str) -> None:
        super().__init__(message)
        Interrupted.last = message


#: What to do about the usual errno values (the strerror says what happened).
_OS_HINTS = {
    "ENOSPC": "free some space on that file system, or write somewhere else",
    "EDQUOT": "free some of your quota, or write somewhere else",
    "EROFS": "the file system is read-only: write somewhere else",
    "EACCES": "you may not write or read there: check its permissions, or use another path",
    "EPERM": "the operation is not permitted there: check its permissions, or use another path",
    "ENOENT": "check the path; a folder it names does not exist (create it first)",
    "ENOTDIR": "a part of the path is a file, not a folder",
    "EISDIR": "the path is a folder; give a file name",
    "EEXIST": "the path exists already; remove it or give another",
    "ENAMETOOLONG": "use a shorter path",
    "EMFILE": "too many open files: raise `ulimit -n` or use fewer workers",
}


def environment_error(err: BaseException, action: str | None = None, path: object = None) -> SwarmscoutError:
    """``err`` (an ``OSError`` or ``MemoryError``) as a user error naming the path,
    what went wrong and what to do. The one place that turns errors of the machine into user
    errors; the CLI calls it for any such error that reaches it (exit status 2). ``action``
    (``"cannot write `x`"``) says what failed; with ``path``, the message names that path
    only (not the temporary file the error was about)."""
    import errno

    if isinstance(err, SwarmscoutError):
        return err
    if isinstance(err, MemoryError):
        return EnvironmentProblem(
            f"out of memory{f' while {action}' if action else ''}",
            "ask for less (fewer runs, drones or frames), or free memory; see docs/limits.md",
        )
    code = errno.errorcode.get(getattr(err, "errno", None) or -1, "")
    what = getattr(err, "strerror", None) or str(err) or type(err).__name__
    paths = [p for p in (getattr(err, "filename", None), getattr(err, "filename2", None)) if p]
    where = "" if path is not None else " -> ".join(f"`{p}`" for p in paths)
    verb = action or "file system operation failed"
    message = f"{verb}{' ' + where if where else ''}: {what}" + (f" ({code})" if code else "")
    return EnvironmentProblem(message, _OS_HINTS.get(code, "check the path and the file system, then retry"))
