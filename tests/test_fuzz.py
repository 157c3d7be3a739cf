"""Property-based fuzzing of the YAML input (hypothesis), over every shipped file.

Each scenario of scenarios/ and each stack of tasks/ (run through a scenario that uses it) is
mutated once per example: a key removed, renamed (a near-miss spelling) or given a value of
another type or out of range (text, a wrong name, huge, tiny, NaN, infinite, negative, a list,
a mapping, null). `wbc.cli.validate_file` (what ``wbc validate`` and ``wbc run`` check first)
must then accept the file or raise a `ConfigError`: one line naming the file. Never another
exception, which the user would see as a traceback (exit 3). A file it accepts must also run,
cut to a few control steps, through the Python API.

Bounded: a fixed number of derandomized examples per file, no deadline (a build takes
0.1–0.5 s), variants other than the mutated one left out; about a minute on one core.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from wbc.cli import validate_file
from wbc.config import DELETE, ConfigError, load_scenario, load_yaml
from wbc.resources import data_root
from wbc.scenario import run

ROOT = data_root()  # the shipped robots/, tasks/, scenarios/ (package data)
SCENARIOS = sorted((ROOT / "scenarios").glob("*.yaml"))
STACKS = sorted((ROOT / "tasks").glob("*.yaml"))
#: examples per file
EXAMPLES = 6


def plain(data):
    """wbc's YAML (YAML 1.2 numbers, line bookkeeping) as plain dicts and lists."""
    if isinstance(data, dict):
        return {k: plain(v) for k, v in data.items()}
    if isinstance(data, list):
        return [plain(v) for v in data]
    return data


def user_of(stack: Path) -> dict:
    """A shipped scenario that uses the stack (its variants left out)."""
    for path in SCENARIOS:
        scenario = plain(load_yaml(path))
        if Path(scenario["stack"]).name == stack.name:
            scenario.pop("variants", None)
            return scenario
    raise AssertionError(f"no scenario uses {stack}")


ODD_VALUES = st.one_of(
    st.none(), st.booleans(), st.integers(-10**12, 10**12),
    st.sampled_from([math.nan, math.inf, -math.inf, 1e300, -1e300, 1e-300, 0.0, -1.0, 1e9,
                     "nope", "ee_x", "initial", "yes", [], {}, [1, 2], [0.0] * 7]),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12),
    st.lists(st.floats(-1e3, 1e3), max_size=8),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=3),
)


def paths(data, prefix=()):
    """Every key path into nested mappings and lists."""
    yield prefix
    if isinstance(data, dict):
        for k, v in data.items():
            yield from paths(v, (*prefix, k))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            yield from paths(v, (*prefix, i))


def mutate(data, path, action, value):
    data = copy.deepcopy(data)
    if not path:
        return value if action == "replace" else data
    parent = data
    for key in path[:-1]:
        parent = parent[key]
    key = path[-1]
    if action == "delete":
        del parent[key]
    elif action == "rename" and isinstance(parent, dict):
        parent[f"{key}x"[1:] if len(str(key)) > 3 else f"{key}_x"] = parent.pop(key)
    else:
        parent[key] = value
    return data


class _Dumper(yaml.SafeDumper):
    """YAML out as wbc reads it back: a ``!delete`` value keeps its tag."""


_Dumper.add_representer(type(DELETE), lambda dumper, _: dumper.represent_scalar("!delete", ""))


def dump(data) -> str:
    return yaml.dump(data, Dumper=_Dumper, allow_unicode=True)


def absolute(scenario: dict, stack_path: Path | None) -> dict:
    s = copy.deepcopy(scenario)
    for key in ("robot", "scene", "stack"):
        if isinstance(s.get(key), str):
            s[key] = str(ROOT / s[key])
    if stack_path is not None:
        s["stack"] = str(stack_path)
    return s


def check(tmp: Path, scenario, stack: dict | None) -> None:
    """Validate (and, if valid, run a few steps of) a scenario, with its stack if given."""
    stack_path = None
    if stack is not None:
        stack_path = tmp / "stack.yaml"
        stack_path.write_text(dump(stack))
    path = tmp / "scenario.yaml"
    data = absolute(scenario, stack_path) if isinstance(scenario, dict) else scenario
    path.write_text(dump(data))
    try:
        validate_file(path)
    except ConfigError as exc:
        text = str(exc)
        assert text.startswith(str(tmp)), text  # names the file (the scenario or the stack)
        assert "\n" not in text, text
        return
    # accepted: it runs, cut short (without the thresholds, which the short run cannot meet)
    short = {k: v for k, v in data.items() if k not in ("expect", "variants", "regression")}
    path.write_text(dump(short))
    assert run(load_scenario(path, duration=0.005)).steps >= 1


def scenario_paths(scenario: dict) -> list[tuple]:
    return [p for p in paths(scenario) if p and p[0] not in ("robot", "scene", "stack")]


SETTINGS = settings(max_examples=EXAMPLES, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])


@pytest.mark.parametrize("file", SCENARIOS, ids=[p.stem for p in SCENARIOS])
@SETTINGS
@given(data=st.data())
def test_mutated_scenarios_are_accepted_or_rejected_cleanly(tmp_path_factory, file, data):
    scenario = plain(load_yaml(file))
    path = data.draw(st.sampled_from(scenario_paths(scenario)))
    if path[0] != "variants":
        scenario.pop("variants", None)  # the base only: each variant would be built too
    elif len(path) > 1:
        scenario["variants"] = {path[1]: scenario["variants"][path[1]]}
    action = data.draw(st.sampled_from(["delete", "rename", "replace"]))
    value = data.draw(ODD_VALUES)
    check(tmp_path_factory.mktemp("fuzz"), mutate(scenario, path, action, value), None)


@pytest.mark.parametrize("file", STACKS, ids=[p.stem for p in STACKS])
@SETTINGS
@given(data=st.data())
def test_mutated_stacks_are_accepted_or_rejected_cleanly(tmp_path_factory, file, data):
    stack = plain(load_yaml(file))
    path = data.draw(st.sampled_from([p for p in paths(stack) if p]))
    action = data.draw(st.sampled_from(["delete", "rename", "replace"]))
    value = data.draw(ODD_VALUES)
    check(tmp_path_factory.mktemp("fuzz"), user_of(file), mutate(stack, path, action, value))
