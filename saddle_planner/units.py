"""
Time units shared by the package: ROS stamps and clocks count nanoseconds, the model seconds.

No imports, so that any layer may use them.
"""

#: Nanoseconds in a second: `divmod(ns, NS_PER_S)` is a ROS Time's (sec, nanosec).
NS_PER_S = 1_000_000_000
#: Seconds in a nanosecond: `ns * S_PER_NS` is the time in seconds (as the literal 1e-9).
S_PER_NS = 1e-9
