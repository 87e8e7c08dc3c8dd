"""Every paper claim can say "no" (issue 25): each claim function of
``rlv_analysis.reproduction.claims`` judged on synthetic series built to break it, beside
series built to satisfy it. The metrics are the real ones (``compute_metrics``); only the
series are made up. No ROS."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from rlv_analysis.metrics import SETTLING_BAND_DEG, RunSeries, compute_metrics
from rlv_analysis.reproduction import claims
from rlv_analysis.reproduction.plan import RunSpec
from rlv_analysis.reproduction.results import RunResult

PERIOD_S, DURATION_S = 0.01, 20.0
TIME_S = np.arange(0.0, DURATION_S + PERIOD_S / 2, PERIOD_S)
LIMIT = claims.LIMIT_NM
PAPER = [claims.PAPER_CASE1_SETTLING_S[name] for name in ('alpha', 'beta', 'sigma')]


def decaying_error_deg(settling_s) -> np.ndarray:
    """|e| = 2 exp(-t / tau) deg per channel, leaving the settling band at ``settling_s``
    (None: a constant 1 deg error, never settled)."""
    columns = []
    for value in settling_s:
        if value is None:
            columns.append(np.full(TIME_S.size, 1.0))
        else:
            tau = value / math.log(2.0 / SETTLING_BAND_DEG)
            columns.append(2.0 * np.exp(-TIME_S / tau))
    return np.stack(columns, axis=1)


def smooth_torque(peak_Nm: float = 1.0e5) -> np.ndarray:
    """A decaying transient plus a slow drift (the guidance's content, below 1 Hz)."""
    shape = peak_Nm * np.exp(-TIME_S / 0.5) + 2.0e3 * np.sin(0.2 * TIME_S)
    return np.stack([shape, 0.8 * shape, 0.6 * shape], axis=1)


def chattering(torque: np.ndarray, amplitude_Nm: float) -> np.ndarray:
    """``torque`` plus a +-amplitude relay at the control rate (sign switching)."""
    relay = amplitude_Nm * np.where(np.arange(TIME_S.size) % 2 == 0, 1.0, -1.0)
    return torque + relay[:, None]


def run(settling_s=(1.0, 1.0, 1.0), torque=None, applied=None, limit=None, error_deg=None,
        rate_error_degps=None, exit_code=0, status='finished', key='case', value=None):
    error = decaying_error_deg(settling_s) if error_deg is None else error_deg
    torque = smooth_torque() if torque is None else torque
    command = np.zeros((TIME_S.size, 3))
    rate_error = (np.radians(decaying_error_deg((0.5, 0.5, 0.5))) if rate_error_degps is None
                  else np.radians(rate_error_degps))
    series = RunSeries(TIME_S, np.radians(error), command, torque,
                       torque if applied is None else applied, rate_error)
    metrics = compute_metrics(series, None if limit is None else np.full(3, limit))
    record = SimpleNamespace(series=series, metrics=metrics, statuses=[
        SimpleNamespace(message=status)], extras={'rate_command': np.zeros((TIME_S.size, 3))})
    spec = RunSpec(key, key, 'case2', DURATION_S, value=value)
    return RunResult(spec=spec, run_dir='', record=record, exit_code=exit_code)


def saturating(until_s: float, peak_Nm: float = 1.0e6):
    """A command beyond the limit until ``until_s``, clipped at the plant."""
    command = smooth_torque(peak_Nm)
    command[TIME_S > until_s] = np.minimum(command[TIME_S > until_s], 0.5 * LIMIT)
    return command, np.clip(command, -LIMIT, LIMIT)


# ------------------------------------------------------------------------ 1a
def test_1a_settling_near_the_papers_figures_agrees():
    assert claims.claim_1a(run(settling_s=[v + 0.3 for v in PAPER]))['verdict'] == 'yes'


def test_1a_slower_than_the_paper_by_more_than_the_margin_is_only_partly():
    late = [PAPER[0], PAPER[1] + claims.CASE1_SETTLING_MARGIN_S + 0.5, PAPER[2]]
    assert claims.claim_1a(run(settling_s=late))['verdict'] == 'partly'
    early = [PAPER[0], PAPER[1] - claims.CASE1_SETTLING_MARGIN_S - 0.5, PAPER[2]]
    assert claims.claim_1a(run(settling_s=early))['verdict'] == 'partly'


def test_1a_says_no_when_a_channel_does_not_settle():
    assert claims.claim_1a(run(settling_s=(2.2, None, 3.0)))['verdict'] == 'no'


# ------------------------------------------------------------------------ 1b, 1c
def test_1b_says_no_when_the_rates_never_track_their_command():
    assert claims.claim_1b(run())['verdict'] == 'yes'
    stuck = np.full((TIME_S.size, 3), 2.0)          # |omega - omega_c| = 2 deg/s throughout
    assert claims.claim_1b(run(rate_error_degps=stuck))['verdict'] == 'no'


def test_1c_says_no_when_the_torque_stays_below_the_limit():
    assert claims.claim_1c(run(torque=smooth_torque(2.0 * LIMIT)))['verdict'] == 'yes'
    assert claims.claim_1c(run(torque=smooth_torque(0.5 * LIMIT)))['verdict'] == 'no'


# ------------------------------------------------------------------------ 2a, 2b
def test_2a_says_no_when_bosmc_does_not_chatter_more():
    abftsmc = run(torque=smooth_torque())
    bosmc = run(torque=chattering(smooth_torque(), 5.0e4))
    assert claims.claim_2a(abftsmc, bosmc)['verdict'] == 'yes'
    as_rough = run(torque=chattering(smooth_torque(), 5.0e4))
    assert claims.claim_2a(as_rough, bosmc)['verdict'] == 'no'
    unsettled = run(settling_s=(1.0, None, 1.0), torque=chattering(smooth_torque(), 5.0e4))
    assert claims.claim_2a(abftsmc, unsettled)['verdict'] == 'partly'


def test_2b_says_no_when_bosmc_is_more_precise_on_every_channel():
    error = decaying_error_deg((1.0, 1.0, 1.0))
    precise, coarse = error.copy(), error.copy()
    coarse[TIME_S >= 8.0] = 0.05
    precise[TIME_S >= 8.0] = 0.01
    assert claims.claim_2b(run(error_deg=precise), run(error_deg=coarse))['verdict'] == 'yes'
    assert claims.claim_2b(run(error_deg=coarse), run(error_deg=precise))['verdict'] == 'no'


# ------------------------------------------------------------------------ 3
def diverging():
    error = decaying_error_deg((1.0, 1.0, 1.0))
    error[TIME_S >= 3.0] = 40.0 * (TIME_S[TIME_S >= 3.0, None] - 2.0)
    return run(error_deg=error, limit=LIMIT, key='case1c', value=(1.1, 0.55))


def test_3_says_no_when_clipping_does_not_break_tracking():
    assert claims.claim_3(run(limit=LIMIT), [])['verdict'] == 'no'


def test_3_is_partly_when_other_gains_keep_tracking():
    assert claims.claim_3(diverging(), [diverging()])['verdict'] == 'yes'
    tracking = run(limit=LIMIT, key='gains', value=(1.0, 0.4))
    assert claims.claim_3(diverging(), [diverging(), tracking])['verdict'] == 'partly'
    assert claims.claim_3(run(exit_code=1, status='aborted', limit=LIMIT), [])['verdict'] \
        == 'yes'


# ------------------------------------------------------------------------ 4a-4d, 5
def test_3_reads_each_presets_own_gain_check():
    tracking = run(limit=LIMIT, value=(1.0, 0.4))
    runs = {'case1c': diverging(), 'paper_case1c': diverging()}
    judged = claims.evaluate_claims(runs, {'paper': [diverging(), tracking], 'bench': []})
    verdicts = {c['preset']: c['verdict'] for c in judged if c['id'] == '3'}
    assert verdicts == {'paper': 'partly', 'bench': 'yes'}


def test_4a_says_no_when_a_channel_does_not_settle():
    assert claims.claim_4a(run(limit=LIMIT))['verdict'] == 'yes'
    assert claims.claim_4a(run(settling_s=(1.0, 1.0, None), limit=LIMIT))['verdict'] == 'no'


def test_4b_needs_saturation_and_only_in_the_transient():
    command, applied = saturating(until_s=0.5)
    assert claims.claim_4b(run(torque=command, applied=applied, limit=LIMIT))['verdict'] == 'yes'
    never = smooth_torque(0.5 * LIMIT)
    assert claims.claim_4b(run(torque=never, limit=LIMIT))['verdict'] == 'no'
    command, applied = saturating(until_s=0.5)
    late = TIME_S >= 12.0
    command[late], applied[late] = 2.0 * LIMIT, LIMIT
    assert claims.claim_4b(run(torque=command, applied=applied, limit=LIMIT))['verdict'] == 'no'


def test_4c_says_no_when_case_2_is_faster_than_case_1():
    assert claims.claim_4c(run(settling_s=(1.0, 1.0, 1.0)),
                           run(settling_s=(2.0, 2.0, 2.0)))['verdict'] == 'yes'
    assert claims.claim_4c(run(settling_s=(2.0, 2.0, 2.0)),
                           run(settling_s=(1.0, 2.5, 2.5)))['verdict'] == 'no'


def test_4c_calls_a_difference_of_one_sample_equal():
    """The paper preset's +0.01 s in beta was scored "slower": one control period either
    side is now "equal", so such a channel makes the claim only partly true."""
    tolerance = claims.SETTLING_TOLERANCE_SAMPLES * PERIOD_S
    case1 = run(settling_s=(1.0, 1.0, 1.0))
    one_sample = claims.claim_4c(case1, run(settling_s=(1.5, 1.0 + tolerance, 1.5)))
    assert one_sample['verdict'] == 'partly' and 'beta equal' in one_sample['why']
    assert claims.claim_4c(case1, run(settling_s=(1.5, 1.0 + 2 * tolerance, 1.5)))[
        'verdict'] == 'yes'
    assert claims.claim_4c(case1, run(settling_s=(1.0 + tolerance, 1.0, 1.0 - tolerance)))[
        'verdict'] == 'no'                      # equal everywhere: not slower
    assert claims.claim_4c(case1, run(settling_s=(1.5, 1.0 - 2 * tolerance, 1.5)))[
        'verdict'] == 'no'                      # faster on beta


def relay_per_axis(amplitudes_Nm) -> np.ndarray:
    """The smooth torque plus a +-amplitude relay per axis at the control rate."""
    relay = np.where(np.arange(TIME_S.size) % 2 == 0, 1.0, -1.0)
    return smooth_torque() + relay[:, None] * np.asarray(amplitudes_Nm, float)


def test_4d_holds_the_absolute_mark_not_a_fraction_of_bosmc():
    """Peak to peak 2A: A = 0.25 % of the limit is smooth, A = 2.5 % is not, although 2.5 %
    is below a tenth of this BOSMC's (the mark 3c6ae8a had moved to) - the paper preset's
    case."""
    bosmc = run(torque=relay_per_axis([1.0e5] * 3))
    quiet, loud = 0.0025 * LIMIT, 0.025 * LIMIT
    smooth = claims.claim_4d(run(torque=relay_per_axis([quiet] * 3), limit=LIMIT), bosmc)
    assert smooth['verdict'] == 'yes'
    mixed = claims.claim_4d(run(torque=relay_per_axis([quiet, loud, loud]), limit=LIMIT),
                            bosmc)
    assert mixed['verdict'] == 'partly' and 'roll within' in mixed['why']
    rough = claims.claim_4d(run(torque=relay_per_axis([loud] * 3), limit=LIMIT), bosmc)
    assert rough['verdict'] == 'no'
    assert 2 * loud < bosmc.metrics['torque']['pitch']['steady_oscillation_pp_Nm'] / 10
    assert '% of it' in rough['measured']       # BOSMC's ratio is shown, beside the mark


def test_5_says_no_when_tracking_is_lost_between_maneuvers():
    assert claims.claim_5(run(limit=LIMIT))['verdict'] == 'yes'
    error = decaying_error_deg((1.0, 1.0, 1.0))
    error[TIME_S >= 15.0] = 1.0
    assert claims.claim_5(run(error_deg=error, limit=LIMIT))['verdict'] == 'no'


def test_every_claim_is_judged_for_both_presets():
    case = run(limit=LIMIT)
    runs = {key: case for key in ('case1', 'case1_bosmc', 'case1c', 'case2', 'case2_long',
                                  'paper_case1', 'paper_case1c', 'paper_case2',
                                  'paper_case2_long')}
    judged = claims.evaluate_claims(runs, {})
    ids = ['1a', '1b', '1c', '2a', '2b', '3', '4a', '4b', '4c', '4d', '5']
    for preset in ('paper', 'bench'):
        assert [c['id'] for c in judged if c['preset'] == preset] == ids
    table = claims.claims_table(judged)
    assert table[2].startswith('| 1a | paper |') and table[3].startswith('| 1a | bench |')
