"""``wbc sweep``: the spec, bisection, a real two-node Ray cluster, resume, the HTML report.

The cluster is started here (``ray start --block``: a head on 127.0.0.1 and one worker node,
one CPU each, a 100 MB object store, no dashboard) and stopped in the fixture's finalizer by
signalling the two processes it started (each stops the Ray processes it spawned).
"""

from __future__ import annotations

import json
import math
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

from wbc.cases import run_case
from wbc.config import ConfigError
from wbc.resources import data_root
from wbc.sweep import Axis, Search, evaluate, load_spec, substitute, summary_table

HERE = Path(__file__).parent
SHORT = HERE / "sweep_specs" / "short.yaml"
SUPPORT = HERE / "config_errors" / "_support" / "scenario.yaml"
ROOT = data_root()  # the shipped files (package data)


def _wbc(*args: str, timeout: float = 300, env: dict | None = None
         ) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "RAY_USAGE_STATS_ENABLED": "0", **(env or {})}
    return subprocess.run([sys.executable, "-m", "wbc.cli", *args], capture_output=True,
                          text=True, timeout=timeout, env=env)


# ---------------------------------------------------------------------------- the spec
def _spec(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "spec.yaml"
    path.write_text(text.replace("SCENARIO", str(SUPPORT)))
    return path


def test_expressions_and_templates():
    assert evaluate("direction * impulse / push_s", {"direction": -1, "impulse": 3.0,
                                                     "push_s": 0.2}) == -15.0
    assert evaluate("2 ** -1 + (1 - 3)", {}) == -1.5
    for bad in ("__import__('os')", "x.y", "a if b else c", "[1]"):
        with pytest.raises(ValueError, match=r"not allowed|unknown name"):
            evaluate(bad, {"x": 1})
    assert substitute("f=[${a / 2}, 0]", {"a": 3}) == "f=[1.5, 0]"


@pytest.mark.parametrize("true_limit", [1.3, 3.05, 6.3])
def test_bisection_finds_a_known_limit(true_limit):
    """Pass iff v <= L on [0, 6.4] to 0.2: the limit is within 0.2 below L, in 5 trials
    (3.05: the last interval is 3.0 - 2.8, more than 0.2 in floating point)."""
    search = Search({}, Axis("v", None, "bisect", low=0.0, high=6.4, tolerance=0.2))
    while (v := search.next_value()) is not None:
        search.update(v, v <= true_limit)
    assert true_limit - 0.2 <= search.limit <= true_limit
    assert len(search.trials) == math.ceil(math.log2(6.4 / 0.2))


def test_grid_random_points_and_settings(tmp_path):
    path = _spec(tmp_path, """
scenario: SCENARIO
set: ["references.tool.radius=${r / 100}"]
expect: {tool.position_max_mm: {max: 9.0}}
axes:
  r: {grid: [5, 10]}
  seed: {key: seed, random: {count: 3, low: 0, high: 99, integer: true, seed: 4}}
""")
    spec = load_spec(path)
    points = spec.points()
    assert len(points) == 6 and [p["r"] for p in points] == [5, 5, 5, 10, 10, 10]
    seeds = [p["seed"] for p in points[:3]]
    assert seeds == [p["seed"] for p in points[3:]] and all(0 <= s <= 99 for s in seeds)
    assert seeds == [p["seed"] for p in load_spec(path).points()[:3]]  # seeded: reproducible
    from wbc.sweep import case_settings

    settings = case_settings(spec, points[0])
    assert settings[0] == "references.tool.radius=0.05"
    assert settings[1] == f"seed={seeds[0]}"
    assert settings[2:] == ["expect=null",
                            'expect={"tool.position_max_mm": {"max": 9.0}}']
    # the settings are wbc run --set strings: the spec's threshold replaces the file's
    scenario = __import__("wbc.config", fromlist=["load_scenario"]).load_scenario(
        SUPPORT, settings=settings)
    assert [(e.metric, e.max) for e in scenario.expectations] == [("tool.position_max_mm", 9.0)]


@pytest.mark.parametrize(("body", "where", "message"), [
    ("scenario: SCENARIO\naxes: {a: {grid: []}}\n", ":2: axes.a.grid",
     "expected a non-empty list"),
    ("scenario: SCENARIO\naxes:\n  a: {grid: [1], random: {count: 2, low: 0, high: 1}}\n",
     ":3: axes.a", "exactly one of grid, random, bisect"),
    ("scenario: SCENARIO\nset: ['x=${b + 1}']\naxes: {a: {grid: [1]}}\n", ":2: set[0]",
     "unknown name 'b'"),
    ("scenario: SCENARIO\naxes:\n  a: {bisect: {low: 1, high: 0, tolerance: 0.1}}\n",
     ":3: axes.a.bisect.high", "expected a number > low"),
    ("scenario: SCENARIO\naxes: {a: {grid: [1]}}\nrepeat: 2\n", ":3: repeat",
     "unknown key; allowed here:"),
    ("scenario: nowhere.yaml\naxes: {a: {grid: [1]}}\n", ":1: scenario", "file not found"),
])
def test_spec_errors_name_file_line_key(tmp_path, body, where, message):
    path = _spec(tmp_path, body)
    with pytest.raises(ConfigError) as info:
        load_spec(path)
    assert f"{path}{where}" in str(info.value) and message in str(info.value)


def test_validate_reads_a_sweep_spec_as_wbc_sweep_does(tmp_path):
    """`wbc validate` takes sweep specs too: OK with the scenario validated, or the sweep's own
    file:line: key error (not a complaint that a scenario has no key 'scenario')."""
    good = _spec(tmp_path, "scenario: SCENARIO\naxes: {a: {grid: [1, 2]}}\n")
    proc = _wbc("validate", str(good))
    assert proc.returncode == 0 and f"{good}: OK (sweep of {SUPPORT.name}, 1 axis)" in \
        proc.stdout, proc.stdout + proc.stderr
    bad = tmp_path / "bad.yaml"
    bad.write_text("scenario: nowhere.yaml\naxes: {a: {grid: [1]}}\n")
    proc = _wbc("validate", str(bad))
    assert proc.returncode == 2 and f"{bad}:1: scenario: file not found" in proc.stderr, \
        proc.stderr


def test_spec_error_exits_2_with_one_line(tmp_path):
    path = _spec(tmp_path, "scenario: SCENARIO\naxes: {a: {grid: 3}}\n")
    proc = _wbc("sweep", str(path), "--out", str(tmp_path / "out"))
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "Traceback" not in proc.stderr
    assert f"{path}:2: axes.a.grid: found 3; expected a list" in proc.stderr


def test_bounds_are_printed_with_the_limit_and_the_lowest_failure(tmp_path):
    """A spec's ``bounds`` (expressions of the point axes, exp and sqrt allowed) are evaluated
    per search; the summary prints each beside the limit with the limit's percentage, and the
    lowest failed trial with why it failed."""
    assert evaluate("2 * T / (1 - exp(-T))", {"T": math.log(2.0)}) == \
        pytest.approx(4.0 * math.log(2.0))
    assert evaluate("sqrt(a)", {"a": 9.0}) == 3.0
    path = _spec(tmp_path, "scenario: SCENARIO\naxes:\n  T: {grid: [0.5]}\n"
                           "  v: {bisect: {low: 0, high: 4, tolerance: 1}}\n"
                           "bounds: {b: '4 * T'}\n")
    assert load_spec(path).bounds == {"b": "4 * T"}
    doc = {"axes": [{"name": "T", "kind": "grid"}, {"name": "v", "kind": "bisect"}],
           "bounds": {"b": "4 * T"},
           "searches": [{"values": {"T": 0.5}, "limit": 1.5, "bounds": {"b": 2.0},
                         "trials": [[2.0, False], [1.0, True], [1.5, True], [1.75, False]],
                         "failed": [[2.0, "contacts.falls"], [1.75, "3 solver failures"]]}]}
    text = summary_table(doc)
    assert "% of b" in text and "75 %" in text and "1.75: 3 solver failures" in text
    bad = _spec(tmp_path, "scenario: SCENARIO\naxes: {a: {grid: [1]}}\nbounds: {b: '1'}\n")
    with pytest.raises(ConfigError, match="bounds only with a bisect axis"):
        load_spec(bad)


def test_heatmap_cells_reduce_over_the_other_axes():
    """max over seeds of a metric per (x, y); one map per value of ``split``."""
    from wbc.report import sweep_heatmaps

    def case(a, b, seed, value):
        return {"values": {"a": a, "b": b, "seed": seed}, "passed": value < 2,
                "record": {"metrics": {"m": value}, "expectations": []}}

    doc = {"axes": [{"name": "a", "kind": "grid", "values": [1, 2]},
                    {"name": "b", "kind": "grid", "values": [10]},
                    {"name": "seed", "kind": "grid", "values": [0, 1]}],
           "searches": [],
           "cases": [case(1, 10, 0, 0.5), case(1, 10, 1, 1.5), case(2, 10, 0, 2.5),
                     case(2, 10, 1, 0.25)],
           "heatmaps": [{"x": "a", "y": "b", "value": "m", "reduce": "max"},
                        {"x": "a", "y": "b", "value": "passed", "split": "seed"}]}
    first, seed0, seed1 = sweep_heatmaps(doc)
    cells = lambda svg: [t.rpartition(">")[2] for t in svg.split("</text>")  # noqa: E731
                         if 'text-anchor="middle" fill=' in t]
    assert cells(first) == ["1.5", "2.5"]
    assert cells(seed0) == ["1", "0"] and cells(seed1) == ["1", "1"]
    assert "seed = 0" in seed0


def test_help_and_report_bad_input(tmp_path):
    for command in ("sweep", "report"):
        proc = _wbc(command, "--help")
        assert proc.returncode == 0 and "usage: wbc" in proc.stdout
    bad = tmp_path / "x.json"
    bad.write_text('{"schema": "other/1"}')
    proc = _wbc("report", str(bad), "-o", str(tmp_path / "r"))
    assert proc.returncode == 2 and f"{bad}: schema: found 'other/1'" in proc.stderr
    assert "Traceback" not in proc.stderr


# ---------------------------------------------------------------------------- on Ray
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def ray_cluster():
    """(address, environment) of a two-node Ray cluster on 127.0.0.1 (head + one worker
    process). Ray 2.61 starts a cluster with token authentication: the cluster and its
    clients share a token file of the test's own, named by RAY_AUTH_TOKEN_PATH."""
    pytest.importorskip("ray", reason="ray is not installed (pip install 'wbc[sweep]')")
    ray_bin = Path(sys.executable).with_name("ray")
    port = _free_port()
    temp = tempfile.mkdtemp(prefix="wbcray-", dir="/tmp")  # Ray's socket paths must be short
    token = Path(temp) / "auth_token"
    token.write_text(secrets.token_hex(32))
    auth = {"RAY_AUTH_TOKEN_PATH": str(token)}
    env = {**os.environ, "PYTHONPATH": str(ROOT), "RAY_USAGE_STATS_ENABLED": "0", **auth}
    common = ["--block", "--node-ip-address=127.0.0.1", "--num-cpus=1",
              "--object-store-memory=100000000", "--disable-usage-stats"]
    started: list[subprocess.Popen] = []

    def stop() -> None:
        for proc in reversed(started):
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
                try:
                    proc.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()
        shutil.rmtree(temp, ignore_errors=True)

    try:
        started.append(subprocess.Popen(
            [str(ray_bin), "start", "--head", f"--port={port}", "--include-dashboard=false",
             f"--temp-dir={temp}", *common], env=env, stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL))
        address = f"127.0.0.1:{port}"
        _wait_for_nodes(ray_bin, address, 1, env)
        started.append(subprocess.Popen(
            [str(ray_bin), "start", f"--address={address}", *common], env=env,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        _wait_for_nodes(ray_bin, address, 2, env)
        yield address, auth
    finally:
        stop()


def _wait_for_nodes(ray_bin: Path, address: str, nodes: int, env: dict) -> None:
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline:
        proc = subprocess.run([str(ray_bin), "status", f"--address={address}"],
                              capture_output=True, text=True, env=env, timeout=60)
        if proc.returncode == 0 and proc.stdout.count(" node_") >= nodes:
            return
        time.sleep(1.0)
    raise RuntimeError(f"the Ray cluster at {address} did not reach {nodes} nodes")


def test_sweep_on_a_two_node_cluster_and_resume(ray_cluster, tmp_path):
    """tests/sweep_specs/short.yaml on the cluster; then, its journal cut to 12 cases (and a
    torn last line), the same sweep runs the other 8 only and gives the same table; the
    journal of another spec is refused. One test, so that pytest-xdist starts one cluster."""
    address, auth = ray_cluster
    out = tmp_path / "out"
    proc = _wbc("sweep", str(SHORT), "--address", address, "--out", str(out), env=auth)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    doc = json.loads((out / "results.json").read_text())
    assert doc["schema"] == "wbc.sweep/1" and len(doc["cases"]) == 20
    assert "[20/20]" in proc.stderr and "ETA" in proc.stderr  # progress, not a terminal
    for s in doc["searches"]:
        assert len(s["trials"]) == 4
        # the bisection's invariant: every passing trial <= limit < every failing one
        assert all(v <= s["limit"] for v, ok in s["trials"] if ok)
        assert all(v > s["limit"] for v, ok in s["trials"] if not ok)
    # a case passes iff its threshold holds and no solver failure
    for c in doc["cases"]:
        # the spec's threshold (the runner adds events.total <= 0 to a run without faults)
        (e,) = [e for e in c["record"]["expectations"] if e["metric"] == "tool.position_max_mm"]
        assert c["passed"] == (e["value"] <= 6.0 and c["record"]["solver_failures"] == 0)
    rows = (out / "results.csv").read_text().splitlines()
    assert rows[0].startswith("mass_scale,frequency_hz,passed") and len(rows) == 21
    # one case again in this process through wbc run's code path: the same metric
    case = doc["cases"][5]
    again = run_case(SUPPORT, settings=[
        f"references.tool.frequency_hz={case['values']['frequency_hz']}",
        f"plant.mass_scale={case['values']['mass_scale']}", "expect=null", "expect={}"],
        duration=0.3)
    assert math.isclose(again.result.metrics["tool.position_max_mm"],
                        case["record"]["metrics"]["tool.position_max_mm"], rel_tol=1e-9)

    # a client with another token: a clear refusal, exit 2, no traceback
    (tmp_path / "other_token").write_text(secrets.token_hex(32))
    proc = _wbc("sweep", str(SHORT), "--address", address, "--out", str(tmp_path / "no"),
                env={"RAY_AUTH_TOKEN_PATH": str(tmp_path / "other_token")})
    assert proc.returncode == 2 and "cannot join the Ray cluster" in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr

    resumed = tmp_path / "resumed"
    shutil.copytree(out, resumed)
    journal = resumed / "cases.jsonl"
    lines = journal.read_text().splitlines()
    journal.write_text("\n".join(lines[:13]) + "\n" + lines[13][:40])
    proc = _wbc("sweep", str(SHORT), "--address", address, "--out", str(resumed), env=auth)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "12 cases from" in proc.stderr and "(8 run now)" in proc.stdout
    second = json.loads((resumed / "results.json").read_text())
    assert [c["key"] for c in doc["cases"]] == [c["key"] for c in second["cases"]]
    assert [s["limit"] for s in doc["searches"]] == [s["limit"] for s in second["searches"]]

    other = tmp_path / "short.yaml"
    other.write_text(SHORT.read_text().replace("max: 6.0", "max: 7.0").replace(
        "../config_errors", str(HERE / "config_errors")))
    proc = _wbc("sweep", str(other), "--out", str(out))
    assert proc.returncode == 2 and "another version of the spec" in proc.stderr


# ---------------------------------------------------------------------------- the report
def _page_in_browser(page: Path, viewport=(1280, 900)) -> tuple[list[str], list[str], bytes]:
    """(console errors and page errors, data-name of every case section, screenshot PNG)."""
    if shutil.which("chromium") is None:
        pytest.skip("chromium is not installed (apt-get install -y chromium)")
    sync_api = pytest.importorskip("playwright.sync_api",
                                   reason="playwright is not installed (pip install "
                                   "'wbc[browser]')")
    errors: list[str] = []
    requests: list[str] = []
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=shutil.which("chromium"),
                                     args=["--no-sandbox"])
        try:
            tab = browser.new_page(viewport={"width": viewport[0], "height": viewport[1]})
            tab.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            tab.on("pageerror", lambda e: errors.append(str(e)))
            tab.on("request", lambda r: requests.append(r.url))
            tab.goto(page.resolve().as_uri(), wait_until="load")
            names = tab.locator("section.case").evaluate_all(
                "els => els.map(e => e.dataset.name)")
            broken = tab.evaluate("Array.from(document.images).filter("
                                  "i => !(i.complete && i.naturalWidth > 0)).length")
            shot = tab.screenshot()
        finally:
            browser.close()
    assert broken == 0, "an image did not load"
    outside = [u for u in requests if not u.startswith(("file:", "data:"))]
    assert not outside, f"the page fetched {outside}"
    return errors, names, shot


def _check_screenshot(png: bytes, size: tuple[int, int]) -> None:
    import io

    from PIL import Image

    image = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))
    assert image.shape[:2] == (size[1], size[0])
    assert image.std() > 10  # not blank: text, tables, colours
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 50


def test_sweep_report_in_a_browser(tmp_path):
    """A real sweep document (every case run by the function a Ray task runs, here in this
    process): axes, heatmaps, every case with its plot; no console error."""
    from wbc.cases import check_record
    from wbc.report import write_report
    from wbc.sweep import _result, case_key, case_settings, write_outputs

    spec = load_spec(_spec(tmp_path, """
scenario: SCENARIO
duration: 0.3
expect: {tool.position_max_mm: {max: 6.0}}
set: ["references.tool.frequency_hz=${f}"]
axes:
  mass_scale: {key: plant.mass_scale, grid: [0.8, 1.2]}
  f: {grid: [0.25, 0.5]}
columns: [tool.position_max_mm]
heatmaps: [{x: f, y: mass_scale, value: tool.position_max_mm}, {x: f, y: mass_scale,
           value: passed}]
"""))
    points = spec.points()
    keys = [case_key(p) for p in points]
    records = {k: check_record(spec.scenario, None, False, spec.duration,
                               tmp_path / "plots" / f"{i}.png", settings=case_settings(spec, p))
               for i, (k, p) in enumerate(zip(keys, points, strict=True))}
    result = _result(spec, keys, dict(zip(keys, points, strict=True)), records, [], None,
                     1.0, len(points))
    page = write_report(write_outputs(result, tmp_path / "out"), tmp_path / "report")
    html = page.read_text()
    assert html.count("<svg") == 2 and html.count("data:image/png;base64,") == 4
    assert "http://" not in html.replace('xmlns="http://www.w3.org/2000/svg"', "")
    errors, names, shot = _page_in_browser(page)
    assert errors == []
    assert names == [f"mass_scale={p['mass_scale']:g} f={p['f']:g}" for p in points]
    _check_screenshot(shot, (1280, 900))


def test_check_report_in_a_browser(tmp_path):
    """wbc check --report: every case with its plot, thresholds beside the metrics."""
    from wbc.cases import cases, check_cases
    from wbc.report import write_report
    from wbc.results import records_document

    todo = cases([SUPPORT])
    records = check_cases(todo, 1, duration=1.2, plot_dir=tmp_path / "plots")
    page = write_report(records_document(records), tmp_path)
    html = page.read_text()
    assert html.count("data:image/png;base64,") == 2 and "&lt;= 0.5 (t &gt;= 1 s)" in html
    errors, names, shot = _page_in_browser(page, (1024, 768))
    assert errors == [] and names == ["scenario", "scenario[slow]"]
    _check_screenshot(shot, (1024, 768))
