"""A QP sequence with warm start: a reusable `wbc.qp.Solver` keeps the working set (and, as
here, where H and A do not change, the factorisation) from one solve to the next, as a
controller's cycle-to-cycle QPs want; cold solves of the same problems for comparison.

    pip install ./wbc-py
    python examples/python/warm_sequence.py
"""

import numpy as np

import wbc


def problem(k: int):
    """A 6-variable least-squares QP whose target drifts with k, with box bounds and two rows."""
    rng = np.random.default_rng(0)
    J = rng.normal(size=(4, 6))
    H = J.T @ J + 1e-3 * np.eye(6)
    target = np.array([np.sin(0.05 * k), np.cos(0.05 * k), 0.5, -0.5]) * 3.0
    f = -J.T @ target
    A = np.array([[1, 1, 1, 1, 1, 1], [1, -1, 1, -1, 1, -1]], dtype=float)
    return dict(H=H, f=f, A=A, bl=[-1.0, -0.5], bu=[1.0, 0.5], lb=-np.ones(6), ub=np.ones(6))


def main() -> None:
    solver = wbc.qp.Solver()  # warm by default
    warm_it = cold_it = 0
    for k in range(200):
        p = problem(k)
        w = solver.solve(**p)
        c = wbc.qp.solve(**p)
        assert w.optimal and c.optimal
        assert np.abs(w.x - c.x).max() < 1e-9
        warm_it += w.iterations
        cold_it += c.iterations
    print(f"200 QPs: {warm_it} working-set changes warm, {cold_it} cold; same solutions")


if __name__ == "__main__":
    main()
