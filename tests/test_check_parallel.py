"""``wbc check -j N``: the same records as the sequential run, in the same order."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from wbc.cases import TIMING_METRICS, cases, check_cases
from wbc.resources import data_root

HERE = Path(__file__).parent
ROOT = data_root()  # the shipped files (package data)
SUPPORT = HERE / "config_errors" / "_support" / "scenario.yaml"
#: record fields measured in wall time
WALL_FIELDS = ("wall_time_s", "real_time_factor", "total_wall_s", "controller_time_us")


def _split(record: dict) -> tuple[dict, dict]:
    """(every field but the numbers measured, the metrics but the timing ones)."""
    fields = {k: v for k, v in record.items() if k not in (*WALL_FIELDS, "metrics")}
    fields["expectations"] = [{k: v for k, v in e.items() if k != "value"}
                              for e in record["expectations"]]
    metrics = {k: v for k, v in record["metrics"].items() if k not in TIMING_METRICS}
    return fields, metrics


def test_parallel_check_equals_sequential():
    """Four short cases (two robots, three formulations) by -j 1 and by -j 2: the same order,
    verdicts and fields, the same metrics.

    Metrics are compared to 1e-4 relative, not bit for bit: the Python path of a biped case
    is not bit-reproducible from one process to the next even run one after another (measured:
    two sequential runs of biped_stand[weighted], 1.5 s, in fresh processes: CoM rms
    1.9570473614716282 and 1.957047361471625 mm; `wbc check` -j 1 against -j 2: 77 of 87
    cases bit-identical, the other 10 biped cases within 2e-5 relative, every verdict equal).
    """
    todo = [*cases([SUPPORT]), (ROOT / "scenarios" / "biped_stand.yaml", None),
            (ROOT / "scenarios" / "wam_circle.yaml", "osc")]
    sequential = check_cases(todo, 1, duration=1.1)
    finished: list[str] = []
    parallel = check_cases(todo, 2, duration=1.1, on_done=lambda r: finished.append(r["name"]))
    assert [r["name"] for r in parallel] == [r["name"] for r in sequential] == [
        "scenario", "scenario[slow]", "biped_stand", "wam_circle[osc]"]
    assert sorted(finished) == sorted(r["name"] for r in sequential)
    for a, b in zip(sequential, parallel, strict=True):
        (fields_a, metrics_a), (fields_b, metrics_b) = _split(a), _split(b)
        assert fields_a == fields_b, a["name"]
        assert metrics_a.keys() == metrics_b.keys()
        for key, value in metrics_a.items():  # None: a metric with no samples, in both
            assert (value is None and metrics_b[key] is None) or value == pytest.approx(
                metrics_b[key], rel=1e-4, abs=1e-9), (a["name"], key)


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
