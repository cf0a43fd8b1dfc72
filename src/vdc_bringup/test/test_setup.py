"""A fresh clone with no ROS set-up: ``make setup``, then ``make test-core`` and ``make analyze``.

Analysis and the core tests are promised to need nothing but ``make setup`` (requirements.txt
from PyPI). This clones the repository's committed HEAD into a temporary directory, strips
every ROS variable from the environment and runs the README's commands there. Marked
``setup`` (the inner ``make test-core`` deselects it, so it does not recurse).
"""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
ROS_VARIABLES = ('AMENT_PREFIX_PATH', 'CMAKE_PREFIX_PATH', 'COLCON_PREFIX_PATH', 'PYTHONPATH',
                 'ROS_DISTRO', 'ROS_VERSION', 'ROS_PYTHON_VERSION', 'RMW_IMPLEMENTATION',
                 'LD_LIBRARY_PATH', 'VIRTUAL_ENV', 'VDC_CORE_ONLY')

pytestmark = pytest.mark.setup


def clean_environment() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ROS_VARIABLES}
    env['PATH'] = os.pathsep.join(p for p in env.get('PATH', '').split(os.pathsep)
                                  if '.venv' not in p and 'install' not in p)
    return env


def run(cmd: list[str], cwd: Path, env: dict[str, str], timeout: float) -> str:
    result = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True,
                            timeout=timeout)
    assert result.returncode == 0, f'{" ".join(cmd)} failed:\n{result.stdout[-3000:]}\n' \
                                   f'{result.stderr[-3000:]}'
    return result.stdout


@pytest.mark.skipif(shutil.which('git') is None, reason='needs git')
def test_fresh_clone_setup_then_test_core_and_analyze(tmp_path):
    clone = tmp_path / 'clone'
    env = clean_environment()
    run(['git', 'clone', '--quiet', str(ROOT), str(clone)], tmp_path, env, 120)
    assert not (clone / '.venv').exists() and not (clone / 'install').exists()
    run(['make', 'setup'], clone, env, 1200)
    python = clone / '.venv' / 'bin' / 'python'
    probe = subprocess.run([str(python), '-c', 'import rclpy'], capture_output=True, env=env)
    assert probe.returncode != 0, 'make setup alone must not bring ROS in'
    out = run(['make', 'test-core'], clone, env, 1800)
    assert ' passed' in out and ' failed' not in out
    # A bag to analyse, written without ROS by the clone's own code.
    bag = tmp_path / 'bag'
    source = ':'.join(str(p) for p in sorted((clone / 'src').glob('*')) if p.is_dir())
    script = ('import numpy as np; from vdc_bags import synthetic; from vdc_common.runlog '
              'import RunLog; t = np.arange(0.0, 3.0, 1e-3); '
              'log = RunLog.from_mapping({"t": t, "theta_d": 0.2 + 0.17 * np.sin(t), '
              '"theta": 0.2 + 0.17 * np.sin(t - 0.01), "u": 0.1 * np.cos(t), '
              '"u_d": 0.1 * np.cos(t), "saturated": 0 * t, "p_a": 5e6 + 0 * t, '
              '"p_b": 4e6 + 0 * t, "p_s": 1e7 + 0 * t, "omega_d": 0.17 * np.cos(t)}); '
              f'synthetic.write_run(log, __import__("pathlib").Path("{bag}"))')
    run([str(python), '-c', script], clone, {**env, 'PYTHONPATH': source}, 300)
    report = tmp_path / 'report'
    run(['make', 'analyze', f'BAGS={bag}', f'OUT={report}'], clone, env, 600)
    assert (report / 'summary.json').exists() and (report / 'report.md').exists()
