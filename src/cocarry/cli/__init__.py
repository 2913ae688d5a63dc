"""The command line: thin verbs over the library (``cocarry --help``).

Exit codes: 0 on success, 2 on bad input with a one-line message naming the file and the
field, 1 on an internal error.
"""

from __future__ import annotations

import errno
import sys

import typer

from cocarry.cli.app import app
from cocarry.errors import CocarryError

_DISK_FULL = (errno.ENOSPC, errno.EDQUOT)


def _say_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """A warning (a library's, or Python's) as one line of cocarry's: what it says and
    whose it is, never the raw ``file:line: Category`` block with its source line."""
    from pathlib import PurePath

    parts = PurePath(filename).parts
    inside = [i for i, part in enumerate(parts) if part in ("site-packages", "dist-packages")]
    whose = parts[inside[-1] + 1].split(".")[0] if inside and inside[-1] + 1 < len(parts) else ""
    if not whose or whose == "cocarry" or "cocarry" in parts[-3:-1]:
        whose = "cocarry"
    text = " ".join(str(message).split())
    typer.echo(f"cocarry: warning ({whose}, {category.__name__}): {text}", err=True)


def _terminate(signum, frame) -> None:
    raise KeyboardInterrupt  # SIGTERM ends a run like Ctrl-C: finished results stay


def main() -> None:
    import os
    import signal
    import warnings

    warnings.showwarning = _say_warning
    signal.signal(signal.SIGTERM, _terminate)
    # Ctrl-C (SIGINT) stops every command, even one started where SIGINT is ignored (a
    # background job of a script): the live bridge then brakes and stops, a run keeps
    # what it finished
    signal.signal(signal.SIGINT, signal.default_int_handler)
    os.environ["COCARRY_NO_BLAS_PROBE"] = "1"  # cocarry.jit.skip_blas_probe, without numpy
    os.environ["COCARRY_SAY_COMPILE"] = str(os.getpid())  # this process says a first compile
    try:
        app()
    except CocarryError as err:  # bad input that slipped past a verb's own handling
        typer.echo(f"cocarry: {err}", err=True)
        sys.exit(2)
    except KeyboardInterrupt:
        typer.echo("cocarry: interrupted", err=True)
        sys.exit(130)
    except OSError as err:
        if err.errno not in _DISK_FULL:
            typer.echo(f"cocarry: internal error: {type(err).__name__}: {err}", err=True)
            sys.exit(1)
        where = f" writing {err.filename}" if err.filename else ""
        typer.echo(
            f"cocarry: the disk is full ({err.strerror}{where}): free some space and run "
            "again; every file written before is kept whole",
            err=True,
        )
        sys.exit(1)
    except Exception as err:
        typer.echo(f"cocarry: internal error: {type(err).__name__}: {err}", err=True)
        sys.exit(1)
    finally:
        import gc

        # the command is done: spare the exit a collection over the 100 000-odd objects
        # numba and LLVM keep (0.4 s of every command that ran an episode, measured)
        gc.freeze()


# the verbs, each module registering its own on ``app`` (:mod:`cocarry.cli.app`)
from cocarry.cli import episodes, batch, live  # noqa: E402, F401, I001 (the verbs in --help order)
