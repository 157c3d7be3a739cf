"""``wbc run --plot plot.png``: the key time series of a run in one PNG (matplotlib, headless).

Panels, top to bottom (a panel is left out when the run has nothing for it):

1. position tracking error of every task with one [mm] (frame origin or CoM, plant truth; a
   cylindrical or spherical task's radius, arc and height errors);
2. orientation tracking error [deg] (and an Euler-angle task's angles' error);
3. force error [N], if a metric provider records one, the error its metric measures:
   ‖f − f_d‖ over the provider's force axes (``contact_force``: the task's force axes, up to
   its ``until_s``) from ``<name>.contact_force_task``/``<name>.force_reference``, the force
   part of ``<name>.wrench``/``<name>.wrench_reference``, or any 1-D ``*force_error*`` series;
4. balance, where the run has the ``contacts`` metric (a biped): along x [m], the support
   interval of the sites in touch (shaded), the plant's centre of pressure and the capture
   point ξ = c + ċ/ω of the plant's CoM, ω = √(g / h) with h the CoM's height over the sites'
   mean height (`wbc.tasks.capture_point.capture_point`), beside the CoM itself;
5. commanded joint torque over its limit, τ_i / τ_max,i (±1 = at the limit), per joint;
6. controller time per step [µs], with solver failures marked.

Every threshold the run checks is drawn: a ``*_max_*`` bound as a dashed line over its error;
an ``*_rms_*`` bound as a dotted line over the running RMS since ``after_s``,
√(Σ_{after ≤ t_k ≤ t} e_k² / n(t)), the quantity the metric takes at the end; the torque
ratio bound as ±lines; every other threshold (solver failures, contacts, …) in a table
under the panels with its value and PASS/FAIL. Thresholds with ``after_s`` are shown as a
shaded "not judged" interval.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from wbc.scenario import ERROR_UNITS, RunResult, Scenario


def plot_result(scenario: Scenario, result: RunResult, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = result.series
    t = s["t"]
    # tracking errors by unit (`ERROR_UNITS`): a frame's or the CoM's position, a cylindrical
    # or spherical task's lengths [mm]; an orientation's angle and Euler angles' error [deg]
    errors: dict[str, dict[str, np.ndarray]] = {"mm": {}, "deg": {}}
    for key, values in s.items():
        task, _, component = key.rpartition(".")
        unit, scale = ERROR_UNITS.get(component, ("", 1.0)) if task else ("", 1.0)
        if unit in errors:
            errors[unit][key] = values * scale
    pos, ori = errors["mm"], errors["deg"]
    force = _force_errors(s, scenario)
    balance = "contacts.com" in s and "contacts.pos" in s
    panels = [p for p in ("position", "orientation", "force", "balance", "torque", "timing")
              if {"position": pos, "orientation": ori, "force": force,
                  "balance": balance}.get(p, True)]
    fig, axes = plt.subplots(len(panels), 1, figsize=(10, 2.3 * len(panels) + 0.8),
                             sharex=True, squeeze=False)
    axes = axes[:, 0]
    status = "PASS" if result.passed else "FAIL"
    fig.suptitle(f"{result.scenario}: {result.formulation}/{result.solver}, seed {result.seed}"
                 f" — {status}", fontsize=12, fontweight="bold",
                 color="tab:green" if result.passed else "tab:red")
    after = max((c.expectation.after_s for c in result.checks), default=0.0)
    checks = {c.expectation.metric: c for c in result.checks}
    drawn: set[str] = set()
    for ax, panel in zip(axes, panels, strict=True):
        if after > 0:
            ax.axvspan(t[0], after, color="0.92", zorder=0)
        if panel == "position":
            drawn |= _lines(ax, t, pos, "position error [mm]", checks,
                            lambda key, stat: f"{key}_{stat}_mm")
        elif panel == "orientation":
            drawn |= _lines(ax, t, ori, "orientation error [deg]", checks,
                            lambda key, stat: f"{key}_{stat}_deg")
        elif panel == "force":
            drawn |= _lines(ax, t, force, "force error [N]", checks,
                            lambda key, stat: f"{key}.force_{stat}_error_N")
        elif panel == "balance":
            _balance(ax, t, s)
        elif panel == "torque":
            _torques(ax, t, s["tau"], scenario, checks.get("torques.limit_ratio_max"))
            drawn.add("torques.limit_ratio_max")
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
    rest = [c for name, c in checks.items() if name not in drawn]
    if rest:  # thresholds without a curve to draw them on
        text = "\n".join(f"{c.expectation.metric} = {c.value:.4g}  ({c.expectation.describe()})"
                         f"  {'PASS' if c.passed else 'FAIL'}" for c in rest)
        fig.text(0.01, 0.005, text, fontsize=7, family="monospace", va="bottom")
        fig.tight_layout(rect=(0, 0.018 * (len(rest) + 1), 1, 1))
    else:
        fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _lines(ax, t, series: dict[str, np.ndarray], ylabel: str, checks: dict,
           metric: Callable[[str, str], str]) -> set[str]:
    """Each error curve with its max threshold, and its running RMS with the rms threshold
    (``metric(name, "max" | "rms")``: the metric's name); the names of the thresholds drawn."""
    drawn = set()
    for name, values in series.items():
        (line,) = ax.plot(t, values, lw=1.0, label=name)
        color = line.get_color()
        check = checks.get(metric(name, "max"))
        if check is not None:
            drawn.add(check.expectation.metric)
            for bound, word in ((check.expectation.max, "max"), (check.expectation.min, "min")):
                if bound is not None:
                    ax.axhline(bound, ls="--", lw=0.8, color=color, label=f"{name} {word} "
                               f"{bound:g}")
        check = checks.get(metric(name, "rms"))
        if check is not None:
            drawn.add(check.expectation.metric)
            ax.plot(t, _running_rms(t, values, check.expectation.after_s), ls="-.", lw=0.9,
                    color=color, label=f"{name} rms since {check.expectation.after_s:g} s")
            for bound, word in ((check.expectation.max, "max"), (check.expectation.min, "min")):
                if bound is not None:
                    ax.axhline(bound, ls=":", lw=1.0, color=color,
                               label=f"{name} rms {word} {bound:g}")
    ax.set_ylabel(ylabel)
    ax.set_ylim(bottom=0)
    ax.legend(loc="upper right", fontsize=8, ncol=2)
    return drawn


def _running_rms(t: np.ndarray, values: np.ndarray, after_s: float) -> np.ndarray:
    """√(Σ_{after_s ≤ t_k ≤ t} e_k² / n(t)); NaN before after_s (and for NaN samples)."""
    judged = (t >= after_s - 1e-12) & np.isfinite(values)
    squares = np.cumsum(np.where(judged, values, 0.0) ** 2)
    count = np.cumsum(judged)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.sqrt(squares / count)
    out[t < after_s - 1e-12] = np.nan
    return out


def _balance(ax, t, s: dict[str, np.ndarray]) -> None:
    from wbc.metrics_contact import centre_of_pressure
    from wbc.tasks.capture_point import GRAVITY, capture_point

    touch = s["contacts.touch"] > 0.5
    pos = s["contacts.pos"]
    cop, low, high = centre_of_pressure(s["contacts.fn"], pos[:, :, 0], touch)
    c, cdot = s["contacts.com"], s["contacts.com_velocity"]
    height = c[:, 2] - pos[:, :, 2].mean(axis=1)
    xi = capture_point(c[:, 0], cdot[:, 0], np.sqrt(GRAVITY / np.maximum(height, 1e-3)))
    ax.fill_between(t, low, high, color="tab:green", alpha=0.15, lw=0,
                    label="support (sites in touch)")
    for edge in (low, high):
        ax.plot(t, edge, lw=0.6, color="tab:green", alpha=0.6)
    ax.plot(t, cop, lw=0.9, color="tab:green", label="CoP (plant)")
    ax.plot(t, xi, lw=1.1, color="tab:red", label="capture point ξ")
    ax.plot(t, c[:, 0], lw=0.8, ls="--", color="tab:blue", label="CoM")
    ax.set_ylabel("x [m]")
    ax.legend(loc="upper right", fontsize=8, ncol=2)


def _torques(ax, t, tau: np.ndarray, scenario: Scenario, check=None) -> None:
    model = scenario.model
    limit = np.maximum(np.abs(model.tau_min), np.abs(model.tau_max))
    if tau.shape[1] != limit.size:
        tau = tau[:, model.actuated]
    for i, joint in enumerate(model.actuated_names()):
        ax.plot(t, tau[:, i] / limit[i], lw=0.8, label=joint)
    ax.axhline(1.0, color="k", lw=0.8, ls="--")
    ax.axhline(-1.0, color="k", lw=0.8, ls="--")
    if check is not None and check.expectation.max is not None:
        bound = check.expectation.max
        ax.axhline(bound, color="tab:red", lw=0.8, ls=":", label=f"|τ|/τ_max max {bound:g}")
        ax.axhline(-bound, color="tab:red", lw=0.8, ls=":")
    ax.set_ylim(-1.1, 1.1)
    ax.set_ylabel("τ / τ_max")
    ax.legend(loc="upper right", fontsize=7, ncol=min(5, max(1, len(limit) // 2)))


def _force_errors(s: dict[str, np.ndarray], scenario: Scenario) -> dict[str, np.ndarray]:
    """‖f − f_d‖ per provider, over the axes and times its metric judges (NaN elsewhere)."""
    providers = {getattr(p, "name", None): p for p in scenario.metric_providers}
    out = {k: v for k, v in s.items() if "force_error" in k and np.ndim(v) == 1}
    for measured, desired in ((".contact_force_task", ".force_reference"),
                              (".wrench", ".wrench_reference")):
        for key in s:
            name = key[:-len(measured)]
            if key.endswith(measured) and name + desired in s:
                provider = providers.get(name)
                axes = getattr(provider, "_axes", np.arange(3))  # the metric's force axes
                f, f_d = s[key][:, :3][:, axes], s[name + desired][:, :3][:, axes]
                error = np.linalg.norm(f - f_d, axis=1)
                until = getattr(provider, "until_s", None)
                if until is not None:
                    error[s["t"] > until + 1e-12] = np.nan
                out[name] = error
    return out
