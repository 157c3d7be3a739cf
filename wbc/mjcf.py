"""A robot's MJCF file read as a `RobotModel`: Pinocchio's dynamics, MuJoCo's metadata.

One MJCF file describes each robot. Pinocchio reads it as the controller's model
(`pinocchio.buildModelFromMJCF`); MuJoCo compiles the same file once, at load time, only to read
what Pinocchio does not keep (actuators and their torque limits, joint ranges as the plant enforces
them, declared sensors, keyframes, the custom numeric ``wbc_velocity_limits``). The two must agree
on the joints, name for name and in order, or loading fails.

MuJoCo is a file reader here, not the plant: this module sits beside the plant (`wbc.sim`), above
the controller's side, which never imports MuJoCo (docs/design.md §7). A robot described by a
URDF (`RobotModel.from_urdf`) or built in code needs no MuJoCo.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from wbc.model import Actuator, ModelError, RobotModel, Sensor


def load_robot_model(path: str | Path) -> RobotModel:
    """The `RobotModel` of an MJCF file: Pinocchio for dynamics, MuJoCo's compiled model for
    metadata.

    A scene file (one that ``<include>``s the robot next to a floor or a wall) is accepted
    too: both libraries read the same file.
    """
    path = Path(path)
    try:
        import mujoco  # metadata only; the per-step control path never touches MuJoCo
    except ImportError as exc:
        raise ModelError(
            f"{path}: reading an MJCF file's actuators, sensors and keyframes needs MuJoCo, "
            "which is not installed: `pip install 'wbc[sim]'` (or load the robot with "
            "RobotModel.from_urdf, or build it in code)") from exc
    if not path.is_file():
        raise ModelError(f"{path}: robot file not found")
    try:
        pin_model = pin.buildModelFromMJCF(str(path))
        mj_model = mujoco.MjModel.from_xml_path(str(path))
    except Exception as exc:  # both libraries raise bare exceptions with good messages
        raise ModelError(f"{path}: cannot load the MJCF file: {exc}") from exc
    return _from_mujoco_metadata(pin_model, mj_model, path)


def _from_mujoco_metadata(pin_model: pin.Model, mj_model, path: Path) -> RobotModel:
    import mujoco

    mj_joints = [mujoco.mj_id2name(mj_model, mujoco.mjtObj.mjOBJ_JOINT, j)
                 for j in range(mj_model.njnt)]
    pin_joints = list(pin_model.names)[1:]
    if mj_joints != pin_joints:
        raise ModelError(
            f"{path}: Pinocchio and MuJoCo disagree on the joints: Pinocchio has "
            f"{pin_joints}, MuJoCo has {mj_joints}"
        )
    if pin_model.nv != mj_model.nv or pin_model.nq != mj_model.nq:
        raise ModelError(
            f"{path}: Pinocchio has nq={pin_model.nq}, nv={pin_model.nv}; "
            f"MuJoCo has nq={mj_model.nq}, nv={mj_model.nv}"
        )
    actuators = []
    for a in range(mj_model.nu):
        name = mujoco.mj_id2name(mj_model, mujoco.mjtObj.mjOBJ_ACTUATOR, a)
        if int(mj_model.actuator_trntype[a]) != int(mujoco.mjtTrn.mjTRN_JOINT):
            raise ModelError(f"{path}: actuator {name!r} does not drive a joint")
        joint_id = int(mj_model.actuator_trnid[a, 0])
        gear = float(mj_model.actuator_gear[a, 0])
        lo, hi = -np.inf, np.inf
        if mj_model.actuator_ctrllimited[a]:
            lo, hi = sorted(gear * mj_model.actuator_ctrlrange[a])
        if mj_model.actuator_forcelimited[a]:
            flo, fhi = mj_model.actuator_forcerange[a]
            lo, hi = max(lo, flo), min(hi, fhi)
        actuators.append(Actuator(
            name=name, joint=mj_joints[joint_id],
            v_index=int(mj_model.jnt_dofadr[joint_id]), tau_min=float(lo), tau_max=float(hi),
        ))
    actuators.sort(key=lambda act: act.v_index)
    if len({a.v_index for a in actuators}) != len(actuators):
        raise ModelError(f"{path}: two actuators drive the same joint")

    q_min = np.full(pin_model.nq, -np.inf)
    q_max = np.full(pin_model.nq, np.inf)
    for j in range(mj_model.njnt):
        if mj_model.jnt_limited[j] and int(mj_model.jnt_type[j]) in (
            int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)
        ):
            adr = int(mj_model.jnt_qposadr[j])
            q_min[adr], q_max[adr] = mj_model.jnt_range[j]

    v_max = np.full(pin_model.nv, np.inf)
    numeric = _custom_numeric(mj_model, "wbc_velocity_limits")
    if numeric is not None:
        if numeric.size != len(actuators):
            raise ModelError(
                f"{path}: custom numeric 'wbc_velocity_limits' has {numeric.size} values, "
                f"expected one per actuator ({len(actuators)})"
            )
        v_max[[a.v_index for a in actuators]] = numeric

    sensors = []
    for s in range(mj_model.nsensor):
        site = None
        if int(mj_model.sensor_objtype[s]) == int(mujoco.mjtObj.mjOBJ_SITE):
            site = mujoco.mj_id2name(mj_model, mujoco.mjtObj.mjOBJ_SITE,
                                     int(mj_model.sensor_objid[s]))
        sensors.append(Sensor(
            name=mujoco.mj_id2name(mj_model, mujoco.mjtObj.mjOBJ_SENSOR, s),
            kind=mujoco.mjtSensor(int(mj_model.sensor_type[s])).name.removeprefix("mjSENS_")
            .lower(),
            dim=int(mj_model.sensor_dim[s]), site=site,
        ))
    keyframes = {
        mujoco.mj_id2name(mj_model, mujoco.mjtObj.mjOBJ_KEY, k): mj_model.key_qpos[k].copy()
        for k in range(mj_model.nkey)
    }
    return RobotModel(pin_model, actuators, sensors, q_min, q_max, v_max, source=path,
                      keyframes=keyframes)


def _custom_numeric(mj_model, name: str) -> np.ndarray | None:
    import mujoco

    nid = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_NUMERIC, name)
    if nid < 0:
        return None
    adr, size = int(mj_model.numeric_adr[nid]), int(mj_model.numeric_size[nid])
    return np.array(mj_model.numeric_data[adr:adr + size], dtype=float)
