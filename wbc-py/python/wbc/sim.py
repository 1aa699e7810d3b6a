"""The paper's arm simulations (bindings of ``wbc_host::sim``): scenario ``"fixed"`` (A,
Table 2) and ``"transition"`` (B), with the algorithm names of ``wbc sim``."""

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
        return self.columns[name]


def run(scenario: str, algo: str, steps: Optional[int] = None) -> Run:
    """Runs ``algo`` (``"wqp1"``, ``"wqp2"``, ``"hqp-original"``, ``"hqp-nullspace"``,
    ``"ghc"``, ``"rhp"``, ``"no-priority"`` in ``"fixed"``; ``"wqp1"``, ``"ghc"``, ``"rhp1"``,
    ``"rhp2"`` in ``"transition"``) for ``steps`` cycles of 1 ms (default 10 000), in f64.
    Raises ``ValueError`` for an unknown name."""
    cols, summary = _wbc.sim_run(scenario, algo, steps)
    cols["status"] = np.array(cols["status"])
    return Run(columns=cols, summary=json.loads(summary))
