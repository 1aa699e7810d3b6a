//! The Cortex-M4F firmware (`examples/firmware`) under QEMU against the host f32 kernel.
//!
//! Runs `examples/firmware/run-qemu.sh` (build, QEMU `mps2-an386` with `-icount shift=10`,
//! defmt decoding), then checks
//!
//! * every firmware cycle's torques against the host's `ArmController<f32>` on the same
//!   scenario-A cycles with the same f32 plant integration (`wbc_host::sim::arm::run_kernel`);
//! * the exact (icount) instruction counts of the control steps against the ceilings below;
//! * the replay path: the first WQP cycle's QP as logged by the firmware, turned back into the
//!   exchange format by `examples/firmware/qp-line-to-json.sh`, solved on the host by
//!   `wbc qp solve --solver both`, and by the host f32 kernel against the firmware's solution.
//!
//! Needs `qemu-system-arm`, `defmt-print` and the `thumbv7em-none-eabihf` target. Without
//! them the test prints a skip message and passes, unless `WBC_FIRMWARE_TEST=1` (CI), which
//! makes missing tools a failure. `WBC_FIRMWARE_DECODED_LOG=path` checks an existing decoded
//! log (and its `run-qemu.sh` output in `path.summary`) instead of running QEMU.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use wbc_host::sim::arm::{run_kernel, SimOptions};
use wbc_host::sim::scenario::{Algo, ScenarioId};
use wbc_kernel::qp::{QpProblem, QpSolver, Settings, Status};

/// Ceilings asserted on the exact instruction counts (largest measured step over the 200
/// cycles, model and tasks included, the QP clock's reads subtracted; and the QP solves'
/// share of it), set at the values reached plus about 10 %, never above the aim: with rustc
/// 1.95, direct solves that hold violated constraints at their sides (`Reduced::hold`, a
/// closed-form dual active-set pass without drops, in place of declining a direct attempt
/// whose point leaves an interval) make every WQP cycle of the 200 and every HQP level that
/// has no soft rows direct, torque limits and all: WQP-1's step 10 701 and its QP share
/// 2 599, HQP-nullspace's step 18 473 and its level solves 9 188, on the cycles where torque
/// limits bind and are held (WQP's 0-28, HQP's 1-16; the cold first cycle 10 and 33 below);
/// medians 9 288 and 14 216 (QP shares 1 186 and 4 928). The HQP ceiling is its aim, 8 %
/// above the count. (Before: 11 900 / 2 950 and 20 000 / 10 300 over 10 774 / 2 672 and
/// 18 685 / 9 400 at `5fb128c`, whose hold pass worked over whole-length vectors; 16 500 /
/// 6 600 and 28 100 / 14 100 over 15 010 / 6 007 and 25 587 / 12 773 at `58d5ed8`, medians
/// 9 174 and 13 909;
/// 15 300 / 5 700 and 29 600 / 14 300 over 13 840 / 5 124 and 26 802 / 12 988 at
/// `1489e38`; 16 100 / 5 700 and 31 900 / 14 600 over 14 525 / 5 172 and 29 012 / 13 197 at
/// `0ceb632`; 17 500 / 6 900 and 35 300 / 17 800 over 16 660 / 6 213 and 32 871 / 16 163;
/// before the values were first reached, 25 000 and 53 000.) For one compiler the counts are
/// exact and repeat on every run; the toolchain is not pinned, and the margin is for another
/// compiler's code generation. A change to the kernel that costs more than that fails here.
const WQP_STEP_CEILING: u64 = 11_800;
const HQP_STEP_CEILING: u64 = 20_000;
const WQP_QP_CEILING: u64 = 2_860;
const HQP_QP_CEILING: u64 = 10_100;
/// The aims of issue 11 (speed; the M4F budgets): asserted on the median step; on the worst
/// (a cycle where torque limits bind) met by HQP-nullspace (its ceiling), not yet by WQP
/// (reported, and asserted only with `WBC_FIRMWARE_STRICT=1`).
const WQP_STEP_AIM: u64 = 10_000;
const HQP_STEP_AIM: u64 = 20_000;
/// Flash and RAM (static + peak stack) ceilings in bytes, and the aims. RAM meets its aim
/// (measured 11 972 B static, the controller in `.bss`, + 3 052 B peak stack), so the aim is
/// the ceiling. Flash meets its aim at `release-size` (63 312 B, asserted by
/// `firmware_release_size_fits_the_flash_aim`), not at `opt-level 3` (140 028 B: the
/// controllers' short inner products are one sequential sum, which `opt-level 3` unrolls at
/// each of its inlined sites, for 5-6 % fewer instructions per arm step, and the direct
/// solves' fixed-length loops are unrolled too; `sin_cos_f32`'s own reduction beyond 8192 rad
/// instead of libm's, which linked 6.4 KB of soft-float `f64`, took 9.4 KB off); the ceiling
/// is about 10 % above, for another compiler's code generation.
const FLASH_CEILING: u64 = 152 * 1024;
/// `.data` (initialised statics, whose image is in flash): the firmware's few scalars; the
/// ~10 KB controller must be in `.bss` (measured 0 B of `.data` with it there).
const DATA_CEILING: u64 = 256;
const RAM_CEILING: u64 = 16 * 1024;
const FLASH_AIM: u64 = 64 * 1024;
const RAM_AIM: u64 = 16 * 1024;

/// Torque agreement, per cycle and joint: the firmware's torques are **bit-identical** to the
/// host's, and the assertion is exact.
///
/// Same source, same f32 arithmetic on both sides: IEEE-754 single, no fused multiply-add on
/// either (Rust does not contract), correctly rounded square roots on both (`vsqrt.f32` on the
/// M4F, libm's on the host), the kernel's own `sin_cos_f32` and inline `larger`/`smaller`
/// (before the kernel had them, libm's `sincosf` evaluated in f64 and `fmaxf`/`fminf`, whose
/// result for `+0.0`/`-0.0` IEEE leaves open, made builds differ by up to 1.1e-4 N m). Any
/// difference now is a portability bug of the kernel. `TAU_ATOL + TAU_RTOL |tau|` is a coarse
/// per-cycle bound checked first, so that a gross difference is reported at its cycle.
const TAU_ATOL: f64 = 1e-3;
const TAU_RTOL: f64 = 1e-4;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn tool_ok(cmd: &str, arg: &str) -> bool {
    Command::new(cmd)
        .arg(arg)
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false)
}

fn thumb_target_installed() -> bool {
    Command::new("rustc")
        .args(["--print", "sysroot"])
        .output()
        .ok()
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| {
            Path::new(s.trim())
                .join("lib/rustlib/thumbv7em-none-eabihf")
                .is_dir()
        })
        .unwrap_or(false)
}

/// One `cycle` line of the decoded log.
#[derive(Clone, Debug)]
struct Cycle {
    k: usize,
    tau: [f32; 4],
    ticks: u64,
    status: String,
    /// Ticks inside the step's QP solves (the clock's reads included).
    qp_ticks: u64,
    /// Reads of the QP clock during the step (two per QP solve).
    clock_reads: u64,
}

fn parse_f32(s: &str) -> f32 {
    match s {
        "inf" => f32::INFINITY,
        "-inf" => f32::NEG_INFINITY,
        _ => s
            .parse()
            .unwrap_or_else(|e| panic!("bad number {s:?}: {e}")),
    }
}

fn parse_cycles(log: &str) -> BTreeMap<String, Vec<Cycle>> {
    let mut out: BTreeMap<String, Vec<Cycle>> = BTreeMap::new();
    for line in log.lines() {
        let t: Vec<&str> = line.split_whitespace().collect();
        if t.first() != Some(&"cycle") {
            continue;
        }
        // cycle K ALGO tau T0 T1 T2 T3 ticks N status S iters I qp_ticks Q clock_reads C
        assert!(
            t.len() >= 18
                && t[3] == "tau"
                && t[8] == "ticks"
                && t[14] == "qp_ticks"
                && t[16] == "clock_reads",
            "bad line {line:?}"
        );
        out.entry(t[2].to_string()).or_default().push(Cycle {
            k: t[1].parse().expect("cycle index"),
            tau: [
                parse_f32(t[4]),
                parse_f32(t[5]),
                parse_f32(t[6]),
                parse_f32(t[7]),
            ],
            ticks: t[9].parse().expect("ticks"),
            status: t[11].to_string(),
            qp_ticks: t[15].parse().expect("qp_ticks"),
            clock_reads: t[17].parse().expect("clock_reads"),
        });
    }
    out
}

/// `key value` lines of run-qemu.sh's output (`instructions NAME N` keyed as `NAME`).
fn parse_summary(text: &str) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    for line in text.lines() {
        let t: Vec<&str> = line.split_whitespace().collect();
        match t.as_slice() {
            ["instructions", name, v] => {
                m.insert(name.to_string(), v.to_string());
            }
            [key, v] => {
                m.insert(key.to_string(), v.to_string());
            }
            _ => {}
        }
    }
    m
}

/// A `qp ALGO cycle K level L n N m M H .. f .. A .. bl .. bu .. lb .. ub ..` line.
struct QpLine {
    n: usize,
    m: usize,
    h: Vec<f32>,
    f: Vec<f32>,
    a: Vec<f32>,
    bl: Vec<f32>,
    bu: Vec<f32>,
    lb: Vec<f32>,
    ub: Vec<f32>,
}

fn parse_qp_line(line: &str) -> QpLine {
    let t: Vec<&str> = line.split_whitespace().collect();
    assert!(
        t.len() > 9 && t[0] == "qp" && t[6] == "n" && t[8] == "m",
        "bad qp line"
    );
    let n: usize = t[7].parse().expect("n");
    let m: usize = t[9].parse().expect("m");
    let mut it = t[10..].iter();
    let mut section = |name: &str, len: usize| -> Vec<f32> {
        assert_eq!(
            it.next().copied(),
            Some(name),
            "qp line: expected section {name}"
        );
        (0..len)
            .map(|_| parse_f32(it.next().expect("qp line too short")))
            .collect()
    };
    let q = QpLine {
        n,
        m,
        h: section("H", n * n),
        f: section("f", n),
        a: section("A", m * n),
        bl: section("bl", m),
        bu: section("bu", m),
        lb: section("lb", n),
        ub: section("ub", n),
    };
    assert!(it.next().is_none(), "qp line: trailing tokens");
    q
}

fn kernel_problem(q: &QpLine) -> QpProblem<f32, 8, 16> {
    let mut p = QpProblem::<f32, 8, 16>::new(q.n, q.m).expect("capacity");
    for i in 0..q.n {
        for j in 0..q.n {
            p.hessian_mut()[(i, j)] = q.h[i * q.n + j];
        }
        p.linear_mut()[i] = q.f[i];
        p.set_var_bounds(i, q.lb[i], q.ub[i]).expect("bounds");
    }
    for r in 0..q.m {
        p.set_row(r, &q.a[r * q.n..(r + 1) * q.n], q.bl[r], q.bu[r])
            .expect("row");
    }
    p
}

/// Runs run-qemu.sh at the cargo profile `profile` (or reads the decoded log named by the
/// environment variable `log_var`); returns (decoded log, summary, path of the decoded log).
fn firmware_output(profile: &str, log_var: &str) -> Option<(String, String, PathBuf)> {
    firmware_output_bin("wbc-firmware", profile, log_var)
}

/// [`firmware_output`] for the firmware binary `bin` (`WBC_FIRMWARE_BIN` of run-qemu.sh).
fn firmware_output_bin(
    bin: &str,
    profile: &str,
    log_var: &str,
) -> Option<(String, String, PathBuf)> {
    if let Ok(path) = std::env::var(log_var) {
        let log = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("read {log_var}: {e}"));
        let summary = std::fs::read_to_string(format!("{path}.summary")).unwrap_or_default();
        return Some((log, summary, PathBuf::from(path)));
    }
    let required = std::env::var("WBC_FIRMWARE_TEST").is_ok_and(|v| v == "1");
    let missing: Vec<&str> = [
        ("qemu-system-arm", tool_ok("qemu-system-arm", "--version")),
        ("defmt-print", tool_ok("defmt-print", "--version")),
        ("thumbv7em-none-eabihf target", thumb_target_installed()),
    ]
    .into_iter()
    .filter(|(_, ok)| !ok)
    .map(|(name, _)| name)
    .collect();
    if !missing.is_empty() {
        assert!(
            !required,
            "WBC_FIRMWARE_TEST=1 but missing: {}",
            missing.join(", ")
        );
        eprintln!(
            "firmware_qemu: SKIPPED (missing {}; set WBC_FIRMWARE_TEST=1 to require it)",
            missing.join(", ")
        );
        return None;
    }
    let dir = root().join("target").join("firmware-test");
    std::fs::create_dir_all(&dir).expect("mkdir");
    let stem = if bin == "wbc-firmware" {
        format!("firmware-{profile}")
    } else {
        format!("{bin}-{profile}")
    };
    let log_path = dir.join(format!("{stem}.log"));
    let out = Command::new("bash")
        .arg(root().join("examples/firmware/run-qemu.sh"))
        .env("WBC_FIRMWARE_LOG", &log_path)
        .env("WBC_FIRMWARE_PROFILE", profile)
        .env("WBC_FIRMWARE_BIN", bin)
        .output()
        .expect("run run-qemu.sh");
    let summary = String::from_utf8_lossy(&out.stdout).into_owned();
    eprintln!("{}", String::from_utf8_lossy(&out.stderr));
    eprintln!("{summary}");
    assert!(
        out.status.success(),
        "run-qemu.sh failed with {:?}",
        out.status
    );
    let log = std::fs::read_to_string(&log_path).expect("decoded log");
    std::fs::write(dir.join(format!("{stem}.log.summary")), &summary).expect("write summary");
    Some((log, summary, log_path))
}

/// The number after `key` on the first log line that has it.
fn log_value(log: &str, key: &str) -> u64 {
    log.lines()
        .find_map(|l| {
            let t: Vec<&str> = l.split_whitespace().collect();
            let i = t.iter().position(|w| *w == key)?;
            t.get(i + 1)?.parse().ok()
        })
        .unwrap_or_else(|| panic!("no {key} in the log"))
}

/// The profile the README recommends where flash is tight, `release-size` (`opt-level "s"`):
/// every step finite and optimal (the firmware's exit status), flash within the 64 KiB aim,
/// RAM within its ceiling, `.data` empty of the controller. (The torques and counts are
/// checked at `release` by the other test; `WBC_FIRMWARE_SIZE_DECODED_LOG=path` checks an
/// existing decoded log.)
#[test]
fn firmware_release_size_fits_the_flash_aim() {
    let Some((log, _, _)) = firmware_output("release-size", "WBC_FIRMWARE_SIZE_DECODED_LOG") else {
        return;
    };
    let (flash, data) = (
        log_value(&log, "flash_bytes"),
        log_value(&log, "data_bytes"),
    );
    let ram = log_value(&log, "ram_static_bytes") + log_value(&log, "stack_peak_bytes");
    eprintln!("firmware_qemu: release-size flash {flash} B (aim {FLASH_AIM}), .data {data} B, RAM {ram} B");
    assert!(
        flash <= FLASH_AIM,
        "release-size flash {flash} B > {FLASH_AIM} B"
    );
    assert!(
        data <= DATA_CEILING,
        "release-size .data {data} B > {DATA_CEILING} B"
    );
    assert!(
        ram <= RAM_CEILING,
        "release-size RAM {ram} B > {RAM_CEILING} B"
    );
    assert!(
        log.lines().any(|l| l == "exit 0"),
        "release-size firmware did not exit 0"
    );
}

#[test]
fn firmware_matches_host_kernel_under_qemu() {
    let Some((log, summary, log_path)) = firmware_output("release", "WBC_FIRMWARE_DECODED_LOG")
    else {
        return;
    };
    let cycles = parse_cycles(&log);
    let strict = std::env::var("WBC_FIRMWARE_STRICT").is_ok_and(|v| v == "1");

    // Torques, cycle by cycle, against the host f32 kernel and the same f32 plant.
    for (name, algo) in [("wqp", Algo::Wqp1), ("hqp_nullspace", Algo::HqpNullspace)] {
        let fw = cycles
            .get(name)
            .unwrap_or_else(|| panic!("no {name} cycles in the log"));
        assert!(fw.len() >= 10, "{name}: only {} cycles", fw.len());
        let opts = SimOptions {
            steps: fw.len(),
            ..SimOptions::default()
        };
        let host = run_kernel::<f32>(ScenarioId::Fixed, algo, &opts, |_, _, _| {})
            .expect("a kernel algorithm");
        let (mut worst, mut worst_at, mut identical) = (0.0f64, (0, 0), 0usize);
        for c in fw {
            assert_eq!(c.status, "optimal", "{name} cycle {}: firmware status", c.k);
            let h = &host.trajectory[c.k];
            assert_eq!(
                h.status,
                Status::Optimal,
                "{name} cycle {}: host status",
                c.k
            );
            let mut same = true;
            for i in 0..4 {
                let (a, b) = (c.tau[i] as f64, h.tau[i]);
                same &= a.to_bits() == b.to_bits();
                let d = (a - b).abs();
                let allowed = TAU_ATOL + TAU_RTOL * b.abs();
                assert!(
                    d <= allowed,
                    "{name} cycle {} joint {i}: firmware {a} host {b} (|diff| {d:e} > {allowed:e})",
                    c.k
                );
                if d > worst {
                    worst = d;
                    worst_at = (c.k, i);
                }
            }
            identical += same as usize;
        }
        assert_eq!(
            identical,
            fw.len(),
            "{name}: firmware and host torques must be bit-identical (largest |dtau| {worst:e} N m at cycle {}, joint {})",
            worst_at.0,
            worst_at.1
        );
        eprintln!(
            "firmware_qemu: {name}: {} cycles, {identical} bit-identical to the host, largest |dtau| {worst:e} N m (cycle {}, joint {})",
            fw.len(),
            worst_at.0,
            worst_at.1
        );
    }

    // Instruction counts: recomputed from the log's ticks and the calibration line, and
    // compared with run-qemu.sh's summary.
    let calib: Vec<f64> = log
        .lines()
        .find(|l| l.starts_with("calib "))
        .expect("calibration line")
        .split_whitespace()
        .filter_map(|t| t.parse().ok())
        .collect();
    // 1024 ns of virtual time per instruction (shift 10), a 40 ns SysTick period: 25.6 ticks
    // per instruction; the 1000-nop region confirms it within one tick.
    // calib empty E nop1000 T clock_read K clock_pair P
    assert_eq!(
        calib.len(),
        4,
        "calibration line: empty, nop1000, clock_read, clock_pair"
    );
    let (empty, per_insn) = (calib[0], 25.6);
    let measured = (calib[1] - calib[0]) / 1000.0;
    assert!(
        (measured - per_insn).abs() <= 0.0011,
        "SysTick ticks per instruction {measured} (expected 25.6 at -icount shift=10)"
    );
    // One read of the QP clock (subtracted from the step once per read) and what the two
    // reads around a solve add to its interval (subtracted from the QP share once per solve).
    let (clock_read, clock_pair) = (calib[2] - empty, calib[3]);
    assert!(
        clock_read > 0.0 && clock_pair > 0.0 && clock_pair <= 2.0 * clock_read,
        "clock calibration: read {clock_read} ticks, pair {clock_pair} ticks"
    );
    let step_insns = |c: &Cycle| {
        ((c.ticks as f64 - empty - c.clock_reads as f64 * clock_read) / per_insn).round() as u64
    };
    let qp_insns = |c: &Cycle| {
        ((c.qp_ticks as f64 - (c.clock_reads / 2) as f64 * clock_pair) / per_insn).round() as u64
    };
    let sum = parse_summary(&summary);
    let summary_value = |key: String| sum.get(&key).and_then(|v| v.parse::<u64>().ok());
    for (name, ceiling, aim, qp_ceiling, solves) in [
        ("wqp", WQP_STEP_CEILING, WQP_STEP_AIM, WQP_QP_CEILING, 1..=2),
        (
            "hqp_nullspace",
            HQP_STEP_CEILING,
            HQP_STEP_AIM,
            HQP_QP_CEILING,
            1..=3 * wbc_kernel::arm4_control::ARM_LEVELS as u64,
        ),
    ] {
        let cs = &cycles[name];
        let worst = cs.iter().map(step_insns).max().expect("cycles");
        let qp_worst = cs.iter().map(qp_insns).max().expect("cycles");
        for c in cs {
            // Two reads per solve: for WQP one, or a declined direct attempt and the QP
            // (`direct_solves`); for HQP up to three per level (a declined direct attempt,
            // the QP, and the QP again when it was infeasible: `infeasible_relax`).
            assert!(
                c.clock_reads % 2 == 0 && solves.contains(&(c.clock_reads / 2)),
                "{name} cycle {}: {} clock reads",
                c.k,
                c.clock_reads
            );
            assert!(
                0 < qp_insns(c) && qp_insns(c) < step_insns(c),
                "{name} cycle {}: QP share {} of a step of {}",
                c.k,
                qp_insns(c),
                step_insns(c)
            );
        }
        if sum.contains_key(&format!("{name}_step")) {
            assert_eq!(
                summary_value(format!("{name}_step")),
                Some(worst),
                "{name}: summary vs log"
            );
            assert_eq!(
                summary_value(format!("{name}_qp")),
                Some(qp_worst),
                "{name}: QP summary vs log"
            );
        }
        // The median step (of an even count the mean of the middle two, as run-qemu.sh
        // prints it), held to the aim: the medians meet it (`direct_solves`), the worst
        // cycles not yet.
        let mut steps: Vec<u64> = cs.iter().map(step_insns).collect();
        steps.sort_unstable();
        let n = steps.len();
        let median = if n % 2 == 1 {
            steps[n / 2]
        } else {
            (steps[n / 2 - 1] + steps[n / 2]) / 2
        };
        if let Some(m) = summary_value(format!("{name}_step_median")) {
            assert_eq!(m, median, "{name}: median, summary vs log");
        }
        eprintln!(
            "firmware_qemu: {name} step: {worst} instructions (ceiling {ceiling}, aim {aim}{}), median {median}, its QPs {qp_worst} (ceiling {qp_ceiling})",
            if worst <= aim { ", met" } else { ", NOT met" }
        );
        assert!(worst <= ceiling, "{name} step {worst} > ceiling {ceiling}");
        assert!(median <= aim, "{name} median step {median} > aim {aim}");
        assert!(
            qp_worst <= qp_ceiling,
            "{name} QPs {qp_worst} > ceiling {qp_ceiling}"
        );
        assert!(!strict || worst <= aim, "{name} step {worst} > aim {aim}");
    }

    // Flash and RAM.
    let value = |key: &str| log_value(&log, key);
    let flash = value("flash_bytes");
    // The controller's `const` initial state is all zero bits, so its static is in `.bss`;
    // were it not (a non-zero initial field, or a `Status` layout in which `Unsolved` is not
    // the zero byte, see `InputErrorKind`), `.data` would carry its ~10 KB image in flash.
    let data = value("data_bytes");
    assert!(
        data <= DATA_CEILING,
        ".data is {data} B (ceiling {DATA_CEILING}): the controller's initial image is not all zero"
    );
    let ram = value("ram_static_bytes") + value("stack_peak_bytes");
    eprintln!(
        "firmware_qemu: flash {flash} B (aim {FLASH_AIM}), RAM {ram} B static + peak stack (aim {RAM_AIM})"
    );
    assert!(flash <= FLASH_CEILING, "flash {flash} > {FLASH_CEILING}");
    assert!(ram <= RAM_CEILING, "RAM {ram} > {RAM_CEILING}");
    assert!(!strict || (flash <= FLASH_AIM && ram <= RAM_AIM));

    // Replay: the first WQP cycle's QP, solved on the host from the firmware's line.
    let qp_line = log
        .lines()
        .find(|l| l.starts_with("qp wqp cycle 0 level 0 "))
        .expect("replay line");
    let sol: Vec<f32> = log
        .lines()
        .find(|l| l.starts_with("sol wqp cycle 0 level 0 x "))
        .expect("solution line")
        .split_whitespace()
        .skip(7)
        .map(parse_f32)
        .collect();
    let q = parse_qp_line(qp_line);
    let p = kernel_problem(&q);
    let mut solver = QpSolver::<f32, 8, 16>::new();
    let info = solver.solve(&p, &Settings::default());
    assert_eq!(info.status, Status::Optimal);
    // The same QP bits through the same code: the same solution bits.
    assert_eq!(
        solver.solution().len(),
        sol.len(),
        "replay: solution length"
    );
    for (j, (&a, &b)) in solver.solution().iter().zip(&sol).enumerate() {
        assert_eq!(
            a.to_bits(),
            b.to_bits(),
            "replay x[{j}]: host {a} firmware {b}"
        );
    }
    // The converter script and the `wbc qp solve` path (kernel f64 and Clarabel).
    let json = log_path.with_extension("wqp0.json");
    let conv = Command::new("bash")
        .arg(root().join("examples/firmware/qp-line-to-json.sh"))
        .args([
            log_path.as_os_str(),
            "wqp".as_ref(),
            "0".as_ref(),
            "0".as_ref(),
        ])
        .output()
        .expect("run qp-line-to-json.sh");
    assert!(conv.status.success(), "qp-line-to-json.sh failed");
    std::fs::write(&json, &conv.stdout).expect("write json");
    let parsed = wbc_host::qpjson::parse_file(&json).expect("exchange format");
    assert_eq!(parsed.len(), 1);
    let args = wbc_host::cli::SolveArgs {
        file: json.clone(),
        solver: wbc_host::cli::SolverChoice::Both,
        warm: false,
        max_iter: None,
    };
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let code = wbc_host::cli::run_solve(&args, &mut out, &mut err);
    eprintln!("{}", String::from_utf8_lossy(&out));
    assert_eq!(
        code,
        0,
        "wbc qp solve {}: {}",
        json.display(),
        String::from_utf8_lossy(&err)
    );
}

#[allow(dead_code)] // the test reads the f32 description only
mod panda {
    include!(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/robots/panda_model.rs"
    ));
}

/// Ceiling on one evaluation of the Panda's model on the M4F (M, bias, tip pose, Jacobian,
/// Jdot qd; f32, `release`): the maximum measured with rustc 1.95 (7 504 instructions over
/// the 200 states; 7 573 before `sin_cos_f32` had its own reduction beyond 8192 rad; 11 068
/// before the recursions ran in root coordinates, in body coordinates,
/// in the binary that also runs the reach below) plus about 10 %, as for the steps above.
/// Issue 12's aim is 15 000.
const PANDA_MODEL_CEILING: u64 = 8_300;
const PANDA_MODEL_AIM: u64 = 15_000;

/// The Panda firmware's states, tasks and reference: the firmware's own code
/// (`examples/firmware/src/panda_setup.rs`), so that both sides compute the same.
#[allow(dead_code)]
mod setup {
    include!(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/firmware/src/panda_setup.rs"
    ));
}

/// The generated Panda chain in f32.
fn panda_chain() -> wbc_kernel::chain::Chain<f32, 7> {
    wbc_kernel::chain::Chain::new(
        &panda::in_f32::JOINTS,
        &panda::in_f32::BODIES,
        &panda::in_f32::TIP,
        panda::in_f32::GRAVITY,
        &wbc_kernel::chain::ModelSettings::default(),
    )
    .expect("the generated chain")
}

/// The Panda's model (the chain `wbc codegen` wrote, f32) on the M4F: every evaluation
/// bit-identical to the host's f32 evaluation of the same chain (the same IEEE operations in
/// the same order, the kernel's own sine and cosine on both sides, no fused multiply-adds),
/// and within its instruction ceiling.
fn check_panda_model(chain: &wbc_kernel::chain::Chain<f32, 7>, log: &str, summary: &str) {
    use wbc_kernel::model::RobotModel;
    let mut n = 0;
    for line in log.lines().filter(|l| l.starts_with("model panda_model ")) {
        let t: Vec<&str> = line.split_whitespace().collect();
        let nums = |key: &str, len: usize| -> Vec<f32> {
            let i = t.iter().position(|w| *w == key).expect(key);
            t[i + 1..i + 1 + len]
                .iter()
                .map(|s| s.parse().expect("number"))
                .collect()
        };
        let k: u32 = t[3].parse().expect("cycle");
        let (q, qd) = setup::state(k);
        let m = chain.evaluate(&q, &qd);
        let mdiag: Vec<f32> = (0..7).map(|i| m.mass[(i, i)]).collect();
        assert_eq!(nums("bias", 7), m.bias.as_slice(), "state {k}: bias");
        assert_eq!(nums("mdiag", 7), mdiag, "state {k}: M's diagonal");
        assert_eq!(nums("tip", 3), m.tip_position.as_slice(), "state {k}: tip");
        assert_eq!(nums("jdot", 6), m.jdot_qd.as_slice(), "state {k}: Jdot qd");
        n += 1;
    }
    assert_eq!(n, 200, "model lines in the log");
    let value = |key: &str| -> u64 {
        summary
            .lines()
            .find_map(|l| l.strip_prefix(key)?.trim().parse().ok())
            .unwrap_or_else(|| panic!("no {key} in the summary"))
    };
    let worst = value("instructions panda_model ");
    eprintln!(
        "firmware_qemu: panda model: {worst} instructions (ceiling {PANDA_MODEL_CEILING}, aim {PANDA_MODEL_AIM})"
    );
    assert!(
        worst <= PANDA_MODEL_CEILING,
        "panda model {worst} > {PANDA_MODEL_CEILING}"
    );
    assert!(worst <= PANDA_MODEL_AIM);
}

/// Ceilings on one whole control step of the Panda's reaches on the M4F (model, tasks, the
/// level solves of HQP-nullspace; f32, `release`), each the maximum measured with rustc 1.95
/// plus about 10 %, but never above issue 12's aim, 60 000, which both reaches meet. From
/// "ready" (`panda_hqp_step`) both limit levels are empty on every cycle and neither is built
/// or solved, the pose and posture levels are solved directly: 37 467 (37 182 at `58d5ed8`,
/// before direct solves held constraints; 44 610 at `1489e38` before direct solves; 66 004 at
/// `0ceb632`, when every level was solved; 85 895 before issue 11's work on the level QPs).
/// From inside both buffer zones (`panda_hqp_limits`) both limit levels are active on every
/// cycle (their PD law approaches the buffer's edge without crossing it): 40 056 to 51 269
/// while torque limits bind (cycles 0-43: held at their sides by the pose's direct solve;
/// the largest on cycle 20, the one cycle whose pose level ends in its QP, one iteration;
/// 58 024 on the cold first cycle at `58d5ed8`, where that direct attempt declined and the
/// QP ran), then 37 996 (median; 36 843 at `58d5ed8`, 68 917 / 53 210 at `1489e38`).
const PANDA_HQP_CEILING: u64 = 40_900;
const PANDA_HQP_LIMITS_CEILING: u64 = 56_400;
const PANDA_HQP_AIM: u64 = 60_000;
/// One of the firmware's reaches (`src/bin/panda_model.rs`, lines `model NAME ...`, from `q0`
/// at rest), repeated on the host in f32 with the same chain, tasks and reference (`setup`,
/// the firmware's own code): the same torque bits on every cycle (as the arm's: every
/// operation on the path is IEEE basic arithmetic or the kernel's own `sin_cos_f32`,
/// `atan2_f32` and correctly rounded square root, so chip and host compute the same numbers;
/// the orientation error's `atan2` was libm's before, and differed in the last bit), every
/// cycle optimal, and the step's count within `ceiling`. Returns how many cycles had both
/// limit levels (0 and 1) active (rank 1) on the host, and how many neither.
fn check_panda_reach(
    chain: &wbc_kernel::chain::Chain<f32, 7>,
    log: &str,
    summary: &str,
    (name, q0, ceiling): (&str, [f32; 7], u64),
) -> (usize, usize) {
    use nalgebra::SVector;
    use wbc_kernel::controller::Formulation;
    use wbc_kernel::model::RobotModel;
    let (tasks, effort, reference) = setup::reach_setup(chain);
    let mut ctrl = setup::PandaController::new(&tasks, effort).expect("controller");
    let (mut q, mut qd) = (SVector::<f32, 7>::from(q0), SVector::<f32, 7>::zeros());
    let mut n = 0;
    let mut identical = 0;
    let (mut both, mut neither) = (0, 0);
    let mut worst_diff = (0.0f32, 0, 0);
    let prefix = format!("model {name} ");
    for line in log.lines().filter(|l| l.starts_with(&prefix)) {
        let t: Vec<&str> = line.split_whitespace().collect();
        let i = t.iter().position(|w| *w == "tau").expect("tau");
        let fw: Vec<f32> = t[i + 1..i + 8]
            .iter()
            .map(|s| s.parse().expect("tau"))
            .collect();
        assert_eq!(t[i + 9], "optimal", "{name} cycle {n}: {line}");
        let cmd = ctrl.step(chain, &q, &qd, &reference, Formulation::HqpNullspace);
        for (j, (a, b)) in fw.iter().zip(cmd.tau.iter()).enumerate() {
            let d = (a - b).abs() / panda::in_f32::EFFORT[j];
            if d > worst_diff.0 {
                worst_diff = (d, n, j);
            }
        }
        identical += usize::from(fw.as_slice() == cmd.tau.as_slice());
        let ranks = (cmd.report.level[0].rank, cmd.report.level[1].rank);
        both += usize::from(ranks == (1, 1));
        neither += usize::from(ranks == (0, 0));
        let m = chain.evaluate(&q, &qd);
        let qdd = m.forward_dynamics(&cmd.tau).expect("plant");
        qd += qdd * 1e-3;
        q += qd * 1e-3;
        n += 1;
    }
    assert_eq!(n, 200, "{name}: step lines in the log");
    eprintln!(
        "firmware_qemu: {name}: {identical}/200 cycles bit-identical, largest |dtau| / effort {:e} (cycle {}, joint {}); both limit levels active in {both}, neither in {neither}",
        worst_diff.0, worst_diff.1, worst_diff.2
    );
    assert_eq!(
        identical, 200,
        "{name}: firmware and host torques must be bit-identical (largest |dtau| / effort {worst_diff:?})"
    );
    let key = format!("instructions {name} ");
    let worst: u64 = summary
        .lines()
        .find_map(|l| l.strip_prefix(&key)?.trim().parse().ok())
        .unwrap_or_else(|| panic!("{key}in the summary"));
    eprintln!(
        "firmware_qemu: {name}: {worst} instructions (ceiling {ceiling}, aim {PANDA_HQP_AIM}{})",
        if worst <= PANDA_HQP_AIM {
            ", met"
        } else {
            ", NOT met"
        }
    );
    assert!(worst <= ceiling, "{name} {worst} > {ceiling}");
    (both, neither)
}

/// The Panda firmware (`panda-model`, one run): its model evaluations and its two reaches
/// against the host ([`check_panda_model`], [`check_panda_reach`]). The reach from "ready"
/// never enters a buffer zone; the one from `Q_LIMITS` stays inside both.
#[test]
fn panda_firmware_matches_host_under_qemu() {
    let Some((log, summary, _)) =
        firmware_output_bin("panda-model", "release", "WBC_PANDA_DECODED_LOG")
    else {
        return;
    };
    let chain = panda_chain();
    check_panda_model(&chain, &log, &summary);
    let ready = ("panda_hqp_step", setup::Q_READY, PANDA_HQP_CEILING);
    let (both, neither) = check_panda_reach(&chain, &log, &summary, ready);
    assert_eq!(
        (both, neither),
        (0, 200),
        "from ready: no limit level active"
    );
    let limits = (
        "panda_hqp_limits",
        setup::Q_LIMITS,
        PANDA_HQP_LIMITS_CEILING,
    );
    let (both, _) = check_panda_reach(&chain, &log, &summary, limits);
    assert_eq!(both, 200, "from Q_LIMITS: both limit levels active");
}
