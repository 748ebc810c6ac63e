"""The fuzzer under ``make test``: every kept failing input replayed, and a quick
profile of every target (fixed seed, a few dozen inputs each, well under a
minute in all).  ``make fuzz`` (``tests/fuzz/run.py``) runs >= 10^4 inputs."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, Phase, given, settings

import harness
import targets

#: Inputs per target in the quick profile.
QUICK = {"dem": 60, "map": 60, "scenario": 60, "realizations": 30, "geojson": 30, "within": 30, "bbox": 40, "dem-response": 40}


def _all_targets():
    t = dict(targets.LIBRARY_TARGETS)
    try:
        import cli_targets
    except ImportError:
        return t, dict(QUICK)
    t.update(cli_targets.CLI_TARGETS)
    return t, {**QUICK, **cli_targets.QUICK}


TARGETS, COUNTS = _all_targets()
CASES = [(t, d, m) for t in TARGETS for d, m in harness.regression_cases(t)]


@pytest.fixture(autouse=True)
def assert_mode():
    harness.RECORDER.mode, harness.RECORDER.save = "assert", False
    targets.CRASH_EVERY["value"] = 10
    yield


@pytest.fixture(scope="module", autouse=True)
def stop_worker():
    yield
    harness.WORKER.close()


@pytest.mark.parametrize("target, case_dir, meta", CASES, ids=[f"{t}-{d.name}" for t, d, _ in CASES])
def test_kept_input(target, case_dir, meta):
    targets.CRASH_EVERY["value"] = 1
    targets.replay(target, case_dir, meta)


@pytest.mark.parametrize("target", sorted(TARGETS))
def test_quick_profile(target):
    strategy, check = TARGETS[target]

    @settings(max_examples=COUNTS.get(target, 20), database=None, deadline=None, derandomize=True,
              phases=[Phase.generate], suppress_health_check=list(HealthCheck))
    @given(strategy())
    def prop(args):
        check(*args)

    prop()
