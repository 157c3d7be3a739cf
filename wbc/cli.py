"""The ``wbc`` command line: run, check, validate and list scenarios and task stacks.

Exit codes (every command):

- 0: everything ran and every threshold (``expect:``) held, or every file is valid;
- 1: some threshold failed (``run``, ``check``);
- 2: bad input: a `ConfigError` (file, line, key path, what was found, what is allowed), a
  missing file, an unknown option value. The one-line message goes to stderr, never a traceback.
- 3: an internal error (a bug in wbc, not in the input): one line asking for a report; the
  traceback with ``--traceback`` or ``WBC_TRACEBACK=1``.

``wbc check`` and the regression tests (tests/test_regression.py) run a scenario through the
same function, `wbc.cases.run_case`, so a scenario passes in CI exactly when it passes on the
command line.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from wbc.cases import (
    CHECK_HEADER,
    CaseCounter,
    Progress,
    case_name,
    cases,
    check_cases,
    check_row,
    duration_hint,
    metrics_table,
    project_root,
    run_case,
    scenario_files,
    stack_files,
    table,
)
from wbc.config import (
    MAX_RECORDED_STEPS,
    SCENARIO_KEYS,
    ConfigError,
    check_stack,
    load_scenario,
    load_stack,
    root,
    scenario_variants,
)

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERNAL = 0, 1, 2, 3



# ---------------------------------------------------------------------------- commands
def _progress_for(name: str, duration: float, quiet: bool) -> Progress | None:
    p = Progress(name, duration)
    return p if p.enabled and not quiet else None


def rerun_disabled() -> bool:
    """True when the environment's ``RERUN`` (rerun's own switch) turns recording off."""
    return os.environ.get("RERUN", "").strip().lower() in ("off", "0", "false", "no")


def cmd_run(args: argparse.Namespace) -> int:
    paths = [Path(p) for p in args.scenarios]
    if not (math.isfinite(args.log_rate) and args.log_rate > 0):
        raise ConfigError("--log-rate", None, "", f"found {args.log_rate:g}; expected a "
                          "number of frames per second > 0 (at most one per control step is "
                          "recorded)")
    if args.quiet:  # nothing on the terminal but errors: the exit code (and --out) say it
        import logging
        import warnings

        logging.getLogger("wbc").setLevel(logging.CRITICAL + 1)
        warnings.simplefilter("ignore")
    todo: list[tuple[Path, str | None]] = []
    for p in paths:
        validate_file(p)  # every variant of the file, not only the one that runs
        if args.all_variants:
            todo.extend(cases([p]))
        elif args.variant:
            todo.append((p, args.variant))
        else:
            todo.append((p, None))
    rrd = args.rrd
    if rrd is not None and rerun_disabled():
        print(f"warning: RERUN={os.environ['RERUN']} in the environment turns rerun off: "
              f"--rrd {rrd} is not written (unset RERUN to record)", file=sys.stderr)
        rrd = None
    many = len(todo) > 1
    outcomes = []
    for path, variant in todo:
        name = case_name(path, variant)
        bar = None
        if not args.quiet and sys.stderr.isatty():
            bar = Progress(name, args.duration or duration_hint(path))
        out = run_case(
            path, variant, settings=args.set or [], formulation=args.formulation,
            solver=args.solver, duration=args.duration, seed=args.seed,
            rrd=_numbered(rrd, name, many), plot=_numbered(args.plot, name, many),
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
    if args.jobs is not None and args.jobs < 1:
        raise ConfigError("--jobs", None, "", f"found {args.jobs}; expected an integer >= 1")
    todo = cases(paths)
    counter = CaseCounter(len(todo))

    def done(record: dict) -> None:
        if not args.quiet:
            bad = [e["metric"] for e in record["expectations"] if not e["passed"]]
            counter.tick(record["name"], "PASS" if not bad else "FAIL " + ", ".join(bad))

    jobs = args.jobs or os.cpu_count() or 1
    report_dir = Path(args.report) if args.report else None
    records = check_cases(todo, jobs, quick=args.quick, on_done=done,
                          plot_dir=report_dir / "plots" if report_dir else None,
                          bar=jobs == 1 and not args.quiet and sys.stderr.isatty())
    rows = [check_row(r) for r in records]
    failed = sum(r[2] == "FAIL" for r in rows)
    print(table(rows, CHECK_HEADER))
    print(f"{len(rows) - failed}/{len(rows)} passed")
    if args.out or report_dir:
        from wbc.results import records_document, write_json

        doc = records_document(records, argv=sys.argv)
        if args.out:
            write_json(Path(args.out), doc)
        if report_dir:
            from wbc.report import write_report

            print(f"report: {write_report(doc, report_dir)}")
    return EXIT_FAILED if failed else EXIT_OK


def cmd_report(args: argparse.Namespace) -> int:
    from wbc.report import read_results, write_report

    print(f"report: {write_report(read_results(Path(args.results)), Path(args.out))}")
    return EXIT_OK


def file_kind(path: Path) -> str:
    """'stack', 'sweep' or 'scenario', by content: a scenario names a robot, a stack lists
    tasks, a sweep spec names a scenario and its axes."""
    doc = root(Path(path))
    data = doc.value
    if not isinstance(data, dict):
        raise doc.fail("a mapping: a scenario (robot, stack, duration, …), a task stack "
                       "(description, tasks) or a sweep spec (scenario, axes, …)")
    if "tasks" in data and not set(data) & (SCENARIO_KEYS - {"description"}):
        return "stack"
    if {"scenario", "axes"} <= set(data) and "robot" not in data:
        return "sweep"
    return "scenario"


def validate_file(path: Path) -> str:
    """Check a stack, scenario or sweep file; the OK line. Raises `ConfigError` on the first
    mistake. A sweep spec is read as `wbc sweep` reads it (its ``set`` templates evaluated on
    the first point) and the scenario it names is validated too.

    A scenario's base and every variant are built, every name resolved against the robot and
    the plant, and each dry-run for a few control steps (`wbc.config.load_scenario`'s
    ``dry_run``: metric providers see the plant, thresholds name metrics that exist).
    """
    path = Path(path)
    kind = file_kind(path)
    if kind == "stack":
        tasks = check_stack(path)
        return f"{path}: OK (stack, {len(tasks)} tasks)"
    if kind == "sweep":
        from wbc.sweep import load_spec

        spec = load_spec(path)
        validate_file(spec.scenario)
        axes = f"{len(spec.axes)} ax{'is' if len(spec.axes) == 1 else 'es'}"
        return f"{path}: OK (sweep of {spec.scenario.name}, {axes})"
    variants = scenario_variants(path)
    for v in [None, *variants]:
        load_scenario(path, v, max_steps=MAX_RECORDED_STEPS, dry_run=True)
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


def _fit(text: str, width: int) -> str:
    """``text`` cut to ``width`` characters (an ellipsis marks the cut)."""
    return text if len(text) <= width else text[:max(width - 1, 0)].rstrip() + "…"


def cmd_list(args: argparse.Namespace) -> int:
    """One line per scenario and stack (name, description cut to the terminal's width), the
    scenario's variants on wrapped lines below it."""
    import shutil
    import textwrap

    width = max(shutil.get_terminal_size((80, 24)).columns, 40)
    base = project_root()
    scenarios, stacks = scenario_files(base), stack_files(base)
    name_width = min(max((len(p.stem) for p in scenarios + stacks), default=0), width // 2)
    lines = []
    for title, paths in (("scenarios", scenarios), ("task stacks", stacks)):
        lines.append(f"{title}:")
        for p in paths:
            variants: list[str] = []
            if paths is scenarios:
                with contextlib.suppress(ConfigError):  # an invalid file: listed, no variants
                    variants = scenario_variants(p)
                description = describe_file(p)
            else:
                try:
                    description = load_stack(p)[0]
                except ConfigError as exc:
                    description = f"(invalid: {exc})"
            head = f"  {p.stem:<{name_width}}  "
            lines.append(head + _fit(" ".join(str(description).split()), width - len(head)))
            if variants:
                lines.extend(textwrap.wrap(", ".join(variants), width,
                                           initial_indent=" " * 4 + "variants: ",
                                           subsequent_indent=" " * 14))
    print("\n".join(lines))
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
                     "validate, list. Exit codes: 0 pass, 1 a threshold failed, 2 bad input, "
                     "3 internal error.")
    parser.add_argument("--traceback", action="store_true",
                        help="on an internal error (exit 3), print its traceback")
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
    p.add_argument("-j", "--jobs", type=int, metavar="N",
                   help="cases in parallel in N processes (default: every core, "
                   f"{os.cpu_count()} here); -j 1 runs them in this process")
    p.add_argument("--report", metavar="DIR",
                   help="write an HTML report (DIR/index.html, one plot per case)")
    p.add_argument("-q", "--quiet", action="store_true",
                   help="summary table only (no [k/N] progress lines)")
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

    from wbc import sweep

    p = sub.add_parser("sweep", help="cases over grids, random draws and bisections, on Ray",
                       description=sweep.__doc__.split("\n\n")[0] + " Spec format: "
                       "docs/configuration.md (Sweep spec); see wbc/sweep.py.")
    sweep.add_arguments(p)
    p.set_defaults(func=sweep.cmd_sweep)

    p = sub.add_parser("report", help="an HTML page of a check or sweep results file",
                       description="Write DIR/index.html: one self-contained page (no "
                       "network) of a results file of wbc check --out or wbc sweep.")
    p.add_argument("results", metavar="results.json")
    p.add_argument("-o", "--out", metavar="DIR", required=True, help="output directory")
    p.set_defaults(func=cmd_report)

    from wbc import identify

    p = sub.add_parser("identify", help="fit the robot's inertial parameters and friction",
                       description=identify.__doc__.split("\n\n")[0] + " See wbc/identify.py.")
    identify.add_arguments(p)
    p.set_defaults(func=identify.cmd_identify)

    from wbc import bench

    p = sub.add_parser("bench", help="controller time per step, phase by phase",
                       description=bench.__doc__.split("\n\n")[0] + " See wbc/bench.py.")
    bench.add_arguments(p)
    p.set_defaults(func=bench.main)
    return parser


#: where to report an internal error
ISSUES = "the wbc issue tracker"


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    traceback_wanted = args.traceback or os.environ.get("WBC_TRACEBACK", "") not in ("", "0")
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
    except Exception as exc:  # a bug in wbc, not a mistake of the input
        if traceback_wanted:
            import traceback

            traceback.print_exc()
        where = "" if traceback_wanted else " (--traceback or WBC_TRACEBACK=1 shows where)"
        print(f"internal error: {type(exc).__name__}: {exc}. This is a bug in wbc, not in "
              f"your input: please report it to {ISSUES} with the command and its files"
              f"{where}", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
