"""The ``wbc`` command line: exit codes, tables, results JSON, recordings, plots, help."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from wbc.cases import TIMING_METRICS, run_case
from wbc.cli import build_parser, main
from wbc.resources import data_root
from wbc.results import PACKAGES, SCHEMA

SCENARIO = Path(__file__).parent / "config_errors" / "_support" / "scenario.yaml"


def _wbc(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "wbc.cli", *args], capture_output=True,
                          text=True, timeout=timeout)


@pytest.mark.parametrize("command", [[], ["run"], ["check"], ["validate"], ["list"]])
def test_help_on_every_command(command, capsys):
    with pytest.raises(SystemExit) as info:
        build_parser().parse_args([*command, "--help"])
    assert info.value.code == 0
    assert "usage: wbc" in capsys.readouterr().out


def test_bad_arguments_exit_2(capsys):
    with pytest.raises(SystemExit) as info:
        main(["run", str(SCENARIO), "--duration", "abc"])
    assert info.value.code == 2
    assert "Traceback" not in capsys.readouterr().err


@pytest.mark.slow
def test_run_pass_table_and_results(tmp_path):
    """Exit 0; the table has every expectation with its threshold; the JSON has the schema."""
    out = tmp_path / "results.json"
    proc = _wbc("run", str(SCENARIO), "--duration", "1.2", "--seed", "3", "--out", str(out))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stderr == ""  # no progress bar when stderr is not a terminal
    lines = proc.stdout.splitlines()
    row = next(line for line in lines if line.startswith("tool.position_rms_mm"))
    assert "<= 0.5 (t >= 1 s)" in row and row.endswith("PASS")
    assert any(line.startswith("torques.limit_ratio_max") for line in lines)
    doc = json.loads(out.read_text())
    assert doc["schema"] == SCHEMA and doc["passed"] is True
    assert set(PACKAGES) <= set(doc["versions"])
    assert doc["versions"]["numpy"] == np.__version__
    (run,) = doc["runs"]
    assert run["scenario"] == "scenario" and run["variant"] is None
    assert (run["formulation"], run["solver"], run["seed"]) == ("hierarchical", "proxsuite", 3)
    assert run["steps"] == 1200 and math.isclose(run["duration_s"], 1.2)
    # the file's threshold, and the runner's default ones on the fault monitor's events and
    # the controller's fallbacks
    e, events, fallbacks = run["expectations"]
    assert events["metric"] == "events.total" and events["max"] == 0 and events["passed"]
    assert fallbacks["metric"] == "fallbacks.total" and fallbacks["max"] == 0
    assert fallbacks["passed"] and run["fallbacks"]["total"] == 0
    assert run["solver_path"]["formulation"] == "hierarchical"
    assert e == {"metric": "tool.position_rms_mm", "min": None, "max": 0.5, "after_s": 1.0,
                 "value": e["value"], "passed": True}
    assert 0 <= e["value"] < 0.5
    assert run["solver_failures"] == 0
    t = run["controller_time_us"]
    assert 0 < t["median"] <= t["p99"] <= t["max"]
    assert run["metrics"]["solver.failures"] == 0
    assert run["wall_time_s"] > 0 and run["real_time_factor"] > 0


@pytest.mark.slow
def test_run_fail_exits_1():
    proc = _wbc("run", str(SCENARIO), "--duration", "1.1",
                "--set", "expect.tool.position_rms_mm.max=1e-9")
    assert proc.returncode == 1, proc.stdout + proc.stderr
    row = next(line for line in proc.stdout.splitlines()
               if line.startswith("tool.position_rms_mm"))
    assert row.endswith("FAIL")


@pytest.mark.slow
def test_recording_does_not_change_results(tmp_path):
    """Same metrics with and without --rrd (except wall-clock timing); files are written."""
    plain = run_case(SCENARIO, duration=1.2)
    rrd, png = tmp_path / "run.rrd", tmp_path / "plot.png"
    logged = run_case(SCENARIO, duration=1.2, rrd=rrd, plot=png)
    a = {k: v for k, v in plain.result.metrics.items() if k not in TIMING_METRICS}
    b = {k: v for k, v in logged.result.metrics.items() if k not in TIMING_METRICS}
    assert a == b
    np.testing.assert_array_equal(plain.result.series["q"], logged.result.series["q"])
    assert rrd.stat().st_size > 10_000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert logged.log_wall_s > 0


@pytest.mark.slow
def test_recording_contents(tmp_path):
    """The .rrd holds the geometry, task frames, contact arrows and series (rerun's own CLI)."""
    rrd = tmp_path / "run.rrd"
    run_case(SCENARIO, duration=1.1, rrd=rrd)
    rerun = Path(sys.executable).parent / "rerun"
    if not rerun.exists():
        pytest.skip("rerun CLI not installed")
    proc = subprocess.run([str(rerun), "rrd", "print", str(rrd)], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    for entity in ("world/bodies/wam_link7", "world/tasks/tool/target", "world/tasks/tool/actual",
                   "world/contacts", "plots/error/tool/position_mm", "plots/torque/wam_j1/tau",
                   "plots/torque/wam_j1/max", "plots/controller/step_us"):
        assert entity in proc.stdout, entity


@pytest.mark.slow
def test_check_and_variants(tmp_path):
    """``wbc check FILE --quick`` runs the base and every variant for regression.duration."""
    out = tmp_path / "check.json"
    proc = _wbc("check", str(SCENARIO), "--quick", "-q", "--out", str(out))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "scenario[slow]" in proc.stdout and "2/2 passed" in proc.stdout
    runs = json.loads(out.read_text())["runs"]
    assert [r["variant"] for r in runs] == [None, "slow"]
    assert all(r["duration_s"] == 1.5 for r in runs)


def test_list_and_validate():
    proc = _wbc("list")
    assert proc.returncode == 0
    assert "wam_circle" in proc.stdout and "wam_tool_posture" in proc.stdout
    proc = _wbc("validate", str(SCENARIO), str(SCENARIO.with_name("stack.yaml")))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.count(": OK") == 2


def test_docs_show_every_task_type():
    from wbc.tasks import TASK_TYPES

    docs = (Path(__file__).parents[1] / "docs" / "configuration.md").read_text()
    missing = [t for t, cls in TASK_TYPES.items()  # the built-in ones (tests register theirs)
               if cls.__module__.startswith("wbc.") and f"type: {t}," not in docs]
    assert not missing, f"docs/configuration.md has no example for: {', '.join(missing)}"


def test_docs_task_examples_validate(tmp_path):
    """The 'one entry per task type' block of the docs is a valid stack."""
    import re

    from wbc.config import check_stack

    docs = (Path(__file__).parents[1] / "docs" / "configuration.md").read_text()
    block = next(b for b in re.findall(r"```yaml\n(.*?)```", docs, re.S)
                 if "type: regularization" in b)
    path = tmp_path / "stack.yaml"
    path.write_text(block)
    assert len(check_stack(path)) == block.count("- {name:")


def test_repeated_set_into_a_new_mapping(tmp_path):
    """Two --set values under a key the file does not have (merging into a plain mapping)."""
    from wbc.config import load_scenario

    path = Path(__file__).parent / "config_errors" / "_support" / "scenario.yaml"
    sc = load_scenario(path, settings=["overrides.posture.kp=30", "overrides.posture.kd=9"])
    posture = sc.controller.task("posture")
    assert posture.kp[0] == 30.0 and posture.kd[0] == 9.0


def test_set_into_a_variant_definition_is_refused():
    """--set variants.V.… would be silently lost (the variant is merged first): exit 2."""
    push = data_root() / "scenarios" / "biped_push.yaml"
    proc = _wbc("run", str(push), "--variant", "backward",
                "--set", "variants.backward.duration=0.1")
    assert proc.returncode == 2
    assert "--set" in proc.stderr and "variants.backward.duration" in proc.stderr
    assert "Traceback" not in proc.stderr
