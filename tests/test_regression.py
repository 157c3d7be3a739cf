"""Regression on every scenario in scenarios/ and every variant, through `wbc.cases.run_case`.

This is exactly what ``wbc check --quick`` runs: each scenario for its own
``regression: {duration: T}`` (or its full ``duration``), with its own thresholds. A new scenario
file is picked up automatically.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from wbc.cases import TIMING_METRICS, case_name, cases, run_case, scenario_files
from wbc.config import ConfigError


def _collect() -> list:
    out = []
    for path in scenario_files():
        try:
            found = cases([path])
        except ConfigError as exc:  # reported as a failing test, not a collection error
            out.append(pytest.param(path, None, str(exc), id=path.stem))
            continue
        out.extend(pytest.param(p, v, None, id=case_name(p, v)) for p, v in found)
    return out


@pytest.mark.slow
@pytest.mark.parametrize(("path", "variant", "error"), _collect())
def test_scenario_thresholds(path: Path, variant: str | None, error: str | None):
    assert error is None, error
    result = run_case(path, variant, quick=True).result
    failed = [f"{c.expectation.metric} = {c.value:.4g}, expected {c.expectation.describe()}"
              for c in result.checks if not c.passed]
    assert not failed, f"{case_name(path, variant)}: " + "; ".join(failed)


def test_every_scenario_has_thresholds():
    for path in scenario_files():
        text = path.read_text()
        assert "expect:" in text, f"{path} asserts nothing"


@pytest.mark.slow
def test_deterministic():
    """Same scenario and seed twice: bit-identical metrics and trajectories."""
    path = Path(__file__).parent / "config_errors" / "_support" / "scenario.yaml"
    a = run_case(path, duration=1.1, seed=7).result
    b = run_case(path, duration=1.1, seed=7).result
    strip = lambda m: {k: v for k, v in m.items() if k not in TIMING_METRICS}  # noqa: E731
    assert strip(a.metrics) == strip(b.metrics)
    for key in ("q", "tau"):
        np.testing.assert_array_equal(a.series[key], b.series[key])
