"""Each law's step against its written equations, computed independently here.

As Basilisk's module tests do, the truth is worked out in the test in plain
numpy from the equations documented in rlv_controller/README.md and the laws'
docstrings (rlv_controller/laws/abftsmc.py, cabftsmc.py, bosmc.py, filters.py),
without the laws' helpers: the kinematics matrix R(alpha, beta) is written out
and inverted numerically, the second-order filter is solved in closed form
(not by the matrix exponential), the Levant differentiator is its Euler
recursion. No ROS.

Two samples from a fresh law: the first one includes the filters' start-up
(command filter at rest at the command, so Omega_c' = 0; rate filter at rest
at the measured rate; e1 differentiator at e1 with zero derivative, so
e1' = 0 and s1 = lambda11 e1 + lambda12 sig(e1)^(q1/p1); e2 differentiator
at 0); the second one has a moving command, nonzero integrals omega_n, u_n and
adaptive estimates outside their dead zones, and fractional powers of errors
of a few degrees.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from law_relations import sig
from rotational import nominal_inertia_matrix

from rlv_common.reference_vehicle import TORQUE_LIMIT_NM
from rlv_controller.laws import law_class, make_law

T = 0.01                 # control period (s)
SUBSTEPS = 10            # internal_substep_s = 1 ms: Euler steps of the Levant differentiators
J0 = nominal_inertia_matrix()

# (attitude [alpha, beta, sigma] (deg), body rate [p, q, r] (rad/s), command (deg)) per sample.
SAMPLES = {
    # Near the command, the rate near its command: nothing saturates.
    'tracking': [((3.0, 1.5, 12.0), (0.0323, 0.0422, 0.009), (3.8, 1.2, 12.6)),
                 ((3.02, 1.49, 12.05), (0.0443, 0.0472, 0.004), (3.81, 1.21, 12.64))],
    # Far from the rate command: CABFTSMC's command exceeds the torque limit.
    'large_rate_error': [((8.0, -2.0, 25.0), (0.01, 0.02, -0.01), (10.0, 0.0, 20.0)),
                         ((8.05, -1.9, 24.9), (0.25, -0.2, 0.3), (10.02, -0.03, 19.9))],
}
# Non-zero initial estimates so that they enter the first torque; the rest is the shipped set.
OVERRIDES = {
    'abftsmc': {'rho1_initial': 0.01, 'rho2_initial': 0.05},
    'cabftsmc': {'rho1_initial': 0.01, 'rho3_initial': 0.01, 'inv_theta_initial': 1.2},
    'bosmc': {},
}


def kinematics(alpha, beta):
    """R(alpha, beta): [alpha, beta, sigma]' = R [p, q, r]."""
    sa, ca, tb, secb = math.sin(alpha), math.cos(alpha), math.tan(beta), 1.0 / math.cos(beta)
    return np.array([[-ca * tb, 1.0, -sa * tb],
                     [sa, 0.0, -ca],
                     [ca * secb, 0.0, sa * secb]])


class Filter:
    """x1' = x2, x2' = -2 zeta wf x2 - wf^2 (x1 - u), u held over T: the closed-form
    (underdamped) solution; ``period`` returns the period means of x1 and x2."""

    def __init__(self, wf, zeta, x1):
        assert 0.0 < zeta < 1.0
        self.wf, self.zeta = wf, zeta
        self.x1, self.x2 = np.array(x1, dtype=float), np.zeros(3)

    def period(self, u):
        wf, a = self.wf, self.zeta * self.wf
        b = wf * math.sqrt(1.0 - self.zeta ** 2)
        y0 = self.x1 - u
        B = (self.x2 + a * y0) / b
        decay, c, s = math.exp(-a * T), math.cos(b * T), math.sin(b * T)
        x1_end = u + decay * (y0 * c + B * s)
        x2_end = decay * (self.x2 * c - (wf * wf * y0 + a * self.x2) / b * s)
        integral_cos = (decay * (b * s - a * c) + a) / (wf * wf)     # of e^(-at) cos(bt) over T
        integral_sin = (decay * (-a * s - b * c) + b) / (wf * wf)    # of e^(-at) sin(bt) over T
        x1_mean = u + (y0 * integral_cos + B * integral_sin) / T
        x2_mean = (x1_end - self.x1) / T                              # mean of x2 = x1'
        self.x1, self.x2 = x1_end, x2_end
        return x1_mean, x2_mean


class Levant:
    """z0' = -1.5 L^(1/2) max(|e|, phi)^(1/2) sat(e/phi) + z1, z1' = -1.1 L sat(e/phi),
    e = z0 - f, f held; SUBSTEPS explicit Euler steps per period; returns z1 ~ f'."""

    def __init__(self, lipschitz, phi, z0, continuation=True):
        self.L, self.phi, self.continuation = lipschitz, phi, continuation
        self.z0, self.z1 = np.array(z0, dtype=float), np.zeros(3)

    def period(self, f):
        h = T / SUBSTEPS
        for _ in range(SUBSTEPS):
            e = self.z0 - f
            sat = np.clip(e / self.phi, -1.0, 1.0)
            # The seed's eq. 54 keeps |e|^(1/2) inside the layer; the bench continues it.
            magnitude = np.maximum(np.abs(e), self.phi) if self.continuation else np.abs(e)
            self.z0, self.z1 = (
                self.z0 + h * (-1.5 * math.sqrt(self.L)
                               * np.sqrt(magnitude) * sat
                               + self.z1),
                self.z1 + h * (-1.1 * self.L * sat))
        return self.z1.copy()


def saturated_sign(s, phi):
    """sat(s / phi): s / phi inside the layer, sign(s) outside; phi = 0 is the seed's sign."""
    return np.sign(s) if phi == 0.0 else np.clip(s / phi, -1.0, 1.0)


def adapted(estimate, vector, dead_zone, rate, frozen=False):
    """Dead-zone law (seed eq. 56), one Euler step: rate |v| outside the dead zone."""
    norm = float(np.linalg.norm(vector))
    return estimate + T * rate * norm if norm > dead_zone and not frozen else estimate


class AttitudeLoop:
    """ABFTSMC/CABFTSMC outer loop: s1, omega_c = R^-1 Omega_c' + omega_n - R^-1 (l11 e1 +
    l12 sig(e1)^(q1/p1)) (corrective part optionally limited), rho1_hat, filter on omega_c."""

    def __init__(self, p, attitude, rate, command):
        self.p = p
        self.command_filter = Filter(p['command_filter_natural_frequency_radps'],
                                     p['command_filter_damping'], command)
        self.rate_filter = Filter(p['rate_filter_natural_frequency_radps'],
                                  p['rate_filter_damping'], rate)
        self.e1_differentiator = Levant(p['attitude_differentiator_lipschitz'],
                                        p['attitude_differentiator_boundary'], attitude - command,
                                        p['differentiator_linear_continuation'])
        self.omega_n, self.rho1 = np.zeros(3), p['rho1_initial']

    def sample(self, attitude, command):
        p = self.p
        _, self.command_rate = self.command_filter.period(command)
        e1 = attitude - command
        terminal = p['lambda11'] * e1 + p['lambda12'] * sig(e1, p['q1'] / p['p1'])
        self.s1 = self.e1_differentiator.period(e1) + terminal
        self.R_inv = np.linalg.inv(kinematics(attitude[0], attitude[1]))
        corrective = self.omega_n - self.R_inv @ terminal
        limit = p['rate_command_limit_radps'] if p['rate_command_limit_enabled'] else np.inf
        self.clipped = np.abs(corrective) > limit
        self.omega_c = self.R_inv @ self.command_rate + np.clip(corrective, -limit, limit)
        return self.rate_filter.period(self.omega_c)

    def integrate(self, frozen):
        p = self.p
        layer = saturated_sign(self.s1, p['switching_boundary_s1'])      # sat(s1 / phi1)
        step = -T * self.R_inv @ ((p['k1'] + self.rho1) * layer)
        self.omega_n = self.omega_n + np.where(self.clipped | frozen, 0.0, step)
        self.rho1 = adapted(self.rho1, self.s1, p['delta1'], p['gamma1'], np.any(frozen))


def truth_abftsmc(p, samples):
    outer, u_n, rho2, e2_differentiator = None, np.zeros(3), p['rho2_initial'], None
    for attitude, rate, command in samples:
        if outer is None:
            outer = AttitudeLoop(p, attitude, rate, command)
            e2_differentiator = Levant(p['rate_differentiator_lipschitz'],
                                       p['rate_differentiator_boundary'], np.zeros(3),
                                       p['differentiator_linear_continuation'])
        x1, x2 = outer.sample(attitude, command)
        e2 = rate - (x1 if p['rate_error_from_filter'] else outer.omega_c)
        terminal = p['lambda21'] * e2 + p['lambda22'] * sig(e2, p['q2'] / p['p2'])
        s2 = e2_differentiator.period(e2) + terminal
        torque = np.cross(rate, J0 @ rate) + J0 @ (x2 - terminal) + u_n
        u_n = u_n - T * J0 @ ((p['k2'] + rho2)
                              * saturated_sign(s2, p['switching_boundary_s2']))
        rho2 = adapted(rho2, s2, p['delta2'], p['gamma2'])
        outer.integrate(np.zeros(3, dtype=bool))
        yield torque, dict(s1=outer.s1, s2=s2, rate_error=e2, theta=np.ones(3),
                           estimates=[outer.rho1, rho2, 0.0]), outer, x1


def truth_cabftsmc(p, samples):
    outer, rho3, beta = None, p['rho3_initial'], p['inv_theta_initial']
    for attitude, rate, command in samples:
        if outer is None:
            outer = AttitudeLoop(p, attitude, rate, command)
        x1, x2 = outer.sample(attitude, command)
        e2 = rate - (x1 if p['rate_error_from_filter'] else outer.omega_c)
        layer = np.abs(e2) if p['boundary_layer_per_axis'] else np.linalg.norm(e2)
        stabilising = (p['lambda21'] * e2 + p['lambda22'] * sig(e2, p['q2'] / p['p2'])
                       + (p['k3'] + rho3) * e2 / (layer + p['epsilon']))
        torque = np.cross(rate, J0 @ rate) + J0 @ x2 - beta * J0 @ stabilising
        theta = np.minimum(1.0, p['torque_limit_Nm'] / np.abs(torque))
        saturated = theta < 1.0
        frozen = saturated & p['conditional_integration']
        rho3 = adapted(rho3, e2, p['delta3'], p['gamma3'], np.any(frozen))
        # The bench: beta_hat rises while saturated, else leaks back to 1; the seed's
        # beta_hat (paper preset) rises whenever |e2| > delta4 and never leaks.
        if np.any(saturated) or not p['inv_theta_gated']:
            beta = adapted(beta, e2, p['delta4'], p['gamma4'])
        if not np.any(saturated) and p['inv_theta_leakage_per_s'] > 0.0:
            beta = 1.0 + (beta - 1.0) * math.exp(-p['inv_theta_leakage_per_s'] * T)
        outer.integrate(frozen)
        yield torque, dict(s1=outer.s1, s2=e2, rate_error=e2, theta=theta,
                           estimates=[outer.rho1, rho3, beta]), outer, x1


class Baseline:
    """BOSMC: omega_c = R^-1 (Omega_c' - c1 e1 - eta1 sign(e1)), the same two filters."""

    def __init__(self, p, rate, command):
        self.command_filter = Filter(p['command_filter_natural_frequency_radps'],
                                     p['command_filter_damping'], command)
        self.rate_filter = Filter(p['rate_filter_natural_frequency_radps'],
                                  p['rate_filter_damping'], rate)


def truth_bosmc(p, samples):
    loop = None
    for attitude, rate, command in samples:
        loop = loop or Baseline(p, rate, command)
        _, loop.command_rate = loop.command_filter.period(command)
        e1 = attitude - command
        loop.omega_c = np.linalg.solve(kinematics(attitude[0], attitude[1]),
                                       loop.command_rate - p['c1'] * e1 - p['eta1'] * np.sign(e1))
        x1, x2 = loop.rate_filter.period(loop.omega_c)
        e2 = rate - x1
        torque = np.cross(rate, J0 @ rate) + J0 @ (x2 - p['c2'] * e2 - p['eta2'] * np.sign(e2))
        yield torque, dict(s1=e1, s2=e2, rate_error=e2, theta=np.ones(3),
                           estimates=np.zeros(3)), loop, x1


TRUTH = {'abftsmc': truth_abftsmc, 'cabftsmc': truth_cabftsmc, 'bosmc': truth_bosmc}


TORQUE_FLOOR_NM = 1e-9 * TORQUE_LIMIT_NM


def close(actual, expected, what, floor=1e-10):
    """1e-9 relative, with an absolute floor for results that are small differences of
    large terms. The law's filter transition (a Taylor matrix exponential) is exact to
    ~2e-13 per period, and the period mean of x2 is a difference of x1 divided by T:
    Omega_c' of a still command comes out ~1e-11 rad/s, and J0 x2 (1e6 kg m^2) carries
    ~1e-5 N m. Floors: 1e-10 in rad, rad/s, rad/s^2; 1e-9 of the torque limit in N m."""
    np.testing.assert_allclose(actual, np.asarray(expected, dtype=float), rtol=1e-9, atol=floor,
                               err_msg=what)


def levant_floor(p) -> float:
    """ABFTSMC's s2 adds the e2 differentiator's output. With the seed's |e|^(1/2) kept
    inside the layer (no linear continuation) its slope is unbounded at e = 0, so the
    last-bit differences of an input computed in another order (omega_c: the law's scalar
    R^-1 against numpy's inverse here) come out ~1e-10 rad/s^2: 1e-9 there."""
    return 1e-10 if p['differentiator_linear_continuation'] else 1e-9


def check_against_truth(name, case, preset='bench'):
    """Step a fresh law (of ``preset``) through the case's samples, comparing every output
    with the truth; return the law's parameters and the truth of the last sample."""
    gains = {**law_class(name).preset_gains(preset), **OVERRIDES[name]}
    law = make_law(name, gains, J0, T)
    p = dict(law.params)
    assert all(p[key] == value for key, value in gains.items())
    if preset == 'paper':
        return check_steps(name, case, law, p)
    if name != 'bosmc':          # the switches the truth above assumes (the shipped ones)
        assert (p['conditional_integration'] == (name == 'cabftsmc')
                == p['rate_command_limit_enabled'])
    if name == 'cabftsmc':
        assert not p['inv_theta_bound_enabled'] and p['inv_theta_leakage_per_s'] > 0.0
    if name != 'bosmc':          # the truth divides by the boundary layers
        assert p['switching_boundary_s1'] > 0.0
        assert name == 'cabftsmc' or p['switching_boundary_s2'] > 0.0
    return check_steps(name, case, law, p)


def check_steps(name, case, law, p):
    samples = [(np.radians(attitude), np.array(rate), np.radians(command))
               for attitude, rate, command in SAMPLES[case]]
    for k, (truth, inputs) in enumerate(zip(TRUTH[name](p, samples), samples)):
        torque, expected, loop, x1 = truth
        output = law.step(*inputs)
        where = f'{name} {case} sample {k}'
        close(output.torque_Nm, torque, f'{where}: torque', floor=TORQUE_FLOOR_NM)
        diagnostics = output.diagnostics
        for key in ('s1', 's2', 'rate_error'):
            close(diagnostics[key], expected[key], f'{where}: {key}',
                  floor=levant_floor(p) if key == 's2' and name == 'abftsmc' else 1e-10)
        close(diagnostics['rate_command'], loop.omega_c, f'{where}: rate_command')
        close(diagnostics['filtered_rate_command'], x1, f'{where}: filtered_rate_command')
        close(diagnostics['command_rate'], loop.command_rate, f'{where}: command_rate')
        close(diagnostics['adaptive_estimates'], expected['estimates'],
              f'{where}: adaptive_estimates')
        close(diagnostics['saturation_degree'], expected['theta'], f'{where}: saturation_degree')
        if k == 0:
            # Start-up, reasoned out: the command filter starts at rest at the command.
            assert np.all(np.abs(diagnostics['command_rate']) < 1e-10)
    # The last sample is a non-trivial state: a moving command, errors of degrees
    # (non-trivial fractional powers), integrals omega_n, u_n of the first sample.
    assert np.all(np.abs(loop.command_rate) > 1e-3)
    assert np.all(np.abs(samples[-1][0] - samples[-1][2]) > np.radians(0.05))
    return p, expected


@pytest.mark.parametrize('case', sorted(SAMPLES))
@pytest.mark.parametrize('name', sorted(TRUTH))
def test_step_matches_the_written_equations(name, case):
    check_against_truth(name, case)


@pytest.mark.parametrize('name', ['abftsmc', 'cabftsmc'])
def test_the_cases_leave_the_dead_zones_and_saturate(name):
    """'tracking': every estimate grows (outside its dead zone, nothing frozen);
    'large_rate_error': CABFTSMC's command exceeds the limit and rho1, rho3 freeze;
    CABFTSMC's beta_hat leaks towards 1 while nothing saturates and rises while saturated."""
    p, expected = check_against_truth(name, 'tracking')
    inner = 'rho2_initial' if name == 'abftsmc' else 'rho3_initial'
    rho1, rho_inner, beta = expected['estimates']
    assert rho1 > p['rho1_initial'] + 1e-6 and rho_inner > p[inner] + 1e-6
    if name == 'cabftsmc':
        assert 1.0 < beta < p['inv_theta_initial'] and np.all(expected['theta'] == 1.0)
        p, expected = check_against_truth(name, 'large_rate_error')
        assert np.any(expected['theta'] < 1.0) and p['torque_limit_Nm'] == TORQUE_LIMIT_NM
        assert expected['estimates'][2] > p['inv_theta_initial']


@pytest.mark.parametrize('case', sorted(SAMPLES))
@pytest.mark.parametrize('name', ['abftsmc', 'cabftsmc'])
def test_the_paper_preset_matches_the_seed_equations(name, case):
    """Every addition off: sign switching in the integrals, the Levant differentiator with
    |e|^(1/2) inside its layer, beta_hat rising whenever |e2| > delta4 and never leaking."""
    p, expected = check_against_truth(name, case, preset='paper')
    assert p['switching_boundary_s1'] == 0.0 and not p['differentiator_linear_continuation']
    assert not p['rate_error_from_filter']          # e2 = omega - omega_c (seed eq. 11)
    if name == 'cabftsmc':
        assert not p['inv_theta_gated'] and p['inv_theta_leakage_per_s'] == 0.0
        assert not p['boundary_layer_per_axis']     # Remark 9's vector layer
        # beta_hat never comes back down without the leakage
        assert expected['estimates'][2] >= p['inv_theta_initial']
