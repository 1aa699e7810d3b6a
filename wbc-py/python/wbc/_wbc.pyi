"""Type stubs of the native module (src/lib.rs); the documented API is wbc.qp, wbc.model, wbc.sim."""

from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np

class Result:
    status: str
    kernel_status: str
    message: str
    x: np.ndarray
    bound_multipliers: np.ndarray
    row_multipliers: np.ndarray
    iterations: int
    objective: float
    max_violation: float
    solve_time_us: float
    working_set: List[Tuple[int, bool]]
    @property
    def optimal(self) -> bool: ...

class NativeSolver:
    def __init__(self, settings: Optional[List[Tuple[str, float]]] = None) -> None: ...
    def solve(
        self,
        h: np.ndarray,
        f: np.ndarray,
        a: Optional[np.ndarray] = None,
        bl: Optional[np.ndarray] = None,
        bu: Optional[np.ndarray] = None,
        lb: Optional[np.ndarray] = None,
        ub: Optional[np.ndarray] = None,
        warm: Union[None, str, List[Tuple[int, bool]]] = None,
    ) -> Result: ...

class NativeChain:
    def __init__(self, path: str, tip: str) -> None: ...
    @property
    def dof(self) -> int: ...
    @property
    def joint_names(self) -> List[str]: ...
    @property
    def limits(self) -> List[Tuple[float, float, float, float]]: ...
    def evaluate(self, q: np.ndarray, qd: np.ndarray) -> Dict[str, np.ndarray]: ...

def sim_run(scenario: str, algo: str, steps: Optional[int] = None) -> Tuple[Dict[str, Any], str]: ...

def formulation_solve(
    nx: int,
    hard: List[Tuple[List[float], float, float]],
    lb: List[float],
    ub: List[float],
    rows: List[Tuple[int, bool, List[float], float, float, float]],
    levels: int,
    algo: str,
    psi: Optional[List[List[float]]] = None,
    np: Optional[int] = None,
) -> Dict[str, Any]: ...

def reach_run(urdf: str, tip: str, algo: str, steps: Optional[int] = None) -> Tuple[Dict[str, Any], str]: ...
