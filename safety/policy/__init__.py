"""Any policy as a safeguard, and what a policy sees.

Public API:

* :class:`ObservationLayout` (:mod:`fenceless.safety.policy.observation`): one
  :class:`~fenceless.safety.base.Observation` as a flat dict of float32 arrays of fixed shapes
  (what the Gymnasium environment ``fenceless.gym`` gives and a ``policy:`` safeguard's callable
  takes; built by the same code);
* :class:`PolicySafeguard`, :class:`PolicyConfig`, :func:`policy_safeguard_class`
  (:mod:`fenceless.safety.policy.safeguard`): ``policy:package.module:name`` as a safeguard,
  fail safe (an exception, NaN or an override outside [0, 1] stops the robot:
  ``fault:policy``).
"""

from fenceless.safety.policy.observation import DEFAULT_PATH_HORIZONS_S, ObservationLayout
from fenceless.safety.policy.safeguard import (
    POLICY_FAULT,
    POLICY_PREFIX,
    PolicyConfig,
    PolicySafeguard,
    policy_safeguard_class,
)

__all__ = [
    "DEFAULT_PATH_HORIZONS_S",
    "POLICY_FAULT",
    "POLICY_PREFIX",
    "ObservationLayout",
    "PolicyConfig",
    "PolicySafeguard",
    "policy_safeguard_class",
]
