"""wbc.qp against the `wbc qp solve` tool on the shipped examples (the same solver at the same
capacity in the same f64 arithmetic: the same status, the same iterations and the same x to the
last bit), against the KKT conditions written out here, the warm-starting Solver against cold
solves, and an exception naming the argument for every bad input."""

import json
import subprocess

import numpy as np
import pytest

import wbc


def dense(p):
    """The exchange format's fields (spec/qp-json.md) as arrays; missing parts as None."""
    n = p["n"]
    H = np.array(p["H"], dtype=float).reshape(n, n)
    f = np.array(p.get("f", [0.0] * n), dtype=float)
    A = np.array(p["A"], dtype=float).reshape(-1, n) if p.get("A") else None

    def side(key, default):
        v = p.get(key)
        if v is None:
            return None
        return np.array([default if x is None else x for x in v], dtype=float)

    return dict(
        H=H,
        f=f,
        A=A,
        bl=side("bl", -np.inf) if A is not None else None,
        bu=side("bu", np.inf) if A is not None else None,
        lb=side("lb", -np.inf),
        ub=side("ub", np.inf),
    )


def problems(root):
    out = []
    for path in sorted((root / "examples" / "qp").glob("*.json*")):
        lines = path.read_text().splitlines() if path.suffix == ".jsonl" else [path.read_text()]
        for k, line in enumerate(l for l in lines if l.strip()):
            out.append((f"{path.name}:{k}", path, k, json.loads(line)))
    return out


def test_same_results_as_the_cli(root, wbc_bin):
    cases = problems(root)
    assert len(cases) >= 3, "the shipped examples"
    cli = {}
    for path in {c[1] for c in cases}:
        res = subprocess.run([wbc_bin, "qp", "solve", str(path)], capture_output=True, text=True)
        cli[path] = [json.loads(l) for l in res.stdout.splitlines() if l.strip()]
    for name, path, k, p in cases:
        d = dense(p)
        r = wbc.qp.solve(**d)
        c = cli[path][k]
        assert r.status == c["status"], name
        assert r.iterations == c["iterations"], name
        if c.get("x") is not None:
            assert np.array_equal(r.x, np.array(c["x"])), (name, r.x, c["x"])


def test_kkt_conditions_hold_at_the_optimum(root):
    # Stationarity H x + f + A' y_r + y_b = 0 and complementarity, each to 1e-9 of the size
    # of its terms (a direct solve of a well-conditioned problem: round-off is ~1e-15).
    for name, _, _, p in problems(root):
        d = dense(p)
        r = wbc.qp.solve(**d)
        if not r.optimal:
            continue
        H, f, A = d["H"], d["f"], d["A"]
        g = H @ r.x + f + r.bound_multipliers
        if A is not None:
            g = g + A.T @ r.row_multipliers
        scale = 1.0 + np.abs(H).sum() * max(1.0, np.abs(r.x).max()) + np.abs(f).max()
        assert np.abs(g).max() <= 1e-9 * scale, (name, g)
        lb = d["lb"] if d["lb"] is not None else np.full_like(r.x, -np.inf)
        ub = d["ub"] if d["ub"] is not None else np.full_like(r.x, np.inf)
        yb = r.bound_multipliers
        assert np.all((yb >= 0) | np.isclose(r.x, lb, atol=1e-9)), name
        assert np.all((yb <= 0) | np.isclose(r.x, ub, atol=1e-9)), name


def small_sequence(k):
    """A drifting 4-variable QP (a controller's sequence): the target moves, A fixed."""
    H = np.diag([2.0, 1.0, 1.5, 0.5]) + 0.1
    f = -np.array([np.sin(0.1 * k), 2.0 + np.cos(0.1 * k), 1.0, -0.5])
    A = np.array([[1.0, 1.0, 1.0, 1.0], [1.0, -1.0, 0.0, 0.0]])
    return dict(H=H, f=f, A=A, bl=np.array([-1.0, -0.2]), bu=np.array([1.0, 0.2]),
                lb=np.full(4, -0.8), ub=np.full(4, 0.8))


def test_warm_solver_agrees_with_cold_and_saves_iterations():
    s = wbc.qp.Solver()
    warm_its = cold_its = 0
    for k in range(60):
        d = small_sequence(k)
        w = s.solve(**d)
        c = wbc.qp.solve(**d)
        assert w.optimal and c.optimal, k
        # The same optimum (unique: H is positive definite), reached from another start.
        assert np.abs(w.x - c.x).max() <= 1e-12, k
        warm_its += w.iterations
        cold_its += c.iterations
    assert warm_its < cold_its, (warm_its, cold_its)


def test_a_seed_working_set_is_taken():
    d = small_sequence(0)
    c = wbc.qp.solve(**d)
    seeded = wbc.qp.solve(**d, warm=c.working_set)
    assert seeded.optimal
    assert np.abs(seeded.x - c.x).max() <= 1e-12
    assert seeded.iterations == 0, "the optimal working set needs no change"


@pytest.mark.parametrize(
    "change, needle",
    [
        (dict(H=np.eye(3)), "H: expected shape (2, 2)"),
        (dict(f=[1.0, float("nan")]), "f[1] is NaN"),
        (dict(H=[[1.0, 0.0], [0.0, float("inf")]]), "H[1, 1] is not finite"),
        (dict(A=[[1.0, 1.0, 1.0]]), "A: expected shape (1, 2)"),
        (dict(bl=[2.0], bu=[1.0]), "bl[0] = 2.0 > bu[0] = 1.0"),
        (dict(lb=[0.0, 3.0], ub=[1.0, 2.0]), "lb[1] = 3.0 > ub[1] = 2.0"),
        (dict(lb=[0.0]), "lb: expected 2 entries, got 1"),
        (dict(A=None, bl=[0.0]), "bl/bu: given without A"),
        (dict(f=[[1.0, 2.0]]), "f: expected a vector"),
        (dict(warm=[(7, True)]), "warm"),
    ],
)
def test_bad_input_raises_naming_the_argument(change, needle):
    d = dict(H=np.eye(2), f=[1.0, 2.0], A=[[1.0, 1.0]], bl=[0.0], bu=[1.0])
    d.update(change)
    with pytest.raises(ValueError) as e:
        wbc.qp.solve(**d)
    assert needle in str(e.value)


def test_settings_by_name():
    d = small_sequence(3)
    # An iteration limit of 1 stops a solve that needs more, and says so.
    full = wbc.qp.solve(**d)
    assert full.optimal and full.iterations > 1
    capped = wbc.qp.solve(**d, settings={"max_iterations": 1})
    assert capped.status == "iteration_limit" and capped.iterations == 1
    assert wbc.qp.solve(**d, max_iter=1).status == "iteration_limit"
    # A tighter certificate still certifies this well-conditioned problem.
    assert wbc.qp.solve(**d, settings={"kkt_tol": 1e-12}).optimal
    with pytest.raises(ValueError, match="no_such_setting"):
        wbc.qp.solve(**d, settings={"no_such_setting": 1.0})
    with pytest.raises(ValueError, match="primal_tol"):
        wbc.qp.solve(**d, settings={"primal_tol": -1.0})
    with pytest.raises(ValueError, match="max_iterations"):
        wbc.qp.Solver(settings={"max_iterations": 1.5})


def test_an_infeasible_problem_is_reported_not_raised():
    r = wbc.qp.solve(np.eye(1), [0.0], A=[[1.0]], bl=[2.0], bu=[3.0], lb=[0.0], ub=[1.0])
    assert r.status == "infeasible" and not r.optimal
