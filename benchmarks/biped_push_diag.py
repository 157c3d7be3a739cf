"""Issue 17 diagnosis: what binds in a biped push (CoP, ankle torque, fz_min, solver, rocking).

    PYTHONPATH=. python benchmarks/biped_push_diag.py SCENARIO [--variant V] [--impulse I]
        [--push-s T] [--formulation F] [--set K=V]...

Prints, over the push and the recovery, the CoM and its capture point ξ = c + ċ/ω (model,
at the measured state) against the support interval, the commanded CoP (from the QP's normal
forces) and the plant's (MuJoCo's contact forces), the commanded normal forces, the largest
torque ratio |τ|/τ_max and the ankle torques, the sites in touch and the solver's verdict.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pinocchio as pin

from wbc.config import load_scenario
from wbc.scenario import run
from wbc.tasks.capture_point import capture_point

G = 9.81


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("scenario")
    p.add_argument("--variant")
    p.add_argument("--impulse", type=float, help="signed impulse [N s] of the push")
    p.add_argument("--push-s", type=float, default=0.1)
    p.add_argument("--set", action="append", default=[])
    p.add_argument("--formulation")
    p.add_argument("--duration", type=float, default=2.8)
    p.add_argument("--every", type=int, default=20, help="print every N steps in the push")
    p.add_argument("--window", type=float, nargs=2, help="print every step in [t0, t1]")
    a = p.parse_args()
    sets = list(a.set)
    if a.impulse is not None:
        sets.append(f"disturbances=[{{body: torso, start: 0.5, duration: {a.push_s}, "
                    f"force: [{a.impulse / a.push_s}, 0.0, 0.0]}}]")
    sc = load_scenario(Path(a.scenario), a.variant, sets, formulation=a.formulation,
                       duration=a.duration)
    ctrl = sc.controller
    model = ctrl.model
    contacts = [tk for tk in ctrl.tasks if getattr(tk, "contact", None) is not None]
    log: dict[str, list] = {k: [] for k in ("t", "c", "cd", "fz", "ok", "status", "kG")}
    pdata = model.pin_model.createData()

    def on_step(t, plant, controller, out):
        m = controller.model
        log["t"].append(t)
        log["c"].append(m.com.copy())
        log["cd"].append(m.com_velocity.copy())
        x = out.solution.x if out.solution is not None else None
        log["fz"].append([x[controller.layout.force(tk.contact.name)][2] for tk in contacts]
                         if x is not None else [np.nan] * len(contacts))
        log["ok"].append(out.ok)
        log["kG"].append(float(pin.computeCentroidalMomentum(
            m.pin_model, pdata, m.q, m.v).angular[1]))
        log["status"].append(out.status + ("/" + ",".join(out.fallbacks) if out.fallbacks
                                           else ""))

    res = run(sc, on_step=on_step)
    s = res.series
    t = np.asarray(log["t"])
    c, cd = np.asarray(log["c"]), np.asarray(log["cd"])
    z0 = c[0, 2]
    w = np.sqrt(G / z0)
    xi = capture_point(c[:, 0], cd[:, 0], w)
    pos, fn = s["contacts.pos"], s["contacts.fn"]
    touch = s["contacts.touch"] > 0.5
    with np.errstate(invalid="ignore", divide="ignore"):
        cop = (fn * pos[:, :, 0]).sum(axis=1) / fn.sum(axis=1)
        fz = np.asarray(log["fz"])
        cop_cmd = (fz * pos[:, :, 0]).sum(axis=1) / fz.sum(axis=1)
    tau = s["tau"]
    lim = np.maximum(np.abs(model.tau_min), np.abs(model.tau_max))
    ok = np.asarray(log["ok"])
    sites = [tk.contact.frame for tk in contacts]
    print(f"model mass {model.mass:.3f} kg, z0 {z0:.4f} m, omega {w:.3f} /s, support x "
          f"[{pos[0, :, 0].min():.4f}, {pos[0, :, 0].max():.4f}], c0 {c[0, 0]:.4f}; joints "
          f"{model.actuated_names()}")
    print(f"failed steps {int((~ok).sum())}" + (f" first at t = {t[~ok][0]:.3f}" if
                                                 (~ok).any() else "")
          + f"; statuses {sorted(set(log['status']))}")
    for i, name in enumerate(sites):
        k = np.flatnonzero(~touch[:, i])
        if k.size:
            print(f"  {name}: no contact on {k.size} steps, t = {t[k[0]]:.3f} .. {t[k[-1]]:.3f}")
    print("  t      c_x      xi_x     cop_cmd  cop_pl   fz_cmd [N] (sites)          "
          "max|tau|/lim(joint)  ankles [Nm]  touch ok  z_c  pitch knees [rad]  k_G,y")
    ks = list(range(480, min(1100, len(t)), a.every)) + list(range(1100, len(t), 200))
    if a.window:
        ks = [k for k in range(len(t)) if a.window[0] <= t[k] <= a.window[1]]
    for k in ks:
        r = np.abs(tau[k]) / lim
        j = int(np.argmax(r))
        print(f"  {t[k]:.3f}  {c[k, 0]:+.4f}  {xi[k]:+.4f}  {cop_cmd[k]:+.4f}  {cop[k]:+.4f}  "
              f"{np.array2string(fz[k], precision=1, floatmode='fixed')}  "
              f"{r[j]:.2f}({model.actuated_names()[j]})  {tau[k, 2]:+.1f} {tau[k, 5]:+.1f}  "
              f"{''.join(str(int(x)) for x in touch[k])} {int(ok[k])}  {c[k, 2]:.4f} "
              f"{s['q'][k, 2]:+.3f} {s['q'][k, 4]:.3f} {s['q'][k, 7]:.3f}"
              + f"  {log['kG'][k]:+.3f}")
    r = np.abs(tau) / lim
    print(f"max |tau|/limit per joint: {np.array2string(r.max(axis=0), precision=2)}")
    print(f"xi range [{np.nanmin(xi):+.4f}, {np.nanmax(xi):+.4f}]; cop_cmd range "
          f"[{np.nanmin(cop_cmd):+.4f}, {np.nanmax(cop_cmd):+.4f}]; plant cop range "
          f"[{np.nanmin(cop):+.4f}, {np.nanmax(cop):+.4f}]")
    for ch in res.checks:
        print(f"  {ch.expectation.metric}: {ch.value:.4g} {'PASS' if ch.passed else 'FAIL'}")


if __name__ == "__main__":
    main()
