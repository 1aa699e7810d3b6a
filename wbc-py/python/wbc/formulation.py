"""Task stacks and the five formulations of Li et al. (bindings of ``wbc_kernel::tasks``,
``wbc_kernel::wqp``/``hqp`` and ``wbc_host::formulation``).

A stack holds hard rows ``lo <= C x <= hi`` (equalities when ``lo == hi``) and bounds that
hold on every level, and priority levels of tasks: equality tasks ``min w ||A x - b||^2`` and
soft inequalities ``lo <= C x + v <= hi, min w ||v||^2``. :func:`solve` turns it into QPs by

* ``"wqp"`` -- one weighted QP (eq. 8; the rows' weights are the priorities);
* ``"hqp-nullspace"`` -- strict priority in the nullspace of the levels above (eqs. 13-17);
* ``"hqp-original"`` -- strict priority, each level's optimum as constraints (eq. 10);
* ``"ghc"`` -- generalized hierarchical control (eqs. 18-20) with a priority matrix ``psi``
  (levels x levels; default the strict hierarchy);
* ``"rhp"`` -- recursive hierarchical projection (eqs. 21-28) with ``psi`` (solve levels x
  tasks; default strict).

Every QP is regularised by ``eps ||x||^2`` with ``eps = 1e-6`` (``WbcSettings``). Capacities:
16 variables, 16 hard rows, 64 task rows, 8 levels.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import List, Optional, Sequence

import numpy as np

from . import _wbc

__all__ = ["TaskStack", "LevelReport", "Solution", "solve", "ALGORITHMS"]

ALGORITHMS = ("wqp", "hqp-nullspace", "hqp-original", "ghc", "rhp")


def _rows(name: str, m, nx: int) -> np.ndarray:
    a = np.atleast_2d(np.asarray(m, dtype=np.float64))
    if a.ndim != 2 or a.shape[1] != nx:
        raise ValueError(f"{name}: expected a matrix of {nx} columns, got shape {a.shape}")
    return a


def _side(name: str, v, k: int) -> np.ndarray:
    a = np.atleast_1d(np.asarray(v, dtype=np.float64))
    if a.shape != (k,):
        raise ValueError(f"{name}: expected {k} entries, got shape {a.shape}")
    return a


class TaskStack:
    """A stack over ``nx`` variables; levels are added in priority order (level 0 first)."""

    def __init__(self, nx: int) -> None:
        if not 1 <= nx <= 16:
            raise ValueError(f"nx: 1 to 16 variables, got {nx}")
        self.nx = nx
        self._hard: list = []
        self._lb = np.full(nx, -np.inf)
        self._ub = np.full(nx, np.inf)
        self._rows: list = []
        self._levels = 0

    @property
    def levels(self) -> int:
        """Number of levels so far."""
        return self._levels

    def add_hard(self, C, lo, hi=None) -> "TaskStack":
        """Hard rows ``lo <= C x <= hi`` on every level (``hi`` omitted: equalities ``C x =
        lo``)."""
        C = _rows("C", C, self.nx)
        lo = _side("lo", lo, C.shape[0])
        hi = lo if hi is None else _side("hi", hi, C.shape[0])
        for r, l, h in zip(C, lo, hi):
            self._hard.append((list(r), float(l), float(h)))
        return self

    def set_bounds(self, lb, ub) -> "TaskStack":
        """Hard bounds ``lb <= x <= ub`` (infinite entries for free sides)."""
        self._lb = _side("lb", lb, self.nx)
        self._ub = _side("ub", ub, self.nx)
        return self

    def begin_level(self) -> "TaskStack":
        """Starts the next (lower-priority) level."""
        self._levels += 1
        return self

    def _level(self, what: str) -> int:
        if self._levels == 0:
            raise ValueError(f"{what}: call begin_level() first")
        return self._levels - 1

    def add_task(self, A, b, weight: float = 1.0) -> "TaskStack":
        """The equality task ``min weight ||A x - b||^2`` on the current level."""
        k = self._level("add_task")
        A = _rows("A", A, self.nx)
        b = _side("b", b, A.shape[0])
        for r, v in zip(A, b):
            self._rows.append((k, False, list(r), float(v), float(v), float(weight)))
        return self

    def add_soft_inequality(self, C, lo, hi, weight: float = 1.0) -> "TaskStack":
        """The soft inequality ``lo <= C x + v <= hi, min weight ||v||^2`` on the current
        level."""
        k = self._level("add_soft_inequality")
        C = _rows("C", C, self.nx)
        lo = _side("lo", lo, C.shape[0])
        hi = _side("hi", hi, C.shape[0])
        for r, l, h in zip(C, lo, hi):
            self._rows.append((k, True, list(r), float(l), float(h), float(weight)))
        return self


@dataclass(frozen=True)
class LevelReport:
    """One level's outcome: its QP's status, the rank its rows added, the freedom left below
    it (``nullspace_dim``), the residual of its tasks at the solution, the norm of its soft
    rows' slacks, the QP's iterations, whether it fell back (kept the level above's
    solution), the constraints in its QP's final working set (``active``) and whether it was
    solved directly, its QP's optimum found in closed form, the unconstrained minimiser or
    that point with up to four violated constraints held at their sides (``direct``: no QP
    built; the kernel's ``WbcSettings::direct_solves``). HQP-original reports status,
    iterations and fallback only."""

    status: str
    rank: int
    nullspace_dim: int
    residual: float
    slack_norm: float
    iterations: int
    fallback: bool
    active: int
    direct: bool


@dataclass(frozen=True)
class Solution:
    """``status`` (``"optimal"`` when every level QP was), ``x`` and the per-level reports."""

    status: str
    message: str
    x: np.ndarray
    levels: List[LevelReport]

    @property
    def optimal(self) -> bool:
        """``True`` when the status is ``"optimal"``."""
        return self.status == "optimal"


def solve(
    stack: TaskStack,
    algo: str,
    psi: Optional[Sequence[Sequence[float]]] = None,
    np_free: Optional[int] = None,
) -> Solution:
    """Solves ``stack`` with ``algo`` (one of :data:`ALGORITHMS`). ``psi``: GHC's priority
    matrix (levels x levels, ``psi[i][j]`` the priority of task ``j`` over task ``i``) or
    RHP's (solve levels x tasks); ``None`` is the strict hierarchy. ``np_free``: GHC's number
    of free variables once the hard equalities are solved for the trailing ones (default
    ``nx`` minus the hard equalities). Raises ``ValueError`` naming the offending row or
    argument."""
    if stack.levels == 0:
        raise ValueError("stack: no level")
    p = None if psi is None else [list(map(float, r)) for r in psi]
    r = _wbc.formulation_solve(
        stack.nx, stack._hard, list(stack._lb), list(stack._ub), stack._rows, stack.levels,
        algo, p, np_free,
    )
    return Solution(
        status=r["status"],
        message=r["message"],
        x=r["x"],
        levels=[LevelReport(**d) for d in r["levels"]],
    )
