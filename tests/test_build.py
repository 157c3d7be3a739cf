"""The installation: a portable kernel, the compiler fallback, the shipped data, the core
without the optional extras (MuJoCo, rerun, matplotlib, qpsolvers)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from wbc.compiled import toolchain
from wbc.resources import SHIPPED, data_root, shipped


def _kernel():
    from wbc.compiled import kernel_module

    return kernel_module()


@pytest.mark.skipif(shutil.which("objdump") is None, reason="objdump (binutils) is not installed")
def test_portable_kernel_uses_no_instruction_beyond_the_baseline():
    """Built without WBC_NATIVE, the kernel holds no AVX instruction (no ymm/zmm register):
    it runs on every x86-64 CPU, Intel or AMD, old or new."""
    kernel = _kernel()
    if kernel.instruction_set != "baseline":
        pytest.skip("this kernel was built with WBC_NATIVE=1")
    if os.uname().machine != "x86_64":
        pytest.skip("the register check is for x86-64")
    disassembly = subprocess.run(["objdump", "-d", "--no-show-raw-insn", kernel.__file__],
                                 capture_output=True, text=True, check=True).stdout
    assert "%xmm" in disassembly  # SSE2, the baseline, is used: the check reads instructions
    wide = [line for line in disassembly.splitlines() if "%ymm" in line or "%zmm" in line]
    assert not wide, f"{len(wide)} AVX instructions, e.g. {wide[0].strip()}"


def test_arch_flags_are_the_baseline_unless_native_is_asked_for(monkeypatch):
    gnu = toolchain.Compiler(("g++",), "gnu")
    zig = toolchain.Compiler(("python", "-m", "ziglang", "c++"), "zig")
    assert toolchain.arch_flags(gnu, native=False, machine="x86_64") == [
        "-march=x86-64", "-mtune=generic"]
    assert toolchain.arch_flags(gnu, native=False, machine="aarch64") == ["-march=armv8-a"]
    assert toolchain.arch_flags(gnu, native=True, machine="x86_64") == ["-march=native"]
    assert toolchain.arch_flags(zig, native=False, machine="x86_64") == [
        "-target", "x86_64-linux-gnu", "-mcpu=baseline"]
    assert toolchain.arch_flags(zig, native=False, machine="aarch64") == [
        "-target", "aarch64-linux-gnu", "-mcpu=baseline"]
    monkeypatch.delenv("WBC_NATIVE", raising=False)
    assert not toolchain.native_requested()
    for value, native in (("1", True), ("0", False), ("", False)):
        assert toolchain.native_requested({"WBC_NATIVE": value}) is native


def test_the_kernel_links_pinocchio_only_with_the_same_cxx_library():
    gnu = toolchain.Compiler(("g++",), "gnu")
    zig = toolchain.Compiler(("zig", "c++"), "zig")
    assert "-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION" in toolchain.compile_flags(gnu, False)
    assert "-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION" not in toolchain.compile_flags(zig, False)
    native = toolchain.compile_flags(gnu, True)
    assert "-DEIGEN_MAX_ALIGN_BYTES=16" in native  # the library's layout of Pinocchio's Data


def test_no_system_compiler_means_the_zig_toolchain(tmp_path):
    """With no $CXX and none of c++, g++, clang++ on PATH, there is no system compiler, and the
    build backend asks pip for the ziglang wheel."""
    empty = {"PATH": str(tmp_path)}
    assert toolchain.system_compiler(empty) is None
    fake = tmp_path / "g++"
    fake.write_text("#!/bin/sh\necho 'g++ (fake) 12'\n")
    fake.chmod(0o755)
    found = toolchain.system_compiler(empty)
    assert found is not None and found.command == (str(fake),) and found.family == "gnu"
    assert toolchain.system_compiler({"CXX": "zig c++", "PATH": ""}).family == "zig"


def test_kernel_refuses_another_pinocchio(monkeypatch):
    import pinocchio

    from wbc.compiled import NotCompilableError, _kernel, kernel_module

    if not _kernel.pinocchio_version:
        pytest.skip("a header-only kernel (zig) does not link Pinocchio")
    monkeypatch.setattr(pinocchio, "__version__", "0.0.1")
    with pytest.raises(NotCompilableError, match="built against Pinocchio"):
        kernel_module()


def test_shipped_data_are_package_data():
    root = data_root()
    assert root.parent == Path(sys.modules["wbc"].__file__).resolve().parent
    for kind in SHIPPED:
        assert shipped(kind).is_dir()
    assert (shipped("scenarios") / "wam_circle.yaml").is_file()
    assert (shipped("benchmarks") / "peers" / "run_peers.py").is_file()


def test_cli_finds_the_shipped_scenarios_from_anywhere(tmp_path):
    """Outside a project directory, `wbc list` and `wbc validate` use the shipped files."""
    env = {k: v for k, v in os.environ.items()}
    proc = subprocess.run([sys.executable, "-m", "wbc.cli", "list"], cwd=tmp_path,
                          capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "wam_circle" in proc.stdout
    scenario = shipped("scenarios") / "wam_reach.yaml"
    proc = subprocess.run([sys.executable, "-m", "wbc.cli", "validate", str(scenario)],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr


#: run in a child process where the optional extras cannot be imported
_WITHOUT_EXTRAS = textwrap.dedent('''
    import sys

    class NotInstalled:
        NAMES = {"mujoco", "rerun", "matplotlib", "qpsolvers", "osqp", "quadprog"}

        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in self.NAMES:
                raise ModuleNotFoundError(f"No module named {name!r}", name=name)
            return None

    sys.meta_path.insert(0, NotInstalled())

    import numpy as np
    import pinocchio as pin

    import wbc
    from wbc.controller import Controller
    from wbc.formulations import make_formulation
    from wbc.mjcf import load_robot_model
    from wbc.model import Actuator, ModelError, RobotModel
    from wbc.tasks.joint_limits import JointLimitsTask
    from wbc.tasks.posture import PostureTask

    # a robot built in code (a real robot's model would come from its URDF)
    pin_model = pin.buildSampleModelManipulator()
    actuators = [Actuator(name=f"a{j}", joint=pin_model.names[j],
                          v_index=pin_model.joints[j].idx_v, tau_min=-200.0, tau_max=200.0)
                 for j in range(1, pin_model.njoints)]
    model = RobotModel(pin_model, actuators, [], np.full(pin_model.nq, -3.0),
                       np.full(pin_model.nq, 3.0), np.full(pin_model.nv, 4.0))
    q = np.zeros(model.nq) + 0.1
    v = np.zeros(model.nv)
    tasks = [JointLimitsTask("limits", level=0), PostureTask("posture", kp=25.0, kd=10.0,
                                                           level=1)]
    controller = Controller(model, tasks, make_formulation(sys.argv[1]))
    controller.initialize(q)
    for k in range(5):
        out = controller.step(k * 1e-3, q, v)
        assert out.ok and out.fallback is None, out.status
    tau = out.tau
    model.update(q, v)
    assert np.all(np.isfinite(tau)) and np.allclose(tau, model.g, atol=1e-6), tau - model.g
    try:
        load_robot_model(sys.argv[2])
    except ModelError as exc:
        assert "wbc[sim]" in str(exc), exc
    else:
        raise AssertionError("an MJCF file was read without MuJoCo")
    assert "mujoco" not in sys.modules
    print("ok")
''')


@pytest.mark.parametrize("formulation", ["weighted", "hierarchical", "osc"])
def test_the_controller_runs_without_the_optional_extras(formulation):
    """`import wbc`, building a controller and stepping it need only the core dependencies:
    MuJoCo (sim), rerun-sdk and matplotlib (viz) and qpsolvers (solvers) cannot be imported;
    a robot's MJCF file, whose actuators MuJoCo compiles, says which extra it needs."""
    proc = subprocess.run(
        [sys.executable, "-c", _WITHOUT_EXTRAS, formulation,
         str(shipped("robots") / "wam" / "wam.xml")],
        capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0 and proc.stdout.strip() == "ok", proc.stderr[-3000:]


def test_only_the_identity_unit_carries_the_sources_digest():
    """A change to one unit recompiles that unit and the identity unit (ccache hits the rest):
    no other unit's command line or source depends on the digest."""
    gnu = toolchain.Compiler(("g++",), "gnu")
    digest = toolchain.source_digest()
    assert not any(digest in flag for flag in toolchain.compile_flags(gnu, False))
    assert any(digest in flag for flag in toolchain.identity_flags(gnu, False))
    for source in toolchain.kernel_sources():
        uses = "WBC_KERNEL_" in source.read_text()
        assert uses == (source.name == toolchain.IDENTITY_UNIT), source.name


def test_the_start_order_names_existing_units_and_puts_them_first():
    """`LONGEST_FIRST` is a measured order: a renamed or removed unit must not linger in it."""
    names = [source.name for source in toolchain.kernel_sources()]
    for family, longest in (("gnu", toolchain.LONGEST_FIRST),
                            ("zig", toolchain.ZIG_LONGEST_FIRST)):
        assert set(longest) <= set(names)
        ordered = [s.name for s in sorted(toolchain.kernel_sources(),
                                          key=lambda s: toolchain.start_order(s, family))]
        assert ordered[:len(longest)] == list(longest)
        assert sorted(ordered) == sorted(names)
    assert toolchain.ZIG_LONGEST_FIRST[0] == "dynamics.cpp"


def test_build_jobs_fit_the_cores_and_the_available_memory(monkeypatch):
    """Every core, as long as the memory holds that many of the largest unit; WBC_BUILD_JOBS
    overrides, and a bad value is refused by name."""
    gnu, zig = toolchain.UNIT_PEAK_BYTES["gnu"], toolchain.UNIT_PEAK_BYTES["zig"]
    assert toolchain.build_jobs("gnu", cpus=2, available=24e9, setting="") == 2
    assert toolchain.build_jobs("gnu", cpus=8, available=3.5 * gnu, setting="") == 3
    assert toolchain.build_jobs("gnu", cpus=2, available=1.5 * gnu, setting="") == 1
    assert toolchain.build_jobs("gnu", cpus=2, available=0.2e9, setting="") == 1  # at least one
    assert toolchain.build_jobs("zig", cpus=4, available=2.5 * zig, setting="") == 2
    monkeypatch.setattr(toolchain, "available_memory", lambda: None)  # unknown: every core
    assert toolchain.build_jobs("gnu", cpus=3, setting="") == 3
    monkeypatch.undo()
    assert toolchain.build_jobs("gnu", cpus=2, available=0.2e9, setting="4") == 4
    for bad in ("0", "two", "-1"):
        with pytest.raises(toolchain.BuildError, match="WBC_BUILD_JOBS: found"):
            toolchain.build_jobs("gnu", cpus=2, available=24e9, setting=bad)
    if Path("/proc/meminfo").exists():
        assert toolchain.available_memory() > 0
