"""SI unit conversions used across the suite: the one place each factor is defined.

Everything inside the suite is SI (rad, Pa, s, V). These convert at the edges: tables and
plots in degrees and bar, integer-nanosecond stamps.
"""

import math

#: One degree [rad].
DEG = math.pi / 180.0
#: Radians to degrees [deg/rad].
RAD2DEG = 180.0 / math.pi
#: One bar [Pa].
BAR = 1.0e5
#: Nanoseconds per second [ns/s].
NS_PER_S = 1_000_000_000
