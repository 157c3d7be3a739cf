"""The files shipped with wbc: robots (MJCF), task stacks, scenarios, sweep specs and the peer
benchmarks.

They are package data, ``wbc/_data/{robots,tasks,scenarios,sweeps,benchmarks}``: in an installed
wheel real directories, in a source checkout symbolic links to the repository's top-level
directories, so that one lookup serves both and nothing depends on where a checkout is.
A scenario names its robot and stack relative to its own directory or a parent
(`wbc.config.resolve_path`), which holds for the shipped files in either layout.
"""

from __future__ import annotations

from pathlib import Path

from wbc.errors import WbcError

#: the directories shipped as package data
SHIPPED = ("robots", "tasks", "scenarios", "sweeps", "benchmarks")


def data_root() -> Path:
    """The directory that holds the shipped ``robots/``, ``tasks/``, ``scenarios/``,
    ``sweeps/`` and ``benchmarks/``."""
    root = Path(__file__).resolve().parent / "_data"
    if not (root / "scenarios").is_dir():
        raise WbcError(f"{root}: wbc's shipped data are missing (a broken installation: "
                       "reinstall wbc)")
    return root


def shipped(kind: str) -> Path:
    """The shipped directory ``kind`` (one of `SHIPPED`)."""
    if kind not in SHIPPED:
        raise ValueError(f"unknown shipped directory {kind!r}; one of {', '.join(SHIPPED)}")
    return data_root() / kind
