"""wbc's build backend: setuptools' own, plus the ``ziglang`` wheel as a build requirement
when this machine has no C++ compiler (wbc/compiled/toolchain.py decides), so that
``pip install`` needs nothing but Python and pip, and a machine with g++ downloads no zig."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

from setuptools import build_meta as _setuptools
from setuptools.build_meta import *  # noqa: F403  (the PEP 517 hooks not redefined here)


def _toolchain():
    checkout = Path(__file__).resolve().parents[1]
    if str(checkout) not in sys.path:  # toolchain.py imports wbc.errors
        sys.path.insert(0, str(checkout))
    path = checkout / "wbc" / "compiled" / "toolchain.py"
    spec = importlib.util.spec_from_file_location("wbc_toolchain", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def _compiler_requirements() -> list[str]:
    toolchain = _toolchain()
    return [] if toolchain.system_compiler() else [toolchain.ZIG_REQUIREMENT]


def get_requires_for_build_wheel(config_settings=None):
    return [*_setuptools.get_requires_for_build_wheel(config_settings),
            *_compiler_requirements()]


def get_requires_for_build_editable(config_settings=None):
    return [*_setuptools.get_requires_for_build_editable(config_settings),
            *_compiler_requirements()]
