"""Build of the compiled kernel (wbc/compiled/kernel.cpp); everything else is in pyproject.toml.

The kernel is header-only C++ on Pinocchio, Eigen, Boost and ProxSuite, whose headers come
with the pinned wheels of pin, cmeel-eigen and proxsuite (installed into pip's build
environment from [build-system] requires), and pybind11.
"""

import hashlib
import os
import sys
from pathlib import Path

import pybind11
from setuptools import Extension, setup


def cmeel_include() -> str:
    """The include directory of the cmeel wheels (pin, proxsuite, cmeel-eigen, cmeel-boost)."""
    for entry in sys.path:
        candidate = Path(entry) / "cmeel.prefix" / "include"
        if (candidate / "pinocchio").is_dir() and (candidate / "eigen3").is_dir():
            return str(candidate)
    raise RuntimeError("building wbc's kernel needs the headers of the pin and cmeel-eigen "
                       "wheels (cmeel.prefix/include) on sys.path")


include = cmeel_include()
# -march=native: the kernel is compiled on the machine that runs it (`pip install` from the
# source tree); AVX2/FMA make ProxSuite's dense factorisations faster (Talos' step 223 → 172 µs,
# benchmarks/PROFILE.md). WBC_KERNEL_PORTABLE=1 builds for any x86-64 (e.g. for a wheel).
native = [] if os.environ.get("WBC_KERNEL_PORTABLE") else ["-march=native"]
# the source's hash, compiled in: wbc.compiled refuses a kernel built from another kernel.cpp
source = Path(__file__).resolve().parent / "wbc" / "compiled" / "kernel.cpp"
source_hash = hashlib.sha256(source.read_bytes()).hexdigest()
kernel = Extension(
    "wbc.compiled._kernel",
    sources=["wbc/compiled/kernel.cpp"],
    include_dirs=[include, f"{include}/eigen3", pybind11.get_include()],
    define_macros=[("NDEBUG", None), ("BOOST_MPL_LIMIT_LIST_SIZE", "30"),
                   ("BOOST_MPL_LIMIT_VECTOR_SIZE", "30"),
                   ("BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", None),
                   ("BOOST_FUSION_INVOKE_MAX_ARITY", "12"),
                   ("WBC_KERNEL_SOURCE_SHA256", f'"{source_hash}"')],
    # -g0: Python's default flags ask for debug information, which triples the build time of
    # these templates
    extra_compile_args=["-std=c++17", "-O3", "-g0", *native, "-fvisibility=hidden", "-w"],
    language="c++",
)

setup(ext_modules=[kernel])
