"""``--plot``: the force error it draws is the one the metric measures; every threshold drawn."""

from __future__ import annotations

import numpy as np

from wbc.config import load_scenario
from wbc.plot import _force_errors, _running_rms, plot_result
from wbc.resources import data_root
from wbc.scenario import run

ROOT = data_root()  # the shipped files (package data)


def test_plotted_force_error_is_the_metrics(tmp_path):
    """wam_wall_push (contact_force on the task's force axes, until_s): the RMS of the plotted
    curve over the judged samples, and the running RMS at the end, equal the metric."""
    scenario = load_scenario(ROOT / "scenarios/wam_wall_push.yaml", duration=1.0,
                             settings=["expect=!replace {push.force_rms_error_N: {max: 100.0}, "
                                       "tool.position_rms_mm: {max: 100.0}, "
                                       "solver.failures: {max: 0}}",
                                       "metrics=[{type: contact_force, geom: wam_tool_sphere, "
                                       "task: push, until_s: 0.8}]"])
    result = run(scenario)
    error = _force_errors(result.series, scenario)["push"]
    t = result.series["t"]
    judged = t <= 0.8 + 1e-12
    assert np.all(np.isnan(error[~judged]))
    expected = result.metrics["push.force_rms_error_N"]
    assert np.isclose(np.sqrt(np.mean(error[judged] ** 2)), expected, rtol=1e-12)
    running = _running_rms(t, error, 0.0)
    assert np.isclose(running[judged][-1], expected, rtol=1e-12)
    path = tmp_path / "plot.png"
    plot_result(scenario, result, path)
    assert path.stat().st_size > 10_000


def test_running_rms_closed_form():
    t = np.arange(5) * 0.1
    e = np.array([9.0, 3.0, 4.0, 0.0, 5.0])
    r = _running_rms(t, e, 0.1)
    assert np.isnan(r[0])
    np.testing.assert_allclose(r[1:], [3.0, np.sqrt(12.5), np.sqrt(25 / 3), np.sqrt(12.5)])
