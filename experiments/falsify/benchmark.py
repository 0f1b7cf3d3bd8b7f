"""The falsification benchmark: a method's falsification rate and evaluations to the first
failure over repeated seeds at one budget (``fenceless falsify --repeats K``).

As the falsification benchmarks of the cyber-physical-systems community report it (ARCH-COMP's
falsification category, e.g. Ernst et al., "ARCH-COMP 2021 Category Report: Falsification",
EPiC Series in Computing 80): over K independent runs (seeds ``seed .. seed + K - 1``) at the same
budget, the **falsification rate** (the fraction of runs that found a failure: a moving contact,
or with ``--criterion body_limit`` a contact over the body limit) and the **median number of
evaluations to the first failure**, taken over the runs that found one (None when none did),
with the mean, the minimum and maximum beside it. A run that did not falsify counts in the rate,
not in the median (the median over every run, with misses as ``budget + 1``, is reported too,
``median_evaluations_all``, since it does not hide a method that rarely succeeds).
"""

from __future__ import annotations

import statistics
from collections.abc import Sequence
from typing import Any

from fenceless.experiments.falsify.methods import first_failure

__all__ = ["benchmark_stats", "first_failure", "run_benchmark", "table"]


def benchmark_stats(first: Sequence[int | None], budget: int) -> dict[str, Any]:
    """The statistics of K runs' first-failure evaluations (None: the run found none)."""
    hits = [int(k) for k in first if k is not None]
    every = [budget + 1 if k is None else int(k) for k in first]
    return {
        "runs": len(first),
        "falsified_runs": len(hits),
        "falsification_rate": len(hits) / len(first) if first else None,
        "median_evaluations_to_first_failure": statistics.median(hits) if hits else None,
        "mean_evaluations_to_first_failure": statistics.fmean(hits) if hits else None,
        "min_evaluations_to_first_failure": min(hits) if hits else None,
        "max_evaluations_to_first_failure": max(hits) if hits else None,
        "median_evaluations_all": statistics.median(every) if every else None,
        "evaluations_to_first_failure": list(first),
        "budget": budget,
    }


def table(rows: Sequence[dict[str, Any]]) -> str:
    """The benchmark as a text table: a row per (safeguard, method)."""

    def fmt(v: Any) -> str:
        if v is None:
            return "-"
        return f"{v:g}" if isinstance(v, float) else str(v)

    head = ("safeguard", "method", "runs", "budget", "falsified", "rate", "median evals", "kinds")
    lines = [head]
    for r in rows:
        lines.append(
            (
                str(r["safeguard"]),
                str(r["method"]),
                str(r["runs"]),
                str(r["budget"]),
                str(r["falsified_runs"]),
                fmt(r["falsification_rate"]),
                fmt(r["median_evaluations_to_first_failure"]),
                fmt(r.get("median_hazard_kinds")),
            )
        )
    widths = [max(len(line[i]) for line in lines) for i in range(len(head))]
    return "\n".join(
        "  ".join(c.ljust(w) for c, w in zip(line, widths, strict=True)).rstrip() for line in lines
    )


def run_benchmark(
    cfg: Any,
    safeguards: Sequence[str],
    methods: Sequence[str],
    repeats: int,
    out_dir: Any,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    on_run: Any = None,
) -> dict[str, Any]:
    """Run ``repeats`` searches (seeds ``cfg.seed ..``) per safeguard and method at
    ``cfg.budget``, each into ``out_dir/<safeguard>-<method>-seed<s>/``; write
    ``out_dir/benchmark.json`` and return its data (``rows``: one per safeguard and method).

    ``on_run(safeguard, method, seed, data)`` is called after each search."""
    import json
    import time
    from dataclasses import replace
    from pathlib import Path

    from fenceless.experiments.atomic import atomic_write_text
    from fenceless.experiments.falsify.search import falsify

    out_dir = Path(out_dir)
    rows = []
    for safeguard in safeguards:
        for method in methods:
            first: list[int | None] = []
            kinds: list[int] = []
            margins: list[float] = []
            t0 = time.perf_counter()
            for seed in range(cfg.seed, cfg.seed + repeats):
                run_cfg = replace(cfg, safeguard=safeguard, method=method, seed=seed)
                data = falsify(
                    run_cfg,
                    out_dir / f"{safeguard}-{method}-seed{seed}",
                    workers=workers,
                    scheduler=scheduler,
                )
                first.append(data["first_failure_evaluation"])
                kinds.append(int(data["hazard_kinds"]))
                margins.append(float(data["margin_m"]))
                if on_run is not None:
                    on_run(safeguard, method, seed, data)
            row = {"safeguard": safeguard, "method": method, **benchmark_stats(first, cfg.budget)}
            row["hazard_kinds"] = kinds
            row["median_hazard_kinds"] = statistics.median(kinds)
            row["worst_margins_m"] = margins
            row["wall_time_s"] = round(time.perf_counter() - t0, 1)
            rows.append(row)
    data = {
        "criterion": cfg.criterion,
        "max_speed_mps": cfg.max_speed_mps,
        "duration_s": cfg.duration_s,
        "budget": cfg.budget,
        "seeds": list(range(cfg.seed, cfg.seed + repeats)),
        "scenario": cfg.scenario,
        "rows": rows,
    }
    atomic_write_text(out_dir / "benchmark.json", json.dumps(data, indent=2))
    return data
