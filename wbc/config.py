"""YAML task stacks and scenarios: loading, validation with precise messages, and building.

Every user mistake raises `ConfigError`, whose message names the file, the line, the key path,
what was found and what is allowed, e.g.::

    scenarios/wam_circle.yaml:12: references.tool.radius: found -0.1; expected a number > 0

The schema of a task is its class's constructor: the keys of a task entry are the keyword
arguments of the registered class (`wbc.tasks.TASK_TYPES`), so a new task type needs no change
here. The file formats are documented in docs/configuration.md.

Relative paths (``robot``, ``scene``, ``stack``) are looked up from the directory of the file that
names them, then from each parent directory in turn; the first match wins.
"""

from __future__ import annotations

import difflib
import hashlib
import inspect
import itertools
import math
import re
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from wbc import metrics_contact, metrics_force  # noqa: F401  (register their metric types)
from wbc import references as refs
from wbc.compiled import NotCompilableError
from wbc.controller import BACKENDS, Controller
from wbc.errors import WbcError
from wbc.formulations import (
    DEFAULT_FORMULATION,
    FORMULATIONS,
    SINGULARITY_THRESHOLD,
    SingularityDamping,
    make_formulation,
)
from wbc.mjcf import load_robot_model
from wbc.model import ModelError, RobotModel
from wbc.payload import IDENTIFIED, PayloadBody, PayloadError, PayloadEstimator
from wbc.qp import available_solvers
from wbc.resources import data_root
from wbc.scenario import METRIC_TYPES, Expectation, MetricProvider, Scenario
from wbc.sensor_model import SensorModel, SensorModelError
from wbc.sensor_model import from_preset as sensor_model_from_preset
from wbc.sim import Disturbance, Payload, Plant, PlantError, SensorNoise
from wbc.tasks import TASK_TYPES, Task
from wbc.tasks.com import CoMTask
from wbc.tasks.frame import FrameTask, PoseReference


class ConfigError(WbcError, ValueError):
    """A user mistake in a YAML file: the message says where and what."""

    def __init__(self, file: Path | str | None, line: int | None, path: str, message: str):
        self.file, self.line, self.path, self.message = file, line, path, message
        where = f"{file}" if file else "<input>"
        if line:
            where += f":{line}"
        super().__init__(f"{where}: {path + ': ' if path else ''}{message}")

    def __reduce__(self):  # pickled whole: raised in a worker process, caught in the parent
        return (type(self), (self.file, self.line, self.path, self.message))


# ---------------------------------------------------------------------------- YAML with lines
class _Map(dict):
    """A YAML mapping that remembers the line of each key.

    ``replace`` is set by the tag ``!replace``: merged over another mapping (a variant, a
    ``--set``), it replaces it wholesale instead of key by key.
    """

    lines: dict[str, int]
    line: int
    replace: bool = False


class _Delete:
    """The value of a key tagged ``!delete``: merging removes the inherited key."""

    def __repr__(self) -> str:
        return "!delete"


DELETE = _Delete()


class _Seq(list):
    lines: list[int]
    line: int


class _Loader(yaml.SafeLoader):
    pass


def _construct_mapping(loader: _Loader, node: yaml.MappingNode) -> _Map:
    """A mapping with its lines; YAML merge keys (``<<: *anchor``) supported.

    The keys merged in come first and may be overridden by the mapping's own keys (as the
    YAML merge-key specification says); a key written twice in the mapping itself is an error.
    """
    merge_keys = [k for k, _ in node.value if k.tag == "tag:yaml.org,2002:merge"]
    own = len(node.value) - len(merge_keys)
    try:
        loader.flatten_mapping(node)
    except yaml.constructor.ConstructorError:
        raise ConfigError(loader.name, merge_keys[0].start_mark.line + 1, "<<",
                          "a merge key takes an alias of a mapping (<<: *name) or a list of "
                          "them") from None
    merged = len(node.value) - own
    out, own_keys = _Map(), set()
    out.lines, out.line = {}, node.start_mark.line + 1
    for index, (key_node, value_node) in enumerate(node.value):
        key = loader.construct_object(key_node, deep=True)
        if not isinstance(key, str):
            raise ConfigError(loader.name, key_node.start_mark.line + 1, "",
                              f"found key {key!r}; keys must be strings")
        if index >= merged:
            if key in own_keys:
                raise ConfigError(loader.name, key_node.start_mark.line + 1, key,
                                  "duplicate key")
            own_keys.add(key)
        out[key] = loader.construct_object(value_node, deep=True)
        out.lines[key] = key_node.start_mark.line + 1
    return out


def _construct_sequence(loader: _Loader, node: yaml.SequenceNode) -> _Seq:
    out = _Seq(loader.construct_object(n, deep=True) for n in node.value)
    out.lines, out.line = [n.start_mark.line + 1 for n in node.value], node.start_mark.line + 1
    return out


def _construct_replace(loader: _Loader, node: yaml.Node) -> Any:
    """``!replace {…}``: a mapping that replaces, when merged, instead of merging key by key."""
    if isinstance(node, yaml.MappingNode):
        out = _construct_mapping(loader, node)
        out.replace = True
        return out
    if isinstance(node, yaml.SequenceNode):
        return _construct_sequence(loader, node)
    # a scalar replaces anyway: read it as if untagged
    tag = loader.resolve(yaml.ScalarNode, node.value, (True, False))
    return loader.construct_object(yaml.ScalarNode(tag, node.value, node.start_mark,
                                                   node.end_mark, node.style))


def _construct_delete(loader: _Loader, node: yaml.Node) -> _Delete:
    if not isinstance(node, yaml.ScalarNode) or node.value not in ("", "~", "null"):
        raise ConfigError(loader.name, node.start_mark.line + 1, "",
                          "!delete takes no value (write `key: !delete`)")
    return DELETE


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SEQUENCE_TAG, _construct_sequence)
_Loader.add_constructor("!replace", _construct_replace)
_Loader.add_constructor("!delete", _construct_delete)
# YAML 1.2 booleans: only true and false (PyYAML, YAML 1.1, also reads yes/no/on/off as
# booleans; here they stay strings, and a boolean key given one says why it is refused)
_Loader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if tag != "tag:yaml.org,2002:bool"]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_Loader.add_implicit_resolver("tag:yaml.org,2002:bool",
                              re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
                              list("tTfF"))
#: YAML 1.1 booleans, strings in YAML 1.2
YAML11_BOOLEANS = {"yes", "no", "on", "off", "y", "n"}
# YAML 1.2 floats: PyYAML (YAML 1.1) reads 1e-9 and 1e3 (no dot, or no exponent sign) as strings
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"))


def load_yaml(path: Path) -> Any:
    if not path.is_file():
        raise ConfigError(path, None, "", "file not found")
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ConfigError(path, None, "", f"cannot read: {exc.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        column = exc.start - (raw.rfind(b"\n", 0, exc.start) + 1) + 1
        raise ConfigError(path, line, "", f"not UTF-8 text: byte 0x{raw[exc.start]:02x} at "
                          f"column {column}; save the file as UTF-8") from None
    loader = _Loader(text)
    loader.name = str(path)
    try:
        return loader.get_single_data()
    except yaml.MarkedYAMLError as exc:
        line = exc.problem_mark.line + 1 if exc.problem_mark else None
        context = ""
        if exc.context and exc.context_mark is not None:
            context = f" ({exc.context} at line {exc.context_mark.line + 1})"
        raise ConfigError(path, line, "", f"invalid YAML: {exc.problem}{context}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(path, None, "", f"invalid YAML: {exc}") from None
    finally:
        loader.dispose()


# ---------------------------------------------------------------------------- a cursor
@dataclass
class Node:
    """A value in a YAML file with where it came from, and typed accessors that validate."""

    value: Any
    file: Path | None
    line: int | None
    path: str

    def error(self, message: str) -> ConfigError:
        return ConfigError(self.file, self.line, self.path, message)

    def fail(self, expected: str) -> ConfigError:
        hint = ""
        if (isinstance(self.value, str) and self.value.lower() in YAML11_BOOLEANS
                and "true or false" in expected):
            hint = " (files are YAML 1.2: write true or false)"
        return self.error(f"found {_show(self.value)}; expected {expected}{hint}")

    # -- mappings
    def mapping(self, allowed: set[str] | None = None, required: set[str] = frozenset()
                ) -> Node:
        if not isinstance(self.value, dict):
            raise self.fail("a mapping (key: value)")
        if allowed is not None:
            for key in self.value:
                if key not in allowed:
                    raise self.child(key).error(
                        f"unknown key; allowed here: {', '.join(sorted(allowed))}"
                        f"{did_you_mean(key, allowed)}")
        for key in sorted(required):
            if key not in self.value:
                raise self.error(f"missing required key {key!r}")
        return self

    def has(self, key: str) -> bool:
        return isinstance(self.value, dict) and key in self.value

    def child(self, key: str) -> Node:
        lines = getattr(self.value, "lines", {})
        path = f"{self.path}.{key}" if self.path else key
        line = lines.get(key, self.line) if isinstance(lines, dict) else self.line
        return Node(self.value.get(key) if isinstance(self.value, dict) else None,
                    self.file, line, path)

    def get(self, key: str, default: Any = None) -> Node | None:
        return self.child(key) if self.has(key) else None

    def items(self) -> list[tuple[str, Node]]:
        return [(k, self.child(k)) for k in self.value]

    # -- sequences
    def sequence(self) -> list[Node]:
        if not isinstance(self.value, list):
            raise self.fail("a list")
        lines = getattr(self.value, "lines", [self.line] * len(self.value))
        return [Node(v, self.file, lines[i], f"{self.path}[{i}]")
                for i, v in enumerate(self.value)]

    # -- scalars
    def number(self, minimum: float | None = None, maximum: float | None = None,
               strict_min: bool = False) -> float:
        v = self.value
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self.fail("a number")
        v = float(v)
        if not math.isfinite(v):
            raise self.fail("a finite number")
        if minimum is not None and (v < minimum or (strict_min and v <= minimum)):
            raise self.fail(f"a number {'>' if strict_min else '>='} {minimum:g}")
        if maximum is not None and v > maximum:
            raise self.fail(f"a number <= {maximum:g}")
        return v

    def integer(self, minimum: int | None = None) -> int:
        v = self.value
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.fail("an integer")
        if minimum is not None and v < minimum:
            raise self.fail(f"an integer >= {minimum}")
        return v

    def string(self, choices: tuple[str, ...] | list[str] | None = None) -> str:
        if not isinstance(self.value, str):
            raise self.fail("a string" if not choices else f"one of {', '.join(choices)}")
        if choices is not None and self.value not in choices:
            raise self.fail(f"one of {', '.join(choices)}{did_you_mean(self.value, choices)}")
        return self.value

    def boolean(self) -> bool:
        if not isinstance(self.value, bool):
            raise self.fail("true or false")
        return self.value

    def vector(self, size: int | None = None, minimum: float | None = None) -> np.ndarray:
        expected = f"a list of {size} numbers" if size else "a list of numbers"
        if not isinstance(self.value, list):
            raise self.fail(expected)
        items = self.sequence()
        if size is not None and len(items) != size:
            raise self.fail(expected)
        return np.array([n.number(minimum) for n in items])


def did_you_mean(word: Any, choices: Any) -> str:
    """``; did you mean 'x'?`` for a near miss among ``choices``, else ``""``."""
    close = difflib.get_close_matches(str(word), [str(c) for c in choices], n=1, cutoff=0.7)
    return f"; did you mean {close[0]!r}?" if close else ""


def _show(value: Any) -> str:
    if value is None:
        return "nothing (null)"
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    return repr(value)


def root(path: Path) -> Node:
    data = load_yaml(path)
    return Node(data, path, getattr(data, "line", 1), "")


def resolve_path(node: Node) -> Path:
    """A path relative to the naming file's directory or one of its parents, else to the files
    shipped with wbc (`wbc.resources.data_root`: ``robots/wam/wam.xml`` is the shipped WAM
    wherever the naming file is)."""
    text = node.string()
    candidate = Path(text)
    if candidate.is_absolute():
        if candidate.exists():
            return candidate
        raise node.error(f"file not found: {text}")
    base = node.file.parent.resolve() if node.file else Path.cwd()
    shipped = data_root()
    for directory in [base, *base.parents, shipped]:
        if (directory / candidate).exists():
            return directory / candidate
    raise node.error(f"file not found: {text} (looked in {base}, its parents and {shipped})")


# ---------------------------------------------------------------------------- task stacks
STACK_KEYS = {"description", "task_types", "tasks"}


def load_task_types(node: Node) -> None:
    """Import each Python file a stack's ``task_types:`` lists (paths as for robots: relative
    to the stack file, its parents, then the shipped files), so that the task types they
    register (`wbc.tasks.register_task`) can be used in its ``tasks:``. A file is imported
    once per process (by its resolved path); an error while importing it names the file."""
    import importlib.util
    import sys

    for entry in node.sequence():
        path = resolve_path(entry).resolve()
        if path.suffix != ".py":
            raise entry.error(f"a Python file (.py) defining task types, got {path.name}")
        module_name = "wbc_task_types_" + hashlib.sha1(str(path).encode()).hexdigest()[:12]
        if module_name in sys.modules:
            continue
        spec = importlib.util.spec_from_file_location(module_name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[module_name] = module
        try:
            spec.loader.exec_module(module)
        except Exception as exc:  # a user's file: its error, named, is the message
            del sys.modules[module_name]
            raise entry.error(f"importing {path} failed: {type(exc).__name__}: {exc}") from None


def _kind_of(path: Path) -> str:
    """'scenario' for a mapping that names a robot and no tasks, else 'stack'."""
    data = root(path).value
    return ("scenario" if isinstance(data, dict) and "robot" in data and "tasks" not in data
            else "stack")


def load_stack(path: Path) -> tuple[str, list[Node]]:
    """The description and the task entries of a stack file, unbuilt."""
    doc = root(path)
    if isinstance(doc.value, dict) and "robot" in doc.value and "tasks" not in doc.value:
        raise doc.child("robot").error("this is a scenario, not a task stack: give a file "
                                       "of tasks/ (with 'tasks:') here")
    doc.mapping(STACK_KEYS, {"tasks"})
    _no_delete_left(doc)
    if doc.has("task_types"):
        load_task_types(doc.child("task_types"))
    description = doc.child("description").string() if doc.has("description") else ""
    entries = doc.child("tasks").sequence()
    if not entries:
        raise doc.child("tasks").error("found an empty list; expected at least one task")
    return description, entries


def _task_parameters(cls: type) -> dict[str, tuple[Any, Any]]:
    """name → (type hint, default) of a task (or metric) class's constructor: its YAML schema."""
    hints = typing.get_type_hints(cls.__init__)
    params = {}
    for name, p in inspect.signature(cls.__init__).parameters.items():
        if name == "self":
            continue
        params[name] = (hints.get(name, Any), p.default)
    return params


def _registered_class(entry: Node, registry: dict[str, type], what: str,
                      required: set[str]) -> tuple[str, type]:
    """The class an entry's ``type:`` names in a registry (tasks, metrics)."""
    entry.mapping(None, required | {"type"})
    type_node = entry.child("type")
    type_name = type_node.string()
    if type_name not in registry:
        raise type_node.fail(f"a {what} type: {', '.join(sorted(registry)) or 'none'}")
    return type_name, registry[type_name]


def build_task(entry: Node, model: RobotModel, override: Node | None = None) -> Task:
    type_name, cls = _registered_class(entry, TASK_TYPES, "task", {"name"})
    params = _task_parameters(cls)
    allowed = set(params) | {"type"}
    entry.mapping(allowed)
    values: dict[str, Any] = {}
    sources = [entry] + ([override] if override is not None else [])
    if override is not None and override.has("name"):
        raise override.child("name").error("a task's name is fixed by its stack (overrides and "
                                           "references name the task by it)")
    for source in sources:
        for key, node in source.items():
            if key == "type":
                continue
            if key not in params:
                hint = (" (a task's name is fixed by its stack)" if key == "name"
                        else did_you_mean(key, allowed))
                raise node.error(f"unknown key for a {type_name} task; allowed: "
                                 f"{', '.join(sorted(allowed))}{hint}")
            values[key] = _convert(node, params[key][0], key, model)
    missing = [k for k, (_, d) in params.items() if d is inspect.Parameter.empty
               and k not in values]
    if missing:
        raise entry.error(f"missing required key(s) for a {type_name} task: {', '.join(missing)}")
    try:
        task = cls(**values)
    except ValueError as exc:
        message = str(exc)
        # point at the key the message names, "<task>.<key>: …" first (the scenario's override
        # before the stack)
        prefix = re.match(rf"{re.escape(str(values.get('name')))}\.(\w+):", message)
        named = [k for k in values if re.search(rf"\b{re.escape(k)}\b", message)]
        if prefix and prefix.group(1) in values:
            named.insert(0, prefix.group(1))
        raise _source_of(sources, named).error(message) from None
    try:
        _check_task_names(task, model)
    except ModelError as exc:
        key = getattr(exc, "wbc_key", None)
        known = model.keyframes if key == "target" else model.frame_names()
        raise _source_of(sources, [key] if key else []).error(
            str(exc).split(": ", 1)[-1] + did_you_mean(getattr(task, key), known)) from None
    return task


def _source_of(sources: list[Node], keys: list[str]) -> Node:
    """The node that set one of ``keys``: the last source (the scenario's override) that sets
    any, the first of them it sets; else the first source (the stack's entry) as a whole."""
    for source in reversed(sources):
        for key in keys:
            if source.has(key):
                return source.child(key)
    return sources[0]


def check_stack(path: Path) -> list[Task]:
    """Validate a stack file on its own (keys, types, values, names, levels), without a robot.

    Frames, joints and keyframes can only be checked against a robot: a scenario that uses the
    stack checks them.
    """
    _, entries = load_stack(Path(path))
    return build_stack(entries, None)


def _check_task_names(task: Task, model: RobotModel | None) -> None:
    if model is None:
        return
    try:
        for attr in ("frame", "task_frame", "origin"):
            name = getattr(task, attr, None)
            if isinstance(name, str) and name not in ("world", "local"):
                key = attr
                model.frame_id(name)
        target = getattr(task, "target", None)
        if isinstance(target, str) and target != "initial":
            key = "target"
            model.keyframe(target)
    except ModelError as exc:
        exc.wbc_key = key  # which YAML key named it
        raise


def _convert(node: Node, hint: Any, key: str, model: RobotModel) -> Any:
    """Validate a task parameter against its annotation and convert it."""
    # a union's members; any other hint (list[str] included) is itself
    union = typing.get_origin(hint) in (typing.Union, types.UnionType)
    args = set(typing.get_args(hint)) if union else {hint}
    is_gain = key in ("kp", "kd")
    if node.value is None and type(None) in args:
        return None
    if isinstance(node.value, list):
        if any(typing.get_origin(a) is list for a in args):
            inner = next(typing.get_args(a)[0] for a in args if typing.get_origin(a) is list)
            items = node.sequence()
            if inner is bool:
                return [n.boolean() for n in items]
            if inner is str:
                return [n.string() for n in items]
            return [n.number(0.0 if is_gain else None) for n in items]
        raise node.fail(_describe(args))
    if bool in args and isinstance(node.value, bool):
        return node.value
    if int in args and float not in args:
        return node.integer(0 if key == "level" else None)
    if float in args:
        minimum = 0.0 if (is_gain or key in ("weight", "margin", "max_acceleration",
                                             "max_velocity", "acceleration", "force")) else None
        return node.number(minimum)
    if str in args:
        return node.string()
    raise node.fail(_describe(args))


def _describe(args: set) -> str:
    names = []
    for a in args:
        if a is type(None):
            continue
        if typing.get_origin(a) is list:
            names.append(f"a list of {typing.get_args(a)[0].__name__}")
        else:
            names.append({float: "a number", int: "an integer", str: "a string",
                          bool: "true or false"}.get(a, str(a)))
    return " or ".join(sorted(names))


def build_stack(entries: list[Node], model: RobotModel,
                overrides: Node | None = None) -> list[Task]:
    tasks, seen = [], {}
    task_sources: list[list[Node]] = []
    names = {e.value.get("name") for e in entries
             if isinstance(e.value, dict) and isinstance(e.value.get("name"), str)}
    if overrides is not None:
        overrides.mapping()
        for name, node in overrides.items():
            if name not in names:
                raise node.error(f"no task {name!r} in the stack; it has: "
                                 f"{', '.join(sorted(str(n) for n in names))}"
                                 f"{did_you_mean(name, names)}")
    for entry in entries:
        entry.mapping(None, {"name", "type"})
        name = entry.child("name").string()
        if name in seen:
            raise entry.child("name").error(
                f"duplicate task name {name!r} (first at line {seen[name]})")
        seen[name] = entry.line
        override = overrides.child(name).mapping() if (overrides is not None
                                                       and overrides.has(name)) else None
        tasks.append(build_task(entry, model, override))
        task_sources.append([entry] + ([override] if override is not None else []))
    by_name = {t.name: t for t in tasks}
    for task, sources in zip(tasks, task_sources, strict=True):
        try:
            task.bind(by_name)
        except ValueError as exc:  # a task naming another: point at the key it names
            message = str(exc)
            named = [k for k in _task_parameters(type(task))  # "<task>.<key>: …"
                     if re.search(rf"\b{re.escape(task.name)}\.{re.escape(k)}\b", message)]
            raise _source_of(sources, named).error(message) from None
    levels = sorted({t.level for t in tasks})
    expected = list(range(levels[0], levels[0] + len(levels)))
    if levels != expected and levels != list(range(len(levels))):
        gap = next(k for k in range(levels[0], levels[-1] + 1) if k not in levels)
        above = min(lv for lv in levels if lv > gap)
        i = next(i for i, t in enumerate(tasks) if t.level == above)
        entry = entries[i]
        node = entry.child("level") if entry.has("level") else entry
        if overrides is not None and overrides.has(tasks[i].name) and overrides.child(
                tasks[i].name).has("level"):
            node = overrides.child(tasks[i].name).child("level")
        raise node.error(f"task {tasks[i].name!r} is at level {above} but no task is at level "
                         f"{gap} (levels used: {', '.join(map(str, levels))}); levels must be "
                         f"consecutive")
    return tasks


# ---------------------------------------------------------------------------- references
def _initial_frame(model: RobotModel, q0: np.ndarray, frame: str) -> tuple[np.ndarray, np.ndarray]:
    model.update(q0, np.zeros(model.nv))
    return model.frame_position(frame).copy(), model.frame_rotation(frame).copy()


def _point(node: Node, initial: np.ndarray) -> np.ndarray:
    if node.value == "initial":
        return initial.copy()
    return node.vector(initial.size)


def _rotation(node: Node, initial: np.ndarray) -> np.ndarray:
    """An orientation: 'initial', {rpy: […]}, {rpy_deg: […]} or {quat_wxyz: […]}."""
    if node.value == "initial":
        return initial.copy()
    node.mapping({"rpy", "rpy_deg", "quat_wxyz"})
    if len(node.value) != 1:
        raise node.fail("exactly one of rpy, rpy_deg, quat_wxyz, or 'initial'")
    key = next(iter(node.value))
    v = node.child(key).vector(4 if key == "quat_wxyz" else 3)
    if key == "rpy":
        if np.any(np.abs(v) > 2 * np.pi):  # no angle needs more than a turn: degrees
            raise node.child(key).error(
                f"found {[float(f'{x:g}') for x in v]}, angles beyond 2π rad (a full turn): "
                f"these look like degrees; write rpy_deg: […] for degrees, rpy in radians")
        return refs.rotation_from_rpy(v)
    if key == "rpy_deg":
        return refs.rotation_from_rpy(np.deg2rad(v))
    norm = np.linalg.norm(v)
    if norm < 1e-9:
        raise node.child(key).fail("a non-zero quaternion")
    w, x, y, z = v / norm
    import pinocchio as pin

    return pin.Quaternion(w, x, y, z).toRotationMatrix()


TRAJECTORY_KEYS = {
    "setpoint": ({"value"}, set()),
    "min_jerk": ({"goal"}, {"start", "t0", "duration"}),
    "circle": ({"center", "radius", "plane", "frequency_hz"}, {"phase"}),
    "sinusoid": ({"amplitude", "frequency_hz"}, {"offset", "phase"}),
    "waypoints": ({"points"}, set()),
}


def build_trajectory(node: Node, initial: np.ndarray, extra: set[str] = frozenset()
                     ) -> refs.Trajectory:
    """A vector trajectory of initial.size components from its YAML mapping."""
    node.mapping(None, {"type"})
    kind = node.child("type").string(tuple(TRAJECTORY_KEYS))
    required, optional = TRAJECTORY_KEYS[kind]
    node.mapping(required | optional | {"type"} | set(extra), required)
    n = initial.size
    if kind == "setpoint":
        return refs.SetPoint(_point(node.child("value"), initial))
    if kind == "min_jerk":
        start = _point(node.child("start"), initial) if node.has("start") else initial.copy()
        t0 = node.child("t0").number(0.0) if node.has("t0") else 0.0
        duration = node.child("duration").number(0.0, strict_min=True) if node.has(
            "duration") else 1.0
        return refs.MinJerk(start, _point(node.child("goal"), initial), t0, duration)
    if kind == "circle":
        if n != 3:
            raise node.error("a circle reference needs a 3-D quantity (a position)")
        return refs.Circle(
            _point(node.child("center"), initial),
            node.child("radius").number(0.0, strict_min=True),
            node.child("plane").string(("xy", "yz", "xz")),
            node.child("frequency_hz").number(0.0),
            node.child("phase").number() if node.has("phase") else 0.0,
        )
    if kind == "sinusoid":
        offset = _point(node.child("offset"), initial) if node.has("offset") else initial.copy()
        amp = _broadcast(node.child("amplitude"), n)
        freq = _broadcast(node.child("frequency_hz"), n, minimum=0.0)
        phase = _broadcast(node.child("phase"), n) if node.has("phase") else None
        return refs.Sinusoid(offset, amp, freq, phase)
    points = node.child("points").sequence()
    if not points:
        raise node.child("points").fail("a non-empty list of {t, value}")
    times, values = [], []
    for p in points:
        p.mapping({"t", "value"}, {"t", "value"})
        times.append(p.child("t").number(0.0))
        values.append(_point(p.child("value"), initial))
    if any(b <= a for a, b in itertools.pairwise(times)):
        raise node.child("points").error(f"waypoint times must increase strictly, got {times}")
    return refs.Waypoints(times, values)


def _broadcast(node: Node, n: int, minimum: float | None = None) -> np.ndarray:
    if isinstance(node.value, list):
        return node.vector(n, minimum)
    return np.full(n, node.number(minimum))


POSE_KEYS = {"type", "orientation"}


def build_pose_reference(node: Node, task: FrameTask, model: RobotModel,
                         q0: np.ndarray) -> PoseReference:
    """A frame task's reference: a position trajectory (in the task's coordinates) and/or an
    orientation, or for a ``euler_zxz`` task an angle trajectory (``angles``, rad)."""
    p0, R0 = _initial_frame(model, q0, task.frame)
    task.resolve_coordinate_frame(model)
    if "linear" in task.components:
        p0 = task.position_coordinates(p0)
    euler = task.representation == "euler_zxz"
    node.mapping()
    position = orientation = angles = None
    if node.has("type"):
        kind = node.child("type").string((*TRAJECTORY_KEYS, "pose_waypoints"))
        if kind == "pose_waypoints":
            return _pose_waypoints(node, task, p0, R0)
        if "linear" not in task.components:
            raise node.child("type").error(
                f"task {task.name!r} controls orientation only; give "
                f"'{'angles' if euler else 'orientation'}' instead")
        position = build_trajectory(node, p0, extra={"orientation", "angles"})
    if node.has("orientation"):
        if "angular" not in task.components:
            raise node.child("orientation").error(f"task {task.name!r} controls no orientation")
        if euler:
            raise node.child("orientation").error(
                f"task {task.name!r} is in Euler angles (representation: euler_zxz): give "
                "'angles', a trajectory of (psi, theta, phi) in rad")
        orientation = refs.FixedOrientation(_rotation(node.child("orientation"), R0))
    if node.has("angles"):
        if not euler:
            raise node.child("angles").error(
                f"task {task.name!r}: 'angles' needs representation: euler_zxz")
        angles = build_trajectory(node.child("angles"), task.angles(R0))
    if position is None and orientation is None and angles is None:
        raise node.fail("a trajectory (with 'type') and/or an "
                        f"'{'angles' if euler else 'orientation'}'")
    if position is not None and task.coordinates != "cartesian":
        _check_coordinates(node, position, task.coordinates)
    if angles is not None:
        _check_coordinates(node.child("angles"), angles, "euler_zxz")
    return PoseReference(position=position, orientation=orientation, angles=angles)


#: the coordinates whose values are bounded, by representation: (index, name, low, high)
COORDINATE_RANGES = {
    "cylindrical": [(0, "rho", 0.0, np.inf)],
    "spherical": [(0, "rho", 0.0, np.inf), (2, "phi", 0.0, np.pi)],
    "euler_zxz": [(1, "theta", 0.0, np.pi)],
}


def _check_coordinates(node: Node, trajectory: refs.Trajectory, representation: str) -> None:
    """A reference's set points, waypoints or minimum-jerk ends inside the representation's
    ranges (ρ ≥ 0; the polar angle φ and Euler θ in [0, π]): outside, the reference would
    drive the frame into the representation's singularity and hold it there."""
    values = [getattr(trajectory, key) for key in ("value", "start", "goal")
              if hasattr(trajectory, key)] + list(getattr(trajectory, "points", []))
    for value in values:
        for i, label, low, high in COORDINATE_RANGES[representation]:
            if not low - 1e-6 <= value[i] <= high + 1e-6:  # π written to 7 digits
                raise node.error(
                    f"{label} = {value[i]:g} in {[float(f'{v:.6g}') for v in value]}: "
                    f"{representation} coordinates need {label} in [{low:g}, "
                    f"{'inf' if high == np.inf else f'{high:.6g}'}]")


def _pose_waypoints(node: Node, task: FrameTask, p0: np.ndarray, R0: np.ndarray
                    ) -> PoseReference:
    """Waypoints of a pose; of a position or an orientation only for a task that controls only
    that (a waypoint may then not give the other)."""
    node.mapping({"type", "points"}, {"points"})
    if task.representation == "euler_zxz":
        raise node.child("type").error(
            f"task {task.name!r} is in Euler angles: give the position's trajectory with "
            "'type' and the angles' with 'angles' (waypoints of (psi, theta, phi) in rad)")
    points = node.child("points").sequence()
    controls = {"position": "linear" in task.components,
                "orientation": "angular" in task.components}
    keys = [k for k, on in controls.items() if on]
    if not points:
        raise node.child("points").fail(f"a non-empty list of {{t, {', '.join(keys)}}}")
    times, positions, rotations = [], [], []
    for p in points:
        p.mapping({"t", *keys}, {"t"})
        times.append(p.child("t").number(0.0))
        positions.append(_point(p.child("position"), p0) if p.has("position")
                         else (positions[-1] if positions else p0))
        rotations.append(_rotation(p.child("orientation"), R0) if p.has("orientation")
                         else (rotations[-1] if rotations else R0))
    if any(b <= a for a, b in itertools.pairwise(times)):
        raise node.child("points").error(f"waypoint times must increase strictly, got {times}")
    return PoseReference(
        position=refs.Waypoints(times, positions) if controls["position"] else None,
        orientation=refs.OrientationWaypoints(times, rotations) if controls["orientation"]
        else None)


def apply_reference(task: Task, node: Node, model: RobotModel, q0: np.ndarray) -> None:
    if hasattr(task, "set_wrench") and node.has("wrench"):  # force task: 6-D wrench trajectory
        task.set_wrench(build_trajectory(node.child("wrench"), np.zeros(6)))
        pose = {k: v for k, v in node.value.items() if k != "wrench"}
        if not pose:
            return
        node = Node(pose, node.file, node.line, node.path)
    if isinstance(task, FrameTask):
        reference = build_pose_reference(node, task, model, q0)
        try:
            task.set_reference(reference)  # the task's own checks (a circle in coordinates, …)
        except ValueError as exc:
            raise node.child("type").error(str(exc)) if node.has("type") else node.error(
                str(exc)) from None
        return
    if isinstance(task, CoMTask):  # a CoM trajectory [m] (com, capture_point)
        model.update(q0, np.zeros(model.nv))
        task.set_reference(build_trajectory(node, model.com.copy()))
        return
    if task.type_name == "angular_momentum":  # k_G reference [kg·m²/s], from zero
        task.set_reference(build_trajectory(node, np.zeros(3)))
        return
    if task.type_name == "posture":
        q_idx = [model.joint_index(j)[0] for j in model.actuated_names()]
        task.set_reference(build_trajectory(node, np.asarray(q0)[q_idx]))
        return
    raise node.error(f"task {task.name!r} ({task.type_name}) takes no reference")


# ---------------------------------------------------------------------------- scenarios
SCENARIO_KEYS = {
    "description", "robot", "scene", "stack", "overrides", "controller", "initial",
    "references", "plant", "disturbances", "duration", "expect", "seed", "variants", "metrics",
    "regression", "faults",
}
REGRESSION_KEYS = {"duration"}
CONTROLLER_KEYS = {"formulation", "solver", "rate_hz", "metric", "safe_damping", "osc_damping",
                   "safe_mode_after", "singularity_threshold", "singularity_damping", "backend",
                   "model_parameters", "payload_estimation"}
PAYLOAD_ESTIMATION_KEYS = {"frame", "source", "force_sensor", "torque_sensor",
                           "joint_torque_sensors", "observer_gain", "bandwidth_hz", "memory_s",
                           "noise", "delay_steps", "apply_time_s"}
MODEL_PARAMETER_KEYS = {"description", "bodies", "scenario", "variant", "settings", "duration_s",
                        "condition_number", "residual_rms_Nm", "gravity_rel_error_max",
                        "mass_matrix_rel_error_max", "payloads", "mass_rel_error",
                        "com_error_mm"}
PAYLOAD_KEYS = {"mass", "com", "inertia"}
BODY_KEYS = {"mass", "com", "inertia", "viscous_friction", "coulomb_friction"}
PLANT_KEYS = {"payload", "mass_scale", "timestep", "noise", "delay_steps", "joint_damping",
              "joint_friction", "sensors"}
SENSOR_MODEL_KEYS = {"preset", "noise", "bias", "drift", "bandwidth_hz", "delay_steps"}


def merge(base: Any, override: Any) -> Any:
    """Deep merge of YAML data: mappings merge key by key, anything else is replaced.

    A mapping tagged ``!replace`` replaces the inherited one wholesale; a key whose value is
    ``!delete`` removes the inherited key (left in place, and refused by `_no_delete_left`,
    when there is none to remove).
    """
    if isinstance(base, dict) and isinstance(override, dict) and not getattr(
            override, "replace", False):
        out = _Map(base)  # a plain dict too (from --set) gets line bookkeeping
        lines = dict(getattr(base, "lines", {}))
        for key, value in override.items():
            if value is DELETE and key in base:
                del out[key]
                lines.pop(key, None)
                continue
            out[key] = merge(base[key], value) if key in base else value
            lines[key] = getattr(override, "lines", {}).get(key, lines.get(key))
        out.lines = lines
        out.line = getattr(base, "line", 1)
        return out
    return override


def _no_delete_left(node: Node) -> None:
    """Refuse a ``!delete`` that removed nothing (a key the base does not have, or the base
    file itself)."""
    if node.value is DELETE:
        raise node.error("!delete removes a key inherited from the base (in a variant or "
                         "--set), but there is no such key here to remove")
    if isinstance(node.value, dict):
        for key, child in node.items():
            if node.path or key != "variants":  # a variant's own !delete is merged when built
                _no_delete_left(child)
    elif isinstance(node.value, list):
        for child in node.sequence():
            _no_delete_left(child)


def _scenario_mapping(node: Node, doc: Node, allowed: set[str],
                      required: set[str] = frozenset()) -> Node:
    """``node.mapping(allowed, required)`` for a scenario or a variant; an unknown key that is
    a task of the scenario's stack (or ``tasks``) says where task changes go."""
    try:
        return node.mapping(allowed, required)
    except ConfigError as exc:
        key = exc.path.rpartition(".")[2]
        if not exc.message.startswith("unknown key"):
            raise
        if key == "tasks":
            raise ConfigError(exc.file, exc.line, exc.path, "a scenario does not list tasks: "
                              "they are in its stack file ('stack:'); change a task's keys "
                              "under overrides: {task: {key: value}}") from None
        try:
            _, entries = load_stack(resolve_path(doc.child("stack")))
            names = {e.value.get("name") for e in entries
                     if isinstance(e.value, dict) and isinstance(e.value.get("name"), str)}
        except ConfigError:
            names = set()
        if key in names:
            raise ConfigError(exc.file, exc.line, exc.path,
                              f"unknown key; {key!r} is a task of the stack: change its keys "
                              f"under overrides: {{{key}: {{…}}}}, its reference under "
                              f"references: {{{key}: {{…}}}}") from None
        raise


def _not_a_stack(doc: Node) -> None:
    """A task stack given where a scenario is expected: say so instead of 'unknown key'."""
    if isinstance(doc.value, dict) and "tasks" in doc.value and "robot" not in doc.value:
        raise doc.child("tasks").error(
            "this is a task stack, not a scenario: a scenario names it under 'stack:' "
            "(wbc validate checks a stack on its own)")


def scenario_variants(path: Path) -> list[str]:
    """The names of a scenario file's variants (without building anything)."""
    doc = root(path)
    _not_a_stack(doc)
    _scenario_mapping(doc, doc, SCENARIO_KEYS)
    if not doc.has("variants"):
        return []
    return [k for k, _ in doc.child("variants").mapping().items()]


def load_scenario(path: Path, variant: str | None = None, settings: list[str] | None = None,
                  formulation: str | None = None, solver: str | None = None,
                  duration: float | None = None, seed: int | None = None,
                  quick: bool = False, max_steps: int | None = None,
                  dry_run: bool = False) -> Scenario:
    """Build a runnable `Scenario` from a file (and one of its variants, and overrides).

    Precedence, lowest first: the file, the variant, each ``--set key.path=value`` in order,
    then the explicit arguments (formulation, solver, duration, seed). ``quick`` runs for the
    scenario's own ``regression: {duration: T}`` (if it has one) instead of ``duration``; an
    explicit ``duration`` wins over both. ``max_steps`` refuses a run of more control steps
    (before anything is allocated; `MAX_RECORDED_STEPS` for a recorded run). ``dry_run``
    also runs a few steps of a throwaway copy to check the metric names (`check_scenario`).
    """
    path = Path(path)
    if formulation is not None and formulation not in FORMULATIONS:
        raise ConfigError("--formulation", None, "",
                          f"found {formulation!r}; expected one of {', '.join(FORMULATIONS)}")
    if solver is not None and solver not in available_solvers():
        raise ConfigError("--solver", None, "",
                          f"found {solver!r}; expected one of {', '.join(available_solvers())}")
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise ConfigError("--duration", None, "", f"found {duration!r}; expected a number > 0")
    if seed is not None and seed < 0:
        raise ConfigError("--seed", None, "", f"found {seed!r}; expected an integer >= 0")
    doc = root(path)
    _not_a_stack(doc)
    _scenario_mapping(doc, doc, SCENARIO_KEYS, {"robot", "stack", "duration"})
    data = doc.value
    name = path.stem
    if variant is not None:
        variants = doc.child("variants").mapping() if doc.has("variants") else None
        if variants is None or not variants.has(variant):
            known = ", ".join(k for k, _ in variants.items()) if variants else "none"
            raise doc.error(f"no variant {variant!r}; the file has: {known}")
        vnode = _scenario_mapping(variants.child(variant), doc, SCENARIO_KEYS - {"variants"})
        data = merge(data, vnode.value)
        name = f"{name}[{variant}]"
    set_keys = []
    for text in settings or []:
        if text.partition("=")[0].strip().split(".")[0] == "variants":
            # the variant is already merged: editing its definition would change nothing
            raise ConfigError("--set", None, text.partition("=")[0].strip(),
                              "cannot edit a variant's definition (it is merged before --set "
                              "applies); set the key itself together with --variant, e.g. "
                              "--variant V --set disturbances=[...]")
        data = merge(data, _setting(text, path, data))
        set_keys.append(text.partition("=")[0].strip())
    cli = {}
    if formulation is not None:
        cli.setdefault("controller", {})["formulation"] = formulation
    if solver is not None:
        cli.setdefault("controller", {})["solver"] = solver
    if duration is not None:
        cli["duration"] = duration
    if seed is not None:
        cli["seed"] = seed
    if cli:
        data = merge(data, cli)
    doc = Node(data, path, getattr(data, "line", 1), "")
    try:
        doc.mapping(SCENARIO_KEYS, {"robot", "stack", "duration"})
        _no_delete_left(doc)
        return _build_scenario(doc, name, quick=quick and duration is None,
                               explicit_duration=duration is not None, max_steps=max_steps,
                               dry_run=dry_run)
    except ConfigError as exc:
        # say so when the offending value came from the command line or a variant
        note = []
        for key in reversed(set_keys):
            if exc.path and (exc.path == key or exc.path.startswith((key + ".", key + "["))
                             or key.startswith(exc.path + ".")):
                note.append(f"set by --set {key}=…")
                break
        if variant is not None and exc.file == path:
            note.append(f"building variant {variant!r}")
        if not note:
            raise
        raise ConfigError(exc.file, exc.line, exc.path,
                          f"{exc.message} ({'; '.join(note)})") from None


def _setting(text: str, path: Path, data: Any = None) -> dict:
    """``key.path=value`` (value parsed as YAML) as a nested mapping.

    Keys that themselves contain dots (metric names under ``expect:``) are matched against the
    keys present in ``data``: at each level the longest dotted run naming an existing key wins.
    """
    if "=" not in text:
        raise ConfigError("--set", None, text, "expected key.path=value")
    key, _, raw = text.partition("=")
    try:
        loader = _Loader(raw)
        try:
            value = loader.get_single_data()
        finally:
            loader.dispose()
    except yaml.YAMLError:
        raise ConfigError("--set", None, key, f"cannot parse value {raw!r}") from None
    parts = key.strip().split(".")
    if not all(parts):
        raise ConfigError("--set", None, key, "empty key in the path")
    keys, level = [], data
    while parts:
        n = next((n for n in range(len(parts), 1, -1) if isinstance(level, dict)
                  and ".".join(parts[:n]) in level), 1)
        keys.append(".".join(parts[:n]))
        parts = parts[n:]
        level = level.get(keys[-1]) if isinstance(level, dict) else None
    out: Any = value
    for part in reversed(keys):
        out = {part: out}
    return out


#: the most control steps a recorded run (`wbc.scenario.run`: every series kept per step) may
#: have: 2·10⁶ (2000 s at 1 kHz, a few GB of series for the biped); `wbc soak` keeps no
#: per-step series and has no such limit
MAX_RECORDED_STEPS = 2_000_000
#: control steps of the dry run of `check_scenario`
DRY_RUN_STEPS = 3


def _build_scenario(doc: Node, name: str, quick: bool = False,
                    explicit_duration: bool = False, max_steps: int | None = None,
                    dry_run: bool = False) -> Scenario:
    robot_path = resolve_path(doc.child("robot"))
    scene_path = resolve_path(doc.child("scene")) if doc.has("scene") else robot_path
    try:
        model = load_robot_model(robot_path)
    except ModelError as exc:
        raise doc.child("robot").error(str(exc)) from None

    ctrl = doc.child("controller").mapping(CONTROLLER_KEYS) if doc.has("controller") else None
    formulation = _opt(ctrl, "formulation", lambda n: n.string(FORMULATIONS),
                       DEFAULT_FORMULATION)
    solver = _opt(ctrl, "solver", lambda n: n.string(available_solvers()), "proxsuite")
    rate = _opt(ctrl, "rate_hz", lambda n: n.number(0.0, strict_min=True), 1000.0)
    metric = _opt(ctrl, "metric", lambda n: n.string(("dynamic", "kinematic")), "dynamic")
    safe_damping = _opt(ctrl, "safe_damping", lambda n: n.number(0.0), 1.0)
    osc_damping = _opt(ctrl, "osc_damping", lambda n: n.number(0.0), 1e-4)
    singularity = SingularityDamping(
        _opt(ctrl, "singularity_threshold", lambda n: n.number(0.0), SINGULARITY_THRESHOLD),
        _opt(ctrl, "singularity_damping", lambda n: n.number(0.0, strict_min=True), None))
    backend = _opt(ctrl, "backend", lambda n: n.string(BACKENDS), "auto")
    duration = doc.child("duration").number(0.0, strict_min=True)
    full_duration, short = duration, None
    if doc.has("regression"):
        reg = doc.child("regression").mapping(REGRESSION_KEYS)
        if reg.has("duration") and not explicit_duration:  # an explicit duration wins
            short = reg.child("duration").number(0.0, strict_min=True)
            if short > duration:
                raise reg.child("duration").fail(f"a number <= duration ({duration:g} s)")
            if quick:
                duration = short
    seed = doc.child("seed").integer(0) if doc.has("seed") else 0

    q0 = _initial_configuration(doc.child("initial") if doc.has("initial") else None, model)

    stack_node = doc.child("stack")
    stack_path = resolve_path(stack_node)
    if _kind_of(stack_path) == "scenario":
        raise stack_node.fail("a task stack (a file with 'tasks:'); this file is a scenario")
    _, entries = load_stack(stack_path)
    overrides = doc.child("overrides") if doc.has("overrides") else None
    tasks = build_stack(entries, model, overrides)
    by_name = {t.name: t for t in tasks}

    if doc.has("references"):
        for task_name, node in doc.child("references").mapping().items():
            if task_name not in by_name:
                raise node.error(f"no task {task_name!r} in the stack; it has: "
                                 f"{', '.join(by_name)}{did_you_mean(task_name, by_name)}")
            apply_reference(by_name[task_name], node, model, q0)

    plant_node = doc.child("plant").mapping(PLANT_KEYS) if doc.has("plant") else None
    payload = None
    if plant_node is not None and plant_node.has("payload"):
        pn = plant_node.child("payload").mapping({"body", "mass", "offset"}, {"body", "mass"})
        payload = Payload(pn.child("body").string(), pn.child("mass").number(0.0),
                          tuple(pn.child("offset").vector(3)) if pn.has("offset")
                          else (0.0, 0.0, 0.0))
    mass_scale = _opt(plant_node, "mass_scale", lambda n: n.number(0.0, strict_min=True), 1.0)
    timestep = _opt(plant_node, "timestep", lambda n: n.number(0.0, strict_min=True), None)
    noise = None
    if plant_node is not None and plant_node.has("noise"):
        nn = plant_node.child("noise").mapping({"q", "v"})
        noise = SensorNoise(q=_opt(nn, "q", lambda n: n.number(0.0), 0.0),
                            v=_opt(nn, "v", lambda n: n.number(0.0), 0.0))
    sensors = _sensor_models(plant_node.child("sensors")) \
        if plant_node is not None and plant_node.has("sensors") else {}
    plant_options = dict(
        sensors=sensors, mass_scale=mass_scale, timestep=timestep, noise=noise, seed=seed,
        delay_steps=_opt(plant_node, "delay_steps", lambda n: n.integer(0), 0),
        joint_damping=_opt(plant_node, "joint_damping", _number_or_vector, 0.0),
        joint_friction=_opt(plant_node, "joint_friction", _number_or_vector, 0.0))
    scene_node = doc.child("scene" if doc.has("scene") else "robot")
    try:
        plant = Plant(scene_path, model, payload=payload, **plant_options)
    except PlantError as exc:
        message = str(exc)
        if payload is not None and message.startswith("payload body"):
            bodies = _plant_names(Plant(scene_path, model, **plant_options), "body")
            body = plant_node.child("payload").child("body")
            raise body.error(f"the plant has no body {payload.body!r}; it has: "
                             f"{', '.join(bodies)}{did_you_mean(payload.body, bodies)}") from None
        key = next((k for k in ("joint_damping", "joint_friction") if message.startswith(k)),
                   None)
        if message.startswith("the plant has no sensor"):  # a name under plant.sensors
            (name,) = [n for n in sensors if f"'{n}'" in message]
            raise plant_node.child("sensors").child(name).error(message) from None
        if message.startswith("sensors."):  # sensors.NAME.KEY: …
            name, key_and_message = message.removeprefix("sensors.").split(".", 1)
            sensor_key, text = key_and_message.split(": ", 1)
            raise plant_node.child("sensors").child(name).child(sensor_key).error(text) \
                from None
        node = plant_node.child(key) if key and plant_node is not None else scene_node
        raise node.error(message.removeprefix(f"{key}: ") if key else message) from None
    except ValueError as exc:  # MuJoCo's compile errors
        raise scene_node.error(str(exc)) from None
    if doc.has("disturbances"):
        plant.disturbances = [_disturbance(n, plant) for n in doc.child("disturbances").sequence()]
    if doc.has("faults"):  # the schema and its checks live in wbc.faults
        from wbc.faults import build_faults

        plant.faults = build_faults(doc.child("faults"), model.joint_names,
                                    model.actuated_names(), list(model.sensors))

    dt = 1.0 / rate
    substeps = dt / plant.timestep
    if abs(substeps - round(substeps)) > 1e-6 or round(substeps) < 1:
        node = ctrl.child("rate_hz") if ctrl is not None and ctrl.has("rate_hz") else doc
        raise node.fail(f"a control rate whose period is a multiple of the plant timestep "
                        f"{plant.timestep:g} s")
    safe_mode_after = _opt(ctrl, "safe_mode_after", lambda n: n.integer(1), 200)
    controller_model = model
    if ctrl is not None and ctrl.has("model_parameters"):
        controller_model = _model_with_parameters(model, ctrl.child("model_parameters"))
    payload_estimator = None
    if ctrl is not None and ctrl.has("payload_estimation"):
        payload_estimator = _payload_estimator(ctrl.child("payload_estimation"),
                                               controller_model, dt)
    try:
        form = make_formulation(formulation, solver, metric, osc_damping, singularity)
        controller = Controller(controller_model, tasks, form, dt=dt, safe_damping=safe_damping,
                                safe_mode_after=safe_mode_after, backend=backend,
                                payload_estimator=payload_estimator)
        controller.initialize(q0)
    except NotCompilableError as exc:
        raise ctrl.child("backend").error(str(exc)) from None
    except ValueError as exc:  # a task refusing its values: point at the key it names
        message = str(exc)
        name, _, rest = message.partition(": ")
        if name in by_name:
            sources = [e for e in entries if isinstance(e.value, dict)
                       and e.value.get("name") == name]
            if overrides is not None and overrides.has(name):
                sources.append(overrides.child(name))
            named = sorted((k for s in sources for k in s.value
                            if re.search(rf"\b{re.escape(k)}\b", rest)), key=rest.find)
            raise _source_of(sources, named).error(message) from None
        raise doc.error(message) from None

    expectations = []
    if doc.has("expect"):
        for metric_name, node in doc.child("expect").mapping().items():
            node.mapping({"max", "min", "after_s"})
            if not (node.has("max") or node.has("min")):
                raise node.error("expected 'max' and/or 'min'")
            lo = node.child("min").number() if node.has("min") else None
            hi = node.child("max").number() if node.has("max") else None
            if lo is not None and hi is not None and lo > hi:
                raise node.error(f"min {lo:g} > max {hi:g}")
            after = node.child("after_s").number(0.0) if node.has("after_s") else 0.0
            for end, what in ((full_duration, "the run"), (short, "the regression run")):
                if end is not None and after >= end:
                    raise node.child("after_s").fail(f"a time before the end of {what} "
                                                     f"({end:g} s)")
            expectations.append(Expectation(metric_name, hi, lo, after))
    steps = round(duration / dt)
    if max_steps is not None and steps > max_steps:
        node = doc.child("duration")
        raise node.error(f"found {duration:g} s at {rate:g} Hz: {steps:.3g} control steps; a "
                         f"recorded run has at most {max_steps:,} (its series are kept in "
                         f"memory; `wbc soak` runs longer without them)")
    metric_nodes = doc.child("metrics").sequence() if doc.has("metrics") else []
    providers = [build_metric(n, model) for n in metric_nodes]
    for node, provider in zip(metric_nodes, providers, strict=True):
        _check_metric_names(node, plant, model, by_name)
        missing = provider.missing(controller)
        if missing is not None:
            raise node.child("type").error(f"metric {provider.type_name!r} needs {missing}")
    description = doc.child("description").string() if doc.has("description") else ""
    scenario = Scenario(metric_providers=providers, name=name, description=description,
                        source=doc.file, model=model,
                        controller=controller, plant=plant, q0=q0, duration=duration,
                        expectations=expectations, formulation=formulation, solver=solver,
                        seed=seed, settings={"rate_hz": rate, "metric": metric})
    if dry_run:
        _dry_run(scenario, metric_nodes, doc.child("expect") if doc.has("expect") else None)
    return scenario


#: constructor keywords of metric providers that name MuJoCo objects of the plant
_METRIC_NAME_KINDS = {"geom": "geom", "floor_geom": "geom", "site": "site", "sites": "site",
                      "body": "body", "torso": "body"}


def _check_metric_names(entry: Node, plant: Plant, model: RobotModel,
                        tasks: dict[str, Task]) -> None:
    """The names a metric entry gives (geoms, sites, bodies of the plant; frames of the
    model; tasks of the stack) exist."""
    for key, node in entry.items():
        kind = _METRIC_NAME_KINDS.get(key)
        if kind is not None:
            known = _plant_names(plant, kind)
        elif key == "frame":
            kind, known = "frame", model.frame_names()
        elif key == "task":
            kind, known = "task", list(tasks)
        else:
            continue
        for item in (node.sequence() if isinstance(node.value, list) else [node]):
            if isinstance(item.value, str) and item.value not in known:
                raise item.error(f"the {'stack' if kind == 'task' else 'plant'} has no {kind} "
                                 f"{item.value!r}{did_you_mean(item.value, known)}; it has: "
                                 f"{', '.join(known)}")


def _refusing_at(node: Node, type_name: str, record):
    """A metric provider's ``record`` whose refusal (a name the plant lacks, a quantity it
    cannot compute at this state) is a `ConfigError` at the provider's entry."""

    def checked(*args, **kwargs):
        try:
            return record(*args, **kwargs)
        except (ValueError, np.linalg.LinAlgError) as exc:
            message = str(exc).removeprefix(f"{type_name}: ")
            raise node.error(f"{type_name}: {message} (at the start of the run)") from None

    return checked


def _dry_run(scenario: Scenario, metric_nodes: list[Node], expect: Node | None) -> None:
    """Run `DRY_RUN_STEPS` control steps and compute every metric: a metric provider that
    refuses the plant, or a threshold on a metric nothing in the scenario produces, is a
    mistake of the file. (Metrics under a provider's own prefix may appear only later in a
    run: those names are not refused.)"""
    import dataclasses

    from wbc.scenario import Recorder, compute_metrics, simulate

    short = dataclasses.replace(scenario, duration=DRY_RUN_STEPS * scenario.controller.dt)
    rec = Recorder(DRY_RUN_STEPS)
    for provider, node in zip(scenario.metric_providers, metric_nodes, strict=True):
        provider.record = _refusing_at(node, provider.type_name, provider.record)
    import logging

    logger = logging.getLogger("wbc")
    level = logger.level
    logger.setLevel(logging.CRITICAL + 1)  # a few steps of a check: not the run's messages
    try:
        simulate(short, rec)
    finally:
        logger.setLevel(level)
    produced = compute_metrics(rec.series(), scenario.model, 0.0, scenario.metric_providers)
    prefixes = {getattr(p, "name", None) or p.type_name for p in scenario.metric_providers}
    prefixes |= {p.type_name for p in scenario.metric_providers}
    if expect is None:
        return
    for name, node in expect.items():
        if name not in produced and name.rpartition(".")[0] not in prefixes:
            raise node.error(f"no metric {name!r} in this scenario; it has: "
                             f"{', '.join(sorted(produced))}{did_you_mean(name, produced)}")


def build_metric(entry: Node, model: RobotModel) -> MetricProvider:
    """A metric provider from ``{type: …, <constructor keywords>}`` (see `register_metric`)."""
    _, cls = _registered_class(entry, METRIC_TYPES, "metric", set())
    params = _task_parameters(cls)
    entry.mapping(set(params) | {"type"})
    values = {k: _convert(n, params[k][0], k, model) for k, n in entry.items() if k != "type"}
    try:
        return cls(**values)
    except (TypeError, ValueError) as exc:
        raise entry.error(str(exc)) from None


def _plant_names(plant: Plant, kind: str) -> list[str]:
    """The names of the plant's MuJoCo objects of a kind (body, geom, site)."""
    import mujoco

    obj = getattr(mujoco.mjtObj, f"mjOBJ_{kind.upper()}")
    count = {"body": plant.model.nbody, "geom": plant.model.ngeom, "site": plant.model.nsite}
    names = (mujoco.mj_id2name(plant.model, obj, i) for i in range(count[kind]))
    return [n for n in names if n]


def _model_with_parameters(model: RobotModel, node: Node) -> RobotModel:
    """``controller.model_parameters: FILE`` (written by ``wbc identify``): the controller's
    model with those bodies and that joint friction (`RobotModel.with_parameters`) and those
    payloads (`RobotModel.set_payload`); the plant and the metrics keep theirs. Per joint
    (``bodies``): ``mass`` [kg], ``com`` [m] and ``inertia`` [kg·m²] (xx, xy, yy, xz, yz, zz,
    about the centre of mass) in the joint's frame; optionally ``viscous_friction``
    [N·m·s/rad] and ``coulomb_friction`` [N·m] (the momentum observer takes them out of the
    measured torques). Per frame (``payloads``, ``wbc identify --payload``): the same three
    keys in the frame's axes."""
    doc = root(resolve_path(node)).mapping(MODEL_PARAMETER_KEYS)
    if not (doc.has("bodies") or doc.has("payloads")):
        raise doc.error("expected 'bodies' (wbc identify) and/or 'payloads' (wbc identify "
                        "--payload)")
    entries = doc.child("bodies").mapping().items() if doc.has("bodies") else []
    bodies, friction = {}, {}
    for name, entry in entries:
        entry.mapping(BODY_KEYS, {"mass", "com", "inertia"})
        xx, xy, yy, xz, yz, zz = entry.child("inertia").vector(6)
        inertia = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        bodies[name] = (entry.child("mass").number(0.0, strict_min=True),
                        entry.child("com").vector(3), inertia)
        friction[name] = tuple(entry.child(k).number(0.0) if entry.has(k) else 0.0
                               for k in ("viscous_friction", "coulomb_friction"))
    try:
        identified = model.with_parameters(bodies, friction) if bodies else \
            model.copy(own_parameters=True)
    except ModelError as exc:  # it names the joint: point at that body's entry
        named = [entry for name, entry in entries if f"joint {name!r}" in str(exc)]
        raise (named[0] if named else doc.child("bodies")).error(str(exc)) from None
    for frame, entry in (doc.child("payloads").mapping().items() if doc.has("payloads")
                         else []):
        entry.mapping(PAYLOAD_KEYS, PAYLOAD_KEYS)
        if not identified.has_frame(frame):
            raise entry.error(f"no frame {frame!r} in the robot"
                              f"{did_you_mean(frame, identified.frame_names())}")
        xx, xy, yy, xz, yz, zz = entry.child("inertia").vector(6)
        body = PayloadBody(entry.child("mass").number(0.0, strict_min=True),
                           entry.child("com").vector(3),
                           np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]))
        if not body.is_physical():
            raise entry.child("inertia").error(
                "a rotational inertia about the centre of mass that is positive semidefinite "
                "and meets the triangle inequalities")
        identified.set_payload(frame, body.inertia_about_origin(), IDENTIFIED)
    return identified


def _payload_estimator(node: Node, model: RobotModel, dt: float) -> PayloadEstimator:
    """``controller.payload_estimation``: the keys of `wbc.payload.PayloadEstimator` (``frame``
    required; ``memory_s: null`` keeps every sample)."""
    node.mapping(PAYLOAD_ESTIMATION_KEYS, {"frame"})
    options: dict[str, Any] = {}
    for key in ("frame", "source", "force_sensor", "torque_sensor"):
        if node.has(key):
            options[key] = node.child(key).string()
    if node.has("joint_torque_sensors"):
        options["joint_torque_sensors"] = [n.string() for n in
                                           node.child("joint_torque_sensors").sequence()]
    for key in ("observer_gain", "bandwidth_hz", "apply_time_s"):
        if node.has(key):
            options[key] = node.child(key).number(0.0, strict_min=True)
    if node.has("memory_s"):
        memory = node.child("memory_s")
        options["memory_s"] = None if memory.value is None else memory.number(0.0,
                                                                               strict_min=True)
    if node.has("noise"):
        options["noise"] = tuple(np.ravel(_number_or_vector(node.child("noise"))))
    if node.has("delay_steps"):
        options["delay_steps"] = node.child("delay_steps").integer(0)
    try:
        return PayloadEstimator(model, dt=dt, **options)
    except PayloadError as exc:
        message = str(exc)
        key = message.partition(":")[0]
        if key in PAYLOAD_ESTIMATION_KEYS and node.has(key):
            raise node.child(key).error(message.partition(": ")[2]) from None
        raise node.error(message) from None


def _sensor_models(node: Node) -> dict[str, SensorModel]:
    """``plant.sensors``: MJCF sensor name → its `wbc.sensor_model.SensorModel` (a ``preset``
    and/or the fields; a scalar or one value per component)."""
    out = {}
    for name, entry in node.mapping().items():
        entry.mapping(SENSOR_MODEL_KEYS)
        fields: dict[str, Any] = {}
        for key in ("noise", "bias", "drift"):
            if entry.has(key):
                child = entry.child(key)
                minimum = 0.0 if key == "noise" else None
                fields[key] = tuple(child.vector(minimum=minimum)) \
                    if isinstance(child.value, list) else child.number(minimum)
        if entry.has("bandwidth_hz"):
            fields["bandwidth_hz"] = entry.child("bandwidth_hz").number(0.0, strict_min=True)
        if entry.has("delay_steps"):
            fields["delay_steps"] = entry.child("delay_steps").integer(0)
        preset = entry.child("preset").string() if entry.has("preset") else None
        try:
            out[name] = sensor_model_from_preset(preset, **fields)
        except SensorModelError as exc:
            key, text = str(exc).split(": ", 1)
            raise (entry.child(key) if entry.has(key) else entry).error(text) from None
    return out


def _number_or_vector(node: Node) -> float | np.ndarray:
    """A number ≥ 0, or a list of them (one per actuated joint: the plant checks the length)."""
    return node.vector(minimum=0.0) if isinstance(node.value, list) else node.number(0.0)


def _opt(node: Node | None, key: str, read, default):
    return read(node.child(key)) if node is not None and node.has(key) else default


def _initial_configuration(node: Node | None, model: RobotModel) -> np.ndarray:
    if node is None:
        return model.neutral()
    node.mapping({"q"}, {"q"})
    qn = node.child("q")
    if isinstance(qn.value, str):
        if qn.value not in model.keyframes:
            raise qn.fail(f"a keyframe of the robot ({', '.join(model.keyframes) or 'none'}) "
                          f"or a list of {model.nq} joint values")
        return model.keyframe(qn.value)
    q = qn.vector(model.nq)
    for i, name in enumerate(model.joint_names):
        if not model.q_min[i] - 1e-9 <= q[i] <= model.q_max[i] + 1e-9:
            raise qn.error(f"joint {name} = {q[i]:g} is outside its range "
                           f"[{model.q_min[i]:g}, {model.q_max[i]:g}]")
    return q


def _disturbance(node: Node, plant: Plant) -> Disturbance:
    node.mapping({"body", "start", "duration", "force", "torque"}, {"body", "start", "duration"})
    body = node.child("body").string()
    try:
        plant.body_id(body)
    except PlantError as exc:
        bodies = _plant_names(plant, "body")
        raise node.child("body").error(f"{exc}; it has: {', '.join(bodies)}"
                                       f"{did_you_mean(body, bodies)}") from None
    return Disturbance(
        body=body, start=node.child("start").number(0.0),
        duration=node.child("duration").number(0.0, strict_min=True),
        force=tuple(node.child("force").vector(3)) if node.has("force") else (0.0, 0.0, 0.0),
        torque=tuple(node.child("torque").vector(3)) if node.has("torque") else (0.0, 0.0, 0.0),
    )
