"""vdc_ros_common.entry: a signal while a node's modules import is a stop, not a fault.

Each case runs ``held_main`` in a process of its own, on a stand-in node module whose import
takes a while (``SLOW_MODULE``), and signals it as ``ros2 launch`` or a terminal would.
The installed executables are signalled across their start in ``vdc_bringup``'s
``test_shutdown.py``.
"""

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

#: A node module: its import takes IMPORT_S; main() prints 'ran' and returns its exit code.
SLOW_MODULE = """
import sys, time
print('importing', flush=True)
time.sleep(float(sys.argv[1]))

def main():
    print('ran', flush=True)
    time.sleep(float(sys.argv[2]))
    return int(sys.argv[3])
"""
IMPORT_S = 1.0
RUNNER = 'from vdc_ros_common.entry import held_main; ' \
         'raise SystemExit(held_main("slow_node"))'


def start(tmp_path: Path, import_s: float, main_s: float, code: int) -> subprocess.Popen[str]:
    (tmp_path / 'slow_node.py').write_text(SLOW_MODULE)
    src = Path(__file__).resolve().parents[1]
    common = src.parent / 'vdc_common'  # entry's one dependency (vdc_common.process)
    env = {'PYTHONPATH': f'{tmp_path}:{src}:{common}', 'PATH': '/usr/bin:/bin'}
    proc = subprocess.Popen([sys.executable, '-c', RUNNER, str(import_s), str(main_s),
                             str(code)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env)
    assert proc.stdout is not None
    assert proc.stdout.readline().strip() == 'importing'
    return proc


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM])
def test_a_signal_during_the_import_stops_the_node_before_it_runs(tmp_path, signum):
    proc = start(tmp_path, IMPORT_S, 0.0, 5)
    begin = time.monotonic()
    proc.send_signal(signum)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    assert 'ran' not in out  # the node's main was not called
    assert time.monotonic() - begin >= 0.5 * IMPORT_S  # the import was not cut short
    assert f'{signal.Signals(signum).name} while starting: stopped before the node ran' in err
    assert 'Traceback' not in err


def test_a_signal_after_the_import_before_the_nodes_handlers_is_a_clean_stop(tmp_path):
    proc = start(tmp_path, 0.0, 5.0, 5)
    assert proc.stdout is not None
    assert proc.stdout.readline().strip() == 'ran'
    proc.send_signal(signal.SIGINT)  # main() installed no handler: the hold raises
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    assert 'Traceback' not in err and 'while starting' not in err


def test_without_a_signal_the_exit_code_is_mains(tmp_path):
    proc = start(tmp_path, 0.0, 0.0, 5)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 5, err
    assert out.strip() == 'ran'
