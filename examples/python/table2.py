"""Scenario A from Python: the paper's Table 2 (static errors at t = 10 s) for every algorithm,
and Fig. 6 (the task errors over time) drawn with matplotlib.

    pip install ./wbc-py matplotlib
    python examples/python/table2.py [--out fig6.png]

The numbers are the ones `wbc sim --scenario fixed --all` prints (wbc-py/tests/test_sim.py
asserts that the summaries are equal).
"""

import argparse

import numpy as np

import wbc

ALGOS = ["wqp1", "wqp2", "hqp-original", "hqp-nullspace", "ghc", "rhp", "no-priority"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="fig6_task_errors.png", help="figure file")
    args = ap.parse_args()
    runs = {a: wbc.sim.run("fixed", a) for a in ALGOS}
    print(f"{'algorithm':<16}{'dx (m)':>10}{'dy (m)':>10}{'dtheta':>10}{'||dq||':>10}")
    for a, r in runs.items():
        e = r.summary["static_error"]
        print(f"{a:<16}{e['dx']:>10.3f}{e['dy']:>10.3f}{e['dtheta']:>10.3f}{e['posture_norm']:>10.3f}")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no figure")
        return
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 7))
    for a, r in runs.items():
        err = r["tcp_ref"] - r["tcp"]
        for k, name in enumerate(["x", "y", "theta"]):
            axes[k].plot(r["t"], err[:, k], label=a, lw=1)
            axes[k].set_ylabel(f"e_{name}")
    axes[-1].set_xlabel("t (s)")
    axes[0].legend(fontsize=7, ncol=4)
    fig.suptitle("Scenario A: task errors (the paper's Fig. 6)")
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"figure: {args.out}")


if __name__ == "__main__":
    main()
