"""The corpus of broken YAML files (tests/config_errors/): each must fail with its message.

Every file is checked in-process through `wbc.cli.validate_file`, the function ``wbc validate``
uses; the message must contain the expected substring (tests/config_errors/expected.yaml) and
start with the file's path and a line number. A few files, and the cases that need
command-line options, go through ``wbc`` itself (exit code 2, one line on stderr, no traceback).
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from wbc.cli import main, validate_file
from wbc.config import ConfigError
from wbc.resources import data_root

CORPUS = Path(__file__).parent / "config_errors"
EXPECTED: dict[str, str] = yaml.safe_load((CORPUS / "expected.yaml").read_text())
FILES = sorted(p.stem for p in CORPUS.glob("*.yaml") if p.name != "expected.yaml")
#: errors in the file as a whole (no line to point at)
NO_LINE = {"missing_duration", "empty_file", "stack_missing_frame"}

#: (name, argv after "wbc", expected substring): options that are wrong, on a valid file
VALID = str(CORPUS / "_support" / "scenario.yaml")
CLI_CASES = [
    ("set_negative_duration", ["run", VALID, "--set", "duration=-3"],
     "duration: found -3; expected a number > 0 (set by --set duration=…)"),
    ("set_bad_plane", ["run", VALID, "--set", "references.tool.plane=ab"],
     "references.tool.plane: found 'ab'; expected one of xy, yz, xz (set by --set "
     "references.tool.plane=…)"),
    ("set_unknown_key", ["run", VALID, "--set", "controler.rate_hz=500"],
     "controler: unknown key; allowed here: "),
    ("set_no_value", ["run", VALID, "--set", "duration"], "duration: expected key.path=value"),
    ("set_unknown_task_gain", ["run", VALID, "--set", "overrides.tool.kp=-1"],
     "overrides.tool.kp: found -1; expected a number >= 0 (set by --set overrides.tool.kp=…)"),
    ("solver_option", ["run", VALID, "--solver", "gurobi"],
     "--solver: found 'gurobi'; expected one of "),
    ("formulation_option", ["run", VALID, "--formulation", "lqr"],
     "--formulation: found 'lqr'; expected one of weighted, hierarchical, osc"),
    ("duration_option", ["run", VALID, "--duration", "-1"],
     "--duration: found -1.0; expected a number > 0"),
    ("variant_option", ["run", VALID, "--variant", "fast"],
     "no variant 'fast'; the file has: slow"),
    ("missing_scenario", ["run", str(CORPUS / "no_such_file.yaml")], "file not found"),
    ("validate_missing", ["validate", str(CORPUS / "no_such_file.yaml")], "file not found"),
]


def test_corpus_is_large_and_complete():
    assert len(FILES) + len(CLI_CASES) + len(CLI_CASES_20) >= 30
    assert len(FILES) >= 30
    assert set(FILES) == set(EXPECTED), "every file needs an expected message, and vice versa"


def test_support_files_are_valid():
    """The template the broken files derive from builds: a failure below is the mistake."""
    assert "OK" in validate_file(CORPUS / "_support" / "scenario.yaml")
    assert "OK" in validate_file(CORPUS / "_support" / "stack.yaml")


@pytest.mark.parametrize("name", FILES)
def test_broken_file(name):
    path = CORPUS / f"{name}.yaml"
    with pytest.raises(ConfigError) as info:
        validate_file(path)
    message = str(info.value)
    assert EXPECTED[name] in message, message
    assert message.startswith(str(path)), message
    if name not in NO_LINE:
        assert re.match(re.escape(str(path)) + r":\d+: ", message), message
    assert "\n" not in message


@pytest.mark.parametrize(("name", "argv", "expected"), CLI_CASES, ids=[c[0] for c in CLI_CASES])
def test_bad_command_line(name, argv, expected, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert expected in err, err
    assert "Traceback" not in err
    assert err.count("\n") == 1, err


@pytest.mark.parametrize("name", ["override_level_gap", "yaml_syntax", "stack_unknown_task_type"])
def test_validate_subprocess_exits_2(name):
    """Through the installed entry point: exit 2, one line naming file and line, no traceback."""
    path = CORPUS / f"{name}.yaml"
    proc = subprocess.run([sys.executable, "-m", "wbc.cli", "validate", str(path)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    assert EXPECTED[name] in proc.stderr
    assert proc.stderr.strip().count("\n") == 0


def test_validate_reports_each_file():
    """Several files: OK for the good ones, an error for each bad one, exit 2."""
    proc = subprocess.run([sys.executable, "-m", "wbc.cli", "validate", VALID,
                           str(CORPUS / "duration_negative.yaml"),
                           str(CORPUS / "stack_level_gap.yaml")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert f"{VALID}: OK" in proc.stdout
    assert proc.stderr.count("error: ") == 2
    assert "Traceback" not in proc.stderr


# ---------------------------------------------------------------------------- issue 20
SUPPORT = CORPUS / "_support"


def _write(tmp_path: Path, name: str, text: str) -> Path:
    """A scenario next to a copy of the support stack (paths as in the corpus)."""
    (tmp_path / "_support").mkdir(exist_ok=True)
    for f in ("stack.yaml", "stack_wrist.yaml"):
        (tmp_path / "_support" / f).write_text((SUPPORT / f).read_text())
    path = tmp_path / name
    path.write_text(text.replace("ROBOTS", str(data_root() / "robots")))
    return path


HEADER = ("robot: ROBOTS/wam/wam.xml\nscene: ROBOTS/wam/scene.xml\nstack: _support/stack.yaml\n"
          "initial: {q: ready}\n")


def test_merge_keys_are_supported(tmp_path):
    """YAML merge keys (<<: *anchor): merged keys first, the mapping's own keys win."""
    from wbc.config import load_scenario

    path = _write(tmp_path, "s.yaml", HEADER + "duration: 1\noverrides:\n"
                  "  tool: &stiff {kp: 900, kd: 60}\n  posture: {<<: *stiff, kd: 30}\n")
    assert "OK" in validate_file(path)
    posture = load_scenario(path).controller.task("posture")
    assert np.allclose(posture.kp, 900) and np.allclose(posture.kd, 30)


def test_a_variant_replaces_a_reference_and_drops_a_threshold(tmp_path):
    """``!replace`` swaps a reference for one of another type (no inherited keys left over);
    ``!delete`` removes an inherited threshold."""
    from wbc.config import load_scenario

    path = _write(tmp_path, "s.yaml", HEADER + """duration: 2
references:
  tool: {type: circle, center: [0.4658, 0.0, 0.5003], radius: 0.1, plane: xz,
         frequency_hz: 0.5, orientation: initial}
expect:
  tool.position_rms_mm: {max: 0.5, after_s: 1.0}
  solver.failures: {max: 0}
variants:
  hold:
    references:
      tool: !replace {type: setpoint, value: initial, orientation: initial}
    expect:
      tool.position_rms_mm: !delete
""")
    assert "OK (scenario + 1 variant)" in validate_file(path)
    base, hold = load_scenario(path), load_scenario(path, "hold")
    assert [e.metric for e in base.expectations] == ["tool.position_rms_mm", "solver.failures"]
    assert [e.metric for e in hold.expectations] == ["solver.failures"]
    ref = hold.controller.task("tool").reference.position
    assert np.allclose(ref.sample(0.0).value, ref.sample(1.0).value)  # a set point now


def test_pose_waypoints_on_an_orientation_task(tmp_path):
    """docs/configuration.md allows pose_waypoints on frame tasks: an orientation-only task
    takes points with orientations only (it was a TypeError)."""
    from wbc.config import load_scenario
    from wbc.scenario import run

    path = _write(tmp_path, "s.yaml", HEADER.replace("stack.yaml", "stack_wrist.yaml") + """
duration: 0.01
references:
  wrist:
    type: pose_waypoints
    points:
      - {t: 0.0, orientation: initial}
      - {t: 1.0, orientation: {rpy_deg: [0, 10, 0]}}
""")
    assert "OK" in validate_file(path)
    assert run(load_scenario(path)).steps == 10


def test_yaml_12_booleans(tmp_path):
    """yes/no are strings (YAML 1.2), so a string key keeps them; true/false are booleans."""
    from wbc.config import load_yaml

    path = tmp_path / "b.yaml"
    path.write_text("a: yes\nb: no\nc: true\nd: False\ne: on\n")
    assert load_yaml(path) == {"a": "yes", "b": "no", "c": True, "d": False, "e": "on"}


VARIANT_BROKEN = str(CORPUS / "variant_broken_for_run.yaml")
CLI_CASES_20 = [
    ("run_checks_every_variant", ["run", VARIANT_BROKEN, "--duration", "0.01"],
     ":8: references.tool.value: found a list of 2; expected a list of 3 numbers (building "
     "variant 'broken')"),
    ("run_checks_other_variant", ["run", VARIANT_BROKEN, "--variant", "fine",
                                  "--duration", "0.01"], "(building variant 'broken')"),
    ("run_a_stack", ["run", str(SUPPORT / "stack.yaml")],
     ":2: tasks: this is a task stack, not a scenario"),
    ("run_a_stack_with_variant", ["run", str(SUPPORT / "stack_wrist.yaml"), "--variant", "x"],
     "this is a task stack, not a scenario"),
    ("log_rate_zero", ["run", VALID, "--log-rate", "0"], "--log-rate: found 0; expected"),
    ("log_rate_nan", ["run", VALID, "--log-rate", "nan"], "--log-rate: found nan; expected"),
    ("set_duration_too_long", ["run", VALID, "--set", "duration=1e9"],
     "duration: found 1e+09 s at 1000 Hz"),
    ("duration_option_too_long", ["run", VALID, "--duration", "5000"],
     "a recorded run has at most 2,000,000"),
]


@pytest.mark.parametrize(("name", "argv", "expected"), CLI_CASES_20,
                         ids=[c[0] for c in CLI_CASES_20])
def test_bad_command_line_issue20(name, argv, expected, capsys, tmp_path):
    out = tmp_path / "r.json"
    assert main([*argv, "--out", str(out)] if argv[0] == "run" else argv) == 2
    err = capsys.readouterr().err
    assert expected in err, err
    assert "Traceback" not in err
    assert err.count("\n") == 1, err
    assert not out.exists()  # nothing written


def test_internal_error_exits_3(monkeypatch, capsys):
    """A bug (not the input) exits 3 with one line asking for a report; the traceback only
    with --traceback."""
    import wbc.cli

    def broken(*_args, **_kwargs):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(wbc.cli, "validate_file", broken)
    assert main(["validate", VALID]) == 3
    err = capsys.readouterr().err
    assert "internal error: ZeroDivisionError: a bug" in err and "please report" in err
    assert "Traceback" not in err and err.count("\n") == 1
    assert main(["--traceback", "validate", VALID]) == 3
    assert "Traceback" in capsys.readouterr().err
