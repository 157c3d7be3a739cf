"""``wbc sweep SPEC.yaml``: closed-loop cases over a grid, random draws and bisections, on Ray.

A sweep spec (format in docs/configuration.md, "Sweep spec") names a scenario and *axes*. An
axis is a variable with values: ``grid`` (listed), ``random`` (``count`` uniform draws on
[low, high], seeded) or ``bisect`` (at most one axis: the largest value in [low, high] for
which a case passes, to ``tolerance``). A case is one point of the Cartesian product of the
grid and random axes (in their declared order) and, with a bisect axis, one trial of that
point's search. A case's scenario is the file (and ``variant``) with ``--set`` overrides, the
same strings and the same code as ``wbc run --set`` (`wbc.config.load_scenario`):

- the spec's ``set`` entries, each ``key.path=value`` in which ``${expr}`` is replaced by the
  value of an arithmetic expression of the axes (``+ - * / **``, numbers, axis names);
- ``key.path=<value>`` for each axis that names a ``key``;
- the spec's ``expect`` (a scenario ``expect:`` mapping) as ``expect=null`` then
  ``expect={…}``: the sweep's thresholds replace the scenario's.

A case passes when every threshold holds AND no control step fell back to the safe torque
(``solver.failures`` = 0) AND the safe mode never latched (``controller.safe_mode`` = 0),
whatever the thresholds say.

Bisection: survival is assumed monotone in the axis and to hold at ``low``: with lo = low,
hi = high, trial m = (lo + hi) / 2; pass: lo = m, fail: hi = m; until hi − lo ≤ tolerance; the
limit is lo, ⌈log2((high − low) / tolerance)⌉ trials per search. Searches run in parallel,
each one's trials one after another.

Each case is a Ray task (``ray.remote``, one CPU): a local Ray on every core by default, or
``--address`` of a running cluster. Finished cases are appended to ``DIR/cases.jsonl`` (keyed
by the case's axis values, under a hash of the spec's content): an interrupted sweep started
again reads it and runs only what is missing (a bisection replays its finished trials).
``DIR/results.json`` (schema ``wbc.sweep/1``) and ``DIR/results.csv`` are rewritten as cases
finish.
"""

from __future__ import annotations

import argparse
import ast
import csv
import datetime as _dt
import hashlib
import itertools
import json
import math
import operator
import os
import re
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from wbc.cases import CaseCounter, check_record, fmt, table
from wbc.config import ConfigError, Node, resolve_path, root
from wbc.report import column_value

SCHEMA = "wbc.sweep/1"
JOURNAL_SCHEMA = "wbc.sweep-journal/1"
SPEC_KEYS = {"description", "scenario", "variant", "set", "expect", "duration", "quick", "axes",
             "columns", "heatmaps", "bounds"}
AXIS_KEYS = {"key", "grid", "random", "bisect"}
RANDOM_KEYS = {"count", "low", "high", "seed", "integer"}
BISECT_KEYS = {"low", "high", "tolerance"}
HEATMAP_KEYS = {"x", "y", "value", "reduce", "split", "title"}
REDUCTIONS = ("mean", "min", "max")
_TEMPLATE = re.compile(r"\$\{([^}]*)\}")
_OPERATORS: dict[type, Callable] = {ast.Add: operator.add, ast.Sub: operator.sub,
                                    ast.Mult: operator.mul, ast.Div: operator.truediv,
                                    ast.Pow: operator.pow, ast.USub: operator.neg,
                                    ast.UAdd: operator.pos}
_FUNCTIONS: dict[str, Callable] = {"exp": math.exp, "sqrt": math.sqrt}


# ---------------------------------------------------------------------------- the spec
@dataclass
class Axis:
    name: str
    #: the ``--set`` path this axis sets (None: a variable used only in ``set`` templates)
    key: str | None
    kind: str  # grid, random or bisect
    values: list[Any] = field(default_factory=list)  # grid and random
    low: float = 0.0  # bisect
    high: float = 0.0
    tolerance: float = 0.0


@dataclass
class Heatmap:
    x: str
    y: str
    #: the bisect axis (its limit), ``passed`` (the fraction of cases passed) or a metric name
    value: str
    reduce: str = "mean"
    split: str | None = None
    title: str = ""


@dataclass
class SweepSpec:
    path: Path
    description: str
    scenario: Path
    variant: str | None
    settings: list[tuple[str, Node]]  # templates, with where they came from
    expect: Any
    duration: float | None
    quick: bool
    axes: list[Axis]
    columns: list[str]
    heatmaps: list[Heatmap]
    digest: str  # sha256 of the spec file's bytes
    #: name → expression of the grid/random axes: a reference value (e.g. a physical bound)
    #: each search's limit is printed against, with the limit's percentage of it
    bounds: dict[str, str] = field(default_factory=dict)

    @property
    def points_axes(self) -> list[Axis]:
        return [a for a in self.axes if a.kind != "bisect"]

    @property
    def bisect(self) -> Axis | None:
        return next((a for a in self.axes if a.kind == "bisect"), None)

    def points(self) -> list[dict[str, Any]]:
        """Every point of the grid and random axes, the first axis varying slowest."""
        axes = self.points_axes
        return [dict(zip([a.name for a in axes], combo, strict=True))
                for combo in itertools.product(*(a.values for a in axes))]


def evaluate(expression: str, variables: dict[str, Any]) -> Any:
    """The value of an arithmetic expression (+ - * / **, numbers, names of ``variables``,
    the functions exp and sqrt).

    Raises `ValueError` naming what is not allowed.
    """
    def walk(node: ast.AST) -> Any:
        if isinstance(node, ast.Expression):
            return walk(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, int | float) and not \
                isinstance(node.value, bool):
            return node.value
        if isinstance(node, ast.Name):
            if node.id not in variables:
                raise ValueError(f"unknown name {node.id!r}; the axes are: "
                                 f"{', '.join(variables) or 'none'}")
            return variables[node.id]
        if isinstance(node, ast.BinOp) and type(node.op) in _OPERATORS:
            return _OPERATORS[type(node.op)](walk(node.left), walk(node.right))
        if isinstance(node, ast.UnaryOp) and type(node.op) in _OPERATORS:
            return _OPERATORS[type(node.op)](walk(node.operand))
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and \
                node.func.id in _FUNCTIONS and len(node.args) == 1 and not node.keywords:
            return _FUNCTIONS[node.func.id](walk(node.args[0]))
        raise ValueError(f"not allowed in an expression: {ast.unparse(node)!r} (numbers, axis "
                         "names, + - * / **, exp(), sqrt() and parentheses only)")

    try:
        tree = ast.parse(expression.strip(), mode="eval")
    except SyntaxError:
        raise ValueError(f"cannot parse expression {expression!r}") from None
    return walk(tree)


def _yaml_value(value: Any) -> str:
    """A value as YAML text for a ``--set`` (JSON is YAML)."""
    if isinstance(value, np.generic):
        value = value.item()
    return json.dumps(value)


def substitute(template: str, variables: dict[str, Any]) -> str:
    """``template`` with each ``${expr}`` replaced by its value as YAML."""
    return _TEMPLATE.sub(lambda m: _yaml_value(evaluate(m.group(1), variables)), template)


def _axis(name: str, node: Node) -> Axis:
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
        raise node.error("an axis name must be an identifier (letters, digits, _), usable "
                         "in ${…} expressions")
    node.mapping(AXIS_KEYS)
    kinds = [k for k in ("grid", "random", "bisect") if node.has(k)]
    if len(kinds) != 1:
        raise node.error(f"expected exactly one of grid, random, bisect; found "
                         f"{', '.join(kinds) or 'none'}")
    key = node.child("key").string() if node.has("key") else None
    if key is not None and "=" in key:
        raise node.child("key").fail("a key path without '=' (e.g. plant.mass_scale)")
    kind = kinds[0]
    spec = node.child(kind)
    if kind == "grid":
        items = spec.sequence()
        if not items:
            raise spec.fail("a non-empty list of values")
        return Axis(name, key, kind, values=[n.value for n in items])
    if kind == "random":
        spec.mapping(RANDOM_KEYS, {"count", "low", "high"})
        count = spec.child("count").integer(1)
        low = spec.child("low").number()
        high = spec.child("high").number()
        if high < low:
            raise spec.child("high").fail(f"a number >= low ({low:g})")
        rng = np.random.default_rng(spec.child("seed").integer(0) if spec.has("seed") else 0)
        integer = spec.child("integer").boolean() if spec.has("integer") else False
        if integer:
            values = [int(v) for v in rng.integers(math.ceil(low), math.floor(high) + 1, count)]
        else:
            values = [float(v) for v in rng.uniform(low, high, count)]
        return Axis(name, key, kind, values=values)
    spec.mapping(BISECT_KEYS, BISECT_KEYS)
    low = spec.child("low").number()
    high = spec.child("high").number()
    if high <= low:
        raise spec.child("high").fail(f"a number > low ({low:g})")
    tolerance = spec.child("tolerance").number(0.0, strict_min=True)
    return Axis(name, key, kind, low=low, high=high, tolerance=tolerance)


def load_spec(path: Path) -> SweepSpec:
    """Read and check a sweep spec; `ConfigError` (file, line, key) on any mistake.

    Every ``set`` template is evaluated once on the first point (bisect axis at ``low``), so a
    bad expression or axis name is reported here, with its line.
    """
    path = Path(path)
    doc = root(path).mapping(SPEC_KEYS, {"scenario", "axes"})
    scenario = resolve_path(doc.child("scenario"))
    variant = doc.child("variant").string() if doc.has("variant") else None
    axes_node = doc.child("axes").mapping()
    axes = [_axis(name, node) for name, node in axes_node.items()]
    if not axes:
        raise axes_node.fail("at least one axis")
    bisects = [a for a in axes if a.kind == "bisect"]
    if len(bisects) > 1:
        raise axes_node.child(bisects[1].name).error(
            f"at most one bisect axis (already {bisects[0].name!r})")
    settings = []
    if doc.has("set"):
        for item in doc.child("set").sequence():
            text = item.string()
            if "=" not in text:
                raise item.fail("key.path=value (a --set of wbc run)")
            settings.append((text, item))
    duration = doc.child("duration").number(0.0, strict_min=True) if doc.has("duration") \
        else None
    quick = doc.child("quick").boolean() if doc.has("quick") else False
    expect = doc.child("expect").mapping().value if doc.has("expect") else None
    columns = [n.string() for n in doc.child("columns").sequence()] if doc.has("columns") \
        else []
    names = [a.name for a in axes]
    heatmaps = []
    if doc.has("heatmaps"):
        for node in doc.child("heatmaps").sequence():
            node.mapping(HEATMAP_KEYS, {"x", "y", "value"})
            x, y = node.child("x").string(names), node.child("y").string(names)
            split = node.child("split").string(names) if node.has("split") else None
            heatmaps.append(Heatmap(
                x, y, node.child("value").string(),
                node.child("reduce").string(REDUCTIONS) if node.has("reduce") else "mean",
                split, node.child("title").string() if node.has("title") else ""))
    description = doc.child("description").string() if doc.has("description") else ""
    bounds: dict[str, str] = {}
    if doc.has("bounds"):
        bounds_node = doc.child("bounds").mapping()
        if not bisects:
            raise bounds_node.fail("bounds only with a bisect axis (its limit is compared)")
        bounds = {name: node.string() for name, node in bounds_node.items()}
    spec = SweepSpec(path, description, scenario, variant, settings, expect, duration, quick,
                     axes, columns, heatmaps, hashlib.sha256(path.read_bytes()).hexdigest(),
                     bounds)
    first = {**spec.points()[0], **({spec.bisect.name: spec.bisect.low} if spec.bisect else {})}
    for text, node in settings:
        try:
            substitute(text, first)
        except ValueError as exc:
            raise node.error(str(exc)) from None
    for name, text in bounds.items():
        try:
            float(evaluate(text, spec.points()[0]))
        except (ValueError, ArithmeticError) as exc:
            raise doc.child("bounds").child(name).error(str(exc)) from None
    return spec


def case_settings(spec: SweepSpec, values: dict[str, Any]) -> list[str]:
    """The ``--set`` strings of one case (see the module docstring for their order)."""
    out = [substitute(text, values) for text, _ in spec.settings]
    out += [f"{a.key}={_yaml_value(values[a.name])}" for a in spec.axes if a.key is not None]
    if spec.expect is not None:
        out += ["expect=null", f"expect={json.dumps(spec.expect)}"]
    return out


def case_key(values: dict[str, Any]) -> str:
    """The key of a case in the journal: its axis values as JSON, in the axes' order."""
    return json.dumps({k: _yaml_value_plain(v) for k, v in values.items()})


def _yaml_value_plain(value: Any) -> Any:
    return value.item() if isinstance(value, np.generic) else value


# ---------------------------------------------------------------------------- one case
def case_passed(record: dict) -> bool:
    """Every threshold held, no solver failure (fallback), no safe mode."""
    m = record["metrics"]
    return bool(record["passed"] and record["solver_failures"] == 0
                and (m.get("controller.safe_mode") or 0.0) == 0.0)


def run_sweep_case(scenario: str, variant: str | None, settings: list[str],
                   duration: float | None, quick: bool, plot: str | None) -> dict:
    """One case (a Ray task): `wbc.cases.check_record` with the case's ``--set`` strings.

    A `ConfigError` comes back as ``{"error": [file, line, path, message]}``.
    """
    try:
        return check_record(Path(scenario), variant, quick, duration,
                            Path(plot) if plot else None, settings=settings)
    except ConfigError as exc:
        return {"error": [str(exc.file) if exc.file else None, exc.line, exc.path,
                          exc.message]}


# ---------------------------------------------------------------------------- searches
def bisect_trials(axis: Axis) -> int:
    """⌈log2((high − low) / tolerance)⌉ (0 when the interval is already within tolerance)."""
    ratio = (axis.high - axis.low) / axis.tolerance
    return max(0, math.ceil(math.log2(ratio) - 1e-9)) if ratio > 1 else 0


@dataclass
class Search:
    """The bisection of one point: trials one after another (see the module docstring)."""

    point: dict[str, Any]
    axis: Axis
    lo: float = 0.0
    hi: float = 0.0
    trials: list[tuple[float, bool]] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.lo, self.hi = self.axis.low, self.axis.high

    @property
    def budget(self) -> int:
        """The trials until hi − lo ≤ tolerance: ⌈log2((high − low) / tolerance)⌉, counted
        rather than compared in floating point (where 3.0 − 2.8 > 0.2)."""
        return bisect_trials(self.axis)

    def next_value(self) -> float | None:
        """The next trial value; None when the search is finished."""
        return 0.5 * (self.lo + self.hi) if len(self.trials) < self.budget else None

    def update(self, value: float, passed: bool) -> None:
        self.trials.append((value, passed))
        self.lo, self.hi = (value, self.hi) if passed else (self.lo, value)

    @property
    def limit(self) -> float:
        return self.lo


# ---------------------------------------------------------------------------- the run
class Journal:
    """``DIR/cases.jsonl``: a header line (spec hash), then one line per finished case."""

    def __init__(self, path: Path, digest: str, fresh: bool = False) -> None:
        self.path, self.digest = path, digest
        self.done: dict[str, dict] = {}
        if path.exists() and not fresh:
            lines = path.read_text().splitlines()
            header = json.loads(lines[0]) if lines else {}
            if header.get("spec_sha256") != digest:
                raise ConfigError(path, 1, "spec_sha256",
                                  "these results are of another version of the spec; "
                                  "use another --out directory or --fresh")
            for line in lines[1:]:
                try:
                    entry = json.loads(line)
                except json.JSONDecodeError:  # the last line of an interrupted write
                    continue
                self.done[entry["key"]] = entry["record"]
            return
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps({"schema": JOURNAL_SCHEMA, "spec_sha256": digest}) + "\n")

    def add(self, key: str, record: dict) -> None:
        self.done[key] = record
        with self.path.open("a") as f:
            f.write(json.dumps({"key": key, "record": record}, allow_nan=False) + "\n")


def _init_ray(address: str | None, jobs: int | None):
    try:
        import ray
    except ImportError:
        raise ConfigError("wbc sweep", None, "",
                          "needs Ray: pip install 'wbc[sweep]' (or pip install ray)") from None
    env = {"PYTHONPATH": os.environ["PYTHONPATH"]} if os.environ.get("PYTHONPATH") else {}
    runtime_env = {"env_vars": env} if env else None
    if address:
        try:
            ray.init(address=address, runtime_env=runtime_env, log_to_driver=False,
                     logging_level="warning")
        except ConnectionError as exc:  # no cluster there, or its token is not ours
            raise ConfigError("--address", None, "",
                              f"cannot join the Ray cluster at {address}: {exc}") from None
    else:
        ray.init(num_cpus=jobs or os.cpu_count(), include_dashboard=False,
                 object_store_memory=100_000_000, _node_ip_address="127.0.0.1",
                 runtime_env=runtime_env, log_to_driver=False, logging_level="warning")
    return ray


@dataclass
class SweepResult:
    spec: SweepSpec
    #: every case in order: {"key", "values", "passed", "record"}
    cases: list[dict]
    #: with a bisect axis, per point: {"values", "limit", "trials": [[value, passed], …]}
    searches: list[dict]
    wall_s: float
    ran: int  # cases run now (the rest came from the journal)


def run_sweep(spec: SweepSpec, out_dir: Path, *, address: str | None = None,
              jobs: int | None = None, plot_dir: Path | None = None, fresh: bool = False,
              stream=sys.stderr, quiet: bool = False) -> SweepResult:
    """Run every case not yet in ``out_dir``'s journal on Ray; the results, files rewritten."""
    wall0 = time.perf_counter()
    journal = Journal(Path(out_dir) / "cases.jsonl", spec.digest, fresh)
    points = spec.points()
    axis = spec.bisect
    searches = [Search(p, axis) for p in points] if axis else []
    total = len(points) * bisect_trials(axis) if axis else len(points)
    order: list[str] = []  # keys in case order (points, then trial order)
    records: dict[str, dict] = {}
    values_of: dict[str, dict] = {}
    todo: list[tuple[dict, Search | None]] = []  # cases to run now

    def advance(search: Search) -> None:
        """Replay the search's trials found in the journal; queue its next trial, if any."""
        while (value := search.next_value()) is not None:
            values = {**search.point, axis.name: value}
            key = case_key(values)
            if key not in order:
                order.append(key)
                values_of[key] = values
            if key not in journal.done:
                todo.append((values, search))
                return
            records[key] = journal.done[key]
            search.update(value, case_passed(records[key]))

    if axis:
        for s in searches:
            advance(s)
    else:
        for p in points:
            key = case_key(p)
            order.append(key)
            values_of[key] = p
            if key in journal.done:
                records[key] = journal.done[key]
            else:
                todo.append((p, None))
    done_before = len(records)
    counter = CaseCounter(total if axis else len(points), stream, done=done_before)
    if not quiet and done_before:
        stream.write(f"{done_before} cases from {journal.path}; {len(todo)} to run now\n")

    def write_files() -> SweepResult:
        result = _result(spec, order, values_of, records, searches, axis,
                         time.perf_counter() - wall0, len(records) - done_before)
        write_outputs(result, Path(out_dir))
        return result

    if todo:
        ray = _init_ray(address, jobs)
        try:
            remote = ray.remote(num_cpus=1)(run_sweep_case)
            pending: dict[Any, tuple[str, dict, Search | None]] = {}

            def submit(values: dict, search: Search | None) -> None:
                key = case_key(values)
                plot = (str(Path(plot_dir) / f"case{order.index(key):04d}.png")
                        if plot_dir else None)
                ref = remote.remote(str(spec.scenario), spec.variant,
                                    case_settings(spec, values), spec.duration, spec.quick,
                                    plot)
                pending[ref] = (key, values, search)

            for values, search in todo:
                submit(values, search)
            todo.clear()
            last_write = 0.0
            while pending:
                # a timeout, so that Ctrl-C (KeyboardInterrupt) is seen within a second
                ready, _ = ray.wait(list(pending), num_returns=1, timeout=1.0)
                if not ready:
                    continue
                key, values, search = pending.pop(ready[0])
                record = ray.get(ready[0])
                if "error" in record:
                    file, line, where, message = record["error"]
                    raise ConfigError(file, line, where, f"{message} (case {key})")
                record["sweep_passed"] = case_passed(record)
                journal.add(key, record)
                records[key] = record
                if not quiet:
                    counter.tick(_label(values), "PASS" if record["sweep_passed"] else
                                 "FAIL " + _why(record))
                if search is not None:
                    search.update(values[axis.name], record["sweep_passed"])
                    advance(search)
                    for v, s in todo:
                        submit(v, s)
                    todo.clear()
                if time.perf_counter() - last_write > 2.0:
                    write_files()
                    last_write = time.perf_counter()
        finally:
            ray.shutdown()
    return write_files()


def _label(values: dict) -> str:
    return " ".join(f"{k}={_fmt(v)}" for k, v in values.items())


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def _why(record: dict) -> str:
    bad = [e["metric"] for e in record["expectations"] if not e["passed"]]
    if record["solver_failures"]:
        bad.append(f"{record['solver_failures']} solver failures")
    if record["metrics"].get("controller.safe_mode"):
        bad.append("safe mode")
    return ", ".join(bad)


def _result(spec: SweepSpec, order: list[str], values_of: dict, records: dict,
            searches: list[Search], axis: Axis | None, wall: float, ran: int) -> SweepResult:
    if axis:  # search by search, each in trial order (not the order trials finished in)
        order = [case_key({**s.point, axis.name: v}) for s in searches for v, _ in s.trials]
    cases = [{"key": k, "values": values_of[k], "passed": case_passed(records[k]),
              "record": records[k]} for k in order if k in records]
    found = [{"values": s.point, "limit": s.limit if s.next_value() is None else None,
              "trials": [[v, p] for v, p in s.trials],
              "bounds": {n: float(evaluate(e, s.point)) for n, e in spec.bounds.items()},
              "failed": [[v, _why(records[k])] for v, p in s.trials if not p
                         and (k := case_key({**s.point, axis.name: v})) in records]}
             for s in searches] if axis else []
    return SweepResult(spec, cases, found, wall, ran)


# ---------------------------------------------------------------------------- outputs
def results_document(result: SweepResult, argv: list[str] | None = None) -> dict:
    from wbc.results import machine, versions

    spec = result.spec
    return {
        "schema": SCHEMA,
        "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "spec": str(spec.path), "spec_sha256": spec.digest,
        "description": spec.description,
        "scenario": str(spec.scenario), "variant": spec.variant,
        "axes": [{"name": a.name, "key": a.key, "kind": a.kind, "values": a.values,
                  **({"low": a.low, "high": a.high, "tolerance": a.tolerance}
                     if a.kind == "bisect" else {})} for a in spec.axes],
        "columns": spec.columns,
        "heatmaps": [vars(h) for h in spec.heatmaps],
        "bounds": spec.bounds,
        "command": list(argv) if argv else None,
        "versions": versions(), "machine": machine(),
        "wall_time_s": result.wall_s, "cases_run": result.ran,
        "passed": all(c["passed"] for c in result.cases),
        "cases": result.cases,
        "searches": result.searches,
    }


def _finite(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_finite(v) for v in x]
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    return x


def csv_rows(doc: dict) -> Iterator[list[Any]]:
    """The CSV table: header, then per case its axis values, result and the columns."""
    names = [a["name"] for a in doc["axes"]]
    yield [*names, "passed", "solver_failures", *doc["columns"], "wall_s"]
    for c in doc["cases"]:
        yield [*(c["values"].get(n) for n in names), c["passed"],
               c["record"]["solver_failures"],
               *(column_value(c["record"], k) for k in doc["columns"]),
               round(c["record"]["total_wall_s"], 3)]


def write_outputs(result: SweepResult, out_dir: Path, argv: list[str] | None = None) -> dict:
    """``results.json`` and ``results.csv`` in ``out_dir``; the document."""
    from wbc.results import write_json

    doc = _finite(results_document(result, argv or sys.argv))
    write_json(out_dir / "results.json", doc)
    with (out_dir / "results.csv").open("w", newline="") as f:
        csv.writer(f).writerows(csv_rows(doc))
    return doc


def summary_table(doc: dict) -> str:
    """The table printed at the end: per search its limit, else per case its result."""
    point_names = [a["name"] for a in doc["axes"] if a["kind"] != "bisect"]
    if doc["searches"]:
        bisect = next(a["name"] for a in doc["axes"] if a["kind"] == "bisect")
        bound_names = list(doc.get("bounds") or {})
        rows = []
        for s in doc["searches"]:
            passed = [v for v, p in s["trials"] if p]
            limit = s["limit"]
            cells = []
            for n in bound_names:
                b = (s.get("bounds") or {}).get(n)
                cells.append("-" if b is None else f"{b:.4g}")
                cells.append("-" if b is None or limit is None or not b
                             else f"{100.0 * limit / b:.0f} %")
            failed = sorted(s.get("failed") or [], key=lambda f: f[0])
            rows.append([*(_fmt(s["values"][n]) for n in point_names),
                         "-" if limit is None else f"{limit:.4g}", *cells,
                         str(len(s["trials"])),
                         "yes" if passed else "no (the limit is the low end)",
                         f"{failed[0][0]:.4g}: {failed[0][1]}" if failed else "-"])
        return table(rows, [*point_names, f"largest {bisect} passed",
                            *(h for n in bound_names for h in (n, "% of " + n)), "trials",
                            "any trial passed", "lowest failed trial: why"])
    rows = [[*(_fmt(c["values"][n]) for n in point_names),
             "PASS" if c["passed"] else "FAIL",
             *(fmt(column_value(c["record"], k)) for k in doc["columns"])]
            for c in doc["cases"]]
    return table(rows, [*point_names, "result", *doc["columns"]])


# ---------------------------------------------------------------------------- command
def cmd_sweep(args: argparse.Namespace) -> int:
    """``wbc sweep SPEC.yaml``: exit 0 when every case passed, 1 otherwise (a limit search
    always exits 0 once finished: its failures are the point), 2 for bad input."""
    spec = load_spec(Path(args.spec))
    if args.jobs is not None and args.jobs < 1:
        raise ConfigError("--jobs", None, "", f"found {args.jobs}; expected an integer >= 1")
    out_dir = Path(args.out) if args.out else Path("sweep-results") / spec.path.stem
    report_dir = Path(args.report) if args.report else None
    result = run_sweep(spec, out_dir, address=args.address, jobs=args.jobs,
                       plot_dir=report_dir / "plots" if report_dir else None,
                       fresh=args.fresh, quiet=args.quiet)
    doc = write_outputs(result, out_dir)
    print(summary_table(doc))
    print(f"{len(doc['cases'])} cases ({result.ran} run now) in {result.wall_s:.1f} s; "
          f"{sum(c['passed'] for c in doc['cases'])} passed; results in {out_dir}/results.json "
          f"and results.csv")
    if report_dir:
        from wbc.report import write_report

        print(f"report: {write_report(doc, report_dir)}")
    if doc["searches"]:
        return 0
    return 0 if doc["passed"] else 1


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", metavar="SPEC.yaml")
    p.add_argument("--out", metavar="DIR",
                   help="results directory: cases.jsonl (resume), results.json, results.csv "
                   "(default sweep-results/<spec name>)")
    p.add_argument("--address", metavar="HOST:PORT",
                   help="join this running Ray cluster (default: a local Ray on every core)")
    p.add_argument("-j", "--jobs", type=int, metavar="N",
                   help="CPUs of the local Ray (default: every core)")
    p.add_argument("--fresh", action="store_true",
                   help="discard the results in --out and run every case")
    p.add_argument("--report", metavar="DIR",
                   help="write an HTML report (DIR/index.html, one plot per case run now)")
    p.add_argument("-q", "--quiet", action="store_true", help="no [k/N] progress lines")
