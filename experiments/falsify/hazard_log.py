"""Write the falsifier's hazard log: ``DIR/hazards.json`` and ``DIR/hazards/``.

One record per kind of failure the search found (the archive of
:mod:`~fenceless.experiments.falsify.hazards`, most severe first): its kind (``region``,
``link``, ``phase``), its elite's margin, objective and moving contacts, the contact event that
made it that kind (times, the worker's body links touched, the robot point's speed), the
evaluation that found the kind and the one whose candidate is kept, its track
``hazards/hazard_NN.csv`` (replays with ``fenceless run --worker-csv``) and, for the first
``gifs`` hazards, a top-view animation ``hazards/hazard_NN.gif`` rendered by
:func:`fenceless.experiments.report.render.render_episode` from a traced replay in
``hazards/hazard_NN/``.
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

from fenceless.experiments.atomic import atomic_write_text
from fenceless.experiments.falsify.hazards import APPROACH_S, HazardArchive

HAZARDS_FILE = "hazards.json"


def write_hazard_log(
    archive: HazardArchive,
    out_dir: Path,
    spec_for: Callable[[Path, str], Any],
    gifs: int,
) -> dict[str, Any]:
    """Write ``out_dir/hazards.json``, the tracks and the first ``gifs`` GIFs; returns the data.

    ``spec_for(csv_path, label)`` gives the candidate's episode spec (``.config(trace)``)."""
    from fenceless.cell.sim.world import quiet_stdout
    from fenceless.experiments.episode import run_episode
    from fenceless.experiments.report.render import render_episode

    folder = out_dir / "hazards"
    shutil.rmtree(folder, ignore_errors=True)  # this command's own output of an earlier run
    folder.mkdir(parents=True, exist_ok=True)
    records = []
    for k, elite in enumerate(archive.ranked(), start=1):
        name = f"hazard_{k:02d}"
        x, track = elite.payload
        csv_path = folder / f"{name}.csv"
        track.to_csv(csv_path)
        gif = None
        if k <= gifs:
            run_dir = folder / name
            with quiet_stdout():
                run_episode(spec_for(csv_path, name).config(trace=True), run_dir)
            gif = render_episode(run_dir, folder / f"{name}.gif").relative_to(out_dir).as_posix()
        ev = elite.event
        records.append(
            {
                "kind": elite.descriptor.key(),
                "region": elite.descriptor.region,
                "link": elite.descriptor.link,
                "phase": elite.descriptor.phase,
                "margin_m": elite.margin_m,
                "objective_m": elite.objective,
                "contacts_moving": elite.summary.get("contacts_moving"),
                "contact_t_start_s": ev.get("t_start"),
                "contact_t_end_s": ev.get("t_end"),
                "body_links": ev.get("worker_links", []),
                "robot_links": ev.get("links", []),
                "max_link_speed_mps": ev.get("max_link_speed_mps"),
                "evaluation": elite.evaluation,
                "found_at_evaluation": elite.found_at,
                "unit_vector": [float(v) for v in x],
                "track_csv": csv_path.relative_to(out_dir).as_posix(),
                "gif": gif,
            }
        )
    data = {
        "descriptors": {
            "region": f"compass sector (45 deg) of the worker {APPROACH_S:g} s before contact",
            "link": "robot link(s) that touched, +-joined",
            "phase": "quarter of the robot's nominal cycle at the contact's start",
        },
        "cycle_s": archive.cycle_s,
        "kinds": archive.kinds(),
        "hazards": records,
    }
    atomic_write_text(out_dir / HAZARDS_FILE, json.dumps(data, indent=2))
    return data
