"""The registry of control laws: ``{name: LawSpec}``. Adding a law is one module + one line.

Everything that offers a choice of law reads this registry: the controller node's ``law``
parameter, the offline experiment, the demo, the launch file's argument text and the
analysis. Laws outside this package register themselves from a plug-in module
(``load_plugins``; the controller node's ``plugins`` parameter), e.g.::

    # my_law.py, on PYTHONPATH
    from vdc_controller.registry import LawSpec, register
    register(LawSpec('my_law', 'my law, one line', configure=my_config, create=MyLaw))

    ros2 run vdc_controller vdc_controller --ros-args -p plugins:="['my_law']" -p law:=my_law
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import partial
from typing import Any, Generic

from vdc_controller import presets
from vdc_controller.errors import ControllerError
from vdc_controller.law import ConfigT, ControlLaw
from vdc_controller.pid import PidController
from vdc_controller.vdc import VdcController


@dataclass(frozen=True)
class LawSpec(Generic[ConfigT]):
    """How to build one law from the node's flat parameters.

    Attributes:
        name: the ``law`` parameter value (snake_case).
        description: one line for ``--help`` texts and the launch argument.
        configure: flat parameters (``presets.default_parameters()`` names) -> validated
            configuration; raises ``ControllerError`` naming a bad parameter.
        create: (configuration, control period T [s]) -> the law.
    """

    name: str
    description: str
    configure: Callable[[Mapping[str, Any]], ConfigT]
    create: Callable[[ConfigT, float], ControlLaw[ConfigT]]


LAWS: dict[str, LawSpec[Any]] = {}


def register(spec: LawSpec[Any]) -> None:
    """Add a law.

    Raises:
        ControllerError: if the name is taken or not a snake_case identifier.
    """
    if not spec.name.isidentifier() or spec.name != spec.name.lower():
        raise ControllerError(f'law name {spec.name!r}: must be a snake_case identifier')
    if spec.name in LAWS:
        raise ControllerError(f'law {spec.name!r} is already registered')
    LAWS[spec.name] = spec


def names() -> tuple[str, ...]:
    """Registered law names, in registration order."""
    return tuple(LAWS)


def get(name: str) -> LawSpec[Any]:
    """The spec of law ``name``.

    Raises:
        ControllerError: for an unknown law, listing the known ones.
    """
    try:
        return LAWS[name]
    except KeyError:
        raise ControllerError(f'law = {name!r}: must be one of {" | ".join(LAWS)}') from None


def load_plugins(modules: Sequence[str]) -> None:
    """Import each plug-in module; importing it registers its laws.

    Raises:
        ControllerError: naming a module that cannot be imported.
    """
    for module in modules:
        try:
            importlib.import_module(module)
        except ImportError as exc:
            raise ControllerError(f'plugins: cannot import {module!r}: {exc}') from None


def make_law(name: str, flat: Mapping[str, Any], period: float) -> ControlLaw[Any]:
    """Law ``name`` with the flat parameters ``flat`` and control period ``period`` [s].

    Every section of ``flat`` is validated (``presets.validate_parameters``), not only the
    law's own: a bad value anywhere in a parameter file stops the node.

    Raises:
        ControllerError: for an unknown law or an invalid parameter, naming it.
    """
    spec = get(name)
    presets.validate_parameters(flat)
    return spec.create(spec.configure(flat), period)


# The built-in laws, in the order the tools list them.
register(LawSpec('pid', 'PID (4.3)-(4.8), Table 4.1 gains', presets.pid_gains,
                 PidController))
register(LawSpec('vdc', 'VDC (chapter 3), Table 4.1 gains, no backlash inverse',
                 partial(presets.vdc_config, 'vdc'), VdcController))
register(LawSpec('vdc_bsi', 'VDC + adaptive backlash inverse (bsi_placement: valve | motion)',
                 partial(presets.vdc_config, 'vdc_bsi'), VdcController))
register(LawSpec('vdc_adaptive', 'VDC + backlash inverse + online least-squares identification',
                 partial(presets.vdc_config, 'vdc_adaptive'), VdcController))
