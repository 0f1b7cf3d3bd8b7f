"""The environment's reward: productivity per safety cycle minus a penalty per moving contact.

Per cycle (one ``step``), in **seconds of nominal production**::

    r = progress_weight * P_cycle / (P_nom(T) / T)
        - moving_contact_penalty_s * (new moving contact events in the cycle)

* ``P_cycle = ½ ∫ tool speed dt`` over the cycle's physics steps: the cycle's share of the paper's
  productivity index (eq 16, :mod:`fenceless.experiments.episode.recorder`);
* ``P_nom(T)``: the index of the same path with nobody in the cell (override 1 throughout) over
  the episode's duration ``T`` (``Cell.nominal_productivity``), so ``P_nom(T) / T`` is the
  nominal production per second and a cycle at full speed earns about its length in seconds
  (exactly on average: the tool's speed varies along the path). Summed over an episode's steps
  (plus the first cycle, run by ``reset`` at full speed) the progress term is
  ``productivity_ratio * T``, the summary's ratio times the duration;
* a moving contact event is one of the ground truth's ``contacts_moving`` (the touching robot
  point moved faster than 0.01 m/s); it is counted in the cycle where it becomes moving.

The default penalty, 30 s, is the length of a default episode: one moving contact costs as much
as a whole episode's production. That is a modelling choice, not a number from a standard.

**Body limits.** ISO/TS 15066's body-region limits are not judged on contacts in this version
(a later issue adds them); ``body_limit_penalty_s`` is the hook for that term and must be 0
until the ground truth reports contacts over the limit (a non-zero weight is refused).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from fenceless.gym.errors import EnvError

DEFAULT_MOVING_CONTACT_PENALTY_S = 30.0
"""Seconds of nominal production one moving contact costs (one default episode)."""


@dataclass(frozen=True)
class RewardConfig:
    """The reward's weights (see the module docstring).

    Attributes:
        progress_weight: weight of the progress term (>= 0).
        moving_contact_penalty_s: penalty per new moving contact event [s of nominal
            production] (>= 0).
        body_limit_penalty_s: penalty per contact over the ISO/TS 15066 body limit [s]; must
            be 0 in this version (no body-limit judgement yet).
    """

    progress_weight: float = 1.0
    moving_contact_penalty_s: float = DEFAULT_MOVING_CONTACT_PENALTY_S
    body_limit_penalty_s: float = 0.0

    def __post_init__(self) -> None:
        for name in ("progress_weight", "moving_contact_penalty_s", "body_limit_penalty_s"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise EnvError(f"reward {name}={v!r}, expected a number >= 0")
            if not (math.isfinite(v) and v >= 0.0):
                raise EnvError(f"reward {name}={v!r}, expected a finite number >= 0")
            object.__setattr__(self, name, float(v))
        if self.body_limit_penalty_s != 0.0:
            raise EnvError(
                f"reward body_limit_penalty_s={self.body_limit_penalty_s!r}: contacts are not "
                "judged against ISO/TS 15066 body limits in this version; expected 0"
            )


@dataclass(frozen=True)
class CycleReward:
    """One cycle's reward and its terms.

    Attributes:
        reward: the total.
        progress_s: the progress term before its weight [s of nominal production].
        new_moving_contacts: moving contact events that began (became moving) in the cycle.
    """

    reward: float
    progress_s: float
    new_moving_contacts: int


def cycle_reward(
    config: RewardConfig,
    tool_path_m: float,
    nominal_rate: float,
    new_moving_contacts: int,
) -> CycleReward:
    """The reward of one cycle.

    Args:
        config: the weights.
        tool_path_m: ∫ tool speed dt over the cycle [m] (``EpisodeStep.tool_path_m``).
        nominal_rate: ``P_nom(T) / T``, the nominal productivity index per second [m/s]
            (> 0).
        new_moving_contacts: moving contact events new in the cycle.
    """
    progress = 0.5 * tool_path_m / nominal_rate
    reward = (
        config.progress_weight * progress - config.moving_contact_penalty_s * new_moving_contacts
    )
    return CycleReward(float(reward), float(progress), int(new_moving_contacts))
