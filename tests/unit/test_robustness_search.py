"""The robustness driver's edge search against a known edge (no ROS: a stand-in flies)."""

from __future__ import annotations

from rlv_experiments import robustness


class KnownEdges:
    """Tracks while every non-ideality is inside its edge; counts the flights."""

    def __init__(self, delay=5, bandwidth=3.0, noise=7.0, effectiveness=0.4, ideal=True):
        self.edges = (delay, bandwidth, noise, effectiveness)
        self.ideal = ideal
        self.flown = []

    def fly(self, law, plant):
        delay, bandwidth, noise, effectiveness = self.edges
        tracks = self.ideal and (
            plant.get('measurement_delay_steps', 0) <= delay
            and plant.get('actuator_bandwidth_hz', 1e9) >= bandwidth
            and plant.get('attitude_noise_std_deg', 0.0) <= 0.05 * noise
            and plant.get('actuator_effectiveness', 1.0) >= effectiveness)
        self.flown.append(plant)
        return {'tracks': tracks, 'steady_oscillation_pp_Nm': [1.0, 2.0, 3.0]}


def test_the_search_brackets_each_edge_to_the_step_or_to_ten_percent():
    flights = KnownEdges()
    margin = robustness.margins(flights, 'cabftsmc')
    assert margin['delay_steps'] == 5
    assert 3.0 <= margin['bandwidth_hz'] <= 3.0 * robustness.RESOLUTION
    assert 7.0 / robustness.RESOLUTION <= margin['noise_factor'] <= 7.0
    assert 0.4 <= margin['effectiveness'] <= 0.4 * robustness.RESOLUTION
    assert len(flights.flown) < 60


def test_a_law_that_does_not_track_ideal_has_no_margin():
    margin = robustness.margins(KnownEdges(ideal=False), 'abftsmc')
    assert margin['delay_steps'] is None and margin['bandwidth_hz'] is None
    assert 'does not track' in robustness.text(margin['noise_factor'])
