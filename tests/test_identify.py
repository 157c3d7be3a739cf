"""Dynamics identification (wbc/identify.py, `wbc identify`): judged against MuJoCo's own M(q)
and g(q) of the plant, and the friction the plant was given."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest

from wbc import identify
from wbc.config import ConfigError, load_scenario
from wbc.model import ModelError
from wbc.resources import data_root

ROOT = data_root()
TWO_LINK = ROOT / "scenarios" / "two_link_wall.yaml"
#: the horizontal two-link arm alone (no wall), links 20 % heavier than its model, with friction
FREE_ARM = ["scene=../robots/two_link/two_link.xml", "disturbances=[]", "plant.mass_scale=1.2",
            "plant.joint_friction=0.3", "plant.joint_damping=0.1"]
WAM_HOLD = ROOT / "scenarios" / "wam_force_estimation_hold.yaml"


def _consistent(pi: np.ndarray) -> bool:
    """A body's 10 parameters are physical: its pseudo-inertia is positive semidefinite (the
    arm's links are slender rods, whose smallest eigenvalue is ~0: 5e-5 in the model)."""
    eig = np.linalg.eigvalsh(pin.PseudoInertia.FromDynamicParameters(pi).toMatrix())
    return bool(pi[0] > 0 and eig[0] >= -1e-12 * eig[-1])


@pytest.fixture(scope="module")
def arm_fit():
    sc = load_scenario(TWO_LINK, settings=FREE_ARM)
    motion, cond = identify.excitation(sc.model, candidates=5)
    rec = identify.record(sc.plant, sc.model, motion, duration=10.0)
    return sc, motion, cond, rec, identify.fit(sc.model, rec)


def test_log_cholesky_start_is_the_nominal_body():
    rng = np.random.default_rng(4)
    for _ in range(20):  # physical bodies: a box (mass, sides) placed anywhere
        box = pin.Inertia.FromBox(rng.uniform(0.1, 5.0), *rng.uniform(0.01, 0.5, 3))
        inertia = pin.SE3.Random().act(box)
        z = identify._log_cholesky(inertia)
        back = pin.LogCholeskyParameters(z).toDynamicParameters()
        np.testing.assert_allclose(back, inertia.toDynamicParameters(), rtol=1e-10, atol=1e-12)


def test_excitation_stays_inside_the_ranges_and_speeds(wam):
    motion, cond = identify.excitation(wam, candidates=3, margin=0.15)
    assert np.isfinite(cond) and cond > 1
    for t in np.linspace(0.0, motion.period, 400):
        q, v, _ = motion.sample(t)
        assert np.all(q >= wam.q_min + 0.15 - 1e-9) and np.all(q <= wam.q_max - 0.15 + 1e-9)
        assert np.all(np.abs(v) <= 0.6 * 1.01 * wam.v_max)  # scaled on 200 samples
    # q̇ and q̈ are the derivatives of q (central differences)
    h, t = 1e-5, 1.234
    (qm, vm, _), (qp, vp, _), (_, v, a) = (motion.sample(t - h), motion.sample(t + h),
                                           motion.sample(t))
    np.testing.assert_allclose((qp - qm) / (2 * h), v, rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose((vp - vm) / (2 * h), a, rtol=1e-6, atol=1e-6)


def test_the_fit_finds_the_plants_inertia_and_friction(arm_fit):
    """Against MuJoCo: M(q) of the heavier plant within 1 % (the nominal model is 16.7 % off),
    every body physical, friction b = 0.1 N·m·s/rad and τ_c = 0.3 N·m within 5 %."""
    sc, _, _, _, result = arm_fit
    nominal = identify.compare_with_plant(sc.plant, sc.model)
    fitted = identify.compare_with_plant(sc.plant, identify.identified_model(sc.model, result))
    assert nominal["mass_matrix_rel_error_max"] > 0.15
    assert fitted["mass_matrix_rel_error_max"] < 0.01
    assert all(_consistent(pi) for pi in result.parameters)
    np.testing.assert_allclose(result.viscous, 0.1, rtol=0.05)
    np.testing.assert_allclose(result.coulomb, 0.3, rtol=0.05)


def test_the_wam_meets_the_goals_on_links_one_point_one():
    """Issue 18's goals on the WAM with links × 1.1: g(q) within 1 %, M(q) within 5 %."""
    sc = load_scenario(WAM_HOLD, settings=["plant.mass_scale=1.1", "disturbances=[]"])
    motion, _ = identify.excitation(sc.model, candidates=5)
    rec = identify.record(sc.plant, sc.model, motion, duration=10.0)
    result = identify.fit(sc.model, rec)
    c = identify.compare_with_plant(sc.plant, identify.identified_model(sc.model, result))
    assert c["gravity_rel_error_max"] < 0.01 and c["mass_matrix_rel_error_max"] < 0.05, c


def test_identify_command_writes_what_a_scenario_loads(tmp_path):
    out = tmp_path / "arm.yaml"
    proc = subprocess.run(
        [sys.executable, "-m", "wbc.cli", "identify", str(TWO_LINK), "--duration", "5",
         "--candidates", "3", "--out", str(out), *(f"--set={s}" for s in FREE_ARM)],
        capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "identified model" in proc.stdout and "condition number" in proc.stdout
    sc = load_scenario(TWO_LINK, settings=[*FREE_ARM, f"controller.model_parameters={out}"])
    model = sc.controller.model
    assert model is not sc.model  # the plant's and the metrics' model keep the nominal bodies
    assert sc.model.pin_model.inertias[2].mass == pytest.approx(1.0)
    assert model.pin_model.inertias[2].mass != pytest.approx(1.0)
    c = identify.compare_with_plant(sc.plant, model)
    assert c["mass_matrix_rel_error_max"] < 0.01


def test_bad_bodies_are_refused(wam, tmp_path):
    with pytest.raises(ModelError, match="no joint 'wam_j9'"):
        wam.with_parameters({"wam_j9": (1.0, np.zeros(3), np.eye(3))})
    with pytest.raises(ModelError, match="triangle inequalities"):
        wam.with_parameters({"wam_j2": (1.0, np.zeros(3), np.diag([1.0, 1.0, 3.0]))})
    params = tmp_path / "bad.yaml"
    params.write_text("bodies:\n  j2: {mass: 1.0, com: [0, 0, 0],\n"
                      "       inertia: [1, 0, 1, 0, 0, 3]}\n")
    with pytest.raises(ConfigError) as info:
        load_scenario(TWO_LINK, settings=[f"controller.model_parameters={params}"])
    assert f"{params}:2: bodies.j2: joint 'j2'" in str(info.value), str(info.value)
    params.write_text("bodies:\n  j2: {mass: 1.0, com: [0, 0, 0], inertia: [1, 0, 1]}\n")
    with pytest.raises(ConfigError, match=r"bodies\.j2\.inertia: found"):
        load_scenario(TWO_LINK, settings=[f"controller.model_parameters={params}"])


def test_identify_refuses_a_floating_base_by_name():
    path = ROOT / "scenarios" / "biped_stand.yaml"
    proc = subprocess.run([sys.executable, "-m", "wbc.cli", "identify", str(path)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert f"{path}: robot: wbc identify needs a fixed-base robot" in proc.stderr, proc.stderr
