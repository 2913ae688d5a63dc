"""``cocarry play``: a person takes the human's end of the bar (pygame-ce, extra ``play``)."""

from cocarry.play.person import PlayedPerson, PlayInput
from cocarry.play.script import ScriptError, ScriptEvent, load_script, parse_script

__all__ = ["PlayInput", "PlayedPerson", "ScriptError", "ScriptEvent", "load_script", "parse_script"]
