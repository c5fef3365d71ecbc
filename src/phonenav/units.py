"""Unit constants: multiply to go to SI, divide to come back.

``G0`` is the *unit* g (9.80665 m/s^2 exactly, as datasheets and phone apps use it for "g", "mg",
"ug"). Local gravity - the magnitude of the gravity vector where the phone is - is a physics
parameter, not a unit: see :data:`phonenav.frames.GRAVITY` (the default) and
:func:`phonenav.frames.local_gravity` (from latitude and height).
"""

from __future__ import annotations

import math

G0 = 9.80665
"""The unit g, m/s^2 per g (CGPM 1901; what datasheets and phone loggers call 1 g)."""
MG = 1e-3 * G0
"""m/s^2 per milli-g."""
UG = 1e-6 * G0
"""m/s^2 per micro-g."""
DEG = math.pi / 180.0
"""rad per degree."""
DPS = DEG
"""rad/s per deg/s."""
DPH = DEG / 3600.0
"""rad/s per deg/h."""
HOUR = 3600.0
"""s per hour."""
SQRT_HOUR = 60.0
"""sqrt(s) per sqrt(h): a random walk in x/sqrt(h) is x/60 per sqrt(s)."""
EARTH_RATE = 7.292115e-5
"""Earth's rotation rate w.r.t. inertial space, rad/s (WGS-84)."""
