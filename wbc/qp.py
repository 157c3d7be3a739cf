"""QP back ends. Every formulation poses its problems in one form,

    minimise  ½ xᵀ H x + gᵀ x   subject to   A x = b,   l ≤ C x ≤ u,

and hands it to a `QPSolver`. The default, ``proxsuite``, calls ProxSuite's dense solver directly:
created once per problem shape, then updated and warm-started from the previous step's solution
while the shape is unchanged. ``daqp`` calls DAQP's own API too. Any other name is a solver of
`qpsolvers` (``osqp``, ``quadprog``, …), called through `qpsolvers.solve_problem`. Every
solve's status is checked; a failure is returned, never raised, so that the controller can fall
back. A solve that needed a second attempt says so in `QPResult.fallbacks` (``solver_retry``:
ProxSuite again, cold, with tightened infeasibility tests; ``solver_fallback``: handed to
DAQP), whether or not it then succeeded; the controller counts them (`wbc.controller`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: accuracy asked of every solver (absolute, on primal and dual residuals)
DEFAULT_TOLERANCE = 1e-7


@dataclass
class QPResult:
    x: np.ndarray | None
    ok: bool
    status: str
    iterations: int = 0
    #: the second attempts this solve made, in order (``solver_retry``, ``solver_fallback``)
    fallbacks: tuple[str, ...] = ()

    @classmethod
    def failure(cls, status: str, fallbacks: tuple[str, ...] = ()) -> QPResult:
        return cls(x=None, ok=False, status=status, fallbacks=fallbacks)


class QPSolver:
    """A QP solver bound to one problem stream (e.g. one level of a hierarchy)."""

    name = "abstract"

    def solve(self, H: np.ndarray, g: np.ndarray, A: np.ndarray, b: np.ndarray,
              C: np.ndarray, l: np.ndarray, u: np.ndarray) -> QPResult:
        """Solve the QP; the objective is first scaled so that max |H_ii| = 1.

        Scaling the objective leaves the minimiser unchanged and keeps the solvers' absolute
        tolerances (and ProxSuite's infeasibility detection) meaningful for costs of any unit.
        """
        scale = float(np.max(np.abs(np.diag(H)))) if H.size else 1.0
        if not np.isfinite(scale):
            return QPResult.failure("non-finite cost")
        if scale > 0.0:
            H, g = H / scale, g / scale
        return self._solve(H, g, A, b, C, l, u)

    def _solve(self, H, g, A, b, C, l, u) -> QPResult:
        raise NotImplementedError


class ProxSuiteSolver(QPSolver):
    """ProxSuite dense (proxqp.dense.QP): warm-started from the previous solution.

    Its iterations are bounded, outer (``max_iter``) and inner (``max_iter_inner``, per outer
    step): on nearly singular costs ProxSuite's inner loop can otherwise run for seconds. A solve
    that reports infeasibility is retried once cold with ProxSuite's infeasibility thresholds
    tightened (its defaults, 1e-4, misfire on feasible problems with nearly degenerate rows).
    A solve out of iterations, or a retry that fails, is handed, when
    ``exact_fallback`` and DAQP is installed, with DAQP: an active-set method, exact on these
    small problems, which settles slivers of feasible set and nearly singular costs and confirms
    a genuine infeasibility. So a failure returned here is one two methods agree on.
    """

    name = "proxsuite"

    def __init__(self, tolerance: float = DEFAULT_TOLERANCE, max_iter: int = 50,
                 max_iter_inner: int = 10, exact_fallback: bool = True) -> None:
        from proxsuite import proxqp

        self._proxqp = proxqp
        self._qp = None
        self._shape: tuple[int, int, int] | None = None
        self.tolerance, self.max_iter, self.max_iter_inner = tolerance, max_iter, max_iter_inner
        self._fallback: QPSolver | None = None
        if exact_fallback:
            try:
                self._fallback = DaqpSolver(tolerance)
            except ImportError:  # daqp not installed
                self._fallback = None

    @property
    def exact_fallback(self) -> QPSolver | None:
        """The solver a QP goes to when ProxSuite and its retry fail (DAQP), or None."""
        return self._fallback

    def _create(self, n: int, n_eq: int, n_in: int) -> None:
        proxqp = self._proxqp
        qp = proxqp.dense.QP(n, n_eq, n_in)
        qp.settings.eps_abs = self.tolerance
        qp.settings.eps_rel = 0.0
        qp.settings.max_iter = self.max_iter
        qp.settings.max_iter_in = self.max_iter_inner
        qp.settings.verbose = False
        self._qp, self._shape = qp, (n, n_eq, n_in)

    def _solve(self, H, g, A, b, C, l, u) -> QPResult:
        proxqp = self._proxqp
        shape = (H.shape[0], A.shape[0], C.shape[0])
        l = np.maximum(l, -1e20)  # ProxSuite wants finite bounds
        u = np.minimum(u, 1e20)
        if shape != self._shape:
            self._create(*shape)
            self._qp.settings.initial_guess = proxqp.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS
            self._qp.init(H, g, A, b, C, l, u)
        else:
            self._qp.settings.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
            self._qp.update(H, g, A, b, C, l, u)
        self._qp.solve()
        status = self._qp.results.info.status
        fallbacks: tuple[str, ...] = ()
        if status != proxqp.QPSolverOutput.PROXQP_SOLVED:
            self._shape = None  # start cold next time
            if status != proxqp.QPSolverOutput.PROXQP_MAX_ITER_REACHED:
                fallbacks = ("solver_retry",)
                # ProxSuite's infeasibility tests (thresholds 1e-4) misfire on feasible
                # problems with nearly degenerate rows; retry once, cold, with them tightened
                # (a solve out of iterations goes straight to the exact fallback instead)
                self._create(*shape)
                self._qp.settings.eps_primal_inf = 1e-12
                self._qp.settings.eps_dual_inf = 1e-12
                self._qp.init(H, g, A, b, C, l, u)
                self._qp.solve()
                status = self._qp.results.info.status
                self._shape = None  # the retry settings are not for every step
        if status != proxqp.QPSolverOutput.PROXQP_SOLVED:
            failure = str(status).split(".")[-1]
            if self._fallback is None:
                return QPResult.failure(failure, fallbacks)
            fallbacks += ("solver_fallback",)
            result = self._fallback._solve(H, g, A, b, C, l, u)
            if not result.ok:
                return QPResult.failure(f"{failure}; DAQP: {result.status}", fallbacks)
            result.fallbacks = fallbacks
            return result
        info = self._qp.results.info
        x = self._qp.results.x.copy()
        if not np.all(np.isfinite(x)):
            self._shape = None
            return QPResult.failure("non-finite solution", fallbacks)
        return QPResult(x=x, ok=True, status="solved", iterations=int(info.iter),
                        fallbacks=fallbacks)


class DaqpSolver(QPSolver):
    """DAQP (dual active-set, exact on small dense problems) through its own API.

    Two-sided rows l ≤ C x ≤ u go to DAQP as they are (no split into one-sided rows), the
    equalities as rows with sense 5, infinite sides as ±1e30 (DAQP's "no bound"). The
    previous solution seeds the active set (``primal_start``) while the problem's shape is
    unchanged. On the hot path this skips `qpsolvers`' problem checks and conversions.
    """

    name = "daqp"
    _NO_BOUND = 1e30
    _EQUALITY = 5

    def __init__(self, tolerance: float = DEFAULT_TOLERANCE, iter_limit: int = 1000) -> None:
        import daqp

        self._daqp = daqp
        self.tolerance, self.iter_limit = tolerance, iter_limit
        self._previous: np.ndarray | None = None

    def _solve(self, H, g, A, b, C, l, u) -> QPResult:
        n_eq = A.shape[0]
        rows = np.vstack([C, A]) if n_eq else C
        upper = np.concatenate([np.minimum(u, self._NO_BOUND), b])
        lower = np.concatenate([np.maximum(l, -self._NO_BOUND), b])
        sense = np.zeros(rows.shape[0], dtype=np.int32)
        sense[C.shape[0]:] = self._EQUALITY
        start = self._previous if (self._previous is not None
                                   and self._previous.shape[0] == H.shape[0]) else None
        try:
            x, _, exitflag, info = self._daqp.solve(
                np.ascontiguousarray(0.5 * (H + H.T)), np.ascontiguousarray(g),
                np.ascontiguousarray(rows), upper, lower, sense, primal_start=start,
                primal_tol=self.tolerance, dual_tol=self.tolerance, iter_limit=self.iter_limit)
        except Exception as exc:  # bad input raises from the extension
            self._previous = None
            return QPResult.failure(f"{type(exc).__name__}: {exc}")
        if exitflag <= 0 or not np.all(np.isfinite(x)):
            self._previous = None
            return QPResult.failure(_DAQP_EXIT.get(exitflag, f"exit flag {exitflag}"))
        self._previous = np.array(x, dtype=float)
        return QPResult(x=self._previous.copy(), ok=True, status="solved",
                        iterations=int(info.get("iterations", 0)))


#: DAQP's exit flags (https://darnstrom.github.io/daqp/parameters)
_DAQP_EXIT = {-1: "infeasible", -2: "cycling", -3: "unbounded", -4: "iteration limit",
              -5: "non-convex", -6: "overdetermined initial active set"}


class QpsolversSolver(QPSolver):
    """Any solver of the `qpsolvers` package, by its name there."""

    def __init__(self, name: str, tolerance: float = DEFAULT_TOLERANCE) -> None:
        import qpsolvers

        if name not in qpsolvers.available_solvers:
            raise ValueError(
                f"QP solver {name!r} is not installed; available: proxsuite, "
                f"{', '.join(sorted(qpsolvers.available_solvers))}"
            )
        self._qpsolvers = qpsolvers
        self.name = name
        self.tolerance = tolerance

    def _solve(self, H, g, A, b, C, l, u) -> QPResult:
        qpsolvers = self._qpsolvers
        # qpsolvers takes one-sided rows G x ≤ h: split l ≤ C x ≤ u, dropping infinite sides
        upper = np.isfinite(u)
        lower = np.isfinite(l)
        G = np.vstack([C[upper], -C[lower]])
        h = np.concatenate([u[upper], -l[lower]])
        problem = qpsolvers.Problem(
            0.5 * (H + H.T), g, G if G.size else None, h if h.size else None,
            A if A.size else None, b if b.size else None,
        )
        kwargs = _tolerance_options(self.name, self.tolerance)
        try:
            solution = qpsolvers.solve_problem(problem, solver=self.name, **kwargs)
        except Exception as exc:  # solvers raise their own types for infeasible or bad input
            return QPResult.failure(f"{type(exc).__name__}: {exc}")
        if not solution.found or solution.x is None or not np.all(np.isfinite(solution.x)):
            return QPResult.failure("not found (infeasible or failed)")
        return QPResult(x=np.asarray(solution.x, dtype=float), ok=True, status="solved")


def _tolerance_options(name: str, tol: float) -> dict[str, float]:
    """Solver options asking for ``tol`` (the other solvers keep their own defaults)."""
    if name == "osqp":
        return {"eps_abs": tol, "eps_rel": 0.0, "polish": True, "max_iter": 200000}
    return {}


def available_solvers() -> list[str]:
    import qpsolvers

    return ["proxsuite", *sorted(s for s in qpsolvers.available_solvers if s != "proxqp")]


def make_solver(name: str = "proxsuite") -> QPSolver:
    """The named solver: ``proxsuite`` (direct, warm-started) or any `qpsolvers` solver."""
    if name == "proxsuite":
        return ProxSuiteSolver()
    if name == "daqp":
        return DaqpSolver()
    return QpsolversSolver(name)
