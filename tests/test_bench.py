"""`wbc bench`: result structure, the peer table and its ratios (no timing is checked)."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from wbc import bench
from wbc.cli import build_parser
from wbc.resources import data_root


def _row(stack, side, rnd, median, p99, **extra):
    row = {"peer": side.split()[0], "side": side, "stack": stack, "round": rnd,
           "median_us": median, "p99_us": p99, "max_us": 2 * p99, "cpu_median_us": median,
           "cpu_p99_us": p99, "n_variables": 7, "n_equalities": 0, "n_inequalities": 14,
           "nv": 7, "failures": 0, "q_final": [0.1, 0.2]}
    row.update(extra)
    return row


def _rows():
    phases = {"model": [10.0, 20.0, 30.0], "tasks": [50.0, 60.0, 70.0],
              "solve": [30.0, 40.0, 50.0], "total": [100.0, 150.0, 200.0]}
    return [
        _row("panda_arm", "wbc proxsuite", 0, 100.0, 200.0, phases=phases),
        _row("panda_arm", "tsid", 0, 10.0, 20.0, q_final=[9.0, 9.0, 9.0, 0.1, 0.2 + 1e-9]),
        _row("panda_arm", "wbc proxsuite", 1, 120.0, 180.0, phases=phases),
        _row("panda_arm", "tsid", 1, 40.0, 30.0),
        _row("talos_humanoid", "wbc proxsuite", 0, 1000.0, 1500.0, phases=phases),
        {"peer": "tsid", "side": "tsid", "stack": "talos_humanoid", "round": 0,
         "error": "boom"},
    ]


def test_peer_ratios_are_per_round_then_median():
    ratios = bench.peer_ratios(_rows())
    assert len(ratios) == 1  # talos: the peer failed, no pair
    r = ratios[0]
    assert (r["stack"], r["wbc"], r["peer"], r["rounds"]) == ("panda_arm", "wbc proxsuite",
                                                              "tsid", 2)
    assert r["median_ratio"] == pytest.approx(np.median([100 / 10, 120 / 40]))
    assert r["p99_ratio"] == pytest.approx(np.median([200 / 20, 180 / 30]))


def test_peer_summary_groups_by_stack_and_side():
    summary = bench.peer_summary(_rows())
    keys = [(e["stack"], e["side"]) for e in summary]
    assert keys == [("panda_arm", "wbc proxsuite"), ("panda_arm", "tsid"),
                    ("talos_humanoid", "wbc proxsuite"), ("talos_humanoid", "tsid")]
    wbc = summary[0]
    assert wbc["rounds"] == 2 and wbc["median_us"] == pytest.approx(110.0)
    assert wbc["max_us"] == 400.0 and wbc["phases"]["tasks"][0] == 50.0
    assert "phases" not in summary[1]
    assert summary[3]["rounds"] == 0 and summary[3]["errors"] == ["boom"]


def test_peer_table_prints_every_side_ratio_and_error():
    text = bench.peer_table(_rows())
    assert "wbc proxsuite / tsid: median x6.50" in text  # median of 10 and 3
    assert "talos_humanoid         tsid                    error: boom" in text
    assert text.count("\n") == 6


def test_peer_table_reports_a_stack_the_kernel_does_not_cover():
    rows = _rows() + [{"peer": "wbc", "side": "wbc proxsuite compiled",
                       "stack": "talos_humanoid", "round": 0,
                       "error": "NotCompilableError: the compiled backend does not implement: "
                       "task 'x' of type 'y'"}]
    text = bench.peer_table(rows)
    assert ("talos_humanoid         wbc proxsuite compiled  not compiled: the compiled backend "
            "does not implement: task 'x' of type 'y'") in text
    assert bench._not_compiled(rows[-1]["error"]) and not bench._not_compiled("boom")


def test_final_state_gap_aligns_joint_coordinates():
    assert bench.final_state_gap([9.0, 9.0, 0.1, 0.3], [0.1, 0.2]) == pytest.approx(0.1)
    assert np.isnan(bench.final_state_gap(None, [0.0]))


def test_run_interleaved_rotates_sides_and_tags_rows(monkeypatch):
    sys.path.insert(0, str(data_root() / "benchmarks" / "peers"))
    import run_peers

    calls = []
    robots = {"panda": "p"}
    monkeypatch.setattr(run_peers, "ensure_peer", lambda peer, quiet=False: {"robots": robots})

    def fake_wbc(stacks, steps, warmup, solver, robots_, timeout, python=None):
        calls.append(("wbc " + solver, stacks[0]))
        return [{"peer": "wbc", "stack": stacks[0], "median_us": 1.0, "p99_us": 2.0}]

    def fake_peer(peer, stacks, steps, warmup, timeout, quiet=False):
        calls.append((peer, stacks[0]))
        if peer == "placo":
            raise run_peers.PeerError("placo crashed\nlog ...")
        return [{"peer": peer, "stack": stacks[0], "median_us": 1.0, "p99_us": 2.0}]

    monkeypatch.setattr(run_peers, "run_wbc", fake_wbc)
    monkeypatch.setattr(run_peers, "run_peer", fake_peer)
    rows = run_peers.run_interleaved(["panda_arm", "talos_humanoid"], solvers=["proxsuite"],
                                     steps=10, rounds=2)
    assert calls[:3] == [("wbc proxsuite", "panda_arm"), ("tsid", "panda_arm"),
                         ("placo", "panda_arm")]
    assert calls[6:9] == [("tsid", "panda_arm"), ("placo", "panda_arm"),
                          ("wbc proxsuite", "panda_arm")]
    assert len(rows) == 12 and {r["round"] for r in rows} == {0, 1}
    errors = [r for r in rows if "error" in r]
    assert len(errors) == 4 and errors[0]["error"] == "placo crashed"
    assert all(r["side"] == r["peer"] or r["side"].startswith("wbc") for r in rows)


def test_bench_parser_has_the_peer_options():
    args = build_parser().parse_args(["bench", "--peers", "--rounds", "3", "--peer-stacks",
                                      "panda_arm", "--peer-names", "tsid"])
    assert args.peers and args.rounds == 3
    assert args.peer_stacks == ["panda_arm"] and args.peer_names == ["tsid"]
    assert args.func is bench.main


def test_run_cases_structure_and_exponent():
    results = bench.run_cases(["chain7"], ["weighted"], ["proxsuite"], steps=5, warmup=1,
                              echo=lambda _: None)
    assert len(results) == 1
    r = results[0]
    assert (r.stack, r.formulation, r.nv, r.steps, r.failures) == ("chain7", "weighted", 7, 5,
                                                                   0)
    assert set(r.phases) == set(bench.PHASES)
    assert all(len(v) == 3 and v[0] <= v[1] <= v[2] for v in r.phases.values())
    fake = [bench.BenchResult(f"chain{n}", "weighted", 2, "proxsuite", n, 5, 0,
                              {"total": (3.0 * n ** 1.5, 0.0, 0.0)}) for n in (7, 14, 28)]
    assert bench.fit_exponent(fake, "weighted", "proxsuite") == pytest.approx(1.5)


def test_scenario_steps_runs_compiled_where_it_compiles(capsys):
    """benchmarks/scenario_steps.py: the path each case ran, named in the table (every case of
    wam_nullspace on the compiled one now, the analytic OSC included)."""
    sys.path.insert(0, str(data_root() / "benchmarks"))
    import scenario_steps

    rows = scenario_steps.measure([data_root() / "scenarios" / "two_link_wall.yaml"], quick=True)
    assert [(r["case"], r["backend"], r["passed"]) for r in rows] == [
        ("two_link_wall", "compiled", True)]
    assert all(r["p50"] > 0 and r["p99"] >= r["p50"] and r["rtf"] > 0 for r in rows)
    path = data_root() / "scenarios" / "wam_nullspace.yaml"
    assert scenario_steps.main([str(path), "--quick"]) == 0
    out = capsys.readouterr().out
    assert "wam_nullspace[osc]" in out and "python" not in out and "passed" in out
