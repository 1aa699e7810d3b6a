#!/usr/bin/env bash
# Executed instructions per solve of benches/qp.rs's families (examples/qp_instructions.rs under
# callgrind: deterministic, unlike time on this shared machine), at this revision and, given
# BASE, at that git revision too, side by side with the ratio. Modes: cold (`solve`), warm
# (`solve_warm` along the drifting sequences), update (`solve_update` along them).
#
#   bash benches/qp_instructions.sh [BASE]
#
# Needs valgrind (`apt-get install -y valgrind`). BASE is checked out in a git worktree under
# target/, this revision's example copied into it (it uses only the solver's public API and
# wbc-host's generators), and built with its own target folder. Counts are of `solve_all`
# only (problem generation and conversion excluded). x86-64 instructions, not time: SIMD and
# division latency make the two differ; the Cortex-M4F counts are examples/firmware/run-qemu.sh's.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
base="${1:-}"
command -v valgrind >/dev/null || { echo "qp_instructions.sh: valgrind not found (apt-get install -y valgrind)" >&2; exit 1; }
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

# build DIR TARGET_DIR: the example's binary path on stdout.
build() {
    (cd "$1" && CARGO_TARGET_DIR="$2" cargo build -q --release --example qp_instructions) >&2 ||
        return 1
    echo "$2/release/examples/qp_instructions"
}

# count BIN FAMILY MODE: instructions per solve.
count() {
    local out solves ir
    out="$(valgrind --tool=callgrind --callgrind-out-file="$tmp/cg" --collect-atstart=no \
        --toggle-collect='*solve_all*' "$1" "$2" "$3" 2>"$tmp/err")" || {
        echo "qp_instructions.sh: $2 $3 failed: $out" >&2; exit 1; }
    solves="$(sed -E 's/^solves ([0-9]+).*/\1/' <<<"$out")"
    ir="$(grep -o 'Collected : [0-9]*' "$tmp/err" | grep -o '[0-9]*$')"
    echo $((ir / solves))
}

now_bin="$(build "$here" "$here/target/qp-instructions")"
if [[ -n "$base" ]]; then
    rev="$(git -C "$here" rev-parse --short "$base")"
    wt="$here/target/qp-instructions-base"
    git -C "$here" worktree remove --force "$wt" 2>/dev/null || rm -rf "$wt"
    git -C "$here" worktree add -f --detach "$wt" "$rev" >/dev/null 2>&1
    cp "$here/examples/qp_instructions.rs" "$wt/examples/"
    # A base before `solve_update` has only `solve_warm` for a sequence: its `update` column is
    # its `warm` (what a sequence cost there).
    if ! grep -q "pub fn solve_update" "$wt/wbc-kernel/src/qp/solver.rs"; then
        sed -i 's/solver\.solve_update(/solver.solve_warm(/' "$wt/examples/qp_instructions.rs"
    fi
    base_bin="$(build "$wt" "$here/target/qp-instructions-base-target")"
fi
now="$(git -C "$here" rev-parse --short HEAD)$(git -C "$here" diff --quiet HEAD -- . || echo '+changes')"
if [[ -n "$base" ]]; then
    echo "| family | mode | $rev | $now | ratio |"
    echo "|---|---|---|---|---|"
else
    echo "| family | mode | $now |"
    echo "|---|---|---|"
fi
for fam in n8_f64 n8_f32 n40_f64; do
    for mode in cold warm update; do
        b="$(count "$now_bin" "$fam" "$mode")"
        if [[ -n "$base" ]]; then
            a="$(count "$base_bin" "$fam" "$mode")"
            echo "| $fam | $mode | $a | $b | $(awk -v a="$a" -v b="$b" 'BEGIN { printf "%.3f", b / a }') |"
        else
            echo "| $fam | $mode | $b |"
        fi
    done
done
[[ -n "$base" ]] && git -C "$here" worktree remove --force "$wt"
exit 0
