"""The robot's planned path as geometry: tool positions and link capsules along path time.

Tabulated once per episode from the timed path and the Pinocchio kinematics, so a safeguard's
look-ahead ("where will the tool and the links be at t + dt if path speed stays as it is") is a
cheap periodic interpolation.
"""

from __future__ import annotations

import functools
from typing import Protocol

import numpy as np

from cell.path import TimedPath


class _Kinematics(Protocol):
    def tool_position(self, q: np.ndarray) -> np.ndarray: ...

    def link_segments(self, q: np.ndarray) -> np.ndarray: ...


class PathGeometry:
    """Tool positions and link capsule axes at path times ``0, step, 2 step, ...`` (one cycle).

    Args:
        path: the timed nominal path.
        kinematics: gives ``tool_position(q) -> (3,)`` and ``link_segments(q) -> (m, 2, 3)``.
        step: table spacing [s of path time].
    """

    def __init__(self, path: TimedPath, kinematics: _Kinematics, step: float = 0.005) -> None:
        n = max(2, int(np.ceil(path.duration / step)))
        self.duration = path.duration
        self.step = path.duration / n
        taus = np.linspace(0.0, path.duration, n + 1)
        q = path.sample_many(taus)[0]
        self.tool = np.array([kinematics.tool_position(qi) for qi in q])  # (n+1, 3)
        self.links = np.array([kinematics.link_segments(qi) for qi in q])  # (n+1, m, 2, 3)
        self.n = n

    @functools.cached_property
    def _tool_delta(self) -> np.ndarray:
        """``tool[k + 1] - tool[k]`` per table interval, shape (n, 3)."""
        return self.tool[1:] - self.tool[:-1]

    @functools.cached_property
    def _links_delta(self) -> np.ndarray:
        """``links[k + 1] - links[k]`` per table interval, shape (n, m, 2, 3)."""
        return self.links[1:] - self.links[:-1]

    def _index(self, taus: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x = np.mod(np.asarray(taus, dtype=float), self.duration) / self.step
        i = np.minimum(x.astype(np.int64), self.n - 1)
        return i, x - i

    def tool_at(self, taus: np.ndarray) -> np.ndarray:
        """Tool positions [m] at path times ``taus`` [s], shape (k, 3)."""
        return self._tool_at(*self._index(taus))

    def links_at(self, taus: np.ndarray) -> np.ndarray:
        """Link capsule axes [m] at path times ``taus`` [s], shape (k, m, 2, 3)."""
        return self._links_at(*self._index(taus))

    def _tool_at(self, i: np.ndarray, f: np.ndarray) -> np.ndarray:
        # tool[i] + f (tool[i + 1] - tool[i]), the differences tabulated once
        return self.tool[i] + f[:, None] * self._tool_delta[i]

    def _links_at(self, i: np.ndarray, f: np.ndarray) -> np.ndarray:
        return self.links[i] + f[:, None, None, None] * self._links_delta[i]


class PathView:
    """A :class:`safety.base.PlannedPathView` frozen at one instant.

    Args:
        geometry: the tabulated path.
        tau: path time now [s].
        path_speed: τ̇ now, in [0, 1].
    """

    def __init__(self, geometry: PathGeometry, tau: float, path_speed: float) -> None:
        self.geometry = geometry
        self.tau = float(tau)
        self.path_speed = float(path_speed)

    def _taus(self, dt: np.ndarray, path_speed: float | None) -> np.ndarray:
        s = self.path_speed if path_speed is None else float(path_speed)
        return self.tau + s * np.asarray(dt, dtype=float)

    def _table_index(
        self, dt: np.ndarray, path_speed: float | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The table rows and fractions of ``t + dt``; the last ones are kept, so a safeguard
        asking for the tool and the links at the same read-only times computes them once."""
        key = (dt, path_speed)
        cached = self.__dict__.get("_last")
        if (
            cached is not None
            and cached[0][0] is dt
            and cached[0][1] == path_speed
            and isinstance(dt, np.ndarray)
            and not dt.flags.writeable
        ):
            return cached[1]
        index = self.geometry._index(self._taus(dt, path_speed))
        self.__dict__["_last"] = (key, index)
        return index

    def tool_positions(self, dt: np.ndarray, path_speed: float | None = None) -> np.ndarray:
        """Tool positions [m] at ``t + dt`` (``dt`` [s], (k,)) if τ̇ stays at ``path_speed``
        (default: as now), shape (k, 3)."""
        return self.geometry._tool_at(*self._table_index(dt, path_speed))

    def link_segments(self, dt: np.ndarray, path_speed: float | None = None) -> np.ndarray:
        """Link capsule axes [m] at ``t + dt``, shape (k, m, 2, 3) (see :meth:`tool_positions`)."""
        return self.geometry._links_at(*self._table_index(dt, path_speed))
