"""Scenario cases as the commands run them: finding the files, running one case, checking many.

One place below the command line (`wbc.cli`) and the commands that run cases of their own
(`wbc.soak`, `wbc.sweep`), so that none of them imports another: a case is a scenario file and
one of its variants (``None``: the base), run by `run_case`. ``wbc check``, ``wbc sweep`` and the
regression tests (tests/test_regression.py) run a case through that one function, so a scenario
passes in CI exactly when it passes on the command line. Plus the plain-text tables and the
progress lines the commands print.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from wbc.config import MAX_RECORDED_STEPS, ConfigError, load_scenario, root, scenario_variants
from wbc.resources import data_root
from wbc.scenario import RunResult, Scenario, run

#: metrics measured in wall time: they differ between identical runs
TIMING_METRICS = ("controller.step_median_us", "controller.step_p99_us", "controller.step_max_us")

# ---------------------------------------------------------------------------- finding files
def project_root(start: Path | None = None) -> Path:
    """The directory with ``scenarios/``: the current directory or a parent, else the files
    shipped with wbc (`wbc.resources.data_root`)."""
    start = (start or Path.cwd()).resolve()
    for directory in [start, *start.parents]:
        if (directory / "scenarios").is_dir():
            return directory
    return data_root()


def scenario_files(base: Path | None = None) -> list[Path]:
    return sorted((base or project_root()).glob("scenarios/*.yaml"))


def stack_files(base: Path | None = None) -> list[Path]:
    return sorted((base or project_root()).glob("tasks/*.yaml"))


def cases(paths: Sequence[Path]) -> list[tuple[Path, str | None]]:
    """(file, variant) for the base of every scenario file and each of its variants."""
    out: list[tuple[Path, str | None]] = []
    for p in paths:
        out.append((Path(p), None))
        out.extend((Path(p), v) for v in scenario_variants(Path(p)))
    return out


def case_name(path: Path, variant: str | None) -> str:
    return path.stem + (f"[{variant}]" if variant else "")


# ---------------------------------------------------------------------------- running
@dataclass
class Outcome:
    path: Path
    variant: str | None
    scenario: Scenario
    result: RunResult
    #: wall time of the whole case: building, running, logging, plotting [s]
    total_wall_s: float
    log_wall_s: float = 0.0

    @property
    def name(self) -> str:
        return case_name(self.path, self.variant)


def run_case(path: Path, variant: str | None = None, *, settings: Sequence[str] = (),
             formulation: str | None = None, solver: str | None = None,
             duration: float | None = None, seed: int | None = None, quick: bool = False,
             rrd: Path | None = None, plot: Path | None = None,
             log_rate_hz: float = 50.0,
             progress: Callable[[float, float], None] | None = None) -> Outcome:
    """Build and run one scenario (variant), optionally recording it; used by run and check.

    ``quick`` shortens the run through the scenario's own ``regression: {duration}``.
    """
    wall0 = time.perf_counter()
    scenario = load_scenario(Path(path), variant, list(settings), formulation, solver,
                             duration, seed, quick=quick, max_steps=MAX_RECORDED_STEPS)
    logger = None
    if rrd is not None:
        from wbc.log import RerunLogger

        logger = RerunLogger(scenario, rate_hz=log_rate_hz)
    result = run(scenario, on_step=logger.on_step if logger else None, progress=progress)
    log_wall = 0.0
    if logger is not None:
        logger.finish(result, Path(rrd))
        log_wall = logger.wall_s
    if plot is not None:
        from wbc.plot import plot_result

        plot_result(scenario, result, Path(plot))
    return Outcome(Path(path), variant, scenario, result, time.perf_counter() - wall0, log_wall)


class Progress:
    """``t = 1.20 / 6.00 s  ×1.03 real time`` on one line of a terminal; silent otherwise."""

    def __init__(self, name: str, duration: float, stream: TextIO = sys.stderr) -> None:
        self.name, self.duration, self.stream = name, duration, stream
        self.enabled = stream.isatty()
        self._last = 0.0

    def __call__(self, t: float, wall: float) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self._last < 0.1 and t < self.duration - 1e-9:
            return
        self._last = now
        width = 24
        frac = min(1.0, t / self.duration) if self.duration > 0 else 1.0
        bar = "#" * round(frac * width) + "-" * (width - round(frac * width))
        rtf = t / wall if wall > 0 else math.inf
        self.stream.write(f"\r{self.name} [{bar}] t = {t:6.2f} / {self.duration:.2f} s  "
                          f"×{rtf:5.2f} real time ")
        self.stream.flush()

    def done(self) -> None:
        if self.enabled:
            self.stream.write("\r\033[K")
            self.stream.flush()


# ---------------------------------------------------------------------------- tables
def fmt(value: float | None) -> str:
    if value is None:
        return "-"
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if value == int(value) and abs(value) < 1e9:
        return f"{int(value)}"
    return f"{value:.4g}"


def table(rows: list[list[str]], header: list[str]) -> str:
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    line = lambda r: "  ".join(str(c).ljust(w) for c, w in zip(r, widths, strict=True)).rstrip()  # noqa: E731
    return "\n".join([line(header), line(["-" * w for w in widths]), *map(line, rows)])


def metrics_table(result: RunResult) -> str:
    """Expectations first (metric | value | threshold | PASS/FAIL), then every other metric
    (of the fallbacks by kind, those taken)."""
    rows = []
    for c in result.checks:
        rows.append([c.expectation.metric, fmt(c.value), c.expectation.describe(),
                     "PASS" if c.passed else "FAIL"])
    checked = {c.expectation.metric for c in result.checks}
    for name, value in result.metrics.items():
        if name in checked or (name.startswith("fallbacks.") and name != "fallbacks.total"
                               and value == 0):
            continue
        rows.append([name, fmt(value), "", ""])
    return table(rows, ["metric", "value", "threshold", "result"])



def duration_hint(path: Path, quick: bool = False) -> float:
    """The simulated time a run will take, for the progress bar only."""
    try:
        data = root(path).value
        d = data.get("duration", 1.0)
        reg = data.get("regression")
        if quick and isinstance(reg, dict) and isinstance(reg.get("duration"), int | float):
            d = reg["duration"]
        return float(d) if isinstance(d, int | float) else 1.0
    except (ConfigError, AttributeError):
        return 1.0



class CaseCounter:
    """``[k/N] name: PASS  elapsed 1:02, ETA 3:10`` per finished case, on any stream.

    ETA = elapsed / k · (N − k): the mean wall time per finished case (with all workers busy)
    times the cases left.
    """

    def __init__(self, total: int, stream: TextIO = sys.stderr, done: int = 0) -> None:
        self.total, self.stream, self.done = total, stream, done
        self._start_done = done
        self._wall0 = time.perf_counter()

    def tick(self, name: str, status: str) -> None:
        self.done += 1
        elapsed = time.perf_counter() - self._wall0
        ran = self.done - self._start_done
        eta = elapsed / ran * max(0, self.total - self.done) if ran else math.nan
        self.stream.write(f"[{self.done}/{self.total}] {name}: {status}  elapsed "
                          f"{_clock(elapsed)}, ETA {_clock(eta)}\n")
        self.stream.flush()


def _clock(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    m, s = divmod(round(seconds), 60)
    return f"{m // 60}:{m % 60:02d}:{s:02d}" if m >= 60 else f"{m}:{s:02d}"


def check_record(path: Path, variant: str | None, quick: bool = False,
                 duration: float | None = None, plot: Path | None = None,
                 progress: Callable[[float, float], None] | None = None,
                 settings: Sequence[str] = ()) -> dict:
    """One case of ``wbc check`` (or ``wbc sweep``) as its results record (`run_record`).

    Plus ``total_wall_s`` (building, running, plotting) and, with ``plot``, the PNG's path
    under ``plot``. The one function of a case in the sequential and the parallel check and
    in a sweep; ``settings`` are ``--set`` strings, as `run_case`'s.
    """
    from wbc.results import run_record

    out = run_case(path, variant, settings=settings, quick=quick, duration=duration, plot=plot,
                   progress=progress)
    record = run_record(out)
    record["total_wall_s"] = out.total_wall_s
    if plot is not None:
        record["plot"] = str(plot)
    return record


def check_cases(todo: Sequence[tuple[Path, str | None]], jobs: int = 1, *, quick: bool = False,
                duration: float | None = None, plot_dir: Path | None = None,
                on_done: Callable[[dict], None] | None = None,
                bar: bool = False) -> list[dict]:
    """The records of every case in ``todo``, in its order, by `check_record`.

    ``jobs`` > 1: in a pool of that many processes (spawned, so each imports wbc afresh), the
    cases with the longest simulated time submitted first so that the last ones to finish are
    short; ``on_done(record)`` as each finishes. ``bar``: the per-step progress bar (sequential
    runs on a terminal only).
    """
    plots = [None if plot_dir is None else Path(plot_dir) / f"{case_name(p, v)}.png"
             for p, v in todo]
    records: list[dict | None] = [None] * len(todo)
    if jobs <= 1 or len(todo) <= 1:
        for i, (path, variant) in enumerate(todo):
            progress = Progress(case_name(path, variant),
                                duration or duration_hint(path, quick)) if bar else None
            records[i] = check_record(path, variant, quick, duration, plots[i], progress)
            if progress:
                progress.done()
            if on_done:
                on_done(records[i])
        return records  # type: ignore[return-value]
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    order = sorted(range(len(todo)), key=lambda i: -(duration or duration_hint(todo[i][0],
                                                                               quick)))
    with ProcessPoolExecutor(max_workers=min(jobs, len(todo)),
                             mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {pool.submit(check_record, todo[i][0], todo[i][1], quick, duration,
                               plots[i]): i for i in order}
        try:
            for future in as_completed(futures):
                records[futures[future]] = future.result()
                if on_done:
                    on_done(records[futures[future]])
        except BaseException:
            for future in futures:
                future.cancel()
            raise
    return records  # type: ignore[return-value]


def check_row(record: dict) -> list[str]:
    """The summary-table row of one check record."""
    bad = [e["metric"] for e in record["expectations"] if not e["passed"]]
    rtf = record["real_time_factor"]
    return [record["name"], record["formulation"], "PASS" if not bad else "FAIL",
            ", ".join(bad) or "-", f"{record['total_wall_s']:.1f}",
            f"{rtf:.2f}" if rtf is not None else "inf"]


CHECK_HEADER = ["scenario", "formulation", "result", "failed metrics", "wall [s]",
                "real-time factor"]


