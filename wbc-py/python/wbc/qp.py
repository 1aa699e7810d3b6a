"""The kernel's QP solver (bindings of ``wbc_kernel::qp``).

Problems have the exchange format's form (``spec/qp-json.md``)::

    min 1/2 x'Hx + f'x   s.t.   bl <= A x <= bu,   lb <= x <= ub

with ``H`` symmetric positive semidefinite. Missing bounds are infinite; an equality is a row
with ``bl == bu``. The solver's capacity is that of the ``wbc qp solve`` command: 128
variables and 512 rows.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field
from typing import List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _wbc

__all__ = ["Result", "Solver", "solve"]

ArrayLike = Union[np.ndarray, Sequence[float], Sequence[Sequence[float]]]
Warm = Union[None, str, Sequence[Tuple[int, bool]]]


@dataclass(frozen=True)
class Result:
    """The outcome of one solve.

    ``status`` is the ``wbc qp solve`` status name: ``"optimal"`` (checked against the KKT
    conditions on the problem's data), ``"infeasible"``, ``"unbounded"``, ``"iteration_limit"``,
    ``"inaccurate"``, ``"invalid_input"``, ...; ``message`` says more. ``x`` is the solution
    (for ``"optimal"``; the last iterate otherwise). At an optimum
    ``H x + f + A' row_multipliers + bound_multipliers = 0``, a multiplier positive at an
    active upper side and negative at an active lower side. ``working_set`` lists the active
    constraints as ``(index, upper)``: index ``0..n`` a bound on ``x[index]``, ``n..n+m`` the
    row ``index - n``; it is the warm start a later solve can take.
    """

    status: str
    message: str
    x: np.ndarray
    bound_multipliers: np.ndarray
    row_multipliers: np.ndarray
    iterations: int
    objective: float
    max_violation: float
    solve_time_us: float
    working_set: List[Tuple[int, bool]] = field(default_factory=list)

    @property
    def optimal(self) -> bool:
        """``True`` when the status is ``"optimal"``."""
        return self.status == "optimal"


def _vec(name: str, v: Optional[ArrayLike]) -> Optional[np.ndarray]:
    if v is None:
        return None
    a = np.ascontiguousarray(v, dtype=np.float64)
    if a.ndim != 1:
        raise ValueError(f"{name}: expected a vector, got an array of shape {a.shape}")
    return a


def _mat(name: str, m: Optional[ArrayLike]) -> Optional[np.ndarray]:
    if m is None:
        return None
    a = np.ascontiguousarray(m, dtype=np.float64)
    if a.ndim != 2:
        raise ValueError(f"{name}: expected a matrix, got an array of shape {a.shape}")
    return a


class Solver:
    """A reusable solver: keeps its workspace, and with ``warm=True`` (the default) every
    solve starts from the previous solve's working set (keeping the factorisation too when
    ``H`` and ``A`` are unchanged), as a controller's QP sequence wants.
    """

    def __init__(self, warm: bool = True, max_iter: Optional[int] = None) -> None:
        self.warm = warm
        self._native = _wbc.NativeSolver(max_iter)

    def solve(
        self,
        H: ArrayLike,
        f: ArrayLike,
        A: Optional[ArrayLike] = None,
        bl: Optional[ArrayLike] = None,
        bu: Optional[ArrayLike] = None,
        lb: Optional[ArrayLike] = None,
        ub: Optional[ArrayLike] = None,
        warm: Warm = None,
    ) -> Result:
        """Solves one QP; ``warm`` overrides the solver's default: ``None`` (the default) uses
        it, ``"cold"`` solves cold, ``"previous"`` starts from the last working set, and a
        list of ``(index, upper)`` pairs seeds the working set."""
        if warm is None:
            warm = "previous" if self.warm else "cold"
        native_warm: Warm = None if warm == "cold" else warm
        r = self._native.solve(
            _mat("H", H),
            _vec("f", f),
            _mat("A", A),
            _vec("bl", bl),
            _vec("bu", bu),
            _vec("lb", lb),
            _vec("ub", ub),
            native_warm,
        )
        return Result(**r)


def solve(
    H: ArrayLike,
    f: ArrayLike,
    A: Optional[ArrayLike] = None,
    bl: Optional[ArrayLike] = None,
    bu: Optional[ArrayLike] = None,
    lb: Optional[ArrayLike] = None,
    ub: Optional[ArrayLike] = None,
    warm: Optional[Sequence[Tuple[int, bool]]] = None,
    max_iter: Optional[int] = None,
) -> Result:
    """Solves ``min 1/2 x'Hx + f'x  s.t.  bl <= A x <= bu, lb <= x <= ub`` cold, or from the
    working set ``warm`` (a list of ``(index, upper)`` pairs, e.g. a previous
    :attr:`Result.working_set`). Raises ``ValueError`` naming the argument for a wrong shape,
    a NaN or non-finite matrix entry, ``bl > bu`` or ``lb > ub``."""
    # One cold solver per thread and iteration limit, reused: the workspace is allocated
    # once, not per call, and a thread's solve (the GIL released) never shares it.
    solvers = _local.__dict__.setdefault("solvers", {})
    s = solvers.get(max_iter)
    if s is None:
        s = solvers[max_iter] = Solver(warm=False, max_iter=max_iter)
    return s.solve(H, f, A, bl, bu, lb, ub, warm="cold" if warm is None else list(warm))


_local = threading.local()
