"""The results file of ``wbc run --out`` / ``wbc check --out``: JSON, schema ``wbc.results/1``.

The schema is documented in docs/configuration.md ("Results file"). Non-finite numbers (a
metric with no samples) are written as ``null``, so the file is strict JSON.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
import platform
from importlib import metadata
from pathlib import Path
from typing import Any

SCHEMA = "wbc.results/1"
PACKAGES = ("wbc", "numpy", "pin", "proxsuite", "qpsolvers", "mujoco", "rerun-sdk", "ray")


def _version(name: str) -> str | None:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def versions() -> dict[str, str | None]:
    """Installed versions of wbc and of the packages it runs on (None: not installed)."""
    out: dict[str, str | None] = {"python": platform.python_version()}
    for name in PACKAGES:
        out[name] = _version(name)
    return out


def solver_path(controller: Any, formulation: str, solver: str) -> dict[str, Any]:
    """How a run's steps were computed: the path its controller ran (``compiled``, else
    ``python`` with the reason in ``not_compiled``; the compiled step's fallbacks are taken
    inside it and counted as the Python path's), the formulation and QP solver (``qp``: the kernel's
    own exact path, or the solver named in Python solving the QPs it poses), the versions of the
    packages on that path, and for the compiled path the kernel's build (instruction set,
    compiler)."""
    packages = ["wbc", "pin", "proxsuite", "daqp"]
    if solver not in ("proxsuite", "daqp"):
        packages.append("qpsolvers")
    path: dict[str, Any] = {
        "backend": controller.path,
        "formulation": formulation,
        "solver": solver,
        "versions": {name: _version(name) for name in packages},
    }
    if controller.not_compiled is not None:
        path["not_compiled"] = controller.not_compiled
    if controller.compiled is not None:
        external = controller.compiled.external_solver
        path["qp"] = "kernel" if external is None else f"kernel-posed, solved by {external}"
        from wbc.compiled import kernel_module

        kernel = kernel_module()
        path["kernel"] = {"instruction_set": getattr(kernel, "instruction_set", None),
                          "compiler": getattr(kernel, "compiler", None)}
    return path


def _num(x: Any) -> float | None:
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def run_record(outcome: Any) -> dict[str, Any]:
    """One run (a `wbc.cases.Outcome`) as a JSON-ready mapping."""
    r, sc = outcome.result, outcome.scenario
    m = r.metrics
    return {
        "scenario": outcome.path.stem,
        "name": r.scenario,
        "file": str(outcome.path),
        "variant": outcome.variant,
        "description": sc.description,
        "formulation": r.formulation,
        "solver": r.solver,
        "seed": r.seed,
        "duration_s": r.duration,
        "steps": r.steps,
        "control_rate_hz": sc.settings.get("rate_hz"),
        "passed": r.passed,
        "metrics": {k: _num(v) for k, v in m.items()},
        "expectations": [
            {"metric": c.expectation.metric,
             "min": c.expectation.min, "max": c.expectation.max,
             "after_s": c.expectation.after_s,
             "value": _num(c.value), "passed": c.passed}
            for c in r.checks
        ],
        "solver_failures": int(m.get("solver.failures", 0)),
        "solver_path": solver_path(sc.controller, r.formulation, r.solver),
        # the fallbacks the controller took, by kind (`wbc.controller.FALLBACKS`), and their sum
        "fallbacks": {k.removeprefix("fallbacks."): int(v) for k, v in m.items()
                      if k.startswith("fallbacks.") and math.isfinite(v)},
        # the sensor monitor's events (steps raising each), and the faults' detection
        "events": {k.removeprefix("events."): int(v) for k, v in m.items()
                   if k.startswith("events.") and math.isfinite(v)},
        "faults": {k.removeprefix("faults."): _num(v) for k, v in m.items()
                   if k.startswith("faults.")},
        "controller_time_us": {
            "median": _num(m.get("controller.step_median_us")),
            "p99": _num(m.get("controller.step_p99_us")),
            "max": _num(m.get("controller.step_max_us")),
        },
        "wall_time_s": r.wall_time_s,
        "real_time_factor": _num(r.real_time_factor),
    }


def machine() -> dict[str, Any]:
    """The machine a run was made on: CPU model (``/proc/cpuinfo``), cores, OS, host name."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.partition(":")[2].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "system": platform.platform(),
            "host": platform.node()}


def results_document(outcomes: list[Any], argv: list[str] | None = None) -> dict[str, Any]:
    return records_document([run_record(o) for o in outcomes], argv)


def records_document(records: list[dict[str, Any]], argv: list[str] | None = None
                     ) -> dict[str, Any]:
    """The results document of runs already turned into records (`run_record`)."""
    return {
        "schema": SCHEMA,
        "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "command": list(argv) if argv else None,
        "versions": versions(),
        "machine": machine(),
        "passed": all(r["passed"] for r in records),
        "runs": records,
    }


def write_json(path: Path, doc: dict[str, Any]) -> None:
    """``doc`` as strict JSON (no NaN), the parent directory created."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc, indent=2, allow_nan=False) + "\n")


def write_results(path: Path, outcomes: list[Any], argv: list[str] | None = None) -> None:
    write_json(path, results_document(outcomes, argv))
