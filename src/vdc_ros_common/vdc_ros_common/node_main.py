"""The Jazzy ``main()`` pattern: init, spin, clean shutdown on Ctrl-C, exit codes."""

from __future__ import annotations

import faulthandler
import signal
import sys
from collections.abc import Callable, Sequence

import rclpy
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node

from vdc_common import exit_watchdog, realtime
from vdc_common.realtime import RealtimeConfig
from vdc_ros_common import entry

EXIT_RUNTIME_FAULT = 1
EXIT_BAD_PARAMETER = 2
EXIT_IO_ERROR = 3

#: The longest the middleware's teardown (destroy_node, context shutdown) may take once the
#: node's own close() is done [s]; then the process exits with its code (exit_watchdog).
TEARDOWN_TIMEOUT = 5.0


def flush_publishers(node: Node, timeout_s: float = 5.0) -> None:
    """Wait until every reliable subscriber has acknowledged what ``node`` published.

    A node that ends its own run (a bounded simulation, the end of a replay) calls this
    before shutting down, so the last messages are not lost with the process.
    """
    from rclpy.duration import Duration

    for publisher in node.publishers:
        publisher.wait_for_all_acked(Duration(seconds=timeout_s))


class ShutdownSignals:
    """SIGINT and SIGTERM of a node process: the first one ends the run, later ones do nothing.

    ``install`` puts ``handle`` on both signals before ``rclpy.init``; rclpy's own handlers,
    installed by ``init``, shut the context down and then chain to it. ``handle`` only
    counts the signal and raises nothing, at any stage:

    - While the executor spins, the context's shutdown ends the spin
      (ExternalShutdownException), so no KeyboardInterrupt lands in a callback (a bag
      write, the valve's 0 V).
    - While the nodes are built, ``run_nodes`` looks at ``received`` between the steps
      (``build``), and a step that touches the shut-down context fails ('context is not
      valid'); either ends the start with exit 0. A KeyboardInterrupt raised there instead
      could land in a C callback (llvmlite's object cache while numba compiles the
      plant's warm-up), where Python prints 'Exception ignored' and drops it.

    ``ignore`` starts the shutdown: rclpy's handlers are removed and both signals set to
    SIG_IGN for the rest of the process. SIG_IGN, not a Python function, because the
    interpreter resets Python-handled signals to their default action while it exits, and
    a late SIGINT would then kill the process (exit -2).
    """

    SIGNALS = entry.SIGNALS

    def __init__(self) -> None:
        self.received = 0

    def install(self) -> None:
        """Handle SIGINT and SIGTERM with ``handle``."""
        for signum in self.SIGNALS:
            signal.signal(signum, self.handle)

    def handle(self, signum: int, frame: object) -> None:
        """Signal handler: count the signal (``run_nodes`` and rclpy's shutdown act on it)."""
        del signum, frame
        self.received += 1

    def stop_requested(self) -> bool:
        """A signal was received: the spin ends (``LeanExecutor.stop_requested``).

        Python runs ``handle`` in the main thread, between two bytecodes: in the spinning
        thread itself. rclpy's handler shuts the context down from a thread of its own,
        which at SCHED_FIFO shares the loop's priority and CPU and may not run while the
        loop never sleeps; this flag does not wait for it.
        """
        return self.received > 0

    def ignore(self) -> None:
        """Shutdown has begun: ignore SIGINT and SIGTERM from here to the process's end."""
        from rclpy.signals import uninstall_signal_handlers

        uninstall_signal_handlers()  # (restores ``handle``)
        for signum in self.SIGNALS:
            signal.signal(signum, signal.SIG_IGN)


def logger_name(default: str, args: Sequence[str]) -> str:
    """The node's logger name as rclpy prints it (``arm1.recorder``), from its command line.

    For lines printed before the node exists (a bad parameter): the node's default name,
    with the ``__node:=`` / ``__name:=`` and ``__ns:=`` remaps of its ``--ros-args``
    applied (global ones, or ones prefixed with the default name).
    """
    name, namespace = default, ''
    ros = False
    items = list(args)
    for i, arg in enumerate(items):
        if arg == '--ros-args':
            ros = True
        elif arg == '--':
            ros = False
        elif ros and arg in ('-r', '--remap') and i + 1 < len(items):
            rule = items[i + 1]
            target, sep, rest = rule.partition(':')
            if sep and not target.startswith('__') and target == default:
                rule = rest
            if rule.startswith(('__node:=', '__name:=')):
                name = rule.split(':=', 1)[1]
            elif rule.startswith('__ns:='):
                namespace = rule.split(':=', 1)[1]
    return '.'.join([*(t for t in namespace.split('/') if t), name])


def run_node(factory: Callable[[], Node], args: Sequence[str] | None = None) -> int:
    """Create the node with ``factory`` and spin it until shutdown.

    A ``ValueError`` raised while the node is built (a bad parameter) is printed as one
    line naming the parameter and gives exit code 2; an ``OSError`` (a file it cannot
    write) gives exit code 3. Ctrl-C, SIGTERM or an external shutdown ends the spin
    cleanly; the node's ``close()`` (if any) runs before the context shuts down. A node
    may end its own run by calling ``rclpy.try_shutdown()``, and report a fault in that run
    by setting its ``exit_code`` attribute (exit code 1).

    Shutdown is signal-safe (``ShutdownSignals``): only the first SIGINT or SIGTERM counts.
    Once shutdown has begun, further ones (a second Ctrl-C, the one ``ros2 launch``
    forwards) are ignored to the end of the process, so ``close()`` (the recorder
    finalising its bag) always runs to completion and the exit code stays the node's own.

    Known, not solved at its cause: under heavy load rclpy's ``destroy_node()`` was seen
    four times to block for good in a lock-step trajectory node after Ctrl-C, inside
    ``destroy_when_not_in_use`` and holding the GIL (not reproduced in 27 tries on a quiet
    machine nor in 70 under a background load). No Python thread can act then, so the
    teardown runs under ``exit_watchdog``: a libc timer that, ``TEARDOWN_TIMEOUT`` after
    ``close()`` finished, writes one WARN line and ends the process with the node's own
    exit code. Its work is done by then (the bag finalised, the valve at 0 V); what is
    lost is the DDS goodbye, so peers see the node leave when its lease expires. A
    supervisor that gives up first (``graph.Graph.stop``) appends gdb's native stacks of
    the hung process to its log.
    """
    return run_nodes([factory], args)


def build(factories: Sequence[Callable[[], Node]], names: Sequence[str], nodes: list[Node],
          prepare: Callable[[list[Node]], None] | None, signals: ShutdownSignals) -> int | None:
    """Build the nodes into ``nodes`` and run ``prepare``; an exit code if the start ends.

    A bad parameter (``ValueError``) is one line naming it and exit code 2, a file the node
    cannot write (``OSError``) exit code 3. A signal received by then (``signals``) ends
    the start with exit code 0. ``None``: every node is built, go on.
    """
    steps: list[tuple[str, Callable[[], None]]] = [
        (name, lambda factory=factory: nodes.append(factory()))
        for factory, name in zip(factories, names, strict=True)]
    if prepare is not None:
        steps.append((names[0], lambda: prepare(nodes)))
    for name, step in steps:
        if signals.received:
            return 0
        try:
            step()
        except ValueError as exc:
            print(f'[FATAL] [{name}]: invalid parameter: {exc}', file=sys.stderr, flush=True)
            return EXIT_BAD_PARAMETER
        except OSError as exc:
            print(f'[FATAL] [{name}]: {exc}', file=sys.stderr, flush=True)
            return EXIT_IO_ERROR
    return 0 if signals.received else None


def run_nodes(factories: Sequence[Callable[[], Node]], args: Sequence[str] | None = None,
              prepare: Callable[[list[Node]], None] | None = None) -> int:
    """``run_node`` for several nodes in one process and one executor (composition).

    The nodes are built in order; the first one's ``realtime`` settings (``realtime.*``)
    apply to the process and pick the executor. ``prepare`` gets the built nodes before
    the spin. Each node's ``close()`` runs at the end, in reverse order; the exit code is
    the highest of the nodes' ``exit_code``.
    """
    # A process that does not stop on SIGINT gets SIGUSR1 before SIGKILL (graph.Graph.stop):
    # every thread's stack then goes to stderr, so a hang leaves its cause in the log.
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    signals = ShutdownSignals()
    signals.install()  # before rclpy.init: rclpy's handlers chain to these
    nodes: list[Node] = []
    executor: Executor | None = None
    argv = sys.argv if args is None else args
    # The node's name for lines printed before it exists (its class's NAME, remapped).
    names = [logger_name(str(getattr(f, 'NAME', getattr(f, '__name__', 'node'))), argv)
             for f in factories]
    try:
        rclpy.init(args=args)
        try:
            code = build(factories, names, nodes, prepare, signals)
            if code is not None:
                return code
            config = realtime_config(nodes[0])
            apply_realtime(nodes[0], config)
            if signals.received:  # (an executor built on a shut-down context fails)
                return 0
            kind = config.executor
            executor = make_executor(kind, config.spin_margin, config.intra_process,
                                     stop_requested=signals.stop_requested,
                                     fifo=config.priority > 0)
            for node in nodes:
                executor.add_node(node)
        except Exception:
            # A signal while the nodes are built: rclpy's handler shut the context down
            # under them (RCLError 'context is not valid'). That is a stop, not a fault.
            if signals.received == 0 and rclpy.ok():
                raise
            return 0
        if signals.received:
            return 0
        try:
            spin(executor, kind, signals.stop_requested)
        except Exception:
            # SIGTERM's handler shuts the context down; a wait set being built at that
            # moment raises RCLError ('context is not valid') instead of
            # ExternalShutdownException. After a shutdown that is the end of the spin.
            if rclpy.ok():
                raise
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        signals.ignore()
        routes = getattr(executor, 'intra_process_report', None)
        report = routes() if len(nodes) > 1 and callable(routes) else None
        if report is not None:
            nodes[0].get_logger().info(report)
        if executor is not None:
            # A spin that ended inside a callback (a publish after the context was shut
            # down) leaves the executor's wait generator suspended with the node's handles
            # in use; destroy_node() would then wait for them forever. This drops it.
            executor.shutdown(timeout_sec=0.0)
        for node in reversed(nodes):
            close = getattr(node, 'close', None)
            if callable(close):
                close()
        code = exit_code(nodes)
        watchdog = arm_teardown_watchdog(names[0], code) if nodes else None
        for node in reversed(nodes):
            node.destroy_node()
        rclpy.try_shutdown()
        if watchdog is not None:
            watchdog.cancel()
    return exit_code(nodes)


def exit_code(nodes: Sequence[Node]) -> int:
    """The highest ``exit_code`` the nodes report (0 if none)."""
    return max((int(getattr(node, 'exit_code', 0) or 0) for node in nodes), default=0)


def arm_teardown_watchdog(name: str, code: int) -> exit_watchdog.ExitWatchdog | None:
    """Bound the middleware's teardown: exit with ``code`` after ``TEARDOWN_TIMEOUT``."""
    sys.stdout.flush()
    sys.stderr.flush()
    return exit_watchdog.arm(
        TEARDOWN_TIMEOUT, code,
        f'[WARN] [{name}]: rclpy teardown still blocked {TEARDOWN_TIMEOUT:g} s after the '
        f'node closed (known Fast DDS / rclpy hang); exiting with code {code}; errno')


def make_executor(kind: str, spin_margin: float = 0.0, intra_process: bool = False,
                  stop_requested: Callable[[], bool] | None = None, fifo: bool = False
                  ) -> Executor:
    """An executor of one of ``vdc_common.realtime.EXECUTORS``.

    ``spin_margin``, ``intra_process``, ``stop_requested`` and ``fifo`` (yield the CPU
    before a wait that cannot sleep) are the lean executor's (``LeanExecutor``).
    """
    if kind == 'events':
        from rclpy.experimental import EventsExecutor

        return EventsExecutor()
    if kind == 'lean':
        from vdc_ros_common.lean_executor import LeanExecutor

        lean = LeanExecutor(spin_margin=spin_margin, intra_process=intra_process,
                            stop_requested=stop_requested)
        lean.yield_when_behind = fifo
        return lean
    return SingleThreadedExecutor()


def spin(executor: Executor, kind: str,
         stop_requested: Callable[[], bool] | None = None) -> None:
    """Spin until the context shuts down, or ``stop_requested()`` (checked every 0.1 s).

    The lean executor asks ``stop_requested`` itself. The others are driven by
    ``spin_once`` in a loop, so that a signal counted in the main thread ends the spin even
    when rclpy's own signal thread cannot run (``ShutdownSignals``). The EventsExecutor
    needs that loop anyway: its own ``spin()`` in rclpy 7.1.5 ran a timer once and then
    never again, nor returned on shutdown (measured here); ``spin_once`` runs every ready
    callback and returns, and the context's shutdown wakes it (``EventsExecutor``
    registers ``wake`` on the context).
    """
    if kind == 'lean' or (kind != 'events' and stop_requested is None):
        executor.spin()
        return
    while rclpy.ok() and not (stop_requested is not None and stop_requested()):
        executor.spin_once(timeout_sec=0.1)


def realtime_config(node: Node) -> RealtimeConfig:
    """The node's ``realtime`` settings (``declare_realtime``), or the defaults if it has none."""
    config = getattr(node, 'realtime', None)
    return config if isinstance(config, RealtimeConfig) else RealtimeConfig()


def apply_realtime(node: Node, config: RealtimeConfig) -> None:
    """Apply ``config`` (the node's ``realtime_config``) to this process.

    What was applied goes to the log as one INFO line; each refusal as one WARN line, and
    the node runs on without it.
    """
    if not config.active:
        return
    done, refused = realtime.apply(config)
    if done:
        node.get_logger().info('real time: ' + ', '.join(done))
    for line in refused:
        node.get_logger().warning('real time: ' + line)
