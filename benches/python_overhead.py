"""Per-call cost of one small QP from Python (run by benches/python_overhead.sh).

The QP: 4 variables, H = diag(2, 1, 1.5, 0.5) + 0.1, one equality row and one inequality row,
box bounds -0.8..0.8 (two bounds active at the optimum). Timed, interleaved in rounds so that
machine drift hits all alike, each the median over the rounds of the mean of a batch of calls:

* wbc.qp.solve(H, f, A, bl, bu, lb, ub): the whole Python call (argument conversion, checks,
  the cold solve with the GIL released, the result object);
* wbc in Rust: the same call's own clock inside Rust (fill + cold solve): what the solve costs
  without Python; the difference is the binding's overhead;
* daqp.solve(H, f, A, bupper, blower, sense): DAQP 0.x's Python call (bounds as the first rows);
* quadprog.solve_qp(G, a, C, b, meq): quadprog's (constraints as C' x >= b, equalities first).

All four must reach the same x (to 1e-8) or the script fails.
"""

import statistics
import time

import numpy as np

import daqp
import quadprog
import wbc

H = np.diag([2.0, 1.0, 1.5, 0.5]) + 0.1
f = -np.array([1.0, 3.0, 1.0, -0.5])
A = np.array([[1.0, 1.0, 1.0, 1.0], [1.0, -1.0, 0.0, 0.0]])
bl = np.array([0.5, -0.2])
bu = np.array([0.5, 0.2])
lb = np.full(4, -0.8)
ub = np.full(4, 0.8)

# DAQP: simple bounds are the first n entries of bupper/blower (A has only the general rows).
d_bu = np.concatenate([ub, bu])
d_bl = np.concatenate([lb, bl])
sense = np.array([0, 0, 0, 0, 5, 0], dtype=np.int32)  # row 0 of A: equality
# quadprog: C' x >= b, equalities first.
C = np.vstack([A[0], A[1], -A[1], np.eye(4), -np.eye(4)]).T
b = np.concatenate([[bl[0]], [bl[1]], [-bu[1]], lb, -ub])


def wbc_call():
    return wbc.qp.solve(H, f, A, bl, bu, lb, ub)


def daqp_call():
    return daqp.solve(H, f, A, d_bu, d_bl, sense)


def quadprog_call():
    return quadprog.solve_qp(H, -f, C, b, 1)


def batch(fn, k=2000):
    t0 = time.perf_counter()
    for _ in range(k):
        r = fn()
    return (time.perf_counter() - t0) / k * 1e6, r


def main():
    x_ref = wbc_call().x
    assert wbc_call().optimal
    assert np.abs(daqp_call()[0] - x_ref).max() < 1e-8, daqp_call()[0]
    assert np.abs(quadprog_call()[0] - x_ref).max() < 1e-8, quadprog_call()[0]
    rows = {"wbc.qp.solve (Python)": [], "wbc in Rust (fill + solve)": [], "daqp.solve": [],
            "quadprog.solve_qp": []}
    for _ in range(15):
        us, _ = batch(wbc_call)
        rows["wbc.qp.solve (Python)"].append(us)
        rows["wbc in Rust (fill + solve)"].append(
            statistics.median(wbc_call().solve_time_us for _ in range(2000)))
        rows["daqp.solve"].append(batch(daqp_call)[0])
        rows["quadprog.solve_qp"].append(batch(quadprog_call)[0])
    med = {k: statistics.median(v) for k, v in rows.items()}
    base = med["wbc in Rust (fill + solve)"]
    print("| call | median us per call | / wbc in Rust |")
    print("|---|---|---|")
    for k, v in med.items():
        print(f"| {k} | {v:.2f} | {v / base:.1f} |")
    print(f"binding overhead per call: {med['wbc.qp.solve (Python)'] - base:.2f} us")


if __name__ == "__main__":
    main()
