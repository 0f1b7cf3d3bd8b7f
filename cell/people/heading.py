"""Where a person faces: the body's heading turns toward its target at a bounded yaw rate.

A person does not turn on the spot in no time: at a turn of a walk the body reorients over about
a second. The heading therefore moves toward a *target heading* by at most
:data:`MAX_YAW_RATE_DPS` per second, along the shorter way round. The target is

* the heading a track or scenario gives (a CSV track's optional ``heading_deg`` column), when
  given: a person who side-steps or steps back while facing the machine;
* else the direction of the velocity, when the person moves faster than
  :data:`MIN_HEADING_SPEED_MPS` and either the velocity lies within
  :data:`BACKSTEP_CONE_DEG` of the current heading or the person is faster than
  :data:`BACKSTEP_MAX_SPEED_MPS` (a person who walks off at walking speed turns round);
* else the current heading (standing still, or a slow step back or to the side: the person
  keeps facing where they face and steps backward).

Sources and judgement (stated where the numbers are made):

* :data:`MAX_YAW_RATE_DPS` = 180 °/s: about the peak turning (yaw) velocity of healthy adults in
  a 180° walking turn, 175.9 ± 8.3 °/s (Zampieri C. et al., J Neurol Neurosurg Psychiatry
  2010;81(2):171-176, Table 2, lumbar gyroscope, 12 controls), rounded up. A whole 180° turn
  then takes 1.0 s, faster than the 1.79 ± 0.27 s that Salarian A. et al. (IEEE TNSRE
  2010;18(3):303-310) measured for the same turn: the bound is the peak rate held throughout,
  so the simulated turn is quicker than a measured one (conservative for the robot: the body's
  parts sweep faster). Simplification: no yaw acceleration limit (the rate jumps to its bound).
* :data:`BACKSTEP_CONE_DEG` = 120°: a motion more than 120° away from the facing direction is
  a step back (or back and to the side) — engineering judgement: a person keeps facing forward
  when stepping back (Laufer Y., J Gerontol A 2005;60(5):627 studies backward walking as its
  own gait); sideways steps (90°) still turn the body, as in walking round a corner.
* :data:`BACKSTEP_MAX_SPEED_MPS` = 1.0 m/s: faster than this a reversal is a walk away, and the
  person turns round. Comfortable backward walking is about 0.6-0.9 m/s (an unverified figure
  from memory; Hreljac A. et al., J Sports Sci Med 2005;4:446-454 put the backward walk-run
  transition at 1.85 ± 0.09 m/s), so 1.0 m/s is above a comfortable backward walk.
* :data:`MIN_HEADING_SPEED_MPS` = 0.05 m/s: below this the velocity's direction is noise and
  the heading is held (the simulator's value before headings were bounded).

:func:`heading_step` is pure (no simulator): the cell's bodies
(:meth:`fenceless.cell.people.body.WorkerBody.next_heading`) and the report's top view
(:func:`fenceless.experiments.report.topview.headings`) both use it.
"""

from __future__ import annotations

import math

MAX_YAW_RATE_DPS = 180.0
"""Bound of the body's yaw rate [°/s] (Zampieri et al. 2010, Table 2: 175.9 ± 8.3 °/s peak)."""

BACKSTEP_CONE_DEG = 120.0
"""A velocity farther than this from the heading [°] is a step back (judgement, see above)."""

BACKSTEP_MAX_SPEED_MPS = 1.0
"""Above this speed [m/s] a person moving backward turns round instead (judgement)."""

MIN_HEADING_SPEED_MPS = 0.05
"""Below this speed [m/s] the velocity sets no heading."""


def wrap_angle(a: float) -> float:
    """``a`` [rad] in [-π, π)."""
    return (a + math.pi) % math.tau - math.pi


def target_heading(
    heading: float,
    vx: float,
    vy: float,
    facing: float | None = None,
) -> float:
    """The heading [rad] the body turns toward: ``facing`` if given (a track's heading), else
    the velocity's direction unless the person stands or steps back slowly (module docstring),
    else ``heading``."""
    if facing is not None and math.isfinite(facing):
        return facing
    speed = math.hypot(vx, vy)
    if speed <= MIN_HEADING_SPEED_MPS:
        return heading
    along = math.atan2(vy, vx)
    off = abs(wrap_angle(along - heading))
    if off > math.radians(BACKSTEP_CONE_DEG) and speed <= BACKSTEP_MAX_SPEED_MPS:
        return heading
    return along


def heading_step(
    heading: float,
    vx: float,
    vy: float,
    dt: float,
    facing: float | None = None,
    max_yaw_rate_dps: float = MAX_YAW_RATE_DPS,
) -> float:
    """The heading [rad] after a step of ``dt`` [s] at velocity ``(vx, vy)`` [m/s] from
    ``heading`` [rad]: toward :func:`target_heading` by at most ``max_yaw_rate_dps · dt``, the
    shorter way round (a half turn: counter-clockwise)."""
    goal = target_heading(heading, vx, vy, facing)
    delta = wrap_angle(goal - heading)
    limit = math.radians(max_yaw_rate_dps) * dt
    if abs(delta) <= limit:
        return goal
    return wrap_angle(heading + math.copysign(limit, delta))
