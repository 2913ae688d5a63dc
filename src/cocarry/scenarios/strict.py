"""Strict checking of scenario YAML: every key known, every value of its kind, each error
one line naming the file, the field path and the line (:mod:`cocarry.scenarios.loader`
uses it)."""

from __future__ import annotations

import dataclasses
import difflib
import enum
import math
import types
import typing
from typing import Any

import yaml
from pydantic import BaseModel

from cocarry.errors import CocarryError, ParameterError
from cocarry.types import IntentionKind
from cocarry.yamlfiles import MERGE_TAG


class ScenarioError(CocarryError, ValueError):
    """A scenario file is unreadable, malformed or describes a world that cannot work."""


def _lines(node: yaml.Node | None, path: tuple[Any, ...] = (), out: dict | None = None) -> dict:
    out = {} if out is None else out
    if node is None:
        return out
    out.setdefault(path, node.start_mark.line + 1)
    if isinstance(node, yaml.MappingNode):
        merged = [v for k, v in node.value if k.tag == MERGE_TAG]
        for value in merged:  # a merge key's mappings: their keys belong to this one
            for part in value.value if isinstance(value, yaml.SequenceNode) else [value]:
                _lines(part, path, out)
        for key, value in node.value:  # the own keys (they win over merged ones)
            if key.tag != MERGE_TAG:
                out[(*path, key.value)] = key.start_mark.line + 1
                _lines(value, (*path, key.value), out)
    elif isinstance(node, yaml.SequenceNode):
        for i, value in enumerate(node.value):
            _lines(value, (*path, i), out)
    return out


def _display(path: tuple[Any, ...]) -> str:
    text = ""
    for part in path:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text or "(top level)"


class _Locator:
    def __init__(self, origin: str, lines: dict) -> None:
        self.origin = origin
        self.lines = lines

    def error(self, path: tuple[Any, ...], message: str) -> ScenarioError:
        line = None
        for k in range(len(path), -1, -1):
            line = self.lines.get(tuple(path[:k]))
            if line is not None:
                break
        where = _display(path) + (f" (line {line})" if line is not None else "")
        return ScenarioError(f"{self.origin}: {where}: {message}")


# --- unknown keys with a suggestion --------------------------------------------------------


def _models_in(annotation: Any) -> list[type[BaseModel]]:
    origin = typing.get_origin(annotation)
    if origin is typing.Annotated:
        return _models_in(typing.get_args(annotation)[0])
    if origin in (typing.Union, types.UnionType):
        return [m for arg in typing.get_args(annotation) for m in _models_in(arg)]
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    return []


def _allows_bool(annotation: Any) -> bool:
    """Whether a field of ``annotation`` may hold a bool."""
    if annotation is bool or annotation is Any:
        return True
    return any(_allows_bool(a) for a in typing.get_args(annotation))


def _check_keys(model: type[BaseModel], data: Any, path: tuple[Any, ...], loc: _Locator) -> None:
    if not isinstance(data, dict):
        return
    fields = model.model_fields
    for key, value in data.items():
        if key not in fields:
            close = difflib.get_close_matches(str(key), list(fields), n=1, cutoff=0.6)
            hint = (
                f"; did you mean {close[0]!r}?"
                if close
                else f"; expected one of: {', '.join(fields)}"
            )
            raise loc.error((*path, key), f"unknown key {key!r}{hint}")
        annotation = fields[key].annotation
        if isinstance(value, bool) and not _allows_bool(annotation):
            # YAML reads yes/no/on/off as booleans, and pydantic would take one as 1 or 0
            raise loc.error((*path, key), f"must not be a yes/no value, got {value!r}")
        if typing.get_origin(annotation) is list:
            (item,) = typing.get_args(annotation)
            if isinstance(value, list):
                for i, element in enumerate(value):
                    _check_model(item, element, (*path, key, i), loc)
        else:
            _check_model(annotation, value, (*path, key), loc)


def _check_model(annotation: Any, value: Any, path: tuple[Any, ...], loc: _Locator) -> None:
    candidates = _models_in(annotation)
    if not candidates or not isinstance(value, dict):
        return
    if len(candidates) > 1:
        tag = value.get("type")
        chosen = [
            m for m in candidates if tag in typing.get_args(m.model_fields["type"].annotation)
        ]
        if not chosen:
            return  # pydantic names the bad tag
        candidates = chosen
    _check_keys(candidates[0], value, path, loc)


def _pydantic_path(raw: Any, loc: tuple[Any, ...]) -> tuple[Any, ...]:
    """The YAML path of a pydantic error location (dropping union tags it adds)."""
    path: list[Any] = []
    node = raw
    for part in loc:
        if (isinstance(node, dict) and part in node) or (
            isinstance(node, list) and isinstance(part, int) and part < len(node)
        ):
            path.append(part)
            node = node[part]
        elif isinstance(node, dict) and node.get("type") == part:
            continue
        else:
            path.append(part)
            node = None
    return tuple(path)


# --- parameter overrides ---------------------------------------------------------------


def _coerce(value: Any, default: Any, where: str) -> Any:
    if isinstance(default, enum.Enum):
        try:
            return type(default)(value)
        except ValueError:
            options = ", ".join(repr(m.value) for m in type(default))
            raise ParameterError(f"{where} must be one of {options}, got {value!r}") from None
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ParameterError(f"{where} must be true or false, got {value!r}")
        return value
    if isinstance(default, int | float):
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ParameterError(f"{where} must be a number, got {value!r}")
        if not math.isfinite(value):
            raise ParameterError(f"{where} must be finite, got {value!r}")
        return type(default)(value) if isinstance(default, float) else value
    if isinstance(default, str):
        if not isinstance(value, str):
            raise ParameterError(f"{where} must be a string, got {value!r}")
        return value
    return value


def _override(obj: Any, changes: dict[str, Any], path: tuple[Any, ...], loc: _Locator) -> Any:
    names = [f.name for f in dataclasses.fields(obj)]
    updates = {}
    for key, value in changes.items():
        if key not in names:
            close = difflib.get_close_matches(str(key), names, n=1, cutoff=0.6)
            hint = (
                f"; did you mean {close[0]!r}?"
                if close
                else f"; expected one of: {', '.join(names)}"
            )
            raise loc.error((*path, key), f"unknown parameter {key!r}{hint}")
        default = getattr(obj, key)
        try:
            if key == "validity_s" and isinstance(value, dict):
                updates[key] = tuple((IntentionKind(k), float(v)) for k, v in value.items())
            elif key == "buttons" and isinstance(value, list):
                updates[key] = tuple(None if v is None else IntentionKind(v) for v in value)
            elif dataclasses.is_dataclass(default):
                if not isinstance(value, dict):
                    raise ParameterError(f"{key} must be a mapping")
                updates[key] = _override(default, value, (*path, key), loc)
            elif isinstance(default, tuple) and isinstance(value, list):
                updates[key] = tuple(value)
            else:
                updates[key] = _coerce(value, default, key)
        except ScenarioError:
            raise
        except (ParameterError, ValueError, TypeError) as err:
            raise loc.error((*path, key), str(err)) from None
    try:
        return dataclasses.replace(obj, **updates)
    except (ParameterError, ValueError, TypeError) as err:
        raise loc.error(path, str(err)) from None
