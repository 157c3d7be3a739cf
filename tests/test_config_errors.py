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

import pytest
import yaml

from wbc.cli import main, validate_file
from wbc.config import ConfigError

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
    assert len(FILES) + len(CLI_CASES) >= 30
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
