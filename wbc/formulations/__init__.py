"""The three formulations that consume a task stack: weighted QP, hierarchical QP, analytic OSC."""

from wbc.formulations.base import Formulation, Solution, StackTerms
from wbc.formulations.hierarchical import HierarchicalQP
from wbc.formulations.osc import AnalyticOSC
from wbc.formulations.weighted import WeightedQP
from wbc.qp import make_solver

FORMULATIONS = ("weighted", "hierarchical", "osc")


def make_formulation(name: str, solver: str = "proxsuite", metric: str = "dynamic",
                     osc_damping: float = 1e-4) -> Formulation:
    """The formulation called ``name`` with QP solver ``solver`` (ignored by ``osc``)."""
    if name == "weighted":
        return WeightedQP(make_solver(solver), metric)
    if name == "hierarchical":
        make_solver(solver)  # fail now on an unknown solver
        return HierarchicalQP(lambda: make_solver(solver), metric)
    if name == "osc":
        return AnalyticOSC(damping=osc_damping)
    raise ValueError(f"unknown formulation {name!r}; expected one of {', '.join(FORMULATIONS)}")


__all__ = ["FORMULATIONS", "AnalyticOSC", "Formulation", "HierarchicalQP", "Solution",
           "StackTerms", "WeightedQP", "make_formulation"]
