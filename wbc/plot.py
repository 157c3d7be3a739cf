"""``wbc run --plot plot.png``: the key time series of a run in one PNG (matplotlib, headless).

Panels, top to bottom (a panel is left out when the run has nothing for it):

1. position tracking error of every task with one [mm] (frame origin or CoM, plant truth);
2. orientation tracking error [deg];
3. force error [N], if a metric provider records one: ‖f − f_d‖ from the series pairs
   ``<name>.contact_force_task``/``<name>.force_reference`` and ``<name>.wrench``/
   ``<name>.wrench_reference`` (force part), or any 1-D series named ``*force_error*``;
4. commanded joint torque over its limit, τ_i / τ_max,i (±1 = at the limit), per joint;
5. controller time per step [µs], with solver failures marked.

Thresholds with ``after_s`` are shown as a shaded "not judged" interval.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wbc.scenario import RunResult, Scenario


def plot_result(scenario: Scenario, result: RunResult, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = result.series
    t = s["t"]
    pos = {k.rpartition(".")[0]: v * 1e3 for k, v in s.items() if k.endswith(".position")}
    ori = {k.rpartition(".")[0]: np.rad2deg(v) for k, v in s.items()
           if k.endswith(".orientation")}
    force = _force_errors(s)
    panels = [p for p in ("position", "orientation", "force", "torque", "timing")
              if {"position": pos, "orientation": ori, "force": force}.get(p, True)]
    fig, axes = plt.subplots(len(panels), 1, figsize=(10, 2.3 * len(panels) + 0.8),
                             sharex=True, squeeze=False)
    axes = axes[:, 0]
    status = "PASS" if result.passed else "FAIL"
    fig.suptitle(f"{result.scenario}: {result.formulation}/{result.solver}, seed {result.seed}"
                 f" — {status}", fontsize=12, fontweight="bold",
                 color="tab:green" if result.passed else "tab:red")
    after = max((c.expectation.after_s for c in result.checks), default=0.0)
    thresholds = {c.expectation.metric: c.expectation.max for c in result.checks}
    for ax, panel in zip(axes, panels, strict=True):
        if after > 0:
            ax.axvspan(t[0], after, color="0.92", zorder=0)
        if panel == "position":
            _lines(ax, t, pos, "position error [mm]", thresholds, "position_max_mm")
        elif panel == "orientation":
            _lines(ax, t, ori, "orientation error [deg]", thresholds, "orientation_max_deg")
        elif panel == "force":
            _lines(ax, t, force, "force error [N]", thresholds, "force_max_error_N")
        elif panel == "torque":
            _torques(ax, t, s["tau"], scenario)
        else:
            ax.plot(t, s["step_us"], lw=0.6, color="tab:gray", label="controller step")
            fails = s["ok"] == 0
            if np.any(fails):
                ax.plot(t[fails], s["step_us"][fails], "x", color="tab:red", ms=4,
                        label=f"solver failure ({int(fails.sum())})")
            ax.set_ylabel("controller [µs]")
            ax.set_yscale("log")
            ax.legend(loc="upper right", fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    axes[-1].set_xlim(t[0], t[-1] if t.size > 1 else t[0] + 1)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _lines(ax, t, series: dict[str, np.ndarray], ylabel: str, thresholds: dict,
           suffix: str) -> None:
    for name, values in series.items():
        (line,) = ax.plot(t, values, lw=1.0, label=name)
        limit = thresholds.get(f"{name}.{suffix}")
        if limit is not None:
            ax.axhline(limit, ls="--", lw=0.8, color=line.get_color(),
                       label=f"{name} max {limit:g}")
    ax.set_ylabel(ylabel)
    ax.set_ylim(bottom=0)
    ax.legend(loc="upper right", fontsize=8, ncol=2)


def _torques(ax, t, tau: np.ndarray, scenario: Scenario) -> None:
    model = scenario.model
    limit = np.maximum(np.abs(model.tau_min), np.abs(model.tau_max))
    if tau.shape[1] != limit.size:
        tau = tau[:, model.actuated]
    for i, joint in enumerate(model.actuated_names()):
        ax.plot(t, tau[:, i] / limit[i], lw=0.8, label=joint)
    ax.axhline(1.0, color="k", lw=0.8, ls="--")
    ax.axhline(-1.0, color="k", lw=0.8, ls="--")
    ax.set_ylim(-1.1, 1.1)
    ax.set_ylabel("τ / τ_max")
    ax.legend(loc="upper right", fontsize=7, ncol=min(5, max(1, len(limit) // 2)))


def _force_errors(s: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    out = {k: v for k, v in s.items() if "force_error" in k and np.ndim(v) == 1}
    for measured, desired in ((".contact_force_task", ".force_reference"),
                              (".wrench", ".wrench_reference")):
        for key in s:
            if key.endswith(measured) and key[:-len(measured)] + desired in s:
                f, f_d = s[key][:, :3], s[key[:-len(measured)] + desired][:, :3]
                out[key[:-len(measured)]] = np.linalg.norm(f - f_d, axis=1)
    return out
