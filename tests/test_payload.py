"""Payloads (wbc/payload.py, `wbc identify --payload`, ``controller.payload_estimation``),
judged against MuJoCo: its F/T sensor's reading, its bodies' masses and centres of mass, its
mass matrix and gravity torques with the payload on."""

from __future__ import annotations

import subprocess
import sys

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from wbc import identify
from wbc.config import ConfigError, load_scenario
from wbc.metrics_force import PayloadTruth
from wbc.model import ModelError
from wbc.payload import IDENTIFIED, PayloadBody, PayloadError, PayloadEstimator, wrench_regressor
from wbc.resources import data_root

CIRCLE = data_root() / "scenarios" / "wam_circle.yaml"
MASS, OFFSET = 2.0, np.array([0.05, 0.0, 0.05])
#: 2 kg on the tool (beyond the wrist F/T sensor), 5 cm off its axis and 5 cm beyond the flange
PAYLOAD = [f"plant.payload={{body: wam_tool, mass: {MASS}, offset: {OFFSET.tolist()}}}"]


def _payload_inertia() -> pin.Inertia:
    """The plant's payload in ft_site's axes (the site is wam_tool's origin, same axes)."""
    return pin.Inertia(MASS, OFFSET, 1e-6 * np.eye(3))


def _wrist_motion(sc, duration: float = 1.0):
    moving = np.zeros(sc.model.nv, dtype=bool)
    moving[-3:] = True
    motion, _ = identify.excitation(sc.model, period=duration, harmonics=3, candidates=3,
                                    center=sc.q0, moving=moving)
    return motion


def test_plant_payload_sits_at_its_offset():
    """MuJoCo's centre of mass of the added body is at ``offset`` in its parent's frame (it
    was once at twice the offset: the spec copies ``pos`` into ``ipos``)."""
    sc = load_scenario(CIRCLE, settings=PAYLOAD)
    m, d = sc.plant.model, sc.plant.data
    mujoco.mj_forward(m, d)
    body = sc.plant.body_id("wbc_payload")
    tool = sc.plant.body_id("wam_tool")
    R = d.xmat[tool].reshape(3, 3)
    np.testing.assert_allclose(R.T @ (d.xipos[body] - d.xpos[tool]), OFFSET, atol=1e-12)
    assert m.body_mass[body] == MASS
    mass, com = PayloadTruth(sc.plant, sc.model, "ft_site").payload()
    assert mass == pytest.approx(MASS) and np.allclose(com, OFFSET, atol=1e-12)


def test_regressor_reproduces_the_ft_sensor():
    """Y(v_s, a_s − a_g) φ with the true tool + payload equals MuJoCo's force/torque sensor in
    motion, the reading at sample k paired with the state at k − 1 and the acceleration over
    the period (the forward difference): within 1 % of the reading's RMS on every axis."""
    sc = load_scenario(CIRCLE, settings=PAYLOAD)
    model = sc.model
    rec = identify.record(sc.plant, model, _wrist_motion(sc), 1.0, keep=("ft_force",
                                                                         "ft_torque"))
    phi = (model.inertia_beyond("ft_site") + _payload_inertia()).toDynamicParameters()
    data, fid = model.pin_model.createData(), model.frame_id("ft_site")
    residual, reading = [], []
    for k in range(1, len(rec.t)):
        y = np.concatenate([rec.readings[k]["ft_force"], rec.readings[k]["ft_torque"]])
        Y, _ = wrench_regressor(model.pin_model, data, fid, rec.q[k - 1], rec.v[k - 1],
                                rec.a[k - 1])
        residual.append(y - Y @ phi)
        reading.append(y)
    rms = lambda x: np.sqrt(np.mean(np.square(x), axis=0))  # noqa: E731
    assert np.all(rms(residual) <= 0.01 * rms(reading)), (rms(residual), rms(reading))


@pytest.mark.parametrize("source", ["ft", "joint_torques"])
def test_payload_identified_within_the_goals(source):
    """`wbc identify --payload`'s fit over a short wrist motion: mass within 2 % and centre of
    mass within 5 mm of MuJoCo's (the issue's goals), with an ATI Gamma's noise on the F/T
    sensor or 0.02 N·m on the joint torque sensors."""
    noise = ["plant.sensors={ft_force: {preset: ati_gamma_si_65_5_force}, ft_torque: "
             "{preset: ati_gamma_si_65_5_torque}}"] if source == "ft" else \
        ["plant.sensors={" + ", ".join(f"tau_wam_j{j}: {{noise: 0.02}}" for j in range(1, 8))
         + "}"]
    sc = load_scenario(CIRCLE, settings=PAYLOAD + noise)
    body, estimator = identify.identify_payload(sc.plant, sc.model, "ft_site",
                                                _wrist_motion(sc, 3.0), 3.0, source=source)
    assert estimator.samples > 2500
    assert abs(body.mass - MASS) <= 0.02 * MASS
    assert np.linalg.norm(body.com - OFFSET) <= 5e-3
    assert body.is_physical()


def test_identify_payload_command_and_its_file(tmp_path):
    """The command writes a file that ``controller.model_parameters`` loads as a payload
    (named `IDENTIFIED`); a frame that does not exist exits 2 with a message."""
    out = tmp_path / "payload.yaml"
    cmd = [sys.executable, "-m", "wbc.cli", "identify", str(CIRCLE), "--payload", "ft_site",
           "--duration", "2", "--candidates", "2", "--out", str(out)] + \
        [a for s in PAYLOAD for a in ("--set", s)]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "centre of mass" in done.stdout and out.is_file()
    sc = load_scenario(CIRCLE, settings=[f"controller.model_parameters={out}"])
    payloads = sc.controller.model._payloads
    assert [name for name, _ in payloads] == [IDENTIFIED]
    assert sc.controller.model.mass == pytest.approx(sc.model.mass + MASS, rel=1e-3)
    bad = subprocess.run(cmd[:6] + ["nope"], capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "--payload: found 'nope'" in bad.stderr
    assert "Traceback" not in bad.stderr


def test_set_payload_gives_mujocos_dynamics():
    """The controller's model carrying the plant's payload (`RobotModel.set_payload`) has the
    plant's M(q) and g(q) (MuJoCo's mj_fullM and qfrc_bias at v = 0) at random states, and so
    has the compiled kernel after `CompiledStep.inertia_changed`."""
    sc = load_scenario(CIRCLE, settings=PAYLOAD)
    model, plant = sc.controller.model, sc.plant
    joint = model.set_payload("ft_site", _payload_inertia())
    sc.controller.compiled.inertia_changed(joint)
    kernel = sc.controller.compiled.kernel
    rng = np.random.default_rng(3)
    m, d = plant.model, plant.data
    for _ in range(5):
        q = rng.uniform(np.maximum(model.q_min, -2), np.minimum(model.q_max, 2))
        d.qpos[:], d.qvel[:] = q, 0.0
        mujoco.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        model.update(q, np.zeros(model.nv))
        scale = np.abs(M).max()
        np.testing.assert_allclose(model.M, M, atol=1e-9 * scale)
        np.testing.assert_allclose(model.g, d.qfrc_bias, atol=1e-9 * np.abs(d.qfrc_bias).max())
        M_kernel, h_kernel, _ = kernel.model_terms(q, np.zeros(model.nv))
        np.testing.assert_allclose(M_kernel, M, atol=1e-9 * scale)
        np.testing.assert_allclose(h_kernel, d.qfrc_bias, atol=1e-9 * np.abs(d.qfrc_bias).max())
    # and it comes off again: the model's own inertia, the plant's no longer
    model.set_payload("ft_site", None)
    assert model.mass == pytest.approx(sc.model.mass)


def test_body_projection_keeps_physical_bodies():
    """`PayloadBody.from_parameters`: a point mass stays one; an inertia breaking the triangle
    inequality is projected onto one that meets it; no mass is no payload."""
    point = pin.Inertia(2.0, np.array([0.05, 0.0, 0.05]), np.zeros((3, 3))).toDynamicParameters()
    body = PayloadBody.from_parameters(point)
    assert body.mass == 2.0 and np.allclose(body.com, [0.05, 0.0, 0.05], atol=1e-15)
    assert np.allclose(body.inertia, 0.0, atol=1e-15) and body.is_physical()
    broken = pin.Inertia(1.0, np.zeros(3), np.diag([1.0, 1.0, 3.0])).toDynamicParameters()
    fixed = PayloadBody.from_parameters(broken)
    moments = np.sort(np.linalg.eigvalsh(fixed.inertia))
    assert fixed.is_physical() and moments[0] + moments[1] >= moments[2] - 1e-12
    assert not PayloadBody(1.0, np.zeros(3), np.diag([1.0, 1.0, 3.0])).is_physical()
    assert PayloadBody.from_parameters(np.r_[-1.0, np.zeros(9)]).mass == 0.0


def test_inertia_beyond_a_frame():
    sc = load_scenario(CIRCLE)
    tool = sc.model.inertia_beyond("ft_site")  # wam_tool: 0.05 kg, 5 cm beyond the flange
    assert tool.mass == pytest.approx(0.05) and np.allclose(tool.lever, [0, 0, 0.05])
    with pytest.raises(ModelError, match="joints move beyond it"):
        sc.model.inertia_beyond("wam_link4")
    carried = sc.model.copy(own_parameters=True)
    carried.set_payload("ft_site", _payload_inertia(), IDENTIFIED)
    assert carried.inertia_beyond("ft_site").mass == pytest.approx(0.05 + MASS)
    assert sc.model.inertia_beyond("ft_site").mass == pytest.approx(0.05)  # not shared


def test_a_non_finite_reading_is_left_out():
    sc = load_scenario(CIRCLE)
    est = PayloadEstimator(sc.model, "ft_site", dt=1e-3)
    q, v = sc.q0, np.zeros(sc.model.nv)
    good = {"ft_force": np.array([0.0, 0.0, 0.49]), "ft_torque": np.zeros(3)}
    for _ in range(200):
        est.step(q, v, good)
    est.step(q, v, {"ft_force": np.array([np.nan, 0.0, 0.0]), "ft_torque": np.zeros(3)})
    for _ in range(200):
        inertia = est.step(q, v, good)
    assert est.rejected == 1 and np.all(np.isfinite(inertia.toDynamicParameters()))
    assert np.all(np.isfinite(est.information)) and np.all(np.isfinite(est.moment))


@pytest.mark.parametrize(("setting", "message"), [
    ("{frame: nope}", "payload_estimation.frame: no frame 'nope'"),
    ("{frame: ft_site, source: camera}", "payload_estimation.source: expected one of ft, "
                                         "joint_torques, got 'camera'"),
    ("{frame: tool_tip}", "payload_estimation: source: ft needs a force and a torque sensor"),
    ("{frame: ft_site, memory_s: -1}", "payload_estimation.memory_s: found -1"),
    ("{frame: ft_site, gain: 3}", "payload_estimation.gain: unknown key"),
])
def test_payload_estimation_errors_name_the_key(setting, message):
    with pytest.raises(ConfigError, match=None) as err:
        load_scenario(CIRCLE, settings=[f"controller.payload_estimation={setting}"])
    assert message in str(err.value), str(err.value)


def test_payload_error_is_a_wbc_error():
    from wbc.errors import WbcError
    assert issubclass(PayloadError, WbcError)


def test_the_payload_metric_without_an_estimator_is_an_input_error():
    with pytest.raises(ConfigError) as err:
        load_scenario(CIRCLE, settings=["metrics=[{type: payload_estimation}]"])
    assert ("metrics[0].type: metric 'payload_estimation' needs a controller with an online "
            "payload estimate (controller.payload_estimation)") in str(err.value)
