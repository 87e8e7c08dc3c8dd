"""Rerunnable experiments on the control laws (no ROS): ``law_study`` (scripts/law_study.sh).

``oscillation``: the cause of the steady-state torque oscillation. Starting from
the paper's integrated relay (``switching_boundary_s1/_s2`` = 0, i.e. sign()),
one part of the law at a time is switched off or changed, and the steady-state
oscillation (rlv_analysis.metrics, docs/design.md §7) is measured: amplitude per
axis (% of the 3e5 N m limit), dominant frequency, max |e| after 8 s, settling.
The shipped laws (with the boundary layers) close the table.

``saturation``: Case 2 with the bench's additions to CABFTSMC switched off one at
a time and together (``rlv_analysis.reproduction.plan.SATURATION_VARIANTS``, the
same variants the reproduction records): tracking, settling, time in
saturation and the trajectory of the saturation-degree estimate beta_hat.

Both print a Markdown table (the controller README holds a copy). The closed
loop is :func:`rlv_sil.engines.direct.simulate` on the reference scenario with the
trajectory coupling (docs/design.md §5).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from rlv_analysis.metrics import AXES, CHANNELS, RunSeries, compute_metrics
from rlv_analysis.reproduction.plan import ADDITIONS_OFF, SATURATION_VARIANTS
from rlv_common.reference_vehicle import TORQUE_LIMIT_NM
from rlv_sil.engines.direct import simulate

SIGN = {'switching_boundary_s1': 0.0}                  # CABFTSMC with the paper's sign()
SIGN_BOTH = {'switching_boundary_s1': 0.0, 'switching_boundary_s2': 0.0}   # ABFTSMC
# (label, law, gain overrides): each row changes one part of the sign() law.
OSCILLATION_VARIANTS = (
    ('CABFTSMC, paper: ω_n integrates sign(s1)', 'cabftsmc', SIGN),
    ('… robust e1 differentiator 10× faster (L × 100)', 'cabftsmc',
     {**SIGN, 'attitude_differentiator_lipschitz': 500.0}),
    ('… filter on ω_c 4× faster (200 rad/s)', 'cabftsmc',
     {**SIGN, 'rate_filter_natural_frequency_radps': 200.0}),
    ('… adaptive laws off (γ1 = γ3 = γ4 = 0)', 'cabftsmc',
     {**SIGN, 'gamma1': 0.0, 'gamma3': 0.0, 'gamma4': 0.0}),
    ('… boundary-layer term of u off (k3 = γ3 = 0)', 'cabftsmc',
     {**SIGN, 'k3': [0.0] * 3, 'gamma3': 0.0}),
    ('… fractional powers off (λ12 = 1e-4, λ22 = 0)', 'cabftsmc',
     {**SIGN, 'lambda12': [1e-4] * 3, 'lambda22': [0.0] * 3}),
    ('… additions off (rate-command limit, conditional integration)', 'cabftsmc',
     {**SIGN, **ADDITIONS_OFF}),
    ('… switching term of ω_n off (k1 = γ1 = 0)', 'cabftsmc',
     {**SIGN, 'k1': [0.0] * 3, 'gamma1': 0.0}),
    ('CABFTSMC shipped: sat(s1/φ1), φ1 = 0.002 rad/s', 'cabftsmc', {}),
    ('ABFTSMC, paper: ω_n, u_n integrate sign(s1), sign(s2)', 'abftsmc', SIGN_BOTH),
    ('… boundary layer on s1 only', 'abftsmc', {'switching_boundary_s2': 0.0}),
    ('… boundary layer on s2 only', 'abftsmc', {'switching_boundary_s1': 0.0}),
    ('ABFTSMC shipped: φ1 = 0.002 rad/s, φ2 = 0.02 rad/s²', 'abftsmc', {}),
)


# The paper's cases: ABFTSMC flies Case 1 (no limit), CABFTSMC Case 2 (3e5 N m at the
# plant and in the law). The oscillation is given in % of 3e5 N m for both.
CASE_LIMIT_NM = {'abftsmc': None, 'cabftsmc': TORQUE_LIMIT_NM}


def run_variant(law: str, gains: dict, rate_hz: float, duration_s: float) -> dict:
    """One closed-loop run of the law's case; its metrics plus the beta_hat trajectory."""
    limit = CASE_LIMIT_NM[law]
    params = dict(gains) if limit is None else {'torque_limit_Nm': limit, **gains}
    run = simulate(law, limit, period_s=1.0 / rate_hz, duration_s=duration_s, params=params)
    series = RunSeries(run['t'], run['attitude'], run['command'], run['torque'], run['applied'],
                       run['rate'])
    metrics = compute_metrics(series, np.full(3, TORQUE_LIMIT_NM))
    beta = run['diag']['adaptive_estimates'][:, 2]
    metrics['completed'] = run['completed']
    metrics['beta_hat'] = {'max': float(beta.max()), 'at_s': float(run['t'][np.argmax(beta)]),
                           'end': float(beta[-1]), 'at_5s': float(np.interp(5.0, run['t'], beta))}
    return metrics


def percent(metrics: dict) -> str:
    values = [metrics['torque'][a]['steady_oscillation_percent_of_limit'] for a in AXES]
    return ' / '.join('—' if v is None else f'{v:.2f}' for v in values)


def frequency(metrics: dict) -> str:
    values = {metrics['torque'][a]['steady_oscillation_frequency_Hz'] for a in AXES}
    return ', '.join('—' if v is None else f'{v:.1f}' for v in sorted(values, key=str))


def settling(metrics: dict) -> str:
    values = [metrics['channels'][c]['settling_time_s'] for c in CHANNELS]
    return ' / '.join('—' if v is None else f'{v:.2f}' for v in values)


def late_error(metrics: dict) -> str:
    values = [metrics['channels'][c]['max_abs_error_after_8s_deg'] for c in CHANNELS]
    return ' / '.join('—' if v is None else f'{v:.3f}' for v in values)


def oscillation_table(rate_hz: float, duration_s: float) -> list[str]:
    lines = [f'Steady-state torque oscillation, reference scenario, {rate_hz:g} Hz, '
             f'{duration_s:g} s; CABFTSMC on Case 2 (3e5 N m limit), ABFTSMC on Case 1 (no '
             f'limit) (`law_study oscillation --rate {rate_hz:g}`):', '',
             '| variant | oscillation roll / pitch / yaw (% of 3e5 N m) | frequency (Hz) | '
             'max abs e after 8 s (°) | settling α / β / σ (s) |', '|---|---|---|---|---|']
    for label, law, gains in OSCILLATION_VARIANTS:
        m = run_variant(law, gains, rate_hz, duration_s)
        lines.append(f'| {label} | {percent(m)} | {frequency(m)} | {late_error(m)} | '
                     f'{settling(m)} |')
        print(lines[-1], file=sys.stderr, flush=True)
    return lines


def saturation_table(rate_hz: float, duration_s: float) -> list[str]:
    lines = [f'Case 2, additions switched off, {rate_hz:g} Hz, {duration_s:g} s '
             f'(`law_study saturation --rate {rate_hz:g}`):', '',
             '| variant | tracks | settling α / β / σ (s) | time in saturation (s, worst axis) | '
             'β̂ max (at s) | β̂ at 5 s / end | oscillation (% of limit) |',
             '|---|---|---|---|---|---|---|']
    for label, gains in SATURATION_VARIANTS.values():
        m = run_variant('cabftsmc', gains, rate_hz, duration_s)
        beta = m['beta_hat']
        saturated = max(m['torque'][a]['time_in_saturation_s'] for a in AXES)
        tracks = m['completed'] and m['tracking']['ok_outside_maneuvers']
        lines.append(f"| {label} | {'yes' if tracks else 'no'} | {settling(m)} | "
                     f"{saturated:.2f} | {beta['max']:.2f} ({beta['at_s']:.2f}) | "
                     f"{beta['at_5s']:.2f} / {beta['end']:.2f} | {percent(m)} |")
        print(lines[-1], file=sys.stderr, flush=True)
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog='law_study', description=__doc__.split('\n')[0])
    parser.add_argument('study', choices=('oscillation', 'saturation'))
    parser.add_argument('--rate', type=float, default=100.0, help='control rate (Hz), default 100')
    parser.add_argument('--duration', type=float, default=None,
                        help='simulated s (default: 10 for oscillation, 20 for saturation)')
    args = parser.parse_args(argv)
    if not 1.0 <= args.rate <= 10000.0:
        parser.error(f'--rate must be in [1, 10000] Hz, got {args.rate:g}')
    if args.study == 'oscillation':
        lines = oscillation_table(args.rate, args.duration or 10.0)
    else:
        lines = saturation_table(args.rate, args.duration or 20.0)
    print('\n'.join(lines))
    return 0


if __name__ == '__main__':
    sys.exit(main())
