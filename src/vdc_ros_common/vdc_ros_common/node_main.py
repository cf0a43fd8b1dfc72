"""The Jazzy ``main()`` pattern: init, spin, clean shutdown on Ctrl-C, exit codes."""

from __future__ import annotations

import faulthandler
import signal
import sys
from collections.abc import Callable, Sequence

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node

EXIT_RUNTIME_FAULT = 1
EXIT_BAD_PARAMETER = 2
EXIT_IO_ERROR = 3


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
    line naming the parameter and gives exit code 2; an ``OSError`` (a file it cannot
    write) gives exit code 3. Ctrl-C, SIGTERM or an external shutdown ends the spin
    cleanly; the node's ``close()`` (if any) runs before the context shuts down. A node
    may end its own run by calling ``rclpy.try_shutdown()``, and report a fault in that run
    by setting its ``exit_code`` attribute (exit code 1).
    """
    # A process that does not stop on SIGINT gets SIGUSR1 before SIGKILL (graph.Graph.stop):
    # every thread's stack then goes to stderr, so a hang leaves its cause in the log.
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    rclpy.init(args=args)
    node: Node | None = None
    name = getattr(factory, '__name__', 'node')
    try:
        try:
            node = factory()
        except ValueError as exc:
            print(f'[FATAL] [{name}]: invalid parameter: {exc}', file=sys.stderr, flush=True)
            return EXIT_BAD_PARAMETER
        except OSError as exc:
            print(f'[FATAL] [{name}]: {exc}', file=sys.stderr, flush=True)
            return EXIT_IO_ERROR
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        try:
            executor.spin()
        except Exception:
            # SIGTERM's handler shuts the context down; a wait set being built at that
            # moment raises RCLError ('context is not valid') instead of
            # ExternalShutdownException. After a shutdown that is the end of the spin.
            if rclpy.ok():
                raise
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            close = getattr(node, 'close', None)
            if callable(close):
                close()
            node.destroy_node()
        rclpy.try_shutdown()
    return int(getattr(node, 'exit_code', 0) or 0)
