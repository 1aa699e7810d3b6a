#!/usr/bin/env bash
# Where do a control step's instructions go? Runs the (already built) firmware under QEMU with
# one instruction per translation block and prints, per algorithm, the average number of
# instructions executed per measured step in each function (exclusive counts), or with
# `--lines` in each source line of this repository: every executed address is attributed to
# the innermost inlined frame that is in the repository's own sources (llvm-symbolizer), so
# that a loop inlined from `core` counts for the kernel line that called it.
#
#   profile-qemu.sh [--lines] [ELF [CYCLES]]   (defaults: target/.../release/wbc-firmware, 200)
#
# Slow-ish (QEMU logs every instruction into a pipe): about a minute.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
lines=0
if [[ "${1:-}" == "--lines" ]]; then
    lines=1
    shift
fi
elf="${1:-${CARGO_TARGET_DIR:-$here/target}/thumbv7em-none-eabihf/release/wbc-firmware}"
cycles="${2:-200}"
demangle="$(command -v llvm-cxxfilt || command -v c++filt || echo cat)"
if [[ "$lines" == 1 ]] && ! command -v llvm-symbolizer >/dev/null; then
    echo "profile-qemu.sh: --lines needs llvm-symbolizer (apt-get install -y llvm)" >&2
    exit 1
fi
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
mkfifo "$tmp/trace"
# Per algorithm, executed instructions per function (or, with --lines, per address: the
# trace line's second bracketed field).
awk -v cycles="$cycles" -v lines="$lines" '
/^Trace/ { s = $5
    if (!inside && s ~ /12wbc_firmware12control_step/ && prev ~ /12wbc_firmware3run/) { inside = 1; n++ }
    else if (inside && s ~ /12wbc_firmware3run/) { inside = 0 }
    if (inside) {
        a = (n <= cycles) ? "wqp" : "hqp_nullspace"
        if (lines) { split($4, f, "/"); k = f[2] } else { k = s }
        c[a " " k]++; tot[a]++
    }
    prev = s }
END { for (k in c) print c[k], k; for (a in tot) print tot[a], a, "TOTAL" }' "$tmp/trace" >"$tmp/raw" &
awk_pid=$!
timeout 900 qemu-system-arm -M mps2-an386 -cpu cortex-m4 -nographic -monitor none -serial none \
    -semihosting-config enable=on,target=native -icount shift=10 -singlestep -d exec,nochain \
    -D "$tmp/trace" -kernel "$elf" >/dev/null || true
wait "$awk_pid"
if [[ "$lines" == 0 ]]; then
    sort -k2,2 -k1,1rn "$tmp/raw" | "$demangle" |
        awk -v cycles="$cycles" '{ v = $1 / cycles; if (v >= 50) printf "%-14s %8.0f  %s\n", $2, v, $3 }' |
        sed -E 's/::h[0-9a-f]{16}$//; s/\$LT\$/</g; s/\$GT\$/>/g; s/\$C\$/,/g; s/\$u20\$/ /g'
    exit 0
fi
# --lines: symbolize every address once (its inlined frames' file:line:column, innermost
# first, a blank line after each address), keep the first frame in the repository with a line
# number other than 0 (else the innermost), and sum the counts per algorithm and file:line.
grep -v TOTAL "$tmp/raw" | awk '{ print "0x" $3 }' | sort -u >"$tmp/pcs"
llvm-symbolizer --obj="$elf" --inlining --functions=none <"$tmp/pcs" >"$tmp/sym"
awk -v root="$root/" -v cycles="$cycles" '
FILENAME == ARGV[1] { pcs[++npcs] = $1; next }
FILENAME == ARGV[2] {
    if ($0 == "") { j++; loc[pcs[j]] = (pick != "" ? pick : first); pick = ""; first = ""; next }
    if (first == "") first = $0
    if (pick == "" && index($0, root) == 1 && $0 !~ /:0:[0-9]+$/) pick = $0
    next
}
{
    if ($3 == "TOTAL") { printf "%-14s %8.0f  TOTAL\n", $2, $1 / cycles; next }
    l = loc["0x" $3]; sub(/:[0-9]+$/, "", l)
    if (index(l, root) == 1) l = substr(l, length(root) + 1)
    sum[$2 " " l] += $1
}
END { for (k in sum) { split(k, p, " "); v = sum[k] / cycles; if (v >= 20) printf "%-14s %8.0f  %s\n", p[1], v, p[2] } }' \
    "$tmp/pcs" "$tmp/sym" "$tmp/raw" | sort -k1,1 -k2,2rn
