"""Names of the error state, the noise vector, the epoch flags and the filter modes.

Error state ``dx = [dp, dv, eps, db_a, db_g]`` (15), each block 3 long, at the offsets below;
driving noise ``w = [n_a, n_g, w_ba, w_bg]`` (12). The numba kernels use the plain-int
constants (numba freezes module globals at compile time); Python code may use the enums.
"""

from __future__ import annotations

from enum import IntEnum, IntFlag

#: Error-state dimension and its blocks: position, velocity, attitude, accel bias, gyro bias.
NX = 15
IP, IV, IE, IBA, IBG = 0, 3, 6, 9, 12
#: Driving-noise dimension and its blocks: accel white, gyro white, accel bias, gyro bias drive.
NW = 12
WA, WG, WBA, WBG = 0, 3, 6, 9
#: Offsets of the accel and gyro bias estimates in the per-epoch bias store (6).
B_ACCEL, B_GYRO = 0, 3
#: Length of a packed upper-triangular NX x NX covariance.
NPACKED = NX * (NX + 1) // 2

#: Segment means stored per epoch (what ``F`` is built from): mean ``R~`` (row-major 3x3),
#: mean velocity/attitude block ``A`` of ``F`` (row-major 3x3), mean corrected rate ``w^``,
#: then the epoch interval ``T`` (s).
SEG_R, SEG_A, SEG_W, SEG_T = 0, 9, 18, 21
NSEG = 22


class Mode(IntEnum):
    """Filter mode (Hallingstad's feedback matrix ``S*``): see :mod:`phonenav.eskf`.

    Attributes:
        FEEDBACK: total-state feedback (TKF): the error estimate is fed back into the nominal
            navigation solution after every update and reset to zero.
        LINEARIZED: linearised filter (LKF) about the open-loop strapdown solution, no feedback.
        EXTENDED: extended filter (EKF): linearised about the corrected solution, the correction
            applied to the output only.
    """

    FEEDBACK = 0
    LINEARIZED = 1
    EXTENDED = 2


class EpochFlag(IntFlag):
    """What happens at a covariance epoch besides the time update (bits, combinable).

    Attributes:
        ZUPT: a zero-velocity (or known tremor velocity) update of ``v`` in n.
        ZARU: a zero angular-rate update of the gyro bias (the body does not turn).
        HEADING_HOLD: the yaw is held at the rest's reference yaw.
        HEADING_REFERENCE: the rest's first epoch, where the reference yaw is taken.
        BRIDGED: the interval ending here was interpolated by the reader (a drop-out): its samples
            are no measurements, so the sensor error over it is widened.
    """

    ZUPT = 1
    ZARU = 2
    HEADING_HOLD = 4
    #: the rest's first epoch: the heading-hold reference yaw is taken here
    HEADING_REFERENCE = 8
    #: the interval ending here was bridged (interpolated) by the reader: its samples are not
    #: measurements, the sensor error over it is widened (:mod:`phonenav.eskf.events`)
    BRIDGED = 16


# plain ints for the numba kernels
ZUPT = int(EpochFlag.ZUPT)
ZARU = int(EpochFlag.ZARU)
HEADING_HOLD = int(EpochFlag.HEADING_HOLD)
HEADING_REFERENCE = int(EpochFlag.HEADING_REFERENCE)
BRIDGED = int(EpochFlag.BRIDGED)
