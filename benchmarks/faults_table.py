#!/usr/bin/env python3
"""The fault table of docs/faults.md: every case of the fault matrices, run and summarised.

Each scenario file ``scenarios/faults_*.yaml`` and each of its variants (one fault each, see
`wbc.faults`) runs for its full duration; per case: the fault (type, joint or sensor, severity),
the events the controller's sensor monitor raised (`wbc.monitor`) and their response, the
detection latency (first event after the fault's start), the worst deviation of the tracking
error the file's ``fault_recovery`` metric follows (truth: the plant's state), its recovery time
after the fault's end, and the thresholds' verdict. The table replaces the block between the
``<!-- faults_table -->`` markers of docs/faults.md (``--print``: stdout only). Exit 1 when a
threshold fails.

Usage (from the repository root, the wbc venv)::

    .venv/bin/python benchmarks/faults_table.py            # runs 48 cases, rewrites the table
    .venv/bin/python benchmarks/faults_table.py --print scenarios/faults_biped.yaml
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from wbc.cases import case_name, cases, run_case
from wbc.monitor import EVENTS, RESPONSES

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "faults.md"
BEGIN, END = "<!-- faults_table -->", "<!-- /faults_table -->"
#: the fault_recovery metric each matrix is summarised by: its name, what it follows, unit
ERRORS = {"faults_wam_circle": ("recovery", "tool position", 1e3, "mm"),
          "faults_wam_wall_push": ("force_recovery", "normal force", 1.0, "N"),
          "faults_biped": ("recovery", "CoM position", 1e3, "mm")}


def describe(fault) -> str:
    """The fault type, its joint or sensor, and its severity."""
    where = fault.joint or fault.sensor or ""
    if fault.type == "encoder_spike":
        severity = f"{fault.offset:g} rad, 1 sample"
    elif fault.type == "actuator_weak":
        severity = f"{fault.fraction:g} of τ, {fault.duration * 1e3:g} ms"
    elif fault.type == "actuator_saturation":
        severity = f"±{fault.limit:g} N·m, {fault.duration * 1e3:g} ms"
    else:
        severity = f"{fault.duration * 1e3:g} ms"
    return f"`{fault.type}` {where} ({severity})".replace("  ", " ")


def rows(paths: list[Path]) -> tuple[list[str], bool]:
    lines, passed = [], True
    for path, variant in cases(paths):
        outcome = run_case(path, variant)
        result, m = outcome.result, outcome.result.metrics
        passed &= result.passed
        metric, what, scale, unit = ERRORS.get(path.stem, ("recovery", "error", 1.0, ""))
        raised = [f"{e} ({int(m[f'events.{e}'])})" for e in EVENTS if m.get(f"events.{e}")]
        responses = sorted({RESPONSES[e] for e in EVENTS if m.get(f"events.{e}")})
        failed = [c.expectation.metric for c in result.checks if not c.passed]
        lines.append(" | ".join([
            f"| `{case_name(path, variant)}`",
            "; ".join(describe(f) for f in outcome.scenario.plant.faults),
            ", ".join(raised) or "none",
            f"{m.get('faults.detection_latency_ms', float('nan')):.0f} ms",
            "; ".join(responses) or "-",
            f"{m.get(f'{metric}.worst', float('nan')) * scale:.2f} {unit} ({what})",
            f"{m.get(f'{metric}.recovery_s', float('nan')):.3f} s",
            "pass |" if result.passed else f"FAIL: {', '.join(failed)} |",
        ]))
        print(lines[-1], file=sys.stderr, flush=True)
    return lines, passed


def table(paths: list[Path]) -> tuple[str, bool]:
    head = ["| case | fault | events (steps) | detection latency | response | "
            "worst deviation | recovery time | thresholds |",
            "|---|---|---|---|---|---|---|---|"]
    body, passed = rows(paths)
    return "\n".join(head + body), passed


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="*", type=Path,
                        help="fault scenario files (default: scenarios/faults_*.yaml)")
    parser.add_argument("--print", action="store_true", help="print only; leave the doc")
    args = parser.parse_args(argv)
    paths = args.paths or sorted((ROOT / "scenarios").glob("faults_*.yaml"))
    text, passed = table(paths)
    if args.print:
        print(text)
    else:
        doc = DOC.read_text()
        start, stop = doc.index(BEGIN) + len(BEGIN), doc.index(END)
        DOC.write_text(doc[:start] + "\n" + text + "\n" + doc[stop:])
        print(f"wrote {DOC.relative_to(ROOT)} ({len(text.splitlines()) - 2} cases)")
    return 0 if passed else 1


if __name__ == "__main__":
    sys.exit(main())
