"""``wbc check -j N``: the same records as the sequential run, in the same order."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import wbc
from wbc.cli import TIMING_METRICS, cases, check_cases

HERE = Path(__file__).parent
ROOT = Path(wbc.__file__).resolve().parents[1]
SUPPORT = HERE / "config_errors" / "_support" / "scenario.yaml"
#: record fields measured in wall time
WALL_FIELDS = ("wall_time_s", "real_time_factor", "total_wall_s", "controller_time_us")


def _deterministic(record: dict) -> dict:
    out = {k: v for k, v in record.items() if k not in WALL_FIELDS}
    out["metrics"] = {k: v for k, v in record["metrics"].items() if k not in TIMING_METRICS}
    return out


def test_parallel_check_equals_sequential():
    """Four short cases (two robots, three formulations): every metric to the last digit."""
    todo = [*cases([SUPPORT]), (ROOT / "scenarios" / "biped_stand.yaml", None),
            (ROOT / "scenarios" / "wam_circle.yaml", "osc")]
    sequential = check_cases(todo, 1, duration=1.1)
    finished: list[str] = []
    parallel = check_cases(todo, 2, duration=1.1, on_done=lambda r: finished.append(r["name"]))
    assert [r["name"] for r in parallel] == [r["name"] for r in sequential] == [
        "scenario", "scenario[slow]", "biped_stand", "wam_circle[osc]"]
    assert sorted(finished) == sorted(r["name"] for r in sequential)
    for a, b in zip(sequential, parallel, strict=True):
        assert _deterministic(a) == _deterministic(b), a["name"]


def test_check_progress_without_a_terminal():
    """``[k/N] name: PASS  elapsed …, ETA …`` on stderr when it is a pipe; table in file order."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run([sys.executable, "-m", "wbc.cli", "check", str(SUPPORT), "--quick",
                           "-j", "2"], capture_output=True, text=True, timeout=300, env=env)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = proc.stderr.splitlines()
    assert [line.split("]")[0] for line in lines] == ["[1/2", "[2/2"]
    assert all(": PASS  elapsed " in line and ", ETA " in line for line in lines)
    table = [line.split()[0] for line in proc.stdout.splitlines()[2:4]]
    assert table == ["scenario", "scenario[slow]"]
