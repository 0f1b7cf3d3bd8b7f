"""The falsifier's hazard log: every distinct failure a search finds, not only the worst.

**A failure** is one moving contact event of a candidate's episode (a contact event of the
summary's ``contact_events`` with ``moving`` true: a robot point faster than 0.01 m/s touched the
worker). One episode may hold several (the worker is hit twice, or by two links), each a failure.

**Distinct** is defined by three descriptors of the failure, and two failures are the same kind
exactly when all three agree:

- ``region``: the floor region the worker came from: the compass sector (8 sectors of 45 deg
  about the robot's base axis; ``E`` is +x, ``N`` is +y) of the worker's body axis
  ``APPROACH_S`` seconds before the contact began (its position at the contact itself is at the
  sweep's rim for almost every contact; a second earlier separates a walk in from the aisle from
  one round the table or a reach over it);
- ``link``: the robot link(s) that touched, ``+``-joined in name order (``link2``,
  ``link2+quill``, ...);
- ``phase``: the quarter of the robot's nominal cycle in which the contact began
  (``q1``..``q4``: ``t_start / cycle`` modulo 1). A simplification: nominal time, not the
  program's progress; a safeguard that slowed the robot shifts the program against the clock,
  so two contacts on the same motion of the program can fall in neighbouring quarters.

At most 8 x (links) x 4 kinds. The archive (:class:`HazardArchive`) is the MAP-Elites grid over
those descriptors (Mouret and Clune 2015, "Illuminating search spaces by mapping elites",
arXiv:1504.04909): a cell per kind holds its elite, the candidate with the lowest objective
among those that produced that kind. :meth:`HazardArchive.add` says what a candidate did to the
archive (``NEW`` kind, ``IMPROVED`` elite, or ``NONE``), which the ``cmame`` method ranks by
(CMA-ME's improvement ranking: Fontaine et al. 2020, "Covariance Matrix Adaptation for the
Rapid Illumination of Behavior Space", GECCO, arXiv:1912.02400).

The grid is categorical (link names), so it is a dict, not ``ribs``' ``GridArchive`` (numeric
bounded measures); ``ribs``' emitters would also replace pycma and its seeded sampling, on which
the search's determinism across workers rests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

APPROACH_S = 1.0
"""The worker's position this long before a contact names the floor region it came from [s]."""

SECTORS = ("E", "NE", "N", "NW", "W", "SW", "S", "SE")
"""Compass sectors of 45 deg about the robot's base axis, ``E`` centred on +x, counter-clockwise."""

PHASES = ("q1", "q2", "q3", "q4")
"""Quarters of the robot's nominal cycle."""

NONE, IMPROVED, NEW = 0, 1, 2
"""What a candidate did to the archive."""


@dataclass(frozen=True)
class Descriptor:
    """The kind of a failure (see the module's docstring)."""

    region: str
    link: str
    phase: str

    def key(self) -> str:
        """``region/link/phase``."""
        return f"{self.region}/{self.link}/{self.phase}"


def sector(x: float, y: float) -> str:
    """The compass sector of the point (x, y) about the origin."""
    az = math.degrees(math.atan2(y, x)) % 360.0
    return SECTORS[int(((az + 22.5) % 360.0) // 45.0)]


def cycle_phase(t_s: float, cycle_s: float) -> str:
    """The quarter of the nominal cycle at time ``t_s``."""
    frac = (t_s / cycle_s) % 1.0
    return PHASES[min(int(frac * 4.0), 3)]


def describe(event: dict[str, Any], t: np.ndarray, xy: np.ndarray, cycle_s: float) -> Descriptor:
    """The descriptor of one moving contact event, with the worker's track rows ``t``, ``xy``."""
    t0 = float(event["t_start"])
    k = int(np.clip(np.searchsorted(t, t0 - APPROACH_S, side="right") - 1, 0, len(t) - 1))
    links = "+".join(sorted(event.get("links", []))) or "unknown"
    return Descriptor(sector(float(xy[k, 0]), float(xy[k, 1])), links, cycle_phase(t0, cycle_s))


@dataclass
class Elite:
    """The best candidate of one kind.

    Attributes:
        descriptor: its kind.
        objective: the search's objective of the candidate [m].
        margin_m: the candidate's margin [m] (0 at a moving contact).
        evaluation: the candidate's 1-based evaluation number.
        event: the contact event that made it this kind.
        summary: the candidate's episode summary (contacts, speeds).
        payload: what the caller keeps with it (the track, the box vector).
        found_at: the evaluation that first filled this kind.
    """

    descriptor: Descriptor
    objective: float
    margin_m: float
    evaluation: int
    event: dict[str, Any]
    summary: dict[str, Any]
    payload: Any = None
    found_at: int = 0


@dataclass
class HazardArchive:
    """A MAP-Elites archive of failures keyed by :class:`Descriptor`."""

    cycle_s: float
    elites: dict[str, Elite] = field(default_factory=dict)

    def add(
        self,
        summary: dict[str, Any],
        objective: float,
        margin_m: float,
        evaluation: int,
        t: np.ndarray,
        xy: np.ndarray,
        payload: Any = None,
    ) -> int:
        """Offer a candidate's episode; returns ``NEW``, ``IMPROVED`` or ``NONE``.

        Every moving contact event is offered as its own failure; the candidate's status is the
        best over its events (a new kind beats an improved elite)."""
        status = NONE
        for ev in summary.get("contact_events", []):
            if not ev.get("moving"):
                continue
            d = describe(ev, t, xy, self.cycle_s)
            old = self.elites.get(d.key())
            if old is not None and old.objective <= objective:
                continue
            found = evaluation if old is None else old.found_at
            self.elites[d.key()] = Elite(
                d, objective, margin_m, evaluation, ev, summary, payload, found
            )
            status = max(status, NEW if old is None else IMPROVED)
        return status

    def ranked(self) -> list[Elite]:
        """The elites, most severe (lowest objective) first, ties by kind."""
        return sorted(self.elites.values(), key=lambda e: (e.objective, e.descriptor.key()))

    def kinds(self) -> dict[str, int]:
        """How many kinds per descriptor value (``region:E`` etc.)."""
        out: dict[str, int] = {}
        for e in self.elites.values():
            for name in ("region", "link", "phase"):
                k = f"{name}:{getattr(e.descriptor, name)}"
                out[k] = out.get(k, 0) + 1
        return dict(sorted(out.items()))
