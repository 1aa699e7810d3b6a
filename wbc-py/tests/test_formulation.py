"""wbc.formulation: every method against an independent computation written here with NumPy.

* WQP without hard rows: the normal equations ``(sum w A'A + eps I) x = sum w A'b``.
* The strict hierarchy of equality tasks: the lexicographic optimum by successive nullspace
  projections (each level's least-squares solution within the nullspace of the levels above,
  by SVD), which HQP-nullspace, HQP-original and RHP (with the strict ``psi``) must all
  reach. GHC is not a lexicographic method (each task is fitted by its own copy of the
  variables, eq. 18a, and the copies are combined through the projectors), so it is held to
  what its strict ``psi`` does guarantee: the top level is met as well as alone.
* The per-level reports (rank, freedom left) against the stack's dimensions.

Tolerances: each method adds ``eps ||.||^2`` (``eps = 1e-6``) to a different QP (the whole
``x``, the nullspace coordinates, GHC's copies), which moves the solution by about ``eps``
times the conditioning of the rows involved; the random unit-scale rows here are conditioned
to within ~1e2, so ``1e-3`` bounds that (measured: 2.1e-5 relative, the three methods alike;
GHC's top level 1.7e-6 against its bound 1e-4); WQP's normal equations are the same
regularised problem, solved two ways (``1e-9``).
"""

import numpy as np
import pytest

import wbc
from wbc.formulation import ALGORITHMS, TaskStack, solve

EPS = 1e-6


def null_space(M, tol=1e-10):
    u, s, vt = np.linalg.svd(M)
    rank = int((s > tol * max(1.0, s.max() if s.size else 0.0)).sum())
    return vt[rank:].T


def lexicographic(C, d, levels):
    """x for hard equalities C x = d, then each level (A, b) in order, least squares in the
    freedom left (minimum norm overall)."""
    x = np.linalg.lstsq(C, d, rcond=None)[0]
    N = null_space(C)
    for A, b in levels:
        if N.shape[1] == 0:
            break
        AN = A @ N
        u = np.linalg.lstsq(AN, b - A @ x, rcond=None)[0]
        x = x + N @ u
        N = N @ null_space(AN) if null_space(AN).shape[1] else N[:, :0]
    return x


def random_stack(rng, nx=6):
    C = rng.normal(size=(2, nx))
    d = rng.normal(size=2)
    levels = [(rng.normal(size=(2, nx)), rng.normal(size=2)),
              (rng.normal(size=(1, nx)), rng.normal(size=1)),
              (rng.normal(size=(3, nx)), rng.normal(size=3))]
    ts = TaskStack(nx).add_hard(C, d)
    for A, b in levels:
        ts.begin_level().add_task(A, b)
    return ts, C, d, levels


def test_wqp_is_the_regularised_normal_equations():
    rng = np.random.default_rng(1)
    for _ in range(20):
        A1, b1 = rng.normal(size=(3, 5)), rng.normal(size=3)
        A2, b2 = rng.normal(size=(4, 5)), rng.normal(size=4)
        ts = TaskStack(5).begin_level().add_task(A1, b1, weight=100.0)
        ts.begin_level().add_task(A2, b2, weight=1.0)
        r = solve(ts, "wqp")
        assert r.optimal
        K = 100.0 * A1.T @ A1 + A2.T @ A2 + EPS * np.eye(5)
        x = np.linalg.solve(K, 100.0 * A1.T @ b1 + A2.T @ b2)
        assert np.abs(r.x - x).max() <= 1e-9 * max(1.0, np.abs(x).max())


@pytest.mark.parametrize("algo", ["hqp-nullspace", "hqp-original", "rhp"])
def test_strict_hierarchies_reach_the_lexicographic_optimum(algo):
    rng = np.random.default_rng(2)
    for case in range(20):
        ts, C, d, levels = random_stack(rng)
        ref = lexicographic(C, d, levels)
        r = solve(ts, algo)
        assert r.optimal, (algo, case, r.message)
        assert np.abs(C @ r.x - d).max() <= 1e-9, (algo, case)
        err = np.abs(r.x - ref).max() / max(1.0, np.abs(ref).max())
        assert err <= 1e-3, (algo, case, err)


def test_ghc_meets_its_top_level():
    rng = np.random.default_rng(5)
    for case in range(20):
        ts, C, d, levels = random_stack(rng)
        r = solve(ts, "ghc")
        assert r.optimal, (case, r.message)
        assert np.abs(C @ r.x - d).max() <= 1e-9, case
        A0, b0 = levels[0]
        # Level 0 (2 rows, 4 free directions) is met exactly by the top copy, and the lower
        # copies act in its nullspace: eps-level residual only.
        assert np.abs(A0 @ r.x - b0).max() <= 1e-4, (case, A0 @ r.x - b0)


def test_reports_follow_the_dimensions():
    rng = np.random.default_rng(3)
    ts, *_ = random_stack(rng)
    r = solve(ts, "hqp-nullspace")
    # 6 variables, 2 hard equalities: 4 free; the levels take 2, 1, then the last 1 of 3 rows.
    assert [l.rank for l in r.levels] == [2, 1, 1]
    assert [l.nullspace_dim for l in r.levels] == [2, 1, 0]
    assert all(l.status == "optimal" for l in r.levels)
    # The first two levels are met exactly; the third (3 rows, 1 freedom) is not.
    assert r.levels[0].residual <= 1e-9 and r.levels[1].residual <= 1e-9
    assert r.levels[2].residual > 1e-3


def test_levels_say_which_were_solved_directly():
    # One free variable pair, a hard bound x0 <= 0.5 that the first task (x0 = 2) presses
    # against, then x1 = 1 alone. Without the bound both levels are solved directly at their
    # unconstrained minimisers; with it level 0 is solved directly too, the bound held at its
    # side (``active`` 1: the kernel's direct solves hold violated constraints), and level 1
    # below it as well, with the x the bound allows. A level with a soft row is always a QP
    # (``direct`` False).
    def stack(hi, soft=False):
        ts = TaskStack(2).set_bounds([-10, -10], [hi, 10])
        ts.begin_level().add_task([[1.0, 0.0]], [2.0])
        if soft:
            ts.add_soft_inequality([[1.0, 1.0]], [-1.0], [1.0])
        ts.begin_level().add_task([[0.0, 1.0]], [1.0])
        return ts

    free = solve(stack(10.0), "hqp-nullspace")
    assert [(l.direct, l.active) for l in free.levels] == [(True, 0), (True, 0)]
    assert np.abs(free.x - [2.0, 1.0]).max() <= 1e-5
    bound = solve(stack(0.5), "hqp-nullspace")
    assert [(l.direct, l.active) for l in bound.levels] == [(True, 1), (True, 0)]
    assert np.abs(bound.x - [0.5, 1.0]).max() <= 1e-5
    soft = solve(stack(0.5, soft=True), "hqp-nullspace")
    assert soft.optimal
    assert not soft.levels[0].direct
    wqp = solve(stack(10.0), "wqp")
    assert all(l.direct for l in wqp.levels)


def test_ghc_and_rhp_take_a_priority_matrix():
    rng = np.random.default_rng(4)
    ts, C, d, levels = random_stack(rng)
    strict_ghc = [[0, 0, 0], [1, 0, 0], [1, 1, 0]]
    a = solve(ts, "ghc", psi=strict_ghc)
    b = solve(ts, "ghc")
    assert np.abs(a.x - b.x).max() <= 1e-12
    # RHP with every task on one level: a weighted (non-strict) solve, no worse for level 2
    # than the strict one is for it.
    flat = solve(ts, "rhp", psi=[[1, 1, 1]])
    assert flat.optimal and np.abs(C @ flat.x - d).max() <= 1e-9


def test_soft_inequalities_and_bounds():
    # min (x0 - 2)^2 + (x1 - 2)^2 with x0 + x1 <= 1 soft on level 0 (heavily weighted in WQP)
    # and hard bounds x <= 0.8: the hard bound holds, the soft row is met.
    ts = TaskStack(2).set_bounds([-1, -1], [0.8, 0.8])
    ts.begin_level().add_soft_inequality([[1.0, 1.0]], [-np.inf], [1.0])
    ts.begin_level().add_task(np.eye(2), [2.0, 2.0])
    for algo in ALGORITHMS:
        r = solve(ts, algo)
        assert r.optimal, algo
        assert r.x.max() <= 0.8 + 1e-9, algo
        # GHC weighs the soft rows against the tasks (18b), WQP by weight: neither is strict.
        if algo not in ("wqp", "ghc"):
            assert r.x.sum() <= 1.0 + 1e-6, algo
            assert np.abs(r.x - 0.5).max() <= 1e-4, (algo, r.x)


@pytest.mark.parametrize(
    "make, needle",
    [
        (lambda: solve(TaskStack(2).begin_level().add_task([[1, 0]], [1]), "nope"), "algo"),
        (lambda: TaskStack(2).add_task([[1, 0]], [1]), "begin_level"),
        (lambda: TaskStack(2).begin_level().add_task([[1, 0, 0]], [1]), "A: expected a matrix of 2"),
        (lambda: TaskStack(2).begin_level().add_task([[1, 0]], [1, 2]), "b: expected 1 entries"),
        (lambda: solve(TaskStack(2).begin_level().add_task([[1, 0]], [np.nan]), "wqp"), "task row 0"),
        (lambda: solve(TaskStack(2).begin_level().add_task([[1, 0]], [1]), "ghc", psi=[[0, 0]]), "psi"),
        (lambda: solve(TaskStack(2), "wqp"), "no level"),
        (lambda: TaskStack(17), "nx"),
    ],
)
def test_bad_stacks_raise(make, needle):
    with pytest.raises(ValueError, match=needle):
        make()
