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


def test_centre_of_pressure_closed_form():
    from wbc.metrics_contact import centre_of_pressure

    fn = np.array([[10.0, 30.0, 5.0], [0.0, 0.0, 0.0], [8.0, 0.0, 0.0]])
    x = np.array([[0.0, 0.2, 9.0], [0.0, 0.2, 9.0], [-0.1, 0.2, 9.0]])
    touch = np.array([[1, 1, 0], [0, 0, 0], [1, 0, 0]], dtype=bool)  # site 3 not in touch
    cop, low, high = centre_of_pressure(fn, x, touch)
    np.testing.assert_allclose(cop[[0, 2]], [0.15, -0.1])
    np.testing.assert_allclose(low[[0, 2]], [0.0, -0.1])
    np.testing.assert_allclose(high[[0, 2]], [0.2, -0.1])
    assert np.isnan(cop[1]) and np.isnan(low[1]) and np.isnan(high[1])


def test_balance_panel_series_are_the_plants(tmp_path):
    """A push on the biped: the recorded CoM velocity (MuJoCo's subtree velocity) is the
    derivative of the recorded CoM (finite differences, independent of it), the capture point
    drawn leaves the CoM during the push, and the plot is written with its balance panel."""
    from wbc.tasks.capture_point import GRAVITY

    scenario = load_scenario(ROOT / "scenarios/biped_capture_point.yaml", duration=0.9,
                             settings=["expect=!replace {solver.failures: {max: 0}}"])
    result = run(scenario)
    s = result.series
    t, c, cdot = s["t"], s["contacts.com"], s["contacts.com_velocity"]
    fd = (c[2:] - c[:-2]) / (t[2:] - t[:-2])[:, None]
    scale = np.max(np.abs(cdot[1:-1, 0]))
    assert scale > 0.05  # the push moved the CoM
    assert np.max(np.abs(fd[:, 0] - cdot[1:-1, 0])) < 0.02 * scale
    omega = np.sqrt(GRAVITY / 0.95)  # the CoM's height, 0.947 m
    during = (t > 0.5) & (t < 0.6)
    assert np.max(np.abs(cdot[during, 0])) / omega > 0.01  # ξ − c: more than 1 cm
    path = tmp_path / "push.png"
    plot_result(scenario, result, path)
    assert path.stat().st_size > 10_000
