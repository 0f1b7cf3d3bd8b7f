"""Errors of the Gymnasium environment (bad arguments to ``gymnasium.make``, a bad action)."""

from __future__ import annotations

from fenceless.safety.errors import FencelessError


class EnvError(FencelessError, ValueError):
    """Bad argument to the environment (its message names it, the value and what was
    expected)."""
