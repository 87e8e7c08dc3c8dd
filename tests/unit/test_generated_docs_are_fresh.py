"""The committed generated documents were made by the code of this tree (issue 25).

A document whose runs HEAD would not fly the same way is stale. Each check flies one of
the document's runs again in the direct engine (the graph's digest, docs/design.md §11) and
compares the state digest the document stores; a law, plant or guidance change that moves
the digest fails here until the document is regenerated.
"""

from __future__ import annotations

import dataclasses
import json
import os

import pytest
from helpers import REPO_ROOT

from rlv_sil import engines
from rlv_sil import scenario as scenarios


def flown_digest(scenario, tmp_path) -> str:
    outcome = engines.fly_scenario(scenario, str(tmp_path / 'run'), engine=engines.DIRECT,
                                   report=False, record=False)
    assert outcome.failure is None, outcome.failure
    return outcome.summary['state_digest_sha256']


@pytest.mark.parametrize('key', ['case2', 'paper_case2'])
def test_the_reproduction_holds_the_case_2_digest_head_flies(tmp_path, key):
    with open(os.path.join(REPO_ROOT, 'docs', 'reproduction', 'results.json'),
              encoding='utf-8') as handle:
        case2 = json.load(handle)['runs'].get(key, {})
    request = case2.get('request', {})
    if not request:
        pytest.fail(f'docs/reproduction has no {key} run: run scripts/reproduce.sh',
                    pytrace=False)
    limit = request['law_torque_limit_Nm']
    scenario = scenarios.apply_overrides(
        scenarios.load_scenario(request['base']), duration_s=request['duration_s'],
        plant=request['plant'], controller_gains=request['controller_gains'],
        law_torque_limit='plant' if limit is None else limit,
        preset=request.get('preset', 'bench'))
    if flown_digest(scenario, tmp_path) != case2.get('state_digest_sha256'):
        pytest.fail('docs/reproduction is stale: run scripts/reproduce.sh', pytrace=False)


@pytest.mark.parametrize('name,spec_name,runs', [('envelope', 'envelope', None),
                                                 ('envelope-10k', 'envelope', 10000),
                                                 ('edge', 'edge', None)])
def test_a_committed_campaign_holds_the_digest_head_flies(tmp_path, name, spec_name, runs):
    import pyarrow.parquet as pq
    from rlv_experiments import campaign_spec
    spec = campaign_spec.load_spec(os.path.join(REPO_ROOT, 'campaigns', f'{spec_name}.yaml'), runs)
    rows = pq.read_table(os.path.join(REPO_ROOT, 'docs', 'campaigns', name, 'results.parquet'),
                         columns=['run', 'state_digest']).to_pylist()
    first = min(rows, key=lambda row: row['run'])
    if spec.sampling == 'random':
        # A random-sampled run's values depend on (spec, seed, index) alone: draw only the
        # runs up to the first (10,000 draws take half a minute).
        spec = dataclasses.replace(spec, runs=first['run'] + 1)
    scenario = campaign_spec.apply_values(spec.base, campaign_spec.sample(spec)[first['run']],
                                          f'{spec.name}-{first["run"]:04d}')
    if flown_digest(scenario, tmp_path) != first['state_digest']:
        pytest.fail(f'docs/campaigns/{name} is stale: run scripts/campaign.sh '
                    f'campaigns/{spec_name}.yaml --engine direct '
                    f'{"" if runs is None else f"--runs {runs} "}(docs/campaigns.md)',
                    pytrace=False)


def test_the_margins_document_holds_the_digest_head_flies(tmp_path):
    from rlv_experiments import margins as command
    from rlv_experiments.margins_document import CONDITIONS

    from rlv_analysis.margins import AXES
    path = os.path.join(REPO_ROOT, 'docs', 'margins.json')
    if not os.path.exists(path):
        pytest.fail('docs/margins.md has no JSON: run scripts/margins.sh --document',
                    pytrace=False)
    with open(path, encoding='utf-8') as handle:
        fresh = json.load(handle)['freshness']
    args = command.parser().parse_args(['--controller', fresh['controller'],
                                        *fresh['options']])
    assert fresh['options'] in [options for _, _, options in CONDITIONS]
    scenario = command.excitation_scenario(
        scenarios.load_scenario(args.scenario), command.window_of(args),
        AXES.index(fresh['axis']), fresh['amplitude_Nm'], controller=args.controller)
    if flown_digest(scenario, tmp_path) != fresh['state_digest_sha256']:
        pytest.fail('docs/margins.md is stale: run scripts/margins.sh --document',
                    pytrace=False)


@pytest.mark.parametrize('variant', ['indi', 'cabftsmc-terminal'])
def test_the_baselines_document_holds_the_digest_head_flies(tmp_path, variant):
    """docs/baselines: a baseline's and an ablation's Case 2 run (ideal) flown again."""
    from rlv_experiments import baselines
    path = os.path.join(REPO_ROOT, 'docs', 'baselines', 'results.json')
    if not os.path.isfile(path):
        pytest.fail('docs/baselines has no results: run scripts/baselines.sh', pytrace=False)
    with open(path, encoding='utf-8') as handle:
        rows = json.load(handle)['runs']
    row = next((row for row in rows if row['request']['variant'] == variant
                and row['request']['profile'] == 'case2'
                and row['request']['condition'] == 'ideal'), None)
    if row is None or flown_digest(baselines.request_scenario(row['request']), tmp_path) != \
            row['state_digest_sha256']:
        pytest.fail('docs/baselines.md is stale: run scripts/baselines.sh', pytrace=False)
