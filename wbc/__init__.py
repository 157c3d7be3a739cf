"""wbc: optimization-based whole-body control (see README.md)."""

import os

# The controller's matrices are small (at most ~100 × 100): a multi-threaded BLAS only adds
# thread hand-offs (measured: 10 ms stalls in one triangular solve on a loaded 2-core machine,
# a 56-DOF step 1.8 ms instead of 1.0 ms) and makes floating-point reductions depend on the
# thread schedule, so that a run is not bit-reproducible. One thread, unless the environment
# says otherwise; this takes effect when wbc is imported before numpy (the `wbc` command,
# `./dev`, the tests), and `wbc.bench.limit_blas_threads` does it at run time.
for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

#: the public API (docs/api.md), imported on first use so that `import wbc` stays light
_API = {
    "load_controller": "wbc.api", "load_robot": "wbc.api",
    "Controller": "wbc.controller", "ControlOutput": "wbc.controller",
    "FALLBACKS": "wbc.controller", "RobotModel": "wbc.model",
    "make_formulation": "wbc.formulations", "SingularityDamping": "wbc.formulations",
    "WbcError": "wbc.errors",
}
__all__ = sorted(_API)


def __getattr__(name: str):
    if name in _API:
        import importlib

        return getattr(importlib.import_module(_API[name]), name)
    raise AttributeError(f"module 'wbc' has no attribute {name!r}")
