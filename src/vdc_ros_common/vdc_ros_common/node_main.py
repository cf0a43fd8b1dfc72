"""The Jazzy ``main()`` pattern: init, spin, clean shutdown on Ctrl-C, exit codes."""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node

EXIT_BAD_PARAMETER = 2


def flush_publishers(node: Node, timeout_s: float = 5.0) -> None:
    """Wait until every reliable subscriber has acknowledged what ``node`` published.

    A node that ends its own run (a bounded simulation, the end of a replay) calls this
    before shutting down, so the last messages are not lost with the process.
    """
    from rclpy.duration import Duration

    for publisher in node.publishers:
        publisher.wait_for_all_acked(Duration(seconds=timeout_s))


def run_node(factory: Callable[[], Node], args: Sequence[str] | None = None) -> int:
    """Create the node with ``factory`` and spin it until shutdown.

    A ``ValueError`` raised while the node is built (a bad parameter) is printed as one
    line naming the parameter and gives exit code 2. Ctrl-C or an external shutdown ends
    the spin cleanly; the node's ``close()`` (if any) runs before the context shuts down.
    A node may end its own run by calling ``rclpy.try_shutdown()``.
    """
    rclpy.init(args=args)
    node: Node | None = None
    try:
        node = factory()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as exc:
        name = node.get_name() if node is not None else getattr(factory, '__name__', 'node')
        print(f'[FATAL] [{name}]: invalid parameter: {exc}', file=sys.stderr, flush=True)
        return EXIT_BAD_PARAMETER
    finally:
        if node is not None:
            close = getattr(node, 'close', None)
            if callable(close):
                close()
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
