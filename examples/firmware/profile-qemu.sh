#!/usr/bin/env bash
# Where do a control step's instructions go? Runs the (already built) firmware under QEMU with
# one instruction per translation block and prints, per algorithm, the average number of
# instructions executed per measured step in each function (exclusive counts).
#
#   profile-qemu.sh [ELF [CYCLES]]     (defaults: target/.../release/wbc-firmware, 200)
#
# Slow-ish (QEMU logs every instruction into a pipe): about a minute.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
elf="${1:-${CARGO_TARGET_DIR:-$here/target}/thumbv7em-none-eabihf/release/wbc-firmware}"
cycles="${2:-200}"
demangle="$(command -v llvm-cxxfilt || command -v c++filt || echo cat)"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
mkfifo "$tmp/trace"
awk -v cycles="$cycles" '
/^Trace/ { s = $5
    if (!inside && s ~ /12wbc_firmware12control_step/ && prev ~ /12wbc_firmware3run/) { inside = 1; n++ }
    else if (inside && s ~ /12wbc_firmware3run/) { inside = 0 }
    if (inside) { a = (n <= cycles) ? "wqp" : "hqp_nullspace"; c[a " " s]++; tot[a]++ }
    prev = s }
END { for (k in c) print c[k], k; for (a in tot) print tot[a], a, "TOTAL" }' "$tmp/trace" >"$tmp/raw" &
awk_pid=$!
timeout 900 qemu-system-arm -M mps2-an386 -cpu cortex-m4 -nographic -monitor none -serial none \
    -semihosting-config enable=on,target=native -icount shift=10 -singlestep -d exec,nochain \
    -D "$tmp/trace" -kernel "$elf" >/dev/null || true
wait "$awk_pid"
sort -k2,2 -k1,1rn "$tmp/raw" | "$demangle" |
    awk -v cycles="$cycles" '{ v = $1 / cycles; if (v >= 50) printf "%-14s %8.0f  %s\n", $2, v, $3 }' |
    sed -E 's/::h[0-9a-f]{16}$//; s/\$LT\$/</g; s/\$GT\$/>/g; s/\$C\$/,/g; s/\$u20\$/ /g'
