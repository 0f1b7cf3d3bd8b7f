#!/usr/bin/env python3
"""The predictive safeguard's planar simplification, measured: the floor projection of the link
capsules against the true shadow of the links' collision primitives, on both built-in cells.

    python tools/shadow_ratio.py [--samples 200] [--step 0.005]

Prints, per cell, the ratio of the projected area to the true shadow at each of ``--samples``
instants of the nominal program cycle (mean, min, max), the ratio of the areas swept over the
whole cycle, and the largest true-shadow area outside the projection
(:func:`fenceless.cell.robot.chain.shadow.shadow_ratio`).
"""

from __future__ import annotations

import argparse

import numpy as np

from fenceless.cell import Cell, CellConfig
from fenceless.cell.cellfile import load_cell
from fenceless.cell.robot.chain.shadow import shadow_ratio
from fenceless.cell.sim.world import quiet_stdout


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=200)
    ap.add_argument("--step", type=float, default=0.005)
    ap.add_argument("--cells", default="scara,kr6")
    args = ap.parse_args()
    for name in args.cells.split(","):
        with quiet_stdout(), Cell(CellConfig(cell=load_cell(name))) as cell:
            taus = np.linspace(0.0, cell.path.duration, args.samples, endpoint=False)
            qs = cell.path.sample_many(taus)[0]
            r = shadow_ratio(cell.kinematics, list(qs), args.step)
        print(
            f"{name}: {cell.kinematics.segment_names} capsules; projected / true shadow at an "
            f"instant: mean {r.instant_ratio_mean:.3f} (min {r.instant_ratio_min:.3f}, max "
            f"{r.instant_ratio_max:.3f}); swept over the cycle {r.swept_ratio:.3f} "
            f"({r.swept_projected_m2:.3f} / {r.swept_true_m2:.3f} m²); true shadow outside the "
            f"projection at most {r.uncovered_m2:.2e} m² ({args.samples} instants, "
            f"{args.step * 1000:g} mm raster)"
        )


if __name__ == "__main__":
    main()
