"""die_with_parent: a process whose parent is killed gets SIGTERM (Linux)."""

import os
import subprocess
import sys
import time

import pytest

#: A parent that starts a child, prints the child's pid, and waits to be killed.
PARENT = """
import subprocess, sys
child = subprocess.Popen([sys.executable, "-c", sys.argv[1]])
print(child.pid, flush=True)
child.wait()
"""
#: The child: asks for SIGTERM at its parent's death, reports it, and exits 7 on it.
CHILD = """
import signal, sys, time
from vdc_common.process import die_with_parent
assert die_with_parent()
def stop(signum, frame):
    print("SIGTERM", flush=True)
    sys.exit(7)
signal.signal(signal.SIGTERM, stop)
print("ready", flush=True)
time.sleep(600)
"""


@pytest.mark.skipif(not sys.platform.startswith('linux'), reason='prctl is Linux')
def test_a_child_gets_sigterm_when_its_parent_is_sigkilled(tmp_path):
    out = tmp_path / 'child.log'
    with out.open('w') as log:
        parent = subprocess.Popen([sys.executable, '-c', PARENT, CHILD], stdout=log,
                                  env={'PYTHONPATH': ':'.join(sys.path)})
    deadline = time.monotonic() + 60.0
    while 'ready' not in out.read_text() and time.monotonic() < deadline:
        time.sleep(0.05)
    child = int(out.read_text().split()[0])
    parent.kill()
    parent.wait()
    while 'SIGTERM' not in out.read_text() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert out.read_text().split()[1:] == ['ready', 'SIGTERM']
    with pytest.raises(ProcessLookupError):
        while time.monotonic() < deadline:
            os.kill(child, 0)  # until the orphan is gone (init reaps it)
            time.sleep(0.05)

