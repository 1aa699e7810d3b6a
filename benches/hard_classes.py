"""Judges DAQP, quadprog, Clarabel (Python) and the wbc kernel on the hard QP classes of issue 10.

Usage: hard_classes.py DIR

DIR holds, per class, what `cargo run --release --example hard_classes -- --write DIR` writes:
CLASS.jsonl (the problems, exchange format), CLASS.known.jsonl (the known answer and the
tolerances of each line), and what benches/hard_classes.sh adds: CLASS.kernel.jsonl and
CLASS.kernel-warm.jsonl, the output of `wbc qp solve CLASS.jsonl --solver kernel [--warm]`.

Every answer is judged exactly as wbc_host::hard_check::judge does (same measures, the f64
tolerances read from the known file), and one markdown table is printed: per class and
solver, correct / total, the kinds of wrong answers, median and worst iterations.
"""

import json
import math
import os
import sys

import clarabel
import daqp
import numpy as np
import quadprog

from qp_problems import conic_arrays, daqp_arrays, load_problem, quadprog_arrays

INF = math.inf


# --- The verdict (wbc_host::hard_check) ---------------------------------------------------


def relative_violation(p, x):
    """Largest violation, each relative to its constraint's scale (hard_check docs)."""
    if x is None or len(x) != p["n"] or any(math.isnan(v) for v in x):
        return INF
    x = np.asarray(x, dtype=float)

    def one(v, lo, hi, scale):
        w = 0.0
        if math.isfinite(lo) and v < lo:
            w = max(w, (lo - v) / (scale + abs(lo)))
        if math.isfinite(hi) and v > hi:
            w = max(w, (v - hi) / (scale + abs(hi)))
        return w

    worst = 0.0
    for j in range(p["n"]):
        worst = max(worst, one(x[j], p["lb"][j], p["ub"][j], 1.0 + abs(x[j])))
    for i in range(p["m"]):
        a = p["A"][i]
        v = float(a @ x)
        terms = float(np.abs(a * x).sum())
        worst = max(worst, one(v, p["bl"][i], p["bu"][i], float(np.linalg.norm(a)) + terms))
    return worst


def objective(p, x):
    x = np.asarray(x, dtype=float)
    return float(0.5 * x @ p["H"] @ x + p["f"] @ x)


def objective_scale(p, x):
    x = np.asarray(x, dtype=float)
    s = float(np.abs(p["f"] * x).sum() + 0.5 * np.abs(np.outer(x, x) * p["H"]).sum())
    return max(s, sys.float_info.min)


def x_error(x, xs, unit):
    x, xs, unit = (np.asarray(v, dtype=float) for v in (x, xs, unit))
    if np.isnan(x).any():
        return INF
    return float(np.abs(unit * (x - xs)).max() / (1.0 + np.abs(unit * xs).max()))


def judge(p, known, outcome, x):
    """One of: correct, wrong_optimal, false_infeasible, false_unbounded, iteration_limit,
    other; and why."""
    expected = known["expected"]
    tol = known["tol_f64"]
    if outcome == "optimal":
        if expected != "optimal":
            return "wrong_optimal", f"optimal on an {expected} problem"
        if x is None or len(x) != p["n"]:
            return "wrong_optimal", "optimal without a point"
        v = relative_violation(p, x)
        if not v <= tol["violation"]:
            return "wrong_optimal", f"violation {v:.1e}"
        q, qs = objective(p, x), known["objective"]
        e = abs(q - qs) / objective_scale(p, known["point"])
        if not e <= tol["objective"]:
            return "wrong_optimal", f"objective {q:.6e} vs {qs:.6e} ({e:.1e} of sigma)"
        if known["x"] is not None:
            e = x_error(x, known["x"], known["unit"])
            if not e <= tol["x"]:
                return "wrong_optimal", f"x error {e:.1e} > {tol['x']:.1e}"
        return "correct", ""
    if outcome in ("infeasible", "unbounded"):
        if outcome == expected:
            return "correct", ""
        return f"false_{outcome}", f"{outcome} on an {expected} problem"
    if outcome == "iteration_limit":
        return "iteration_limit", ""
    return "other", outcome


# --- The solvers ----------------------------------------------------------------------------


def solve_daqp(p, primal_tol=None, eq_sense=5):
    """DAQP: simple bounds first (bupper/blower longer than A's rows), then the rows;
    infinite sides as +-1e30 (DAQP_INF). Equalities (bl == bu, lb == ub) get `eq_sense`, by
    default 5 (active + immutable), DAQP's documented equality. (Passing them with sense 0,
    as two-sided rows with equal sides, gave the same answer on every problem here, so the
    table does not list it.) `primal_tol` None keeps DAQP's default (1e-6, absolute); 1e-9
    is the kernel's."""
    H, f, A, bu, bl, sense = daqp_arrays(p, eq_sense)
    settings = {} if primal_tol is None else {"primal_tol": primal_tol}
    x, _fval, flag, info = daqp.solve(H, f, A, bu, bl, sense, **settings)
    # DAQP's exit flags (include/constants.h): 2 soft optimal, 1 optimal, -1 infeasible,
    # -2 cycle, -3 unbounded, -4 iteration limit, -5 non-convex, -6 overdetermined initial
    # working set (its equalities are linearly dependent), -7 time limit, -8 unsupported.
    outcome = {1: "optimal", 2: "optimal", -1: "infeasible", -3: "unbounded", -4: "iteration_limit"}
    o = outcome.get(flag, f"exitflag {flag}")
    return o, (list(x) if o == "optimal" else None), int(info["iterations"])


def solve_quadprog(p):
    """quadprog (Goldfarb-Idnani, dense): needs H positive definite; every finite side as
    a 'C'x >= b' column, equalities first (meq). Its 'inconsistent' error is infeasible; its
    'not positive definite' error, and any other, is 'other'."""
    G, a, C, b, meq = quadprog_arrays(p)
    try:
        x, _f, _xu, it, _lag, _iact = quadprog.solve_qp(G, a, C, b, meq)
    except ValueError as e:
        msg = str(e)
        if "inconsistent" in msg:
            return "infeasible", None, 0
        return "error: " + msg, None, 0
    return "optimal", list(x), int(it[0])


def clarabel_settings(tol):
    s = clarabel.DefaultSettings()
    s.verbose = False
    s.max_iter = 500
    if tol is not None:
        # wbc_host::clarabel_qp::settings: gap and feasibility tol, ktratio 1e-10, reduced 1e-7.
        s.tol_gap_abs = tol
        s.tol_gap_rel = tol
        s.tol_feas = tol
        s.tol_ktratio = 1e-10
        s.reduced_tol_gap_abs = 1e-7
        s.reduced_tol_gap_rel = 1e-7
        s.reduced_tol_feas = 1e-7
    return s


def solve_clarabel(p):
    """Clarabel's Python API with the conic form and the tolerance retries of
    wbc_host::clarabel_qp (1e-12, then 1e-10, then Clarabel's defaults when it stalls)."""
    P, q, Gs, h, n_eq, n_ineq = conic_arrays(p)
    cones = []
    if n_eq:
        cones.append(clarabel.ZeroConeT(n_eq))
    if n_ineq:
        cones.append(clarabel.NonnegativeConeT(n_ineq))
    iterations = 0
    result = None
    for tol in (1e-12, 1e-10, None):
        solver = clarabel.DefaultSolver(P, q, Gs, h, cones, clarabel_settings(tol))
        sol = solver.solve()
        iterations += sol.iterations
        status = str(sol.status).split(".")[-1]
        result = (status, list(sol.x))
        if status not in ("InsufficientProgress", "AlmostSolved"):
            break
    status, x = result
    if status in ("Solved", "AlmostSolved"):
        return "optimal", x, iterations
    if status in ("PrimalInfeasible", "AlmostPrimalInfeasible"):
        return "infeasible", None, iterations
    if status in ("DualInfeasible", "AlmostDualInfeasible"):
        return "unbounded", None, iterations
    if status in ("MaxIterations", "MaxTime"):
        return "iteration_limit", None, iterations
    return status, None, iterations


def wbc_answers(path):
    """The kernel's answers from `wbc qp solve --solver kernel` output, by problem name:
    (outcome, x, iterations). The tool prints a kernel 'Unbounded' as status 'infeasible'
    with message 'unbounded (dual infeasible)'."""
    out = {}
    with open(path) as fh:
        for line in fh:
            r = json.loads(line)
            status = r["status"]
            if status == "infeasible" and "unbounded" in r.get("message", ""):
                status = "unbounded"
            elif status not in ("optimal", "infeasible", "iteration_limit"):
                status = f"{status}: {r.get('message', '')}"
            out[r["name"]] = (status, r.get("x"), int(r.get("iterations", 0)))
    return out


# --- The table ------------------------------------------------------------------------------

ORDER = [
    "near_dependent",
    "inconsistent",
    "objective_scaling",
    "scaling",
    "lp",
    "ill_conditioned",
    "semidefinite",
]
KINDS = ["wrong_optimal", "false_infeasible", "false_unbounded", "iteration_limit", "other"]


def median_low(v):
    v = sorted(v)
    return v[(len(v) - 1) // 2] if v else 0


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    d = sys.argv[1]
    names = [f[: -len(".known.jsonl")] for f in os.listdir(d) if f.endswith(".known.jsonl")]
    # The order (HardClass::ALL), any other file after.
    classes = sorted(names, key=lambda c: ORDER.index(c) if c in ORDER else len(ORDER))
    print(
        '| class | solver | correct / total | wrong "optimal" | false infeasible '
        "| false unbounded | iteration limit | other | median it. | worst it. |"
    )
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    failures = []
    for c in classes:
        with open(os.path.join(d, c + ".jsonl")) as fh:
            problems = [load_problem(line) for line in fh if line.strip()]
        with open(os.path.join(d, c + ".known.jsonl")) as fh:
            known = [json.loads(line) for line in fh if line.strip()]
        assert len(problems) == len(known), c
        solvers = {}
        for label, fname in (("wbc kernel", "kernel"), ("wbc kernel --warm", "kernel-warm")):
            path = os.path.join(d, f"{c}.{fname}.jsonl")
            if os.path.exists(path):
                ans = wbc_answers(path)
                solvers[label] = lambda p, ans=ans: ans.get(p["name"], ("missing", None, 0))
        solvers["daqp (defaults)"] = solve_daqp
        solvers["daqp (primal_tol 1e-9)"] = lambda p: solve_daqp(p, primal_tol=1e-9)
        solvers["quadprog"] = solve_quadprog
        solvers["clarabel (python)"] = solve_clarabel
        for label, solve in solvers.items():
            counts = dict.fromkeys(["correct"] + KINDS, 0)
            its = []
            for p, k in zip(problems, known):
                assert p["name"] == k["name"], (p["name"], k["name"])
                try:
                    outcome, x, it = solve(p)
                except Exception as e:  # a solver crash is an answer too: "other"
                    outcome, x, it = f"exception: {e}", None, 0
                verdict, why = judge(p, k, outcome, x)
                counts[verdict] += 1
                its.append(it)
                if verdict != "correct":
                    failures.append(f"{label}: {p['name']}: {verdict}: {why}")
            print(
                f"| {c} | {label} | {counts['correct']} / {len(problems)} | "
                + " | ".join(str(counts[k]) for k in KINDS)
                + f" | {median_low(its)} | {max(its) if its else 0} |"
            )
    with open(os.path.join(d, "failures.txt"), "w") as fh:
        fh.write("\n".join(failures) + "\n")


if __name__ == "__main__":
    main()
