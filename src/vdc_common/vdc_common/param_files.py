"""The parameter files of ``config/``: where they are, and the comment of each value.

Every value in ``config/*.yaml`` carries a comment with its unit in brackets and its
source (thesis table or equation, datasheet, or "estimate" with the reason).
``parameter_sources`` reads those comments so that the nodes put them in their parameter
descriptors (``vdc_ros_common.params.declare_tree``): ``ros2 param describe`` then shows
what the file says, and the file stays the one place that says it. ``vdc_experiments.config``
reads the values.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[3]


def _config_dir() -> Path:
    """``$VDC_CONFIG_DIR``, else the source tree's ``config/``, else the installed share."""
    if 'VDC_CONFIG_DIR' in os.environ:
        return Path(os.environ['VDC_CONFIG_DIR'])
    source = REPO_ROOT / 'config'
    if (source / 'plant.yaml').exists():
        return source
    try:
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory('vdc_bringup')) / 'config'
    except (ImportError, LookupError, OSError):
        return source


CONFIG_DIR = _config_dir()



_ENTRY = re.compile(
    r'^(?P<indent>\s*)(?P<key>[^\s:#][^:#]*):(?P<value>[^#]*)(?:#\s?(?P<note>.*))?$')


def parameter_sources(name: str, directory: Path | str | None = None) -> dict[str, str]:
    """``{dotted_name: comment}`` of the values in the parameter file ``name``.

    The comment after each value states its unit in brackets and its source (thesis table
    or equation, datasheet, or "estimate" with the reason): the nodes put it in the
    parameter's descriptor, so ``ros2 param describe`` shows what the file says. Entries
    sit under ``<node>.ros__parameters`` (or ``/**``); a missing file gives ``{}``.

    Args:
        name: a file of ``config/``, e.g. ``plant.yaml``.
        directory: where it is (default ``CONFIG_DIR``).
    """
    path = Path(CONFIG_DIR if directory is None else directory) / name
    try:
        lines = path.read_text().splitlines()
    except OSError:
        return {}
    sources: dict[str, str] = {}
    stack: list[tuple[int, str]] = []  # (indent, key) of the open mappings
    for line in lines:
        match = _ENTRY.match(line)
        if match is None:
            continue
        indent = len(match['indent'])
        while stack and stack[-1][0] >= indent:
            stack.pop()
        key = match['key'].strip()
        names = [k for _, k in stack] + [key]
        if 'ros__parameters' in names[:-1] and match['value'].strip() and match['note']:
            dotted = '.'.join(names[names.index('ros__parameters') + 1:])
            sources[dotted] = match['note'].strip()
        stack.append((indent, key))
    return sources
