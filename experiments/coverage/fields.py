"""The fields a coverage map must see into: per safeguard that can run on a cell's layout, the
distance from the J1 axis within which it relies on seeing a person.

* ``zones``: its protective field, ``fields()["protective_radius_m"]`` (envelope + ISO 13855's
  S; a person inside stops the robot).
* ``ssm``: the full-speed separation, envelope + ``required_separation(1.0)`` (S_p at override
  1, ISO/TS 15066): a person closer than this to the robot's axis may be closer than S_p to the
  moving arm while it runs at full speed, so they must be seen there. (ssm measures S to the
  link capsules; measured from J1 the circle is the conservative superset.)
* ``predictive_zones``: its zones layer's protective field (the layer that stops); its
  predictive layer as ``predictive``.
* ``predictive``: no protective field (the method slows, it does not guarantee a stop); its
  monitored distance R_e (envelope + ``monitored_distance_m``: beyond it a worker costs nothing)
  is listed as ``monitored``.

Every radius is read from the safeguard built on the cell's own context (its derived settings),
never restated here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from fenceless.safety.base import Safeguard, SafeguardContext
from fenceless.safety.errors import SafetyError
from fenceless.safety.registry import make_safeguard, safeguard_names
from fenceless.safety.safeguards.predictive import PredictiveSafeguard
from fenceless.safety.safeguards.predictive_zones import PredictiveZonesSafeguard
from fenceless.safety.safeguards.ssm import SsmSafeguard
from fenceless.safety.safeguards.zones import ZonesSafeguard


@dataclass(frozen=True)
class Field:
    """A circle around the J1 axis inside which a safeguard relies on seeing a person.

    Attributes:
        name: ``<safeguard>.<field>`` (``zones.protective``, ``ssm.full_speed_separation``,
            ``predictive_zones.protective``, ``predictive.monitored``).
        safeguard: the safeguard.
        radius_m: from the J1 axis [m].
        protective: a field the safeguard's guarantee rests on (False: ``predictive``'s
            monitored distance, listed for information).
        source: where the radius comes from.
    """

    name: str
    safeguard: str
    radius_m: float
    protective: bool
    source: str

    def as_dict(self) -> dict[str, Any]:
        """Plain JSON-able values."""
        return {
            "name": self.name,
            "safeguard": self.safeguard,
            "radius_m": round(self.radius_m, 6),
            "protective": self.protective,
            "source": self.source,
        }


def safeguard_fields(name: str, sg: Safeguard[Any]) -> list[Field]:
    """The fields of one built safeguard (module docstring)."""
    if isinstance(sg, ZonesSafeguard):
        r = float(sg.fields()["protective_radius_m"])  # type: ignore[arg-type]
        return [Field(f"{name}.protective", name, r, True, "zones fields()['protective_radius_m']")]
    if isinstance(sg, SsmSafeguard):
        envelope = sg.context.envelope_radius_m or 0.0
        r = envelope + sg.required_separation(1.0)
        src = "envelope_radius_m + ssm required_separation(1.0) (S_p at full speed)"
        return [Field(f"{name}.full_speed_separation", name, r, True, src)]
    if isinstance(sg, PredictiveZonesSafeguard):
        zones = safeguard_fields(name, sg.zones)
        return [*zones, *(_monitored(name, sg.predictive))]
    if isinstance(sg, PredictiveSafeguard):
        return _monitored(name, sg)
    return []


def _monitored(name: str, sg: PredictiveSafeguard) -> list[Field]:
    envelope = sg.context.envelope_radius_m or 0.0
    r = envelope + float(sg.config.monitored_distance_m)
    src = "envelope_radius_m + predictive monitored_distance_m (R_e)"
    return [Field(f"{name}.monitored", name, r, False, src)]


def layout_fields(context: SafeguardContext) -> tuple[list[Field], dict[str, str]]:
    """The fields of every registered safeguard that can be built on ``context`` (its default
    settings), and for each one that cannot, why (its one-line SafetyError: e.g. predictive on
    a layout without range sensors)."""
    fields: list[Field] = []
    refused: dict[str, str] = {}
    for name in safeguard_names():
        try:
            sg = make_safeguard(name, context)
        except SafetyError as exc:
            refused[name] = str(exc)
            continue
        fields.extend(safeguard_fields(name, sg))
    return fields, refused
