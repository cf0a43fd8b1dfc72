"""Read the ROS 2 parameter files in ``config/`` without ROS.

The files use the standard ``--params-file`` layout::

    node_name:
      ros__parameters:
        name: value
        section: {name: value}

Nested mappings flatten to ROS's dotted parameter names (``section.name``).

Settings every node shares (``mode``, ``control_period``) are stated once, in the ``/**``
section of ``config/common.yaml``, which the launchers pass first to every node. The reader
merges them as ROS does, so offline tools see the values the nodes see: common.yaml's
``/**``, then the file's own ``/**``, then the file's ``node`` section, later entries
overriding earlier ones.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml  # YAMLError; values are read by vdc_common.param_files

from hydraulic_plant_sim import PlantParams
from trajectory_gen import Profile, make_profile
from vdc_common import param_files
from vdc_controller.presets import flatten

REPO_ROOT = Path(__file__).resolve().parents[3]


CONFIG_DIR = param_files.CONFIG_DIR
#: The parameter file every node gets first.
COMMON_FILE = 'common.yaml'
#: The DDS environment of every node (``dds_environment``; tools/rosenv reads it too).
DDS_FILE = 'dds.env'
#: The Fast DDS profile of one host alone (loopback only): the tests' (conftest.py).
LOCALHOST_PROFILE = 'fastdds_localhost.xml'
#: Names of the graph-wide parameters of ``common.yaml`` (declared by every node through
#: ``vdc_ros_common.params.declare_common``); they belong to no node's own settings.
COMMON_NAMES = ('mode', 'control_period')
WILDCARD = '/**'
_DEFAULT = object()


class ConfigError(ValueError):
    """A parameter file is missing, malformed or lacks the node's section."""


def dds_environment(path: Path | str | None = None) -> dict[str, str]:
    """The environment variables of ``config/dds.env``: ``NAME=value`` lines, ``#`` comments.

    A relative path in the value of a ``*_FILE`` variable (the Fast DDS profile) is made
    absolute against the file's directory, as tools/rosenv does.

    Raises:
        ConfigError: for a missing file or a line that is not ``NAME=value``.
    """
    path = Path(path) if path is not None else CONFIG_DIR / DDS_FILE
    try:
        text = path.read_text()
    except OSError as exc:
        raise ConfigError(f'{path}: {exc}') from None
    env: dict[str, str] = {}
    for number, line in enumerate(text.splitlines(), 1):
        line = line.strip()
        if not line or line.startswith('#'):
            continue
        name, sep, value = line.partition('=')
        if not sep or not name.isidentifier() or not value:
            raise ConfigError(f'{path}:{number}: expected NAME=value, got {line!r}')
        if name.endswith('_FILE'):
            value = str(path.parent.resolve() / value)  # an absolute value stays as it is
        env[name] = value
    return env


def _read(path: Path) -> Any:
    try:
        return param_files.load_file(path)
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(f'{path}: {exc}') from None


def _section(document: Any, name: str, path: Path) -> dict[str, Any] | None:
    """Flat ``name.ros__parameters`` of a parameter file's document (None if absent)."""
    if not isinstance(document, dict) or name not in document:
        return None
    try:
        params = document[name]['ros__parameters']
    except (KeyError, TypeError):
        raise ConfigError(f'{path}: no {name}.ros__parameters section') from None
    if not isinstance(params, dict):
        raise ConfigError(f'{path}: {name}.ros__parameters is not a mapping')
    return flatten(params)


def load_node_parameters(path: Path | str, node: str,
                         common: Path | str | None | object = _DEFAULT) -> dict[str, Any]:
    """Flat ``{dotted_name: value}`` of ``node``: what the node gets from these files.

    Args:
        path: the node's parameter file.
        node: the node's name (its section in ``path``).
        common: the file passed before it (default ``config/common.yaml``; None: none).

    Raises:
        ConfigError: if a file cannot be read, or ``path`` has no ``node.ros__parameters``.
    """
    path = Path(path)
    merged: dict[str, Any] = {}
    if common is _DEFAULT:
        common = CONFIG_DIR / COMMON_FILE
    if common is not None:
        common_path = Path(str(common))
        merged.update(_section(_read(common_path), WILDCARD, common_path) or {})
    document = _read(path)
    own = _section(document, node, path)
    if own is None:
        raise ConfigError(f'{path}: no {node}.ros__parameters section')
    merged.update(_section(document, WILDCARD, path) or {})
    merged.update(own)
    return merged


def _own(flat: dict[str, Any]) -> dict[str, Any]:
    """``flat`` without the graph-wide ``COMMON_NAMES``."""
    return {k: v for k, v in flat.items() if k not in COMMON_NAMES}


def common_parameters(path: Path | str | None = None) -> dict[str, Any]:
    """The graph-wide ``mode`` and ``control_period`` of ``config/common.yaml`` (or ``path``).

    Raises:
        ConfigError: if the file cannot be read or lacks ``/**`` or one of the names.
    """
    path = CONFIG_DIR / COMMON_FILE if path is None else Path(path)
    flat = _section(_read(path), WILDCARD, path)
    if flat is None or any(name not in flat for name in COMMON_NAMES):
        raise ConfigError(f'{path}: needs {WILDCARD}.ros__parameters with '
                          f'{" and ".join(COMMON_NAMES)}')
    return {name: flat[name] for name in COMMON_NAMES}


def plant_params(path: Path | str | None = None) -> PlantParams:
    """Validated plant parameters from ``config/plant.yaml`` (or ``path``)."""
    path = CONFIG_DIR / 'plant.yaml' if path is None else path
    flat = _own(load_node_parameters(path, 'hydraulic_plant_sim'))
    return PlantParams.from_mapping({k: v for k, v in flat.items() if not k.startswith('sim.')})


def plant_settings(path: Path | str | None = None) -> dict[str, Any]:
    """The simulator node's run settings ``sim.*`` of ``config/plant.yaml`` (or ``path``).

    Keys without the ``sim.`` prefix: ``duration``, ``initial_angle``, ``command_timeout``,
    ``required_subscribers``.
    """
    path = CONFIG_DIR / 'plant.yaml' if path is None else path
    flat = load_node_parameters(path, 'hydraulic_plant_sim')
    return {k[len('sim.'):]: v for k, v in flat.items() if k.startswith('sim.')}


def plant_initial_angle(path: Path | str | None = None) -> float:
    """``sim.initial_angle`` of ``config/plant.yaml`` (or ``path``) [rad].

    Raises:
        ConfigError: if the file does not set it.
    """
    settings = plant_settings(path)
    if 'initial_angle' not in settings:
        raise ConfigError(f'{path or CONFIG_DIR / "plant.yaml"}: no sim.initial_angle')
    return float(settings['initial_angle'])


def controller_parameters(path: Path | str | None = None) -> dict[str, Any]:
    """Flat controller parameters from ``config/controller.yaml`` (or ``path``).

    The graph-wide ``mode`` and ``control_period`` are not among them (``common_parameters``).
    """
    path = CONFIG_DIR / 'controller.yaml' if path is None else path
    return _own(load_node_parameters(path, 'vdc_controller'))


def trajectory_parameters(path: Path | str | None = None) -> dict[str, Any]:
    """Flat trajectory parameters from ``config/trajectory.yaml`` (or ``path``).

    The graph-wide ``mode`` and ``control_period`` are not among them (``common_parameters``).
    """
    path = CONFIG_DIR / 'trajectory.yaml' if path is None else path
    return _own(load_node_parameters(path, 'trajectory_gen'))


def reference_profile(path: Path | str | None = None, kind: str | None = None,
                      overrides: dict[str, Any] | None = None) -> Profile:
    """The profile of ``config/trajectory.yaml`` (or ``path``), validated.

    Args:
        path: the trajectory parameter file.
        kind: a profile kind instead of the file's ``profile`` (its section's values are
            used).
        overrides: profile parameters replacing the file's, by name (e.g. ``frequency``).

    Raises:
        ProfileError: for an unknown kind or parameter, or an invalid value.
    """
    flat = trajectory_parameters(path)
    kind = str(flat.get('profile', 'sine')) if kind is None else kind
    prefix = f'{kind}.'
    params = {k[len(prefix):]: v for k, v in flat.items() if k.startswith(prefix)}
    params.update(overrides or {})
    return make_profile(kind, **{k: (tuple(v) if isinstance(v, list) else v)
                                 for k, v in params.items()})

