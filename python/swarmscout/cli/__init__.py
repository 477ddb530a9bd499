"""The `swarmscout` command line: a thin layer over the public Python functions.

Data goes to stdout, messages and progress bars to stderr. Every error a user can cause is
printed as one paragraph (`error: ...`, then `hint: ...`) with exit status 2, never a traceback.

Each command is a function of its module (cli/run.py, cli/sweep.py, ...); [`COMMANDS`][swarmscout.cli.COMMANDS]
registers them all, here and nowhere else.
"""

from __future__ import annotations

import os
import sys
from typing import Any, Callable, NamedTuple, Optional

import typer

try:  # typer >= 0.20 vendors click
    from typer._click import exceptions as _cx  # type: ignore[import-not-found]
except ImportError:  # pragma: no cover - older typer on plain click
    from click import exceptions as _cx  # type: ignore[no-redef]

from .._version import __version__
from ..console import err_console, plain, safe
from ..errors import Interrupted, SwarmscoutError, environment_error
from . import bench, info, ns3, reproduce, run, study, sweep, viz

app = typer.Typer(
    name="swarmscout",
    help="Simulate drone swarms that search an area for a target and notify a base station "
    "over multi-hop radio links (coverage- and connectivity-based path planning).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)
study_app = typer.Typer(help="Studies beyond the paper.", no_args_is_help=True)

#: The command groups below `swarmscout` (`swarmscout study ...`), by name.
GROUPS: dict[str, typer.Typer] = {"study": study_app}


class Command(NamedTuple):
    """One command: ``swarmscout [GROUP] NAME``, run by ``function``."""

    group: str  # "" for a command of `swarmscout` itself
    name: str
    function: Callable[..., Any]
    settings: dict[str, Any] = {}  # more arguments of typer's command()


#: Every command of the CLI, in the order of `swarmscout --help`.
COMMANDS: tuple[Command, ...] = (
    Command("", "run", run.run, {"epilog": run.fields_epilog()}),
    Command("", "fields", info.fields),
    Command("", "planners", info.planners),
    Command("", "version", info.version),
    Command("", "sweep", sweep.sweep_command),
    Command("", "animate", viz.animate),
    Command("", "plot", viz.plot),
    Command("", "reproduce", reproduce.reproduce_command),
    Command("", "bench", bench.bench),
    Command("", "export", ns3.export),
    Command("", "ns3", ns3.ns3),
    Command("study", "hybrid", study.hybrid),
    Command("study", "readings", study.readings),
    Command("study", "ns3", ns3.study),
)

#: Commands that were renamed: the old name is refused with the new one.
MOVED: dict[str, str] = {"ns3-study": "study ns3"}


def _print_version(value: bool) -> None:
    if value:
        print(__version__)
        raise typer.Exit()


@app.callback()
def _options(
    version: bool = typer.Option(
        False, "--version", help="Print the swarmscout version and exit.", callback=_print_version, is_eager=True
    ),
) -> None:
    pass


def _moved(ctx: typer.Context) -> None:
    """A renamed command: name the new one, with the arguments given."""
    import shlex

    old = ctx.info_name or ""
    new = f"swarmscout {MOVED[old]}"
    raise SwarmscoutError(f"`swarmscout {old}` is now `{new}`", f"run `{shlex.join([*new.split(), *ctx.args])}`")


for _command in COMMANDS:
    (GROUPS[_command.group] if _command.group else app).command(_command.name, **_command.settings)(_command.function)
for _group, _typer in GROUPS.items():
    app.add_typer(_typer, name=_group)
for _old in MOVED:
    app.command(_old, hidden=True, add_help_option=False,
                context_settings={"allow_extra_args": True, "ignore_unknown_options": True})(_moved)


def _print_error(message: str) -> None:
    err_console().print(f"[bold red]error:[/] {safe(message)}", highlight=False, markup=True) if not os.environ.get(
        "NO_COLOR"
    ) else print(f"error: {plain(message)}", file=sys.stderr)


def main(argv: Optional[list[str]] = None) -> int:
    """Entry point of the `swarmscout` command; returns the exit status."""
    try:
        Interrupted.last = ""
        rv = app(args=argv, standalone_mode=False)
        if rv == 130:  # typer's answer to Ctrl-C
            print(f"interrupted{': ' + plain(Interrupted.last) if Interrupted.last else ''}", file=sys.stderr)
        return rv if isinstance(rv, int) else 0
    except SwarmscoutError as err:
        _print_error(str(err))
        return 2
    except typer.Exit as err:
        return err.exit_code
    except _cx.ClickException as err:
        err.show()
        return err.exit_code or 2
    except (typer.Abort, KeyboardInterrupt) as err:
        print(f"interrupted{': ' + plain(err) if str(err) else ''}", file=sys.stderr)
        return 130
    except (OSError, MemoryError) as err:  # the machine's, not a bug: the path and what to do
        _print_error(str(environment_error(err)))
        return 2
    except ValueError as err:
        pydantic = sys.modules.get("pydantic")
        if pydantic is None or not isinstance(err, pydantic.ValidationError):
            return _internal(err)
        # a scenario built from options (bench, studies): name the field
        from ..scenario import explain_validation

        _print_error(str(explain_validation(err, "options")))
        return 2
    except Exception as err:
        return _internal(err)


def _internal(err: Exception) -> int:
    """A bug: short message, traceback only on request."""
    if os.environ.get("SWARMSCOUT_DEBUG"):
        raise err
    _print_error(f"internal error: {type(err).__name__}: {err}" + "\n  hint: rerun with SWARMSCOUT_DEBUG=1 for the traceback, and please report it")
    return 3
