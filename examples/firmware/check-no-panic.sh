#!/usr/bin/env bash
# Can the kernel's solve path still panic on the Cortex-M4F?
#
# 1. Links the `nopanic` binary (the firmware's control loop, WQP-1 and HQP-nullspace steps
#    plus the plant's forward dynamics, no logging) with a panic handler that calls a symbol
#    that does not exist (feature check-no-panic). The link succeeds only if the optimiser
#    proved every panic unreachable.
# 2. If the link fails, builds the same binary with an ordinary handler (feature panic-audit)
#    and lists every call into core's panic machinery with its source location, inlined
#    frames included (llvm-objdump and llvm-symbolizer, any version, are needed for this).
#
#   check-no-panic.sh [--report]
#
# Exit status: 0 no reachable panic; 1 panics remain (listed); 2 a build error of another
# kind; 3 panics remain but llvm-objdump/llvm-symbolizer are missing to list them.
# --report (CI): the same checks and output, but remaining panics are not an error: exit 0
# whether or not the link test passes (2 and 3 stay errors). The last line is always
# `panic_sites N` (N = 0 when the link test passes, -1 when the sites could not be counted).
# Environment: WBC_FIRMWARE_PROFILE (default release), WBC_BUILD_TIMEOUT (3000 s).
set -euo pipefail

report=0
case "${1:-}" in
    --report) report=1 ;;
    "") ;;
    *) echo "usage: check-no-panic.sh [--report]" >&2; exit 2 ;;
esac
# Exit status when panics remain reachable.
remaining=$((report ? 0 : 1))

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$here"
profile="${WBC_FIRMWARE_PROFILE:-release}"
build_timeout="${WBC_BUILD_TIMEOUT:-3000}"
out="$here/target/check-no-panic-$profile.txt"
mkdir -p "$here/target"

set +e
timeout "$build_timeout" cargo build --locked --profile "$profile" --bin nopanic \
    --features check-no-panic >"$out" 2>&1
rc=$?
set -e
if [ "$rc" -eq 0 ]; then
    echo "check-no-panic: OK ($profile): no panic is reachable from the control loop"
    echo "panic_sites 0"
    exit 0
fi
if ! grep -q "wbc_firmware_panic_is_reachable" "$out"; then
    cat "$out" >&2
    echo "check-no-panic: the build failed for another reason (see above)" >&2
    exit 2
fi
echo "check-no-panic: FAILED ($profile): the link needs the panic handler, some panic is reachable"

find_tool() {
    local t
    for t in "$1" $(compgen -c "$1-" | sort -t- -k3 -n -r | uniq); do
        if command -v "$t" >/dev/null 2>&1; then echo "$t"; return 0; fi
    done
    return 1
}
objdump="$(find_tool llvm-objdump || true)"
symbolizer="$(find_tool llvm-symbolizer || true)"
if [ -z "$objdump" ] || [ -z "$symbolizer" ]; then
    echo "check-no-panic: install llvm (llvm-objdump, llvm-symbolizer) to list the sites" >&2
    echo "panic_sites -1"
    exit 3
fi

timeout "$build_timeout" cargo build --locked --profile "$profile" --bin nopanic \
    --features panic-audit >&2
elf="${CARGO_TARGET_DIR:-$here/target}/thumbv7em-none-eabihf/$profile/nopanic"
dis="$here/target/nopanic-$profile.dis"
"$objdump" -d --no-show-raw-insn "$elf" >"$dis"

# Every branch into core::panicking / slice indexing failures / unwrap failures, with the
# function it is in.
awk '
/^[0-9a-f]+ <.*>:$/ && $2 !~ /^<\$/ { fn = $2 }
/\t(bl|b|blx)(\.w)?\t/ && /<[^>]*4core(9panicking|5slice5index|6option|6result|4cell|3fmt)[^>]*>/ && fn !~ /4core(9panicking|5slice5index)/ {
    addr = $1; sub(":", "", addr)
    match($0, /<[^>]*>/); target = substr($0, RSTART + 1, RLENGTH - 2)
    print "0x" addr, fn, target
}' "$dis" >"$dis.sites"

n="$(wc -l <"$dis.sites")"
report="$here/target/check-no-panic-$profile.sites"
: >"$report"
while read -r addr fn target; do
    kind="$(echo "$target" | sed -E 's/.*[0-9]([a-z_]+)$/\1/')"
    frames="$("$symbolizer" --obj="$elf" --inlining --demangle "$addr" | awk 'NF')"
    {
        echo "--- $addr -> $kind"
        echo "$frames" | sed 's/^/      /'
    } >>"$report"
    # The innermost frame in the kernel (or this crate) with a known line, else any.
    loc="$(echo "$frames" | awk -F: '
        NR % 2 == 0 && $0 ~ /(wbc-kernel|firmware)\/src\// {
            sub(".*/wbc-kernel/", "wbc-kernel/", $1); sub(".*/examples/firmware/", "examples/firmware/", $1)
            l = $1 ":" $2
            if ($2 != "0" && best == "") best = l
            if (any == "") any = l
        }
        NR % 2 == 1 && fn == "" && $0 ~ /wbc_kernel::/ { fn = $0; sub(/::h[0-9a-f]+$/, "", fn); gsub(/\$LT\$.*\$GT\$/, "<..>", fn) }
        END { print (best != "" ? best : (any != "" ? any " (line unknown)" : (fn != "" ? "in " fn " (no kernel line)" : "outside the kernel"))) }')"
    echo "$loc $kind"
done <"$dis.sites" | sort | uniq -c | sort -k2 >"$report.summary"

echo "check-no-panic: $n call sites into the panic machinery; innermost kernel location, kind, count:"
awk '{ c = $1; k = $NF; $1 = ""; $NF = ""; sub(/^ +/, ""); sub(/ +$/, ""); printf "  %-52s %-20s x%d\n", $0, k, c }' "$report.summary"
echo "check-no-panic: inlined frames of every site in $report"
echo "panic_sites $n"
exit "$remaining"
