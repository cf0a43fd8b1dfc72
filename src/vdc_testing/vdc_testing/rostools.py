"""Where the real ROS 2 command line (``ros2``) and the ``mcap`` CLI come from, for tests.

``ros2_env(root)`` is the environment in which ``ros2`` and ``mcap`` are on PATH: the
caller's own when ``ros2`` is already there (a Jazzy install), else the one
``<root>/.ros-tools/activate.sh`` sets up (the upstream sources built into the project;
in a git worktree, also the main checkout's),
with the project's ``install/local_setup.bash`` sourced on top so that ``ros2 run`` and
``ros2 launch`` find its packages. ``mcap_doctor(path)`` runs ``mcap doctor`` on a bag.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

#: Where the project builds the real tools (git-ignored).
TOOLS_DIR = '.ros-tools'


class ToolsMissingError(RuntimeError):
    """Neither ``ros2`` on PATH nor the project's ``.ros-tools`` build."""


def tool_roots(root: Path) -> list[Path]:
    """``root``, then the main checkout of the repository when ``root`` is a git worktree."""
    roots = [root]
    try:
        common = subprocess.run(['git', '-C', str(root), 'rev-parse', '--git-common-dir'],
                                capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return roots
    main = (root / common).resolve().parent
    return roots if main == root else [*roots, main]


def ros2_env(root: Path | str) -> dict[str, str]:
    """The environment in which ``ros2`` and ``mcap`` run, with ``root``'s packages.

    Args:
        root: the project's checkout (its ``install/`` and, if built, ``.ros-tools/``).

    Raises:
        ToolsMissingError: no ``ros2`` on PATH and no ``<root>/.ros-tools/activate.sh``.
    """
    root = Path(root).resolve()
    env = dict(os.environ)
    if shutil.which('ros2', path=env.get('PATH')) is not None:
        return env
    activate = next((p / TOOLS_DIR / 'activate.sh' for p in tool_roots(root)
                     if (p / TOOLS_DIR / 'activate.sh').is_file()), None)
    if activate is None:
        raise ToolsMissingError(f'no ros2 on PATH and no {TOOLS_DIR}/activate.sh in {root} or '
                           'its main checkout')
    setup = root / 'install' / 'local_setup.bash'
    script = f'source {activate} && ' + (f'source {setup} && ' if setup.is_file() else '')
    out = subprocess.run(['bash', '-c', script + 'env -0'], env=env, check=True,
                         capture_output=True).stdout
    env = dict(item.split('=', 1) for item in out.decode().split('\0') if '=' in item)
    venv = root / '.venv'
    if venv.is_dir():  # the project's Python packages (rclpy's wheels) for ament
        env['AMENT_PREFIX_PATH'] = f'{env.get("AMENT_PREFIX_PATH", "")}:{venv}'.lstrip(':')
    return env


def mcap_doctor(path: Path | str, env: dict[str, str] | None = None
                ) -> subprocess.CompletedProcess[str]:
    """``mcap doctor <path>``: its exit code 0 means a valid file (stdout and stderr kept)."""
    env = env if env is not None else dict(os.environ)
    mcap = shutil.which('mcap', path=env.get('PATH'))
    if mcap is None:
        raise ToolsMissingError('no mcap on PATH (ros2_env puts the built one there)')
    return subprocess.run([mcap, 'doctor', str(path)], env=env, capture_output=True,
                          text=True, timeout=120)
