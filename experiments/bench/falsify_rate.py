"""The falsifier's evaluations per second (``falsify_evals_per_s``): what buys a search its depth.

One search (:func:`fenceless.experiments.falsify.search.falsify`, CMA-ES) against
:data:`FALSIFY_SAFEGUARD` on the bench's scenario, with episodes of ``duration_s`` (the issue's
figure: 12 s) on ``workers`` local processes (2: this machine's cores); the rate is the
evaluations over the search's wall time (``search_wall_time_s``: the probe episode, the
candidates' tracks, the pool and the episodes; the worst episode's replay, its GIFs and the
hazard log are written after it and are not counted).
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

FALSIFY_SAFEGUARD = "predictive"
"""The safeguard the timed search falsifies."""


def falsify_rate(
    scenario: str, cell: str | None, budget: int, duration_s: float, seed: int, workers: int = 2
) -> dict[str, Any]:
    """Evaluations per second of one search, with its budget, episode length and wall time."""
    from fenceless.experiments.falsify.search import FalsifyConfig, falsify

    cfg = FalsifyConfig(
        safeguard=FALSIFY_SAFEGUARD,
        budget=budget,
        duration_s=duration_s,
        seed=seed,
        scenario=scenario,
        cell=cell,
        hazard_gifs=0,
    )
    with tempfile.TemporaryDirectory(prefix="fenceless-bench-falsify-") as out:
        data = falsify(cfg, Path(out), workers=workers)
    wall = float(data["search_wall_time_s"])
    return {
        "evaluations": int(data["evaluations"]),
        "episode_duration_s": duration_s,
        "workers": workers,
        "search_wall_time_s": wall,
        "evals_per_s": int(data["evaluations"]) / wall,
    }
