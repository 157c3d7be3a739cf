#!/usr/bin/env python3
"""A controller-free experiment: does MuJoCo hold a constant normal force on a sliding contact?

A 3 kg sphere (radius 2 cm, no rotation: two slide joints, tangential x and normal z) is pressed
on a plane by a constant 10 N (``xfrc_applied``, gravity off) and dragged along x by a velocity
servo (``kv`` N·s/m) at a constant speed v_t from t = 0.5 s. With Coulomb friction the normal
force stays 10 N whatever v_t; the table gives MuJoCo's normal contact force (``mj_contactForce``)
after the drag has settled (t in [1.5, 3] s): its RMS error about 10 N and the share of steps
on which the contact is open (normal force 0). No wbc code runs: this is the plant alone, with
the contact settings of robots/wam/scene_wall_stiff.xml (MuJoCo's default solref/solimp,
μ = 0.5) and of the soft pad of robots/wam/scene_wall.xml, and MuJoCo's remedies (the cone,
``impratio``, the noslip solver, a smaller timestep, the solver's tolerance).

Usage (from the repository root, the wbc venv)::

    .venv/bin/python benchmarks/sliding_contact.py
"""

from __future__ import annotations

import mujoco
import numpy as np

PUSH_N = 10.0
SOFT_PAD = 'solref="0.02 1" solimp="0.3 0.3 0.001 0.5 2"'  # robots/wam/scene_wall.xml

#: (label, plane's friction μ, plane's contact attributes, <option> attributes)
CASES = [
    ("default contact, elliptic cone", 0.5, "", 'cone="elliptic"'),
    ("default contact, pyramidal cone", 0.5, "", 'cone="pyramidal"'),
    ("elliptic, impratio 10", 0.5, "", 'cone="elliptic" impratio="10"'),
    ("elliptic, noslip_iterations 50", 0.5, "", 'cone="elliptic" noslip_iterations="50"'),
    ("elliptic, timestep 0.25 ms", 0.5, "", 'cone="elliptic" timestep="0.00025"'),
    ("elliptic, Newton tolerance 1e-12, 200 iterations", 0.5, "",
     'cone="elliptic" tolerance="1e-12" iterations="200"'),
    ("elliptic, stiffer: solref 0.005 1", 0.5, 'solref="0.005 1"', 'cone="elliptic"'),
    ("elliptic, mu 0.1", 0.1, "", 'cone="elliptic"'),
    ("soft pad (scene_wall.xml), mu 0.5", 0.5, SOFT_PAD, 'cone="elliptic"'),
    ("soft pad (scene_wall.xml), mu 0.1", 0.1, SOFT_PAD, 'cone="elliptic"'),
]


def slider(mu: float, contact: str, option: str, kv: float = 300.0) -> mujoco.MjModel:
    if "timestep" not in option:
        option += ' timestep="0.001"'
    return mujoco.MjModel.from_xml_string(f"""
<mujoco>
  <option gravity="0 0 0" {option}/>
  <worldbody>
    <geom name="plane" type="plane" size="2 2 0.1" friction="{mu} 0.005 0.0001" priority="1"
          {contact}/>
    <body name="slider" pos="0 0 0.02">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="z" type="slide" axis="0 0 1"/>
      <geom type="sphere" size="0.02" mass="3"/>
    </body>
  </worldbody>
  <actuator><velocity joint="x" kv="{kv}"/></actuator>
</mujoco>""")


def normal_force(model: mujoco.MjModel, speed: float) -> tuple[float, float]:
    """(RMS error of the normal force about PUSH_N [N], share of steps open) over [1.5, 3] s."""
    data = mujoco.MjData(model)
    body = model.body("slider").id
    dt = model.opt.timestep
    wrench = np.zeros(6)
    forces = []
    for k in range(round(3.0 / dt)):
        data.ctrl[0] = speed if k * dt >= 0.5 else 0.0
        data.xfrc_applied[body, 2] = -PUSH_N
        mujoco.mj_step(model, data)
        if k * dt >= 1.5:
            total = 0.0
            for i in range(data.ncon):
                mujoco.mj_contactForce(model, data, i, wrench)
                total += wrench[0]
            forces.append(total)
    forces = np.array(forces)
    return float(np.sqrt(np.mean((forces - PUSH_N) ** 2))), float(np.mean(forces <= 0.0))


def main() -> None:
    speeds = (0.0, 0.01, 0.05, 0.375)
    print(f"normal-force RMS error [N] about {PUSH_N:g} N (contact open, % of steps), "
          "by sliding speed v_t")
    print(f"{'contact':52s}" + "".join(f"{f'v_t {v:g} m/s':>20s}" for v in speeds))
    for label, mu, contact, option in CASES:
        model = slider(mu, contact, option)
        cells = []
        for v in speeds:
            rms, open_share = normal_force(model, v)
            cells.append(f"{rms:8.3f} ({100 * open_share:4.1f} %)")
        print(f"{label:52s}" + "".join(f"{c:>20s}" for c in cells), flush=True)


if __name__ == "__main__":
    main()
