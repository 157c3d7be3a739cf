"""Every file in examples/ runs, shortened, and tracks: each is a loop of its own around MuJoCo
(docs/api.md) that takes ``--duration`` [s] and ends by printing its tracking error as

    ... error after <T> s: rms <x> mm, max <y> mm

measured by MuJoCo. examples/ is part of the checkout, not of the wheel: where it is absent
(the wheel's tests run outside the checkout) these tests skip.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import wbc

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
FILES = sorted(EXAMPLES.glob("*.py")) if EXAMPLES.is_dir() else []
#: settling 1 s, then judged for 0.5 s
DURATION_S = 1.5
#: the wam_circle scenario's goal (scenarios/wam_circle.yaml: rms ≤ 0.5 mm, max ≤ 2 mm)
RMS_MM, MAX_MM = 0.5, 2.0
ERROR = re.compile(r"error after [\d.]+ s: rms ([\d.]+) mm, max ([\d.]+) mm")

pytestmark = pytest.mark.skipif(not FILES, reason=f"no examples at {EXAMPLES} (not a checkout)")


def test_there_are_examples() -> None:
    assert FILES


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_example_runs_and_tracks(path: Path) -> None:
    env = dict(os.environ)
    package_root = str(Path(wbc.__file__).resolve().parents[1])  # the wbc these tests import
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [package_root, env.get("PYTHONPATH")]))
    done = subprocess.run([sys.executable, str(path), "--duration", str(DURATION_S)],
                          capture_output=True, text=True, env=env, timeout=600, cwd=path.parent)
    assert done.returncode == 0, done.stdout + done.stderr
    found = ERROR.findall(done.stdout)
    assert found, f"{path.name} printed no tracking error:\n{done.stdout}"
    for rms, worst in found:
        assert float(rms) <= RMS_MM and float(worst) <= MAX_MM, done.stdout
