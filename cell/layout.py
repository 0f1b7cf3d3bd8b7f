"""The sensor layout of a cell: which sensors stand where, from the fixtures' mount frames.

Every frame of the fixtures URDF called ``mount_<prefix><id>`` carries a sensor of the kind
registered with that prefix (:mod:`cell.sensor_kinds`), named ``<prefix><id>``, at the frame's
pose (origin = optical centre, x axis = boresight), with the kind's cell defaults.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from cell.sensor_kinds import SENSOR_KINDS
from safety.sensing import SensorSpec

MOUNT_PREFIX = "mount_"


def sensors_from_frames(
    frames: Mapping[str, np.ndarray], noise_free: bool = False
) -> list[SensorSpec]:
    """The sensors mounted on the fixture frames, in the frames' name order.

    Args:
        frames: fixture frame name -> pose in the world, shape (4, 4).
        noise_free: build every sensor without noise (the oracle ablation).
    """
    specs: list[SensorSpec] = []
    for name in sorted(frames):
        if not name.startswith(MOUNT_PREFIX):
            continue
        sensor = name.removeprefix(MOUNT_PREFIX)
        for kind in SENSOR_KINDS.values():
            if sensor.startswith(kind.mount_prefix):
                settings = dict(kind.defaults)
                if noise_free:
                    settings["noise_std"] = 0.0
                specs.append(kind.make(sensor, frames[name], **settings))
                break
    return specs
