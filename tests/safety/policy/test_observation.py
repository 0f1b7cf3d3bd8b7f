"""The policy observation (fenceless.safety.policy.observation): fixed shapes, every invalid
range mapped to the maximum range with its flags, never a non-finite value."""

from __future__ import annotations

import math
from types import MappingProxyType

import numpy as np
import pytest

from fenceless.safety.base import Observation
from fenceless.safety.errors import SafetyError
from fenceless.safety.policy.observation import DEFAULT_MAX_AGE_S, ObservationLayout
from fenceless.safety.robot import RobotState
from fenceless.safety.sensing import SensorReading, SensorSpec


def _spec(name: str, n: int) -> SensorSpec:
    dirs = np.column_stack(
        [np.cos(np.linspace(0, 1, n)), np.sin(np.linspace(0, 1, n)), 0 * np.ones(n)]
    )
    return SensorSpec(name, "scanner", np.zeros(3), dirs, 0.05, 5.0, 25.0)


class _Path:
    def tool_positions(self, dt: np.ndarray, path_speed: float | None = None) -> np.ndarray:
        assert path_speed == 1.0  # the view is at nominal timing
        return np.column_stack([dt, 2 * dt, np.ones_like(dt)])

    def link_segments(self, dt: np.ndarray, path_speed: float | None = None) -> np.ndarray:
        raise AssertionError("not used")


def _robot(q: list[float] | None = None) -> RobotState:
    return RobotState(
        t=1.0,
        q=np.array(q or [0.1, 0.2, 0.3, 0.4]),
        qd=np.array([1.0, 0.0, 0.0, 0.0]),
        path_speed=0.5,
        tool_position_in_world=np.array([0.5, 0.0, 1.0]),
        tool_speed=0.7,
        link_segments_in_world=np.zeros((2, 2, 3)),
        link_radii=np.array([0.05, 0.05]),
        link_speeds=np.array([0.1, 0.2]),
    )


LAYOUT = ObservationLayout((_spec("a", 6), _spec("b", 2)), n_joints=4, path_horizons_s=(0.5, 1.0))


def _obs(readings: dict[str, SensorReading], robot: RobotState | None = None) -> Observation:
    return Observation(1.0, MappingProxyType(readings), robot or _robot(), _Path())


def test_ranges_are_mapped_with_their_flags() -> None:
    """inf -> max range, no echo; NaN, -inf, negative and beyond-max -> max range, invalid."""
    raw = np.array([1.0, math.inf, math.nan, -math.inf, 9.0, -0.5])
    out = LAYOUT.build(_obs({"a": SensorReading("a", 0.96, raw)}))
    assert out["a/range_m"].tolist() == [1.0, 5.0, 5.0, 5.0, 5.0, 5.0]
    assert out["a/no_echo"].tolist() == [0, 1, 0, 0, 0, 0]
    assert out["a/valid"].tolist() == [1, 1, 0, 0, 0, 0]
    assert out["a/age_s"][0] == pytest.approx(0.04)


def test_a_missing_wrong_shaped_or_future_reading_is_all_invalid() -> None:
    """Every ray of an unusable reading is invalid, its age the maximum."""
    cases = [
        {},  # missing
        {"b": SensorReading("b", 0.99, np.array([1.0, 1.0, 1.0]))},  # wrong shape
        {"b": SensorReading("b", 1.5, np.array([1.0, 1.0]))},  # from the future
        {"b": SensorReading("b", math.nan, np.array([1.0, 1.0]))},
    ]
    for readings in cases:
        out = LAYOUT.build(_obs(readings))
        assert out["b/valid"].tolist() == [0, 0], readings
        assert out["b/range_m"].tolist() == [5.0, 5.0]
        assert out["b/age_s"][0] == pytest.approx(DEFAULT_MAX_AGE_S)


def test_robot_and_path_view_and_an_invalid_state() -> None:
    """The robot entries come from the state; the path view at the horizons; a NaN joint
    zeroes the robot part and clears robot/valid."""
    out = LAYOUT.build(_obs({}))
    assert out["robot/q"].tolist() == pytest.approx([0.1, 0.2, 0.3, 0.4])
    assert out["robot/path_speed"][0] == 0.5 and out["robot/valid"][0] == 1.0
    assert out["path/tool_m"].tolist() == [[0.5, 1.0, 1.0], [1.0, 2.0, 1.0]]
    bad = LAYOUT.build(_obs({}, _robot([0.1, math.nan, 0.3, 0.4])))
    assert bad["robot/valid"][0] == 0.0
    assert not np.any(bad["robot/q"]) and not np.any(bad["path/tool_m"])


def test_every_array_matches_its_field_and_is_finite() -> None:
    """build gives exactly the fields' keys, shapes, float32, within bounds, all finite."""
    out = LAYOUT.build(_obs({"a": SensorReading("a", 0.9, np.full(6, math.nan))}))
    fields = LAYOUT.fields()
    assert [f.key for f in fields] == list(out)
    for f in fields:
        v = out[f.key]
        assert v.shape == f.shape and v.dtype == np.float32, f.key
        assert np.all(np.isfinite(v)) and np.all((v >= f.low) & (v <= f.high)), f.key


def test_bad_layouts_are_refused() -> None:
    """Bad horizons or joint counts raise SafetyError naming them."""
    with pytest.raises(SafetyError, match="path_horizons_s"):
        ObservationLayout((_spec("a", 2),), 4, path_horizons_s=(-1.0,))
    with pytest.raises(SafetyError, match="n_joints"):
        ObservationLayout((_spec("a", 2),), 0)
