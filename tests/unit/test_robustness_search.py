"""The robustness driver's edge search and its report's wording against stand-in flights
with known edges and known oscillations (no ROS: a stand-in flies)."""

from __future__ import annotations

import math

import pytest
from rlv_experiments import robustness, robustness_report

LIMIT_NM = 3.0e5
CAB_BENCH = robustness.Subject('cabftsmc', 'bench', 'case2', 'CABFTSMC (bench preset)')


class KnownEdges:
    """Tracks while every non-ideality is inside its edge (the noise edge per sensor seed);
    the steady oscillation is ``swing_per_noise`` N m per unit of noise factor. Counts the
    flights."""

    def __init__(self, delay=5, bandwidth=3.0, noise_by_seed=(7.0, 5.0, 9.0, 6.0, 8.0),
                 effectiveness=0.4, ideal=None, swing_per_noise=1.0e5, unlimited=('case1',)):
        self.edges = (delay, bandwidth, noise_by_seed, effectiveness)
        self.ideal = ideal or (lambda subject, plant: True)
        self.swing_per_noise = swing_per_noise
        self.unlimited = unlimited
        self.flown = []

    def fly(self, subject, plant):
        delay, bandwidth, noise_by_seed, effectiveness = self.edges
        factor = plant.get('attitude_noise_std_deg', 0.0) / 0.05
        tracks = self.ideal(subject, plant) and (
            plant.get('measurement_delay_steps', 0) <= delay
            and plant.get('actuator_bandwidth_hz', 1e9) >= bandwidth
            and factor <= noise_by_seed[plant.get('sensor_seed', 0)]
            and plant.get('actuator_effectiveness', 1.0) >= effectiveness)
        self.flown.append((subject, plant))
        swing = self.swing_per_noise * factor + 1.0e3 * (1 + plant.get('sensor_seed', 0))
        return {'tracks': tracks, 'completed': True, 'failure': None,
                'max_error_after_8s_deg': 0.1 if tracks else 3.0,
                'steady_oscillation_pp_Nm': [swing / 2, swing, swing / 3],
                'torque_limit_Nm': None if subject.scenario in self.unlimited
                else [LIMIT_NM] * 3,
                'control_period_s': 0.01, 'first_maneuver_s': 10.0}


def saved_of(flights, laws=robustness.LAWS, seeds=5) -> dict:
    """What ``main`` saves, around stand-in flights."""
    ranges = {name: {'parameters': {'disturbance_amplitude_Nm': 1.0e4,
                                    'disturbance_random_std_Nm': 1.0e4,
                                    'disturbance_random_bandwidth_hz': 1.0,
                                    'disturbance_random_seed': 0,
                                    'disturbance_constant_Nm': [3.0e4] * 3,
                                    'disturbance_step_time_s': 9.0},
                     'start_Nm': [1.0e4] * 3, 'end_Nm': [1.73e4] * 3, 'min_Nm': [1.0e4] * 3,
                     'max_Nm': [1.73e4] * 3, 'only_rises': True}
              for name in robustness.DISTURBANCES}
    return {'command': 'scripts/robustness.sh', 'commit': 'abc', 'date': '2026-01-01',
            'duration_s': 20.0, 'engine': 'direct', 'seeds': seeds, 'wall_s': 60.0,
            'scenarios': {'case1': 'no limit', 'case2': 'the limit'},
            'disturbances': ranges, 'noise_base': robustness.NOISE_BASE,
            'search_bounds': robustness.SEARCH_BOUNDS, 'resolution': robustness.RESOLUTION,
            **robustness.measure(flights, laws, seeds), 'runs': flights.flown}


def test_the_search_brackets_each_edge_and_the_noise_edge_of_every_seed():
    flights = KnownEdges()
    margin = robustness.margins(flights, CAB_BENCH, robustness.REFERENCE, seeds=5)
    assert margin['delay_steps'] == 5
    assert 3.0 <= margin['bandwidth_hz'] <= 3.0 * robustness.RESOLUTION
    for found, known in zip(margin['noise_factor'], (7.0, 5.0, 9.0, 6.0, 8.0), strict=True):
        assert known / robustness.RESOLUTION <= found <= known
    assert 0.4 <= margin['effectiveness'] <= 0.4 * robustness.RESOLUTION
    assert len(flights.flown) < 100
    seeds_flown = {plant.get('sensor_seed') for _, plant in flights.flown}
    assert seeds_flown == {None, 0, 1, 2, 3, 4}


def test_the_noise_spread_is_the_median_and_the_extremes_of_the_seeds():
    assert robustness_report.spread_text([7.0, 5.0, 9.0, 6.0, 8.0], '×') == '7× (5–9)'
    assert robustness_report.spread_text([4.0] * 5, '×') == '4× (every seed)'
    assert robustness_report.spread_text(['< 0.5', 2.0, 3.0], '×') == '2× (< 0.5–3)'


def test_each_disturbance_is_merged_into_every_flight_of_its_row():
    flights = KnownEdges()
    robustness.margins(flights, CAB_BENCH, 'step', seeds=2)
    step = robustness.DISTURBANCES['step']
    assert flights.flown and all({**plant, **step} == plant for _, plant in flights.flown)


def test_a_row_that_does_not_track_ideal_has_no_margin_and_no_oscillation():
    flights = KnownEdges(ideal=lambda subject, plant: False)
    margin = robustness.margins(flights, CAB_BENCH, robustness.REFERENCE, seeds=5)
    assert all(margin[name] is None for name in robustness.SEARCH_BOUNDS)
    assert robustness.oscillation(flights, CAB_BENCH, seeds=5)['by_level'] is None
    assert [plant for _, plant in flights.flown] == [{}] * len(flights.flown)
    assert 'does not track even ideal' in robustness_report.margin_table([margin])[-1]


def test_every_law_with_additions_flies_both_presets_and_abftsmc_flies_case1():
    rows = robustness.subjects(robustness.LAWS)
    pairs = {(row.law, row.preset, row.scenario) for row in rows}
    assert {('cabftsmc', 'paper', 'case2'), ('cabftsmc', 'bench', 'case2'),
            ('abftsmc', 'paper', 'case1'), ('abftsmc', 'bench', 'case1')} <= pairs
    bosmc = [row for row in rows if row.law == 'bosmc']
    assert len(bosmc) == 1 and 'no additions' in bosmc[0].label and not bosmc[0].additions
    assert len({row.label + row.scenario for row in rows}) == len(rows)


def report_of(flights) -> str:
    return robustness_report.render(saved_of(flights))


def test_the_report_labels_the_presets_and_never_calls_the_bench_preset_the_papers_law():
    report = report_of(KnownEdges())
    assert '| CABFTSMC (paper preset) | `case2` |' in report
    assert '| CABFTSMC (bench preset) | `case2` |' in report
    assert '| ABFTSMC (paper preset) | `case1` |' in report
    assert "paper's Case 2 law" not in report
    for name in robustness.DISTURBANCES:
        assert f'## Margins under {robustness_report.DISTURBANCE_TITLES[name]}' in report


@pytest.mark.parametrize('swing_per_noise, past', [(7.0e5, True), (4.0e5, False)])
def test_swings_past_the_limit_is_said_iff_the_nominal_swing_is_wider_than_the_band(
        swing_per_noise, past):
    report = report_of(KnownEdges(swing_per_noise=swing_per_noise))
    nominal = swing_per_noise * 1.0 + 1.0e3 * 3       # the median seed's swing, ×1
    assert (nominal > 2 * LIMIT_NM) == past
    assert ('at the nominal noise' in report and
            ('swings past the limit' in report) == past)


def test_a_swing_past_the_band_at_some_seeds_is_counted():
    values = [5.0e5, 5.5e5, 6.5e5, 7.0e5, 5.9e5]
    words = robustness_report.swing_words(values, LIMIT_NM)
    assert words.startswith('wider than the band at 2 of 5 seeds')
    assert 'at every seed' in robustness_report.swing_words([7e5] * 5, LIMIT_NM)
    assert 'past' not in robustness_report.swing_words([5e5] * 5, LIMIT_NM)


def test_an_oscillation_cell_says_where_there_is_no_window_and_which_seeds_fail():
    cell = robustness_report.oscillation_cell
    assert cell([{'pp_Nm': [None] * 3, 'tracks': True}]) == robustness_report.NO_WINDOW
    flown = [{'pp_Nm': [1.0, 4.0e5, 2.0], 'tracks': True},
             {'pp_Nm': [1.0, 5.0e5, None], 'tracks': False},
             {'pp_Nm': [6.0e5, 1.0, 2.0], 'tracks': True}]
    assert cell(flown) == '5e5 (4e5–6e5) (1 of 3 do not track)'


def test_a_law_that_tracks_only_without_the_limit_is_the_case1c_point():
    def no_limit_only(subject, plant):
        return not (subject.law == 'abftsmc' and subject.scenario == 'case2')
    report = report_of(KnownEdges(ideal=no_limit_only))
    assert "ABFTSMC tracks `case1` (no limit) in every preset but not `case2` even ideal" in report
    assert 'Case 1c' not in report_of(KnownEdges())


def test_the_reference_disturbance_is_sampled_as_the_plant_flies_it():
    ranges = robustness.disturbance_ranges(20.0)
    reference = ranges[robustness.REFERENCE]
    end = 1.0e4 * (1.0 + math.sin(math.pi * 20.0 / 125.0) + math.sin(math.pi * 20.0 / 250.0))
    assert reference['start_Nm'] == pytest.approx([1.0e4] * 3)
    assert reference['end_Nm'] == pytest.approx([end] * 3)
    assert reference['only_rises']
    step = ranges['step']
    assert step['start_Nm'] == [0.0] * 3 and step['end_Nm'] == pytest.approx([3.0e4] * 3)
    random = ranges['band_limited_random']
    assert min(random['min_Nm']) < 0.0 < max(random['max_Nm'])
    text = robustness_report.disturbance_text(robustness.REFERENCE, reference, reference)
    assert 'only ramps from 1e4 N m to 1.73e4 N m' in text
