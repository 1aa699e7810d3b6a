"""Issue 11: the QP loader and solver-input conversions shared by the Python bench scripts.

benches/hard_classes.py and benches/compare_solvers.py read the exchange format
(docs/qp-json.md) with `load_problem` and convert it with the functions below. Only numpy
and scipy are imported here (no solver), so a script can import this module even when some
solver has no wheel for the machine. Each conversion builds exactly the arrays one solver's
call takes, so that a timing can start after it (the conversion is not timed).
"""

import json
import math

import numpy as np
import scipy.sparse as sp

INF = math.inf
# DAQP's representation of an infinite bound (DAQP_INF in its constants.h).
DAQP_INF = 1e30


def load_problem(line):
    """A problem of the exchange format (one JSON text) as numpy arrays (null bounds become
    +-inf)."""
    d = json.loads(line)
    n = d["n"]
    H = np.array(d["H"], dtype=float).reshape(n, n)
    f = np.array(d["f"], dtype=float)
    A = np.array(d.get("A", []), dtype=float).reshape(-1, n)
    m = A.shape[0]

    def side(key, length, default):
        v = d.get(key)
        if v is None:
            return np.full(length, default)
        return np.array([default if x is None else x for x in v], dtype=float)

    return {
        "name": d.get("name"),
        "n": n,
        "m": m,
        "H": H,
        "f": f,
        "A": A,
        "bl": side("bl", m, -INF),
        "bu": side("bu", m, INF),
        "lb": side("lb", n, -INF),
        "ub": side("ub", n, INF),
    }


def load_jsonl(path):
    """Every problem of a .jsonl file (blank lines skipped), in order."""
    with open(path) as fh:
        return [load_problem(line) for line in fh if line.strip()]


def daqp_arrays(p, eq_sense=5):
    """DAQP's (H, f, A, bupper, blower, sense): simple bounds first (bupper/blower longer than
    A's rows), then the rows; infinite sides as +-1e30 (DAQP_INF). Equalities (bl == bu,
    lb == ub) get `eq_sense`, by default 5 (active + immutable), DAQP's documented equality."""
    n = p["n"]
    bu = np.concatenate([p["ub"], p["bu"]])
    bl = np.concatenate([p["lb"], p["bl"]])
    sense = np.where(bl == bu, eq_sense, 0).astype(np.int32)
    bu = np.where(np.isinf(bu), DAQP_INF, bu)
    bl = np.where(np.isinf(bl), -DAQP_INF, bl)
    A = np.ascontiguousarray(p["A"]) if p["m"] > 0 else np.zeros((0, n))
    return np.ascontiguousarray(p["H"]), p["f"].copy(), A, bu, bl, sense


def _rows_and_bounds(p):
    """Every constraint as (a, lo, hi): the rows of A, then the variables' bounds as unit
    rows."""
    n = p["n"]
    rows = [(p["A"][i], p["bl"][i], p["bu"][i]) for i in range(p["m"])]
    rows += [(np.eye(n)[j], p["lb"][j], p["ub"][j]) for j in range(n)]
    return rows


def quadprog_arrays(p):
    """quadprog's (G, a, C, b, meq) for `solve_qp` (min 1/2 x'Gx - a'x s.t. C'x >= b, the
    first meq columns equalities): every finite side as a column, equalities first."""
    n = p["n"]
    eq_c, eq_b, in_c, in_b = [], [], [], []
    for a, lo, hi in _rows_and_bounds(p):
        if lo == hi:
            eq_c.append(a)
            eq_b.append(lo)
            continue
        if math.isfinite(lo):
            in_c.append(a)
            in_b.append(lo)
        if math.isfinite(hi):
            in_c.append(-a)
            in_b.append(-hi)
    C = np.array(eq_c + in_c, dtype=float).reshape(-1, n).T
    b = np.array(eq_b + in_b, dtype=float)
    return np.ascontiguousarray(p["H"]), -p["f"], np.ascontiguousarray(C), b, len(eq_b)


def conic_arrays(p):
    """Clarabel's conic form (P, q, G, h, n_eq, n_ineq): min 1/2 x'Px + q'x s.t. G x + s = h,
    s in the zero cone (the first n_eq rows: equalities) and the nonnegative cone (the rest:
    each finite side of a row or bound as a'x <= hi or -a'x <= -lo). P is the upper triangle
    of the symmetrised H, P and G are CSC."""
    n = p["n"]
    eq, ineq = [], []
    for a, lo, hi in _rows_and_bounds(p):
        if lo == hi:
            eq.append((a, hi))
            continue
        if math.isfinite(hi):
            ineq.append((a, hi))
        if math.isfinite(lo):
            ineq.append((-a, -lo))
    G = np.array([r[0] for r in eq + ineq], dtype=float).reshape(-1, n)
    h = np.array([r[1] for r in eq + ineq], dtype=float)
    P = sp.csc_matrix(np.triu(0.5 * (p["H"] + p["H"].T)))
    return P, p["f"], sp.csc_matrix(G), h, len(eq), len(ineq)
