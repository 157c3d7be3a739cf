"""The layers of docs/design.md §7, as import contracts; one exception root; task file names.

The contracts live in pyproject.toml (``[tool.importlinter]``) and are checked by import-linter's
``lint-imports`` on the source tree: every import counts, a lazy one inside a function too. The
negative test copies the package, adds one forbidden import inside a task's function and checks
that the same contracts break on it.
"""

from __future__ import annotations

import importlib
import inspect
import os
import pkgutil
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import wbc
from wbc.errors import WbcError
from wbc.tasks import TASK_TYPES

SOURCE = Path(wbc.__file__).resolve().parents[1]
PYPROJECT = SOURCE / "pyproject.toml"
needs_source = pytest.mark.skipif(
    not PYPROJECT.is_file(),
    reason="the import contracts are checked on the source tree (pyproject.toml), not on an "
           "installed wheel")

#: the modules of the controller side: what runs on a robot, without MuJoCo or the runner
CONTROLLER_SIDE = {"wbc.controller", "wbc.compiled", "wbc.compiled_step", "wbc.monitor",
                   "wbc.estimation", "wbc.formulations", "wbc.constraints", "wbc.tasks", "wbc.qp",
                   "wbc.model"}
#: what the controller side never imports
PLANT_AND_ABOVE = {"mujoco", "wbc.sim", "wbc.scenario", "wbc.cli"}


def _contracts() -> dict[str, dict]:
    config = tomllib.loads(PYPROJECT.read_text())["tool"]["importlinter"]
    return {c["id"]: c for c in config["contracts"]}


def _lint_imports(root: Path) -> subprocess.CompletedProcess:
    """``lint-imports`` with ``root``'s pyproject.toml on the package ``wbc`` found in ``root``."""
    code = ("import sys; from importlinter.cli import lint_imports; "
            "sys.exit(lint_imports(no_cache=True, no_logo=True))")
    return subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True,
                          text=True, env={**os.environ, "PYTHONPATH": str(root)}, timeout=300)


@needs_source
def test_the_contracts_name_the_layers_and_the_controller_side():
    contracts = _contracts()
    forbidden = contracts["controller-without-plant"]
    assert forbidden["type"] == "forbidden"
    assert CONTROLLER_SIDE.issubset(forbidden["source_modules"])
    assert PLANT_AND_ABOVE.issubset(forbidden["forbidden_modules"])
    assert not forbidden.get("ignore_imports")  # no exception
    layers = contracts["layers"]
    assert layers["type"] == "layers" and not layers.get("ignore_imports")
    rank = {m.strip(): i for i, layer in enumerate(layers["layers"]) for m in layer.split("|")}
    assert rank["wbc.cli"] < rank["wbc.soak"] < rank["wbc.scenario"] < rank["wbc.controller"]
    assert rank["wbc.scenario"] < rank["wbc.sim"]
    assert rank["wbc.controller"] < rank["wbc.formulations"] < rank["wbc.tasks"]
    assert rank["wbc.tasks"] < rank["wbc.model"] < rank["wbc.errors"]
    # every module of the package has its layer: a new one cannot escape the contract
    modules = {f"wbc.{m.name}" for m in pkgutil.iter_modules(wbc.__path__)}
    assert modules - set(rank) == set()


@needs_source
def test_the_import_contracts_hold():
    done = _lint_imports(SOURCE)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "2 kept, 0 broken" in done.stdout, done.stdout


@needs_source
def test_a_lazy_import_of_the_plant_in_a_task_breaks_the_contracts(tmp_path):
    shutil.copytree(SOURCE / "wbc", tmp_path / "wbc", symlinks=True,
                    ignore=shutil.ignore_patterns("_data", "__pycache__", "*.so", "src"))
    shutil.copy(PYPROJECT, tmp_path / "pyproject.toml")
    task = tmp_path / "wbc" / "tasks" / "com.py"
    task.write_text(task.read_text() + "\n\ndef _plant():\n    from wbc.sim import Plant\n\n"
                    "    return Plant\n")
    done = _lint_imports(tmp_path)
    assert done.returncode != 0, done.stdout
    assert "wbc.tasks.com -> wbc.sim" in done.stdout, done.stdout
    assert "0 kept, 2 broken" in done.stdout, done.stdout


def _wbc_modules() -> list[str]:
    names = ["wbc"]
    for info in pkgutil.walk_packages(wbc.__path__, "wbc."):
        names.append(info.name)
    return names


def test_every_exception_wbc_defines_derives_from_wbc_error():
    """Every exception class defined in a wbc module (imported: the class objects, not a grep)
    is a `WbcError`, so ``except WbcError`` catches whatever wbc raises of its own."""
    found, not_rooted = [], []
    for name in _wbc_modules():
        try:
            module = importlib.import_module(name)
        except ImportError as exc:  # an optional extra's module that is not installed
            if (exc.name or "").split(".")[0] == "wbc":
                raise
            continue
        for cls_name, cls in vars(module).items():
            if (inspect.isclass(cls) and issubclass(cls, BaseException)
                    and cls.__module__ == name):
                found.append(f"{name}.{cls_name}")
                if not issubclass(cls, WbcError):
                    not_rooted.append(f"{name}.{cls_name}")
    assert "wbc.config.ConfigError" in found and "wbc.opspace.SingularTaskError" in found
    assert not_rooted == []


def test_every_task_file_is_named_after_its_registered_type():
    """wbc/tasks/<type>.py holds the task registered as ``type: <type>``; the package's other
    files (base, frame: shared machinery) register none. Types a test registers from its own
    file (Python-only tasks) are not wbc's files."""
    built_in = {t: cls for t, cls in TASK_TYPES.items() if cls.__module__.startswith("wbc.")}
    for type_name, cls in built_in.items():
        assert cls.__module__ == f"wbc.tasks.{type_name}", (type_name, cls.__module__)
    shared = {"wbc.tasks.base", "wbc.tasks.frame"}
    registered = {cls.__module__ for cls in built_in.values()}
    import wbc.tasks

    files = {f"wbc.tasks.{m.name}" for m in pkgutil.iter_modules(wbc.tasks.__path__)}
    assert files == registered | shared
