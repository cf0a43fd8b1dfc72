"""The robustness matrix's cells, truths and acceptance checks."""

import shlex

import pytest

from vdc_experiments import robustness
from vdc_experiments.robustness import (
    HELD_OUT_PLANTS,
    HELD_OUT_REFERENCES,
    PLANTS,
    REFERENCES,
    key,
    no_worse_checks,
)


def entry(error):
    return {'steady_max_abs_error_true_deg': error}


def summary_with(adaptive_error, plants=PLANTS, references=REFERENCES):
    out = {}
    for reference in references:
        for plant in plants:
            out[key('vdc_bsi', plant, reference)] = entry(0.100)
            out[key('vdc_adaptive', plant, reference)] = entry(0.100)
    out[key('vdc_adaptive', next(iter(plants)), next(iter(references)))] = entry(adaptive_error)
    return out


def test_the_no_worse_rule_allows_5_percent_and_flags_more():
    text, ok, count = no_worse_checks(summary_with(0.104))
    assert ok and text == 'none' and count == len(PLANTS) * len(REFERENCES)
    text, ok, _ = no_worse_checks(summary_with(0.106))
    assert not ok and '+6 %' in text


def test_the_held_out_rule_reads_the_held_out_cells():
    summary = summary_with(0.2, HELD_OUT_PLANTS, HELD_OUT_REFERENCES)
    text, ok, count = no_worse_checks(summary, HELD_OUT_PLANTS, HELD_OUT_REFERENCES)
    assert not ok and count == len(HELD_OUT_PLANTS) * len(HELD_OUT_REFERENCES)
    assert next(iter(HELD_OUT_PLANTS)) in text


def test_the_held_out_plants_are_not_in_the_matrix():
    for name, overrides in HELD_OUT_PLANTS.items():
        assert name not in PLANTS
        assert overrides not in PLANTS.values()


def test_the_truth_has_the_plant_s_compressibility():
    params = robustness.config.plant_params().replace(**PLANTS['beta 800 MPa'])
    assert robustness.truth(params)['inv_bulk_modulus'] == pytest.approx(1.0 / 8.0e8)


def test_every_cell_names_a_known_plant_and_reference_and_a_command_that_reruns_it():
    cells = robustness.cells(60.0)
    assert len({(c.name, p, r) for c, p, r, _ in cells}) == len(cells)
    held = [c for c in cells if c[1] in HELD_OUT_PLANTS]
    assert len(held) == 2 * len(HELD_OUT_PLANTS) * len(HELD_OUT_REFERENCES)
    case, plant, reference, duration = held[0]
    words = shlex.split(robustness.cell_command(case, plant, reference, duration))
    assert words[:3] == ['python', '-m', 'vdc_experiments.offline']
    for name in HELD_OUT_PLANTS[plant]:
        assert any(w.startswith(f'{name}=') for w in words)
