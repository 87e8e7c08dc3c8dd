"""The paper's claims (docs/design.md §8 (Paper claims)), judged on the recorded runs.

One function per claim, each returning ``{id, claim, paper, measured, verdict, why}``
with verdict yes / partly / no; ``evaluate_claims`` judges each on the runs of both
presets (``paper``: every addition of the bench off; ``bench``: the shipped laws) and
tags it with ``preset``. Every measured number comes from the runs'
recordings (metrics: :func:`rlv_analysis.metrics.compute_metrics`, docs/design.md §7
(Metrics)); the module-level constants below are the claims' thresholds, and
tests/graph/test_paper_claims.py imports them.
"""

from __future__ import annotations

import math

import numpy as np

from rlv_analysis import metrics as metrics_mod
from rlv_analysis import report as report_mod
from rlv_analysis.metrics import AXES, CHANNELS
from rlv_analysis.reproduction.plan import LIMIT_NM, LIMIT_TEXT
from rlv_analysis.reproduction.results import RunResult

# The paper's own numbers (Wang, Zong, Tian 2014, section 5, Case 1).
PAPER_CASE1_SETTLING_S = {'alpha': 2.2, 'beta': 3.2, 'sigma': 3.0}
# Acceptance thresholds used for the verdicts (the claims are qualitative beyond these).
CASE1_SETTLING_BOUND_S = 4.0      # "about 2-3.5 s": every channel within 4 s
CASE1_SETTLING_MARGIN_S = 1.0     # 1a: within +-1 s of the paper's figure, faster or slower
CHATTER_RATIO_MIN = 10.0          # BOSMC torque total variation >= 10x ABFTSMC's
# 4d, "smooth": the steady torque oscillation (peak to peak above the cutoff) at most 1 % of
# the limit on every axis, the mark set before any run was judged (controller README, "the
# 1 % target"): on the paper's Fig. 4(e), drawn on the ±limit scale, a 1 % swing is about a
# line's width, so a smooth curve there oscillates by no more. BOSMC's ratio is reported
# beside it, never the mark.
SMOOTH_OSCILLATION_PERCENT_MAX = 1.0
# 4c: settling times are read at the control period; a difference within this many samples
# on either side is "equal" (the two runs' band exits can each fall one sample either way).
SETTLING_TOLERANCE_SAMPLES = 1
DIVERGED_ERROR_DEG = 5.0          # Case 1c: |e| beyond this after the Case 1 settling time
LOSS_CHECK_FROM_S = 4.0           # ... counted from this time on
ENVELOPE_WINDOW_S = 2.0           # Case 1c: error envelope after LOSS_CHECK_FROM_S and at the end
STEADY_FROM_S = 4.0               # chattering in the steady state: t >= this (after the
                                  # Case 1 settling bound; the transient swing is no chatter)
TRANSIENT_END_S = 5.0             # "saturates only in the transient": last saturation before
RATE_BAND_DEGPS = 0.5             # rate tracking: last exit from a +-0.5 deg/s band
LIMIT_TOLERANCE = 1e-9            # relative: the applied torque never exceeds the limit


# --------------------------------------------------------------------------- text

def f2(value, spec='.2f', none='—'):
    return report_mod.fmt(value, spec, none)


def triple(values, spec='.2f', none='not settled', sep=' / ') -> str:
    return sep.join(f2(v, spec, none) for v in values)


def sci(value) -> str:
    if value is None:
        return '—'
    exponent = int(math.floor(math.log10(abs(value)))) if value else 0
    mantissa = value / 10 ** exponent
    return f'{mantissa:.2f}e{exponent}'


def cell(text: str) -> str:
    return str(text).replace('|', '\\|').replace('\n', ' ')


# --------------------------------------------------------------------------- measures

def channel_settling(run: RunResult) -> list:
    return [run.metrics['channels'][name]['settling_time_s'] for name in CHANNELS]


def max_error_from(run: RunResult, from_s: float) -> list[float | None]:
    """max |attitude - command| per channel over t >= from_s (deg), from the recording."""
    return max_error_between(run, from_s, math.inf)


def max_error_between(run: RunResult, from_s: float, to_s: float) -> list[float | None]:
    """max |attitude - command| per channel over from_s <= t <= to_s (deg)."""
    series = run.record.series
    mask = (series.time_s >= from_s) & (series.time_s <= to_s)
    if not mask.any():
        return [None] * 3
    error = np.degrees(np.abs(series.attitude_rad - series.command_rad))[mask]
    return [float(v) for v in error.max(axis=0)]


def worst(values) -> float | None:
    return max((v for v in values if v is not None), default=None)


def rate_tracking(run: RunResult) -> dict:
    """Rate loop: settling of omega - omega_c in a +-RATE_BAND_DEGPS band (the metrics'
    settling definition), and max |omega - omega_c| after it, per axis."""
    command = run.record.extras.get('rate_command')
    series = run.record.series
    if command is None:
        return {'settling_s': [None] * 3, 'max_after_deg_s': [None] * 3}
    error = series.body_rate_radps - command
    error = np.where(np.isfinite(error), error, 0.0)
    window_end = run.metrics['settling_window_end_s']
    settle = metrics_mod.settling_times(series.time_s, error, window_end,
                                        band_deg=RATE_BAND_DEGPS)
    after = []
    for axis, value in enumerate(settle):
        mask = (series.time_s >= (value if value is not None else np.inf)) & (
            series.time_s <= window_end)
        after.append(float(np.degrees(np.abs(error[mask, axis])).max()) if mask.any() else None)
    return {'settling_s': settle, 'max_after_deg_s': after}


def steady_series(series: metrics_mod.RunSeries, from_s: float) -> metrics_mod.RunSeries:
    """The part of a run from ``from_s`` on (for the metrics of the steady state)."""
    mask = series.time_s >= from_s
    return metrics_mod.RunSeries(
        time_s=series.time_s[mask], attitude_rad=series.attitude_rad[mask],
        command_rad=series.command_rad[mask], torque_command_Nm=series.torque_command_Nm[mask],
        applied_torque_Nm=series.applied_torque_Nm[mask],
        body_rate_radps=series.body_rate_radps[mask])


def chattering(run: RunResult) -> dict:
    """The metrics' chattering index (total variation per second) of the commanded torque,
    and the same of the body rates: over the whole run and in the steady state."""
    series = run.record.series
    steady = steady_series(series, STEADY_FROM_S)
    steady_metrics = metrics_mod.compute_metrics(steady)
    rates = metrics_mod.total_variation_per_s(series.time_s, np.degrees(series.body_rate_radps))
    steady_rates = metrics_mod.total_variation_per_s(steady.time_s,
                                                     np.degrees(steady.body_rate_radps))
    return {'torque_Nm_per_s': [run.metrics['torque'][a]['total_variation_per_s_Nm']
                                for a in AXES],
            'rate_deg_s_per_s': [float(v) for v in rates],
            'steady_from_s': STEADY_FROM_S,
            'steady_torque_Nm_per_s': [steady_metrics['torque'][a]['total_variation_per_s_Nm']
                                       for a in AXES],
            'steady_rate_deg_s_per_s': [float(v) for v in steady_rates]}


def quiet_error(run: RunResult) -> list:
    """max |e| per channel after 8 s outside maneuvers (the metrics' steady-state error)."""
    return [run.metrics['channels'][n]['max_abs_error_after_8s_outside_maneuvers_deg']
            for n in CHANNELS]


def ratios(numerators, denominators) -> list[float]:
    return [b / a if a > 0 else math.inf for a, b in zip(denominators, numerators)]


def steady_rms(run: RunResult) -> list:
    return [(run.metrics['channels'][name]['steady_error'] or {}).get('rms_deg')
            for name in CHANNELS]


def peak_command(run: RunResult) -> list[float]:
    return [run.metrics['torque'][axis]['peak_command_Nm'] for axis in AXES]


def peak_applied(run: RunResult) -> list[float]:
    return [run.metrics['torque'][axis]['peak_applied_Nm'] for axis in AXES]


def last_saturated(run: RunResult) -> list:
    return [run.metrics['torque'][axis]['last_saturated_s'] for axis in AXES]


def last_above(run: RunResult, level_Nm: float) -> float | None:
    """Last time any commanded torque component exceeded level_Nm in magnitude."""
    series = run.record.series
    above = np.any(np.abs(series.torque_command_Nm) > level_Nm, axis=1)
    return float(series.time_s[np.flatnonzero(above)[-1]]) if above.any() else None


def oscillation_percent(run: RunResult) -> list:
    """The metrics' steady-state torque oscillation per axis, % of the limit (N m if the
    run has no limit: then None)."""
    return [run.metrics['torque'][axis]['steady_oscillation_percent_of_limit'] for axis in AXES]


def beta_hat_trajectory(run: RunResult) -> dict | None:
    """CABFTSMC's saturation-degree estimate beta_hat (adaptive_estimates[2]) from the
    recording: its peak, when, and its last value; None without the diagnostic."""
    estimates = run.record.extras.get('adaptive_estimates')
    if estimates is None or not np.isfinite(estimates[:, 2]).any():
        return None
    beta = np.where(np.isfinite(estimates[:, 2]), estimates[:, 2], 1.0)
    peak = int(np.argmax(beta))
    return {'max': float(beta[peak]), 'at_s': float(run.record.series.time_s[peak]),
            'end': float(beta[-1])}


def aborted(run: RunResult) -> bool:
    return run.exit_code not in (0, None) or run.final_status == 'aborted'


def end_time(run: RunResult) -> float:
    return float(run.record.series.time_s[-1])


def bank_reversals(run: RunResult) -> int:
    sigma_c = run.record.series.command_rad[:, 2]
    signs = np.sign(sigma_c[np.abs(sigma_c) > 1e-9])
    return int(np.count_nonzero(np.diff(signs) != 0))


def maneuver_error(run: RunResult) -> list[float | None]:
    """max |e| per channel while a command moves (or moved < 2 s ago), after 8 s."""
    series = run.record.series
    mask = metrics_mod.maneuver_mask(series.time_s, series.command_rad) & (
        series.time_s >= metrics_mod.TRACKING_START_S)
    if not mask.any():
        return [None] * 3
    error = np.degrees(np.abs(series.attitude_rad - series.command_rad))[mask]
    return [float(v) for v in error.max(axis=0)]


def diverges(run: RunResult) -> bool:
    """Case 1c's loss of tracking: the plant stopped, or |e| > DIVERGED_ERROR_DEG late."""
    late = worst(max_error_from(run, LOSS_CHECK_FROM_S))
    return aborted(run) or late is None or late > DIVERGED_ERROR_DEG


# --------------------------------------------------------------------------- claims

def claim(id_, text, paper, measured, verdict, why) -> dict:
    return {'id': id_, 'claim': text, 'paper': paper, 'measured': measured,
            'verdict': verdict, 'why': why}


def claim_1a(c1: RunResult) -> dict:
    """Settling within CASE1_SETTLING_MARGIN_S of the paper's figure on every channel, faster
    or slower (yes); settled but outside that margin (partly); a channel unsettled (no)."""
    paper = PAPER_CASE1_SETTLING_S
    settle = channel_settling(c1)
    settled = all(v is not None for v in settle)
    offsets = [v - paper[n] for v, n in zip(settle, CHANNELS) if v is not None]
    within = settled and all(abs(d) <= CASE1_SETTLING_MARGIN_S for d in offsets)
    shown = ', '.join(f'{d:+.1f}' for d in offsets)
    if within:
        why = f'every channel within ±{CASE1_SETTLING_MARGIN_S:g} s of the paper ({shown} s)'
    elif settled:
        why = (f'every channel settles, but not within ±{CASE1_SETTLING_MARGIN_S:g} s of the '
               f'paper ({shown} s): the gains, aerodynamics and initial state are this '
               'bench\'s own (docs/design.md §5 (Reference scenario)); the paper\'s tables '
               'are unavailable')
    else:
        why = 'a channel did not settle'
    return claim('1a', 'Case 1 (ABFTSMC, uncertainty + disturbance, no limit): '
                       'α, β, σ track in about 2–3.5 s',
                 ' / '.join(f'{paper[n]:g} s' for n in CHANNELS),
                 triple(settle, '.2f') + f' s (±{metrics_mod.SETTLING_BAND_DEG:g}° band)',
                 'yes' if within else ('partly' if settled else 'no'), why)


def claim_1b(c1: RunResult) -> dict:
    rates = rate_tracking(c1)
    ok = all(v is not None and v <= CASE1_SETTLING_BOUND_S for v in rates['settling_s'])
    return claim('1b', 'Case 1: body rates p, q, r track the virtual rate command ω_c',
                 'qualitative (rate figure)',
                 f"|ω−ω_c| inside ±{RATE_BAND_DEGPS:g}°/s from "
                 + triple(rates['settling_s'], '.2f') + ' s; max after: '
                 + triple(rates['max_after_deg_s'], '.3f', '—') + ' °/s',
                 'yes' if ok else 'no',
                 'the rate loop converges faster than the attitude loop, as backstepping '
                 'needs' if ok else 'a rate channel did not settle')


def claim_1c(c1: RunResult) -> dict:
    peaks = peak_command(c1)
    over = [axis for axis, v in zip(AXES, peaks) if v > LIMIT_NM]
    last = last_above(c1, LIMIT_NM)
    return claim('1c', f'Case 1: the torque exceeds {LIMIT_TEXT} N m in the transient',
                 f'> {LIMIT_TEXT} N m (transient)',
                 'peak |u| ' + ' / '.join(sci(v) for v in peaks) + ' N m (L/M/N); '
                 f'last above {LIMIT_TEXT} at {f2(last)} s',
                 'yes' if over else 'no',
                 f'{", ".join(over)} exceed the limit, by up to {max(peaks) / LIMIT_NM:.0f}×, '
                 'which motivates the constrained design' if over else
                 f'no axis exceeded {LIMIT_TEXT} N m')


def claim_2a(c1: RunResult, bo: RunResult) -> dict:
    tracks = all(v is not None for v in channel_settling(bo))
    ch_a, ch_b = chattering(c1), chattering(bo)
    ratio_u = ratios(ch_b['steady_torque_Nm_per_s'], ch_a['steady_torque_Nm_per_s'])
    ratio_w = ratios(ch_b['steady_rate_deg_s_per_s'], ch_a['steady_rate_deg_s_per_s'])
    whole_u = ratios(ch_b['torque_Nm_per_s'], ch_a['torque_Nm_per_s'])
    chatters = min(ratio_u) >= CHATTER_RATIO_MIN
    if tracks and chatters:
        why = (f'plain sign switching in both loops: in the steady state the torque varies '
               f'{min(ratio_u):.0f}–{max(ratio_u):.0f}× more per second (≥ '
               f'{CHATTER_RATIO_MIN:g}× required); ABFTSMC integrates its switching term '
               '(continuous ω_c and u). Over the whole run the ratio is smaller because '
               'both laws swing through the same large transient')
    elif not chatters:
        why = ('BOSMC\'s steady-state torque does not vary ≥ '
               f'{CHATTER_RATIO_MIN:g}× more per second than ABFTSMC\'s on every axis')
    elif chatters:
        why = (f'the steady-state torque varies {min(ratio_u):.0f}× more per second, but BOSMC '
               'did not settle')
    return claim('2a', 'BOSMC tracks, but its rates and torques chatter; ABFTSMC\'s are '
                       'continuous', 'qualitative (comparison figures)',
                 'BOSMC settles ' + triple(channel_settling(bo)) + ' s; total variation per '
                 f'second, BOSMC/ABFTSMC for t ≥ {STEADY_FROM_S:g} s: torque '
                 + triple(ratio_u, '.1f', '—') + '×, body rates '
                 + triple(ratio_w, '.1f', '—') + '× (whole run, transient included: '
                 'torque ' + triple(whole_u, '.1f', '—') + '×)',
                 'yes' if tracks and chatters else ('partly' if chatters else 'no'), why)


def claim_2b(c1: RunResult, bo: RunResult) -> dict:
    q_a, q_b = quiet_error(c1), quiet_error(bo)
    rms_a, rms_b = steady_rms(c1), steady_rms(bo)
    known = all(v is not None for v in q_a + q_b)
    every = known and all(b >= a for a, b in zip(q_a, q_b))
    worse = known and max(q_b) >= max(q_a)
    if every:
        why = 'BOSMC\'s steady-state error is at least ABFTSMC\'s on every channel'
    elif worse:
        why = ('BOSMC\'s worst channel is no better than ABFTSMC\'s, but it is more precise '
               'on some channel')
    else:
        why = 'BOSMC is more precise here in the steady state; its chattering (2a) is the price'
    why += (f'; the RMS from settling also counts the decay inside the '
            f'±{metrics_mod.SETTLING_BAND_DEG:g}° band, so it measures the approach, not the '
            'steady state')
    return claim('2b', 'BOSMC\'s steady error is not better than ABFTSMC\'s', 'qualitative',
                 'max |e| after 8 s outside maneuvers: ABFTSMC ' + triple(q_a, '.4f', '—')
                 + '°, BOSMC ' + triple(q_b, '.4f', '—') + '°; RMS from settling to the '
                 'first maneuver: ABFTSMC ' + triple(rms_a, '.4f', '—') + '°, BOSMC '
                 + triple(rms_b, '.4f', '—') + '°',
                 'yes' if every else ('partly' if worse else 'no'), why)


def gain_check_text(gain_runs: list[RunResult]) -> str:
    """Claim 3's note on the outer gains (the Case 1c gain check of the sweep)."""
    if not gain_runs:
        return ''
    parts = []
    for run in gain_runs:
        err = worst(max_error_from(run, LOSS_CHECK_FROM_S))
        parts.append(f'{run.spec.value[0]:g}/{run.spec.value[1]:g}: '
                     f'{"diverges" if diverges(run) else "tracks"} (max |e| {f2(err, ".1f")}°)')
    return ('; the outcome depends on the outer gains λ11/λ12 on α and σ: '
            + ', '.join(parts) + ' (sensitivity section)')


def claim_3(c1c: RunResult, gain_runs: list[RunResult]) -> dict:
    """Tracking lost (yes), unless other outer gains on the same plant keep it (partly:
    the outcome depends on the gains); tracking kept (no)."""
    late = max_error_from(c1c, LOSS_CHECK_FROM_S)
    stopped, end = aborted(c1c), end_time(c1c)
    lost = stopped or (worst(late) is not None and worst(late) > DIVERGED_ERROR_DEG)
    window_end = LOSS_CHECK_FROM_S + ENVELOPE_WINDOW_S
    early = max_error_between(c1c, LOSS_CHECK_FROM_S, window_end)
    final = max_error_between(c1c, end - ENVELOPE_WINDOW_S, end)
    how = (f'the plant stopped on a validity limit at t = {end:.2f} s '
           f'({c1c.failure or c1c.final_status})' if stopped else
           f'the run completed ({end:.0f} s), the α error envelope going from '
           f'{f2(early[0], ".1f")}° ({LOSS_CHECK_FROM_S:g}–{window_end:g} s) to '
           f'{f2(final[0], ".1f")}° (last {ENVELOPE_WINDOW_S:g} s)')
    tracking_gains = [run for run in gain_runs if not diverges(run)]
    depends = lost and bool(tracking_gains)
    return claim('3', f'ABFTSMC with the {LIMIT_TEXT} N m limit applied by plain clipping '
                      'fails to track (diverges)', 'diverges',
                 f'max |e| for t ≥ {LOSS_CHECK_FROM_S:g} s: ' + triple(late, '.1f', '—')
                 + f'°; {"plant stopped" if stopped else "run completed"}; '
                 f'peak commanded {sci(max(peak_command(c1c)))} N m',
                 ('partly' if depends else 'yes') if lost else 'no',
                 (f'the commanded torque winds up far beyond what the clipped actuator '
                  f'delivers; {how}'
                  + (f'; but {len(tracking_gains)} of {len(gain_runs)} outer gain sets keep '
                     'tracking, so divergence is not a property of the law alone'
                     if depends else '') if lost else
                  'tracking survived the clipping with these gains') + gain_check_text(gain_runs))


def claim_4a(c2: RunResult) -> dict:
    settle = channel_settling(c2)
    ok = (all(v is not None for v in settle) and not aborted(c2)
          and c2.metrics['tracking']['ok_outside_maneuvers'])
    return claim('4a', 'Case 2 (CABFTSMC with the limit) tracks with no visible steady error',
                 'no visible steady error',
                 'settles ' + triple(settle) + ' s; steady RMS ' + triple(steady_rms(c2), '.4f',
                                                                          '—')
                 + '°; max |e| after 8 s outside maneuvers '
                 + triple(quiet_error(c2), '.3f', '—') + '°',
                 'yes' if ok else 'no',
                 f'every channel settles into ±{metrics_mod.SETTLING_BAND_DEG:g}° and stays '
                 f'within {metrics_mod.TRACKING_BOUND_DEG:g}° outside maneuvers' if ok else
                 'a channel did not settle or left the tracking bound')


def claim_4b(c2: RunResult) -> dict:
    last = last_saturated(c2)
    applied = peak_applied(c2)
    within = all(v <= LIMIT_NM * (1 + LIMIT_TOLERANCE) for v in applied)
    sat_times = [c2.metrics['torque'][a]['time_in_saturation_s'] for a in AXES]
    transient = all(v is None or v <= TRANSIENT_END_S for v in last)
    saturates = any(v is not None for v in last) and max(sat_times) > 0.0
    ok = saturates and transient and within
    return claim('4b', 'Case 2 saturates only in the transient',
                 'saturation in the initial stage only',
                 'time in saturation ' + triple(sat_times) + ' s, last saturated at '
                 + triple(last, '.2f', 'never') + ' s (roll/pitch/yaw); peak applied '
                 + ' / '.join(sci(v) for v in applied) + ' N m',
                 'yes' if ok else 'no',
                 f'it saturates, and all saturation ends before {TRANSIENT_END_S:g} s; the '
                 'plant never applies more than the limit' if ok else
                 'applied torque above the limit' if not within else
                 'it never saturates: the limit was not exercised' if not saturates else
                 'saturation outside the first seconds')


def sample_period_s(run: RunResult) -> float:
    """The recording's control period (the median step of its time axis)."""
    return float(np.median(np.diff(run.record.series.time_s)))


def claim_4c(c1: RunResult, c2: RunResult) -> dict:
    """Slower on every channel by more than SETTLING_TOLERANCE_SAMPLES (yes); slower on some
    and equal within the tolerance on the rest (partly); faster on any channel, equal on all
    or unsettled (no)."""
    s1, s2 = channel_settling(c1), channel_settling(c2)
    tolerance = SETTLING_TOLERANCE_SAMPLES * max(sample_period_s(c1), sample_period_s(c2))
    known = all(a is not None and b is not None for a, b in zip(s1, s2))
    differences = [b - a for a, b in zip(s1, s2)] if known else []
    # A margin of 1e-9 s: settling times are sums of periods, their difference a float.
    slower = [d > tolerance + 1e-9 for d in differences]
    faster = [d < -tolerance - 1e-9 for d in differences]
    equal = [CHANNELS[i] for i, d in enumerate(differences) if not slower[i] and not faster[i]]
    if known and all(slower):
        verdict = 'yes'
        why = (f'with |u| ≤ {LIMIT_TEXT} N m the attitude cannot be turned as fast as with '
               f'the {sci(max(peak_command(c1)))} N m of Case 1')
    elif known and any(slower) and not any(faster):
        verdict = 'partly'
        why = (f'slower on {", ".join(n for n, x in zip(CHANNELS, slower) if x)}, but '
               f'{", ".join(equal)} equal within ±{tolerance:g} s '
               f'({SETTLING_TOLERANCE_SAMPLES} sample)')
    else:
        verdict = 'no'
        why = ('a channel did not settle' if not known else
               f'faster on {", ".join(n for n, x in zip(CHANNELS, faster) if x)}'
               if any(faster) else f'equal within ±{tolerance:g} s on every channel')
    return claim('4c', 'Case 2 responds slower than Case 1', 'slower than Case 1',
                 'settling Case 2 − Case 1: ' + ' / '.join(
                     f2(b - a, '+.2f') if a is not None and b is not None else '—'
                     for a, b in zip(s1, s2)) + f' s (equal within ±{tolerance:g} s)',
                 verdict, why)


def claim_4d(c2: RunResult, bo: RunResult) -> dict:
    """Smooth: the steady-state oscillation of Case 2's torque (peak-to-peak less its content
    below the cutoff) is at most SMOOTH_OSCILLATION_PERCENT_MAX of the limit on every axis
    (yes), on some axes (partly), on none (no). BOSMC's oscillation (the sign-switching law
    of the paper's comparison) is reported beside it."""
    torque, reference = c2.metrics['torque'], bo.metrics['torque']
    pp = [torque[a]['steady_oscillation_pp_Nm'] for a in AXES]
    bosmc_pp = [reference[a]['steady_oscillation_pp_Nm'] for a in AXES]
    percent = oscillation_percent(c2)
    hz = [torque[a]['steady_oscillation_frequency_Hz'] for a in AXES]
    windows = c2.metrics['steady_oscillation']['windows_s']
    known = bool(windows) and all(v is not None for v in pp + percent)
    fractions = [a / b if b and b > 0 else None for a, b in zip(pp, bosmc_pp)] if known else []
    within = [v <= SMOOTH_OSCILLATION_PERCENT_MAX for v in percent] if known else []
    mark = f'{SMOOTH_OSCILLATION_PERCENT_MAX:g} % of the limit'
    if known and all(within):
        verdict, why = 'yes', f'every axis oscillates by at most {mark}'
    elif known and any(within):
        verdict = 'partly'
        why = (f'{", ".join(a for a, ok in zip(AXES, within) if ok)} within {mark}; '
               f'{", ".join(a for a, ok in zip(AXES, within) if not ok)} above it')
    else:
        verdict = 'no'
        why = ('no steady-state window (not settled)' if not known else
               f'every axis oscillates by more than {mark} (up to {max(percent):.1f} %)')
    cutoff = c2.metrics['steady_oscillation']['cutoff_Hz']
    return claim('4d', 'Case 2: the control inputs are smooth in the steady state',
                 '"the behaviors of three control inputs are smooth" (Fig. 4(e))',
                 'peak-to-peak of u less its content below '
                 f'{cutoff:g} Hz: ' + ' / '.join(sci(v) for v in pp) + ' N m = '
                 + triple(percent, '.2f', '—') + f' % of the limit (mark ≤ {mark}; dominant '
                 + triple(hz, '.1f', '—') + ' Hz) over '
                 + ', '.join(f'{a:.1f}–{b:.1f} s' for a, b in windows)
                 + '; beside BOSMC\'s (Case 1) ' + ' / '.join(sci(v) for v in bosmc_pp)
                 + ' N m: ' + triple([None if f is None else 100.0 * f for f in fractions],
                                     '.2f', '—') + ' % of it',
                 verdict, why)


def claim_5(long: RunResult) -> dict:
    ok = not aborted(long) and long.metrics['tracking']['ok_outside_maneuvers']
    return claim('5', '(bench extension) Case 2 keeps tracking through several bank reversals',
                 '— (not in the paper)',
                 f'{bank_reversals(long)} bank reversal(s) in {end_time(long):.0f} s; max '
                 '|e| after 8 s outside maneuvers ' + triple(quiet_error(long), '.3f', '—')
                 + '°, during maneuvers ' + triple(maneuver_error(long), '.2f', '—') + '°',
                 'yes' if ok else 'no',
                 f'within the {metrics_mod.TRACKING_BOUND_DEG:g}° tracking bound between '
                 'maneuvers' if ok else 'the tracking bound is exceeded between maneuvers')


# The runs each preset's claims are judged on: case -> run key. BOSMC is the same law in
# both presets (it has no additions).
PRESET_RUNS = {
    'paper': {'case1': 'paper_case1', 'case1_bosmc': 'case1_bosmc', 'case1c': 'paper_case1c',
              'case2': 'paper_case2', 'case2_long': 'paper_case2_long'},
    'bench': {key: key for key in ('case1', 'case1_bosmc', 'case1c', 'case2', 'case2_long')},
}


def claims_of(runs: dict[str, RunResult], gain_runs: list[RunResult]) -> list[dict]:
    """Each claim whose runs are there (keyed by case), in the paper's order."""
    checks = (
        (('case1',), claim_1a), (('case1',), claim_1b), (('case1',), claim_1c),
        (('case1', 'case1_bosmc'), claim_2a), (('case1', 'case1_bosmc'), claim_2b),
        (('case1c',), lambda c1c: claim_3(c1c, gain_runs)),
        (('case2',), claim_4a), (('case2',), claim_4b), (('case1', 'case2'), claim_4c),
        (('case2', 'case1_bosmc'), claim_4d),
        (('case2_long',), claim_5),
    )
    return [check(*(runs[key] for key in keys)) for keys, check in checks
            if all(key in runs for key in keys)]


def evaluate_claims(runs: dict[str, RunResult],
                    gain_runs: dict[str, list[RunResult]]) -> list[dict]:
    """Every claim on the paper preset's runs, then on the bench's; ``gain_runs`` holds
    each preset's Case 1c gain check (plan.GAIN_GROUPS), so claim 3 is judged the same way
    on both."""
    judged = []
    for preset, keys in PRESET_RUNS.items():
        cases = {case: runs[key] for case, key in keys.items() if key in runs}
        for item in claims_of(cases, gain_runs.get(preset, [])):
            if preset == 'bench' and item['id'] == '2a':
                item['why'] += ('; this row compares the bench\'s ABFTSMC, whose boundary '
                                'layers φ1, φ2 smooth it further: the paper row (sign '
                                'switching as the seed writes it) is the claim\'s test')
            judged.append({**item, 'preset': preset})
    return judged


def claims_table(claims: list[dict]) -> list[str]:
    lines = ['| # | preset | claim | paper | measured here | agrees | why |',
             '|---|---|---|---|---|---|---|']
    order = {c['id']: index for index, c in enumerate(claims)}
    for c in sorted(claims, key=lambda c: (order[c['id']], c.get('preset') != 'paper')):
        lines.append(f"| {c['id']} | {c.get('preset', 'bench')} | {cell(c['claim'])} | "
                     f"{cell(c['paper'])} | {cell(c['measured'])} | **{c['verdict']}** | "
                     f"{cell(c['why'])} |")
    return lines
