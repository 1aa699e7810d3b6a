"""The simulations of ``wbc sim`` (bindings of ``wbc_host::sim``): the paper's arm in
scenario ``"fixed"`` (A, Table 2) and ``"transition"`` (B), and ``"reach"`` for any URDF
robot, with the command's scenario and algorithm names."""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any, Dict, Optional

import numpy as np

from . import _wbc

__all__ = ["Run", "run"]


@dataclass(frozen=True)
class Run:
    """A run: ``columns`` maps ``t``, ``q``, ``qd``, ``qdd``, ``tau`` (cycles + 1, 4),
    ``tcp``, ``tcp_ref`` (cycles + 1, 3: x, y, theta), ``alpha``, ``limit_target``,
    ``iterations`` and ``status`` to arrays (one row per cycle plus the final state, as
    ``trajectory.csv``); ``summary`` is ``summary.json``'s content."""

    columns: Dict[str, Any]
    summary: Dict[str, Any]

    def __getitem__(self, name: str) -> Any:
        """The column ``name`` (``run["q"]`` is ``run.columns["q"]``)."""
        return self.columns[name]


def run(
    scenario: str,
    algo: str,
    steps: Optional[int] = None,
    robot: Optional[str] = None,
    tip: Optional[str] = None,
) -> Run:
    """Runs ``algo`` (``"wqp1"``, ``"wqp2"``, ``"hqp-original"``, ``"hqp-nullspace"``,
    ``"ghc"``, ``"rhp"``, ``"no-priority"`` in ``"fixed"``; ``"wqp1"``, ``"ghc"``, ``"rhp1"``,
    ``"rhp2"`` in ``"transition"``; ``"wqp"``, ``"hqp-nullspace"`` in ``"reach"``, which needs
    ``robot``, a URDF file, and its ``tip`` link) for ``steps`` cycles of 1 ms (default
    10 000), in f64. The reach's columns are ``t``, ``q``, ``qd``, ``tau`` (cycles + 1, dof),
    ``tip``, ``position_error``, ``orientation_error``, ``iterations``, ``status``. Raises
    ``ValueError`` for an unknown name or a missing robot."""
    if scenario == "reach":
        if robot is None or tip is None:
            raise ValueError("robot/tip: the reaching scenario needs a URDF file and its tip link")
        cols, summary = _wbc.reach_run(str(robot), tip, algo, steps)
        cols["status"] = np.array(cols["status"])
        return Run(columns=cols, summary=json.loads(summary))
    cols, summary = _wbc.sim_run(scenario, algo, steps)
    cols["status"] = np.array(cols["status"])
    return Run(columns=cols, summary=json.loads(summary))
