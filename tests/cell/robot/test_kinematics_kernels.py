"""The link-capsule kernel (fenceless.cell.robot.kinematics_kernels) gives the same bits as the
numpy code it replaced, on random inputs and on the SCARA's Pinocchio data.

The kernel is compiled with :func:`fenceless.safety.jit.compiled` (no switchable reference), so the
test restates the numpy formulation it replaced and compares with ``np.array_equal``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.spatial.transform import Rotation

from fenceless.cell import Cell
from fenceless.cell.robot.kinematics_kernels import capsules_and_speeds


def _reference(
    H: np.ndarray,
    V: np.ndarray,
    seg_local: np.ndarray,
    group_starts: np.ndarray,
    radii: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """The numpy capsule axes and speed bounds ``Kinematics`` computed before the kernel (each
    group's joints contiguous in ``V``, its first one the carrier). The axes were
    ``seg_local[k] @ R.T + t``; numpy's matmul may sum (or fuse) in another order, an ulp
    apart on general inputs, so they are written out here in the order of ``R p + t``."""
    P = seg_local[:, :, None, :]  # (m, 2, 1, 3): the ends
    Hr = H[:, None, :3, :]  # (m, 1, 3, 4): the rows of each placement
    segs = Hr[..., 0] * P[..., 0] + Hr[..., 1] * P[..., 1] + Hr[..., 2] * P[..., 2] + Hr[..., 3]
    Vc = V[group_starts]
    wx, wy, wz = Vc[:, 3:4], Vc[:, 4:5], Vc[:, 5:6]
    ex, ey, ez = seg_local[:, :, 0], seg_local[:, :, 1], seg_local[:, :, 2]
    px = Vc[:, 0:1] + wy * ez - wz * ey
    py = Vc[:, 1:2] + wz * ex - wx * ez
    pz = Vc[:, 2:3] + wx * ey - wy * ex
    end_speed = np.sqrt(px * px + py * py + pz * pz).max(axis=1)
    W = V[:, 3:]
    w_max = np.maximum.reduceat(np.sqrt((W * W).sum(axis=1)), group_starts)
    return segs, end_speed + w_max * radii


def test_capsules_and_speeds_equal_the_numpy_formulation_on_random_inputs() -> None:
    """Random rigid placements, spatial velocities, segments and groups of 1-3 joints: the
    kernel's capsule axes and speed bounds have the numpy formulation's bits."""
    rng = np.random.default_rng(41)
    for _ in range(200):
        m = int(rng.integers(1, 6))
        sizes = rng.integers(1, 4, m)
        starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        group_of_row = np.repeat(np.arange(m), sizes).astype(np.int64)
        H = np.zeros((m, 4, 4))
        H[:, :3, :3] = Rotation.random(m, random_state=rng).as_matrix()
        H[:, :3, 3] = rng.uniform(-2.0, 2.0, (m, 3))
        H[:, 3, 3] = 1.0
        V = rng.normal(0.0, 2.0, (int(sizes.sum()), 6))
        seg_local = rng.uniform(-0.5, 0.5, (m, 2, 3))
        radii = rng.uniform(0.0, 0.1, m)
        segs, speeds = capsules_and_speeds(H, V, seg_local, starts, group_of_row, radii)
        ref_segs, ref_speeds = _reference(H, V, seg_local, starts, radii)
        assert np.array_equal(segs, ref_segs)
        assert np.array_equal(speeds, ref_speeds)


def test_evaluate_gives_the_numpy_capsules_of_pinocchios_data_bit_for_bit(cell: Cell) -> None:
    """``Kinematics.evaluate`` at random joint states within the limits: link segments and speed
    bounds equal the numpy formulation applied to a separate Pinocchio pass (the carrier
    frames, segment ends and groups read from the kinematics' private layout)."""
    kin, spec = cell.kinematics, cell.spec
    model = kin.model
    data = model.createData()
    rng = np.random.default_rng(42)
    for _ in range(200):
        q = rng.uniform(spec.lower, spec.upper)
        qd = rng.uniform(-spec.max_velocity, spec.max_velocity)
        state = kin.evaluate(q, qd)
        pin.forwardKinematics(model, data, q, qd)
        H = np.array([data.oMi[j].homogeneous for j in kin._carrier])
        V = np.array([data.v[j].vector for j in kin._all_group_joints])
        segs, speeds = _reference(H, V, kin._seg_local, kin._carrier_rows, kin.link_radii)
        assert np.array_equal(state.link_segments, segs)
        assert np.array_equal(state.link_speeds, speeds)
        assert np.array_equal(kin.link_segments(q), segs)
        assert np.array_equal(kin.link_speeds(q, qd), speeds)
