"""Whose failure a plant's end is: the run's (a result about the controller) or the
bench's (rlv_sil.outcome)."""

from __future__ import annotations

from rlv_sil.outcome import FAILURE_INFRASTRUCTURE, FAILURE_RUN, plant_failure_kind


def test_whose_failure_a_plant_end_is():
    assert plant_failure_kind(1, {'message': 'plant state invalid at t=3.2 s: sideslip'}) \
        == FAILURE_RUN
    assert plant_failure_kind(1, {'message': 'peer lost: no torque command',
                                  'lost_peer': 'controller'}) == FAILURE_RUN
    assert plant_failure_kind(1, {'message': 'peer lost: recorder process ended',
                                  'lost_peer': 'recorder'}) == FAILURE_INFRASTRUCTURE
    assert plant_failure_kind(1, {'message': 'start-up timed out after 30 s'}) \
        == FAILURE_INFRASTRUCTURE
    assert plant_failure_kind(-9, {'message': 'running'}) == FAILURE_INFRASTRUCTURE
