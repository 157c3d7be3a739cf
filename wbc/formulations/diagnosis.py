"""Which hard constraints conflict when a QP is infeasible.

The hard terms (level 0) are grouped by the task that produced them. The elastic problem

    minimise   Σ_g ‖s_g‖² + ε ‖x‖²
    subject to A_g x + s_g = b_g              (equality groups)
               l_g ≤ C_g x + s_g ≤ u_g        (inequality groups)

is always feasible; its slacks s_g are the smallest (least-squares) change of each group's
bounds that makes the set feasible. The groups with a non-zero slack are the ones in conflict,
and ‖s_g‖ says by how much (in the units of their rows: m/s², rad/s², N·m, N).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wbc.qp import ProxSuiteSolver
from wbc.tasks.base import LinearTerm

#: a group whose slack norm is below this counts as satisfied
SLACK_TOLERANCE = 1e-6


@dataclass(frozen=True)
class Conflict:
    group: str
    rows: int
    violation: float

    def __str__(self) -> str:
        return f"{self.group} ({self.rows} rows, needs {self.violation:.3g})"


def diagnose(groups: list[tuple[str, LinearTerm]], n: int) -> list[Conflict]:
    """The groups of ``groups`` that must be relaxed for a feasible point, largest first."""
    sizes = [t.rows for _, t in groups]
    m = sum(sizes)
    if m == 0:
        return []
    nz = n + m
    H = np.zeros((nz, nz))
    H[:n, :n] = 1e-8 * np.eye(n)
    H[n:, n:] = np.eye(m)
    rows_eq, rows_in = [], []
    offset = n
    for _, term in groups:
        block = np.zeros((term.rows, nz))
        block[:, :n] = term.A
        block[:, offset:offset + term.rows] = np.eye(term.rows)
        (rows_eq if term.equality else rows_in).append((block, term))
        offset += term.rows
    A = np.vstack([b for b, _ in rows_eq]) if rows_eq else np.zeros((0, nz))
    b = np.concatenate([t.b for _, t in rows_eq]) if rows_eq else np.zeros(0)
    C = np.vstack([blk for blk, _ in rows_in]) if rows_in else np.zeros((0, nz))
    l = np.concatenate([t.lower for _, t in rows_in]) if rows_in else np.zeros(0)
    u = np.concatenate([t.upper for _, t in rows_in]) if rows_in else np.zeros(0)
    result = ProxSuiteSolver(tolerance=1e-7, max_iter=2000).solve(H, np.zeros(nz), A, b, C,
                                                                   l, u)
    if not result.ok:
        return [Conflict("(diagnosis failed: " + result.status + ")", m, float("nan"))]
    slack = result.x[n:]
    conflicts, offset = [], 0
    for (name, _), size in zip(groups, sizes, strict=True):
        norm = float(np.linalg.norm(slack[offset:offset + size]))
        if norm > SLACK_TOLERANCE:
            conflicts.append(Conflict(name, size, norm))
        offset += size
    return sorted(conflicts, key=lambda c: -c.violation)


def describe(conflicts: list[Conflict]) -> str:
    if not conflicts:
        return "no conflicting hard constraint found"
    return "conflicting hard constraints: " + ", ".join(str(c) for c in conflicts)
