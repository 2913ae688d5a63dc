"""The command line: thin verbs over the library (``cocarry --help``)."""

from __future__ import annotations

import typer

from cocarry import __version__

app = typer.Typer(
    name="cocarry",
    help="Human-robot collaborative transport with the Perception-Intention-Action cycle.",
    no_args_is_help=True,
    add_completion=False,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"cocarry {__version__}")
        raise typer.Exit()


@app.callback()
def root(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print the version and exit."
    ),
) -> None:
    """Human-robot collaborative transport with the Perception-Intention-Action cycle."""


def main() -> None:
    app()
