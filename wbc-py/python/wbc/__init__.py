"""wbc: whole-body control for redundant robots, from Python.

The Rust kernel of the wbc toolkit (an allocation-free dual active-set QP solver, rigid-body
chain models) behind NumPy arrays:

* :mod:`wbc.qp` -- ``solve(H, f, A, bl, bu, lb, ub)`` and a warm-starting :class:`wbc.qp.Solver`;
* :mod:`wbc.model` -- a serial chain loaded from a URDF file: ``M``, bias, tip pose, Jacobian,
  ``Jdot qd``;
* :mod:`wbc.formulation` -- task stacks and the five formulations (WQP, HQP-nullspace,
  HQP-original, GHC, RHP) with per-level reports;
* :mod:`wbc.sim` -- the paper's arm simulations (scenario A, Table 2; scenario B), with the
  ``wbc sim`` command's scenario and algorithm names.

Every error is a Python exception (``ValueError`` naming the offending argument); solves and
simulations release the GIL.
"""

from . import formulation, model, qp, sim

__all__ = ["qp", "model", "formulation", "sim"]
__version__ = "0.1.0"
