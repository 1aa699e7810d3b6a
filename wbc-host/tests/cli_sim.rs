//! End-to-end tests of `wbc sim`: the built binary, both scenarios, the files it writes, the
//! figures, the export of its QPs and its errors.

mod common;

use std::path::Path;

use common::cli::wbc;

use serde_json::Value;
use wbc_host::sim::output::CSV_HEADER;
use wbc_host::sim::plots::{FIG10_SIZE, FIG6_SIZE};

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn png_size(path: &Path) -> (u32, u32) {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let reader = decoder.read_info().unwrap();
    let info = reader.info();
    (info.width, info.height)
}

#[test]
fn help_lists_scenarios_and_algorithms() {
    let r = wbc(&["sim", "--help"]);
    assert_eq!(r.code, 0);
    for name in [
        "fixed",
        "transition",
        "both",
        "wqp1",
        "wqp2",
        "hqp-original",
        "hqp-nullspace",
        "ghc",
        "rhp",
        "rhp1",
        "rhp2",
        "no-priority",
    ] {
        assert!(
            r.stdout.contains(name),
            "--help does not list {name}:\n{}",
            r.stdout
        );
    }
}

#[test]
fn transition_run_writes_its_columns_and_summary() {
    let dir = common::cli::tmp_dir("cli_sim");
    let out = dir.to_str().unwrap();
    let r = wbc(&[
        "sim",
        "--scenario",
        "transition",
        "--algo",
        "rhp2",
        "--steps",
        "3300",
        "--out",
        out,
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let line: Value = serde_json::from_str(r.stdout.trim()).unwrap();
    let s = summary(&dir);
    assert_eq!(line, s, "the printed summary is summary.json");
    assert_eq!(s["scenario"], "transition");
    assert_eq!(s["algo"], "rhp2");
    assert_eq!(s["cycles"], 3300);
    for key in [
        "alpha_final",
        "q1_min_deg",
        "q1_max_deg",
        "static_error",
        "timing",
    ] {
        assert!(!s[key].is_null(), "summary lacks {key}: {s}");
    }
    let csv = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert_eq!(header, CSV_HEADER);
    let cols: Vec<&str> = header.split(',').collect();
    let idx = |c: &str| cols.iter().position(|h| *h == c).unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3301, "one row per cycle and the final state");
    // By 3.3 s joint 1 is in the buffer zone: alpha rises, the limit task has a target.
    let alpha: Vec<f64> = rows
        .iter()
        .map(|r| r[idx("alpha")].parse().unwrap())
        .collect();
    assert_eq!(alpha[0], 0.0);
    assert!(alpha[3299] > 0.0, "alpha at 3.3 s: {}", alpha[3299]);
    assert!(rows[..3300].iter().all(|r| r[idx("status")] == "optimal"));
    let target: f64 = rows[3299][idx("limit_target")].parse().unwrap();
    assert!(target > 0.0, "the limit pushes q1 up: {target}");
    // The CSV holds 13 significant digits.
    let alpha_final = s["alpha_final"].as_f64().unwrap();
    assert!(
        (alpha_final - alpha[3300]).abs() <= 1e-12,
        "{alpha_final} vs {}",
        alpha[3300]
    );
}

#[test]
fn all_with_plot_prints_tables_and_draws_the_figures() {
    let dir = common::cli::tmp_dir("cli_sim");
    let out = dir.to_str().unwrap();
    let r = wbc(&[
        "sim",
        "--scenario",
        "both",
        "--all",
        "--plot",
        "--steps",
        "400",
        "--out",
        out,
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        r.stdout.contains("paper's Table 2 (at 10 s) in brackets"),
        "{}",
        r.stdout
    );
    assert!(r.stdout.contains("Scenario B"), "{}", r.stdout);
    for algo in [
        "wqp1",
        "wqp2",
        "hqp-original",
        "hqp-nullspace",
        "ghc",
        "rhp",
        "no-priority",
    ] {
        let s = summary(&dir.join("fixed").join(algo));
        assert_eq!(s["algo"], algo);
        assert!(s["alpha_final"].is_null(), "scenario A has no joint limit");
        assert!(
            r.stdout.lines().any(|l| l.starts_with(algo)),
            "{algo} row missing"
        );
    }
    for algo in ["wqp1", "ghc", "rhp1", "rhp2"] {
        let s = summary(&dir.join("transition").join(algo));
        assert_eq!(s["scenario"], "transition");
        assert!(s["alpha_final"].is_number());
    }
    let fig = dir.join("figures");
    for (stem, size) in [
        ("fig6_task_errors", FIG6_SIZE),
        ("fig10_alpha_q1", FIG10_SIZE),
    ] {
        assert_eq!(png_size(&fig.join(format!("{stem}.png"))), size, "{stem}");
        assert!(fig.join(format!("{stem}.svg")).is_file());
    }
    for stem in [
        "fig7_acceleration_loss",
        "fig8_time_histogram",
        "fig9_time_split",
        "fig11_task_errors_limit",
        "fig8_time_histogram_b",
        "fig9_time_split_b",
    ] {
        assert!(fig.join(format!("{stem}.png")).is_file(), "{stem}");
    }
}

#[test]
fn export_replays_with_qp_solve() {
    let dir = common::cli::tmp_dir("cli_sim");
    std::fs::create_dir_all(&dir).unwrap();
    let qps = dir.join("rhp1.jsonl");
    let r = wbc(&[
        "sim",
        "--scenario",
        "transition",
        "--algo",
        "rhp1",
        "--steps",
        "5",
        "--out",
        dir.to_str().unwrap(),
        "--export-qps",
        qps.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let text = std::fs::read_to_string(&qps).unwrap();
    // Four levels a cycle before the limit activates (level 0, the limit, is skipped).
    assert_eq!(text.lines().count(), 20, "{text}");
    let solve = wbc(&["qp", "solve", qps.to_str().unwrap()]);
    assert_eq!(solve.code, 0, "{}", solve.stderr);
    assert_eq!(solve.stdout.lines().count(), 20);
}

/// `--export-form paper`: every cycle's WQP in the paper's form (eq. 8 over `[qdd; tau]`, the
/// dynamics as four equality rows), tagged `"form": "paper"`, whose replay gives the
/// controller's own `[qdd; tau]` (from the reduced QP it solved) to `1e-5` relative to
/// `1 + |x|`: the two are exact reformulations of one strictly convex QP, both solved by the
/// kernel and certified to `kkt_tol = 1e-8` relative to the gradient's terms, which moves `x`
/// by at most `||H^-1||` times that, `1e3` for the spread of the task weights (1000 to 1); the
/// trajectory's 13 printed digits are far below. The default form is tagged `"reduced"`.
#[test]
fn paper_form_export_replays_to_the_controllers_command() {
    let dir = common::cli::tmp_dir("cli_sim");
    std::fs::create_dir_all(&dir).unwrap();
    let export = |form: &str| {
        let qps = dir.join(format!("wqp1-{form}.jsonl"));
        let out = dir.join(form);
        let r = wbc(&[
            "sim",
            "--scenario",
            "fixed",
            "--algo",
            "wqp1",
            "--steps",
            "40",
            "--out",
            out.to_str().unwrap(),
            "--export-qps",
            qps.to_str().unwrap(),
            "--export-form",
            form,
        ]);
        assert_eq!(r.code, 0, "{}", r.stderr);
        let lines: Vec<serde_json::Value> = std::fs::read_to_string(&qps)
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        (qps, out, lines)
    };
    let (_, _, reduced) = export("solved");
    assert_eq!(reduced.len(), 40);
    assert!(reduced
        .iter()
        .all(|l| l["form"] == "reduced" && l["n"] == 4));
    let (qps, out, paper) = export("paper");
    assert_eq!(paper.len(), 40);
    for l in &paper {
        assert_eq!(l["form"], "paper");
        assert_eq!(l["n"], 8, "[qdd; tau], scenario A's WQP has no soft rows");
        let eq = (0..l["bl"].as_array().unwrap().len())
            .filter(|&i| l["bl"][i] == l["bu"][i])
            .count();
        assert_eq!(eq, 4, "the dynamics M qdd - tau = -c: {}", l["name"]);
    }
    let solve = wbc(&["qp", "solve", qps.to_str().unwrap()]);
    assert_eq!(solve.code, 0, "{}", solve.stderr);
    let traj = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let header: Vec<&str> = traj.lines().next().unwrap().split(',').collect();
    let cols: Vec<usize> = [
        "qdd1", "qdd2", "qdd3", "qdd4", "tau1", "tau2", "tau3", "tau4",
    ]
    .iter()
    .map(|c| header.iter().position(|h| h == c).unwrap())
    .collect();
    for (line, row) in solve.stdout.lines().zip(traj.lines().skip(1)) {
        let rec: serde_json::Value = serde_json::from_str(line).unwrap();
        assert_eq!(rec["status"], "optimal", "{rec}");
        let fields: Vec<f64> = row
            .split(',')
            .map(|v| v.parse().unwrap_or(f64::NAN))
            .collect();
        let want: Vec<f64> = cols.iter().map(|&c| fields[c]).collect();
        let scale = 1.0 + want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (j, w) in want.iter().enumerate() {
            let got = rec["x"][j].as_f64().unwrap();
            assert!(
                (got - w).abs() <= 1e-5 * scale,
                "{}: x[{j}] = {got}, the controller's {w}",
                rec["name"]
            );
        }
    }
    // Only the kernel's WQP has this form; without --export-qps the option means nothing.
    let o = dir.to_str().unwrap();
    let refused = dir.join("refused.jsonl");
    let g = refused.to_str().unwrap();
    let r = wbc(&[
        "sim",
        "--algo",
        "ghc",
        "--out",
        o,
        "--export-qps",
        g,
        "--export-form",
        "paper",
    ]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("kernel WQP's"), "{}", r.stderr);
    assert!(!refused.exists(), "a refused export makes no file");
    let r = wbc(&[
        "sim",
        "--algo",
        "wqp1",
        "--out",
        o,
        "--export-form",
        "paper",
    ]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("--export-qps"), "{}", r.stderr);
}

/// `--export-hierarchy`: one line per cycle, the hard level first (the dynamics as four
/// equalities, the torque bounds as unit rows) and then scenario A's four task levels, with
/// the controller's `[qdd; tau]`, which must satisfy the hard level (the controller's own
/// constraints, to `1e-9` relative: the kernel's `primal_tol`) and be the trajectory's
/// command (printed to 13 digits).
#[test]
fn hierarchy_export_carries_the_stack_and_the_command() {
    let dir = common::cli::tmp_dir("cli_sim");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("hqp-hierarchy.jsonl");
    let r = wbc(&[
        "sim",
        "--scenario",
        "fixed",
        "--algo",
        "hqp-nullspace",
        "--steps",
        "20",
        "--out",
        dir.to_str().unwrap(),
        "--export-hierarchy",
        path.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text.lines().count(), 20);
    let traj = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    for (line, row) in text.lines().zip(traj.lines().skip(1)) {
        let h: serde_json::Value = serde_json::from_str(line).unwrap();
        assert_eq!(h["n"], 8);
        let levels = h["levels"].as_array().unwrap();
        assert_eq!(levels.len(), 5, "hard + x, y, theta, posture");
        let x: Vec<f64> = h["x"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let hard = &levels[0];
        let rows = hard["A"].as_array().unwrap();
        let mut equalities = 0;
        for (i, a) in rows.iter().enumerate() {
            let a: Vec<f64> = a
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            let ax: f64 = a.iter().zip(&x).map(|(a, x)| a * x).sum();
            let side = |k: &str| hard[k][i].as_f64();
            let scale = 1.0 + a.iter().zip(&x).map(|(a, x)| (a * x).abs()).sum::<f64>();
            if side("bl") == side("bu") {
                equalities += 1;
            }
            if let Some(lo) = side("bl") {
                assert!(
                    ax >= lo - 1e-9 * scale,
                    "{}: row {i}: {ax} < {lo}",
                    h["name"]
                );
            }
            if let Some(hi) = side("bu") {
                assert!(
                    ax <= hi + 1e-9 * scale,
                    "{}: row {i}: {ax} > {hi}",
                    h["name"]
                );
            }
        }
        assert_eq!(equalities, 4, "the dynamics");
        assert_eq!(rows.len(), 8, "the dynamics and the four torque bounds");
        let fields: Vec<f64> = row
            .split(',')
            .map(|v| v.parse().unwrap_or(f64::NAN))
            .collect();
        // qdd1..qdd4, tau1..tau4 are columns 9..17 (after t, q, qd).
        for (j, xj) in x.iter().enumerate() {
            let w = fields[9 + j];
            assert!(
                (xj - w).abs() <= 1e-11 * (1.0 + w.abs()),
                "{}: {xj} vs {w}",
                h["name"]
            );
        }
    }
    let o = dir.to_str().unwrap();
    let refused = dir.join("refused-hierarchy.jsonl");
    let h = refused.to_str().unwrap();
    let r = wbc(&["sim", "--algo", "ghc", "--out", o, "--export-hierarchy", h]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("kernel's controllers"), "{}", r.stderr);
    assert!(!refused.exists(), "a refused export makes no file");
}

#[test]
fn usage_errors_exit_2_with_a_message() {
    let dir = common::cli::tmp_dir("cli_sim");
    let out = dir.to_str().unwrap();
    let r = wbc(&["sim", "--scenario", "fixed", "--algo", "rhp1", "--out", out]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr.contains("does not run in scenario 'fixed'") && r.stderr.contains("rhp"),
        "{}",
        r.stderr
    );
    let r = wbc(&[
        "sim",
        "--scenario",
        "transition",
        "--algo",
        "hqp-original",
        "--out",
        out,
    ]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("wqp1, ghc, rhp1, rhp2"), "{}", r.stderr);
    let r = wbc(&["sim", "--scenario", "sideways", "--all", "--out", out]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr.contains("fixed") && r.stderr.contains("transition"),
        "{}",
        r.stderr
    );
    let r = wbc(&["sim", "--scenario", "fixed", "--out", out]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("--algo NAME or --all"), "{}", r.stderr);
    let r = wbc(&["sim", "--all", "--steps", "0", "--out", out]);
    assert_eq!(r.code, 2);
    let r = wbc(&[
        "sim",
        "--scenario",
        "both",
        "--algo",
        "ghc",
        "--out",
        out,
        "--export-qps",
        "x.jsonl",
    ]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("one scenario"), "{}", r.stderr);
}

#[test]
fn table_names_the_run_length_and_f32_refuses_the_f64_reference() {
    let dir = common::cli::tmp_dir("cli_sim");
    let out = dir.to_str().unwrap();
    let r = wbc(&["sim", "--all", "--steps", "250", "--out", out]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        r.stdout.starts_with("Static error at t = 0.25 s"),
        "{}",
        r.stdout
    );
    let s = summary(&dir.join("wqp1"));
    assert_eq!(s["t_final"], 0.25);
    let r = wbc(&["sim", "--algo", "hqp-original", "--f32", "--out", out]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("host-only f64 reference"), "{}", r.stderr);
    let r = wbc(&[
        "sim",
        "--algo",
        "hqp-original-clarabel",
        "--f32",
        "--out",
        out,
    ]);
    assert_eq!(r.code, 2);
}

/// `--f32` runs every algorithm it accepts (all but the f64 HQP-original references) in both
/// scenarios with every cycle optimal (exit 0, `non_optimal_cycles` 0: since the formulations'
/// f32 `singular_tol` sits below the regularisation, no level QP falls into proximal rounds).
/// Against the same run in f64, the methods whose result the tasks determine (WQP, the strict
/// hierarchies HQP-nullspace and RHP, and RHP's transitions) end within 1e-3 (m, rad) in every
/// static error and in `q_final`: the precision at which the README's tables print them. GHC
/// and no-priority are checked for optimality only: part of their answer is set by the
/// `eps = 1e-6` regularisation alone (GHC's lower tasks act through its task copies, and each
/// of no-priority's single-task QPs leaves a nullspace that only `eps` decides), which f32
/// resolves to a few ulps of 1; their f32 runs differ from f64 by about 2e-3 (GHC) and 5e-2
/// (no-priority), printed below.
#[test]
fn f32_runs_every_accepted_algorithm_and_agrees_with_f64() {
    let (d32, d64) = (
        common::cli::tmp_dir("cli_sim"),
        common::cli::tmp_dir("cli_sim"),
    );
    for (dir, extra) in [(&d32, Some("--f32")), (&d64, None)] {
        let mut args = vec!["sim", "--scenario", "both", "--all", "--out"];
        args.push(dir.to_str().unwrap());
        args.extend(extra);
        let r = wbc(&args);
        assert_eq!(r.code, 0, "{args:?}: {}{}", r.stdout, r.stderr);
        let note = format!("{}{}", r.stdout, r.stderr);
        assert_eq!(
            note.contains("--f32 leaves out hqp-original"),
            extra.is_some(),
            "{note}"
        );
    }
    let runs = [
        ("fixed", "wqp1", true),
        ("fixed", "wqp2", true),
        ("fixed", "hqp-nullspace", true),
        ("fixed", "rhp", true),
        ("fixed", "ghc", false),
        ("fixed", "no-priority", false),
        ("transition", "wqp1", true),
        ("transition", "rhp1", true),
        ("transition", "rhp2", true),
        ("transition", "ghc", false),
    ];
    for (scenario, algo, compared) in runs {
        let (s32, s64) = (
            summary(&d32.join(scenario).join(algo)),
            summary(&d64.join(scenario).join(algo)),
        );
        let what = format!("{scenario}/{algo}");
        assert_eq!(s32["scalar"], "f32", "{what}");
        assert_eq!(s64["scalar"], "f64", "{what}");
        assert_eq!(s32["non_optimal_cycles"], 0, "{what}");
        assert_eq!(s32["cycles"], 10_000, "{what}");
        let mut worst = 0.0f64;
        for key in ["dx", "dy", "dtheta", "posture_norm"] {
            let (a, b) = (&s32["static_error"][key], &s64["static_error"][key]);
            worst = worst.max((a.as_f64().unwrap() - b.as_f64().unwrap()).abs());
        }
        let (q32, q64) = (
            s32["q_final"].as_array().unwrap(),
            s64["q_final"].as_array().unwrap(),
        );
        for (a, b) in q32.iter().zip(q64) {
            worst = worst.max((a.as_f64().unwrap() - b.as_f64().unwrap()).abs());
        }
        println!("{what}: f32 - f64 at most {worst:.1e}");
        if compared {
            assert!(worst <= 1e-3, "{what}: f32 and f64 differ by {worst:e}");
        }
    }
    // The f64 references are left out of the f32 run, and say so.
    assert!(!d32.join("fixed").join("hqp-original").exists());
}

/// Non-optimal cycles make `wbc sim` exit 1: RHP with an iteration budget of one working-set
/// change per QP cannot solve the first cycles (cold, the torque bounds of several levels to
/// install), which end `IterationLimit`. The count in the message, `non_optimal_cycles` and
/// the trajectory's `status` column agree, and each of those cycles used exactly the budget.
/// The same run without the cap exits 0.
#[test]
fn non_optimal_cycles_exit_1_and_are_counted() {
    let (capped, free) = (
        common::cli::tmp_dir("cli_sim"),
        common::cli::tmp_dir("cli_sim"),
    );
    let run = |dir: &Path, cap: Option<&str>| {
        let mut args = vec!["sim", "--algo", "rhp", "--steps", "50", "--out"];
        args.push(dir.to_str().unwrap());
        if let Some(k) = cap {
            args.extend(["--max-iter", k]);
        }
        wbc(&args)
    };
    let r = run(&capped, Some("1"));
    assert_eq!(r.code, 1, "{}{}", r.stdout, r.stderr);
    let s = summary(&capped);
    let bad = s["non_optimal_cycles"].as_u64().unwrap();
    assert!(bad > 0);
    assert!(
        r.stderr
            .contains(&format!("{bad} of 50 cycles of rhp in scenario fixed")),
        "{}",
        r.stderr
    );
    let csv = std::fs::read_to_string(capped.join("trajectory.csv")).unwrap();
    let cols: Vec<&str> = CSV_HEADER.split(',').collect();
    let idx = |c: &str| cols.iter().position(|h| *h == c).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 51);
    let flagged: Vec<&Vec<&str>> = rows[..50]
        .iter()
        .filter(|r| r[idx("status")] != "optimal")
        .collect();
    assert_eq!(flagged.len() as u64, bad);
    for r in flagged {
        assert_eq!(r[idx("status")], "iteration_limit");
        assert_eq!(r[idx("iterations")], "1");
    }
    assert_eq!(
        rows[50][idx("status")],
        "unsolved",
        "the final state has no command"
    );
    let r = run(&free, None);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(summary(&free)["non_optimal_cycles"], 0);
    // The budget is at least one change.
    let r = run(&free, Some("0"));
    assert_eq!(r.code, 2);
}
