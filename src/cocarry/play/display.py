"""What ``play`` needs before a game: pygame-ce, and a window someone sees.

Cheap on purpose (no numpy, no episode): the command checks both before anything is
loaded, so that a refusal comes at once.
"""

from __future__ import annotations

import os
import sys
from typing import Any

from cocarry.errors import CocarryError

INSTALL_HINT = "cocarry play needs the play extra: pip install 'cocarry[play]'"


class PlayError(CocarryError):
    """The game cannot start (no pygame-ce, no display)."""


def pygame_ce() -> Any:
    """The pygame-ce module, imported now (the rest of cocarry never needs it)."""
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    try:
        import pygame
    except ImportError:
        raise PlayError(INSTALL_HINT) from None
    if not getattr(pygame, "IS_CE", False):
        raise PlayError(f"{INSTALL_HINT} (the installed pygame is not pygame-ce)")
    return pygame


#: SDL video drivers that draw where nobody sees and read no keys or mouse
UNSEEN_DRIVERS = ("dummy", "offscreen")


def unseen_driver(driver: str) -> str:
    return f"SDL_VIDEODRIVER={driver} shows no window and reads no keys or mouse"


def no_display_message(why: str) -> str:
    """What ``play`` says when it has no window to show: why, and the way to play headless."""
    return (
        f"play needs a display, and has none ({why}); on a desktop, unset SDL_VIDEODRIVER "
        "or set DISPLAY; without one, play a timed list of inputs: "
        "SDL_VIDEODRIVER=dummy cocarry play SCENARIO --script FILE (see docs/play.md)"
    )


def why_no_display(scripted: bool) -> str | None:
    """Why a game cannot be shown, or None. A scripted game needs no window."""
    if scripted:
        return None
    driver = os.environ.get("SDL_VIDEODRIVER", "")
    if driver in UNSEEN_DRIVERS:
        return unseen_driver(driver)  # it would play unseen for ever
    if headless():
        return "neither DISPLAY nor WAYLAND_DISPLAY is set"
    return None


def headless() -> bool:
    """No display to open a window on: on Linux, neither X nor Wayland, and SDL not told
    to use some other video driver (SDL's own fallback draws offscreen, unseen, forever)."""
    if not sys.platform.startswith("linux") or os.environ.get("SDL_VIDEODRIVER"):
        return False
    return not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
