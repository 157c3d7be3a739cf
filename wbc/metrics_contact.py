"""Contact metrics from MuJoCo's truth (judging only; the controller never reads these).

Registered as metric type ``contacts``; in a scenario::

    metrics:
      - {type: contacts, sites: [left_heel, left_toe, right_heel, right_toe], torso: torso,
         min_torso_height: 0.6}

Each site's contact geom is the one named ``<site>_geom`` (the planar biped's convention: a
sphere whose lowest point is the site). Per control step, from `mujoco.mj_contactForce` (force
in the contact frame, normal first) and the site poses:

- ``contacts.slip_max_mm``: largest tangential (x, y) displacement of a site from where its
  current contact episode began, while MuJoCo reports the contact [mm];
- ``contacts.friction_margin_min``: min over contacts in touch of 1 − ‖f_t‖ / (μ f_n) (1: no
  tangential force; 0: on the cone; < 0 impossible in MuJoCo's soft model beyond ≈ 0);
- ``contacts.normal_force_min_N``: smallest f_n among the sites in touch [N] (margin to
  lift-off);
- ``contacts.cop_margin_min_mm``: distance from the centre of pressure
  x_cop = Σ f_n,i x_i / Σ f_n,i to the nearer edge of the support interval [min x_i, max x_i]
  of the sites in touch [mm] (0 with a single point of support; `centre_of_pressure`);
- ``contacts.lost_steps``: steps at which a site whose controller contact is active at full
  force bounds (not being released) has no MuJoCo contact: lift-off, rocking or a step;
- ``contacts.feet_lost_steps``: steps at which *every* site of one body (a foot) has lost its
  expected contact: the foot is off the floor (a step), as opposed to rocking on its toe;
- ``contacts.torque_jump_max_Nm``: largest change of a commanded joint torque between two
  control steps, max_k ‖τ_k − τ_{k−1}‖∞ [N·m] (contact switching must not make it jump; see
  `wbc.tasks.point_contact` for the bound of the release ramp);
- ``contacts.com_support_margin_min_mm``: smallest distance of the true CoM's x to the nearer
  edge of the support interval [min x_i, max x_i] of the sites in touch [mm], negative outside
  (the CoM over the support, e.g. settled over the new one after a step; nan when no site
  touches at any step of the window);
- ``contacts.support_length_min_mm``: smallest length max x_i − min x_i of that interval [mm]
  (a foot alone spans its heel-toe distance; a step makes it longer);
- ``contacts.falls``: 1 if at any step the torso origin is below ``min_torso_height`` [m] or a
  geom other than the listed sites' touches the floor (``floor_geom``), else 0;
- ``contacts.fall_time_s``: time of the first fall (nan if none).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from wbc.scenario import MetricProvider, Recorder, register_metric


def contact_forces_world(plant, geom_names: list[str]) -> dict[str, tuple[np.ndarray, float]]:
    """For each named geom touching anything: (force on the robot's geom, world axes [N], μ).

    Sums over the geom's contacts (one for a sphere on a plane).
    """
    m, d = plant.model, plant.data
    ids = {mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, g): g for g in geom_names}
    out: dict[str, tuple[np.ndarray, float]] = {}
    f6 = np.zeros(6)
    for i in range(d.ncon):
        con = d.contact[i]
        for gid, sign in ((con.geom2, 1.0), (con.geom1, -1.0)):
            if gid in ids:
                mujoco.mj_contactForce(m, d, i, f6)
                frame = con.frame.reshape(3, 3)  # rows: normal (geom1 → geom2), t1, t2
                f_world = sign * frame.T @ f6[:3]
                prev = out.get(ids[gid], (np.zeros(3), float(con.friction[0])))
                out[ids[gid]] = (prev[0] + f_world, float(con.friction[0]))
    return out


def centre_of_pressure(fn: np.ndarray, x: np.ndarray, touch: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per step k: the centre of pressure x_cop = Σ f_n,i x_i / Σ f_n,i over the sites in touch
    and their support interval [min x_i, max x_i] (NaN where no site touches).

    fn, x, touch: (steps, sites) normal forces [N], site positions along x [m], touch flags."""
    touch = np.asarray(touch, dtype=bool)
    none = ~touch.any(axis=1)
    f = np.where(touch, fn, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        cop = np.where(none, np.nan, (f * x).sum(axis=1) / f.sum(axis=1))
    low = np.where(touch, x, np.inf).min(axis=1, initial=np.inf)
    high = np.where(touch, x, -np.inf).max(axis=1, initial=-np.inf)
    low[none], high[none] = np.nan, np.nan
    return cop, low, high


@register_metric("contacts")
class ContactMetrics(MetricProvider):
    def __init__(self, sites: list[str] | None = None, torso: str = "torso",
                 min_torso_height: float = 0.5, floor_geom: str = "floor",
                 contact_threshold: float = 1e-6) -> None:
        if not sites:
            raise ValueError("contacts: 'sites' must name at least one contact site")
        self.sites = list(sites)
        self.geoms = [f"{s}_geom" for s in self.sites]
        self.torso = torso
        self.min_torso_height = float(min_torso_height)
        self.floor_geom = floor_geom
        self.threshold = float(contact_threshold)
        self._floor_id: int | None = None

    def _controller_contacts(self, controller) -> dict[str, object]:
        out = {}
        for task in controller.tasks:
            c = getattr(task, "contact", None)
            if c is not None:
                out[c.frame] = (c, getattr(task, "fz_max_nominal", c.fz_max))
        return out

    def record(self, t, plant, truth, controller, output, rec: Recorder) -> None:
        m, d = plant.model, plant.data
        if self._floor_id is None:
            self._floor_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, self.floor_geom)
            for g in self.geoms:
                if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, g) < 0:
                    raise ValueError(f"contacts: the plant has no geom {g!r}")
            self._bodies = np.array([int(m.site_bodyid[mujoco.mj_name2id(
                m, mujoco.mjtObj.mjOBJ_SITE, s)]) for s in self.sites])
        forces = contact_forces_world(plant, self.geoms)
        ctrl = self._controller_contacts(controller)
        n = len(self.sites)
        touch = np.zeros(n)
        fn = np.zeros(n)
        margin = np.full(n, np.nan)
        pos = np.zeros((n, 3))
        expected = np.zeros(n)
        for i, (site, geom) in enumerate(zip(self.sites, self.geoms, strict=True)):
            pos[i] = plant.truth_site_pose(site)[0]
            if geom in forces:
                f, mu = forces[geom]
                if f[2] > self.threshold:
                    touch[i] = 1.0
                    fn[i] = f[2]
                    margin[i] = 1.0 - np.linalg.norm(f[:2]) / (mu * f[2])
            if site in ctrl:
                c, fz_nominal = ctrl[site]
                expected[i] = 1.0 if (c.active and c.fz_max >= fz_nominal - 1e-9) else 0.0
        # a fall: torso low, or anything but the listed feet geoms on the floor
        torso_z = float(d.xpos[plant.body_id(self.torso)][2])
        foreign = 0.0
        foot_ids = {mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, g) for g in self.geoms}
        for k in range(d.ncon):
            con = d.contact[k]
            pair = {int(con.geom1), int(con.geom2)}
            if self._floor_id in pair and not (pair - {self._floor_id}) <= foot_ids:
                foreign = 1.0
        rec.put("contacts.tau", np.asarray(output.tau, dtype=float))
        rec.put("contacts.touch", touch)
        rec.put("contacts.fn", fn)
        rec.put("contacts.friction_margin", margin)
        rec.put("contacts.pos", pos)
        rec.put("contacts.expected", expected)
        rec.put("contacts.fall", 1.0 if (torso_z < self.min_torso_height or foreign) else 0.0)

        # for the plot's balance panel (wbc.plot): the capture point from the true CoM
        rec.put("contacts.com", plant.truth_com())
        rec.put("contacts.com_velocity", plant.truth_com_velocity())

    def compute(self, series: dict[str, np.ndarray], sel: np.ndarray) -> dict[str, float]:
        touch = series["contacts.touch"] > 0.5
        pos = series["contacts.pos"]
        slip = np.zeros(touch.shape)
        for i in range(touch.shape[1]):
            anchor = None
            for k in range(touch.shape[0]):
                if touch[k, i]:
                    if anchor is None:
                        anchor = pos[k, i, :2]
                    slip[k, i] = np.linalg.norm(pos[k, i, :2] - anchor)
                else:
                    anchor = None
        fn = series["contacts.fn"][sel]
        t_sel = touch[sel]
        margin = series["contacts.friction_margin"][sel]
        cop, low, high = centre_of_pressure(fn, pos[sel][:, :, 0], t_sel)
        cop_margin = np.minimum(cop - low, high - cop)
        cop_margin = cop_margin[np.isfinite(cop_margin)]
        com_x = series["contacts.com"][sel][:, 0]
        with np.errstate(invalid="ignore"):
            com_margin = np.minimum(com_x - low, high - com_x)
            length = high - low
        com_margin = com_margin[np.isfinite(com_margin)]
        length = length[np.isfinite(length)]
        fall = series["contacts.fall"]
        fall_idx = np.flatnonzero(fall > 0.5)
        lost = (series["contacts.expected"][sel] > 0.5) & ~t_sel
        feet_lost = np.zeros(lost.shape[0], dtype=bool)
        for body in np.unique(self._bodies):
            cols = self._bodies == body
            feet_lost |= np.all(lost[:, cols], axis=1)
        tau = series["contacts.tau"]
        jumps = np.zeros(tau.shape[0])
        jumps[1:] = np.max(np.abs(np.diff(tau, axis=0)), axis=1)
        return {
            "contacts.torque_jump_max_Nm": float(np.max(jumps[sel], initial=0.0)),
            "contacts.slip_max_mm": float(np.max(slip[sel], initial=0.0) * 1e3),
            "contacts.friction_margin_min": float(np.nanmin(margin)) if np.any(
                np.isfinite(margin)) else math.nan,
            "contacts.normal_force_min_N": float(np.min(fn[t_sel])) if t_sel.any()
            else math.nan,
            "contacts.cop_margin_min_mm": float(cop_margin.min() * 1e3) if cop_margin.size
            else math.nan,
            "contacts.com_support_margin_min_mm": float(com_margin.min() * 1e3)
            if com_margin.size else math.nan,
            "contacts.support_length_min_mm": float(length.min() * 1e3) if length.size
            else math.nan,
            "contacts.lost_steps": float(np.sum(np.any(lost, axis=1))),
            "contacts.feet_lost_steps": float(np.sum(feet_lost)),
            "contacts.falls": float(np.any(fall[sel] > 0.5)),
            "contacts.fall_time_s": float(series["t"][fall_idx[0]]) if fall_idx.size
            else math.nan,
        }
