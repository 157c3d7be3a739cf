"""How the compiled kernel is built: its sources, the C++ compiler, the flags.

Standard library only: setup.py and the build backend (buildsys/wbc_backend.py) load this file
by its path, before any of wbc's dependencies is installed, and `wbc.compiled` reads the
sources' digest from it to refuse a kernel built from other sources.

- **Compiler.** ``$CXX`` when set, else the first of ``c++``, ``g++``, ``clang++`` on PATH,
  else the C++ toolchain of the ``ziglang`` wheel (clang with its own libc++, linked
  statically), which the build backend asks pip for when no compiler is found.
- **Instruction set.** Portable by default: the architecture's baseline (x86-64: SSE2; aarch64:
  ARMv8-A), so that one wheel runs on every CPU of its architecture. ``WBC_NATIVE=1`` tunes for
  the building machine (``-march=native``), which makes Eigen use AVX2/FMA where the CPU has
  them; a kernel built so may die with an illegal instruction on another CPU.
- **Parallel translation units.** The sources are compiled side by side, longest first
  (`LONGEST_FIRST`), then linked. A zig build also links its libc++ (built on a machine's
  first zig link) beside them. How many at once (`build_jobs`): ``WBC_BUILD_JOBS`` when set,
  else every core as long as the memory the system has available holds that many of the
  largest unit (`UNIT_PEAK_BYTES`), so that a small board builds one unit at a time instead of
  running out of memory.
- **Pinocchio's compiled algorithms.** With a system compiler (libstdc++, the ABI of the pin
  wheel) the kernel declares Pinocchio's algorithms as explicitly instantiated
  (``PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION``) and links the ``libpinocchio_default`` that the
  pin wheel ships, instead of instantiating them itself: that is most of the compile time and
  memory (measured: the algorithms alone, header-only, 146 s and 3.6 GB with g++ 12 -O2). The
  kernel then records the Pinocchio version it was built against, and `wbc.compiled` refuses
  it beside another one. zig's libc++ cannot call into a libstdc++ library, so a zig build
  compiles the algorithms itself (header-only).
- **Units.** Each header of ``src/`` declares and its unit defines (kernel.hpp lists them), so
  that every body is compiled once, Pinocchio's headers only in the units that build or read
  the model, pybind11's only in bindings.cpp. Measured on this 2-core AMD EPYC, g++ 12, both
  builds in the same hour: the six units of before, 445 s wall, 765 s CPU, 3.3 GB summed peak;
  ten units, 184 s, 290 s and 1.7 GB (2026-12-17). The eleven of today, started in the order
  of `LONGEST_FIRST`: 127 s wall, 251 s CPU, 1.95 GiB summed peak (1.05 GB the largest unit),
  against 150 s started largest file first, in the same hour (2026-12-22); on a 2-core Intel
  Xeon @ 2.60GHz the same build took 73 s wall, 136 s CPU, 1968 MiB summed peak. GCC's default
  garbage collector: collecting at 10 % heap growth (the earlier ``--param=ggc-min-expand=10``)
  cost qp.cpp 41 % more CPU for 17 % less memory (80.5 against 57.1 s, 1.31 against 1.57 GB).
- **ccache**, when it is on PATH and ``WBC_CCACHE`` is not ``0``, caches the objects of a
  system compiler across rebuilds. Only `IDENTITY_UNIT` is compiled with the sources' digest,
  so a change to one unit recompiles that unit and identity.cpp (three functions).
"""

from __future__ import annotations

import hashlib
import os
import platform
import shlex
import shutil
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from wbc.errors import WbcError

#: the kernel's sources and headers, beside this file
SOURCE_DIR = Path(__file__).resolve().parent / "src"

#: compilers looked for on PATH, in this order, when $CXX is not set
SYSTEM_COMPILERS = ("c++", "g++", "clang++")

#: the pip requirement of the fallback toolchain (the build backend installs it on demand)
ZIG_REQUIREMENT = "ziglang>=0.13,<0.18"


class BuildError(WbcError, RuntimeError):
    """The kernel cannot be built (no compiler, or a compiler that failed)."""


def kernel_sources() -> list[Path]:
    """The translation units of the kernel, in a fixed order."""
    return sorted(SOURCE_DIR.glob("*.cpp"))


def source_digest() -> str:
    """SHA-256 over every source and header of the kernel (names and contents)."""
    digest = hashlib.sha256()
    for path in sorted([*SOURCE_DIR.glob("*.cpp"), *SOURCE_DIR.glob("*.hpp")]):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


@dataclass(frozen=True)
class Compiler:
    """A C++ compiler's command line prefix and its family (``gnu``, ``clang`` or ``zig``)."""

    command: tuple[str, ...]
    family: str

    def describe(self) -> str:
        return " ".join(self.command)


def _family(command: list[str]) -> str:
    if "ziglang" in command or any(Path(part).name == "zig" for part in command):
        return "zig"
    try:
        version = subprocess.run([*command, "--version"], capture_output=True, text=True,
                                 timeout=30).stdout
    except (OSError, subprocess.TimeoutExpired):
        return "gnu"
    return "clang" if "clang" in version else "gnu"


def system_compiler(environ: dict[str, str] | None = None) -> Compiler | None:
    """``$CXX``, else the first of `SYSTEM_COMPILERS` on PATH; None when there is none."""
    environ = dict(os.environ if environ is None else environ)
    if environ.get("CXX"):
        command = shlex.split(environ["CXX"])
        return Compiler(tuple(command), _family(command))
    for name in SYSTEM_COMPILERS:
        found = shutil.which(name, path=environ.get("PATH"))
        if found:
            return Compiler((found,), _family([found]))
    return None


def zig_compiler() -> Compiler | None:
    """The ``ziglang`` wheel's ``zig c++``, when that wheel is importable."""
    try:
        import ziglang  # noqa: F401
    except ImportError:
        return None
    return Compiler((sys.executable, "-m", "ziglang", "c++"), "zig")


def find_compiler() -> Compiler:
    """The compiler to build with: a system one, else zig's; BuildError when neither."""
    compiler = system_compiler() or zig_compiler()
    if compiler is None:
        raise BuildError(
            "building wbc's kernel needs a C++17 compiler: none of $CXX, "
            f"{', '.join(SYSTEM_COMPILERS)} is on PATH and the ziglang wheel is not installed "
            f"(`pip install '{ZIG_REQUIREMENT}'`, or install g++)")
    return compiler


def native_requested(environ: dict[str, str] | None = None) -> bool:
    environ = os.environ if environ is None else environ
    return environ.get("WBC_NATIVE", "") not in ("", "0")


def arch_flags(compiler: Compiler, native: bool, machine: str | None = None) -> list[str]:
    """The instruction-set flags: the architecture's baseline, or the building CPU's."""
    machine = (machine or platform.machine()).lower()
    arm = machine in ("aarch64", "arm64")
    if compiler.family == "zig":
        target = ["-target", f"{'aarch64' if arm else 'x86_64'}-linux-gnu"]
        return [*target, "-mcpu=native" if native else "-mcpu=baseline"]
    if native:
        return ["-mcpu=native"] if arm and compiler.family == "clang" else ["-march=native"]
    return ["-march=armv8-a"] if arm else ["-march=x86-64", "-mtune=generic"]


def links_pinocchio(compiler: Compiler) -> bool:
    """Whether the kernel links the pin wheel's ``libpinocchio_default`` (same C++ library)."""
    return compiler.family != "zig"


def compile_flags(compiler: Compiler, native: bool) -> list[str]:
    """Every flag of one translation unit's compilation, but the include directories."""
    linked = []
    if links_pinocchio(compiler):
        linked = ["-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION"]
        if native:
            # the library is built for the baseline: keep Eigen's alignment (and so the
            # layout of Pinocchio's Data) the same on both sides of the calls
            linked += ["-DEIGEN_MAX_ALIGN_BYTES=16", "-DEIGEN_MAX_STATIC_ALIGN_BYTES=16"]
    return [
        "-std=c++17", "-O2", "-g0", "-fPIC", "-fvisibility=hidden", "-w",
        *arch_flags(compiler, native),
        "-DNDEBUG",
        # Pinocchio's Boost configuration (its CMake targets' compile definitions)
        "-DBOOST_MPL_LIMIT_LIST_SIZE=30", "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
        "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_FUSION_INVOKE_MAX_ARITY=12",
        *linked,
    ]


#: the units that take longest to compile, longest first, for a system compiler (g++ 12 -O2 on
#: this 2-core AMD EPYC, 2026-12-22, seconds of CPU: qp 47, proxqp 43, elimination 40, bindings
#: 35, kernel 27, dynamics 24, frame_tasks 24, contacts 21, osc 19). Started first, they do not
#: leave one core finishing a long unit while the other idles: by file size, proxqp.cpp (60 lines
#: of calls into ProxSuite) started last and the build took 20 s longer.
LONGEST_FIRST = ("qp.cpp", "proxqp.cpp", "elimination.cpp", "bindings.cpp", "kernel.cpp",
                 "dynamics.cpp", "frame_tasks.cpp", "contacts.cpp", "osc.cpp")
#: the same for zig, which instantiates Pinocchio's algorithms in dynamics.cpp itself (156 s of
#: the build's ~360 s of CPU, 2.5 GB; then proxqp 42, qp 40, kernel 30, elimination 30)
ZIG_LONGEST_FIRST = ("dynamics.cpp", *(name for name in LONGEST_FIRST if name != "dynamics.cpp"))


def start_order(source: Path, family: str = "gnu") -> tuple[int, int]:
    """Sort key of the units for a compiler family: `LONGEST_FIRST` (`ZIG_LONGEST_FIRST` for
    zig) in its order, then the units it does not list, largest file first."""
    longest = ZIG_LONGEST_FIRST if family == "zig" else LONGEST_FIRST
    if source.name in longest:
        return longest.index(source.name), 0
    return len(longest), -source.stat().st_size


#: the most memory one unit takes to compile, per compiler family [bytes] (measured 2026-12-22:
#: g++ 12 -O2, qp.cpp 1.05 GB, proxqp.cpp 1.04 GB; zig, dynamics.cpp with Pinocchio's
#: algorithms, 2.47 GB), rounded up: what `build_jobs` budgets per unit compiled at once
UNIT_PEAK_BYTES = {"gnu": 1.2e9, "clang": 1.2e9, "zig": 2.7e9}


def available_memory() -> float | None:
    """The memory the system can give without swapping [bytes] (Linux's MemAvailable), or
    None where unknown."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    return None


def build_jobs(family: str, cpus: int | None = None, available: float | None = None,
               setting: str | None = None) -> int:
    """Units compiled at once: ``WBC_BUILD_JOBS`` (``setting``) when set, an integer >= 1;
    else min(cores, available memory / `UNIT_PEAK_BYTES` of the family), at least 1. Without
    arguments, reads the environment, the cores and `available_memory`."""
    setting = os.environ.get("WBC_BUILD_JOBS", "") if setting is None else setting
    if setting.strip():
        try:
            jobs = int(setting)
        except ValueError:
            jobs = 0
        if jobs < 1:
            raise BuildError(f"WBC_BUILD_JOBS: found {setting!r}; expected an integer >= 1 "
                             "(the translation units compiled at once)")
        return jobs
    cpus = cpus or os.cpu_count() or 1
    available = available_memory() if available is None else available
    if available is None:
        return cpus
    return max(1, min(cpus, int(available // UNIT_PEAK_BYTES.get(family, UNIT_PEAK_BYTES["gnu"]))))


#: the one unit that records what the kernel was built from (`identity_flags`): the others'
#: command lines do not change with the sources, so that ccache recompiles only what changed
IDENTITY_UNIT = "identity.cpp"


def identity_flags(compiler: Compiler, native: bool) -> list[str]:
    """The sources' digest, the instruction set and the toolchain, for `IDENTITY_UNIT`."""
    return [
        f'-DWBC_KERNEL_SOURCE_SHA256="{source_digest()}"',
        f'-DWBC_KERNEL_INSTRUCTION_SET="{"native" if native else "baseline"}"',
        f'-DWBC_KERNEL_COMPILER="{compiler.family}"',
    ]


def _with_ccache(compiler: Compiler) -> list[str]:
    ccache = shutil.which("ccache")
    if compiler.family != "zig" and ccache and os.environ.get("WBC_CCACHE", "1") != "0":
        return [ccache, *compiler.command]
    return list(compiler.command)


def build(output: Path, include_dirs: list[str], library_dir: str, build_dir: Path,
          log=print) -> None:
    """Compile every translation unit in parallel into ``build_dir``, link ``output``.

    ``library_dir`` holds ``libpinocchio_default`` (the pin wheel's ``cmeel.prefix/lib``);
    installed, the kernel (``wbc/compiled/``) finds it two directories up, in site-packages.
    """
    compiler = find_compiler()
    native = native_requested()
    flags = compile_flags(compiler, native) + [f"-I{d}" for d in include_dirs]
    build_dir.mkdir(parents=True, exist_ok=True)
    sources = kernel_sources()
    available = available_memory()
    jobs = build_jobs(compiler.family, available=available)
    memory = f", {available / 1e9:.1f} GB of memory available" if available else ""
    log(f"[wbc] building the kernel with {compiler.describe()} ({compiler.family}; "
        f"{'native' if native else 'portable'} instruction set; {len(sources)} units, "
        f"{jobs} at a time: {os.cpu_count()} cores{memory})")

    def run(command: list[str], what: str) -> None:
        """Runs one compiler command; logs its wall time, or raises `BuildError` with its output."""
        start = time.monotonic()
        result = subprocess.run(command, capture_output=True, text=True)
        if result.returncode != 0:
            raise BuildError(f"{what} failed:\n{shlex.join(command)}\n"
                             f"{result.stdout}{result.stderr}")
        log(f"[wbc]   {what}: {time.monotonic() - start:.0f} s")

    def compile_one(source: Path) -> Path:
        obj = build_dir / (source.stem + ".o")
        identity = identity_flags(compiler, native) if source.name == IDENTITY_UNIT else []
        run([*_with_ccache(compiler), *flags, *identity, "-c", str(source), "-o", str(obj)],
            f"compiling {source.name}")
        return obj

    def link(objects: list[Path], target: Path) -> None:
        command = [*compiler.command, "-shared", *arch_flags(compiler, native), "-fPIC",
                   *map(str, objects), "-o", str(target)]
        if links_pinocchio(compiler):
            command += [f"-L{library_dir}", "-lpinocchio_default",
                        "-Wl,-rpath,$ORIGIN/../../cmeel.prefix/lib", "-Wl,--as-needed"]
        run(command, f"linking {target.name}")

    def warm_up_zig() -> None:
        # zig builds libc++, libc++abi and libunwind for the target at its first link on a
        # machine (into its global cache), on one core: 169 s here. Linked first, beside the
        # units rather than after them, a small library with the kernel's link command makes
        # it part of the parallel build.
        source = build_dir / "zig_warm_up.cpp"
        source.write_text("#include <string>\n"
                          'int wbc_zig_warm_up() { return int(std::string("wbc").size()); }\n')
        link([source], build_dir / "zig_warm_up.so")

    sources.sort(key=lambda source: start_order(source, compiler.family))
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        futures = [pool.submit(warm_up_zig)] if compiler.family == "zig" else []
        units = [pool.submit(compile_one, source) for source in sources]
        futures += units
        try:
            for future in futures:
                future.result()
        except BuildError:
            for future in futures:
                future.cancel()
            raise
        objects = [future.result() for future in units]
    output.parent.mkdir(parents=True, exist_ok=True)
    link(objects, output)
