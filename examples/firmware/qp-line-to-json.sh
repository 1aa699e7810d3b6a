#!/usr/bin/env bash
# Turns a QP logged by the firmware back into the QP exchange format (shared spec
# qp-json.md), for `wbc qp solve`:
#
#   qp-line-to-json.sh LOG [ALGO [CYCLE [LEVEL]]] > qp.json
#   cargo run -p wbc-host --bin wbc -- qp solve qp.json --solver both
#
# LOG is the decoded defmt log (run-qemu.sh writes target/firmware.log); ALGO is wqp
# (default) or hqp_nullspace, CYCLE and LEVEL default to 0. The line format is
#
#   qp ALGO cycle K level L n N m M H <N*N> f <N> A <M*N> bl <M> bu <M> lb <N> ub <N>
#
# (row-major, numbers as defmt prints f32: shortest round-trip decimal, `inf`/`-inf` for an
# unbounded side, which becomes null). Every f32 converts exactly to the JSON double.
set -euo pipefail

if [ $# -lt 1 ] || [ $# -gt 4 ]; then
    echo "usage: $0 LOG [ALGO [CYCLE [LEVEL]]]" >&2
    exit 2
fi
log="$1"
algo="${2:-wqp}"
cycle="${3:-0}"
level="${4:-0}"

awk -v algo="$algo" -v cycle="$cycle" -v level="$level" '
function fail(msg) { print "qp-line-to-json.sh: " msg > "/dev/stderr"; bad = 1; exit 2 }
function num(s, bound) {
    if (s == "inf" || s == "-inf") {
        if (!bound) fail("infinite entry in H, f or A")
        return "null"
    }
    if (s !~ /^-?[0-9]+(\.[0-9]+)?([eE][-+]?[0-9]+)?$/) fail("not a number: " s)
    return s
}
function vec(name, len, bound,    out, i) {
    if ($(p) != name) fail("expected section " name " at field " p)
    p++
    out = "["
    for (i = 0; i < len; i++) { out = out (i ? ", " : "") num($(p), bound); p++ }
    return out "]"
}
function mat(name, rows, cols,    out, r, c) {
    if ($(p) != name) fail("expected section " name " at field " p)
    p++
    out = "["
    for (r = 0; r < rows; r++) {
        out = out (r ? ", " : "") "["
        for (c = 0; c < cols; c++) { out = out (c ? ", " : "") num($(p), 0); p++ }
        out = out "]"
    }
    return out "]"
}
$1 == "qp" && $2 == algo && $3 == "cycle" && $4 == cycle && $5 == "level" && $6 == level {
    if ($7 != "n" || $9 != "m") fail("malformed qp line")
    n = $8 + 0; m = $10 + 0; p = 11
    H = mat("H", n, n); f = vec("f", n, 0); A = mat("A", m, n)
    bl = vec("bl", m, 1); bu = vec("bu", m, 1); lb = vec("lb", n, 1); ub = vec("ub", n, 1)
    if (p != NF + 1) fail("trailing fields")
    printf "{\"name\": \"firmware %s cycle %s level %s\", \"n\": %d, \"H\": %s, \"f\": %s", algo, cycle, level, n, H, f
    if (m > 0) printf ", \"A\": %s, \"bl\": %s, \"bu\": %s", A, bl, bu
    printf ", \"lb\": %s, \"ub\": %s}\n", lb, ub
    found = 1
    exit 0
}
END {
    if (bad) exit 2
    if (!found) { print "qp-line-to-json.sh: no qp line for " algo " cycle " cycle " level " level > "/dev/stderr"; exit 1 }
}' "$log"
