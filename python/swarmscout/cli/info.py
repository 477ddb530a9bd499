"""`swarmscout fields`, `swarmscout planners` and `swarmscout version`: what is built in."""

from __future__ import annotations

import typer

from .._version import __version__
from .run import fields_help


def fields(
    markdown: bool = typer.Option(False, "--markdown", help="Print the reference as Markdown (docs/fields.md)."),
) -> None:
    """List every scenario field: TOML key / --set name, default, unit, what it allows and meaning."""
    if markdown:
        from ..scenario import fields_markdown

        print(fields_markdown(), end="")
    else:
        print(fields_help())


def planners() -> None:
    """List the planners built into the engine."""
    from ..engine import planners as engine_planners

    for name in engine_planners():
        print(name)


def version() -> None:
    """Print the swarmscout version."""
    print(__version__)
