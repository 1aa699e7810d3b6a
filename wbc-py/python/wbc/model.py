"""Rigid-body models of fixed-base serial robots (bindings of ``wbc_kernel::chain`` and
``wbc_host::urdf``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import List, Tuple

import numpy as np

from . import _wbc

__all__ = ["Chain", "ModelState"]


@dataclass(frozen=True)
class ModelState:
    """One evaluation, root coordinates: ``M`` (n, n), ``bias`` (n) = gravity + Coriolis +
    centrifugal, ``tip_position`` (3), ``tip_rotation`` (3, 3; columns the tip's axes),
    ``jacobian`` (6, n; rows vx, vy, vz, wx, wy, wz), ``jdot_qd`` (6). The same numbers as
    ``wbc model``."""

    M: np.ndarray
    bias: np.ndarray
    tip_position: np.ndarray
    tip_rotation: np.ndarray
    jacobian: np.ndarray
    jdot_qd: np.ndarray


class Chain:
    """The serial chain of a URDF file from its root link to the link ``tip`` (1 to 12
    movable joints; fixed joints and the bodies off the chain merged in, as ``wbc model``
    does). Raises ``ValueError`` naming the file's problem."""

    def __init__(self, urdf: str, tip: str) -> None:
        self._native = _wbc.NativeChain(str(urdf), tip)

    @property
    def dof(self) -> int:
        """Number of movable joints."""
        return self._native.dof

    @property
    def joint_names(self) -> List[str]:
        """The movable joints, root to tip."""
        return self._native.joint_names

    @property
    def limits(self) -> List[Tuple[float, float, float, float]]:
        """``(lower, upper, velocity, effort)`` of each joint, as the file gives them."""
        return self._native.limits

    def evaluate(self, q, qd) -> ModelState:
        """M, bias, tip pose, Jacobian and ``Jdot qd`` at joint positions ``q`` and velocities
        ``qd`` (each of length :attr:`dof`)."""
        q = np.ascontiguousarray(q, dtype=np.float64)
        qd = np.ascontiguousarray(qd, dtype=np.float64)
        for name, v in (("q", q), ("qd", qd)):
            if v.ndim != 1:
                raise ValueError(f"{name}: expected a vector, got shape {v.shape}")
        return ModelState(**self._native.evaluate(q, qd))
