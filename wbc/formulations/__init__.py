"""The three formulations that consume a task stack: weighted QP, hierarchical QP, analytic OSC."""

from wbc.formulations.base import (
    SINGULARITY_THRESHOLD,
    Formulation,
    SingularityDamping,
    Solution,
    StackTerms,
)
from wbc.formulations.hierarchical import HierarchicalQP
from wbc.formulations.osc import AnalyticOSC
from wbc.formulations.weighted import WeightedQP
from wbc.qp import make_solver

FORMULATIONS = ("weighted", "hierarchical", "osc")
#: the formulation of a scenario or `wbc.load_controller` that names none
DEFAULT_FORMULATION = "hierarchical"


def make_formulation(name: str, solver: str = "proxsuite", metric: str = "dynamic",
                     osc_damping: float = 1e-4,
                     singularity: SingularityDamping | None = None) -> Formulation:
    """The formulation called ``name`` with QP solver ``solver`` (ignored by ``osc``).

    ``singularity``: the damping near singular configurations, in every formulation
    (default `SingularityDamping()`; ``SingularityDamping(0.0)`` switches it off).
    """
    if name == "weighted":
        return WeightedQP(make_solver(solver), metric, singularity)
    if name == "hierarchical":
        make_solver(solver)  # fail now on an unknown solver
        return HierarchicalQP(lambda: make_solver(solver), metric, singularity)
    if name == "osc":
        return AnalyticOSC(damping=osc_damping, singularity=singularity)
    raise ValueError(f"unknown formulation {name!r}; expected one of {', '.join(FORMULATIONS)}")


__all__ = ["DEFAULT_FORMULATION", "FORMULATIONS", "SINGULARITY_THRESHOLD", "AnalyticOSC",
           "Formulation", "HierarchicalQP", "SingularityDamping", "Solution", "StackTerms",
           "WeightedQP", "make_formulation"]
