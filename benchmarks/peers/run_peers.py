#!/usr/bin/env python3
"""Run the peer benchmarks (TSID, placo) in their own environments and collect the results.

Stdlib only: runs from the wbc venv (or any Python >= 3.10). ``wbc bench --peers`` calls
:func:`run_peer`; from a shell::

    python benchmarks/peers/run_peers.py [--peers tsid,placo] [--stacks panda_arm,...]
                                         [--steps 2000] [--warmup 200] [--json]

Each result is one dict per stack, as printed by the peer script::

    {"peer", "stack", "steps", "median_us", "p99_us", "max_us", "cpu_median_us", "cpu_p99_us",
     "n_variables", "n_equalities", "n_inequalities", "nq", "nv", "warmup", "failures",
     "tracking_max", "notes", "versions", ...}

or ``{"peer", "stack", "error": "..."}`` for a stack the peer could not build or run.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import setup_env  # noqa: E402
import stacks as _stacks  # noqa: E402

PEERS = ("tsid", "placo")
STACKS = tuple(_stacks.STACKS)
SCRIPTS = {"tsid": HERE / "tsid_bench.py", "placo": HERE / "placo_bench.py"}


class PeerError(RuntimeError):
    """A peer environment could not be built, or its benchmark produced no result."""


def ensure_peer(peer: str, quiet: bool = False) -> dict:
    """Create or reuse the peer's venv; return its stamp (versions, robot file paths).

    Raises PeerError naming the failed setup step and its log file.
    """
    if peer not in SCRIPTS:
        raise PeerError(f"unknown peer {peer!r} (known: {', '.join(PEERS)})")
    try:
        return setup_env.ensure_env(peer, quiet=quiet)
    except setup_env.SetupError as exc:
        raise PeerError(f"cannot build the {peer} environment: {exc}") from exc


def peer_robots(peer: str = "placo", quiet: bool = True) -> dict[str, str]:
    """Paths of the example-robot-data files inside a peer env (share, panda, talos, srdfs).

    For the wbc side of the comparison: the same URDFs (the Panda through
    ``stacks.panda_arm_urdf``) and the same stack numbers (``stacks.STACKS``).
    """
    return dict(ensure_peer(peer, quiet=quiet)["robots"])


def run_peer(peer: str, stacks: list[str], steps: int, warmup: int | None = None,
             timeout: float | None = 900.0, quiet: bool = False,
             threads: int | None = 1) -> list[dict]:
    """Benchmark ``stacks`` on ``peer``; one result dict per stack, in order.

    Ensures the env exists first (the first TSID setup compiles libtsid: ~6 to 10 min on 2
    cores; later calls reuse it). A stack the peer cannot build comes back as a dict with an
    ``error`` key; an env that cannot be built, a crash of the peer process or a timeout raise
    PeerError.

    ``threads`` sets OMP_NUM_THREADS / OPENBLAS_NUM_THREADS / MKL_NUM_THREADS for the peer
    (default 1, a control loop's thread; None leaves the caller's environment). libtsid links
    OpenMP: with its default threads on a busy 2-core machine, solves took 10-100x longer.
    Run wbc's side with the same setting.
    """
    unknown = [s for s in stacks if s not in STACKS]
    if unknown:
        raise PeerError(f"unknown stack(s) {', '.join(unknown)} (known: {', '.join(STACKS)})")
    if steps < 1:
        raise PeerError(f"steps must be >= 1, got {steps}")
    stamp = ensure_peer(peer, quiet=quiet)
    python = setup_env.env_python(peer)
    cmd = [str(python), str(SCRIPTS[peer]), "--robots", json.dumps(stamp["robots"]),
           "--stacks", ",".join(stacks), "--steps", str(steps)]
    if warmup is not None:
        cmd += ["--warmup", str(warmup)]
    env = dict(os.environ)
    for k in ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME"):
        env.pop(k, None)
    if threads is not None:
        for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
            env[k] = str(threads)
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=timeout,
                              check=False)
    except subprocess.TimeoutExpired as exc:
        raise PeerError(f"{peer} benchmark timed out after {timeout:.0f} s "
                        f"(stacks {', '.join(stacks)}, {steps} steps)") from exc
    results: list[dict] = []
    for line in proc.stdout.splitlines():
        line = line.strip()
        if line.startswith("{"):
            try:
                results.append(json.loads(line))
            except ValueError:
                continue
    if not results:
        err = "\n".join(proc.stderr.strip().splitlines()[-15:])
        raise PeerError(f"{peer} benchmark printed no result (exit {proc.returncode}).\n"
                        f"  command: {' '.join(cmd[:2])} ...\n  stderr:\n{err}")
    got = {r.get("stack") for r in results}
    for s in stacks:  # a stack the process died on before printing
        if s not in got:
            results.append({"peer": peer, "stack": s,
                            "error": f"no result (peer process exit {proc.returncode})"})
    for r in results:
        r.setdefault("env", str(setup_env.env_dir(peer)))
    order = {s: i for i, s in enumerate(stacks)}
    return sorted(results, key=lambda r: order.get(r.get("stack"), len(order)))


def _table(results: list[dict]) -> str:
    head = (f"{'peer':6} {'stack':22} {'median µs':>10} {'p99 µs':>9} {'max µs':>9} "
            f"{'cpu med':>8} {'cpu p99':>8} {'vars':>5} {'eq':>4} {'ineq':>5} {'fail':>4}")
    rows = [head, "-" * len(head)]
    for r in results:
        if "error" in r:
            rows.append(f"{r['peer']:6} {r['stack']:22} error: {r['error']}")
            continue
        rows.append(f"{r['peer']:6} {r['stack']:22} {r['median_us']:10.1f} {r['p99_us']:9.1f} "
                    f"{r['max_us']:9.1f} {r.get('cpu_median_us', float('nan')):8.1f} "
                    f"{r.get('cpu_p99_us', float('nan')):8.1f} "
                    f"{r['n_variables']:5d} {r['n_equalities']:4d} {r['n_inequalities']:5d} "
                    f"{r.get('failures', 0):4d}")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--peers", default=",".join(PEERS))
    ap.add_argument("--stacks", default=",".join(STACKS))
    ap.add_argument("--steps", type=int, default=_stacks.STEPS)
    ap.add_argument("--warmup", type=int, default=None)
    ap.add_argument("--json", action="store_true",
                    help="one JSON object per line instead of a table")
    args = ap.parse_args(argv)
    results: list[dict] = []
    rc = 0
    for peer in [p for p in args.peers.split(",") if p]:
        try:
            results += run_peer(peer, [s for s in args.stacks.split(",") if s], args.steps,
                                args.warmup)
        except PeerError as exc:
            print(f"error: {exc}", file=sys.stderr)
            results.append({"peer": peer, "stack": "*", "error": str(exc).splitlines()[0]})
            rc = 1
    if args.json:
        for r in results:
            print(json.dumps(r))
    else:
        print(_table(results))
    return rc if all("error" not in r for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
