"""wbc.sim against `wbc sim`: Table 2 from Python equals the command's summaries (every
field but the wall-clock timing), and the trajectory's columns have the documented shapes."""

import json
import subprocess

import numpy as np
import pytest

import wbc

FIXED = ["wqp1", "wqp2", "hqp-original", "hqp-nullspace", "ghc", "rhp", "no-priority"]


def without_timing(s):
    return {k: v for k, v in s.items() if k != "timing"}


def test_table2_equals_the_cli(wbc_bin, tmp_path):
    subprocess.run(
        [wbc_bin, "sim", "--scenario", "fixed", "--all", "--out", str(tmp_path)],
        check=True, capture_output=True,
    )
    for algo in FIXED:
        cli = json.loads((tmp_path / algo / "summary.json").read_text())
        py = wbc.sim.run("fixed", algo)
        assert without_timing(py.summary) == without_timing(cli), algo


def test_columns_and_a_transition_run():
    r = wbc.sim.run("transition", "ghc", steps=500)
    assert r["q"].shape == (501, 4) and r["tau"].shape == (501, 4)
    assert r["tcp"].shape == (501, 3) and r["t"].shape == (501,)
    assert np.all(np.isfinite(r["q"]))
    assert r.summary["cycles"] == 500 and r.summary["algo"] == "ghc"
    assert set(r["status"][:-1]) == {"optimal"}
    assert r["alpha"].max() <= 1.0 and r["alpha"].min() >= 0.0


@pytest.mark.parametrize(
    "args, needle",
    [(("sideways", "ghc"), "scenario"), (("fixed", "rhp1"), "algo"), (("fixed", "nope"), "algo")],
)
def test_unknown_names_raise(args, needle):
    with pytest.raises(ValueError, match=needle):
        wbc.sim.run(*args)


def test_the_reach_equals_the_cli(root, wbc_bin, tmp_path):
    urdf = root / "examples" / "robots" / "panda.urdf"
    subprocess.run(
        [wbc_bin, "sim", "--scenario", "reach", "--robot", str(urdf), "--tip", "panda_hand_tcp",
         "--algo", "hqp-nullspace", "--steps", "300", "--out", str(tmp_path)],
        check=True, capture_output=True,
    )
    cli = json.loads(next(tmp_path.rglob("summary.json")).read_text())
    py = wbc.sim.run("reach", "hqp-nullspace", steps=300, robot=urdf, tip="panda_hand_tcp")
    strip = lambda s: {k: v for k, v in s.items() if k != "mean_step_us"}
    assert strip(py.summary) == strip(cli)
    assert py["q"].shape == (301, 7) and py["tip"].shape == (301, 3)
    with pytest.raises(ValueError, match="robot/tip"):
        wbc.sim.run("reach", "wqp")
    with pytest.raises(ValueError, match="algo"):
        wbc.sim.run("reach", "ghc", robot=urdf, tip="panda_hand_tcp")


def test_a_simulation_releases_the_gil():
    # While one thread is inside the native simulation, the main thread keeps running Python.
    # Were the GIL held for the call (~0.1 s or more), the main thread could not run a single
    # bytecode until it returned: `ticks` would stay at (almost) zero.
    import threading

    inside = threading.Event()
    done = threading.Event()

    def work():
        inside.set()
        wbc.sim.run("fixed", "rhp")
        done.set()

    t = threading.Thread(target=work)
    t.start()
    inside.wait()
    ticks = 0
    while not done.is_set():
        ticks += 1
    t.join()
    assert ticks > 1000, ticks
