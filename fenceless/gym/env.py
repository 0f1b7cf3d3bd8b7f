"""``fenceless/Cell-v0``: the cell as a Gymnasium environment (:class:`CellEnv`).

One episode of a scenario, stepped one safety cycle at a time
(:class:`fenceless.experiments.episode.Episode`):

* **action**: the speed override, ``Box(0, 1, (1,), float32)``, held for one safety cycle (a
  value outside [0, 1] is clipped, NaN gives 0: the rule of every
  :class:`~fenceless.safety.decision.Decision`);
* **observation**: what a safeguard may see, never the ground truth: a flat ``Dict`` of float32
  ``Box`` es, one entry per sensor part, robot quantity and the planned path's look-ahead
  (:mod:`fenceless.safety.policy.observation` lists every key, shape and how ``inf`` and NaN
  are mapped); a ``policy:`` safeguard gets the same arrays from the same code;
* **reward**: :mod:`fenceless.gym.reward` (productivity per cycle in seconds of nominal
  production, minus a penalty per moving contact);
* **terminated**: a moving contact began in the cycle, when ``terminate_on_contact``;
  **truncated**: the scenario's duration (or ``duration_s``) is reached;
* **info**: the ground truth, for logging only (``separation_m``, ``separation_moving_m``,
  ``in_contact``, ``contacts``, ``contacts_moving``, ``new_moving_contacts``,
  ``min_separation_m``, ``min_separation_moving_m``) and the reward's terms. ``separation_m`` is
  the cell's value at the cycle's last physics step: exact where the cell had to query it (it
  could lower the episode's minimum, or it is within 0.3 m at a trace row), else a held value
  or a lower bound; the running minima are exact;
* ``reset(seed=s)`` builds the episode for seed ``s`` (every random draw from
  ``SeedSequence(s)``): the same seed gives the same episode, bit for bit. Without a seed the
  next one is drawn from the environment's own generator (seeded by the last seed given);
* ``render_mode="rgb_array"``: the top view of ``fenceless render`` as an (H, W, 3) uint8
  array, drawn from the state at each safety cycle.

The first cycle (``reset``) runs at full speed, as every episode of ``fenceless run`` does.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from fenceless.cell.cellfile import CellSpec
from fenceless.cell.sensors.faults import FaultSpec
from fenceless.experiments.batch.faultsets import (
    FaultSet,
    check_against_layouts,
    default_fault_sets,
)
from fenceless.experiments.episode.config import EpisodeConfig
from fenceless.experiments.episode.episode import Episode
from fenceless.experiments.episode.trace import TraceWriter
from fenceless.experiments.scenarios.scenario import Scenario, load_scenario
from fenceless.gym.errors import EnvError
from fenceless.gym.reward import RewardConfig, cycle_reward
from fenceless.safety.base import Observation, SafeguardContext
from fenceless.safety.policy.observation import DEFAULT_PATH_HORIZONS_S, ObservationLayout

Obs = dict[str, Any]


class CellEnv(gymnasium.Env[Obs, np.ndarray]):
    """The cell as a Gymnasium environment (see the module docstring).

    Args:
        scenario: a built-in scenario's name, a scenario ``.toml`` file or a
            :class:`~fenceless.experiments.scenarios.scenario.Scenario`.
        cell: the cell (a built-in cell's name, ``scara`` or ``kr6``, a cell file or a
            :class:`~fenceless.cell.cellfile.CellSpec`; None: the one the scenario names).
        faults: sensor faults injected on top of the scenario's: the name of a built-in fault
            set (``fenceless compare --faults default``: ``dropout``, ``stuck_far``, ...), a
            :class:`~fenceless.experiments.batch.faultsets.FaultSet` or
            :class:`~fenceless.cell.sensors.faults.FaultSpec` s.
        safety_hz: the safety-cycle rate [Hz] (default: the scenario's; a divisor of its
            physics rate).
        duration_s: the episode's length [s] (default: the scenario's).
        reward: the reward's weights (a :class:`RewardConfig` or its fields as a mapping).
        terminate_on_contact: end the episode (``terminated``) at the first moving contact.
        render_mode: None or ``"rgb_array"``.
        path_horizons_s: look-ahead times of the observation's path view [s].
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}  # noqa: RUF012 (Gymnasium's)

    def __init__(
        self,
        scenario: str | Scenario = "default",
        cell: str | Path | CellSpec | None = None,
        faults: str | FaultSet | Sequence[FaultSpec] = (),
        safety_hz: float | None = None,
        duration_s: float | None = None,
        reward: RewardConfig | Mapping[str, float] | None = None,
        terminate_on_contact: bool = False,
        render_mode: str | None = None,
        path_horizons_s: Sequence[float] = DEFAULT_PATH_HORIZONS_S,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise EnvError(f"render_mode={render_mode!r}, expected None or 'rgb_array'")
        if isinstance(scenario, Scenario) and cell is not None:
            raise EnvError(
                f"cell={cell!r} with a Scenario object: expected cell=None (a Scenario holds "
                "its cell) or the scenario's name or file"
            )
        sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario, cell)
        if safety_hz is not None:
            sc = dataclasses.replace(sc, safety_hz=float(safety_hz))
        fault_specs = _faults(faults, sc)
        self.reward_config = _reward(reward)
        self.terminate_on_contact = bool(terminate_on_contact)
        self.render_mode = render_mode
        self.config = EpisodeConfig(
            scenario=sc,
            safeguard="none",
            duration_s=sc.duration_s if duration_s is None else float(duration_s),
            trace=False,
            all_sensors=True,  # the observation holds every sensor
            faults=fault_specs,
        )
        self.layout = ObservationLayout(
            tuple(sc.layout.sensors(sc.cell.frames)),
            int(sc.cell.robot.n_joints),
            tuple(float(h) for h in path_horizons_s),
        )
        self.observation_space = spaces.Dict(
            {
                f.key: spaces.Box(f.low, f.high, f.shape, dtype=np.float32)
                for f in self.layout.fields()
            }
        )
        self.action_space = spaces.Box(0.0, 1.0, (1,), dtype=np.float32)
        self.episode = Episode(self.config)
        self._trace: _LiveTrace | None = None
        self._view: Any = None

    # ------------------------------------------------------------------ the Gymnasium API

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Obs, dict[str, Any]]:
        """Build the episode for ``seed`` and run its first cycle at full speed."""
        super().reset(seed=seed)
        episode_seed = int(seed) if seed is not None else int(self.np_random.integers(2**31))
        ep = self.episode
        observation = ep.reset(episode_seed)
        self._check_layout(ep.safeguard.context)
        t_total = ep.n_steps * ep.dt
        self._nominal_rate = ep.cell.nominal_productivity(t_total) / t_total
        self._moving = ep.cell.truth.contacts_moving
        if self.render_mode is not None:
            cell = ep.cell
            names = [s.name for s in cell.active_sensors]
            self._trace = _LiveTrace(cell.spec.joint_names, names, len(cell.people))
            if self._view is not None:  # a new episode: a new view
                self._view.close()
                self._view = None
            self._trace_row(1.0)
        return self.layout.build(observation), self._truth(0)

    def step(self, action: np.ndarray) -> tuple[Obs, float, bool, bool, dict[str, Any]]:
        """One safety cycle with the override ``action`` held."""
        a = np.asarray(action, dtype=float)
        if a.size != 1:
            raise EnvError(
                f"action of shape {a.shape}: expected one speed override in [0, 1], shape (1,)"
            )
        s = self.episode.step(float(a.reshape(())))
        moving = self.episode.cell.truth.contacts_moving
        new, self._moving = moving - self._moving, moving
        r = cycle_reward(self.reward_config, s.tool_path_m, self._nominal_rate, new)
        if self._trace is not None:
            self._trace_row(s.override)
        info = self._truth(new)
        info.update(override=s.override, progress_s=r.progress_s)
        terminated = self.terminate_on_contact and new > 0
        return self.layout.build(s.observation), r.reward, terminated, s.done, info

    def render(self) -> np.ndarray | None:
        """The top view now, (H, W, 3) uint8 (``render_mode="rgb_array"``; else None)."""
        if self.render_mode is None or self._trace is None:
            return None
        from fenceless.experiments.report.render import LiveTopView

        cell = self.episode.cell
        if self._view is None:
            summary = {
                "sensor_layout": cell.sensor_layout(),
                "scenario": self.config.scenario.name,
                "safeguard": "gym",
                "seed": self.episode.seed,
            }
            self._view = LiveTopView(summary)
        return self._view.frame(self._trace.columns())

    def close(self) -> None:
        """Release the world and the figure."""
        self.episode.close()
        if self._view is not None:
            self._view.close()
            self._view = None

    # ------------------------------------------------------------------ what else it tells

    @property
    def context(self) -> SafeguardContext:
        """What a safeguard is told about this episode's cell (after :meth:`reset`): the
        sensor layout, the empty-cell background, the stopping behaviour (a policy's
        ``reset(context)`` takes it)."""
        return self.episode.safeguard.context

    def observe(self, observation: Observation) -> Obs:
        """An :class:`~fenceless.safety.base.Observation` as this environment's observation."""
        return self.layout.build(observation)

    # ------------------------------------------------------------------ helpers

    def _truth(self, new_moving: int) -> dict[str, Any]:
        cell = self.episode.cell
        step, truth = cell.last_step, cell.truth
        return {
            "t": step.t,
            "separation_m": float(step.separation_m),
            "separation_moving_m": float(step.separation_moving_m),
            "in_contact": bool(step.in_contact),
            "contacts": truth.contacts,
            "contacts_moving": truth.contacts_moving,
            "new_moving_contacts": int(new_moving),
            "min_separation_m": float(truth.min_separation),
            "min_separation_moving_m": float(truth.min_separation_moving),
        }

    def _trace_row(self, override: float) -> None:
        cell = self.episode.cell
        step = cell.last_step
        tool = cell.kinematics.tool_position(step.q)
        assert self._trace is not None
        self._trace.row(step, tool, override, cell.latest, cell.hand_positions())

    def _check_layout(self, context: SafeguardContext) -> None:
        """The cell's sensors are the spaces' (names, ranges per reading, maximum range)."""
        want = [(s.name, s.n_ranges, s.max_range) for s in self.layout.sensors]
        got = [(s.name, s.n_ranges, s.max_range) for s in context.sensors]
        if want != got or context.n_joints != self.layout.n_joints:
            raise EnvError(f"the cell's sensors {got} differ from the observation space's {want}")


def _faults(faults: str | FaultSet | Sequence[FaultSpec], sc: Scenario) -> tuple[FaultSpec, ...]:
    if isinstance(faults, str):
        sets = {fs.name: fs for fs in default_fault_sets()}
        if faults not in sets:
            raise EnvError(f"faults={faults!r}: expected one of the built-in sets {sorted(sets)}")
        faults = sets[faults]
    fault_set = faults if isinstance(faults, FaultSet) else FaultSet("env", tuple(faults))
    if fault_set.name == "none" or not fault_set.faults:
        return ()
    check_against_layouts([sc], [fault_set])
    return fault_set.faults


def _reward(reward: RewardConfig | Mapping[str, float] | None) -> RewardConfig:
    if reward is None:
        return RewardConfig()
    if isinstance(reward, RewardConfig):
        return reward
    if not isinstance(reward, Mapping):
        raise EnvError(f"reward={reward!r}, expected a RewardConfig or a mapping of its fields")
    names = {f.name for f in dataclasses.fields(RewardConfig)}
    unknown = sorted(set(reward) - names)
    if unknown:
        raise EnvError(f"reward: unknown field(s) {unknown}; valid fields: {sorted(names)}")
    return RewardConfig(**reward)


class _LiveTrace(TraceWriter):
    """A trace of one row per safety cycle whose columns are read back as it grows (each row
    parsed once)."""

    def __init__(self, joint_names: Sequence[str], sensor_names: Sequence[str], n: int) -> None:
        super().__init__(joint_names, sensor_names, n)
        self._read = 0
        self._header: list[str] = []
        self._rows: list[list[float]] = []

    def columns(self) -> dict[str, np.ndarray]:
        """The rows so far as float columns (empty cells NaN)."""
        text = self.text()
        new, self._read = text[self._read :], len(text)
        for r in csv.reader(io.StringIO(new)):
            if not self._header:
                self._header = r
            else:
                self._rows.append([float(v) if v != "" else math.nan for v in r])
        arr = np.array(self._rows, dtype=float)
        return {name: arr[:, i] for i, name in enumerate(self._header)}
