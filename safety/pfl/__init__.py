"""Power and force limiting under the slow-downs (the safeguards' ``pfl`` option).

* :mod:`~fenceless.safety.pfl.regions`: which ISO/TS 15066 body regions a robot's links can reach
  (height bands of an upright worker);
* :mod:`~fenceless.safety.pfl.floor`: the override floor at which a contact with the most
  restrictive of them stays within its limit (:func:`~fenceless.safety.pfl.floor.pfl_floor`).
"""
