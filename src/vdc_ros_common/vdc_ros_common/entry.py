"""The suite's node executables, started with Ctrl-C held while their modules import.

A SIGINT that lands while Python initialises a C extension does not come out as a
KeyboardInterrupt. The extension's init fails instead, and the import raises
``ImportError: initialization failed`` with rclpy's hint that "the C extension
'_rclpy_pybind11' isn't present on the system". A node stopped in its first second
(``ros2 launch`` or ``graph.Graph.stop`` ending a graph whose other node failed at start)
then exits 1 with that misleading message; in pure Python code the same SIGINT gives
exit -2 and a KeyboardInterrupt traceback. Both are reports of a fault where there is none.

``held_main`` imports the node's module with SIGINT and SIGTERM recorded, not raised.
If one came, the node is stopped before it ran: one line says so and the exit code is 0,
as for a signal while the node is being built (``node_main.run_nodes``). After the
import the same handler raises KeyboardInterrupt, as Ctrl-C does, until ``run_nodes``
installs its own (``node_main.ShutdownSignals``).

Each console script of a node package names one of the functions below (its
``setup.py``), so the executables of the graph are listed here in one place. This module
imports nothing of ROS or numpy: it runs before any of them is loaded. Its first act is
``vdc_common.process.die_with_parent``: a node whose launcher dies gets SIGTERM.
"""

from __future__ import annotations

import importlib
import os
import signal
import sys
from collections.abc import Callable
from types import FrameType

from vdc_common.process import die_with_parent

#: The signals that stop a node (a terminal's Ctrl-C, ``ros2 launch``, ``kill``).
SIGNALS = (signal.SIGINT, signal.SIGTERM)


class ImportHold:
    """Signal handler: record the signals during the import, raise KeyboardInterrupt after."""

    def __init__(self) -> None:
        self.importing = True
        self.held: list[int] = []

    def __call__(self, signum: int, frame: FrameType | None) -> None:
        """Hold ``signum`` while importing; afterwards stop as Ctrl-C does."""
        del frame
        if self.importing:
            self.held.append(signum)
            return
        raise KeyboardInterrupt


def held_main(module: str, attr: str = 'main') -> int:
    """Import ``module`` with SIGINT and SIGTERM held, then return ``module.attr()``.

    Args:
        module: The node's module, e.g. ``'hydraulic_plant_sim.plant_node'``.
        attr: Its entry function, which returns the exit code.

    Returns:
        The entry function's exit code, or 0 if a signal came during the import (the
        entry function is then not called) or before the node installed its own handlers.
    """
    die_with_parent()  # a launcher that dies (even by SIGKILL) stops the node: SIGTERM
    hold = ImportHold()
    for signum in SIGNALS:
        signal.signal(signum, hold)
    main = getattr(importlib.import_module(module), attr)
    hold.importing = False
    if hold.held:
        name = os.path.basename(sys.argv[0]) or module
        print(f'[INFO] [{name}]: {signal.Signals(hold.held[0]).name} while starting: '
              'stopped before the node ran', file=sys.stderr, flush=True)
        return 0
    try:
        code = int(main())
    except KeyboardInterrupt:  # before run_nodes installed its handlers: a stop, no fault
        code = 0
    return exit_now(code)


def exit_now(code: int) -> int:
    """End the process with ``code`` once the node's own teardown is done.

    The node has closed (its bag finalised, the valve at 0 V) and rclpy has shut down;
    what the interpreter would still do is tear its modules down and collect their
    objects, 0.1-0.2 s of CPU for a node's imports here, which under a load that keeps the
    cores busy stretched a stop past 1 s. The ``atexit`` functions run, the standard
    streams are flushed, and the process ends (``os._exit``).
    """
    import atexit

    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(code & 0xFF)


def node_entry(module: str, command: str) -> Callable[[], int]:
    """The console-script function of one node executable: ``held_main(module)``."""
    def entry() -> int:
        return held_main(module)

    entry.__doc__ = f'``{command}``: ``{module}.main`` with Ctrl-C held while it imports.'
    return entry


plant_sim = node_entry('hydraulic_plant_sim.plant_node', 'ros2 run hydraulic_plant_sim plant_sim')
trajectory_gen = node_entry('trajectory_gen.trajectory_node',
                            'ros2 run trajectory_gen trajectory_gen')
vdc_controller = node_entry('vdc_controller.controller_node',
                            'ros2 run vdc_controller vdc_controller')
recorder = node_entry('vdc_bags.recorder_node', 'ros2 run vdc_bags recorder')
replay = node_entry('vdc_bags.replay_node', 'ros2 run vdc_bags replay')
hardware_bridge = node_entry('vdc_hardware_bridge.bridge_node',
                             'ros2 run vdc_hardware_bridge hardware_bridge')
lockstep_composed = node_entry('vdc_bringup.composed', 'ros2 run vdc_bringup lockstep_composed')
