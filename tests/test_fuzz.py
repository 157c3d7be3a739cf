"""Property-based fuzzing of the YAML input (hypothesis).

Valid scenario and stack files are mutated (a key removed, renamed or given a value of another
type: text, huge, tiny, NaN, infinite, negative, a list, a mapping, null) and then validated
and, if valid, run for a few control steps. wbc must either accept the file or raise a
`ConfigError` whose message names the file and a key path: never another exception (which
the user would see as a traceback), never a hang (a deadline per example).
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from wbc.cli import validate_file
from wbc.config import ConfigError, load_scenario
from wbc.resources import data_root
from wbc.scenario import run

ROOT = data_root()  # the shipped robots/, tasks/, scenarios/ (package data)
SCENARIO = yaml.safe_load((ROOT / "scenarios/wam_circle.yaml").read_text())
STACK = yaml.safe_load((ROOT / "tasks/wam_tool_posture.yaml").read_text())

ODD_VALUES = st.one_of(
    st.none(), st.booleans(), st.integers(-10**12, 10**12),
    st.sampled_from([math.nan, math.inf, -math.inf, 1e300, -1e300, 1e-300, 0.0, -1.0]),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12),
    st.lists(st.floats(-1e3, 1e3), max_size=8), st.dictionaries(st.text(max_size=5),
                                                                st.integers(), max_size=3),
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
        parent[f"{key}_x"] = parent.pop(key)
    else:
        parent[key] = value
    return data


def absolute(scenario: dict, stack_path: Path) -> dict:
    s = copy.deepcopy(scenario)
    for key in ("robot", "scene"):
        if isinstance(s.get(key), str):
            s[key] = str(ROOT / s[key])
    s["stack"] = str(stack_path)
    return s


def check(tmp: Path, scenario: dict, stack: dict) -> None:
    stack_path = tmp / "stack.yaml"
    scenario_path = tmp / "scenario.yaml"
    stack_path.write_text(yaml.safe_dump(stack, allow_unicode=True))
    scenario_path.write_text(yaml.safe_dump(absolute(scenario, stack_path), allow_unicode=True)
                             if isinstance(scenario, dict) else yaml.safe_dump(scenario))
    try:
        validate_file(scenario_path)
    except ConfigError as exc:
        text = str(exc)
        assert text.startswith(str(tmp)), text  # names the file
        assert exc.path or "file" in text or "YAML" in text or "mapping" in text, text
        return
    # valid: it must also run (a few steps) without an exception
    short = {k: v for k, v in scenario.items() if k not in ("expect", "variants", "regression")}
    short["duration"] = 0.02
    scenario_path.write_text(yaml.safe_dump(absolute(short, stack_path), allow_unicode=True))
    result = run(load_scenario(scenario_path))
    assert result.steps >= 1


SETTINGS = settings(max_examples=40, deadline=20000, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])


@SETTINGS
@given(data=st.data())
def test_mutated_scenarios_are_accepted_or_rejected_cleanly(tmp_path_factory, data) -> None:
    tmp = tmp_path_factory.mktemp("fuzz")
    all_paths = [p for p in paths(SCENARIO) if p and p[0] not in ("robot", "scene", "stack")]
    path = data.draw(st.sampled_from(all_paths))
    action = data.draw(st.sampled_from(["delete", "rename", "replace"]))
    value = data.draw(ODD_VALUES)
    check(tmp, mutate(SCENARIO, path, action, value), STACK)


@SETTINGS
@given(data=st.data())
def test_mutated_stacks_are_accepted_or_rejected_cleanly(tmp_path_factory, data) -> None:
    tmp = tmp_path_factory.mktemp("fuzz")
    path = data.draw(st.sampled_from([p for p in paths(STACK) if p]))
    action = data.draw(st.sampled_from(["delete", "rename", "replace"]))
    value = data.draw(ODD_VALUES)
    check(tmp, SCENARIO, mutate(STACK, path, action, value))
