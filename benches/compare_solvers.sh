#!/usr/bin/env bash
# Issue 11: times the wbc kernel side by side with DAQP, quadprog, Clarabel, OSQP, ProxQP and
# PIQP on the benchmark families (the problems of benches/qp.rs, written by `wbc qp gen`), cold
# and warm, interleaved, checks that the answers agree, and prints one markdown table per
# family and mode (also written to target/compare/summary.md).
#
#   bash benches/compare_solvers.sh [--quick] [compare_solvers.py options]
#   bash benches/compare_solvers.sh --arm [--quick]   (the arm's WQP QP of every cycle, paper
#        form and reduced, and the kernel's whole WQP step; target/compare/arm-summary.md)
#
# Creates its own Python venv in target/bench-venv (python3 -m venv; PYTHON picks the
# interpreter) and pip-installs daqp quadprog clarabel osqp proxsuite piqp numpy scipy there,
# one at a time: a package without a wheel for this machine is reported and left out, and the
# comparison runs without it (numpy and scipy are required). Builds the release `wbc`
# (CARGO_TARGET_DIR is honoured), then benches/compare_solvers.py does the rest; its docstring
# says exactly what is timed for each solver. --quick is a smoke run (3 rounds, 8 cold
# problems, 2 sequences of 8 steps); a full run takes a few minutes. Timing: not for CI.
set -euo pipefail
cd "$(dirname "$0")/.."

venv=target/bench-venv
python="${PYTHON:-python3}"
target="${CARGO_TARGET_DIR:-target}"

if [ ! -x "$venv/bin/python" ]; then
    "$python" -m venv "$venv"
fi
pyver="$("$venv/bin/python" -c 'import platform; print(platform.python_version())')"
for pkg in numpy scipy daqp quadprog clarabel osqp proxsuite piqp; do
    if ! "$venv/bin/pip" install --quiet --disable-pip-version-check --only-binary=:all: \
        "$pkg"; then
        case "$pkg" in
            numpy | scipy)
                echo "compare_solvers.sh: cannot install $pkg for Python $pyver (required)" >&2
                exit 1
                ;;
        esac
        echo "compare_solvers.sh: no installable wheel of $pkg for Python $pyver on" \
            "$(uname -m); continuing without it"
    fi
done

cargo build --release --quiet -p wbc-host --bin wbc
"$venv/bin/python" benches/compare_solvers.py --wbc "$target/release/wbc" "$@"
