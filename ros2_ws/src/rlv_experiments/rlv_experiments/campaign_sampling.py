"""Sampling a campaign spec's dispersions: every run's values, and their table columns.

Every dispersion maps uniforms u in [0, 1) through the inverse CDF of its distribution.
With ``sampling: random`` (default) the uniforms of one key in run i come from
``numpy.random.default_rng([seed, i, crc32(key)])``: a run's samples depend only on
(spec, seed, run index), and adding a dispersion does not move the others.
``sampling: latin_hypercube`` draws one Latin hypercube over every dimension of the spec
(scipy.stats.qmc, seeded), so there a run's samples also depend on the number of runs.
``sampling: sobol`` is Saltelli's design for Sobol indices (SALib, seeded): N (2 D + 2) runs
for D dimensions, analysed in the report (``rlv_analysis.campaign_sensitivity``). The spec
(``campaign_spec``, whose ``CampaignSpec`` and ``Dispersion`` these functions take) samples
once while it is checked. docs/campaigns.md, "The spec".
"""

from __future__ import annotations

import copy
import zlib
from typing import Any

import numpy as np

from rlv_common.params import ConfigurationError


def _inverse_cdf(dispersion, u: np.ndarray):
    """Map uniforms (one per dimension) to the parameter's value."""
    arguments = dispersion.arguments
    if dispersion.kind == 'choice':
        weights = arguments['weights'] or [1.0 / len(arguments['values'])] * len(
            arguments['values'])
        index = min(int(np.searchsorted(np.cumsum(weights), u[0], side='right')),
                    len(weights) - 1)
        return copy.deepcopy(arguments['values'][index])
    from scipy import stats
    if dispersion.kind == 'uniform':
        value = arguments['low'] + u * (arguments['high'] - arguments['low'])
    elif dispersion.kind == 'log_uniform':
        low, high = np.log(arguments['low']), np.log(arguments['high'])
        value = np.exp(low + u * (high - low))
    elif dispersion.kind == 'normal':
        value = arguments['mean'] + arguments['std'] * stats.norm.ppf(u)
    else:
        mean, std = arguments['mean'], arguments['std']
        value = stats.truncnorm.ppf(u, (arguments['low'] - mean) / std,
                                    (arguments['high'] - mean) / std, loc=mean, scale=std)
    value = np.broadcast_to(value, (dispersion.key.length or 1,))
    if dispersion.key.length is None:
        return float(value[0])
    return [float(v) for v in value]


def sample(spec) -> list[dict[str, Any]]:
    """Every run's sampled values, key path -> value; checked against each key's range."""
    dimensions = [d.dimensions for d in spec.dispersions]
    lhs = None
    if spec.sampling == 'latin_hypercube' and sum(dimensions):
        from scipy.stats import qmc
        lhs = qmc.LatinHypercube(d=sum(dimensions), seed=spec.seed).random(spec.runs)
    elif spec.sampling == 'sobol':
        lhs = sobol_design(sum(dimensions), spec.runs, spec.seed)
    samples = []
    for index in range(spec.runs):
        values, offset = {}, 0
        for dispersion, size in zip(spec.dispersions, dimensions):
            if lhs is not None:
                u = lhs[index, offset:offset + size]
            else:
                stream = [spec.seed, index, zlib.crc32(dispersion.path.encode())]
                u = np.random.default_rng(stream).random(size)
            offset += size
            value = _inverse_cdf(dispersion, u)
            try:
                values[dispersion.path] = dispersion.key.check(value)
            except ConfigurationError as error:
                raise ConfigurationError(f'dispersions.{dispersion.path}: run {index} drew a '
                                         f'value out of range ({error}); use truncated_normal '
                                         f'or narrower bounds') from None
            if isinstance(values[dispersion.path], np.ndarray):
                values[dispersion.path] = [float(v) for v in values[dispersion.path]]
        samples.append(values)
    return samples


def sobol_base_samples(dimensions: int, runs: int) -> int:
    """N of Saltelli's design, runs = N (2 D + 2), N a power of two; ConfigurationError
    naming the run counts that fit."""
    per_base = 2 * dimensions + 2
    base = runs // per_base
    if dimensions == 0 or runs % per_base or base < 1 or base & (base - 1):
        fits = ', '.join(str(per_base * 2 ** k) for k in range(2, 7))
        raise ConfigurationError(f'runs: sampling sobol with {dimensions} dispersed dimensions '
                                 f'needs N (2 D + 2) runs with N a power of two: {fits}, ...; '
                                 f'got {runs}')
    return base


def sobol_design(dimensions: int, runs: int, seed: int) -> np.ndarray:
    """Saltelli's design for Sobol indices (SALib, second order, scrambled, seeded) on the
    unit cube; each column goes through its dispersion's inverse CDF."""
    from SALib.sample import sobol
    problem = {'num_vars': dimensions, 'names': [f'x{i}' for i in range(dimensions)],
               'bounds': [[0.0, 1.0]] * dimensions}
    design = sobol.sample(problem, sobol_base_samples(dimensions, runs), calc_second_order=True,
                          scramble=True, seed=seed)
    # The inverse CDFs of unbounded distributions are infinite at 0 and 1.
    return np.clip(design, 1e-12, 1.0 - 1e-12)


def sample_columns(spec, values: dict) -> dict[str, Any]:
    """One run's samples as results-table columns (one per vector element)."""
    columns = {}
    for dispersion in spec.dispersions:
        value = values[dispersion.path]
        if dispersion.key.length is None:
            columns[dispersion.path] = value
        else:
            columns.update({f'{dispersion.path}[{i}]': v for i, v in enumerate(value)})
    return columns
