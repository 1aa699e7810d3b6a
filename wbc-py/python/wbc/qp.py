"""The kernel's QP solver (bindings of ``wbc_kernel::qp``).

Problems have the exchange format's form (``spec/qp-json.md``)::

    min 1/2 x'Hx + f'x   s.t.   bl <= A x <= bu,   lb <= x <= ub

with ``H`` symmetric positive semidefinite. Missing bounds are infinite; an equality is a row
with ``bl == bu``. The solver's capacity is that of the ``wbc qp solve`` command: 128
variables and 512 rows.
"""

from __future__ import annotations

import threading
from typing import Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _wbc

__all__ = ["Result", "Solver", "solve"]

ArrayLike = Union[np.ndarray, Sequence[float], Sequence[Sequence[float]]]
Warm = Union[None, str, Sequence[Tuple[int, bool]]]


#: The outcome of one solve (a native class, built in Rust: no Python-level construction
#: per call). Its fields: ``status``, ``kernel_status``, ``message``, ``x``,
#: ``bound_multipliers``, ``row_multipliers``, ``iterations``, ``objective``,
#: ``max_violation``, ``solve_time_us``, ``working_set``, and the property ``optimal``.
Result = _wbc.Result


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


def _settings(settings: Optional[Dict[str, float]], max_iter: Optional[int]):
    s = dict(settings or {})
    if max_iter is not None:
        s["max_iterations"] = max_iter
    return sorted((str(k), float(v)) for k, v in s.items()) or None


class Solver:
    """A reusable solver: keeps its workspace, and with ``warm=True`` (the default) every
    solve starts from the previous solve's working set (keeping the factorisation too when
    ``H`` and ``A`` are unchanged), as a controller's QP sequence wants.

    ``settings`` replaces some of the kernel's defaults by name (the fields of
    ``wbc_kernel::qp::Settings``: ``max_iterations``, ``primal_tol``, ``kkt_tol``,
    ``singular_tol``, ...); ``max_iter`` is short for ``max_iterations``. An unknown name or
    a value out of range raises ``ValueError`` naming it.
    """

    def __init__(
        self,
        warm: bool = True,
        max_iter: Optional[int] = None,
        settings: Optional[Dict[str, float]] = None,
    ) -> None:
        self.warm = warm
        self._native = _wbc.NativeSolver(_settings(settings, max_iter))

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
        return r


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
    settings: Optional[Dict[str, float]] = None,
) -> Result:
    """Solves ``min 1/2 x'Hx + f'x  s.t.  bl <= A x <= bu, lb <= x <= ub`` cold, or from the
    working set ``warm`` (a list of ``(index, upper)`` pairs, e.g. a previous
    :attr:`Result.working_set`); ``settings`` as for :class:`Solver`. Raises ``ValueError``
    naming the argument for a wrong shape, a NaN or non-finite matrix entry, ``bl > bu``,
    ``lb > ub`` or a bad setting."""
    # One cold solver per thread and settings, reused: the workspace is allocated once, not
    # per call, and a thread's solve (the GIL released) never shares it.
    key = _settings(settings, max_iter)
    key = None if key is None else tuple(key)
    solvers = _local.__dict__.setdefault("solvers", {})
    s = solvers.get(key)
    if s is None:
        s = solvers[key] = Solver(warm=False, max_iter=max_iter, settings=settings)
    return s.solve(H, f, A, bl, bu, lb, ub, warm="cold" if warm is None else list(warm))


_local = threading.local()
