"""Typed safeguard settings from text: the parser behind ``fenceless compare --set``.

A value is parsed by the type annotation of the safeguard config's dataclass field
(:func:`safety.registry.settings_fields`), never guessed:

=========================== ===========================================================
annotation                  accepted text
=========================== ===========================================================
``bool``                    ``true`` or ``false``
``int``                     an integer (``3``, ``-1``)
``float``                   a number (``0.5``, ``1e-3``, ``10``); not ``nan``
``X | None``                ``none``, or what ``X`` accepts
``tuple[str, ...]``         a JSON list of strings (``["us_0","us_1"]``) or a single name
other ``tuple[...]``        a JSON list whose items match (``[0.0, 0.0]``)
``str`` (choices)           the text as given (the config checks the choices)
=========================== ===========================================================

A bad value raises :class:`~experiments.errors.ScenarioError` naming the setting, the value and
the accepted kind. :func:`check_settings` then builds the config itself, so a value of the right
kind but out of range (a negative time, an unknown mode) is refused up front too.
"""

from __future__ import annotations

import json
import math
import re
import types
import typing
from collections.abc import Mapping
from typing import Any

from experiments.errors import ScenarioError
from safety.errors import SafetyError
from safety.registry import SAFEGUARDS, safeguard_names, settings_fields

_INT = re.compile(r"[+-]?\d+")


def field_types(safeguard: str) -> dict[str, Any]:
    """The resolved type annotation of each settable field of ``safeguard``'s config.

    Raises:
        ScenarioError: unknown safeguard (with the valid choices).
    """
    if safeguard not in SAFEGUARDS:
        raise ScenarioError(
            f"unknown safeguard {safeguard!r}; valid choices: {', '.join(safeguard_names())}"
        )
    hints = typing.get_type_hints(SAFEGUARDS[safeguard].config_class)
    return {name: hints[name] for name in settings_fields(safeguard)}


def kind_of(tp: Any) -> str:
    """What the text of a value of type ``tp`` must look like, in words (for error messages)."""
    args = typing.get_args(tp)
    if _is_optional(tp):
        inner = [a for a in args if a is not type(None)]
        return f"{kind_of(inner[0])} or none"
    if tp is bool:
        return "true or false"
    if tp is int:
        return "an integer"
    if tp is float:
        return "a number"
    if tp is str:
        return "a string"
    if typing.get_origin(tp) is tuple:
        if len(args) == 2 and args[1] is Ellipsis and args[0] is str:
            return 'a JSON list of names (e.g. ["a","b"]) or a single name'
        return f"a JSON list ({_describe(tp)})"
    return f"a value of type {tp}"


def _describe(tp: Any) -> str:
    args = typing.get_args(tp)
    if typing.get_origin(tp) is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return f"[{_describe(args[0])}, ...]"
        return "[" + ", ".join(_describe(a) for a in args) + "]"
    return {bool: "bool", int: "int", float: "number", str: "string"}.get(tp, str(tp))


def _is_optional(tp: Any) -> bool:
    origin = typing.get_origin(tp)
    return origin in (typing.Union, types.UnionType) and type(None) in typing.get_args(tp)


def parse_value(safeguard: str, key: str, text: str) -> Any:
    """Parse the text ``text`` of setting ``key`` of ``safeguard`` by the field's annotation.

    Raises:
        ScenarioError: unknown safeguard or key (with the valid ones), or text of the wrong kind
            (naming the setting, the text and the accepted kind).
    """
    types_ = field_types(safeguard)
    if key not in types_:
        raise ScenarioError(
            f"--set {safeguard}.{key}: unknown setting {key!r} of safeguard {safeguard!r}; "
            f"valid settings: {', '.join(sorted(types_))}"
        )
    tp = types_[key]
    try:
        return _from_text(tp, text)
    except _KindError:
        raise ScenarioError(
            f"--set {safeguard}.{key}={text}: {text!r} is not {kind_of(tp)}"
        ) from None


class _KindError(Exception):
    """Internal: the text or JSON value does not match the annotation."""


def _from_text(tp: Any, text: str) -> Any:
    s = text.strip()
    if _is_optional(tp):
        if s.lower() == "none":
            return None
        inner = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(inner) != 1:
            raise _KindError
        return _from_text(inner[0], s)
    if tp is bool:
        if s.lower() in ("true", "false"):
            return s.lower() == "true"
        raise _KindError
    if tp is int:
        if _INT.fullmatch(s):
            return int(s)
        raise _KindError
    if tp is float:
        try:
            v = float(s)
        except ValueError:
            raise _KindError from None
        if math.isnan(v):
            raise _KindError
        return v
    if tp is str:
        return text
    if typing.get_origin(tp) is tuple:
        args = typing.get_args(tp)
        if s.startswith("["):
            try:
                raw = json.loads(s)
            except json.JSONDecodeError:
                raise _KindError from None
            return _from_json(tp, raw)
        if len(args) == 2 and args[1] is Ellipsis and args[0] is str and s and "," not in s:
            return (s,)
        raise _KindError
    raise _KindError


def _from_json(tp: Any, raw: Any) -> Any:
    """A JSON value checked (and converted: lists to tuples, ints to floats) against ``tp``."""
    if _is_optional(tp):
        if raw is None:
            return None
        inner = [a for a in typing.get_args(tp) if a is not type(None)]
        return _from_json(inner[0], raw)
    if tp is bool:
        if isinstance(raw, bool):
            return raw
        raise _KindError
    if tp is int:
        if isinstance(raw, int) and not isinstance(raw, bool):
            return raw
        raise _KindError
    if tp is float:
        if isinstance(raw, int | float) and not isinstance(raw, bool):
            return float(raw)
        raise _KindError
    if tp is str:
        if isinstance(raw, str):
            return raw
        raise _KindError
    if typing.get_origin(tp) is tuple:
        if not isinstance(raw, list):
            raise _KindError
        args = typing.get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_from_json(args[0], x) for x in raw)
        if len(raw) != len(args):
            raise _KindError
        return tuple(_from_json(a, x) for a, x in zip(args, raw, strict=True))
    raise _KindError


def check_value(safeguard: str, key: str, value: Any) -> Any:
    """A Python value (API sweeps) checked against the field's annotation; text is parsed.

    Raises:
        ScenarioError: as :func:`parse_value`.
    """
    if isinstance(value, str):
        return parse_value(safeguard, key, value)
    types_ = field_types(safeguard)
    if key not in types_:
        parse_value(safeguard, key, "")  # raises the unknown-key error
    tp = types_[key]
    try:
        return _from_json(tp, _jsonable(value))
    except _KindError:
        raise ScenarioError(
            f"setting {safeguard}.{key} = {value!r}: expected {kind_of(tp)}"
        ) from None


def _jsonable(value: Any) -> Any:
    if isinstance(value, tuple | list):
        return [_jsonable(v) for v in value]
    return value


def check_settings(safeguard: str, settings: Mapping[str, Any]) -> None:
    """Build ``safeguard``'s config from ``settings`` to run its own validation up front.

    Raises:
        ScenarioError: the config refuses the combination (its message, with the settings).
    """
    cls = SAFEGUARDS[safeguard].config_class
    try:
        cls(**dict(settings))
    except (SafetyError, TypeError, ValueError) as exc:
        shown = ", ".join(f"{k}={v!r}" for k, v in sorted(settings.items()))
        raise ScenarioError(f"--set {safeguard}: settings {shown} refused: {exc}") from None


def split_values(text: str) -> list[str]:
    """Split ``V1,V2,...`` at the commas outside brackets and quotes (JSON lists stay whole).

    Raises:
        ScenarioError: unbalanced brackets or quotes, or an empty value.
    """
    parts: list[str] = []
    depth = 0
    quoted = False
    start = 0
    for i, ch in enumerate(text):
        if ch == '"':
            quoted = not quoted
        elif not quoted and ch == "[":
            depth += 1
        elif not quoted and ch == "]":
            depth -= 1
            if depth < 0:
                break
        elif not quoted and depth == 0 and ch == ",":
            parts.append(text[start:i])
            start = i + 1
    if depth != 0 or quoted:
        raise ScenarioError(f"--set value list {text!r}: unbalanced brackets or quotes")
    parts.append(text[start:])
    if any(not p.strip() for p in parts):
        raise ScenarioError(f"--set value list {text!r}: empty value; expected V1,V2,...")
    return parts


def parse_set_option(item: str) -> tuple[str, str, list[Any]]:
    """``SAFEGUARD.KEY=V1,V2,...`` -> (safeguard, key, parsed values in the order given).

    Raises:
        ScenarioError: malformed item, unknown safeguard or key, a value of the wrong kind, or
            a value given twice.
    """
    lhs, sep, rhs = item.partition("=")
    safeguard, dot, key = lhs.strip().partition(".")
    if not sep or not dot or not safeguard or not key:
        raise ScenarioError(f"--set {item!r}: expected SAFEGUARD.KEY=V1,V2,...")
    values = [parse_value(safeguard, key, v) for v in split_values(rhs)]
    seen: list[Any] = []
    for v in values:
        if v in seen:
            raise ScenarioError(f"--set {item!r}: value {v!r} given twice")
        seen.append(v)
    return safeguard, key, values
