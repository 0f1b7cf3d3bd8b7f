"""Draw the Pareto picture from one or more batch folders' results tables.

    python tools/pareto.py OUT.png runs/compare18 runs/pareto18

Concatenates each folder's ``results.parquet`` (fault-free episodes, every variant once: a
variant id that appears in two folders is taken from the first), draws
:func:`fenceless.experiments.report.pareto.pareto_figure` to ``OUT.png`` and prints the points.
Used for the README's ``docs/pareto.png``: the default library from the main comparison plus
swept settings run in a second batch.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from pathlib import Path

import pandas as pd


def main() -> int:
    from fenceless.experiments.batch.results import load_results
    from fenceless.experiments.report.faults import fault_free, has_faults
    from fenceless.experiments.report.pareto import pareto_figure, pareto_points

    ap = argparse.ArgumentParser()
    ap.add_argument("out", type=Path)
    ap.add_argument("dirs", type=Path, nargs="+")
    args = ap.parse_args()
    tables = []
    seen: set[str] = set()
    for d in args.dirs:
        df = load_results(d)
        df = fault_free(df) if has_faults(df) else df
        df = df[~df["variant"].isin(seen)]
        seen |= set(df["variant"])
        tables.append(df)
    table = pd.concat(tables, ignore_index=True)
    with tempfile.TemporaryDirectory() as tmp:
        rel = pareto_figure(table, Path(tmp), subdir="")
        if rel is None:
            print("no variant has both a productivity and a separation", file=sys.stderr)
            return 1
        args.out.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(Path(tmp) / rel, args.out)
    points, skipped = pareto_points(table)
    print(points.to_string(index=False))
    if skipped:
        print("not on every scenario:", ", ".join(skipped))
    return 0


if __name__ == "__main__":
    sys.exit(main())
