"""The safeguards a user can choose by name: one registry, filled in one place.

A safeguard is a :class:`~fenceless.safety.base.Safeguard` subclass decorated with
:func:`register_safeguard`. The built-in ones live in :mod:`fenceless.safety.safeguards`, one module
each; every module of that package is imported here, so adding a file there is all it takes to
add a safeguard (the CLI's choices, the bench and the batch runner read ``SAFEGUARDS``).
Installed packages can add safeguards too, through the entry-point group
``fenceless.safeguards`` (each entry point names a module or a class to import).

A name ``policy:package.module:name`` is not registered: :func:`safeguard_class` resolves it
to a safeguard wrapping that callable (:mod:`fenceless.safety.policy.safeguard`), so any policy
can be run and compared without a class of its own.

:func:`make_safeguard` builds a safeguard's frozen config from keyword settings and the safeguard
from it.
"""

from __future__ import annotations

import dataclasses
import importlib
import pkgutil
import typing
from collections.abc import Mapping
from importlib import metadata
from typing import Any

from fenceless.safety.base import Safeguard, SafeguardConfig, SafeguardContext
from fenceless.safety.errors import SafetyError
from fenceless.safety.policy.safeguard import POLICY_PREFIX, policy_safeguard_class

SAFEGUARDS: dict[str, type[Safeguard[Any]]] = {}
"""Every registered safeguard class by name (policies are resolved, not registered)."""

ENTRY_POINT_GROUP = "fenceless.safeguards"


def register_safeguard(cls: type[Safeguard[Any]]) -> type[Safeguard[Any]]:
    """Add a safeguard class to ``SAFEGUARDS`` under ``cls.name`` (usable as a decorator).

    Raises:
        SafetyError: the name is already taken by another class, or is the base name.
    """
    name = cls.name
    if name == Safeguard.name or not name or name.startswith(POLICY_PREFIX):
        raise SafetyError(f"safeguard class {cls.__name__} has no name of its own ({name!r})")
    existing = SAFEGUARDS.get(name)
    if existing is not None and existing is not cls:
        raise SafetyError(f"safeguard name {name!r} is already registered to {existing.__name__}")
    SAFEGUARDS[name] = cls
    return cls


def unregister_safeguard(name: str) -> None:
    """Remove ``name`` from ``SAFEGUARDS`` (tests that register a toy safeguard clean up)."""
    SAFEGUARDS.pop(name, None)


def safeguard_names() -> list[str]:
    """The registered names, sorted."""
    return sorted(SAFEGUARDS)


def settings_fields(name: str) -> dict[str, dataclasses.Field[Any]]:
    """The settable fields of safeguard ``name``'s config class, by field name."""
    cls = safeguard_class(name)
    return {f.name: f for f in dataclasses.fields(cls.config_class) if f.init}


def safeguard_class(name: str) -> type[Safeguard[Any]]:
    """The safeguard class called ``name``: a registered one, or the wrapper of the policy
    ``policy:package.module:name`` (its module imported on first use).

    Raises:
        SafetyError: an unknown name (listing the valid choices), or a policy that cannot be
            imported (naming the spec and why).
    """
    cls = SAFEGUARDS.get(name)
    if cls is not None:
        return cls
    if isinstance(name, str) and name.startswith(POLICY_PREFIX):
        return policy_safeguard_class(name)
    raise SafetyError(
        f"unknown safeguard {name!r}; valid choices: {', '.join(safeguard_names())} "
        f"or {POLICY_PREFIX}package.module:name"
    )


def make_safeguard(name: str, context: SafeguardContext, **settings: object) -> Safeguard[Any]:
    """Build the safeguard called ``name`` with its config made from ``settings``.

    Args:
        name: one of ``SAFEGUARDS`` or a policy spec (:func:`safeguard_class`).
        context: the sensor layout, stopping behaviour, background references, envelope.
        settings: fields of the safeguard's config class (SI units, as named there). A field
            that is itself a config (a layered safeguard's layers) takes a mapping, or dotted
            keys: ``{"predictive.alpha": 10}``.

    Raises:
        SafetyError: unknown safeguard name, unknown setting, a required setting missing (the
            message lists the valid choices), or an invalid value (the config's validation).
    """
    cls = safeguard_class(name)
    return cls(build_config(cls.config_class, settings, name), context)


def build_config(
    config_class: type[SafeguardConfig], settings: Mapping[str, object], where: str
) -> SafeguardConfig:
    """``config_class`` from keyword ``settings`` (nested configs from mappings or dotted keys).

    Raises:
        SafetyError: an unknown or missing setting, or an invalid value.
    """
    fields = {f.name: f for f in dataclasses.fields(config_class) if f.init}
    hints = typing.get_type_hints(config_class)
    flat: dict[str, object] = {}
    nested: dict[str, dict[str, object]] = {}
    for key, value in settings.items():
        head, dot, rest = key.partition(".")
        if dot:
            nested.setdefault(head, {})[rest] = value
        else:
            flat[key] = value
    unknown = sorted((set(flat) | set(nested)) - set(fields))
    if unknown:
        raise SafetyError(
            f"safeguard {where!r}: unknown setting(s) {unknown}; valid settings: {sorted(fields)}"
        )
    for head in dict.fromkeys([*flat, *nested]):  # a layer given both ways: once
        sub_class = hints.get(head)
        is_config = isinstance(sub_class, type) and issubclass(sub_class, SafeguardConfig)
        if head in nested and not is_config:
            raise SafetyError(
                f"safeguard {where!r}: setting {head!r} has no sub-settings "
                f"({sorted(nested[head])} given)"
            )
        if is_config and (head in nested or isinstance(flat.get(head), Mapping)):
            sub = dict(flat.get(head, {}))  # type: ignore[call-overload]
            sub.update(nested.get(head, {}))
            flat[head] = build_config(sub_class, sub, f"{where}.{head}")  # type: ignore[arg-type]
    missing = sorted(
        n
        for n, f in fields.items()
        if n not in flat
        and f.default is dataclasses.MISSING
        and f.default_factory is dataclasses.MISSING
    )
    if missing:
        raise SafetyError(f"safeguard {where!r}: required setting(s) {missing} not given")
    try:
        return config_class(**flat)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        if isinstance(exc, SafetyError):
            raise SafetyError(f"safeguard {where!r}: {exc}") from None
        raise SafetyError(f"safeguard {where!r}: settings {flat}: {exc}") from None


def _load_builtin() -> None:
    import fenceless.safety.safeguards as package

    for info in sorted(pkgutil.iter_modules(package.__path__), key=lambda m: m.name):
        importlib.import_module(f"{package.__name__}.{info.name}")


def _load_plugins() -> None:
    for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
        obj = ep.load()
        if isinstance(obj, type) and issubclass(obj, Safeguard):
            register_safeguard(obj)


_load_builtin()
_load_plugins()
