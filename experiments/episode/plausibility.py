"""What a scenario's people may not do: start inside each other, or reach for what no arm can.

Both would run without complaint and mean nothing: two bodies that overlap are one obstacle to
the sensors and two to the ground truth, and a hand sent 5 m away (or below the floor) stops at
arm's length pointing at it, so the scenario is not the one its author wrote. Checked when an
episode's workers are built (:func:`fenceless.experiments.episode.config.episode_workers`), on
the scenario file's workers and reaches; a replayed CSV track and the reaches it carries are
the falsifier's to search and are not refused here.

* **Overlap at the start:** two present workers whose body axes start closer than twice the
  worker's hanging-arms radius (the largest horizontal distance of a body point from its axis,
  :attr:`fenceless.cell.people.geometry.WorkerGeometry.hanging_radius_m`: 0.231 m for
  ``urdf/worker/worker.urdf``, so 0.462 m). Conservative: two people facing the same way
  shoulder to shoulder may stand a little closer without touching; such a scenario is refused.
* **A reach beyond the arm:** a target below the floor (z < 0), or one that stays farther than
  the arm's length (shoulder centre to fingertip, 0.77 m) from every point the shoulder can be
  during the reach (from ``start_s`` to ``end_s``, every 20 ms: the shoulder circles the body
  axis at its offset, 0.187 m, at its height, 1.43 m, whatever the heading).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import numpy as np

from fenceless.cell.people.arm import worker_arm
from fenceless.cell.people.geometry import WorkerGeometry
from fenceless.cell.people.motion import WorkerMotion
from fenceless.experiments.errors import ScenarioError
from fenceless.experiments.scenarios.scenario import ReachSpec, Scenario

SAMPLE_DT_S = 0.02
"""Time step at which a reach's shoulder positions are sampled [s] (the trace step)."""


def check_people(sc: Scenario, motions: Sequence[WorkerMotion | None]) -> None:
    """Refuse overlapping starts and unreachable reach targets (see the module docstring).

    Args:
        sc: the scenario (its workers' specs: models and reaches).
        motions: per scenario worker, its built motion, or None where it is not checked (a
            replayed CSV track).

    Raises:
        ScenarioError: one line naming the scenario, the worker or reach, the value and what
            was expected.
    """
    where = f"scenario {sc.name!r} ({sc.source})"
    present = [
        (k, m)
        for k, (spec, m) in enumerate(zip(sc.workers, motions, strict=True))
        if m is not None and spec.model != "absent"
    ]
    _check_overlap(where, present)
    for k, m in present:
        for i, reach in enumerate(sc.workers[k].reaches):
            key = f"workers[{k}].reaches[{i}]" if len(sc.workers) > 1 else f"worker.reaches[{i}]"
            _check_reach(where, key, reach, m)


@functools.cache
def _body_radius_m() -> float:
    return WorkerGeometry().hanging_radius_m


def _check_overlap(where: str, present: list[tuple[int, WorkerMotion]]) -> None:
    radius = _body_radius_m()
    starts = [(k, np.asarray(m.state(0.0)[0], dtype=float)) for k, m in present]
    for a in range(len(starts)):
        for b in range(a + 1, len(starts)):
            (ka, pa), (kb, pb) = starts[a], starts[b]
            gap = float(np.hypot(*(pa - pb)))
            if gap < 2.0 * radius:
                raise ScenarioError(
                    f"{where}: workers[{ka}] and workers[{kb}] start {gap:.3f} m apart at "
                    f"({pa[0]:g}, {pa[1]:g}) and ({pb[0]:g}, {pb[1]:g}), expected at least "
                    f"{2.0 * radius:.3f} m (twice the body's radius {radius:.3f} m: the bodies "
                    "would overlap)"
                )


def _check_reach(where: str, key: str, reach: ReachSpec, motion: WorkerMotion) -> None:
    target = np.asarray(reach.target, dtype=float)
    if target[2] < 0.0:
        raise ScenarioError(
            f"{where}: {key}.target = {list(reach.target)}, expected z >= 0 (the floor is at z = 0)"
        )
    arm = worker_arm(reach.side)
    shoulder = np.asarray(arm.position_shoulder_in_body, dtype=float)
    offset_m = float(np.hypot(shoulder[0], shoulder[1]))
    end = reach.end_s  # checked whole, even past the episode's end: the file is wrong
    n = max(1, math.ceil((end - reach.start_s) / SAMPLE_DT_S))
    nearest = math.inf
    for t in np.linspace(reach.start_s, end, n + 1):
        body = np.asarray(motion.state(float(t))[0], dtype=float)
        horizontal = max(0.0, float(np.hypot(*(target[:2] - body))) - offset_m)
        nearest = min(nearest, math.hypot(horizontal, float(target[2] - shoulder[2])))
    if nearest > arm.reach_m:
        raise ScenarioError(
            f"{where}: {key}.target = {list(reach.target)}, expected a point within the arm's "
            f"length ({arm.reach_m:.2f} m from the shoulder) while it reaches "
            f"({reach.start_s:g}-{end:g} s); it stays at least {nearest:.2f} m from the shoulder"
        )
