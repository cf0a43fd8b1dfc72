"""What one message costs a node in rclpy: Python message objects against serialized bytes.

The loop's CPU per tick (``bench_lockstep.py``) is mostly rclpy's, not the control law's.
This measures the per-message pieces of it side by side, for the suite's smallest and
largest per-tick messages: building a message and publishing it, publishing the same
message already serialized (``Publisher.publish(bytes)``), building it alone,
deserializing it (what a subscription does before the callback), and serializing it.
The ratio message / bytes is what a node would save by reading and writing the CDR bytes
itself (the next lever, not yet taken).
"""

import sys
import time
from collections.abc import Callable
from typing import Any

import rclpy
from rclpy.serialization import deserialize_message, serialize_message

from vdc_interfaces.msg import ControllerStatus, Encoder
from vdc_ros_common import topics

N = 5000


def per_message(fn: Callable[[int], object], n: int = N) -> float:
    """Mean wall time of ``fn(i)`` over ``n`` calls [s]."""
    begin = time.perf_counter()
    for i in range(n):
        fn(i)
    return (time.perf_counter() - begin) / n


def main() -> int:
    rclpy.init()
    node = rclpy.create_node('bench_messages')
    print(f'rclpy per message, {N} each, one process, no subscriber [us]')
    print(f'  {"message":>16s} {"bytes":>5s}  build+publish  publish bytes  (ratio)'
          '  build  deserialize  serialize')
    for cls in (Encoder, ControllerStatus):
        pub = node.create_publisher(cls, f'bench_{cls.__name__.lower()}', topics.DATA_QOS)
        msg = cls()
        if cls is ControllerStatus:
            msg.term_names = ['u_ff', 'u_fb', 'u_bsi']
            msg.term_units = ['V', 'V', 'V']
            msg.term_values = [0.1, 0.2, 0.3]
            msg.law = 'vdc_bsi'

        def build(i: int, cls: Any = cls) -> object:
            m = cls()
            m.header.stamp.sec = i
            return m

        data = serialize_message(msg)
        full = per_message(lambda i, pub=pub: pub.publish(build(i)))
        raw = per_message(lambda i, pub=pub, data=data: pub.publish(data))
        built = per_message(build)
        de = per_message(lambda i, data=data, cls=cls: deserialize_message(data, cls))
        ser = per_message(lambda i, msg=msg: serialize_message(msg))
        print(f'  {cls.__name__:>16s} {len(data):5d}  {full * 1e6:13.1f}  {raw * 1e6:13.1f}'
              f'  ({full / raw:4.1f}x)  {built * 1e6:5.1f}  {de * 1e6:11.1f}  {ser * 1e6:9.1f}')
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
