"""The repository's single lint setup (ruff: 99 columns, single quotes) passes."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]


def test_ruff_is_clean():
    result = subprocess.run([sys.executable, '-m', 'ruff', 'check', str(ROOT)],
                            capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 0, result.stdout + result.stderr


def test_core_modules_never_import_ros():
    core = ['hydraulic_plant_sim', 'vdc_controller', 'trajectory_gen', 'vdc_bringup',
            'vdc_hardware_bridge']
    offenders = []
    for package in core:
        for path in (ROOT / 'src' / package / package).glob('*.py'):
            if path.name.endswith('_node.py'):
                continue  # the ROS layer: one node class per file, mapping topics onto the core
            text = path.read_text()
            if 'import rclpy' in text or 'from rclpy' in text:
                offenders.append(str(path))
    assert not offenders
