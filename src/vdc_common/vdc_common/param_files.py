"""The parameter files of ``config/``: where they are, and the comment of each value.

Every value in ``config/*.yaml`` carries a comment with its unit in brackets and its
source (thesis table or equation, datasheet, or "estimate" with the reason).
``parameter_sources`` reads those comments so that the nodes put them in their parameter
descriptors (``vdc_ros_common.params.declare_tree``): ``ros2 param describe`` then shows
what the file says, and the file stays the one place that says it. ``vdc_experiments.config``
reads the values.

Every value a person types, in these files or on a command line (``--set-plant
supply_pressure=5e6``), is read by one YAML loader, ``NumberLoader`` (``load``,
``load_file``, ``parse_value``). PyYAML follows YAML 1.1, whose float needs a dot and a
signed exponent (``5.0e+6``): it reads ``5e6``, ``2e-12`` or ``-3E+2`` as strings.
``NumberLoader`` is PyYAML's ``SafeLoader`` with a float resolver that also takes those, as
YAML 1.2, Python and rcl's own parameter-file parser do (``5e6``, ``2e-12``, ``-3E+2``,
``.5``, ``1.``, ``.inf``, ``.nan``); an integer (``100``) stays an integer, and the nodes
store it as a float where the parameter is one.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

import yaml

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


#: A YAML float as a person types it: a dot, an exponent, or both (signs optional), or
#: one of YAML's .inf / .nan spellings. An integer without either is not a float.
FLOAT = re.compile(r"""^(?:
    [-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
   |[-+]?(?:[0-9][0-9_]*)[eE][-+]?[0-9]+
   |[-+]?\.[0-9][0-9_]*(?:[eE][-+]?[0-9]+)?
   |[-+]?\.(?:inf|Inf|INF)
   |\.(?:nan|NaN|NAN))$""", re.X)
_FLOAT_TAG = 'tag:yaml.org,2002:float'


class NumberLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` whose floats include ``5e6``, ``2e-12``, ``-3E+2`` and ``.5``."""


# The class's own copy of the resolvers, with PyYAML's float resolver replaced by FLOAT
# (yaml.SafeLoader itself stays as it is).
NumberLoader.yaml_implicit_resolvers = {
    first: [(tag, regexp) for tag, regexp in resolvers if tag != _FLOAT_TAG]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()}
for _first in '-+0123456789.':  # what add_implicit_resolver does (untyped in the stubs)
    NumberLoader.yaml_implicit_resolvers.setdefault(_first, []).append((_FLOAT_TAG, FLOAT))


def load(text: str) -> Any:
    """The YAML document ``text``, read by ``NumberLoader``.

    Raises:
        yaml.YAMLError: for text that is not YAML.
    """
    return yaml.load(text, Loader=NumberLoader)  # noqa: S506 - a SafeLoader subclass


def load_file(path: Path | str) -> Any:
    """The YAML file at ``path``, read by ``NumberLoader``.

    Raises:
        OSError: the file cannot be read.
        yaml.YAMLError: it is not YAML.
    """
    return load(Path(path).read_text())


def parse_value(text: str) -> Any:
    """A command-line value: a bool, an integer, a float or a YAML list; else the string.

    ``supply_pressure=5e6`` gives the float 5000000.0, ``true`` the bool, ``[1, 2e-3]`` a
    list; anything that is not YAML, or is a mapping, stays the text as typed.
    """
    try:
        value = load(text)
    except yaml.YAMLError:
        return text
    return value if isinstance(value, (bool, int, float, list)) else text
