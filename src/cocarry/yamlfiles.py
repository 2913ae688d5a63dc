"""Reading the small YAML files a user hands in (maps, topic mappings, live configurations):
bounded, safe, strict, and every error one line naming the file.

- Only regular files are read (a FIFO or a device would hang or never end), up to a size
  bound, and only as UTF-8 text.
- Safe loading only, and no anchors or aliases (a few lines of them can expand into
  gigabytes).
- A key given twice is an error (PyYAML would keep the last one silently). Merge keys
  (``<<: {...}``) work as YAML says: the mapping's own keys win over merged ones.
- Numbers written ``6e1`` or ``1E-3`` are numbers (YAML 1.1 asks for a dot; people don't).
- A syntax error is one line: the file, the line and column, and the problem.
- Angles are radians: one beyond a full turn is refused with the radians it would be in
  degrees (:func:`beyond_a_turn`).
"""

from __future__ import annotations

import re
import stat
from pathlib import Path
from typing import Any

import yaml

from cocarry.errors import InvalidInputError

MAX_BYTES = 1_000_000  # these files are a page of YAML; this is generous


class StrictLoader(yaml.SafeLoader):
    """Safe loading, with duplicate keys and aliases refused (see the module doc)."""


MERGE_TAG = "tag:yaml.org,2002:merge"


def _mapping(loader: StrictLoader, node: yaml.MappingNode, deep: bool = False) -> dict:
    seen: dict[Any, yaml.Node] = {}
    for key_node, _ in node.value:
        if key_node.tag == MERGE_TAG:
            continue  # merged keys may be overridden; the mapping's own may not repeat
        key = loader.construct_object(key_node, deep=deep)
        try:
            hash(key)
        except TypeError:
            raise yaml.constructor.ConstructorError(
                None, None, "a key must be a plain value", key_node.start_mark
            ) from None
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"the key {key!r} is given twice", key_node.start_mark
            )
        seen[key] = key_node
    loader.flatten_mapping(node)  # the merge keys' mappings, before the own keys
    return loader.construct_mapping(node, deep=deep)


StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping)
StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def _compose_node(self, parent, index):
    if self.check_event(yaml.AliasEvent):
        event = self.peek_event()
        raise yaml.composer.ComposerError(
            None, None, "anchors and aliases are not allowed", event.start_mark
        )
    event = self.peek_event()
    if getattr(event, "anchor", None) is not None:
        raise yaml.composer.ComposerError(
            None, None, "anchors and aliases are not allowed", event.start_mark
        )
    return yaml.composer.Composer.compose_node(self, parent, index)


StrictLoader.compose_node = _compose_node  # type: ignore[method-assign]


def one_line(err: yaml.YAMLError) -> str:
    """A YAML error as one line: where (line and column, 1-based) and what."""
    mark = getattr(err, "problem_mark", None) or getattr(err, "context_mark", None)
    problem = getattr(err, "problem", None) or str(err).splitlines()[0]
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
    return f"{where}{problem}"


def read_text(path: Path, what: str, max_bytes: int = MAX_BYTES) -> str:
    """The text of the regular file ``path`` (``what`` it is, for messages), bounded."""
    path = Path(path)
    try:
        st = path.stat()
    except FileNotFoundError:
        raise InvalidInputError(f"{path}: cannot read the {what}: no such file") from None
    except OSError as err:
        raise InvalidInputError(f"{path}: cannot read the {what}: {err.strerror}") from None
    if not stat.S_ISREG(st.st_mode):
        kind = "a folder" if stat.S_ISDIR(st.st_mode) else "not a regular file"
        raise InvalidInputError(f"{path}: {kind}, not a {what}")
    if st.st_size > max_bytes:
        raise InvalidInputError(
            f"{path}: {st.st_size:,} bytes is too large for a {what} (at most {max_bytes:,})"
        )
    try:
        with path.open("rb") as f:
            data = f.read(max_bytes + 1)
    except OSError as err:
        raise InvalidInputError(f"{path}: cannot read the {what}: {err.strerror}") from None
    if len(data) > max_bytes:
        raise InvalidInputError(f"{path}: too large for a {what} (at most {max_bytes:,} bytes)")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise InvalidInputError(f"{path}: not a text file (cannot decode as UTF-8)") from None


def load(path: Path, what: str, error: type[Exception] = InvalidInputError) -> Any:
    """``path`` read (:func:`read_text`) and parsed strictly; errors of type ``error``."""
    try:
        text = read_text(path, what)
    except InvalidInputError as err:
        raise error(str(err)) from None
    return loads(text, path, what, error)


def loads(text: str, origin: object, what: str, error: type[Exception] = InvalidInputError) -> Any:
    """``text`` parsed strictly; ``origin`` names it in messages."""
    try:
        return yaml.load(text, Loader=StrictLoader)
    except yaml.YAMLError as err:
        raise error(f"{origin}: not valid YAML for a {what}: {one_line(err)}") from None
    except RecursionError:
        raise error(f"{origin}: nested too deeply to be a {what}") from None


def beyond_a_turn(what: str, value: float, kind: str = "angles") -> str | None:
    """Why an angle ``value`` (rad) named ``what`` looks like degrees: more than a full turn,
    with the radians it would be as degrees; None for an angle within a turn. ``kind``:
    what such angles are called in the message."""
    import math

    if abs(value) <= math.tau + 1e-9:
        return None
    as_radians = f" ({value:g}° would be {math.radians(value):.4f})" if abs(value) < 1e6 else ""
    return f"{what} {value:g} is more than a full turn: {kind} are in radians{as_radians}"
