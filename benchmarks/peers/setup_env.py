#!/usr/bin/env python3
"""Create (or reuse) one virtual environment per peer controller library.

Each peer of ``wbc bench --peers`` runs in its own venv because their
binary wheels pin incompatible Pinocchio versions:

* ``tsid``  -- ``tsid==1.10.0`` + ``pin==4.0.0`` (the PyPI ``tsid`` binding wheel
  only works with pin 4.0.0).  ``tsid`` depends on ``libtsid==1.10.0``, which
  PyPI ships as an *sdist only*: pip compiles it with cmeel/CMake (about 10
  minutes on 2 cores, longer if cmeel also runs its unit tests, which we turn
  off).  We build that wheel once, explicitly, against ``libpinocchio==4.0.0``
  (pip's isolated build env would otherwise pick the newest libpinocchio, whose
  ABI differs from the pin 4.0.0 used at run time), and keep it in a wheelhouse
  beside the envs so that re-creating the env takes seconds.
* ``placo`` -- ``placo`` (binary wheel, pins ``pin==3.8.0``).

Both get ``example-robot-data==6.0.0`` (robot models only; its Python loader
is gone in 6.0.0, see :func:`robot_paths`).

Layout (root = ``$WBC_PEER_ENVS`` or ``benchmarks/.peer-envs``)::

    <root>/<peer>/              the venv
    <root>/<peer>/wbc-peer.json stamp: spec, versions, robot file paths
    <root>/_wheels/             locally built wheels (libtsid)
    <root>/_build/<name>/       cmeel's build tree while compiling (removed afterwards)
    <root>/logs/<peer>-*.log    full console output of every pip/venv step

Stdlib only: runnable with any Python >= 3.10 (the venvs are created with the
interpreter that runs this script unless ``$WBC_PEER_PYTHON`` names another).

Usage::

    python benchmarks/peers/setup_env.py [tsid|placo|all] [--force] [--quiet]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

HERE = Path(__file__).resolve().parent
DEFAULT_ROOT = HERE.parent / ".peer-envs"
ERD_VERSION = "6.0.0"


@dataclass(frozen=True)
class PeerSpec:
    """What one peer environment contains.

    ``build_wheels``: (requirement, constraints) pairs compiled with
    ``pip wheel --no-deps`` into the wheelhouse first (constraints also apply
    to the isolated build environment, through ``PIP_CONSTRAINT``).
    ``requirements``: installed with the wheelhouse as an extra index.
    ``check``: Python source run in the venv; must print one JSON object.
    """

    name: str
    requirements: tuple[str, ...]
    build_wheels: tuple[tuple[str, tuple[str, ...]], ...] = ()
    check: str = ""
    notes: tuple[str, ...] = field(default_factory=tuple)

    def digest(self) -> str:
        blob = json.dumps([self.requirements, self.build_wheels, self.check, sys.version_info[:2]])
        return hashlib.sha256(blob.encode()).hexdigest()[:16]


_CHECK_TAIL = """
import json, sys
print(json.dumps({"python": sys.version.split()[0], "versions": versions}))
"""

PEERS: dict[str, PeerSpec] = {
    "tsid": PeerSpec(
        name="tsid",
        requirements=("tsid==1.10.0", "libtsid==1.10.0", "pin==4.0.0",
                      f"example-robot-data=={ERD_VERSION}"),
        build_wheels=(("libtsid==1.10.0", ("libpinocchio==4.0.0", "pin==4.0.0")),),
        check=(
            "import tsid, pinocchio, numpy\n"
            "versions = {'tsid': getattr(tsid, '__version__', '1.10.0'), "
            "'pinocchio': pinocchio.__version__, 'numpy': numpy.__version__}\n"
            # build a robot: this is what crashes with a mismatched Pinocchio
            "m = pinocchio.buildSampleModelManipulator()\n"
            "r = tsid.RobotWrapper(m, False)\n"
            "assert r.nv == m.nv\n" + _CHECK_TAIL
        ),
    ),
    "placo": PeerSpec(
        name="placo",
        requirements=("placo==0.10.2", f"example-robot-data=={ERD_VERSION}"),
        check=(
            "import placo, pinocchio, numpy\n"
            "from importlib.metadata import version\n"
            "versions = {'placo': version('placo'), 'pinocchio': pinocchio.__version__, "
            "'numpy': numpy.__version__}\n" + _CHECK_TAIL
        ),
    ),
}


class SetupError(RuntimeError):
    """A setup step failed; ``str()`` names the peer, the step and the log file."""


def env_root() -> Path:
    return Path(os.environ.get("WBC_PEER_ENVS", str(DEFAULT_ROOT))).expanduser().resolve()


def env_dir(peer: str, root: Path | None = None) -> Path:
    return (root or env_root()) / peer


def env_python(peer: str, root: Path | None = None) -> Path:
    d = env_dir(peer, root)
    return d / ("Scripts/python.exe" if os.name == "nt" else "bin/python")


def stamp_path(peer: str, root: Path | None = None) -> Path:
    return env_dir(peer, root) / "wbc-peer.json"


def read_stamp(peer: str, root: Path | None = None) -> dict | None:
    p = stamp_path(peer, root)
    try:
        return json.loads(p.read_text())
    except (OSError, ValueError):
        return None


def _show(cmd: list[str]) -> str:
    """A command for the console: long ``-c`` programs shown as ``-c <code>``."""
    out = []
    for a in cmd:
        out.append("<code>" if "\n" in a else a)
    return " ".join(out)


class _Setup:
    def __init__(self, spec: PeerSpec, root: Path, quiet: bool) -> None:
        self.spec = spec
        self.root = root
        self.quiet = quiet
        self.logs = root / "logs"
        self.wheels = root / "_wheels"
        self.venv = env_dir(spec.name, root)
        self.python = env_python(spec.name, root)

    def say(self, msg: str) -> None:
        if not self.quiet:
            print(f"[peer-env {self.spec.name}] {msg}", file=sys.stderr, flush=True)

    def run(self, step: str, cmd: list[str], env: dict[str, str] | None = None) -> str:
        """Run ``cmd`` with output to a per-step log; raise SetupError naming the step."""
        self.logs.mkdir(parents=True, exist_ok=True)
        log = self.logs / f"{self.spec.name}-{step}.log"
        self.say(f"{step}: {_show(cmd)}  (log: {log})")
        t0 = time.monotonic()
        full_env = dict(os.environ)
        full_env.pop("PYTHONPATH", None)
        full_env.pop("VIRTUAL_ENV", None)
        full_env.update(env or {})
        with log.open("w") as fh:
            fh.write(f"$ {' '.join(cmd)}\n")
            for k, v in (env or {}).items():
                fh.write(f"# env {k}={v}\n")
            fh.flush()
            start = fh.tell()
            try:
                # streamed to the log (tail -f it during the long libtsid build)
                proc = subprocess.run(cmd, stdout=fh, stderr=subprocess.STDOUT,
                                      env=full_env, check=False)
            except OSError as exc:
                raise SetupError(f"peer {self.spec.name!r}: step {step!r} could not start: "
                                 f"{exc}") from exc
        with log.open() as fh:
            fh.seek(start)
            output = fh.read()
        dt = time.monotonic() - t0
        if proc.returncode != 0:
            tail = "\n".join(output.strip().splitlines()[-15:])
            raise SetupError(
                f"peer {self.spec.name!r}: step {step!r} failed "
                f"(exit {proc.returncode}, {dt:.0f} s).\n"
                f"  command: {' '.join(cmd)}\n  full log: {log}\n  last lines:\n{tail}"
            )
        self.say(f"{step}: done in {dt:.1f} s")
        return output

    def have_wheel(self, req: str) -> Path | None:
        """A wheel for ``name==version`` built earlier by this interpreter's Python version."""
        name, _, version = req.partition("==")
        stem = name.replace("-", "_").lower()
        base = os.environ.get("WBC_PEER_PYTHON", sys.executable)
        tag = subprocess.run([base, "-c", "import sys; print(f'cp{sys.version_info[0]}"
                              "{sys.version_info[1]}')"], capture_output=True, text=True,
                             check=False).stdout.strip()
        for w in sorted(self.wheels.glob("*.whl")):
            parts = w.name[:-4].split("-")
            py_tags = parts[-3].split(".") if len(parts) >= 5 else []
            if (parts[0].lower() == stem and (not version or parts[1] == version)
                    and (tag in py_tags or "py3" in py_tags)):
                return w
        return None

    def build(self) -> dict:
        spec = self.spec
        timings: dict[str, float] = {}
        t_all = time.monotonic()
        if self.venv.exists():
            self.say(f"removing stale environment {self.venv}")
            t0 = time.monotonic()
            shutil.rmtree(self.venv)
            timings["remove_s"] = time.monotonic() - t0
            self.say(f"removed in {timings['remove_s']:.1f} s")
        base = os.environ.get("WBC_PEER_PYTHON", sys.executable)
        t0 = time.monotonic()
        self.run("venv", [base, "-m", "venv", str(self.venv)])
        timings["venv_s"] = time.monotonic() - t0
        if not self.python.exists():
            raise SetupError(f"peer {spec.name!r}: step 'venv' produced no interpreter "
                             f"at {self.python}")
        pip = [str(self.python), "-m", "pip", "--disable-pip-version-check", "--no-input"]
        for req, constraints in spec.build_wheels:
            found = self.have_wheel(req)
            if found:
                self.say(f"reusing locally built wheel {found.name}")
                continue
            self.wheels.mkdir(parents=True, exist_ok=True)
            cfile = self.wheels / f"constraints-{req.partition('==')[0]}.txt"
            cfile.write_text("".join(c + "\n" for c in constraints))
            jobs = os.environ.get("CMEEL_JOBS", str(os.cpu_count() or 2))
            self.say(f"compiling {req} from source (PyPI has only an sdist; 6 to 10 min "
                     f"on 2 cores, CMEEL_JOBS={jobs}, tests off)")
            # cmeel builds in CMEEL_TEMP_DIR and leaves it behind: keep it here, remove it after
            scratch = self.root / "_build" / req.partition("==")[0]
            shutil.rmtree(scratch, ignore_errors=True)
            t0 = time.monotonic()
            self.run(
                f"build-{req.partition('==')[0]}",
                # -v: cmake and compiler output go to the log too
                [*pip, "wheel", "-v", "--no-deps", "--no-binary", req.partition("==")[0],
                 "-w", str(self.wheels), "-c", str(cfile), req],
                env={"PIP_CONSTRAINT": str(cfile), "CMEEL_RUN_TESTS": "OFF", "CMEEL_JOBS": jobs,
                     "CMEEL_TEMP_DIR": str(scratch)},
            )
            timings[f"build_{req.partition('==')[0]}_s"] = time.monotonic() - t0
            shutil.rmtree(scratch, ignore_errors=True)
            if not self.have_wheel(req):
                raise SetupError(f"peer {spec.name!r}: step 'build' left no wheel for {req} "
                                 f"in {self.wheels}")
        t0 = time.monotonic()
        extra = ["--find-links", str(self.wheels)] if spec.build_wheels else []
        self.run("install", [*pip, "install", *extra, *spec.requirements])
        timings["install_s"] = time.monotonic() - t0
        out = self.run("check", [str(self.python), "-c", spec.check])
        try:
            info = json.loads(out.strip().splitlines()[-1])
        except (ValueError, IndexError) as exc:
            raise SetupError(f"peer {spec.name!r}: step 'check' printed no JSON: "
                             f"{out[-500:]}") from exc
        paths = robot_paths(self.python)
        timings["total_s"] = time.monotonic() - t_all
        stamp = {
            "peer": spec.name,
            "digest": spec.digest(),
            "requirements": list(spec.requirements),
            "python": info["python"],
            "versions": info["versions"],
            "robots": paths,
            "setup_timings": {k: round(v, 1) for k, v in timings.items()},
            "created": time.strftime("%Y-%m-%dT%H:%M:%S"),
        }
        stamp_path(spec.name, self.root).write_text(json.dumps(stamp, indent=2) + "\n")
        self.say(f"ready in {timings['total_s']:.0f} s: {info['versions']}")
        return stamp


def robot_paths(python: Path) -> dict[str, str]:
    """Locate the Panda and Talos URDFs inside the env's example-robot-data.

    example-robot-data 6.0.0 is a cmeel wheel without a Python loader; its
    files live in ``<site-packages>/cmeel.prefix/share/example-robot-data/robots``.
    URDF mesh URIs are ``package://example-robot-data/robots/...``: the package dir is
    ``<site-packages>/cmeel.prefix/share`` (only needed to load meshes).
    """
    code = (
        "import json, sysconfig, pathlib\n"
        "sp = pathlib.Path(sysconfig.get_paths()['purelib'])\n"
        "share = sp / 'cmeel.prefix' / 'share' / 'example-robot-data' / 'robots'\n"
        "print(json.dumps({'share': str(share), "
        "'panda': str(share / 'panda_description' / 'urdf' / 'panda.urdf'), "
        "'panda_srdf': str(share / 'panda_description' / 'srdf' / 'panda.srdf'), "
        "'talos': str(share / 'talos_data' / 'robots' / 'talos_reduced.urdf'), "
        "'talos_srdf': str(share / 'talos_data' / 'srdf' / 'talos.srdf')}))\n"
    )
    out = subprocess.run([str(python), "-c", code], capture_output=True, text=True, check=False)
    if out.returncode != 0:
        raise SetupError(f"step 'locate-robots' failed: {out.stderr.strip()[-500:]}")
    paths = json.loads(out.stdout)
    missing = [k for k, v in paths.items() if not Path(v).exists()]
    if missing:
        raise SetupError(
            f"step 'locate-robots': example-robot-data {ERD_VERSION} files not found: "
            + ", ".join(f"{k}={paths[k]}" for k in missing)
        )
    return paths


def ensure_env(peer: str, force: bool = False, quiet: bool = False,
               root: Path | None = None) -> dict:
    """Return the env's stamp (creating or repairing the env when needed).

    Reuse rule: the venv's interpreter exists, its stamp's digest equals the
    current spec's and the robot files are still there.  Anything else
    rebuilds the env (locally built wheels in ``_wheels`` are kept).
    Raises :class:`SetupError` with the failing step's name and log.
    """
    if peer not in PEERS:
        raise SetupError(f"unknown peer {peer!r} (known: {', '.join(PEERS)})")
    root = root or env_root()
    spec = PEERS[peer]
    setup = _Setup(spec, root, quiet)
    stamp = read_stamp(peer, root)
    if not force and stamp and stamp.get("digest") == spec.digest() and setup.python.exists():
        if all(Path(p).exists() for p in stamp.get("robots", {}).values()):
            setup.say(f"reusing {setup.venv} ({stamp.get('versions')})")
            return stamp
        setup.say("stamp present but robot files missing: rebuilding")
    elif not force and stamp:
        setup.say("environment spec changed or interpreter missing: rebuilding")
    root.mkdir(parents=True, exist_ok=True)
    gi = root / ".gitignore"
    if not gi.exists():
        gi.write_text("*\n")
    return setup.build()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("peer", nargs="?", default="all", choices=[*PEERS, "all"])
    ap.add_argument("--force", action="store_true",
                    help="rebuild the venv even if it is up to date")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    peers = list(PEERS) if args.peer == "all" else [args.peer]
    rc = 0
    for p in peers:
        try:
            stamp = ensure_env(p, force=args.force, quiet=args.quiet)
            print(json.dumps(stamp))
        except SetupError as exc:
            print(f"error: {exc}", file=sys.stderr)
            rc = 1
    return rc


if __name__ == "__main__":
    sys.exit(main())
