"""The plant's sensor models (wbc/sensor_model.py) against closed forms, in the plant and from
YAML: the controller reads them, the metrics read MuJoCo's true value."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wbc.config import ConfigError, load_scenario
from wbc.mjcf import load_robot_model
from wbc.resources import data_root
from wbc.sensor_model import PRESETS, SensorChannel, SensorModel, SensorModelError, from_preset
from wbc.sim import Plant, PlantError

ROOT = data_root()
WALL = ROOT / "scenarios" / "wam_wall_push.yaml"


def _channel(model: SensorModel, size: int = 3, seed: int = 0) -> SensorChannel:
    return SensorChannel(model, size, np.random.default_rng(seed))


def test_noise_has_the_standard_deviation_per_component():
    sigma = np.array([0.1, 0.2, 0.4])
    channel = _channel(SensorModel(noise=tuple(sigma)))
    true = np.array([1.0, -2.0, 3.0])
    readings = np.array([channel.read(1e-3 * k, true) for k in range(20000)])
    # 20000 samples: the sample std is within 3 % of σ (≈ 6 standard errors), the mean within
    # 5 σ/√n of the true value
    np.testing.assert_allclose(readings.std(axis=0), sigma, rtol=0.03)
    assert np.all(np.abs(readings.mean(axis=0) - true) < 5 * sigma / math.sqrt(20000))


def test_bias_and_drift_add_b_plus_r_t():
    channel = _channel(SensorModel(bias=(0.5, -1.0, 0.0), drift=0.02))
    true = np.array([10.0, 0.0, -3.0])
    for t in (0.0, 0.37, 12.5):
        np.testing.assert_allclose(channel.read(t, true),
                                   true + [0.5, -1.0, 0.0] + 0.02 * t, rtol=0, atol=1e-12)


def test_bandwidth_is_a_first_order_low_pass():
    """A unit step after the first reading: z_k = 1 − exp(−2π f_c k Δt), the response of the
    continuous first-order filter to the step held between readings."""
    f_c, dt = 50.0, 1e-3
    channel = _channel(SensorModel(bandwidth_hz=f_c), size=1)
    assert channel.read(0.0, np.zeros(1))[0] == 0.0
    for k in range(1, 60):
        got = channel.read(k * dt, np.ones(1))[0]
        assert got == pytest.approx(1.0 - math.exp(-2.0 * math.pi * f_c * k * dt), abs=1e-12)
    # irregular readings: the same law with each interval's own Δt
    channel = _channel(SensorModel(bandwidth_hz=f_c), size=1)
    channel.read(0.0, np.zeros(1))
    assert channel.read(0.004, np.ones(1))[0] == pytest.approx(
        1.0 - math.exp(-2.0 * math.pi * f_c * 0.004), abs=1e-12)


def test_delay_returns_the_reading_d_steps_earlier():
    channel = _channel(SensorModel(delay_steps=2), size=1)
    out = [channel.read(1e-3 * k, np.array([float(k)]))[0] for k in range(6)]
    assert out == [0.0, 0.0, 0.0, 1.0, 2.0, 3.0]  # the first held until two have been made


def test_presets_and_bad_models_are_refused_by_name():
    model = from_preset("ati_gamma_si_65_5_force", delay_steps=1)
    assert model.noise == PRESETS["ati_gamma_si_65_5_force"].noise and model.delay_steps == 1
    with pytest.raises(SensorModelError, match="preset: unknown 'ati_nano'; known: ati_gamma"):
        from_preset("ati_nano")
    for bad, message in ((dict(noise=-0.1), "noise: standard deviations >= 0"),
                         (dict(bandwidth_hz=0.0), "bandwidth_hz: a frequency > 0"),
                         (dict(delay_steps=-1), "delay_steps: an integer >= 0"),
                         (dict(bias=math.nan), "bias: finite values")):
        with pytest.raises(SensorModelError, match=message):
            SensorModel(**bad)
    with pytest.raises(SensorModelError, match="noise: 1 or 3 values"):
        _channel(SensorModel(noise=(0.1, 0.2)))


def test_the_plant_reports_the_model_and_keeps_the_truth():
    """The controller's reading is the sensor model's; `Plant.sensor` (the metrics') is MuJoCo's.
    Adding a sensor model leaves the encoder noise stream as it was."""
    robot = load_robot_model(ROOT / "robots" / "wam" / "wam.xml")
    scene = ROOT / "robots" / "wam" / "scene_wall.xml"
    plain = Plant(scene, robot, seed=3)
    plant = Plant(scene, robot, seed=3, sensors={"ft_force": SensorModel(bias=(1.0, 2.0, 3.0))})
    for p in (plain, plant):
        p.reset(robot.keyframe("ready"))
    reading = plant.sensor_readings(["ft_force", "ft_torque"], 0.0)
    np.testing.assert_allclose(reading["ft_force"] - plant.sensor("ft_force"), [1.0, 2.0, 3.0],
                               rtol=0, atol=1e-12)
    np.testing.assert_array_equal(reading["ft_torque"], plant.sensor("ft_torque"))
    with pytest.raises(PlantError, match=r"sensors\.ft_force\.noise: 1 or 3 values"):
        Plant(scene, robot, sensors={"ft_force": SensorModel(noise=(0.1, 0.1))})
    with pytest.raises(PlantError, match="the plant has no sensor 'ft_forse'"):
        Plant(scene, robot, sensors={"ft_forse": SensorModel()})


def test_yaml_sensor_models_and_their_mistakes(tmp_path):
    text = WALL.read_text()
    for rel in ("robots/", "tasks/"):
        text = text.replace(f": {rel}", f": {ROOT}/{rel}")
    path = tmp_path / "wall.yaml"
    path.write_text(text)
    sc = load_scenario(path, "ft_sensor_ati_gamma")
    assert sc.plant.sensor_models["ft_force"].delay_steps == 1
    assert sc.plant.sensor_models["ft_torque"].noise == pytest.approx(1 / 1333)
    for setting, where, message in (
            ("plant.sensors.ft_forse.noise=0.1", "plant.sensors.ft_forse",
             "the plant has no sensor 'ft_forse'"),
            ("plant.sensors.ft_force.noise=[0.1, 0.1]", "plant.sensors.ft_force.noise",
             "1 or 3 values"),
            ("plant.sensors.ft_force.preset=ati_nano", "plant.sensors.ft_force.preset",
             "unknown 'ati_nano'; known: ati_gamma_si_65_5_force"),
            ("plant.sensors.ft_force.bandwidth_hz=0", "plant.sensors.ft_force.bandwidth_hz",
             "> 0"),
            ("plant.sensors.ft_force.gain=2", "plant.sensors.ft_force.gain",
             "unknown key; allowed here: bandwidth_hz, bias, delay_steps, drift, noise, preset")):
        with pytest.raises(ConfigError) as info:
            load_scenario(path, settings=[setting])
        assert f"{where}: " in str(info.value) and message in str(info.value), str(info.value)


def test_the_estimation_metric_reads_the_sensors_as_the_robot_does():
    """wrench_estimation runs its estimators on what the plant reported: a bias b on one joint
    torque sensor (the controller does not read them here, so the motion is the same) moves the
    static estimate by exactly −(J Jᵀ + λ² I)⁻¹ J (b e_j), J at the (noise-free) measured q."""
    from wbc.cases import run_case

    path = ROOT / "scenarios" / "wam_force_estimation_hold.yaml"
    plain = run_case(path, duration=0.6).result
    biased = run_case(path, duration=0.6,
                      settings=["plant.sensors={tau_wam_j2: {bias: 0.5}}"]).result
    np.testing.assert_array_equal(plain.series["q"], biased.series["q"])
    robot = load_robot_model(ROOT / "robots" / "wam" / "wam.xml")
    k = 400
    robot.update(plain.series["q"][k], plain.series["v"][k])
    J = robot.frame_jacobian("tool_tip")
    tau_bias = np.zeros(robot.nv)
    tau_bias[robot.actuated[robot.actuated_names().index("wam_j2")]] = 0.5
    expected = -np.linalg.solve(J @ J.T + 1e-6 * np.eye(6), J @ tau_bias)
    np.testing.assert_allclose(biased.series["est.static"][k] - plain.series["est.static"][k],
                               expected, rtol=1e-6, atol=1e-9)
