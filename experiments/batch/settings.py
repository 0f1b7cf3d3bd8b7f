"""Typed safeguard settings from text: the parser behind ``fenceless compare --set``.

A value is parsed by the type annotation of the safeguard config's dataclass field
(:func:`fenceless.safety.registry.settings_fields`), never guessed:

=========================== ===========================================================
annotation                  accepted text
=========================== ===========================================================
``bool``                    ``true`` or ``false``
``int``                     an integer (``3``, ``-1``)
``float``                   a finite number (``0.5``, ``1e-3``, ``10``); not ``nan``, ``inf``
``X | None``                ``none``, or what ``X`` accepts
``tuple[str, ...]``         a JSON list of strings (``["us_0","us_1"]``) or a single name
other ``tuple[...]``        a JSON list whose items match (``[0.0, 0.0]``)
``str`` (choices)           the text as given (the config checks the choices)
a nested config             not settable whole: dotted keys set its fields
=========================== ===========================================================

A key is a field of the safeguard's config, or a dotted path into a nested config (the layers of
a layered safeguard): ``predictive_zones`` takes ``predictive.alpha`` and ``zones.slow_mode``.

A bad value raises :class:`~fenceless.experiments.errors.ScenarioError` naming the setting, the
value and the accepted kind. :func:`check_settings` then builds the config itself, so a value of the
right kind but out of range (a negative time, an unknown mode) is refused up front too.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
import types
import typing
from collections.abc import Mapping, Sequence
from typing import Any

from fenceless.experiments.errors import ScenarioError
from fenceless.safety.base import SafeguardConfig
from fenceless.safety.errors import SafetyError
from fenceless.safety.registry import (
    POLICY_PREFIX,
    build_config,
    safeguard_class,
    settings_fields,
)

_INT = re.compile(r"[+-]?\d+")


def field_types(safeguard: str) -> dict[str, Any]:
    """The resolved type annotation of each settable field of ``safeguard``'s config.

    Raises:
        ScenarioError: unknown safeguard (with the valid choices).
    """
    try:
        cls = safeguard_class(safeguard)
    except SafetyError as exc:
        raise ScenarioError(str(exc)) from None
    hints = typing.get_type_hints(cls.config_class)
    return {name: hints[name] for name in settings_fields(safeguard)}


def _config_fields(config_class: type[SafeguardConfig]) -> dict[str, Any]:
    hints = typing.get_type_hints(config_class)
    return {f.name: hints[f.name] for f in dataclasses.fields(config_class) if f.init}


def _is_config(tp: Any) -> bool:
    return isinstance(tp, type) and issubclass(tp, SafeguardConfig)


def field_type(safeguard: str, key: str, option: str | None = None) -> Any:
    """The type annotation of setting ``key`` of ``safeguard`` (a dotted key reaches into a
    nested config: ``predictive.alpha`` of ``predictive_zones``).

    Raises:
        ScenarioError: unknown safeguard or key (naming the valid settings at that level).
    """
    shown = option or f"--set {safeguard}.{key}"
    types_ = field_types(safeguard)
    where = f"safeguard {safeguard!r}"
    parts = key.split(".")
    for i, part in enumerate(parts):
        if part not in types_:
            raise ScenarioError(
                f"{shown}: unknown setting {part!r} of {where}; valid settings: "
                f"{', '.join(sorted(types_))}"
            )
        tp = types_[part]
        if i == len(parts) - 1:
            return tp
        if not _is_config(tp):
            raise ScenarioError(
                f"{shown}: setting {part!r} of {where} has no sub-settings; expected "
                f"{'.'.join(parts[: i + 1])}=VALUE"
            )
        types_ = _config_fields(tp)
        where = f"{where} layer {'.'.join(parts[: i + 1])!r}"
    raise AssertionError("unreachable")  # pragma: no cover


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
    if _is_config(tp):
        fields = ", ".join(sorted(_config_fields(tp)))
        return f"its settings one by one as dotted keys (LAYER.FIELD=VALUE, FIELD one of {fields})"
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


def parse_value(safeguard: str, key: str, text: str, option: str | None = None) -> Any:
    """Parse the text ``text`` of setting ``key`` of ``safeguard`` by the field's annotation.

    ``option`` is how the setting is shown in messages (default ``--set SAFEGUARD.KEY``).

    Raises:
        ScenarioError: unknown safeguard or key (with the valid ones), or text of the wrong kind
            (naming the setting, the text and the accepted kind).
    """
    shown = option or f"--set {safeguard}.{key}"
    tp = field_type(safeguard, key, shown)
    if _is_config(tp):
        raise ScenarioError(f"{shown}={text}: {key!r} is a layer, expected {kind_of(tp)}")
    try:
        return _from_text(tp, text)
    except _KindError as exc:
        note = f" ({exc})" if str(exc) else ""
        raise ScenarioError(f"{shown}={text}: {text!r} is not {kind_of(tp)}{note}") from None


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
        if _INT.fullmatch(s) and len(s) <= 30:
            return int(s)
        raise _KindError
    if tp is float:
        try:
            v = float(s)
        except ValueError:
            raise _KindError from None
        if not math.isfinite(v):
            raise _KindError("only finite numbers")
        return v
    if tp is str:
        return text
    if typing.get_origin(tp) is tuple:
        args = typing.get_args(tp)
        if s.startswith("["):
            try:
                raw = json.loads(s)
            except (ValueError, RecursionError):  # JSONDecodeError, a 5000-digit number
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
            try:
                v = float(raw)
            except OverflowError:
                raise _KindError("only finite numbers") from None
            if not math.isfinite(v):
                raise _KindError("only finite numbers")
            return v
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
    tp = field_type(safeguard, key)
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
    """Build ``safeguard``'s config from ``settings`` to run its own validation up front
    (dotted keys reach nested configs, as :func:`fenceless.safety.registry.make_safeguard` takes
    them).

    Raises:
        ScenarioError: the config refuses the combination (its message, with the settings).
    """
    cls = safeguard_class(safeguard).config_class
    try:
        build_config(cls, dict(settings), safeguard)
    except (SafetyError, TypeError, ValueError) as exc:
        shown = ", ".join(f"{k}={v!r}" for k, v in sorted(settings.items()))
        raise ScenarioError(f"--set {safeguard}: settings {shown} refused: {exc}") from None


def parse_settings(safeguard: str, items: Sequence[str]) -> dict[str, Any]:
    """``KEY=VALUE`` texts of ``fenceless run --set`` -> typed settings of ``safeguard``,
    checked by building its config (:func:`check_settings`).

    Raises:
        ScenarioError: a malformed item, a key given twice, an unknown key, a value of the wrong
            kind or a combination the config refuses; the message names the setting, the value
            and what was expected.
    """
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ScenarioError(f"--set {item!r}: expected KEY=VALUE")
        if key in out:
            raise ScenarioError(f"--set {key} given twice; expected each setting once")
        out[key] = parse_value(safeguard, key, value, option=f"--set {key}")
    check_settings(safeguard, out)
    return out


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


def split_safeguard_key(text: str) -> tuple[str, str, str]:
    """``SAFEGUARD.KEY`` -> (safeguard, ".", key), as ``str.partition(".")``; a policy's name
    (``policy:package.module:name``, dots in it) ends at the first dot after its last colon."""
    if text.startswith(POLICY_PREFIX) and ":" in text[len(POLICY_PREFIX) :]:
        head, colon, tail = text.rpartition(":")
        name, dot, key = tail.partition(".")
        return head + colon + name, dot, key
    return text.partition(".")


def parse_set_option(item: str) -> tuple[str, str, list[Any]]:
    """``SAFEGUARD.KEY=V1,V2,...`` -> (safeguard, key, parsed values in the order given).

    Raises:
        ScenarioError: malformed item, unknown safeguard or key, a value of the wrong kind, or
            a value given twice.
    """
    lhs, sep, rhs = item.partition("=")
    safeguard, dot, key = split_safeguard_key(lhs.strip())
    if not sep or not dot or not safeguard or not key:
        raise ScenarioError(f"--set {item!r}: expected SAFEGUARD.KEY=V1,V2,...")
    values = [parse_value(safeguard, key, v) for v in split_values(rhs)]
    seen: list[Any] = []
    for v in values:
        if v in seen:
            raise ScenarioError(f"--set {item!r}: value {v!r} given twice")
        seen.append(v)
    return safeguard, key, values
