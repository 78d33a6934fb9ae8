"""Actuators component: first-order servos of de, da, dr with position and optional rate limits
and a failure library (hardover, lock-in-place, loss of effectiveness, floating, runaway).

``model`` is the pure model (``ActuatorModel``, ``ServoConfig``, ``FailureConfig``, the names
``SURFACE_NAMES`` and ``FAILURE_MODE_NAMES``), ``effects`` the derivatives a static failure
leads to (``expected_derivatives``), ``fmu`` the pythonfmu adapter ``Actuators``; see
docs/actuators.md.
"""
