#!/usr/bin/env bash
# Issue 13: the per-call overhead of the Python binding. One 4-variable QP (equality, rows,
# bounds), solved by `wbc.qp.solve` from Python next to the time the same solve takes inside
# Rust (the binding's own clock around fill + solve, `Result.solve_time_us`), and next to DAQP's
# and quadprog's Python calls on the same QP, interleaved in one run (benches/python_overhead.py
# says what each number is). Timing: not for CI.
#
#   bash benches/python_overhead.sh
#
# Creates its own venv in target/bench-py-venv, installs maturin, numpy, daqp and quadprog
# from PyPI there, builds the wbc wheel (wbc-py) and installs it.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/bench-py-venv
[ -x "$venv/bin/python" ] || "${PYTHON:-python3}" -m venv "$venv"
"$venv/bin/pip" install --quiet --disable-pip-version-check "maturin>=1.5,<2" numpy daqp quadprog
(cd wbc-py && "../$venv/bin/maturin" build --release --quiet --out ../target/bench-py-wheels)
"$venv/bin/pip" install --quiet --disable-pip-version-check --force-reinstall --no-deps \
    target/bench-py-wheels/wbc-*.whl
"$venv/bin/python" benches/python_overhead.py "$@"
