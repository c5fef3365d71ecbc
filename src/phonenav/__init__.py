"""phonenav: inertial navigation with a smartphone's accelerometer and gyroscope.

Conventions (frames, signs, units) are written once, in :mod:`phonenav.frames`.
"""

__version__ = "0.1.0"
