"""Campaign specs without a cluster: validation naming the key, sampling, the Wilson interval,
the edge figure, a worker task on the direct engine, the cluster options (tests/graph/
test_campaign.py flies campaigns on Dask clusters)."""

from __future__ import annotations

import os

import numpy as np
import pytest
from campaign_specs import SHORT, rows_of, write_spec
from rlv_experiments import campaign_spec
from rlv_experiments.campaign_sampling import sample

from rlv_common.params import ConfigurationError


@pytest.mark.parametrize('changes, key', [
    ({'dispersions': {'plant.inertia_scale': {'uniform': [0, 1]}}}, 'plant.inertia_scale'),
    ({'dispersions': {'plant.disturbance_model': {'uniform': [0, 1]}}},
     'plant.disturbance_model'),
    ({'dispersions': {'plant.initial_attitude_deg': {'uniform': [0, 120]}}},
     'plant.initial_attitude_deg'),
    ({'dispersions': {'plant.initial_attitude_deg': {'normal': {'mean': 80, 'std': 20}}}},
     'plant.initial_attitude_deg'),
    ({'dispersions': {'plant.initial_attitude_deg': {'uniform': [[0, 1], [1, 2]]}}},
     'plant.initial_attitude_deg'),
    ({'dispersions': {'plant.aero_lift_scale': {'gaussian': [0, 1]}}}, 'plant.aero_lift_scale'),
    ({'dispersions': {'controller_gains.no_such_gain': {'uniform': [0, 1]}}},
     'controller_gains.no_such_gain'),
    ({'runs': 0}, 'runs'),
    ({'criteria': {'settling_time_s': {}}}, 'criteria.settling_time_s'),
    ({'duration_s': -1}, 'duration_s'),
    # The default criterion judges after 8 s: a 4 s run cannot be judged by it.
    ({'duration_s': 4.0, 'criteria': None}, 'criteria.max_error_after_deg'),
    ({'criteria': {'max_error_after_deg': {'after_s': 2.0, 'limit': 1.0}}},
     'criteria.max_error_after_deg'),
    ({'dispersions': {'duration_s': {'uniform': [1.0, 3.0]}}}, 'criteria.max_error_after_deg'),
])
def test_bad_spec_names_the_key(tmp_path, changes, key):
    with pytest.raises(ConfigurationError) as error:
        campaign_spec.load_spec(write_spec(tmp_path, **changes))
    message = str(error.value)
    assert key in message and '\n' not in message


def test_sampling_depends_only_on_spec_seed_and_index(tmp_path):
    spec = campaign_spec.load_spec(write_spec(tmp_path))
    first = sample(spec)
    assert first == sample(campaign_spec.load_spec(write_spec(tmp_path)))
    assert sample(campaign_spec.load_spec(write_spec(tmp_path), runs=2)) == first[:2]
    assert sample(campaign_spec.load_spec(write_spec(tmp_path, seed=12))) != first
    more = dict(SHORT['dispersions'], **{'plant.disturbance_phase_deg': {'uniform': [0, 360]}})
    extended = sample(campaign_spec.load_spec(write_spec(tmp_path, dispersions=more)))
    assert [{k: v for k, v in run.items() if k in first[0]} for run in extended] == first
    limits = [run['plant.torque_limit_Nm'] for run in first]
    assert all(len(set(limit)) == 1 and 2.5e5 <= limit[0] <= 3.5e5 for limit in limits)


def test_latin_hypercube_fills_every_stratum(tmp_path):
    spec = campaign_spec.load_spec(write_spec(tmp_path, runs=10, sampling='latin_hypercube'))
    scales = [run['plant.inertia_error_scale'] for run in sample(spec)]
    strata = np.floor((np.array(scales) + 0.2) / 0.6 * 10).astype(int)
    assert sorted(strata) == list(range(10))


def test_choice_and_log_uniform(tmp_path):
    spec = campaign_spec.load_spec(write_spec(tmp_path, runs=20, dispersions={
        'controller': {'choice': ['cabftsmc', 'abftsmc']},
        'plant.disturbance_amplitude_Nm': {'log_uniform': [1e3, 1e5]}}))
    samples = sample(spec)
    assert {run['controller'] for run in samples} == {'cabftsmc', 'abftsmc'}
    assert all(1e3 <= run['plant.disturbance_amplitude_Nm'] <= 1e5 for run in samples)


def test_the_wilson_interval_is_scipys_and_holds_the_observed_rate():
    """Against scipy's binomtest (an independent implementation); the interval holds the
    observed rate even at 0 and 1, where rounding once left it outside (a campaign whose
    every run in a bin failed could not draw its pass-probability figure)."""
    from scipy.stats import binomtest

    from rlv_analysis.campaign_results import wilson_interval
    for total in range(1, 60):
        for passed in range(total + 1):
            low, high = wilson_interval(passed, total)
            truth = binomtest(passed, total).proportion_ci(0.95, method='wilson')
            assert low == pytest.approx(truth.low, abs=1e-12)
            assert high == pytest.approx(truth.high, abs=1e-12)
            assert 0.0 <= low <= passed / total <= high <= 1.0, (passed, total)
    assert wilson_interval(0, 0) == (0.0, 1.0)


def test_the_edge_figure_draws_bins_that_all_pass_or_all_fail(tmp_path):
    from rlv_analysis.campaign_sensitivity import _pass_probability_figure, binned_pass_probability
    from rlv_analysis.report_figures import pyplot
    x = np.arange(30.0)
    bins = binned_pass_probability(x, x < 12)    # 0 of 6 in a bin: rounded outside before
    assert [b['passed'] for b in bins][0] == bins[0]['runs'] and bins[-1]['passed'] == 0
    _pass_probability_figure(pyplot(), {'x': bins}, str(tmp_path / 'edge.png'))
    assert (tmp_path / 'edge.png').stat().st_size > 0


class InlineClient:
    """The two calls Campaign.run makes of a Dask client, run inline (no cluster)."""

    class Done:
        def __init__(self, value):
            self.value, self.status = value, 'finished'

        def done(self):
            return True

        def result(self):
            return self.value

    def __init__(self):
        self.keys = []

    def submit(self, function, task, key, pure):
        self.keys.append(key)
        return self.Done(function(task))

    def nthreads(self):
        return {'inline': 1}


def test_an_infrastructure_failure_runs_again_and_is_kept_apart(tmp_path, monkeypatch):
    from rlv_experiments import campaign_outputs, campaign_run
    calls = []

    def fake_run_task(task):
        index = int(os.path.basename(task['run_dir']))
        calls.append(index)
        if index == 1 and calls.count(1) == 1:       # the bench fails run 1 once
            return {'status': 'infrastructure', 'failure': 'recorder exited with exit code 1',
                    'worker': 'w'}
        if index == 2:                               # the bench always fails run 2
            return {'status': 'infrastructure', 'failure': 'start-up timed out', 'worker': 'w'}
        return {'status': 'aborted' if index == 3 else 'ok', 'passed': index == 0,
                'failure': 'plant state invalid' if index == 3 else None, 'worker': 'w'}
    monkeypatch.setattr(campaign_run, 'run_task', fake_run_task)
    spec = campaign_spec.load_spec(write_spec(tmp_path), None)
    out = str(tmp_path / 'out')
    runs = campaign_run.Campaign(spec, out, 'all', campaign_outputs.prepare(spec, out, False))
    client = InlineClient()
    assert runs.run(client, campaign_outputs.Progress(spec.runs, stream=open(os.devnull, 'w'))) \
        is False
    assert sorted(calls) == [0, 1, 1, 2, 2, 3]      # one more attempt each, no more
    assert len(set(client.keys)) == len(client.keys)
    rows = rows_of(out)
    assert [rows[i]['status'] for i in range(4)] == ['ok', 'ok', 'infrastructure', 'aborted']
    assert [rows[i]['attempts'] for i in range(4)] == [1, 2, 2, 1]
    assert runs.counts() == (3, 1, 2)               # run 2 has no result; run 3 is a failure


def test_run_task_keeps_a_bench_failure_out_of_the_results(tmp_path, monkeypatch):
    from rlv_experiments.campaign_run import Campaign
    from rlv_experiments.campaign_tasks import run_task

    from rlv_common.exit_codes import EXIT_FAILED
    from rlv_sil import engines, outcome

    def fake_fly_scenario(scenario, run_dir, **kwargs):
        return outcome.RunOutcome(EXIT_FAILED, 'recorder exited with exit code 1: '
                                  'messages lost', run_dir, 1.0, {'metrics': {}},
                                  outcome.FAILURE_INFRASTRUCTURE)
    monkeypatch.setattr(engines, 'fly_scenario', fake_fly_scenario)
    scenario_yaml = Campaign(
        campaign_spec.load_spec(write_spec(tmp_path), None), str(tmp_path / 'c'), 'all',
        {}).scenario_yaml(0)
    fields = run_task({'run_dir': str(tmp_path / 'run'), 'criteria': {},
                       'scenario_yaml': scenario_yaml,
                       'keep_recordings': 'all', 'stop_event': 'unused'})
    assert fields['status'] == 'infrastructure' and 'passed' not in fields
    assert fields['failure'].startswith('recorder exited')


def test_tcp_on_loopback_or_with_insecure_is_allowed():
    from argparse import Namespace

    from rlv_experiments.campaign_cluster import scheduler_problem
    base = dict(tls_ca=None, tls_cert=None, tls_key=None, insecure=False)
    for address in ('tcp://127.0.0.1:8786', '127.0.0.1:8786', 'tcp://localhost:1',
                    'tcp://[::1]:8786'):
        assert scheduler_problem(Namespace(scheduler=address, **base)) is None, address
    assert scheduler_problem(Namespace(scheduler='tcp://10.0.0.1:1',
                                       **{**base, 'insecure': True})) is None


def test_what_flew_is_read_back_and_a_lost_dispersion_is_named(tmp_path):
    """The nodes report the values they were built with; a sample that did not reach the
    run (here: the scenario given to the run lost it) is an infrastructure failure naming
    the key, and a row holds what flew."""
    from rlv_experiments.campaign_run import Campaign
    from rlv_experiments.campaign_tasks import run_task
    spec = campaign_spec.load_spec(write_spec(tmp_path, duration_s=1.6, criteria={
        'max_error_after_deg': {'after_s': 1.0, 'limit': 30.0}}), None)
    runs = Campaign(spec, str(tmp_path / 'c'), 'failed', {}, 'direct')
    task = {'run_dir': str(tmp_path / 'run'), 'criteria': spec.criteria,
            'scenario_yaml': runs.scenario_yaml(0), 'sample': runs.samples[0],
            'keep_recordings': 'failed', 'stop_event': 'unused', 'engine': 'direct'}
    fields = run_task(task)
    assert fields['status'] == 'ok', fields
    flown = fields['effective']
    assert flown['plant.inertia_error_scale'] == runs.samples[0]['plant.inertia_error_scale']
    assert flown['plant.torque_limit_Nm'] == [runs.samples[0]['plant.torque_limit_Nm'][0]] * 3
    lost = dict(task, run_dir=str(tmp_path / 'lost'),
                sample={**runs.samples[0], 'plant.inertia_error_scale': 0.123})
    fields = run_task(lost)
    assert fields['status'] == 'infrastructure'
    assert fields['failure'].startswith('dispersion plant.inertia_error_scale did not reach '
                                        'the run: sampled 0.123')
