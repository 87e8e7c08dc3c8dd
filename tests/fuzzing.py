"""The fuzz tests' one budget (tests/unit/test_fuzz_*.py, docs/reliability.md).

Every format the bench reads is fuzzed with a fixed seed and a fixed number of cases: the
suite's short budget (>= 200 cases a format, the whole fuzz set well inside 2 minutes) or,
with ``pytest --fuzz-long``, the long one (>= 10,000 cases a format). Each case has its own
time limit (``CASE_DEADLINE_MS``): a hang is a failure, not a slow test.

    from fuzzing import fuzz_settings
    @fuzz_settings('guidance_csv')
    @given(...)
    def test_...(...): ...
"""

from __future__ import annotations

import functools

from hypothesis import HealthCheck, Phase, seed, settings

SHORT_CASES = 200
LONG_CASES = 10_000
CASE_DEADLINE_MS = 5_000
SEED = 20261221

_long_run = False


def configure(long_run: bool) -> None:
    """Called once per session from tests/conftest.py (``--fuzz-long``)."""
    global _long_run
    _long_run = bool(long_run)


def cases() -> int:
    return LONG_CASES if _long_run else SHORT_CASES


def fuzz_settings(format_name: str, short_cases: int = SHORT_CASES,
                  long_cases: int = LONG_CASES):
    """Decorator: a fixed seed, the budget of this session, a per-case deadline.

    ``format_name`` only labels the budget (the docs' table lists formats by it). The
    number of cases is read when the test runs, so ``--fuzz-long`` applies although the
    decorator runs at import."""
    def decorate(test):
        @functools.wraps(test)
        def run(*args, **kwargs):
            budget = long_cases if _long_run else short_cases
            configured = settings(
                max_examples=budget, deadline=CASE_DEADLINE_MS, derandomize=False,
                database=None, phases=(Phase.explicit, Phase.generate),
                suppress_health_check=(HealthCheck.too_slow,
                                       HealthCheck.function_scoped_fixture,
                                       HealthCheck.data_too_large,
                                       HealthCheck.filter_too_much))(seed(SEED)(test))
            return configured(*args, **kwargs)
        run.fuzz_format = format_name
        return run
    return decorate
