#!/usr/bin/env bash
# Judges the wbc kernel (through `wbc qp solve`, cold and --warm), DAQP (its defaults, and
# primal_tol 1e-9), quadprog and Clarabel's Python API on the hard QP classes of issue 10,
# against the answers known by construction, and prints one markdown table (per class and
# solver: correct / total, kinds of wrong answers, median and worst iterations).
#
#   bash benches/hard_classes.sh [DIR]     # DIR defaults to target/hard-classes
#
# Creates its own Python venv in target/bench-venv (python3 -m venv; pip install daqp quadprog
# clarabel numpy), writes the classes with `cargo run --release --example hard_classes --
# --write DIR`, runs `wbc qp solve DIR/CLASS.jsonl --solver kernel` (cold, and --warm) into
# DIR/CLASS.kernel.jsonl and DIR/CLASS.kernel-warm.jsonl, then benches/hard_classes.py judges
# everything with the tolerances of wbc_host::hard_check (written into DIR/CLASS.known.jsonl).
# The answers that are not correct are listed in DIR/failures.txt.
set -euo pipefail
cd "$(dirname "$0")/.."

dir="${1:-target/hard-classes}"
venv=target/bench-venv
python="${PYTHON:-python3}"

if [ ! -x "$venv/bin/python" ]; then
    "$python" -m venv "$venv"
fi
"$venv/bin/pip" install --quiet --disable-pip-version-check daqp quadprog clarabel numpy

cargo build --release --quiet -p wbc-host --bin wbc
cargo build --release --quiet --example hard_classes
rm -rf "$dir"
target/release/examples/hard_classes --write "$dir"

for problems in "$dir"/*.jsonl; do
    case "$problems" in *.known.jsonl) continue ;; esac
    class="${problems%.jsonl}"
    # The exit status says which statuses occurred (3 infeasible, 4 iteration limit, ...):
    # expected here, so it is not an error; a missing or short output is.
    for mode in cold warm; do
        out="$class.kernel.jsonl"
        flags=()
        if [ "$mode" = warm ]; then
            out="$class.kernel-warm.jsonl"
            flags=(--warm)
        fi
        status=0
        target/release/wbc qp solve "$problems" --solver kernel "${flags[@]}" >"$out" || status=$?
        if [ "$(wc -l <"$out")" -ne "$(wc -l <"$problems")" ]; then
            echo "hard_classes.sh: wbc qp solve $problems ($mode) exited $status with" \
                "$(wc -l <"$out") results for $(wc -l <"$problems") problems" >&2
            exit 1
        fi
    done
done

echo "Date: $(date -u +%Y-%m-%dT%H:%MZ); machine: $(nproc) cores (shared), $(uname -m);" \
    "$("$venv/bin/python" --version);" \
    "$("$venv/bin/pip" list --disable-pip-version-check 2>/dev/null |
        awk '$1 ~ /^(daqp|quadprog|clarabel|numpy)$/ {printf "%s %s, ", $1, $2}' |
        sed 's/, $//')"
echo
"$venv/bin/python" benches/hard_classes.py "$dir"
