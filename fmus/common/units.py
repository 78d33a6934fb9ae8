"""Angle units: the one place where the degree is defined.

Everything inside the project is SI and radians; degrees appear only at the edges (scenario
keys ending in ``_deg``, report tables, plot axes), always through this constant:
``angle_rad = angle_deg * DEG`` and ``angle_deg = angle_rad / DEG``.
"""

from __future__ import annotations

import math

DEG = math.pi / 180.0
"""[rad] one degree."""
