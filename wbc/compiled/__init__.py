"""The compiled core: the C++ kernel of the control step (`wbc/compiled/src/`, built into the
extension ``wbc.compiled._kernel``), how it is built (`toolchain`) and its loader.

It sits below the tasks (docs/design.md §7): a task may call the core's functions (the frame
tasks' representations, `wbc.tasks.frame`), and `wbc.compiled_step` builds the kernel from a
controller's objects and runs its steps.
"""

from __future__ import annotations

from typing import Any

from wbc.errors import WbcError


class NotCompilableError(WbcError, ValueError):
    """The controller uses something the compiled kernel does not implement (the message
    lists every such thing)."""


def kernel_module() -> Any:
    """The extension `wbc.compiled._kernel`; NotCompilableError says why when it is missing,
    when it was built from other sources than those beside it (a stale build), or against
    another Pinocchio than the one installed (the kernel links Pinocchio's compiled algorithms,
    ``libpinocchio_default``, which must be the version whose headers it was built with)."""
    import pinocchio  # loads libpinocchio_default, which the kernel links by its soname

    from wbc.compiled import toolchain

    try:
        from wbc.compiled import _kernel
    except ImportError as exc:
        raise NotCompilableError(
            f"the compiled kernel is not built ({exc}); reinstall wbc "
            "(`pip install -e .` builds wbc/compiled/src/)") from None
    stale = toolchain.source_digest() != getattr(_kernel, "source_sha256", None)
    if toolchain.SOURCE_DIR.is_dir() and stale:
        raise NotCompilableError(
            f"the compiled kernel was built from another version of {toolchain.SOURCE_DIR}; "
            "rebuild it (`pip install -e .`, or `./dev`, which does so when the kernel's "
            "sources change)")
    built = getattr(_kernel, "pinocchio_version", "")
    if built and built != pinocchio.__version__:
        raise NotCompilableError(
            f"the compiled kernel was built against Pinocchio {built}, this environment has "
            f"{pinocchio.__version__}; rebuild wbc (`pip install --force-reinstall --no-deps "
            "wbc`) or install pin=={built}")
    return _kernel
