"""The ``wbc`` command line: run, check, validate and list scenarios and task stacks.

Exit codes (every command):

- 0: everything ran and every threshold (``expect:``) held, or every file is valid;
- 1: some threshold failed (``run``, ``check``);
- 2: bad input: a `ConfigError` (file, line, key path, what was found, what is allowed), a
  missing file, an unknown option value. The one-line message goes to stderr, never a traceback.

``wbc check`` and the regression tests (tests/test_regression.py) run a scenario through the
same function, `run_case`, so a scenario passes in CI exactly when it passes on the command line.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from wbc.config import (
    SCENARIO_KEYS,
    ConfigError,
    check_stack,
    load_scenario,
    load_stack,
    root,
    scenario_variants,
)
from wbc.resources import data_root
from wbc.scenario import RunResult, Scenario, run

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2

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
                             duration, seed, quick=quick)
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
    """Expectations first (metric | value | threshold | PASS/FAIL), then every other metric."""
    rows = []
    for c in result.checks:
        rows.append([c.expectation.metric, fmt(c.value), c.expectation.describe(),
                     "PASS" if c.passed else "FAIL"])
    checked = {c.expectation.metric for c in result.checks}
    for name, value in result.metrics.items():
        if name not in checked:
            rows.append([name, fmt(value), "", ""])
    return table(rows, ["metric", "value", "threshold", "result"])


# ---------------------------------------------------------------------------- commands
def _progress_for(name: str, duration: float, quiet: bool) -> Progress | None:
    p = Progress(name, duration)
    return p if p.enabled and not quiet else None


def cmd_run(args: argparse.Namespace) -> int:
    paths = [Path(p) for p in args.scenarios]
    todo: list[tuple[Path, str | None]] = []
    for p in paths:
        if args.all_variants:
            todo.extend(cases([p]))
        elif args.variant:
            todo.append((p, args.variant))
        else:
            scenario_variants(p)  # validates the file's top level early
            todo.append((p, None))
    many = len(todo) > 1
    outcomes = []
    for path, variant in todo:
        name = case_name(path, variant)
        bar = None
        if not args.quiet and sys.stderr.isatty():
            bar = Progress(name, args.duration or _duration_hint(path))
        out = run_case(
            path, variant, settings=args.set or [], formulation=args.formulation,
            solver=args.solver, duration=args.duration, seed=args.seed,
            rrd=_numbered(args.rrd, name, many), plot=_numbered(args.plot, name, many),
            log_rate_hz=args.log_rate, progress=bar)
        if bar:
            bar.done()
        outcomes.append(out)
        r = out.result
        if not args.quiet:
            print(f"{name}: {out.scenario.description}" if out.scenario.description else name)
            print(f"formulation {r.formulation}, solver {r.solver}, seed {r.seed}, "
                  f"{r.duration:g} s simulated in {r.wall_time_s:.2f} s "
                  f"(×{r.real_time_factor:.2f} real time)")
            if out.log_wall_s:
                print(f"recording: {out.log_wall_s:.2f} s "
                      f"({100 * out.log_wall_s / r.wall_time_s:.1f} % of the run)")
            print(metrics_table(r))
            print(f"{name}: {'PASS' if r.passed else 'FAIL'}")
            if many:
                print()
    if args.out:
        from wbc.results import write_results

        write_results(Path(args.out), outcomes, argv=sys.argv)
    return EXIT_OK if all(o.result.passed for o in outcomes) else EXIT_FAILED


def _duration_hint(path: Path, quick: bool = False) -> float:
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


def _numbered(path: str | None, name: str, many: bool) -> Path | None:
    """With several runs, ``run.rrd`` becomes ``run.<scenario[variant]>.rrd``."""
    if path is None:
        return None
    p = Path(path)
    return p.with_name(f"{p.stem}.{name}{p.suffix}") if many else p


def cmd_check(args: argparse.Namespace) -> int:
    paths = [Path(p) for p in args.scenarios] or scenario_files()
    if not paths:
        raise ConfigError(project_root() / "scenarios", None, "", "no scenario files found")
    rows, failed, outcomes = [], 0, []
    for path, variant in cases(paths):
        name = case_name(path, variant)
        bar = _progress_for(name, _duration_hint(path, args.quick), args.quiet)
        out = run_case(path, variant, quick=args.quick, progress=bar)
        if bar:
            bar.done()
        outcomes.append(out)
        r = out.result
        bad = [c.expectation.metric for c in r.checks if not c.passed]
        failed += bool(bad)
        rows.append([name, r.formulation, "PASS" if not bad else "FAIL",
                     ", ".join(bad) or "-", f"{out.total_wall_s:.1f}",
                     f"{r.real_time_factor:.2f}"])
        if not args.quiet:
            print(f"{name}: {'PASS' if not bad else 'FAIL ' + ', '.join(bad)}", file=sys.stderr)
    print(table(rows, ["scenario", "formulation", "result", "failed metrics", "wall [s]",
                       "real-time factor"]))
    print(f"{len(rows) - failed}/{len(rows)} passed")
    if args.out:
        from wbc.results import write_results

        write_results(Path(args.out), outcomes, argv=sys.argv)
    return EXIT_FAILED if failed else EXIT_OK


def file_kind(path: Path) -> str:
    """'stack' or 'scenario', by content: a scenario names a robot, a stack lists tasks."""
    doc = root(Path(path))
    data = doc.value
    if not isinstance(data, dict):
        raise doc.fail("a mapping: a scenario (robot, stack, duration, …) or a task stack "
                       "(description, tasks)")
    if "tasks" in data and not set(data) & (SCENARIO_KEYS - {"description"}):
        return "stack"
    return "scenario"


def validate_file(path: Path) -> str:
    """Check a stack or scenario file (every variant built, nothing run); the OK line.

    Raises `ConfigError` on the first mistake.
    """
    path = Path(path)
    if file_kind(path) == "stack":
        tasks = check_stack(path)
        return f"{path}: OK (stack, {len(tasks)} tasks)"
    variants = scenario_variants(path)
    load_scenario(path)
    for v in variants:
        load_scenario(path, v)
    extra = f" + {len(variants)} variant{'s' * (len(variants) != 1)}" if variants else ""
    return f"{path}: OK (scenario{extra})"


def cmd_validate(args: argparse.Namespace) -> int:
    code = EXIT_OK
    for f in args.files:
        try:
            print(validate_file(Path(f)))
        except ConfigError as exc:
            print(f"error: {exc}", file=sys.stderr)
            code = EXIT_BAD_INPUT
    return code


def describe_file(path: Path) -> str:
    try:
        data = root(path).value
        text = data.get("description", "") if isinstance(data, dict) else ""
        return str(text).strip().splitlines()[0] if text else ""
    except ConfigError as exc:
        return f"(invalid: {exc})"


def cmd_list(args: argparse.Namespace) -> int:
    base = project_root()
    rows = []
    for p in scenario_files(base):
        try:
            variants = scenario_variants(p)
        except ConfigError:
            variants = []
        name = p.stem + (f" [{', '.join(variants)}]" if variants else "")
        rows.append(["scenario", name, describe_file(p)])
    for p in stack_files(base):
        try:
            description, _ = load_stack(p)
        except ConfigError as exc:
            description = f"(invalid: {exc})"
        rows.append(["stack", p.stem, description])
    print(table(rows, ["kind", "name", "description"]))
    return EXIT_OK


def cmd_soak(args: argparse.Namespace) -> int:
    """`wbc soak`: long runs in windows; per scenario a window table and the growth checks."""
    from wbc import soak

    if args.duration <= 0 or args.window <= 0 or args.skip_windows < 0:
        print("error: --duration and --window must be > 0, --skip-windows >= 0",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    paths = [Path(p) for p in args.scenarios] or [project_root() / s
                                                  for s in soak.DEFAULT_SCENARIOS]
    limits = soak.SoakLimits(args.max_memory_growth, args.max_step_drift / 100.0,
                             args.max_failures)
    results = []
    for path in paths:
        name = case_name(path, args.variant)
        scenario = load_scenario(path, args.variant, duration=args.duration)
        bar = _progress_for(name, args.duration, args.quiet)
        r = soak.soak(scenario, args.window, limits, args.skip_windows, args.tracemalloc, bar)
        if bar:
            bar.done()
        results.append(r)
        print(f"{name}: soak, formulation {r.formulation}, solver {r.solver}, "
              f"{r.duration_s:g} s simulated in windows of {r.window_s:g} s")
        if not args.quiet:
            print(soak.window_table(r))
        print(soak.summary(r))
        print()
        if args.out:  # after each scenario: a long run's finished part survives an interrupt
            soak.write_json(results, Path(args.out), argv=sys.argv)
    return EXIT_OK if all(r.passed for r in results) else EXIT_FAILED


# ---------------------------------------------------------------------------- argparse
class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # exit 2 with one line, like every other bad input
        self.print_usage(sys.stderr)
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="wbc", description="Whole-body control scenarios: run, check, "
                     "validate, list. Exit codes: 0 pass, 1 a threshold failed, 2 bad input.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("run", help="run scenarios headless and print their metrics",
                       description="Run scenario files; a table of every metric beside its "
                       "threshold at the end. A file with variants runs its base unless "
                       "--variant or --all-variants.")
    p.add_argument("scenarios", nargs="+", metavar="SCENARIO.yaml")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--variant", metavar="V", help="run this variant of the scenario")
    g.add_argument("--all-variants", action="store_true", help="run the base and every variant")
    p.add_argument("--formulation", metavar="F", help="weighted, hierarchical or osc")
    p.add_argument("--solver", metavar="S", help="QP solver (proxsuite or a qpsolvers name)")
    p.add_argument("--duration", type=float, metavar="T", help="simulated time [s]")
    p.add_argument("--seed", type=int, metavar="N")
    p.add_argument("--set", action="append", metavar="KEY.PATH=VALUE",
                   help="override a value of the scenario (YAML value), repeatable, e.g. "
                   "--set references.tool.radius=0.05")
    p.add_argument("--out", metavar="results.json", help="write the results as JSON")
    p.add_argument("--rrd", metavar="run.rrd", help="write a rerun recording")
    p.add_argument("--log-rate", type=float, default=50.0, metavar="HZ",
                   help="recording rate of --rrd [Hz] (default 50)")
    p.add_argument("--plot", metavar="plot.png", help="write a PNG of the key time series")
    p.add_argument("-q", "--quiet", action="store_true", help="no table, no progress")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("check", help="regression suite: every scenario and variant",
                       description="Run every scenario in scenarios/ (or the given files) and "
                       "all their variants; summary table; exit 1 on any failed threshold.")
    p.add_argument("scenarios", nargs="*", metavar="SCENARIO.yaml")
    p.add_argument("--quick", action="store_true",
                   help="use each scenario's regression duration (regression: {duration: T})")
    p.add_argument("--out", metavar="results.json", help="write all results as JSON")
    p.add_argument("-q", "--quiet", action="store_true", help="summary table only")
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("validate", help="check stack or scenario files without running them",
                       description="Build each file (and every variant of a scenario) "
                       "without running; OK per file, or the first error per file (exit 2).")
    p.add_argument("files", nargs="+", metavar="FILE")
    p.set_defaults(func=cmd_validate)

    p = sub.add_parser("list", help="the scenarios and task stacks, with descriptions",
                       description="List scenarios/*.yaml and tasks/*.yaml of the project.")
    p.set_defaults(func=cmd_list)

    p = sub.add_parser("soak", help="long runs: memory and step time flat over time",
                       description="Run scenarios (default wam_circle and biped_stand) for a "
                       "long simulated time in windows, keeping no per-step series; per window "
                       "RSS, step time p50/p99, failures, tracking; linear growth fits and "
                       "pass/fail limits. See wbc/soak.py.")
    p.add_argument("scenarios", nargs="*", metavar="SCENARIO.yaml")
    p.add_argument("--variant", metavar="V", help="soak this variant of each scenario")
    p.add_argument("--duration", type=float, default=600.0, metavar="S",
                   help="simulated time per scenario [s] (default 600)")
    p.add_argument("--window", type=float, default=10.0, metavar="S",
                   help="simulated time per window [s] (default 10)")
    p.add_argument("--skip-windows", type=int, default=1, metavar="N",
                   help="warm-up windows left out of the fits (default 1)")
    p.add_argument("--max-memory-growth", type=float, default=5.0, metavar="MIB",
                   help="limit on the fitted RSS growth over the run [MiB] (default 5)")
    p.add_argument("--max-step-drift", type=float, default=10.0, metavar="PCT",
                   help="limit on the fitted drift of the median step time [%%] (default 10)")
    p.add_argument("--max-failures", type=int, default=0, metavar="N",
                   help="limit on solver failures in the run (default 0)")
    p.add_argument("--tracemalloc", action="store_true",
                   help="also trace the Python heap (slows the controller about 4x)")
    p.add_argument("--out", metavar="soak.json", help="write the results with every window")
    p.add_argument("-q", "--quiet", action="store_true", help="no window table, no progress")
    p.set_defaults(func=cmd_soak)

    from wbc import bench

    p = sub.add_parser("bench", help="controller time per step, phase by phase",
                       description=bench.__doc__.split("\n\n")[0] + " See wbc/bench.py.")
    bench.add_arguments(p)
    p.set_defaults(func=bench.main)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:  # an output file that cannot be written, …
        print(f"error: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
