"""``wbc report results.json -o DIR``: one static, self-contained HTML page of a results file.

Reads a ``wbc check --out`` file (schema ``wbc.results/1``) or a sweep's ``results.json``
(``wbc.sweep/1``) and writes ``DIR/index.html``: inline CSS, no script, every image embedded
(plots as base64 PNG, heatmaps as inline SVG), so the page opens anywhere without a network.

Sections: the run's machine (CPU model, cores, system) and package versions; the pass/fail
table; for a sweep its axes, the limits of its bisections and its heatmaps; then one section
per case: every metric beside its threshold (PASS/FAIL) and the case's plot (`wbc.plot`, the
figure of ``wbc run --plot``) when it was made (``--report`` on check and sweep makes them).

A heatmap's cell (x, y) is the ``reduce`` (mean, min, max) over the cases (or searches) at that
x and y, of: the bisect axis's limit, ``passed`` (the fraction of cases that passed) or a
metric (as its threshold judges it, `column_value`); ``split`` draws one heatmap
per value of that axis.
"""

from __future__ import annotations

import base64
import html
import itertools
import json
import math
from pathlib import Path
from typing import Any

from wbc.config import ConfigError

SCHEMAS = ("wbc.results/1", "wbc.sweep/1")

CSS = """
body{font:14px/1.4 system-ui,sans-serif;margin:1.5em auto;max-width:1200px;color:#222}
h1{font-size:1.5em}h2{font-size:1.2em;border-bottom:1px solid #ccc;margin-top:1.6em}
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ddd;padding:2px 8px;
text-align:left;font-variant-numeric:tabular-nums}th{background:#f3f3f3}
.PASS{color:#137333;font-weight:bold}.FAIL{color:#c5221f;font-weight:bold}
section.case{border:1px solid #ddd;border-radius:4px;padding:.3em 1em;margin:1em 0}
section.case h3{margin:.4em 0}img{max-width:100%}.muted{color:#777}
svg text{font:11px system-ui,sans-serif}
"""


def read_results(path: Path) -> dict:
    """A results document; `ConfigError` when the file is missing, not JSON or not ours."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(path, None, "", "file not found")
    try:
        doc = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ConfigError(path, exc.lineno, "", f"invalid JSON: {exc.msg}") from None
    if not isinstance(doc, dict) or doc.get("schema") not in SCHEMAS:
        found = doc.get("schema") if isinstance(doc, dict) else None
        raise ConfigError(path, None, "schema",
                          f"found {found!r}; expected one of {', '.join(SCHEMAS)}")
    doc["_base"] = str(path.parent)
    return doc


def _e(x: Any) -> str:
    return html.escape(str(x))


def _num(x: Any) -> str:
    if x is None:
        return "-"
    if isinstance(x, bool):
        return str(x).lower()
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        return f"{int(x)}" if x == int(x) and abs(x) < 1e9 else f"{x:.4g}"
    return _e(x)


def _table(header: list[str], rows: list[list[str]], raw: bool = False) -> str:
    """An HTML table; cells are escaped unless ``raw``."""
    head = "".join(f"<th>{_e(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{c if raw else _e(c)}</td>" for c in r) + "</tr>"
                   for r in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def _verdict(passed: bool) -> str:
    word = "PASS" if passed else "FAIL"
    return f'<span class="{word}">{word}</span>'


def _threshold(e: dict) -> str:
    parts = [f">= {_num(e['min'])}" if e.get("min") is not None else "",
             f"<= {_num(e['max'])}" if e.get("max") is not None else ""]
    text = " and ".join(p for p in parts if p)
    return text + (f" (t >= {_num(e['after_s'])} s)" if e.get("after_s") else "")


def metrics_rows(record: dict) -> list[list[str]]:
    """Expectations first (metric, value, threshold, result), then every other metric."""
    rows = [[_e(e["metric"]), _num(e["value"]), _e(_threshold(e)), _verdict(e["passed"])]
            for e in record["expectations"]]
    checked = {e["metric"] for e in record["expectations"]}
    rows += [[_e(k), _num(v), "", ""] for k, v in record["metrics"].items() if k not in checked]
    return rows


def _image(record: dict, base: Path, out_dir: Path) -> str:
    plot = record.get("plot")
    if not plot:
        return '<p class="muted">no plot (run with --report to make one per case)</p>'
    for candidate in (Path(plot), base / plot, out_dir / "plots" / Path(plot).name):
        if candidate.is_file():
            data = base64.b64encode(candidate.read_bytes()).decode()
            return f'<img alt="plot of {_e(record["name"])}" src="data:image/png;base64,{data}">'
    return f'<p class="muted">plot {_e(plot)} not found</p>'


def _case_section(index: int, title: str, record: dict, passed: bool, base: Path,
                  out_dir: Path) -> str:
    info = (f"{_e(record['formulation'])}/{_e(record['solver'])}, seed {record['seed']}, "
            f"{_num(record['duration_s'])} s simulated, wall {_num(record.get('total_wall_s'))} s")
    return (f'<section class="case" id="case-{index}" data-name="{_e(title)}">'
            f"<h3>{_e(title)} {_verdict(passed)}</h3><p class=\"muted\">{info}</p>"
            + _table(["metric", "value", "threshold", "result"], metrics_rows(record), raw=True)
            + _image(record, base, out_dir) + "</section>")


# ---------------------------------------------------------------------------- heatmaps
def _color(frac: float) -> str:
    """A colour from dark blue (0) through teal to yellow (1)."""
    stops = [(0.0, (68, 1, 84)), (0.5, (33, 145, 140)), (1.0, (253, 231, 37))]
    frac = min(1.0, max(0.0, frac))
    for (f0, c0), (f1, c1) in itertools.pairwise(stops):
        if frac <= f1:
            w = (frac - f0) / (f1 - f0)
            return "#" + "".join(f"{round(a + w * (b - a)):02x}" for a, b in zip(c0, c1,
                                                                                 strict=True))
    return "#fde725"


def heatmap_svg(title: str, xs: list, ys: list, cells: dict[tuple, float], x_name: str,
                y_name: str) -> str:
    """An inline SVG heatmap: one cell per (x, y) with its value written in it."""
    cw, ch, left, top = 70, 28, 90, 40
    finite = [v for v in cells.values() if v is not None and math.isfinite(v)]
    lo, hi = (min(finite), max(finite)) if finite else (0.0, 1.0)
    w, h = left + cw * len(xs) + 10, top + ch * len(ys) + 40
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" '
             f'role="img" aria-label="{_e(title)}">',
             f'<text x="4" y="16" font-weight="bold">{_e(title)}</text>']
    for j, y in enumerate(ys):
        parts.append(f'<text x="{left - 6}" y="{top + ch * j + ch / 2 + 4}" '
                     f'text-anchor="end">{_e(_num(y))}</text>')
        for i, x in enumerate(xs):
            v = cells.get((x, y))
            ok = v is not None and math.isfinite(v)
            fill = _color((v - lo) / (hi - lo) if hi > lo else 1.0) if ok else "#eee"
            ink = "#000" if ok and (hi <= lo or (v - lo) / (hi - lo) > 0.6) else "#fff"
            parts.append(f'<rect x="{left + cw * i}" y="{top + ch * j}" width="{cw - 1}" '
                         f'height="{ch - 1}" fill="{fill}"/>')
            parts.append(f'<text x="{left + cw * i + cw / 2}" y="{top + ch * j + ch / 2 + 4}" '
                         f'text-anchor="middle" fill="{ink if ok else "#777"}">'
                         f'{_e(_num(v) if ok else "-")}</text>')
    for i, x in enumerate(xs):
        parts.append(f'<text x="{left + cw * i + cw / 2}" y="{top + ch * len(ys) + 14}" '
                     f'text-anchor="middle">{_e(_num(x))}</text>')
    parts.append(f'<text x="{left + cw * len(xs) / 2}" y="{top + ch * len(ys) + 32}" '
                 f'text-anchor="middle">{_e(x_name)}</text>')
    parts.append(f'<text x="4" y="{top - 8}">{_e(y_name)} ↓</text></svg>')
    return "".join(parts)


def _reduce(values: list[float], how: str) -> float | None:
    values = [v for v in values if v is not None and math.isfinite(v)]
    if not values:
        return None
    return {"mean": sum(values) / len(values), "min": min(values), "max": max(values)}[how]


def column_value(record: dict, metric: str) -> float | None:
    """A table column: the metric as its threshold judges it (over t >= after_s) when the
    case has a threshold on it, else over the whole run."""
    judged = [e["value"] for e in record["expectations"] if e["metric"] == metric]
    return judged[0] if judged else record["metrics"].get(metric)


def sweep_heatmaps(doc: dict) -> list[str]:
    """The SVGs of the spec's ``heatmaps`` (see the module docstring)."""
    axes = {a["name"]: a for a in doc["axes"]}
    bisect = next((a["name"] for a in doc["axes"] if a["kind"] == "bisect"), None)
    out = []
    for hm in doc.get("heatmaps", []):
        if hm["value"] == bisect:
            items = [(s["values"], s["limit"]) for s in doc["searches"]]
        elif hm["value"] == "passed":
            items = [(c["values"], 1.0 if c["passed"] else 0.0) for c in doc["cases"]]
        else:
            items = [(c["values"], column_value(c["record"], hm["value"]))
                     for c in doc["cases"]]
        splits = axes[hm["split"]]["values"] if hm.get("split") else [None]
        for split in splits:
            chosen = [(v, x) for v, x in items if split is None or v.get(hm["split"]) == split]
            xs, ys = axes[hm["x"]]["values"], axes[hm["y"]]["values"]
            cells = {(x, y): _reduce([val for v, val in chosen if v.get(hm["x"]) == x
                                      and v.get(hm["y"]) == y], hm.get("reduce", "mean"))
                     for x in xs for y in ys}
            title = hm.get("title") or f"{hm['value']} ({hm.get('reduce', 'mean')})"
            if split is not None:
                title += f", {hm['split']} = {_num(split)}"
            out.append(heatmap_svg(title, xs, ys, cells, hm["x"], hm["y"]))
    return out


# ---------------------------------------------------------------------------- the page
def _machine(doc: dict) -> str:
    m = doc.get("machine") or {}
    rows = [[k, str(v)] for k, v in m.items()]
    rows += [[k, str(v) if v is not None else "not installed"]
             for k, v in (doc.get("versions") or {}).items()]
    return "<h2>Machine and versions</h2>" + _table(["", ""], rows)


def render(doc: dict, out_dir: Path) -> str:
    """The page's HTML."""
    base = Path(doc.get("_base", "."))
    sweep = doc["schema"] == "wbc.sweep/1"
    title = f"wbc sweep {Path(doc['spec']).stem}" if sweep else "wbc check"
    body = [f"<h1>{_e(title)} {_verdict(bool(doc['passed']))}</h1>"]
    body.append(f"<p class=\"muted\">created {_e(doc.get('created', ''))}; command "
                f"<code>{_e(' '.join(doc.get('command') or []))}</code></p>")
    if sweep:
        cases = doc["cases"]
        names = [a["name"] for a in doc["axes"] if a["kind"] != "bisect"]
        body.append(f"<p>{_e(doc.get('description', ''))}</p><p>scenario "
                    f"<code>{_e(doc['scenario'])}</code>"
                    + (f" variant {_e(doc['variant'])}" if doc.get("variant") else "")
                    + f"; {len(cases)} cases, {sum(c['passed'] for c in cases)} passed; "
                    f"wall time {_num(doc.get('wall_time_s'))} s ({doc.get('cases_run')} "
                    "cases run in that session)</p>")
        body.append("<h2>Axes</h2>" + _table(
            ["axis", "--set key", "kind", "values"],
            [[a["name"], a["key"] or "(in set templates)", a["kind"],
              ", ".join(_num(v) for v in a["values"]) if a["kind"] != "bisect" else
              f"[{_num(a['low'])}, {_num(a['high'])}] to {_num(a['tolerance'])}"]
             for a in doc["axes"]]))
        if doc["searches"]:
            bisect = next(a["name"] for a in doc["axes"] if a["kind"] == "bisect")
            body.append("<h2>Limits (bisection)</h2>" + _table(
                [*names, f"largest {bisect} passed", "trials (value: passed)"],
                [[*(_num(s["values"][n]) for n in names), _num(s["limit"]),
                  ", ".join(f"{_num(v)}: {'yes' if p else 'no'}" for v, p in s["trials"])]
                 for s in doc["searches"]]))
        maps = sweep_heatmaps(doc)
        if maps:
            body.append("<h2>Heatmaps</h2>" + "".join(f"<div>{m}</div>" for m in maps))
        bisect_names = [a["name"] for a in doc["axes"] if a["kind"] == "bisect"]
        body.append("<h2>Cases</h2>" + _table(
            ["#", *names, *bisect_names, "result", "failed metrics", *doc["columns"]],
            [[f'<a href="#case-{i}">{i}</a>', *(_num(c["values"].get(n))
                                                 for n in names + bisect_names),
              _verdict(c["passed"]), _e(_failed(c["record"])),
              *(_num(column_value(c["record"], k)) for k in doc["columns"])]
             for i, c in enumerate(cases)], raw=True))
        sections = [_case_section(i, " ".join(f"{k}={_num(v)}" for k, v in c["values"].items()),
                                  c["record"], c["passed"], base, out_dir)
                    for i, c in enumerate(cases)]
    else:
        runs = doc["runs"]
        body.append(f"<p>{sum(r['passed'] for r in runs)}/{len(runs)} passed</p>")
        body.append("<h2>Cases</h2>" + _table(
            ["scenario", "formulation", "result", "failed metrics", "wall [s]",
             "real-time factor"],
            [[f'<a href="#case-{i}">{_e(r["name"])}</a>', _e(r["formulation"]),
              _verdict(r["passed"]), _e(_failed(r)), _num(r.get("total_wall_s")),
              _num(r.get("real_time_factor"))] for i, r in enumerate(runs)], raw=True))
        sections = [_case_section(i, r["name"], r, r["passed"], base, out_dir)
                    for i, r in enumerate(runs)]
    body.append(_machine(doc))
    body.append("<h2>Every case</h2>" + "".join(sections))
    return ("<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{_e(title)}</title><link rel=\"icon\" href=\"data:,\">"
            f"<style>{CSS}</style></head><body>{''.join(body)}</body></html>\n")


def _failed(record: dict) -> str:
    bad = [e["metric"] for e in record["expectations"] if not e["passed"]]
    if record.get("solver_failures"):
        bad.append(f"solver failures {record['solver_failures']}")
    return ", ".join(bad) or "-"


def write_report(doc: dict, out_dir: Path) -> Path:
    """Write ``out_dir/index.html`` of a results document; its path."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    page = out_dir / "index.html"
    page.write_text(render(doc, out_dir))
    return page
