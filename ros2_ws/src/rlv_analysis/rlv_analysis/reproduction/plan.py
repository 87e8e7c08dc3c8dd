"""What the reproduction runs: the paper's cases, the sensitivity sweep, the gain check.

A run is a :class:`RunSpec`: a base scenario (a shipped name or a YAML path) with
plant and controller-gain overrides merged over the scenario's own, the torque
limit the control law designs for, and the simulated duration. The driver
(``rlv_experiments.reproduction``) flies it through the SIL runner; no
scenario file is generated. The reference scenario: docs/design.md §5
(Reference scenario).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from rlv_common.reference_vehicle import TORQUE_LIMIT_NM

LIMIT_NM = TORQUE_LIMIT_NM          # the paper's actuator limit, per axis
REFERENCE_INERTIA_ERROR = 0.2       # Case 2's inertia error scale (J = J0 (1 + 0.2))
CASE_KEYS = ('case1', 'case1_bosmc', 'case1c', 'case2', 'case2_long')
# The cases again with the paper preset (every addition of the bench off); BOSMC has none.
PAPER_CASE_KEYS = ('paper_case1', 'paper_case1c', 'paper_case2', 'paper_case2_long')


def limit_text(value: float) -> str:
    """2e5, 1e6, ... (a torque in N m, as the paper writes it)."""
    return f'{value:.0e}'.replace('+0', '').replace('+', '')


LIMIT_TEXT = limit_text(LIMIT_NM)


@dataclass
class RunSpec:
    key: str                      # run directory name in the work directory
    title: str
    base: str                     # shipped scenario name or a scenario YAML path
    duration_s: float
    plant: dict = field(default_factory=dict)              # overrides of the scenario's plant
    controller_gains: dict = field(default_factory=dict)   # overrides of its gains
    law_torque_limit_Nm: float | None = None   # None: the law designs for the plant's limit
    preset: str = 'bench'         # the law's gain set (rlv_controller.laws.PRESETS)
    group: str = 'case'           # case | limit | inertia | gains | saturation
    value: object = None          # the swept value (group != case)
    same_as: str | None = None    # sweep point identical to an earlier run: reuse it

    @property
    def mismatched(self) -> bool:
        """The law designs for another limit than the plant applies (a sensitivity row)."""
        return self.law_torque_limit_Nm is not None

    def request(self, run_dir: str, log_path: str) -> dict:
        """The keyword arguments of ``run_scenario`` for this run."""
        return {'base': self.base, 'run_dir': run_dir, 'duration_s': float(self.duration_s),
                'plant': dict(self.plant), 'controller_gains': dict(self.controller_gains),
                'law_torque_limit_Nm': self.law_torque_limit_Nm, 'preset': self.preset,
                'log_path': log_path}


# Case 2 with the bench's two anti-windup additions to CABFTSMC switched off one at a time
# and together (controller README, "Saturation mechanism"); beta_hat stays as shipped (its
# gating and leakage are on; the paper preset's runs switch every addition off):
# key -> (label, gain overrides).
ADDITIONS_OFF = {'rate_command_limit_enabled': False, 'conditional_integration': False}
SATURATION_VARIANTS = {
    'shipped': ('shipped CABFTSMC', {}),
    'no_rate_limit': ('rate-command limit off', {'rate_command_limit_enabled': False}),
    'no_conditional_integration': ('conditional integration off',
                                   {'conditional_integration': False}),
    'anti_windup_off': ('both off: β̂\'s compensation alone (gated, leaking, as shipped)',
                        dict(ADDITIONS_OFF)),
    'no_compensation': ('both off, β̂ fixed at 1 (γ4 = 0)',
                        {**ADDITIONS_OFF, 'gamma4': 0.0}),
}


def saturation_specs(case_s: float) -> list[RunSpec]:
    specs = []
    for key, (label, gains) in SATURATION_VARIANTS.items():
        if not gains:
            specs.append(RunSpec('case2', 'Case 2', 'case2', case_s, group='saturation',
                                 value=key, same_as='case2'))
            continue
        specs.append(RunSpec(f'saturation_{key}', f'Case 2, {label}', 'case2', case_s,
                             controller_gains=dict(gains), group='saturation', value=key))
    return specs


def inertia_key(value: float) -> str:
    percent = int(round(value * 100))
    return f'{"m" if percent < 0 else "p"}{abs(percent)}'


def case_specs(case_s: float, long_s: float) -> list[RunSpec]:
    cases = [
        RunSpec('case1', 'Case 1: ABFTSMC, no torque limit', 'case1', case_s),
        RunSpec('case1_bosmc', 'Case 1: BOSMC baseline, no torque limit', 'case1_bosmc', case_s),
        RunSpec('case1c', f'Case 1c: ABFTSMC, {LIMIT_TEXT} N m limit by clipping at the plant',
                'case1c', case_s),
        RunSpec('case2', f'Case 2: CABFTSMC, {LIMIT_TEXT} N m limit', 'case2', case_s),
        RunSpec('case2_long', 'Case 2 on the long profile (bank reversals)', 'case2_long',
                long_s),
    ]
    paper = [RunSpec(f'paper_{spec.key}', f'{spec.title}, paper preset', spec.base,
                     spec.duration_s, preset='paper')
             for spec in cases if f'paper_{spec.key}' in PAPER_CASE_KEYS]
    return cases + paper


def limit_specs(limits, sweep_s: float, case_s: float) -> list[RunSpec]:
    """Case 2 with another plant limit: the law informed of it, and (one extra run per
    non-reference limit) the law still designing for the reference limit."""
    specs = []
    for value in limits:
        if value == LIMIT_NM:
            specs.append(RunSpec('case2', 'Case 2', 'case2', case_s, group='limit', value=value,
                                 same_as='case2'))
            continue
        plant = {'torque_limit_mode': 'symmetric', 'torque_limit_Nm': [float(value)] * 3,
                 'inertia_error_scale': REFERENCE_INERTIA_ERROR}
        key = f'sweep_limit_{limit_text(value)}'
        specs.append(RunSpec(key, f'Case 2, limit {value:g} N m (law informed)', 'case2',
                             sweep_s, plant=plant, group='limit', value=value))
        specs.append(RunSpec(f'{key}_law_{LIMIT_TEXT}',
                             f'Case 2, law designs for {LIMIT_TEXT} N m, plant applies '
                             f'{limit_text(value)} N m', 'case2', sweep_s, plant=dict(plant),
                             law_torque_limit_Nm=LIMIT_NM, group='limit', value=value))
    return specs


def inertia_specs(inertias, sweep_s: float, case_s: float) -> list[RunSpec]:
    specs = []
    for value in inertias:
        if value == REFERENCE_INERTIA_ERROR:
            specs.append(RunSpec('case2', 'Case 2', 'case2', case_s, group='inertia',
                                 value=value, same_as='case2'))
            continue
        specs.append(RunSpec(f'sweep_inertia_{inertia_key(value)}',
                             f'Case 2, inertia error {value:+.0%}', 'case2', sweep_s,
                             plant={'inertia_error_scale': float(value)}, group='inertia',
                             value=value))
    return specs


def shipped_abftsmc_gains() -> dict:
    """ABFTSMC's shipped gain set: the defaults of its PARAMETERS table."""
    from rlv_common.params import defaults
    from rlv_controller.laws import law_class
    return defaults(law_class('abftsmc').PARAMETERS)


# The gain check's group per preset (claim 3 is judged on each preset's own check).
GAIN_GROUPS = {'bench': 'gains', 'paper': 'paper_gains'}


def gain_specs(case_s: float, preset: str = 'bench') -> list[RunSpec]:
    """Case 1c's divergence depends on the outer-loop gains of the alpha and sigma
    channels: the shipped gains and three others, same plant, same clipping, flown with
    ``preset``'s law."""
    base_gains = shipped_abftsmc_gains()
    l11, l12 = list(base_gains['lambda11']), list(base_gains['lambda12'])
    shipped = (float(l11[0]), float(l12[0]))
    prefix = '' if preset == 'bench' else f'{preset}_'
    case_key = f'{prefix}case1c'
    group, label = GAIN_GROUPS[preset], f'{preset} preset'
    specs = []
    for pair in ((0.9, 0.45), (1.0, 0.4), (1.0, 0.5), shipped):
        if pair == shipped:
            specs.append(RunSpec(case_key, f'Case 1c (shipped gains, {label})', 'case1c',
                                 case_s, preset=preset, group=group, value=pair,
                                 same_as=case_key))
            continue
        gains = {'lambda11': [pair[0], float(l11[1]), pair[0]],
                 'lambda12': [pair[1], float(l12[1]), pair[1]]}
        specs.append(RunSpec(f'{prefix}gains_case1c_{pair[0]:g}_{pair[1]:g}'.replace('.', 'p'),
                             f'Case 1c, λ11/λ12 = {pair[0]:g}/{pair[1]:g}, {label}', 'case1c',
                             case_s, controller_gains=gains, preset=preset, group=group,
                             value=pair))
    return specs


def plan_runs(quick: bool, skip_sweep: bool) -> list[RunSpec]:
    """Every run, cases first; sweep points equal to a case carry ``same_as``."""
    case_s = 10.0 if quick else 20.0
    long_s = 16.0 if quick else 60.0
    sweep_s = 10.0 if quick else 20.0
    specs = case_specs(case_s, long_s)
    if skip_sweep:
        return specs
    limits = (2.0e5, LIMIT_NM) if quick else (2.0e5, LIMIT_NM, 5.0e5, 1.0e6)
    reference = REFERENCE_INERTIA_ERROR
    inertias = (reference, 0.4) if quick else (-0.2, 0.0, reference, 0.4)
    specs += limit_specs(limits, sweep_s, case_s)
    specs += inertia_specs(inertias, sweep_s, case_s)
    if not quick:
        specs += (gain_specs(case_s) + gain_specs(case_s, 'paper')
                  + saturation_specs(case_s))
    return specs
