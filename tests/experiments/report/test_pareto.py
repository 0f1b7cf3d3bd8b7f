"""The Pareto picture: library productivity versus safety margin, the non-dominated front."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from fenceless.experiments.report.markdown import render
from fenceless.experiments.report.pareto import pareto_figure, pareto_front, pareto_points


def _table() -> pd.DataFrame:
    """Two scenarios, two seeds; (productivity per scenario, min separation per episode)."""
    spec = {
        # variant: (safeguard, [(scenario, ratio, min sep moving, moving contacts), ...])
        "fast": ("a", [("s1", 1.0, 0.0, 2), ("s1", 1.0, 0.1, 0), ("s2", 0.9, 0.2, 0)]),
        "safe": ("b", [("s1", 0.2, 1.8, 0), ("s2", 0.4, 1.5, 0), ("s2", 0.2, 1.9, 0)]),
        "both": ("c", [("s1", 0.6, 1.2, 0), ("s2", 0.5, 1.4, 0)]),
        "worse": ("c", [("s1", 0.5, 1.0, 0), ("s2", 0.4, 1.2, 0)]),  # dominated by "both"
        "tie": ("b", [("s1", 0.3, 1.5, 0), ("s2", 0.1, 1.6, 0)]),  # same margin as "safe", less
        "partial": ("d", [("s1", 0.9, 2.0, 0)]),  # not run on s2: not compared
    }
    rows = []
    for variant, (safeguard, eps) in spec.items():
        for i, (sc, ratio, sep, moving) in enumerate(eps):
            row = {"variant": variant, "safeguard": safeguard, "scenario": sc, "seed": i,
                   "seed_index": i, "status": "ok", "episode_id": f"{sc}/{variant}/seed-{i}",
                   "productivity_ratio": ratio, "min_separation_moving_m": sep,
                   "contacts_moving": moving, "contacts": moving, "time_stopped_s": 0.0,
                   "time_slowed_s": 0.0, "protective_stops": 0, "oracle": False,
                   "error": None, "error_type": None}  # fmt: skip
            rows.append(row)
    rows.append({**rows[-1], "variant": "safe", "safeguard": "b", "status": "failed",
                 "productivity_ratio": math.nan, "min_separation_moving_m": math.nan,
                 "episode_id": "s2/safe/seed-9", "seed": 9})  # fmt: skip
    return pd.DataFrame(rows)


def test_points_are_library_means_and_worst_margins_and_the_front_is_right() -> None:
    """Productivity = mean over scenarios of the per-scenario means (failed episodes left out),
    margin = the worst episode's minimum separation while moving; the front is exactly the
    variants nobody beats in both (fast, both, safe), a variant missing a scenario is skipped."""
    points, skipped = pareto_points(_table())
    by = points.set_index("variant")
    assert by.loc["fast", "productivity"] == pytest.approx((1.0 + 0.9) / 2)
    assert by.loc["safe", "productivity"] == pytest.approx((0.2 + 0.3) / 2)
    assert by.loc["fast", "margin_m"] == 0.0 and by.loc["safe", "margin_m"] == 1.5
    assert by.loc["fast", "contacts_moving"] == 2
    assert set(points[points["on_front"]]["variant"]) == {"fast", "both", "safe"}
    assert skipped == ["partial"]


@pytest.mark.parametrize("seed", range(8))
def test_no_front_point_is_dominated_and_every_other_point_is(seed: int) -> None:
    """On random point sets (with ties and NaNs): each front point has no point >= in both
    and > in one; each other finite point has one; NaN points are never on the front."""
    rng = np.random.default_rng(seed)
    y = np.round(rng.uniform(0, 1, 30), 1)
    x = np.round(rng.uniform(0, 2, 30), 1)
    x[rng.integers(0, 30, 3)] = np.nan
    front = pareto_front(y, x)

    def dominated(i: int) -> bool:
        return any(
            x[j] >= x[i] and y[j] >= y[i] and (x[j] > x[i] or y[j] > y[i])
            for j in range(30)
            if j != i and np.isfinite(x[j])
        )

    for i in range(30):
        if not np.isfinite(x[i]):
            assert not front[i]
        else:
            assert front[i] == (not dominated(i))
    assert front.any()


def test_the_figure_is_written_and_the_report_shows_it(tmp_path) -> None:
    """figures/pareto.png is a PNG; the report has the section with the image and one table
    row per compared variant, the front marked."""
    df = _table()
    rel = pareto_figure(df, tmp_path)
    assert rel == "figures/pareto.png"
    assert (tmp_path / rel).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = render(df, tmp_path)
    assert "## Productivity versus safety margin (Pareto front)" in text
    assert "![productivity versus safety margin](figures/pareto.png)" in text
    row = next(line for line in text.splitlines() if line.startswith("| `both`"))
    assert [c.strip() for c in row.strip("|").split("|")] == ["`both`", "0.550", "1.200", "0",
                                                               "yes"]  # fmt: skip
    assert "Not compared (did not run on every scenario): `partial`." in text
