"""Control-law presets (Table 4.1) and the mapping from flat parameters to configurations.

The built-in laws of the registry (``registry.py``, the controller node's ``law``
parameter), each with its ``configure`` function here:

* ``pid``: (4.3)-(4.8) with Table 4.1's gains (``pid_gains``).
* ``vdc``: VDC with Table 4.1's lambda, k_x, k_fp; no backlash inverse, no adaptation
  (``vdc_config``, as for the two below).
* ``vdc_bsi``: ``vdc`` plus the adaptive backlash inverse. ``bsi.placement`` chooses the
  thesis's valve-signal placement (``valve``, Appendix C/D, with Table 4.1's lambda = 0.6)
  or the motion placement (``motion``, the default, which compensates the physical
  backlash better: see docs/results.md, against the rig).
* ``vdc_adaptive``: ``vdc_bsi`` plus the arm's inertia, gravity and friction identified
  online by least squares on the pressure torque, and the valve gain and 1/beta on the
  pressure force (``identification.py``; ``adaptation.method`` ``p_function`` selects the
  P-function laws (2.24) of chapter 3 instead).

Units. Everything here is SI. Table 4.1's PID gains are read as V per degree (see
``pid.py``); k_x = 2e-2 [m], k_fp = 6e-8 [m^2/(N s)] and lambda [1/s] fit the SI derivation
of ``vdc.py`` as printed: k_fp beta = 72 1/s is a plausible pressure-loop bandwidth.
The VDC velocity gain k_v is not in Table 4.1 (the thesis lists no K_B gains); it is an
estimate, retuned on the model as described in docs/derivations.md (tuning notes).

Flat parameters use ROS's dotted names, e.g. ``pid.kp``, ``vdc.lam``, ``bsi.gamma``; a
nested YAML mapping ``{'pid': {'kp': 1.0}}`` flattens to them (``flatten``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from enum import Enum
from typing import Any, Literal, TypeVar, get_args

from vdc_common.ranges import Range
from vdc_common.units import DEG
from vdc_controller.backlash import BacklashInverseGains, MotionBacklashGains
from vdc_controller.errors import ControllerError
from vdc_controller.pid import PidGains
from vdc_controller.supervisor import SupervisorConfig
from vdc_controller.valve_inverse import ValveModel
from vdc_controller.vdc import BsiPlacement, VdcAdaptation, VdcConfig, VdcGains, VdcModel

#: The built-in VDC laws (registry names) that ``vdc_config`` configures.
VdcLaw = Literal['vdc', 'vdc_bsi', 'vdc_adaptive']
VDC_LAWS: tuple[str, ...] = get_args(VdcLaw)

# Table 4.1, PID column, converted from V/deg to V/rad.
THESIS_PID = PidGains(kp=0.100 / DEG, ki=0.005 / DEG, kd=0.001 / DEG)
# Table 4.1, lambda of the "VDC with backlash inverse" column (valve placement).
THESIS_BSI_LAMBDA = 0.6

#: Parameters outside the sections. ``law`` is a registry name (``registry.get`` checks
#: it); ``mode`` and ``control_period`` are every node's (``config/common.yaml``).
TOP_LEVEL_DEFAULTS: dict[str, Any] = {
    'law': 'vdc_bsi', 'bsi_placement': BsiPlacement.MOTION.value,
    'valve_bsi_lambda': THESIS_BSI_LAMBDA,
}

SectionT = TypeVar('SectionT')


def default_sections() -> dict[str, Any]:
    """The default object of every parameter section (Table 4.1 where it applies)."""
    return {'pid': THESIS_PID, 'vdc': VdcGains(), 'model': VdcModel(), 'valve': ValveModel(),
            'bsi': BacklashInverseGains(), 'motion_bsi': MotionBacklashGains(),
            'adaptation': VdcAdaptation(), 'supervisor': SupervisorConfig()}


def default_parameters() -> dict[str, Any]:
    """Every flat parameter with its default; tuples become lists (ROS arrays).

    ``model.valve`` is the ``valve`` section and ``adaptation.enabled`` follows the law, so
    neither is a parameter of its own.
    """
    out = dict(TOP_LEVEL_DEFAULTS)
    for section, obj in default_sections().items():
        for f in dataclasses.fields(obj):
            if f.name in ('valve', 'enabled'):
                continue
            value = getattr(obj, f.name)
            if isinstance(value, Enum):
                value = value.value
            out[f'{section}.{f.name}'] = list(value) if isinstance(value, tuple) else value
    return out


def parameter_ranges() -> dict[str, Range]:
    """The valid range of every flat numeric parameter with one: its section's ``RANGES``.

    ``valve_bsi_lambda`` replaces ``vdc.lam`` (valve placement), so it has lam's range.
    """
    out: dict[str, Range] = {'valve_bsi_lambda': VdcGains.RANGES['lam']}
    for section, obj in default_sections().items():
        for name, valid in getattr(type(obj), 'RANGES', {}).items():
            out[f'{section}.{name}'] = valid
    return out


def flatten(tree: Mapping[str, Any], prefix: str = '') -> dict[str, Any]:
    """Flatten nested mappings into ROS-style dotted names."""
    flat: dict[str, Any] = {}
    for key, value in tree.items():
        name = f'{prefix}{key}'
        if isinstance(value, Mapping):
            flat.update(flatten(value, name + '.'))
        else:
            flat[name] = value
    return flat


def _coerce(name: str, value: Any, default: Any) -> Any:
    """Convert ``value`` to the type of ``default`` or raise a ControllerError naming it."""
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ControllerError(f'{name} = {value!r}: must be a bool')
        return value
    if isinstance(default, Enum):
        choices = tuple(str(m.value) for m in type(default))
        if not isinstance(value, str) or value not in choices:
            raise ControllerError(f'{name} = {value!r}: must be one of {choices}')
        return type(default)(value)
    if isinstance(default, str):
        if not isinstance(value, str):
            raise ControllerError(f'{name} = {value!r}: must be a string')
        return value
    if isinstance(default, tuple):
        if not isinstance(value, (list, tuple)) or len(value) != len(default):
            raise ControllerError(f'{name} = {value!r}: must be a list of {len(default)} '
                                  'numbers')
        return tuple(_coerce(f'{name}[{i}]', v, d) for i, (v, d) in
                     enumerate(zip(value, default, strict=False)))
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ControllerError(f'{name} = {value!r}: must be an integer')
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ControllerError(f'{name} = {value!r}: must be a number')
    return float(value)


def _build_section(section: str, values: Mapping[str, Any], base: SectionT) -> SectionT:
    """``base`` (a dataclass) with the entries of ``values`` coerced to its field types."""
    assert dataclasses.is_dataclass(base) and not isinstance(base, type)
    known = {f.name for f in dataclasses.fields(base) if f.name != 'valve'}
    changes = {}
    for key, value in values.items():
        if key not in known:
            raise ControllerError(f'unknown parameter {section}.{key}')
        changes[key] = _coerce(f'{section}.{key}', value, getattr(base, key))
    return dataclasses.replace(base, **changes)


def split(flat: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
    """Separate top-level names from ``section.field`` names.

    Raises:
        ControllerError: for a name that is neither.
    """
    top: dict[str, Any] = {}
    sections: dict[str, dict[str, Any]] = {name: {} for name in default_sections()}
    for name, value in flat.items():
        if name in TOP_LEVEL_DEFAULTS:
            top[name] = value
            continue
        section, _, key = name.partition('.')
        if section not in sections or not key:
            raise ControllerError(f'unknown parameter {name!r}')
        sections[section][key] = value
    return top, sections


def pid_gains(flat: Mapping[str, Any]) -> PidGains:
    """PID gains: Table 4.1 overridden by ``pid.*`` entries of ``flat``."""
    _, sections = split(flat)
    return _build_section('pid', sections['pid'], THESIS_PID).validate()


def vdc_config(law: VdcLaw, flat: Mapping[str, Any]) -> VdcConfig:
    """VDC configuration for ``law`` (one of ``VDC_LAWS``) from flat parameters.

    Raises:
        ControllerError: for an unknown law or parameter, or an invalid value.
    """
    if law not in VDC_LAWS:
        raise ControllerError(f'law = {law!r}: a VDC law is one of {VDC_LAWS}')
    top, sections = split(flat)
    valve = _build_section('valve', sections['valve'], ValveModel())
    model = _build_section('model', sections['model'], VdcModel(valve=valve))
    gains = _build_section('vdc', sections['vdc'], VdcGains())
    bsi = _build_section('bsi', sections['bsi'], BacklashInverseGains())
    motion = _build_section('motion_bsi', sections['motion_bsi'], MotionBacklashGains())
    adaptation = _build_section('adaptation', sections['adaptation'], VdcAdaptation())
    name = _coerce('bsi_placement', top.get('bsi_placement', 'motion'), 'motion')
    if law == 'vdc':
        placement = BsiPlacement.NONE
    elif name in (BsiPlacement.VALVE, BsiPlacement.MOTION):
        placement = BsiPlacement(name)
    else:
        raise ControllerError(
            f'bsi_placement = {name!r}: must be valve or motion for {law}')
    if placement == BsiPlacement.VALVE:
        lam = _coerce('valve_bsi_lambda', top.get('valve_bsi_lambda', THESIS_BSI_LAMBDA),
                      THESIS_BSI_LAMBDA)
        gains = dataclasses.replace(gains, lam=lam)
    adaptation = dataclasses.replace(adaptation, enabled=(law == 'vdc_adaptive'))
    return VdcConfig(gains=gains, model=model, adaptation=adaptation, bsi_placement=placement,
                     bsi=bsi, motion_bsi=motion).validate()


def validate_parameters(flat: Mapping[str, Any]) -> None:
    """Validate every section of ``flat``, whichever law will use it.

    A bad ``pid.kp`` must stop a node running ``vdc_bsi`` too: the value is in its
    parameter file and would take effect silently with the next change of law.

    Raises:
        ControllerError: naming the first invalid parameter and its range.
    """
    pid_gains(flat)
    for placement in (BsiPlacement.VALVE, BsiPlacement.MOTION):
        vdc_config('vdc_adaptive', {**flat, 'bsi_placement': placement.value})
    supervisor_config(flat)


def supervisor_config(flat: Mapping[str, Any]) -> SupervisorConfig:
    """Input supervision settings: defaults overridden by ``supervisor.*`` entries."""
    _, sections = split(flat)
    return _build_section('supervisor', sections['supervisor'], SupervisorConfig()).validate()
