"""Input supervision: rejection, range flags, staleness, and the bumpless resume."""

import math

import pytest

from hydraulic_plant_sim import HydraulicPlant, PlantParams
from trajectory_gen import ThesisSine
from vdc_controller.errors import ControllerError
from vdc_controller.presets import THESIS_PID
from vdc_controller.registry import make_law
from vdc_controller.supervisor import RESUME_GAP, Fault, InputSupervisor, SupervisorConfig
from vdc_controller.types import Reference, SensorSample

T = 1e-3
GOOD = SensorSample(0.2, 50e5, 40e5, 100e5)


def supervisor(**changes: float) -> InputSupervisor:
    return InputSupervisor(SupervisorConfig(**changes), T)


def test_non_finite_inputs_are_rejected_and_counted():
    sup = supervisor()
    assert sup.accept('encoder', [0.1], 0.0)
    for bad in (math.nan, math.inf, -math.inf):
        assert not sup.accept('encoder', [bad], 0.001)
        assert not sup.accept('pressures', [1e5, bad, 1e5], 0.001)
        assert not sup.accept('reference', [0.1, bad, 0.0], 0.001)
    assert sup.rejected == {'encoder': 3, 'pressures': 3, 'reference': 3}
    assert sup.rejected_total == 9


def test_range_flags():
    sup = supervisor()
    assert sup.range_faults(GOOD) == Fault.NONE
    assert sup.range_faults(GOOD._replace(theta=1.2)) == Fault.ANGLE_RANGE
    assert sup.range_faults(GOOD._replace(theta=-0.6)) == Fault.ANGLE_RANGE
    assert sup.range_faults(GOOD._replace(p_s=26e6)) == Fault.PRESSURE_RANGE
    assert sup.range_faults(GOOD._replace(p_a=-2e5, theta=2.0)) == (
        Fault.PRESSURE_RANGE | Fault.ANGLE_RANGE)


def test_stale_after_the_timeout_only_once_data_flowed():
    sup = supervisor(stale_timeout=0.02)
    assert sup.stale_faults(10.0) == Fault.NONE  # nothing yet: waiting, not stale
    sup.accept('encoder', [0.1], 0.0)
    sup.accept('pressures', [1e5, 1e5, 1e5], 0.0)
    assert sup.stale_faults(0.020) == Fault.NONE
    assert sup.stale_faults(0.0201) == Fault.STALE_ENCODER | Fault.STALE_PRESSURES
    assert sup.stale_faults(0.03) and sup.stale_events == 1  # one event per transition
    sup.accept('encoder', [0.1], 0.03)
    assert sup.stale_faults(0.03) == Fault.STALE_PRESSURES
    sup.accept('pressures', [1e5, 1e5, 1e5], 0.031)
    assert sup.stale_faults(0.031) == Fault.NONE
    assert sup.accept('encoder', [0.1], 0.2) and sup.stale_faults(0.21) == Fault.STALE_PRESSURES
    assert sup.stale_events == 2


def test_release_asks_for_a_resume_after_a_gap():
    sup = supervisor()
    assert not sup.release(0.0)
    assert not sup.release(T)
    assert not sup.release(T + RESUME_GAP * T)
    assert sup.release(2 * T + 2 * RESUME_GAP * T)


@pytest.mark.parametrize('changes, words', [
    ({'stale_timeout': 0.0}, 'supervisor.stale_timeout'),
    ({'stale_timeout': math.nan}, 'supervisor.stale_timeout'),
    ({'check_period': 0.05}, 'must not exceed'),
    ({'angle_min': 2.0}, 'angle_min < angle_max'),
    ({'pressure_max': math.inf}, 'pressure_max'),
])
def test_bad_config_names_the_parameter(changes, words):
    with pytest.raises(ControllerError, match=words):
        SupervisorConfig(**changes).validate()


def run_with_gap(law: str, resume: bool, gap: float = 0.3) -> tuple[list[float], dict]:
    """Closed loop on the plant model; the law is held (0 V) for ``gap`` seconds at 2 s."""
    # Noise off: the stale windows' transient is what is measured, and the default sensor
    # noise alone steps the VDC command by up to 0.14 V a period.
    quiet = PlantParams(angle_noise_std=0.0, pressure_noise_std=0.0)
    plant = HydraulicPlant(quiet, theta0=ThesisSine()(0.0)[0])
    controller = make_law(law, {'pid.kp': THESIS_PID.kp}, T)
    profile = ThesisSine()
    sup = supervisor()
    commands, terms = [], {}
    for k in range(int(3.0 / T)):
        t = k * T
        m = plant.measure()
        held = 2.0 <= t < 2.0 + gap
        if held:
            u = 0.0
        else:
            if sup.release(t) and resume:
                controller.resume()
            out = controller.update(Reference(*profile(t)), m)
            u = out.u
            if law == 'pid' and abs(t - 1.999) < T / 2:
                terms['i_before'] = out.i_term
            if law == 'pid' and abs(t - (2.0 + gap)) < T / 2:
                terms['i_after'] = out.i_term
        commands.append(u)
        plant.step(u)
    return commands, terms


def roughness(u: list[float]) -> float:
    """Largest change of the command between two periods [V]."""
    return max(abs(b - a) for a, b in zip(u, u[1:], strict=False))


@pytest.mark.parametrize('law', ['pid', 'vdc', 'vdc_adaptive'])
def test_resume_after_a_gap_is_bumpless(law):
    # After 0.3 s at 0 V, the first periods of the resumed law must be as smooth as normal
    # operation: no derivative or filter transient from the pre-gap samples, no integral
    # reset. Without resume() the stale windows make the VDC command jerk.
    gap = 0.3
    k = int(round((2.0 + gap) / T))
    commands, terms = run_with_gap(law, resume=True, gap=gap)
    naive, _ = run_with_gap(law, resume=False, gap=gap)
    normal = roughness(commands[int(1.0 / T):int(2.0 / T)])
    resumed = roughness(commands[k:k + 10])
    assert resumed <= 1.5 * normal + 0.01, (resumed, normal)
    assert abs(commands[k]) < 1.0  # the first command is what the small error asks for
    if law == 'pid':
        assert terms['i_after'] == pytest.approx(terms['i_before'], rel=0.05)
    else:
        assert roughness(naive[k:k + 10]) > 2.0 * resumed, (roughness(naive[k:k + 10]), resumed)
