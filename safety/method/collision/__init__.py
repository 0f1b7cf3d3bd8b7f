"""The collision model (paper eqs 9-11) and the live horizon check.

* :mod:`~fenceless.safety.method.collision.shapes`: planar areas and closed-form overlap queries
  (numpy);
* :mod:`~fenceless.safety.method.collision.fcl_pair`: the same queries through python-fcl
  (cross-check);
* :mod:`~fenceless.safety.method.collision.assess`: the paper's first overlap, time to impact, S_c,
  distance;
* :mod:`~fenceless.safety.method.collision.horizon`: the live predictive safeguard's tool and link
  check, with
  backends ``"sampled"`` (at the samples), ``"swept"`` (the default: areas swept between samples,
  :mod:`~fenceless.safety.method.collision.swept`, numpy) and ``"fcl"`` (the same through
  python-fcl, :mod:`~fenceless.safety.method.collision.fcl_swept`: the reference);
* :mod:`~fenceless.safety.method.collision.kernels`: the compiled ``"sampled"`` and ``"swept"``
  backends, and :mod:`~fenceless.safety.method.collision.overlap_kernels`: their overlap ratios
  (compiled).

python-fcl is used in this package only.
"""

from fenceless.safety.method.collision.assess import BACKENDS, CollisionAssessment, assess_collision
from fenceless.safety.method.collision.fcl_pair import EXTRUSION_HEIGHT, FclPair
from fenceless.safety.method.collision.horizon import (
    DEFAULT_HORIZON_BACKEND,
    HORIZON_BACKENDS,
    OVERLAP_TOLERANCE_M,
    HorizonCheck,
    HorizonHit,
)
from fenceless.safety.method.collision.shapes import (
    SHAPE_KINDS,
    Shape,
    intersection_areas,
    max_overlap_ratio,
    overlap_mask,
    overlap_ratios,
    separation_distances,
)

__all__ = [
    "BACKENDS",
    "DEFAULT_HORIZON_BACKEND",
    "EXTRUSION_HEIGHT",
    "HORIZON_BACKENDS",
    "OVERLAP_TOLERANCE_M",
    "SHAPE_KINDS",
    "CollisionAssessment",
    "FclPair",
    "HorizonCheck",
    "HorizonHit",
    "Shape",
    "assess_collision",
    "intersection_areas",
    "max_overlap_ratio",
    "overlap_mask",
    "overlap_ratios",
    "separation_distances",
]
