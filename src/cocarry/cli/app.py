"""The command line's application: ``app``, its root options, and nothing else; each verb
module registers its own verbs on it (``cocarry.cli`` imports them in ``--help`` order)."""

from __future__ import annotations

import typer

from cocarry import __version__

app = typer.Typer(
    name="cocarry",
    help="Human-robot collaborative transport with the Perception-Intention-Action cycle.",
    no_args_is_help=True,
    add_completion=True,  # --install-completion / --show-completion for bash, zsh, fish
    pretty_exceptions_enable=False,
    rich_markup_mode=None,  # plain help: "[default: …]" in a help text stays as written
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"cocarry {__version__}")
        raise typer.Exit()


@app.callback()
def root(
    version: bool = typer.Option(
        False,
        "--version",
        "-V",
        callback=_version,
        is_eager=True,
        help="Print the version and exit.",
    ),
) -> None:
    """Human-robot collaborative transport with the Perception-Intention-Action cycle."""
    from cocarry.files import begin_run

    begin_run()  # each command is a run of its own: it replaces only what it wrote itself
