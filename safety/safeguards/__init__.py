"""The built-in safeguards, one module each (imported and registered by :mod:`safety.registry`).

* ``none``: s = 1 always (the baseline that shows a scenario is dangerous);
* ``zones``: static ISO 13855 scanner fields with a latched protective stop;
* ``ssm``: ISO/TS 15066 speed and separation monitoring;
* ``predictive``: the paper's method, live on range sensors.
"""
