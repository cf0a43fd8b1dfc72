"""The law registry: built-in laws, a toy law added as a plug-in, the ControlLaw contract.

The toy law (``plugins/toy_law.py``, a P law on ``pid.kp``) is one module plus its
``register`` line; once loaded it is built by ``make_law`` like a built-in law and runs
through the offline loop (``vdc_experiments.closed_loop``) unchanged.
"""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from hydraulic_plant_sim import HydraulicPlant
from vdc_controller import registry
from vdc_controller.errors import ControllerError
from vdc_controller.law import ControlLaw, LawOutput
from vdc_controller.types import Reference, SensorSample
from vdc_experiments import closed_loop, config

PLUGINS = Path(__file__).resolve().parent / 'plugins'
T = 1e-3
BUILT_IN = ('pid', 'vdc', 'vdc_bsi', 'vdc_adaptive')
# The members of the contract, read from the protocols themselves.
LAW_MEMBERS = sorted(n for n in vars(ControlLaw) if not n.startswith('_'))
OUTPUT_MEMBERS = sorted(n for n in vars(LawOutput) if not n.startswith('_'))


@pytest.fixture
def laws(monkeypatch):
    """A private copy of the registry, with the toy plug-in loaded into it."""
    monkeypatch.setattr(registry, 'LAWS', dict(registry.LAWS))
    monkeypatch.syspath_prepend(str(PLUGINS))
    monkeypatch.delitem(sys.modules, 'toy_law', raising=False)
    registry.load_plugins(['toy_law'])
    yield registry.LAWS
    sys.modules.pop('toy_law', None)


def test_built_in_laws_in_order():
    assert registry.names()[:4] == BUILT_IN
    for name in BUILT_IN:
        spec = registry.get(name)
        assert spec.name == name and spec.description


def test_the_plug_in_adds_one_law(laws):
    assert registry.names() == (*BUILT_IN, 'toy_p')
    assert registry.get('toy_p').create.__name__ == 'ToyP'


def test_the_registry_is_restored_after_the_plug_in_test():
    assert registry.names() == BUILT_IN


def test_register_refuses_a_taken_or_bad_name(laws):
    spec = registry.get('toy_p')
    with pytest.raises(ControllerError, match='already registered'):
        registry.register(spec)
    for bad in ('Toy', 'toy-p', '1toy', ''):
        with pytest.raises(ControllerError, match='snake_case'):
            registry.register(registry.LawSpec(bad, '', spec.configure, spec.create))


def test_unknown_law_and_plug_in_are_named():
    with pytest.raises(ControllerError, match=r"law = 'lqr': must be one of pid \| vdc"):
        registry.get('lqr')
    with pytest.raises(ControllerError, match="plugins: cannot import 'no_such_law_module'"):
        registry.load_plugins(['no_such_law_module'])


def test_make_law_validates_every_section():
    # A bad VDC gain stops a PID too: it is in the same parameter file.
    with pytest.raises(ControllerError, match='vdc.lam'):
        registry.make_law('pid', {'vdc.lam': -1.0}, T)
    with pytest.raises(ControllerError, match='unknown parameter'):
        registry.make_law('vdc', {'vdc.lamda': 5.0}, T)


def test_the_toy_law_tracks_the_thesis_sine_in_the_offline_loop(laws):
    law = registry.make_law('toy_p', config.controller_parameters(), T)
    profile = config.reference_profile()
    plant = HydraulicPlant(config.plant_params(), theta0=profile(0.0)[0], period=T)
    log = closed_loop.run(law, plant, profile, 10.0)
    steady = log.t >= 2.0
    error_deg = np.degrees(np.abs(log.error[steady]))
    # The sine swings 20 deg peak to peak; a P law with the PID's k_P follows it within a
    # few degrees (the PID of Table 4.1 reaches 3.3 deg, offline table).
    assert np.ptp(np.degrees(log.theta[steady])) > 15.0
    assert np.max(error_deg) < 5.0
    assert np.all(np.isnan(log.theta_b1))  # no backlash-inverse terms
    np.testing.assert_array_equal(log.u, log.u_d)


def test_the_toy_law_is_a_run_of_the_offline_experiment(laws, tmp_path):
    """The offline experiment picks the plug-in up from the registry: summary and table."""
    from vdc_experiments import offline

    runs = [spec for spec in offline.default_runs() if spec.name == 'toy_p']
    assert len(runs) == 1 and runs[0].description == registry.get('toy_p').description
    summary = offline.run_experiment(3.0, tmp_path, runs=runs, workers=1, plots=False,
                                     quiet=True)
    assert list(summary) == ['toy_p'] and summary['toy_p']['law'] == 'toy_p'
    assert 0.0 < summary['toy_p']['rms_error_deg'] < 5.0
    assert summary['toy_p']['theta_b_final'] is None
    assert '| toy_p |' in (tmp_path / 'results.md').read_text()


@pytest.mark.parametrize('name', [*BUILT_IN, 'toy_p'])
@pytest.mark.parametrize('placement', ['valve', 'motion'])
def test_every_registered_law_keeps_the_contract(laws, name, placement):
    spec = registry.get(name)
    flat = {**config.controller_parameters(), 'bsi_placement': placement}
    law = registry.make_law(name, flat, T)
    for member in LAW_MEMBERS:
        assert hasattr(law, member), member
    assert law.period == T
    assert isinstance(law.variant, str)
    specs = law.term_specs()
    names = [s.name for s in specs]
    assert len(set(names)) == len(names), names
    for s in specs:
        assert s.name.isidentifier() and s.unit and s.description, s
    ref = Reference(0.21, 0.0, 0.0)
    sample = SensorSample(0.2, 6e6, 4.5e6, 1e7)
    outputs = [law.update(ref, sample) for _ in range(8)]
    outputs.append(law.held())
    for out in outputs:
        for member in OUTPUT_MEMBERS:
            assert hasattr(out, member), member
        assert list(out.terms()) == names
        assert all(isinstance(v, float) for v in out.terms().values())
        assert isinstance(out.saturated, bool)
    assert all(math.isfinite(out.u) for out in outputs)
    held = law.held()
    assert held.u == 0.0 and held.u_d == 0.0
    # A non-finite input is never used: the period is held.
    nan_out = law.update(Reference(math.nan, 0.0, 0.0), sample)
    assert nan_out.u == 0.0
    law.resume()
    law.retune(spec.configure(flat))
    assert math.isfinite(law.update(ref, sample).u)
    law.reset()
    assert math.isfinite(law.update(ref, sample).u)


@pytest.mark.parametrize('name, placement, variant', [
    ('pid', 'motion', ''), ('vdc', 'valve', ''),
    ('vdc_bsi', 'valve', 'valve backlash inverse'),
    ('vdc_bsi', 'motion', 'motion backlash inverse'),
    ('vdc_adaptive', 'motion', 'motion backlash inverse'),
])
def test_variant_and_theta_b_units_follow_the_placement(name, placement, variant):
    law = registry.make_law(name, {'bsi_placement': placement}, T)
    assert law.variant == variant
    units = {s.name: s.unit for s in law.term_specs()}
    if name == 'pid':
        assert list(units) == ['p_term', 'i_term', 'd_term']
        return
    expected = {'valve backlash inverse': 'V', 'motion backlash inverse': 'deg'}.get(variant)
    assert (units['theta_b_1'], units['theta_b_2']) == (expected or '-', '-')
    out = law.update(Reference(0.21, 0.0, 0.0), SensorSample(0.2, 6e6, 4.5e6, 1e7))
    assert math.isnan(out.terms()['theta_b_1']) == (variant == '')
