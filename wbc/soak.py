"""`wbc soak`: a long closed-loop run with memory and per-step time held flat, window by window.

A scenario runs for a long simulated duration T (default 600 s) through the same loop as
`wbc.scenario.run` (`wbc.scenario.simulate`), but nothing kept grows with the run: a
`WindowRecorder` holds one window of W simulated seconds (default 10 s, i.e. W/Δt steps) in
preallocated buffers, reduces it with `wbc.scenario.compute_metrics` when it is full, and reuses
the buffers. Per window i, ending at simulated time tᵢ:

- ``rss_mib``: resident set size of the process, VmRSS of /proc/self/status (the peak RSS
  ``ru_maxrss`` of `resource` where /proc is missing) [MiB], sampled after `gc.collect`;
- ``heap_blocks``: `sys.getallocatedblocks` (memory blocks held by Python's allocator; cheap)
  less the blocks of the soak's own records of the earlier windows, so a flat count means the
  loop itself keeps nothing;
- ``heap_mib``: memory traced by `tracemalloc` [MiB], only with ``tracemalloc=True`` (it slows
  the controller ≈ 4×, so it is off by default and its step times are not comparable);
- ``step_median_us``, ``step_p99_us``, ``step_max_us``: the controller's own wall time per step
  (``timing_us["total"]``: model, tasks, solve and guards; not the plant, not the bookkeeping);
- ``failures``: steps whose formulation failed (the safe torque was sent); ``safe_mode``;
- ``metrics``: every metric of the window (`wbc.scenario`'s names: the tracked tasks'
  ``<task>.position_rms_mm`` …, the metric providers'), computed over that window alone (so
  e.g. a contact's slip is measured from where it was at the window's start).

The whole run's step-time quantiles come from a fixed histogram (`StepHistogram`: 2000
logarithmic bins from 1 µs to 1 s, relative resolution 10^(6/2000) − 1 ≈ 0.7 %), also bounded.

**Growth.** After the first ``skip_windows`` windows (default 1: first-call allocations, QP
workspaces, caches), a straight line y ≈ a + b t is fitted by least squares to the per-window
RSS and to the per-window median step time against tᵢ in simulated minutes (`fit_growth`). It
reports the slope b (MiB/min, µs/min), the fitted change over the whole run b·T, and the
relative change of the fit over the run, b·T / (a + b t₀) with t₀ the first fitted window's
end, next to the raw first → last window values.

**Limits** (`SoakLimits`, all must hold for PASS):

- memory: fitted RSS growth over the run b·T ≤ 5 MiB (``max_memory_growth_mib``): a leak of
  one 8-byte float per 1 kHz step would be 4.6 MiB in 600 s, so smaller leaks than that pass;
- step time: fitted relative drift of the median step time over the run ≤ 10 %
  (``max_step_drift``); only an increase fails;
- solver failures in the whole run ≤ 0 (``max_failures``).

Wall-clock times depend on the machine's load: run it on a quiet machine, and read a
step-time drift on a shared one against the run's window-to-window scatter.
"""

from __future__ import annotations

import gc
import json
import math
import sys
import time
import tracemalloc
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from wbc.cases import table
from wbc.scenario import Recorder, Scenario, compute_metrics, control_steps, simulate

DEFAULT_SCENARIOS = ("scenarios/wam_circle.yaml", "scenarios/biped_stand.yaml")
DEFAULT_DURATION_S = 600.0
DEFAULT_WINDOW_S = 10.0
MIB = 1024.0 * 1024.0


# ---------------------------------------------------------------------------- measuring
def rss_mib() -> float:
    """Resident set size of this process [MiB]: VmRSS, else the peak RSS from `resource`."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return float(line.split()[1]) / 1024.0  # kB
    except OSError:
        pass
    import resource

    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # kB on Linux, bytes on macOS
    return peak / (MIB if sys.platform == "darwin" else 1024.0)


class StepHistogram:
    """Counts of step times in 2000 log-spaced bins over [1 µs, 1 s]; quantiles from them.

    Bin edges eⱼ = 10^(6 j / 2000) µs; values outside are counted in the first or last bin.
    `quantile` interpolates geometrically inside the bin where the cumulative count crosses
    q·N, so its relative error is below one bin width (≈ 0.7 %).
    """

    def __init__(self, bins: int = 2000, lo_us: float = 1.0, hi_us: float = 1e6) -> None:
        self.edges = np.geomspace(lo_us, hi_us, bins + 1)
        self.counts = np.zeros(bins, dtype=np.int64)

    def add(self, values_us: np.ndarray) -> None:
        v = np.asarray(values_us, float)
        v = np.clip(v[np.isfinite(v)], self.edges[0], self.edges[-1])
        idx = np.clip(np.searchsorted(self.edges, v, side="right") - 1, 0, self.counts.size - 1)
        np.add.at(self.counts, idx, 1)

    @property
    def total(self) -> int:
        return int(self.counts.sum())

    def quantile(self, q: float) -> float:
        n = self.total
        if n == 0:
            return math.nan
        cum = np.cumsum(self.counts)
        target = q * n
        j = int(np.searchsorted(cum, target, side="left"))
        j = min(j, self.counts.size - 1)
        before = cum[j - 1] if j > 0 else 0
        frac = (target - before) / self.counts[j] if self.counts[j] else 0.0
        lo, hi = self.edges[j], self.edges[j + 1]
        return float(lo * (hi / lo) ** min(max(frac, 0.0), 1.0))


class WindowRecorder(Recorder):
    """A `Recorder` over one window of ``steps`` control steps, reduced and reused when full.

    When ``steps`` steps have been put, ``on_window(series)`` is called with the window's series
    (views into the buffers: reduce them before returning) and the buffers are reset to NaN for
    the next window; `flush` does the same for a last, partial window. Memory is bounded by one
    window whatever the run's length.
    """

    def __init__(self, steps: int, on_window: Callable[[dict[str, np.ndarray]], None]) -> None:
        if steps < 1:
            raise ValueError(f"a window needs at least one step, got {steps}")
        super().__init__(steps)
        self.on_window = on_window
        self.windows = 0

    def next(self) -> None:
        super().next()
        if self.k == self.steps:
            self.flush()

    def flush(self) -> None:
        """Reduce the steps put since the last window (if any) and start a new window."""
        if self.k == 0:
            return
        self.on_window(self.series())
        self.windows += 1
        self.k = 0
        for arr in self.data.values():
            arr.fill(np.nan)


# ---------------------------------------------------------------------------- growth fit
@dataclass
class Growth:
    """A straight line y ≈ intercept + slope·t fitted to per-window values, t in minutes."""

    #: dy/dt [unit per simulated minute]
    slope_per_min: float
    #: the fit at t = 0
    intercept: float
    #: slope × the run's duration: the fitted change over the whole run [unit]
    over_run: float
    #: over_run / the fit at the first fitted window (nan if that is 0)
    relative: float
    #: raw values of the first and last fitted windows, and (last − first) / first
    first: float
    last: float
    relative_first_last: float
    points: int


def fit_growth(t_s: np.ndarray, y: np.ndarray, duration_s: float) -> Growth:
    """Least-squares line through (tᵢ [s], yᵢ); slope per minute and change over ``duration_s``.

    With fewer than two finite points the slope is 0 (nothing to fit). ``relative`` is
    slope·T / (intercept + slope·t₀) with t₀ the first point's time.
    """
    t = np.asarray(t_s, float) / 60.0
    y = np.asarray(y, float)
    ok = np.isfinite(t) & np.isfinite(y)
    t, y = t[ok], y[ok]
    if t.size == 0:
        return Growth(math.nan, math.nan, math.nan, math.nan, math.nan, math.nan, math.nan, 0)
    if t.size < 2 or np.ptp(t) == 0:
        slope, intercept = 0.0, float(np.mean(y))
    else:
        slope, intercept = (float(c) for c in np.polyfit(t, y, 1))
    over = slope * duration_s / 60.0
    base = intercept + slope * t[0]
    first, last = float(y[0]), float(y[-1])
    return Growth(slope, intercept, over, over / base if base else math.nan, first, last,
                  (last - first) / first if first else math.nan, int(t.size))


@dataclass(frozen=True)
class SoakLimits:
    """Pass/fail limits of a soak run (see the module docstring)."""

    max_memory_growth_mib: float = 5.0
    max_step_drift: float = 0.10
    max_failures: int = 0


# ---------------------------------------------------------------------------- the run
@dataclass
class Window:
    index: int
    t_start_s: float
    t_end_s: float
    steps: int
    wall_s: float
    rss_mib: float
    heap_blocks: int
    heap_mib: float | None
    step_median_us: float
    step_p99_us: float
    step_max_us: float
    failures: int
    safe_mode: bool
    metrics: dict[str, float] = field(default_factory=dict)


@dataclass
class SoakResult:
    scenario: str
    formulation: str
    solver: str
    duration_s: float
    window_s: float
    steps: int
    wall_s: float
    rss_before_mib: float
    windows: list[Window]
    skip_windows: int
    memory: Growth
    step_median: Growth
    step_p50_run_us: float
    step_p99_run_us: float
    failures: int
    limits: SoakLimits
    tracemalloc: bool
    #: limit name → (value, limit, passed)
    checks: dict[str, tuple[float, float, bool]] = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        return all(ok for _, _, ok in self.checks.values())

    @property
    def tracked(self) -> list[str]:
        """The per-window tracking metrics shown in the table (``*_rms_*`` of tracked tasks)."""
        if not self.windows:
            return []
        return [m for m in self.windows[0].metrics
                if m.endswith(("position_rms_mm", "orientation_rms_deg", "joint_rms_rad"))]


def soak(scenario: Scenario, window_s: float = DEFAULT_WINDOW_S,
         limits: SoakLimits = SoakLimits(), skip_windows: int = 1, trace_heap: bool = False,
         progress: Callable[[float, float], None] | None = None) -> SoakResult:
    """Run ``scenario`` to its duration in windows of ``window_s``; growth fits and checks.

    The scenario's duration is the soak's length (build it with ``load_scenario(…,
    duration=T)``). ``skip_windows`` leading windows are reported but left out of the fits.
    """
    dt = scenario.controller.dt
    steps, _ = control_steps(scenario)
    window_steps = max(1, round(window_s / dt))
    hist = StepHistogram()
    windows: list[Window] = []
    started_tracing = trace_heap and not tracemalloc.is_tracing()
    if started_tracing:
        tracemalloc.start()
    gc.collect()
    rss0 = rss_mib()
    mark = [time.perf_counter()]
    own_blocks = [0]  # blocks held by the soak's own records of the windows so far

    def on_window(series: dict[str, np.ndarray]) -> None:
        now = time.perf_counter()
        gc.collect()
        blocks = sys.getallocatedblocks()
        rss = rss_mib()
        heap = tracemalloc.get_traced_memory()[0] / MIB if trace_heap else None
        t = series["t"]
        hist.add(series["step_us"])
        metrics = compute_metrics(series, scenario.model, 0.0, scenario.metric_providers)
        windows.append(Window(
            index=len(windows), t_start_s=float(t[0]), t_end_s=float(t[-1] + dt),
            steps=int(t.size), wall_s=now - mark[0], rss_mib=rss,
            heap_blocks=blocks - own_blocks[0], heap_mib=heap,
            step_median_us=metrics.get("controller.step_median_us", math.nan),
            step_p99_us=metrics.get("controller.step_p99_us", math.nan),
            step_max_us=metrics.get("controller.step_max_us", math.nan),
            failures=int(metrics["solver.failures"]),
            safe_mode=bool(metrics["controller.safe_mode"]), metrics=metrics))
        gc.collect()
        own_blocks[0] += sys.getallocatedblocks() - blocks
        mark[0] = time.perf_counter()  # the reduction above is not charged to the next window

    rec = WindowRecorder(min(window_steps, max(steps, 1)), on_window)
    try:
        wall = simulate(scenario, rec, progress=progress)
        rec.flush()
    finally:
        if started_tracing:
            tracemalloc.stop()
    duration = steps * dt
    fitted = windows[skip_windows:] if len(windows) > skip_windows else windows[-1:]
    t_end = np.array([w.t_end_s for w in fitted])
    memory = fit_growth(t_end, np.array([w.rss_mib for w in fitted]), duration)
    step_median = fit_growth(t_end, np.array([w.step_median_us for w in fitted]), duration)
    failures = sum(w.failures for w in windows)
    result = SoakResult(
        scenario=scenario.name, formulation=scenario.formulation, solver=scenario.solver,
        duration_s=duration, window_s=window_steps * dt, steps=steps, wall_s=wall,
        rss_before_mib=rss0, windows=windows, skip_windows=skip_windows, memory=memory,
        step_median=step_median, step_p50_run_us=hist.quantile(0.5),
        step_p99_run_us=hist.quantile(0.99), failures=failures, limits=limits,
        tracemalloc=trace_heap)
    result.checks = check(result)
    return result


def check(result: SoakResult) -> dict[str, tuple[float, float, bool]]:
    """Each limit of ``result.limits``: (value, limit, holds); a nan value fails."""
    lim = result.limits

    def below(value: float, limit: float) -> tuple[float, float, bool]:
        return (value, limit, bool(math.isfinite(value) and value <= limit))

    return {
        "memory_growth_mib": below(result.memory.over_run, lim.max_memory_growth_mib),
        "step_median_drift": below(result.step_median.relative, lim.max_step_drift),
        "solver_failures": below(float(result.failures), float(lim.max_failures)),
    }


# ---------------------------------------------------------------------------- reporting
def _f(value: float | None, spec: str = ".1f") -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return format(value, spec)


def window_table(result: SoakResult) -> str:
    """One row per window: time, RSS, heap blocks, step p50/p99/max, failures, tracking, rtf."""
    tracked = result.tracked
    header = ["window", "t [s]", "RSS [MiB]", "heap blocks", "p50 [µs]", "p99 [µs]",
              "max [µs]", "fail", *tracked, "rtf"]
    if result.tracemalloc:
        header.insert(4, "heap [MiB]")
    rows = []
    for w in result.windows:
        row = [str(w.index) + ("*" if w.index < result.skip_windows else ""),
               f"{w.t_end_s:.0f}", _f(w.rss_mib, ".2f"), str(w.heap_blocks),
               _f(w.step_median_us, ".0f"), _f(w.step_p99_us, ".0f"), _f(w.step_max_us, ".0f"),
               str(w.failures), *(_f(w.metrics.get(m), ".4g") for m in tracked),
               _f((w.t_end_s - w.t_start_s) / w.wall_s if w.wall_s > 0 else None, ".2f")]
        if result.tracemalloc:
            row.insert(4, _f(w.heap_mib, ".2f"))
        rows.append(row)
    return table(rows, header)


def summary(result: SoakResult) -> str:
    """Memory and step-time growth, run-wide quantiles, failures and each limit's verdict."""
    m, s = result.memory, result.step_median
    lines = [
        f"windows of {result.window_s:g} s; * = left out of the fits (warm-up); "
        f"RSS before the loop {result.rss_before_mib:.2f} MiB",
        f"memory  RSS {m.first:.2f} → {m.last:.2f} MiB (first → last fitted window, "
        f"{100 * m.relative_first_last:+.2f} %); fit {m.slope_per_min:+.4f} MiB/min, "
        f"{m.over_run:+.3f} MiB over {result.duration_s:g} s",
        f"step    median {s.first:.0f} → {s.last:.0f} µs ({100 * s.relative_first_last:+.1f} %); "
        f"fit {s.slope_per_min:+.3f} µs/min, {100 * s.relative:+.2f} % over the run",
        f"run     step p50 {result.step_p50_run_us:.0f} µs, p99 {result.step_p99_run_us:.0f} µs, "
        f"max {max((w.step_max_us for w in result.windows), default=math.nan):.0f} µs; "
        f"{result.failures} solver failures; {result.duration_s:g} s simulated in "
        f"{result.wall_s:.0f} s (×{result.duration_s / result.wall_s:.2f} real time)",
    ]
    units = {"memory_growth_mib": (" MiB", 1.0, ".3f"),
             "step_median_drift": (" %", 100.0, ".2f"), "solver_failures": ("", 1.0, ".0f")}
    for name, (value, limit, ok) in result.checks.items():
        unit, scale, spec = units[name]
        lines.append(f"check   {name} = {_f(value * scale, spec)}{unit} <= "
                     f"{_f(limit * scale, spec)}{unit}: {'PASS' if ok else 'FAIL'}")
    lines.append(f"{result.scenario}: {'PASS' if result.passed else 'FAIL'}")
    return "\n".join(lines)


def to_json(result: SoakResult) -> dict[str, Any]:
    data = asdict(result)
    data["checks"] = {k: {"value": v, "limit": lim, "passed": ok}
                      for k, (v, lim, ok) in result.checks.items()}
    data["passed"] = result.passed
    return data


def write_json(results: list[SoakResult], path: Path, argv: list[str] | None = None) -> None:
    """``{"machine", "command", "passed", "scenarios": [result with its windows]}``; NaN → null."""
    from wbc.bench import machine_description

    def clean(x: Any) -> Any:
        if isinstance(x, float) and not math.isfinite(x):
            return None
        if isinstance(x, dict):
            return {k: clean(v) for k, v in x.items()}
        if isinstance(x, list | tuple):
            return [clean(v) for v in x]
        return x

    data = {"machine": machine_description(), "command": argv or sys.argv,
            "passed": all(r.passed for r in results),
            "scenarios": [to_json(r) for r in results]}
    Path(path).write_text(json.dumps(clean(data), indent=2))
