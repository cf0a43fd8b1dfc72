"""Read the ROS 2 parameter files in ``config/`` without ROS.

The files use the standard ``--params-file`` layout::

    node_name:
      ros__parameters:
        name: value
        section: {name: value}

Nested mappings flatten to ROS's dotted parameter names (``section.name``).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import yaml

from hydraulic_plant_sim import PlantParams
from trajectory_gen import Profile, make_profile
from vdc_controller.presets import flatten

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


class ConfigError(ValueError):
    """A parameter file is missing, malformed or lacks the node's section."""


def load_node_parameters(path: Path | str, node: str) -> dict[str, Any]:
    """Flat ``{dotted_name: value}`` of ``node`` in the parameter file ``path``.

    Raises:
        ConfigError: if the file cannot be read or has no ``node.ros__parameters``.
    """
    path = Path(path)
    try:
        document = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(f'{path}: {exc}') from None
    try:
        params = document[node]['ros__parameters']
    except (KeyError, TypeError):
        raise ConfigError(f'{path}: no {node}.ros__parameters section') from None
    return flatten(params)


def plant_params(path: Path | str | None = None) -> PlantParams:
    """Validated plant parameters from ``config/plant.yaml`` (or ``path``)."""
    path = CONFIG_DIR / 'plant.yaml' if path is None else path
    flat = load_node_parameters(path, 'hydraulic_plant_sim')
    return PlantParams.from_mapping({k: v for k, v in flat.items() if not k.startswith('sim.')})


def controller_parameters(path: Path | str | None = None) -> dict[str, Any]:
    """Flat controller parameters from ``config/controller.yaml`` (or ``path``)."""
    path = CONFIG_DIR / 'controller.yaml' if path is None else path
    return load_node_parameters(path, 'vdc_controller')


def reference_profile(path: Path | str | None = None) -> Profile:
    """The profile selected in ``config/trajectory.yaml`` (or ``path``), validated."""
    path = CONFIG_DIR / 'trajectory.yaml' if path is None else path
    flat = load_node_parameters(path, 'trajectory_gen')
    kind = flat.get('profile', 'sine')
    prefix = f'{kind}.'
    params = {k[len(prefix):]: (tuple(v) if isinstance(v, list) else v)
              for k, v in flat.items() if k.startswith(prefix)}
    return make_profile(str(kind), **params)
