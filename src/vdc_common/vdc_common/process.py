"""A node process ends with the process that started it (no ROS, no numpy).

``ros2 launch``, ``ros2 run`` and the suite's own launcher stop their nodes with SIGINT
when they end normally. When they do not get that far (a launch that fails while it
starts its actions, a ``kill -9`` of the launcher, a crashed supervisor), the nodes would
run on with init as their parent: a controller waiting for input forever, a recorder
holding an unfinished bag. ``die_with_parent`` asks Linux to send the process SIGTERM when
its parent goes (``prctl(PR_SET_PDEATHSIG)``), and the node then stops as on a Ctrl-C:
the valve at 0 V, the bag finalised.

Linux sends the signal when the *thread* that started the process ends, so a supervisor
must start node processes from a thread that lives as long as they do (its main thread).
"""

from __future__ import annotations

import ctypes
import signal
import sys

#: ``PR_SET_PDEATHSIG`` of ``<linux/prctl.h>``.
PR_SET_PDEATHSIG = 1


def die_with_parent(signum: int = signal.SIGTERM) -> bool:
    """Have the kernel send ``signum`` to this process when its parent exits.

    Call it first thing in the process. A parent that died before the call is not
    noticed: a process whose parent is init (``docker run ... ros2 run``) is legitimate.

    Returns:
        True if the request was made (Linux), False where ``prctl`` is not available.
    """
    if not sys.platform.startswith('linux'):
        return False
    libc = ctypes.CDLL(None, use_errno=True)
    return bool(libc.prctl(PR_SET_PDEATHSIG, int(signum), 0, 0, 0) == 0)
