"""Issue 11: the wbc kernel against DAQP, quadprog, Clarabel, OSQP, ProxQP and PIQP, side by side.

Usage: compare_solvers.py --wbc BIN [--dir DIR] [--quick] [--rounds R] [--count K]
                          [--sequences S] [--steps T] [--seed SEED]
       compare_solvers.py --wbc BIN --arm [--arm-steps C] [--dir DIR] [--quick] [--rounds R]

Run by benches/compare_solvers.sh (which makes the venv and builds BIN, the release `wbc`).

# Problems
The families of wbc_host::bench_families, written by `wbc qp gen` into DIR (default
target/compare): `n8` and `n40` cold pools of K problems (default 64, the bench's pools), and
S drifting sequences of T steps per size (default 8 x 32, seeds FAMILY's default + 0..S-1, the
bench's drift pools), one file per sequence, for the warm starts. Every solver solves the same
files.

# --arm: the arm's control step (issue 11)
Instead of the families: scenario A's WQP-1 controller, `wbc sim --scenario fixed --algo wqp1
--steps C` (default 2000 cycles, the first 2 s; --quick 100), its QP of every cycle exported
twice: in the paper's form (`--export-form paper`: eq. 8 over [qdd; tau], 8 variables, the
dynamics as 4 equality rows; the problem DAQP is given) and as the kernel solves it (the
reduced QP over the dynamics' nullspace, 4 variables). Each file is one sequence (mode
"drift": cold solves, and warm ones from the previous cycle). H and A change every cycle
(they depend on q), so the warm starts that keep H or A (DAQP `update(f, bounds)`, OSQP
`update(q, l, u)`, ProxQP `update(g, ..)`) do not apply: DAQP warm updates all of its data.
Next to them, the kernel's whole WQP formulation per cycle, from a run of the same cycles
without export (an export's work is inside the sim's per-cycle clock): trajectory.csv's
build_us + solve_us (the arm model, the task stack, the nullspace reduction and the QP, in
f64, by the sim's own clock; one run, not interleaved with the others). And HQP-nullspace
(4 levels) next to DAQP's hierarchical mode on the same cycles' task hierarchies
(`wbc sim --export-hierarchy`), the kernel's times again from a run without export.

# What is timed (setup + solve of one problem, conversion of the JSON to numpy excluded)
* kernel: `wbc qp solve FILE` (cold) or `wbc qp solve FILE --warm` (each problem from the
  working set of the line before), its `solve_time_us`: the Rust process's own clock
  (std::time::Instant) around copying the problem into the kernel's container plus the solve
  (validation, factorisation, iterations, KKT check). Parsing and process start excluded.
* Python solvers: time.perf_counter around the call(s) that set the problem up and solve it,
  the inputs already converted to the arrays that solver takes (qp_problems.py) before the
  clock starts; this includes the Python binding's own overhead (argument conversion, result
  arrays), which at n = 8 is of the order of the solve itself. So each Python solver's table
  row also gives its *own clock* where it reports one (DAQP: setup_time + solve_time of its C
  timer; Clarabel: solve_time, which leaves out DefaultSolver's setup; OSQP and PIQP:
  run_time = setup (or update) + solve; ProxQP: run_time with compute_timings on).
  - daqp: `daqp.solve(H, f, A, bupper, blower, sense)`; simple bounds first, equalities sense 5.
  - daqp warm: a `daqp.Model` set up on step 0 of the sequence (untimed); on every later step
    `update(f=, bupper=, blower=)` + `solve()` (H and A are the same along a sequence, so DAQP
    keeps its factorisation and the working set; the kernel's `--warm` keeps its factors too
    when H and A repeat, `solve_update`), and with all data, `update(H=, f=, A=, bupper=,
    blower=)` + `solve()` (DAQP then refactors H and A Rinv but keeps the working set; the
    like-for-like of a controller whose H and A change every cycle). DAQP's own clock is its
    solve_time only: `update` is not timed by DAQP.
  - quadprog: `quadprog.solve_qp(G, a, C, b, meq)`.
  - clarabel: `clarabel.DefaultSolver(P, q, A, b, cones, settings)` + `solve()`.
  - osqp: `osqp.OSQP()` + `setup(P, q, A, l, u)` + `solve()`; warm: set up on step 0 (untimed),
    then `update(q=, l=, u=)` + `solve()` (OSQP warm-starts from the previous x, y).
  - proxqp: `proxqp.dense.QP(n, n_eq, n_in, box_constraints=True)` + `init(..)` + `solve()`;
    warm: initial_guess WARM_START_WITH_PREVIOUS_RESULT, `update(g=, b=, l=, u=, l_box=,
    u_box=)` + `solve()`.
  - piqp: `piqp.DenseSolver()` + `setup(..)` + `solve()` (interior point: no warm start).
  Python's garbage collector is off while a solver runs.
On the drift files, the first step of each sequence (a cold solve for everyone) is not in
the statistics.

# Settings and the agreement check
Every solver at its defaults (output off). Each optimal answer's x is compared with the
kernel's (cold) x on the same problem, and its objective 1/2 x'Hx + f'x (computed here from
the data) with the kernel's: relative errors |x - x_kernel|_inf / max(1, |x_kernel|_inf) and
|obj - obj_kernel| / max(1, |obj_kernel|), both at most the solver's tolerance in TOLERANCES
(the reason is given there). A solver that returns no optimal status, raises, or misses the
tolerance on a problem is counted per problem ("agree" column: agreeing / total) and marked
in the table with "!"; its times are still shown (every problem it was given), not dropped.

# Interleaving and statistics
One untimed warm-up round, then R rounds (default 21; --quick: 3 rounds, 8 cold problems,
2 sequences of 8 steps). In each round every (solver, file) pair runs once, in an order
shuffled by random.Random(SEED + round), so that drift of the machine's load hits every
solver alike. Per problem the median over the rounds; over problems the median and the 99th
percentile (nearest rank). Ratios are of those medians: solver / kernel, and kernel / DAQP
(both clocks). The tables go to DIR/summary.md and standard output.
"""

import argparse
import csv
import datetime
import gc
import importlib
import importlib.metadata
import json
import math
import os
import platform
import random
import re
import subprocess
import sys
import time

import numpy as np

from qp_problems import conic_arrays, daqp_arrays, load_jsonl, quadprog_arrays

# Relative tolerance of the agreement check (x and objective), per solver, with the reason.
TOLERANCES = {
    "kernel": (
        1e-6,
        "the kernel --warm against the kernel cold: the same active-set answer, round-off apart",
    ),
    "daqp": (
        1e-6,
        "active set, exact up to round-off once its working set is right; a constraint it "
        "leaves out is violated by at most its primal_tol 1e-6",
    ),
    "quadprog": (1e-6, "active set (Goldfarb-Idnani), exact up to round-off"),
    "clarabel": (
        1e-4,
        "interior point stopped at a gap of 1e-8: on a weakly active constraint slack and "
        "multiplier are each ~sqrt(1e-8) = 1e-4",
    ),
    "piqp": (
        1e-4,
        "interior point stopped at eps_abs 1e-8, eps_rel 1e-9: the same sqrt(1e-8) argument",
    ),
    "proxqp": (
        1e-3,
        "proximal augmented Lagrangian stopped at eps_abs 1e-5 on its residuals; a factor "
        "100 for the conditioning of H and of the active rows",
    ),
    "osqp": (
        5e-2,
        "ADMM stopped at eps_abs = eps_rel = 1e-3 (its default, no polishing) on scaled "
        "residuals; a factor 50 for the conditioning",
    ),
}

SIZES = {
    "n8": "n = 8, 4 eq, 8 ineq, box",
    "n40": "n = 40, 20 eq, 60 ineq, box",
}


def nearest_rank(values, q):
    v = sorted(values)
    return v[max(0, math.ceil(q * len(v)) - 1)]


def load_average():
    try:
        with open("/proc/loadavg") as fh:
            return " ".join(fh.read().split()[:3])
    except OSError:
        return "unknown"


def nproc():
    """What `nproc` prints: the processors this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count()


def cpu_model():
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def version(dist):
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return None


def objective(p, x):
    x = np.asarray(x, dtype=float)
    return float(0.5 * x @ p["H"] @ x + p["f"] @ x)


def daqp_status(flag):
    """DAQP's exit flags (include/constants.h): 1 optimal, 2 soft optimal; -1 infeasible,
    -2 cycle, -3 unbounded, -4 iteration limit, -5 non-convex, -6 overdetermined initial
    working set, -7 time limit, -8 unsupported."""
    return "optimal" if flag in (1, 2) else f"exitflag {flag}"


# --- The solvers ------------------------------------------------------------------------------
#
# Each solver is an object with: name (row label), family ("daqp", "osqp", ...: which tolerance
# and which module), modes (the file kinds it runs on: "cold" pools, "drift" sequences),
# prepare(path, problems) -> data (untimed conversion, once per file) and run(data) -> one
# (perf_counter us, own-clock us or None, status, x) per problem, in file order; status is
# "optimal" or the solver's own word for what happened.


def solver_family(name):
    """The first word of a row's name: `kernel`, `daqp`, ..."""
    return name.split()[0]


def timed(fn):
    """Runs fn() with the garbage collector off; (result, microseconds by perf_counter)."""
    gc.disable()
    try:
        t = time.perf_counter_ns()
        r = fn()
        t = time.perf_counter_ns() - t
    finally:
        gc.enable()
    return r, t / 1e3


class Kernel:
    family = "kernel"

    def __init__(self, wbc, warm):
        self.wbc = wbc
        self.warm = warm
        self.name = "kernel --warm" if warm else "kernel"
        self.modes = ("drift",) if warm else ("cold", "drift")

    def prepare(self, path, problems):
        return path, len(problems)

    def run(self, data):
        path, count = data
        cmd = [self.wbc, "qp", "solve", path] + (["--warm"] if self.warm else [])
        out = subprocess.run(cmd, capture_output=True, text=True)
        recs = [json.loads(line) for line in out.stdout.splitlines() if line.strip()]
        if len(recs) != count:
            raise RuntimeError(f"{' '.join(cmd)}: {len(recs)} results for {count} problems")
        return [
            (r["solve_time_us"], r["solve_time_us"], r["status"], r["x"])
            for r in recs
        ]


class Daqp:
    family = "daqp"
    modes = ("cold", "drift")
    name = "daqp"

    def __init__(self, mod):
        self.daqp = mod

    def prepare(self, path, problems):
        return [daqp_arrays(p) for p in problems]

    def run(self, data):
        out = []
        for H, f, A, bu, bl, sense in data:
            (x, _fval, flag, info), us = timed(lambda: self.daqp.solve(H, f, A, bu, bl, sense))
            own = (info["setup_time"] + info["solve_time"]) * 1e6
            out.append((us, own, daqp_status(flag), list(x)))
        return out


class DaqpWarm:
    family = "daqp"
    modes = ("drift",)

    def __init__(self, mod, all_data):
        self.daqp = mod
        self.all_data = all_data
        self.name = "daqp warm (update all)" if all_data else "daqp warm (update f, bounds)"

    def prepare(self, path, problems):
        return [daqp_arrays(p) for p in problems]

    def run(self, data):
        H, f, A, bu, bl, sense = data[0]
        model = self.daqp.Model()
        model.setup(H, f, A, bu, bl, sense)
        x, _fval, flag, _info = model.solve()
        out = [(math.nan, math.nan, daqp_status(flag), list(x))]
        for H, f, A, bu, bl, _sense in data[1:]:
            if self.all_data:

                def step():
                    model.update(H=H, f=f, A=A, bupper=bu, blower=bl)
                    return model.solve()

            else:

                def step():
                    model.update(f=f, bupper=bu, blower=bl)
                    return model.solve()

            (x, _fval, flag, info), us = timed(step)
            out.append((us, info["solve_time"] * 1e6, daqp_status(flag), list(x)))
        return out


class Quadprog:
    family = "quadprog"
    modes = ("cold", "drift")
    name = "quadprog"

    def __init__(self, mod):
        self.quadprog = mod

    def prepare(self, path, problems):
        return [quadprog_arrays(p) for p in problems]

    def run(self, data):
        out = []
        for G, a, C, b, meq in data:

            def call():
                try:
                    return self.quadprog.solve_qp(G, a, C, b, meq)
                except ValueError as e:  # "constraints are inconsistent", "not positive definite"
                    return str(e)

            r, us = timed(call)
            if isinstance(r, str):
                out.append((us, None, f"error: {r}", None))
            else:
                out.append((us, None, "optimal", list(r[0])))
        return out


class Clarabel:
    family = "clarabel"
    modes = ("cold", "drift")
    name = "clarabel"

    def __init__(self, mod):
        self.clarabel = mod

    def prepare(self, path, problems):
        data = []
        for p in problems:
            P, q, G, h, n_eq, n_ineq = conic_arrays(p)
            cones = []
            if n_eq:
                cones.append(self.clarabel.ZeroConeT(n_eq))
            if n_ineq:
                cones.append(self.clarabel.NonnegativeConeT(n_ineq))
            s = self.clarabel.DefaultSettings()
            s.verbose = False
            data.append((P, q, G, h, cones, s))
        return data

    def run(self, data):
        out = []
        for P, q, G, h, cones, s in data:
            sol, us = timed(lambda: self.clarabel.DefaultSolver(P, q, G, h, cones, s).solve())
            status = str(sol.status).split(".")[-1]
            status = "optimal" if status == "Solved" else status
            out.append((us, sol.solve_time * 1e6, status, list(sol.x)))
        return out


def osqp_arrays(p):
    """OSQP's (P, q, A, l, u): A's rows then the identity for the bounds, P upper triangular,
    both CSC; infinite sides stay +-inf (OSQP clips them to its OSQP_INFTY)."""
    import scipy.sparse as sp

    n = p["n"]
    A = sp.csc_matrix(np.vstack([p["A"], np.eye(n)]))
    P = sp.csc_matrix(np.triu(p["H"]))
    lo = np.concatenate([p["bl"], p["lb"]])
    hi = np.concatenate([p["bu"], p["ub"]])
    return P, p["f"].copy(), A, lo, hi


class Osqp:
    family = "osqp"

    def __init__(self, mod, warm):
        self.osqp = mod
        self.warm = warm
        self.name = "osqp warm" if warm else "osqp"
        self.modes = ("drift",) if warm else ("cold", "drift")

    def prepare(self, path, problems):
        return [osqp_arrays(p) for p in problems]

    def run(self, data):
        out = []
        solver = None
        for k, (P, q, A, lo, hi) in enumerate(data):
            if self.warm and k > 0:

                def step():
                    solver.update(q=q, l=lo, u=hi)
                    return solver.solve()

                r, us = timed(step)
            else:

                def cold():
                    s = self.osqp.OSQP()
                    s.setup(P, q, A, lo, hi, verbose=False)
                    return s, s.solve()

                (solver, r), us = timed(cold)
            status = "optimal" if r.info.status == "solved" else r.info.status
            out.append((us, r.info.run_time * 1e6, status, list(r.x)))
        return out


def split_rows(p):
    """(A_eq, b_eq, C, l, u) of the rows: equalities (bl == bu) apart from the inequalities."""
    eq = p["bl"] == p["bu"]
    return p["A"][eq], p["bu"][eq].copy(), p["A"][~eq], p["bl"][~eq].copy(), p["bu"][~eq].copy()


class Proxqp:
    family = "proxqp"

    def __init__(self, mod, warm):
        self.proxqp = mod
        self.warm = warm
        self.name = "proxqp warm" if warm else "proxqp"
        self.modes = ("drift",) if warm else ("cold", "drift")

    def prepare(self, path, problems):
        return [(p["n"], p["H"], p["f"].copy(), *split_rows(p), p["lb"], p["ub"]) for p in problems]

    def run(self, data):
        px = self.proxqp
        out = []
        qp = None
        for k, (n, H, g, Aeq, b, C, lo, hi, lb, ub) in enumerate(data):
            if self.warm and k > 0:

                def step():
                    qp.update(g=g, b=b, l=lo, u=hi, l_box=lb, u_box=ub)
                    qp.solve()
                    return qp

                r, us = timed(step)
            else:

                def cold():
                    q = px.dense.QP(n, Aeq.shape[0], C.shape[0], True)
                    q.settings.verbose = False
                    q.settings.compute_timings = True
                    if self.warm:
                        q.settings.initial_guess = px.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
                    q.init(H, g, Aeq, b, C, lo, hi, lb, ub)
                    q.solve()
                    return q

                qp, us = timed(cold)
                r = qp
            info = r.results.info
            ok = info.status == px.QPSolverOutput.PROXQP_SOLVED
            status = "optimal" if ok else str(info.status).split(".")[-1]
            out.append((us, info.run_time, status, list(r.results.x)))
        return out


class Piqp:
    family = "piqp"
    modes = ("cold", "drift")
    name = "piqp"

    def __init__(self, mod):
        self.piqp = mod

    def prepare(self, path, problems):
        data = []
        for p in problems:
            Aeq, b, C, lo, hi = split_rows(p)
            F = np.asfortranarray
            data.append((F(p["H"]), p["f"].copy(), F(Aeq), b, F(C), lo, hi, p["lb"], p["ub"]))
        return data

    def run(self, data):
        out = []
        for P, c, A, b, G, lo, hi, lb, ub in data:

            def cold():
                s = self.piqp.DenseSolver()
                s.settings.verbose = False
                s.settings.compute_timings = True
                s.setup(P, c, A, b, G, lo, hi, lb, ub)
                return s, s.solve()

            (s, status), us = timed(cold)
            status = "optimal" if status == self.piqp.PIQP_SOLVED else str(status).split(".")[-1]
            out.append((us, s.result.info.run_time * 1e6, status, list(s.result.x)))
        return out


# Python solvers: (module, distribution on PyPI, constructors).
PYTHON_SOLVERS = [
    ("daqp", "daqp", lambda m: [Daqp(m), DaqpWarm(m, False), DaqpWarm(m, True)]),
    ("quadprog", "quadprog", lambda m: [Quadprog(m)]),
    ("clarabel", "clarabel", lambda m: [Clarabel(m)]),
    ("osqp", "osqp", lambda m: [Osqp(m, False), Osqp(m, True)]),
    ("proxsuite.proxqp", "proxsuite", lambda m: [Proxqp(m, False), Proxqp(m, True)]),
    ("piqp", "piqp", lambda m: [Piqp(m)]),
]

# Row order of the tables.
ORDER = [
    "kernel",
    "kernel --warm",
    "daqp",
    "daqp warm (update f, bounds)",
    "daqp warm (update all)",
    "quadprog",
    "clarabel",
    "osqp",
    "osqp warm",
    "proxqp",
    "proxqp warm",
    "piqp",
]


# --- The run ----------------------------------------------------------------------------------


def gen(wbc, family, path, seed=None, count=None):
    cmd = [wbc, "qp", "gen", family, "--out", path]
    if seed is not None:
        cmd += ["--seed", str(seed)]
    if count is not None:
        cmd += ["--count", str(count)]
    subprocess.run(cmd, check=True)


def default_seed(wbc, family):
    """The family's default seed, from the name of its first problem (`n8-drift-s9000-k0`)."""
    out = subprocess.run(
        [wbc, "qp", "gen", family, "--count", "1"], capture_output=True, text=True, check=True
    )
    name = json.loads(out.stdout)["name"]
    return int(re.fullmatch(rf"{re.escape(family)}-s(\d+)-k0", name).group(1))


def write_files(args):
    """[(size, mode, path)] of the problem files, written with `wbc qp gen`."""
    os.makedirs(args.dir, exist_ok=True)
    files = []
    for size in SIZES:
        path = os.path.join(args.dir, f"{size}.jsonl")
        gen(args.wbc, size, path, count=args.count)
        files.append((size, "cold", path))
    for size in SIZES:
        family = f"{size}-drift"
        base = default_seed(args.wbc, family)
        for k in range(args.sequences):
            path = os.path.join(args.dir, f"{family}-s{base + k}.jsonl")
            gen(args.wbc, family, path, seed=base + k, count=args.steps)
            files.append((size, "drift", path))
    return files


ARM_SIZES = {
    "arm-paper": "arm WQP-1, scenario A, paper form (eq. 8 over [qdd; tau], 8 variables, "
    "4 equalities)",
    "arm-reduced": "arm WQP-1, scenario A, as the kernel solves it (4 variables over the "
    "dynamics' nullspace)",
}

# Warm starts that keep H or A: wrong for the arm, whose H and A change every cycle.
KEEPS_MATRICES = ("daqp warm (update f, bounds)", "osqp warm", "proxqp warm")


def write_arm_files(args):
    """[(size, mode, path)] of the arm's exported QPs, and the trajectory of the run."""
    d = os.path.join(args.dir, "arm")
    os.makedirs(d, exist_ok=True)
    files = []
    for size, form in (("arm-paper", "paper"), ("arm-reduced", "solved")):
        path = os.path.join(d, f"wqp1-{form}.jsonl")
        out = os.path.join(d, f"sim-{form}")
        cmd = [args.wbc, "sim", "--scenario", "fixed", "--algo", "wqp1", "--steps",
               str(args.arm_steps), "--out", out, "--export-qps", path, "--export-form", form]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        files.append((size, "drift", path))
    return files, plain_trajectory(args, "wqp1")


def plain_trajectory(args, algo):
    """The trajectory of a run without any export (an observer's work is inside the sim's
    per-cycle clock, so an exporting run's build_us is not the controller's)."""
    out = os.path.join(args.dir, "arm", f"sim-{algo}-plain")
    cmd = [args.wbc, "sim", "--scenario", "fixed", "--algo", algo, "--steps",
           str(args.arm_steps), "--out", out]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return os.path.join(out, "trajectory.csv")


def write_arm_hierarchy(args):
    """The HQP-nullspace run's task hierarchies (`--export-hierarchy`) and its trajectory."""
    d = os.path.join(args.dir, "arm")
    path = os.path.join(d, "hqp-hierarchy.jsonl")
    out = os.path.join(d, "sim-hqp")
    cmd = [args.wbc, "sim", "--scenario", "fixed", "--algo", "hqp-nullspace", "--steps",
           str(args.arm_steps), "--out", out, "--export-hierarchy", path]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return path, plain_trajectory(args, "hqp-nullspace")


# Agreement of DAQP's hierarchical answer with the kernel's HQP-nullspace [qdd; tau], relative
# to max(1, |x|): both solve the same lexicographic problem, but regularise each level
# differently (the kernel eps ||[u; v]||^2 over its nullspace coordinates, eps = 1e-6; DAQP
# x' H x with H = HIER_EPS I over all of x) and DAQP minimises each level's violation to its
# soft-constraint tolerance, so the lower levels' least-squares optima move by about
# eps / (curvature of the level) ~ 1e-4 of the command.
HIER_TOL = 1e-3
HIER_EPS = 1e-6


def daqp_hierarchy_arrays(d):
    from ctypes import c_double, c_int

    a, bl, bu, bp = [], [], [], []
    for lev in d["levels"]:
        for r, lo, hi in zip(lev["A"], lev["bl"], lev["bu"]):
            a.append(r)
            bl.append(-1e30 if lo is None else lo)
            bu.append(1e30 if hi is None else hi)
        bp.append(len(a))  # DAQP's break points: where each level ends (cumulative)
    n = d["n"]
    return (
        HIER_EPS * np.eye(n),
        np.zeros(n),
        np.array(a, dtype=c_double),
        np.array(bu, dtype=c_double),
        np.array(bl, dtype=c_double),
        np.zeros(len(bu), dtype=c_int),
        np.array(bp, dtype=np.intc),
        np.array(d["x"]),
    )


def run_hierarchy(daqp, path, rounds, seed):
    """DAQP's hierarchical mode on every cycle, `rounds` rounds (+1 warm-up) in shuffled
    order: per cycle (median perf_counter us, median own-clock us, flag, relative x error)."""
    with open(path) as fh:
        data = [daqp_hierarchy_arrays(json.loads(line)) for line in fh if line.strip()]
    t = [[] for _ in data]
    own = [[] for _ in data]
    res = [None] * len(data)
    for rnd in range(rounds + 1):
        order = list(range(len(data)))
        random.Random(seed + rnd).shuffle(order)
        for k in order:
            H, f, A, bu, bl, sense, bp, xk = data[k]
            (x, _fv, flag, info), us = timed(
                lambda: daqp.solve(H, f, A, bu, bl, sense, break_points=bp)
            )
            if rnd == 0:
                continue
            t[k].append(us)
            own[k].append((info["setup_time"] + info["solve_time"]) * 1e6)
            err = float(np.abs(x - xk).max() / max(1.0, np.abs(xk).max()))
            res[k] = (flag, err)
    return [
        (float(np.median(t[k])), float(np.median(own[k])), res[k][0], res[k][1])
        for k in range(len(data))
    ]


def step_columns(trajectory, cols):
    """Per cycle the sum of `cols` of the sim's trajectory (the first cycle, cold, is left out
    as the sequences' first steps are; the last row, the final state, has no step)."""
    with open(trajectory) as fh:
        rows = list(csv.DictReader(fh))
    return [sum(float(r[c]) for c in cols) for r in rows[1:] if r["status"] != "unsolved"]


def git_commit():
    here = os.path.dirname(os.path.abspath(__file__))
    try:
        rev = subprocess.run(
            ["git", "-C", here, "rev-parse", "--short", "HEAD"],
            capture_output=True, text=True, check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", here, "status", "--porcelain", "--untracked-files=no"],
            capture_output=True, text=True, check=True,
        ).stdout.strip()
        return rev + (" (with uncommitted changes)" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def fmt(v):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "—"
    if v >= 100:
        return f"{v:,.0f}".replace(",", " ")
    if v >= 10:
        return f"{v:.1f}"
    return f"{v:.2f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--wbc", required=True, help="the release wbc binary")
    ap.add_argument("--dir", default="target/compare")
    ap.add_argument("--quick", action="store_true", help="a smoke run: 3 rounds, few problems")
    ap.add_argument("--rounds", type=int)
    ap.add_argument("--count", type=int, help="problems per cold pool")
    ap.add_argument("--sequences", type=int, help="drifting sequences per size")
    ap.add_argument("--steps", type=int, help="steps per drifting sequence")
    ap.add_argument("--seed", type=int, default=11, help="seed of the shuffled order")
    ap.add_argument("--arm", action="store_true", help="the arm's WQP QPs (see above)")
    ap.add_argument("--arm-steps", type=int, help="cycles of the arm's run (default 2000)")
    args = ap.parse_args()
    if args.arm_steps is None:
        args.arm_steps = 100 if args.quick else 2000
    if args.arm and args.arm_steps < 2:
        sys.exit("compare_solvers.py: --arm-steps >= 2")
    quick = {"rounds": 3, "count": 8, "sequences": 2, "steps": 8}
    full = {"rounds": 21, "count": 64, "sequences": 8, "steps": 32}
    for k, v in (quick if args.quick else full).items():
        if getattr(args, k) is None:
            setattr(args, k, v)
    if min(args.rounds, args.count, args.sequences) < 1 or args.steps < 2:
        sys.exit("compare_solvers.py: --rounds, --count, --sequences >= 1 and --steps >= 2")

    started = time.time()
    load_before = load_average()
    solvers = [Kernel(args.wbc, False), Kernel(args.wbc, True)]
    missing = []
    versions = {}
    for module, dist, make in PYTHON_SOLVERS:
        try:
            # `proxsuite.proxqp` is an attribute of the extension module, not a submodule.
            top, _, attr = module.partition(".")
            mod = importlib.import_module(top)
            if attr:
                mod = getattr(mod, attr)
        except (ImportError, AttributeError) as e:
            missing.append(f"{dist} (not importable: {e}; see the install step's output)")
            continue
        versions[dist] = version(dist)
        solvers += make(mod)

    sizes = ARM_SIZES if args.arm else SIZES
    whole = None
    hier = None
    if args.arm:
        solvers = [s for s in solvers if s.name not in KEEPS_MATRICES]
        files, trajectory = write_arm_files(args)
        whole = step_columns(trajectory, ["build_us", "solve_us"])
        if "daqp" in versions:
            hpath, htraj = write_arm_hierarchy(args)
            hier = (run_hierarchy(importlib.import_module("daqp"), hpath, args.rounds,
                                  args.seed), htraj)
    else:
        files = write_files(args)
    problems = {path: load_jsonl(path) for _, _, path in files}
    prepared = {}
    for s in solvers:
        for _, mode, path in files:
            if mode in s.modes:
                prepared[(s.name, path)] = s.prepare(path, problems[path])
    tasks = sorted(prepared)

    # times[(solver, path)][k] = list over rounds; outcome[(solver, path)][k] = None (agrees)
    # or why not, from every round.
    times = {t: [[] for _ in problems[t[1]]] for t in tasks}
    own = {t: [[] for _ in problems[t[1]]] for t in tasks}
    results = {}
    failed_any = {}  # (task, k) -> the first status that was not optimal
    for rnd in range(args.rounds + 1):
        order = list(tasks)
        random.Random(args.seed + rnd).shuffle(order)
        for task in order:
            solver = next(s for s in solvers if s.name == task[0])
            try:
                res = solver.run(prepared[task])
            except Exception as e:  # a crash is an answer too: every problem failed
                res = [(math.nan, None, f"exception: {e}", None)] * len(problems[task[1]])
            if rnd == 0:
                continue  # warm-up round, untimed
            for k, (us, own_us, status, x) in enumerate(res):
                times[task][k].append(us)
                own[task][k].append(own_us)
                if status != "optimal":
                    failed_any.setdefault((task, k), status)
            results.setdefault(task, res)
    load_after = load_average()

    # Agreement against the kernel's cold answers.
    by_solver = {}
    for task in tasks:
        name, path = task
        solver = next(s for s in solvers if s.name == name)
        tol = TOLERANCES[solver.family][0]
        ref = results[("kernel", path)]
        for k, (p, (_, _, _, x)) in enumerate(zip(problems[path], results[task])):
            _, _, ref_status, xk = ref[k]
            why = None
            if (task, k) in failed_any:
                why = f"failed: {failed_any[(task, k)]}"
            elif ref_status == "optimal":
                ex = float(np.abs(np.subtract(x, xk)).max() / max(1.0, np.abs(xk).max()))
                ok_obj, obj_k = objective(p, x), objective(p, xk)
                eo = abs(ok_obj - obj_k) / max(1.0, abs(obj_k))
                if not (ex <= tol and eo <= tol):
                    why = f"disagrees (x {ex:.1e}, objective {eo:.1e}; tolerance {tol:.0e})"
            by_solver.setdefault(name, []).append((path, k, p["name"], why))

    # Statistics per (size, mode, solver).
    drift_skip = 1  # the first step of a sequence is cold for everyone
    rows = {}
    for (name, path), series in times.items():
        size, mode = next((s, m) for s, m, f in files if f == path)
        skip = drift_skip if mode == "drift" else 0
        key = (size, mode, name)
        r = rows.setdefault(key, {"t": [], "own": [], "n": 0, "bad": []})
        for k in range(skip, len(series)):
            r["t"].append(float(np.median(series[k])))
            o = [v for v in own[(name, path)][k] if v is not None]
            if o:
                r["own"].append(float(np.median(o)))
            r["n"] += 1
        bad = [b for b in by_solver[name] if b[0] == path and b[1] >= skip and b[3]]
        r["bad"] += bad

    lines = []
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    pkgs = ", ".join(f"{d} {v}" for d, v in sorted(versions.items()))
    pkgs += f", numpy {version('numpy')}, scipy {version('scipy')}"
    lines.append(
        f"Run {now}; machine: {nproc()} cores (nproc; shared), {cpu_model()}; load "
        f"average {load_before} before, {load_after} after; Python {platform.python_version()};"
        f" {pkgs}; kernel at commit {git_commit()}; {args.rounds} rounds (+1 warm-up), "
        + (
            f"the arm's first {args.arm_steps} cycles of scenario A (WQP-1); "
            if args.arm
            else f"{args.count} cold problems per size, {args.sequences} drifting sequences x "
            f"{args.steps} steps; "
        )
        + f"{time.time() - started:.0f} s."
    )
    if missing:
        lines.append("")
        lines.append("Not run: " + "; ".join(missing) + ".")
    overview = []
    # The DAQP row each kernel row is held against, per mode.
    warm_daqp = "daqp warm (update all)" if args.arm else "daqp warm (update f, bounds)"
    pairs = {
        "cold": {"kernel": "daqp"},
        "drift": {"kernel --warm": warm_daqp, "kernel": "daqp"},
    }
    for size, label in sizes.items():
        for mode in ("cold", "drift"):
            kname = "kernel" if mode == "cold" else "kernel --warm"
            if (size, mode, kname) not in rows:
                continue
            kmed = float(np.median(rows[(size, mode, kname)]["t"]))
            title = "cold" if mode == "cold" else "drifting sequences, warm (first step excluded)"
            if args.arm:
                title = "every cycle, cold and warm from the cycle before (first excluded)"
            lines += ["", f"### {label}: {title}", ""]
            lines.append(
                "| solver | agree | median us | p99 us | solver / kernel | own clock median us "
                "| kernel / DAQP |"
            )
            lines.append("|---|---|---:|---:|---:|---:|---|")
            for name in ORDER:
                r = rows.get((size, mode, name))
                if r is None:
                    continue
                med, p99 = float(np.median(r["t"])), nearest_rank(r["t"], 0.99)
                own_med = float(np.median(r["own"])) if r["own"] else None
                nbad = len(r["bad"])
                mark = " !" if nbad else ""
                kd = ""
                drow = rows.get((size, mode, pairs[mode].get(name)))
                if drow is not None:
                    dmed = float(np.median(drow["t"]))
                    down = float(np.median(drow["own"]))
                    clock = "DAQP's own clock" + (", solve only" if "warm" in name else "")
                    kd = f"{med / dmed:.2f} ({med / down:.2f} on {clock})"
                    if name == kname:
                        overview.append((label, mode, pairs[mode][name], dmed, down, med))
                if mode == "drift" and name == "kernel":
                    name_shown = "kernel (cold)"
                elif mode == "drift" and name in ("daqp", "osqp", "proxqp"):
                    name_shown = f"{name} (cold)"
                elif mode == "drift" and name in ("quadprog", "clarabel", "piqp"):
                    name_shown = f"{name} (cold; no warm start)"
                else:
                    name_shown = name
                own_shown = "=" if solver_family(name) == "kernel" else fmt(own_med)
                lines.append(
                    f"| {name_shown}{mark} | {r['n'] - nbad}/{r['n']} | {fmt(med)} | {fmt(p99)} "
                    f"| {med / kmed:.2f} | {own_shown} | {kd} |"
                )
    lines += ["", "### Overview (medians over problems, us)", ""]
    lines.append(
        "| family | DAQP (perf_counter) | DAQP (own clock; warm: solve only) | kernel "
        "| kernel / DAQP | kernel / DAQP (own clock) |"
    )
    lines.append("|---|---:|---:|---:|---:|---:|")
    for size, label in ({} if args.arm else SIZES).items():
        # DAQP warm updating all of its data each step: the kernel's --warm refactors too.
        r = rows.get((size, "drift", "daqp warm (update all)"))
        k = rows[(size, "drift", "kernel --warm")]
        if r is not None:
            med = [float(np.median(v)) for v in (r["t"], r["own"], k["t"])]
            overview.append((label, "drift-all", "daqp warm (update all)", *med))
    labels = list(sizes.values())
    modes = ["cold", "drift", "drift-all"]
    overview.sort(key=lambda o: (labels.index(o[0]), modes.index(o[1])))
    whats = {
        "cold": "cold",
        "drift": "drifting, warm (DAQP: update f, bounds)",
        "drift-all": "drifting, warm (DAQP: update all)",
    }
    if args.arm:
        whats["drift"] = "warm from the cycle before (DAQP: update all)"
    for label, mode, _dname, dmed, down, kmed in overview:
        what = whats[mode]
        lines.append(
            f"| {label}, {what} | {fmt(dmed)} | {fmt(down)} | {fmt(kmed)} | {kmed / dmed:.2f} "
            f"| {kmed / down:.2f} |"
        )
    if hier is not None:
        cyc, traj = hier
        ok = [c for c in cyc if c[2] in (1, 2) and c[3] <= HIER_TOL]
        worst = max(c[3] for c in cyc)
        lines += ["", "### HQP-nullspace (4 levels) next to DAQP's hierarchical mode", ""]
        lines.append(
            f"DAQP `solve(H = {HIER_EPS:g} I, f = 0, A, bupper, blower, sense, break_points)` on "
            "every cycle's task hierarchy (`wbc sim --export-hierarchy`: the hard rows and "
            "bounds, then the x, y, theta and posture levels, rows scaled by sqrt(weight)); "
            f"agreeing with the kernel's [qdd; tau] (flag 1 or 2, relative x error <= "
            f"{HIER_TOL:g}) on {len(ok)}/{len(cyc)} cycles, largest error {worst:.1e}. The "
            "kernel's times from a run of the same cycles without export (trajectory.csv; one run, "
            "not interleaved)."
        )
        lines.append("")
        lines.append("| what | median us | p99 us | kernel / DAQP (perf_counter) | kernel / DAQP (own clock) |")
        lines.append("|---|---:|---:|---:|---:|")
        dt = [c[0] for c in cyc]
        do = [c[1] for c in cyc]
        dmed, domed = float(np.median(dt)), float(np.median(do))
        lines.append(f"| DAQP hierarchical (perf_counter) | {fmt(dmed)} | {fmt(nearest_rank(dt, 0.99))} | | |")
        lines.append(f"| DAQP hierarchical (own clock: setup + solve) | {fmt(domed)} | {fmt(nearest_rank(do, 0.99))} | | |")
        for label, cols in (
            ("kernel HQP-nullspace, its 4 level solves, direct or QP (solve_us)", ["solve_us"]),
            ("kernel HQP-nullspace, whole step (model, tasks, bases, level QPs; build_us + solve_us)",
             ["build_us", "solve_us"]),
        ):
            v = step_columns(traj, cols)
            m = float(np.median(v))
            lines.append(
                f"| {label} | {fmt(m)} | {fmt(nearest_rank(v, 0.99))} | {m / dmed:.2f} | {m / domed:.2f} |"
            )
    if whole:
        wmed, w99 = float(np.median(whole)), nearest_rank(whole, 0.99)
        lines += ["", "### The kernel's whole WQP step next to DAQP on the paper's QP", ""]
        lines.append(
            "| what | median us | p99 us | / DAQP paper form, cold | / DAQP paper form, warm |"
        )
        lines.append("|---|---:|---:|---:|---:|")
        dcold = rows.get(("arm-paper", "drift", "daqp"))
        dwarm = rows.get(("arm-paper", "drift", "daqp warm (update all)"))
        cells = []
        for r in (dcold, dwarm):
            cells.append(
                "—" if r is None else f"{wmed / float(np.median(r['t'])):.2f} "
                f"({wmed / float(np.median(r['own'])):.2f} own clock)"
            )
        lines.append(
            f"| kernel WQP step (model, tasks, nullspace reduction, QP; f64; wbc sim's clock) "
            f"| {fmt(wmed)} | {fmt(w99)} | {cells[0]} | {cells[1]} |"
        )
    lines += ["", "Notes:", ""]
    lines.append(
        "* Timed: setup + solve per problem. kernel: `wbc qp solve` (`--warm`), its own "
        "clock (`solve_time_us`: fill + solve in the Rust process). Python solvers: "
        "time.perf_counter around the setup and solve calls (inputs converted to numpy "
        "beforehand, not timed; the binding's overhead included), and their own clock where "
        "they report one: DAQP setup_time + solve_time (warm: solve_time only, `update` is "
        "not timed by DAQP), Clarabel solve_time (setup excluded), OSQP / PIQP / ProxQP "
        "run_time. Warm DAQP: `daqp.Model` updated with f and bounds only (its factorisation "
        "kept, as H and A do not change along a sequence) or with all data (refactored every "
        "step); the kernel's `--warm` keeps its factors when a line's H and A equal the line "
        "before's (`solve_update`) and refactors otherwise; OSQP warm: `update(q, l, u)`; "
        "ProxQP warm: `update` + WARM_START_WITH_PREVIOUS_RESULT; the others are cold on "
        "every step."
        + (
            " Arm: H and A change every cycle, so DAQP warm updates all data and the OSQP and "
            "ProxQP warm starts (which keep P and A) are not run; the kernel's whole step is "
            "from a run without export (trajectory.csv's build_us + solve_us), one run, not "
            "interleaved."
            if args.arm
            else ""
        )
    )
    lines.append(
        "* Settings: every solver's defaults (DAQP primal_tol 1e-6; Clarabel gap/feasibility "
        "1e-8; OSQP eps_abs = eps_rel = 1e-3, no polishing; ProxQP eps_abs 1e-5; PIQP eps_abs "
        "1e-8, eps_rel 1e-9)."
    )
    lines.append(
        "* Agreement with the kernel's cold x and objective, relative to max(1, |.|): "
        + "; ".join(f"{k} {v[0]:.0e} ({v[1]})" for k, v in TOLERANCES.items())
        + ". `!`: some problems failed or disagree (listed below); their times are included."
    )
    lines.append(
        f"* Per problem the median over {args.rounds} interleaved rounds (order shuffled per "
        "round), then median and p99 (nearest rank) over problems; ratios of those medians. "
        "A shared 2-core machine: read the ratios of one run, not the microseconds."
    )
    bad_lines = []
    for (size, mode, name), r in sorted(rows.items()):
        for path, k, pname, why in r["bad"]:
            bad_lines.append(f"* {name} on {pname} ({os.path.basename(path)}): {why}")
    if bad_lines:
        lines += ["", "Failures and disagreements:", ""] + bad_lines
    text = "\n".join(lines) + "\n"
    out_path = os.path.join(args.dir, "arm-summary.md" if args.arm else "summary.md")
    with open(out_path, "w") as fh:
        fh.write(text)
    print(text, end="")
    print(f"(written to {out_path})")


if __name__ == "__main__":
    main()
