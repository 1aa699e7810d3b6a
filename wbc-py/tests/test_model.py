"""wbc.model against `wbc model` (the same chain and the same f64 arithmetic: every number
equal), and its errors."""

import json
import subprocess

import numpy as np
import pytest

import wbc


@pytest.mark.parametrize("robot, tip", [("panda", "panda_hand_tcp"), ("ur5", "tool0")])
def test_model_equals_the_cli(root, wbc_bin, tmp_path, robot, tip):
    urdf = root / "examples" / "robots" / f"{robot}.urdf"
    chain = wbc.model.Chain(str(urdf), tip)
    rng = np.random.default_rng(3)
    states = [(rng.uniform(-2, 2, chain.dof), rng.uniform(-1, 1, chain.dof)) for _ in range(5)]
    path = tmp_path / "states.jsonl"
    path.write_text("".join(json.dumps({"q": list(q), "qd": list(qd)}) + "\n" for q, qd in states))
    res = subprocess.run(
        [wbc_bin, "model", "--urdf", str(urdf), "--tip", tip, "--states", str(path)],
        capture_output=True, text=True, check=True,
    )
    lines = [json.loads(l) for l in res.stdout.splitlines() if l.strip()]
    assert len(lines) == len(states)
    for (q, qd), c in zip(states, lines):
        m = chain.evaluate(q, qd)
        assert c["joint_names"] == chain.joint_names
        assert np.array_equal(m.M, np.array(c["M"]))
        assert np.array_equal(m.bias, np.array(c["bias"]))
        assert np.array_equal(m.tip_position, np.array(c["tip_position"]))
        assert np.array_equal(m.tip_rotation, np.array(c["tip_rotation"]))
        assert np.array_equal(m.jacobian, np.array(c["jacobian"]))
        assert np.array_equal(m.jdot_qd, np.array(c["jdot_qd"]))
        assert m.M.shape == (chain.dof, chain.dof) and m.jacobian.shape == (6, chain.dof)


def test_model_errors_name_the_problem(root):
    urdf = str(root / "examples" / "robots" / "panda.urdf")
    with pytest.raises(ValueError, match="no_such_link"):
        wbc.model.Chain(urdf, "no_such_link")
    with pytest.raises(ValueError):
        wbc.model.Chain(str(root / "README.md"), "x")
    chain = wbc.model.Chain(urdf, "panda_hand_tcp")
    assert chain.dof == 7 and len(chain.limits) == 7
    with pytest.raises(ValueError, match="q: expected 7 entries"):
        chain.evaluate(np.zeros(6), np.zeros(7))
    with pytest.raises(ValueError, match=r"qd\[2\] is not finite"):
        chain.evaluate(np.zeros(7), [0, 0, np.inf, 0, 0, 0, 0])
