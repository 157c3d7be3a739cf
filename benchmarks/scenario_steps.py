#!/usr/bin/env python3
"""The controller step of every scenario case on the backend that runs it fastest.

Each scenario and variant (``wbc check``'s cases) runs with ``controller.backend=compiled``
set; a case whose stack the kernel does not compile (its ``NotCompilableError`` reaches the
loader as a `ConfigError`) runs as written, on the Python path, and the table says so. Per
case: the backend, the thresholds' verdict, the scenario runner's step time (median, p99 and
max of ``controller.step_*_us``: wall time of `Controller.step`, not a benchmark's isolated
loop) and the real-time factor of the whole run. Exit 1 when a threshold fails.

Usage (from the repository root, the wbc venv)::

    .venv/bin/python benchmarks/scenario_steps.py            # every case, full durations
    .venv/bin/python benchmarks/scenario_steps.py --quick scenarios/biped_foot_lift.yaml
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from wbc.cases import case_name, cases, run_case, scenario_files
from wbc.config import ConfigError

COMPILED = "controller.backend=compiled"


def measure(paths: list[Path], quick: bool = False) -> list[dict]:
    """One row per case: name, backend, passed, failed metrics, p50/p99/max [µs], RTF."""
    rows = []
    for path, variant in cases(paths):
        try:
            outcome, backend = run_case(path, variant, settings=[COMPILED], quick=quick), \
                "compiled"
        except ConfigError as exc:
            if "the compiled backend does not implement" not in str(exc):
                raise
            outcome, backend = run_case(path, variant, quick=quick), "python"
        result, metrics = outcome.result, outcome.result.metrics
        rows.append({"case": case_name(path, variant), "backend": backend,
                     "passed": result.passed,
                     "failed": [c.expectation.metric for c in result.checks if not c.passed],
                     "p50": metrics["controller.step_median_us"],
                     "p99": metrics["controller.step_p99_us"],
                     "max": metrics["controller.step_max_us"],
                     "rtf": result.real_time_factor})
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenarios", nargs="*", metavar="SCENARIO.yaml")
    parser.add_argument("--quick", action="store_true",
                        help="each scenario's regression duration")
    args = parser.parse_args(argv)
    rows = measure([Path(p) for p in args.scenarios] or scenario_files(), args.quick)
    print(f"{'case':48s} {'backend':8s} {'result':6s} {'p50 µs':>8s} {'p99 µs':>8s} "
          f"{'max µs':>8s} {'RTF':>6s}")
    for r in rows:
        verdict = "PASS" if r["passed"] else "FAIL"
        print(f"{r['case']:48s} {r['backend']:8s} {verdict:6s} {r['p50']:8.1f} {r['p99']:8.1f} "
              f"{r['max']:8.0f} {r['rtf']:6.2f} {' '.join(r['failed'])}")
    for backend in ("compiled", "python"):
        mine = [r for r in rows if r["backend"] == backend]
        if mine:
            worst = max(mine, key=lambda r: r["p99"])
            print(f"# {backend}: {len(mine)} cases, largest p99 {worst['p99']:.1f} µs "
                  f"({worst['case']})")
    print(f"# {sum(r['passed'] for r in rows)}/{len(rows)} passed")
    return 0 if all(r["passed"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
