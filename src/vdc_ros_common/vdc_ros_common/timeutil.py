"""Integer-nanosecond time stamps, so that a lock-step tick k is exactly k * period."""

from builtin_interfaces.msg import Time

from vdc_common.units import NS_PER_S


def to_time(ns: int) -> Time:
    """builtin_interfaces/Time from integer nanoseconds."""
    return Time(sec=ns // NS_PER_S, nanosec=ns % NS_PER_S)


def to_ns(stamp: Time) -> int:
    """Integer nanoseconds of a builtin_interfaces/Time."""
    return stamp.sec * NS_PER_S + stamp.nanosec


def period_ns(period_s: float) -> int:
    """A control period in integer nanoseconds (1 ms -> 1_000_000)."""
    return int(round(period_s * NS_PER_S))
