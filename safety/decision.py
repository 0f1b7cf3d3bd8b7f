"""A safeguard's output for one safety cycle: the override, why, and diagnostics.

Every safeguard returns the same type. ``reason`` is a short machine-readable word; a reason that
stops the robot because something could not be trusted is ``"fault:<kind>"`` (one vocabulary for
every safeguard: ``fault:missing``, ``fault:stale``, ``fault:nan``, ``fault:wrong_shape``,
``fault:inconsistent``, ``fault:invalid_robot_state``, ...). Diagnostics go in ``info``: plain
numbers, strings, booleans or None (JSON-able), aggregated generically by the episode recorder.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

FAULT_PREFIX = "fault:"

InfoValue = float | int | str | bool | None


def fault_reason(kind: str) -> str:
    """The decision reason of a fault of ``kind``: ``"fault:<kind>"``."""
    return f"{FAULT_PREFIX}{kind}"


@dataclass(frozen=True)
class Decision:
    """A safeguard's output for one safety cycle.

    Attributes:
        override: speed override s in [0, 1] (a NaN gives 0: fail safe; clipped to [0, 1]).
        reason: short machine-readable reason (``"clear"``, ``"protective_field"``,
            ``"fault:stale"``, ...).
        info: diagnostics of the safeguard (read-only mapping of JSON-able scalars), e.g.
            ``distance_m``, ``margin_m``, ``cost``, ``time_to_impact_s``, ``zone``.
    """

    override: float
    reason: str
    info: Mapping[str, InfoValue] = field(default_factory=dict)

    def __post_init__(self) -> None:
        s = float(self.override)
        if not math.isfinite(s):
            # Fail safe: a NaN override can only mean something went wrong upstream.
            s = 0.0
        object.__setattr__(self, "override", min(1.0, max(0.0, s)))
        object.__setattr__(self, "info", MappingProxyType(dict(self.info)))

    @property
    def is_fault(self) -> bool:
        """Whether the reason is a fault (``fault:<kind>``)."""
        return self.reason.startswith(FAULT_PREFIX)
