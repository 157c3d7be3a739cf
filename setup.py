"""Build of the compiled kernel (wbc/compiled/src/); everything else is in pyproject.toml.

The kernel is C++ on Pinocchio, Eigen, Boost and ProxSuite, whose headers come with the pinned
wheels of pin, cmeel-eigen and proxsuite (installed into pip's build environment from
[build-system] requires), and pybind11. How it is compiled (the compiler, the portable or
native instruction set, the parallel translation units, ccache) is wbc/compiled/toolchain.py,
loaded here by its path.
"""

import importlib.util
import sys
import sysconfig
from pathlib import Path

import pybind11
from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = Path(__file__).resolve().parent


def _toolchain():
    if str(HERE) not in sys.path:  # toolchain.py imports wbc.errors (wbc/__init__ only sets env)
        sys.path.insert(0, str(HERE))
    spec = importlib.util.spec_from_file_location(
        "wbc_toolchain", HERE / "wbc" / "compiled" / "toolchain.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


toolchain = _toolchain()


def cmeel_include() -> str:
    """The include directory of the cmeel wheels (pin, proxsuite, cmeel-eigen, cmeel-boost)."""
    for entry in sys.path:
        candidate = Path(entry) / "cmeel.prefix" / "include"
        if (candidate / "pinocchio").is_dir() and (candidate / "eigen3").is_dir():
            return str(candidate)
    raise toolchain.BuildError(
        "building wbc's kernel needs the headers of the pin and cmeel-eigen wheels "
        "(cmeel.prefix/include) on sys.path")


class BuildKernel(build_ext):
    """Compiles the kernel's translation units in parallel (`toolchain.build`)."""

    def build_extension(self, ext: Extension) -> None:
        include = cmeel_include()
        toolchain.build(
            Path(self.get_ext_fullpath(ext.name)),
            include_dirs=[include, f"{include}/eigen3", pybind11.get_include(),
                          sysconfig.get_paths()["include"]],
            library_dir=str(Path(include).parent / "lib"),
            build_dir=Path(self.build_temp) / "kernel",
            log=lambda message: print(message, flush=True),
        )


kernel = Extension("wbc.compiled._kernel",
                   sources=[str(p.relative_to(HERE)) for p in toolchain.kernel_sources()])
setup(ext_modules=[kernel], cmdclass={"build_ext": BuildKernel})
