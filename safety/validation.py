"""Small argument checks shared by the safety library (one message style everywhere)."""

from __future__ import annotations

import math

from fenceless.safety.errors import FencelessError, SafetyError


def check_nonneg(name: str, value: float, error: type[FencelessError] = SafetyError) -> float:
    """``value`` as a float if finite and >= 0, else ``error`` naming ``name`` and the value."""
    v = float(value)
    if not (math.isfinite(v) and v >= 0.0):
        raise error(f"{name}={value!r}, expected a finite value >= 0")
    return v


def check_positive(name: str, value: float, error: type[FencelessError] = SafetyError) -> float:
    """``value`` as a float if finite and > 0, else ``error`` naming ``name`` and the value."""
    v = float(value)
    if not (math.isfinite(v) and v > 0.0):
        raise error(f"{name}={value!r}, expected a finite value > 0")
    return v


def check_count(name: str, value: object, error: type[FencelessError] = SafetyError) -> int:
    """``value`` as an int if it is an integer >= 0 (not a bool), else ``error``."""
    if (
        isinstance(value, bool)
        or not isinstance(value, int | float)
        or not math.isfinite(value)
        or int(value) != value
        or value < 0
    ):
        raise error(f"{name}={value!r}, expected an integer >= 0")
    return int(value)


def readonly(array: object) -> object:
    """A read-only view of ``array`` if it is a numpy array (else ``array`` unchanged).

    Frozen dataclasses hold read-only arrays so a config or a state cannot be changed through
    them; a view leaves the caller's array writable.
    """
    import numpy as np

    if isinstance(array, np.ndarray):
        view = array.view()
        view.setflags(write=False)
        return view
    return array


def check_flags(
    obj: object, names: tuple[str, ...], error: type[FencelessError] = SafetyError
) -> None:
    """Each attribute of ``obj`` in ``names`` is a bool (a config's switches), else ``error``."""
    for name in names:
        value = getattr(obj, name)
        if not isinstance(value, bool):
            raise error(f"{name}={value!r}, expected true or false")
