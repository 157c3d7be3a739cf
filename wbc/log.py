"""Rerun recording of a scenario run (``wbc run --rrd run.rrd``), headless: no viewer started.

What is logged (open with ``rerun run.rrd``), timeline ``sim_time`` [s]:

- ``world/bodies/<body>``: the pose of every MuJoCo body (Transform3D, world frame) at the
  logging rate; under it, every geom of the body, once (static), as its primitive
  (Boxes3D, Ellipsoids3D, Capsules3D, Cylinders3D, Mesh3D; planes as thin boxes) at its pose in
  the body frame. Poses are MuJoCo's ``xpos``/``xquat`` as of the last plant step (the state
  the controller saw, to within one plant timestep).
- ``world/tasks/<task>/target`` and ``…/actual``: desired and actual frame (or CoM) position,
  with axes for tasks that control orientation; ``…/path``: the reference sampled over the run.
- ``world/contacts``: contact forces, world frame, at the contact points (MuJoCo
  ``mj_contactForce`` rotated out of the contact frame; the force the world exerts on the
  robot), drawn at ``CONTACT_SCALE`` m/N.
- ``world/disturbances``: applied disturbance forces at the body's CoM, ``DISTURBANCE_SCALE`` m/N.
- ``plots/error/<task>/<component>``: tracking errors [mm, deg, rad], every control step;
  ``plots/torque/<joint>/{tau,max,min}``: commanded torques against their limits [N·m];
  ``plots/controller/step_us``: controller time per step [µs]; ``plots/solver/ok``.

Logging reads the plant and controller only, and never steps or forwards MuJoCo, so a run
with ``--rrd`` gives the same metrics as one without (tests/test_cli.py checks it). The hook
only copies arrays at the logging rate; everything is sent to rerun in columns at the end.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from wbc.scenario import ERROR_UNITS, RunResult, Scenario

CONTACT_SCALE = 1e-3  # m per N
DISTURBANCE_SCALE = 1e-2  # m per N


def _xyzw(wxyz: np.ndarray) -> np.ndarray:
    return np.asarray(wxyz)[..., [1, 2, 3, 0]]


class RerunLogger:
    """A `scenario.run` ``on_step`` hook that keeps frames at ``rate_hz``; `finish` saves."""

    def __init__(self, scenario: Scenario, rate_hz: float = 50.0) -> None:
        self.scenario = scenario
        self.period = 1.0 / rate_hz
        self.frames = 0
        self.wall_s = 0.0
        self.times: list[float] = []
        self.body_pos: list[np.ndarray] = []
        self.body_quat: list[np.ndarray] = []
        self.contacts: list[tuple[np.ndarray, np.ndarray]] = []
        self.disturbances: list[tuple[np.ndarray, np.ndarray]] = []
        self.targets: dict[str, list[tuple[np.ndarray, np.ndarray | None]]] = {}
        self.actuals: dict[str, list[tuple[np.ndarray, np.ndarray | None]]] = {}
        self._f6 = np.zeros(6)

    # ------------------------------------------------------------------ during the run
    def on_step(self, t: float, plant: Any, controller: Any, out: Any) -> None:
        if t + 1e-9 < self.frames * self.period:
            return
        w0 = time.perf_counter()
        self.frames += 1
        m, d = plant.model, plant.data
        self.times.append(t)
        self.body_pos.append(d.xpos.copy())
        self.body_quat.append(d.xquat.copy())
        origins, forces = [], []
        for i in range(d.ncon):
            c = d.contact[i]
            mujoco.mj_contactForce(m, d, i, self._f6)
            # the contact frame's rows are its axes in world coordinates; f acts on geom2
            f = c.frame.reshape(3, 3).T @ self._f6[:3]
            origins.append(c.pos.copy())
            # drawn as the force on the robot: flip when the robot is geom1
            forces.append(-f if m.geom_bodyid[c.geom2] == 0 else f)
        self.contacts.append((np.array(origins).reshape(-1, 3), np.array(forces).reshape(-1, 3)))
        d_orig, d_vec = [], []
        for dist in plant.disturbances:
            if dist.active(t):
                d_orig.append(d.xipos[plant.body_id(dist.body)].copy())
                d_vec.append(np.array(dist.force, float))
        self.disturbances.append((np.array(d_orig).reshape(-1, 3), np.array(d_vec).reshape(-1, 3)))
        model = controller.model  # at the measured state of this step
        for task in controller.tasks:
            target = self._target(task, model, t)
            if target is None:
                continue
            self.targets.setdefault(task.name, []).append(target[0])
            self.actuals.setdefault(task.name, []).append(target[1])
        self.wall_s += time.perf_counter() - w0

    @staticmethod
    def _target(task: Any, model: Any, t: float):
        """((p_d, R_d|None), (p, R|None)) of a frame or CoM task, else None."""
        ref = getattr(task, "reference", None)
        frame = getattr(task, "frame", None)
        if isinstance(frame, str) and ref is not None and hasattr(task, "reference_pose"):
            p = model.frame_position(frame).copy()
            R = model.frame_rotation(frame).copy()
            p_d, R_d = task.reference_pose(t)  # in world coordinates, whatever the task's
            return (p if p_d is None else p_d, R_d), (p, R if R_d is not None else None)
        if getattr(task, "type_name", "") == "com" and ref is not None:
            return (ref.sample(t).value.copy(), None), (model.com.copy(), None)
        return None

    # ------------------------------------------------------------------ at the end
    def finish(self, result: RunResult, path: Path) -> None:
        import rerun as rr

        w0 = time.perf_counter()
        path.parent.mkdir(parents=True, exist_ok=True)
        rec = rr.RecordingStream("wbc", recording_id=f"{result.scenario}")
        rec.save(str(path))
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        rec.log("description", rr.TextDocument(
            f"# {result.scenario}\n\n{self.scenario.description}\n\n"
            f"formulation {result.formulation}, solver {result.solver}, seed {result.seed}, "
            f"{result.duration:g} s, passed: {result.passed}", media_type="text/markdown"),
            static=True)
        self._log_geometry(rec, rr)
        self._log_tasks(rec, rr)
        self._log_arrows(rec, rr)
        self._log_series(rec, rr, result)
        rec.flush()
        rec.disconnect()
        self.wall_s += time.perf_counter() - w0

    def _log_geometry(self, rec, rr) -> None:
        m = self.scenario.plant.model
        times = rr.TimeColumn("sim_time", duration=np.array(self.times))
        pos = np.array(self.body_pos)
        quat = _xyzw(np.array(self.body_quat))
        bodies = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) or f"body{b}"
                  for b in range(m.nbody)]
        for b in range(1, m.nbody):
            if self.times:
                rec.send_columns(f"world/bodies/{bodies[b]}", indexes=[times],
                                 columns=rr.Transform3D.columns(translation=pos[:, b],
                                                                quaternion=quat[:, b]))
        for g in range(m.ngeom):
            b = int(m.geom_bodyid[g])
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}"
            entity = f"world/bodies/{bodies[b]}/{name}"
            rec.log(entity, rr.Transform3D(translation=m.geom_pos[g],
                                           quaternion=_xyzw(m.geom_quat[g])), static=True)
            shape = self._shape(m, g, rr)
            if shape is not None:
                rec.log(entity, shape, static=True)

    @staticmethod
    def _shape(m, g: int, rr):
        kind, size = int(m.geom_type[g]), m.geom_size[g]
        color = (np.clip(m.geom_rgba[g], 0, 1) * 255).astype(np.uint8)
        G = mujoco.mjtGeom
        if kind == G.mjGEOM_PLANE:
            hx = size[0] if size[0] > 0 else 2.0
            hy = size[1] if size[1] > 0 else 2.0
            return rr.Boxes3D(half_sizes=[[hx, hy, 5e-4]], centers=[[0, 0, -5e-4]],
                              colors=[color], fill_mode="solid")
        if kind == G.mjGEOM_BOX:
            return rr.Boxes3D(half_sizes=[size], colors=[color], fill_mode="solid")
        if kind == G.mjGEOM_SPHERE:
            return rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], colors=[color], fill_mode="solid")
        if kind == G.mjGEOM_ELLIPSOID:
            return rr.Ellipsoids3D(half_sizes=[size], colors=[color], fill_mode="solid")
        if kind == G.mjGEOM_CAPSULE:
            return rr.Capsules3D(lengths=[2 * size[1]], radii=[size[0]],
                                 translations=[[0, 0, -size[1]]], colors=[color])
        if kind == G.mjGEOM_CYLINDER:
            return rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], colors=[color],
                                  fill_mode="solid")
        if kind == G.mjGEOM_MESH:
            mid = int(m.geom_dataid[g])
            va, vn = m.mesh_vertadr[mid], m.mesh_vertnum[mid]
            fa, fn = m.mesh_faceadr[mid], m.mesh_facenum[mid]
            return rr.Mesh3D(vertex_positions=m.mesh_vert[va:va + vn],
                             triangle_indices=m.mesh_face[fa:fa + fn],
                             albedo_factor=color)
        return None

    def _log_tasks(self, rec, rr) -> None:
        times = rr.TimeColumn("sim_time", duration=np.array(self.times))
        for name, targets in self.targets.items():
            for role, samples, color in (("target", targets, (230, 60, 60)),
                                         ("actual", self.actuals[name], (60, 120, 230))):
                entity = f"world/tasks/{name}/{role}"
                p = np.array([s[0] for s in samples])
                has_rot = samples[0][1] is not None
                if has_rot:
                    R = np.array([s[1] for s in samples])
                    rec.send_columns(entity, indexes=[times], columns=rr.Transform3D.columns(
                        translation=p, mat3x3=R))
                    rec.log(entity, rr.TransformAxes3D(axis_length=0.05), static=True)
                else:
                    rec.send_columns(entity, indexes=[times],
                                     columns=rr.Transform3D.columns(translation=p))
                rec.log(entity, rr.Points3D([[0.0, 0.0, 0.0]], radii=[0.008], colors=[color],
                                            labels=[f"{name} {role}"]), static=True)
            path = np.array([s[0] for s in targets])
            rec.log(f"world/tasks/{name}/path", rr.LineStrips3D([path], colors=[(230, 60, 60)],
                                                                radii=[0.002]), static=True)

    def _log_arrows(self, rec, rr) -> None:
        for k, t in enumerate(self.times):
            rec.set_time("sim_time", duration=t)
            origins, forces = self.contacts[k]
            rec.log("world/contacts", rr.Arrows3D(origins=origins,
                                                  vectors=forces * CONTACT_SCALE,
                                                  colors=[(40, 180, 60)], radii=[0.004]))
            d_orig, d_vec = self.disturbances[k]
            if len(d_vec) or k == 0 or len(self.disturbances[k - 1][1]):
                rec.log("world/disturbances", rr.Arrows3D(
                    origins=d_orig, vectors=d_vec * DISTURBANCE_SCALE, colors=[(250, 150, 0)],
                    radii=[0.008], labels=[f"{np.linalg.norm(v):.0f} N" for v in d_vec]))
        rec.reset_time()

    def _log_series(self, rec, rr, result: RunResult) -> None:
        s = result.series
        times = rr.TimeColumn("sim_time", duration=s["t"])
        for key, values in s.items():
            task, _, component = key.rpartition(".")
            if task and component in ERROR_UNITS:
                unit, scale = ERROR_UNITS[component]
                rec.send_columns(f"plots/error/{task}/{component}_{unit}", indexes=[times],
                                 columns=rr.Scalars.columns(scalars=values * scale))
        model = self.scenario.model
        names = model.actuated_names()
        tau = s["tau"]
        ends = rr.TimeColumn("sim_time", duration=[s["t"][0], s["t"][-1]])
        for i, joint in enumerate(names):
            j = model.actuated[i]
            rec.send_columns(f"plots/torque/{joint}/tau", indexes=[times],
                             columns=rr.Scalars.columns(scalars=tau[:, j] if tau.shape[1] ==
                                                        model.nv else tau[:, i]))
            for bound, value in (("max", model.tau_max[i]), ("min", model.tau_min[i])):
                rec.send_columns(f"plots/torque/{joint}/{bound}", indexes=[ends],
                                 columns=rr.Scalars.columns(scalars=[value, value]))
        rec.send_columns("plots/controller/step_us", indexes=[times],
                         columns=rr.Scalars.columns(scalars=s["step_us"]))
        rec.send_columns("plots/solver/ok", indexes=[times],
                         columns=rr.Scalars.columns(scalars=s["ok"]))
        rec.send_columns("plots/torque/limit_ratio_max", indexes=[times],
                         columns=rr.Scalars.columns(scalars=s["tau_ratio"]))
