#!/usr/bin/env bash
# Builds the firmware, runs it under QEMU (mps2-an386, Cortex-M4F) with exact instruction
# counting, decodes its defmt log and prints the measured numbers:
#
#   instructions wqp_step N            largest count of any measured WQP-1 control step
#   instructions wqp_step_median N     median over the cycles
#   instructions wqp_step_first N      the first (cold) step
#   instructions hqp_nullspace_step N  ... the same for HQP-nullspace (4 levels)
#   instructions wqp_qp N              the QP solves' share of a step (largest; _median, _first
#                                      follow; HQP: hqp_nullspace_qp, its level QPs summed)
#   instructions clock_read N          one SysTick read of the QP clock, subtracted from the steps
#   instructions empty_region N        the measuring overhead that was subtracted
#   ticks_per_instruction R            SysTick ticks per instruction (25.6 at -icount shift=10)
#   stack_peak_bytes N                 measured peak stack (painted stack)
#   flash_bytes N / ram_static_bytes N / data_bytes N  from the linker symbols (data: .data,
#                                      whose image is part of the flash)
#   instructions panda_model N         (WBC_FIRMWARE_BIN=panda-model) largest count of one
#                                      model evaluation of the Panda; _median follows; the
#                                      same for its reaches' steps: panda_hqp_step (from
#                                      ready), panda_hqp_limits (inside both buffer zones)
#
# Exits with the firmware's status (0: every step finite and optimal), or 124 on a timeout.
# Installs nothing: needs qemu-system-arm, defmt-print and the thumbv7em-none-eabihf target.
#
# Environment: WBC_FIRMWARE_LOG (decoded log, default target/firmware.log),
# WBC_FIRMWARE_PROFILE (cargo profile, default release), WBC_QEMU_TIMEOUT (seconds, 300),
# WBC_BUILD_TIMEOUT (seconds, 3000), WBC_FIRMWARE_BIN (the binary: wbc-firmware, the arm's
# scenario A, by default; panda-model, the Panda's model evaluations and reaches).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$here"

profile="${WBC_FIRMWARE_PROFILE:-release}"
bin="${WBC_FIRMWARE_BIN:-wbc-firmware}"
log="${WBC_FIRMWARE_LOG:-$here/target/firmware.log}"
qemu_timeout="${WBC_QEMU_TIMEOUT:-300}"
build_timeout="${WBC_BUILD_TIMEOUT:-3000}"
shift_n=10

for tool in cargo qemu-system-arm defmt-print timeout awk; do
    if ! command -v "$tool" >/dev/null 2>&1; then
        echo "run-qemu.sh: '$tool' not found (CI installs qemu-system-arm and defmt-print)" >&2
        exit 127
    fi
done

echo "run-qemu.sh: building ($profile)" >&2
timeout "$build_timeout" cargo build --locked --profile "$profile" --bin "$bin" >&2
elf="${CARGO_TARGET_DIR:-$here/target}/thumbv7em-none-eabihf/$profile/$bin"
[ -f "$elf" ] || { echo "run-qemu.sh: no ELF at $elf" >&2; exit 1; }

mkdir -p "$(dirname "$log")" "$here/target"
raw="$here/target/firmware-$bin-$profile.defmt"

echo "run-qemu.sh: running under QEMU (-icount shift=$shift_n)" >&2
set +e
timeout "$qemu_timeout" qemu-system-arm \
    -M mps2-an386 -cpu cortex-m4 -nographic -monitor none -serial none \
    -semihosting-config enable=on,target=native \
    -icount shift="$shift_n" \
    -kernel "$elf" >"$raw"
fw_status=$?
set -e
if [ "$fw_status" -eq 124 ]; then
    echo "run-qemu.sh: QEMU timed out after ${qemu_timeout}s" >&2
    exit 124
fi

defmt-print -e "$elf" --log-format "{s}" <"$raw" >"$log"
echo "run-qemu.sh: decoded log in $log (firmware status $fw_status)" >&2

# Ticks -> instructions: at -icount shift=10 one instruction takes 1024 ns of virtual time and
# SysTick (25 MHz core clock) ticks every 40 ns: R = 25.6 ticks per instruction. The
# calibration line gives the empty region E and a region of 1000 nops, which must confirm R
# (within the +-1 tick of where the reads fall between instruction boundaries); a step of T
# ticks executed round((T - E) / R) instructions. Inside the step the QP clock is read C
# times (before and after every QP solve; `clock_reads` on the cycle line), each read a
# region of K ticks in the calibration (`clock_read`, E included), so the step without its
# clock is round((T - E - C (K - E)) / R) instructions; its QP solves' share is their summed
# interval Q (`qp_ticks`) less the P ticks (`clock_pair`) that the two reads around each
# solve add to it: round((Q - C/2 P) / R).
awk -v status="$fw_status" '
function median(arr, n,    i, j, t) {
    for (i = 2; i <= n; i++) { t = arr[i]; for (j = i - 1; j >= 1 && arr[j] > t; j--) arr[j + 1] = arr[j]; arr[j + 1] = t }
    return (n % 2) ? arr[(n + 1) / 2] : int((arr[n / 2] + arr[n / 2 + 1]) / 2)
}
$1 == "calib" {
    empty = $3; measured = ($5 - $3) / 1000; ratio = 25.6
    if ($6 != "clock_read" || $8 != "clock_pair") { print "run-qemu.sh: calibration line without clock_read/clock_pair" > "/dev/stderr"; exit 1 }
    clock_read = $7 - $3; clock_pair = $9
    if (measured < 25.59 || measured > 25.61) {
        print "run-qemu.sh: SysTick gives " measured " ticks per instruction, expected 25.6" > "/dev/stderr"; exit 1
    }
}
$1 == "cycle" {
    if (ratio <= 0) { print "run-qemu.sh: no calibration line before the cycles" > "/dev/stderr"; exit 1 }
    if ($15 != "qp_ticks" || $17 != "clock_reads") { print "run-qemu.sh: cycle line without qp_ticks/clock_reads" > "/dev/stderr"; exit 1 }
    a = $3; reads = $18
    ins = int(($10 - empty - reads * clock_read) / ratio + 0.5)
    qp = int(($16 - reads / 2 * clock_pair) / ratio + 0.5)
    cnt[a]++; v[a, cnt[a]] = ins; vq[a, cnt[a]] = qp
    if (!(a in mx) || ins > mx[a]) mx[a] = ins
    if (!(a in mxq) || qp > mxq[a]) mxq[a] = qp
    if (cnt[a] == 1) { first[a] = ins; firstq[a] = qp }
    if (!(a in order)) { order[a] = ++na; names[na] = a }
}
$1 == "model" {
    # model NAME cycle K ticks T ...: one timed model evaluation (no clock inside).
    if (ratio <= 0) { print "run-qemu.sh: no calibration line before the model lines" > "/dev/stderr"; exit 1 }
    a = $2; ins = int(($6 - empty) / ratio + 0.5)
    mcnt[a]++; mv[a, mcnt[a]] = ins
    if (!(a in mmx) || ins > mmx[a]) mmx[a] = ins
    if (!(a in morder)) { morder[a] = ++nm; mnames[nm] = a }
}
$1 == "stack_peak_bytes" { stack = $2 }
$1 == "flash_bytes" { flash = $2; ram = $4; data = $6 }
END {
    if (na == 0 && nm == 0) { print "run-qemu.sh: no cycle or model lines in the log" > "/dev/stderr"; exit 1 }
    printf "ticks_per_instruction %s\n", ratio
    printf "instructions empty_region %d\n", int(empty / ratio + 0.5)
    printf "instructions clock_read %d\n", int(clock_read / ratio + 0.5)
    for (k = 1; k <= na; k++) {
        a = names[k]; n = cnt[a]
        for (i = 1; i <= n; i++) w[i] = v[a, i]
        printf "instructions %s_step %d\n", a, mx[a]
        printf "instructions %s_step_median %d\n", a, median(w, n)
        printf "instructions %s_step_first %d\n", a, first[a]
        for (i = 1; i <= n; i++) w[i] = vq[a, i]
        printf "instructions %s_qp %d\n", a, mxq[a]
        printf "instructions %s_qp_median %d\n", a, median(w, n)
        printf "instructions %s_qp_first %d\n", a, firstq[a]
        printf "cycles %s %d\n", a, n
    }
    for (k = 1; k <= nm; k++) {
        a = mnames[k]; n = mcnt[a]
        for (i = 1; i <= n; i++) w[i] = mv[a, i]
        printf "instructions %s %d\n", a, mmx[a]
        printf "instructions %s_median %d\n", a, median(w, n)
        printf "evaluations %s %d\n", a, n
    }
    if (stack != "") printf "stack_peak_bytes %d\n", stack
    if (flash != "") printf "flash_bytes %d\nram_static_bytes %d\ndata_bytes %d\n", flash, ram, data
    printf "firmware_status %d\n", status
}' "$log"

exit "$fw_status"
