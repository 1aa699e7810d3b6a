//! End-to-end tests of `wbc qp solve`: the built binary on files written to a temp dir, one
//! per exit code of the spec, hostile inputs included.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::cli::{finished, Run};

use serde_json::Value;

/// A fresh file path for this binary's inputs.
fn tmp_path(ext: &str) -> PathBuf {
    common::cli::tmp_path("cli_qp", ext)
}

const SIMPLE: &str = r#"{"name": "simple", "n": 3,
  "H": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "f": [-1, -2, -3],
  "A": [[1, 1, 1], [1, -1, 0]], "bl": [3, -0.5], "bu": [3, null],
  "lb": [0, 0, 0], "ub": [null, null, 1.5]}"#;
/// Hand-derived KKT point of SIMPLE (see examples/qp/README.md).
const SIMPLE_X: [f64; 3] = [0.5, 1.0, 1.5];
const SIMPLE_OBJ: f64 = -5.25;

/// x >= 0 and x0 + x1 <= -1: no feasible point.
const INFEASIBLE: &str = r#"{"name": "infeasible", "n": 2, "H": [[1, 0], [0, 1]], "f": [0, 0],
  "A": [[1, 1]], "bl": [null], "bu": [-1], "lb": [0, 0]}"#;

fn run_path(path: &Path, args: &[&str]) -> Run {
    let out = Command::new(env!("CARGO_BIN_EXE_wbc"))
        .args(["qp", "solve"])
        .arg(path)
        .args(args)
        .output()
        .expect("run wbc");
    finished(out)
}

fn run_bytes(contents: &[u8], ext: &str, args: &[&str]) -> Run {
    let path = tmp_path(ext);
    std::fs::write(&path, contents).expect("write");
    run_path(&path, args)
}

fn run_json(contents: &str, args: &[&str]) -> Run {
    run_bytes(contents.as_bytes(), "json", args)
}

fn x_of(rec: &Value) -> Vec<f64> {
    rec["x"]
        .as_array()
        .unwrap_or_else(|| panic!("no x in {rec}"))
        .iter()
        .map(|v| v.as_f64().expect("number"))
        .collect()
}

/// Expects exit 2 with a stderr message containing every needle.
fn expect_invalid(contents: &str, needles: &[&str]) {
    let r = run_json(contents, &[]);
    assert_eq!(r.code, 2, "stdout {} stderr {}", r.stdout, r.stderr);
    for n in needles {
        assert!(r.stderr.contains(n), "stderr {:?} lacks {n:?}", r.stderr);
    }
    let recs = r.records();
    assert_eq!(recs.len(), 1, "{}", r.stdout);
    assert_eq!(recs[0]["status"], "invalid_input");
    assert!(recs[0]["x"].is_null());
}

/// SIMPLE with the value of `key` replaced by the raw JSON `value`.
fn simple_with(key: &str, value: &str) -> String {
    let mut v: serde_json::Map<String, Value> = serde_json::from_str(SIMPLE).expect("valid");
    v.remove(key);
    let mut s = serde_json::to_string(&v).expect("ser");
    s.pop();
    format!("{s},\"{key}\":{value}}}")
}

#[test]
fn good_problem_exits_0_with_the_known_solution() {
    let r = run_json(SIMPLE, &[]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let recs = r.records();
    assert_eq!(recs.len(), 1);
    let rec = &recs[0];
    let mut sorted: Vec<&str> = rec
        .as_object()
        .expect("object")
        .keys()
        .map(|k| k.as_str())
        .collect();
    sorted.sort_unstable();
    assert_eq!(
        sorted,
        [
            "iterations",
            "message",
            "name",
            "objective",
            "solve_time_us",
            "solver",
            "status",
            "x"
        ]
    );
    assert_eq!(rec["name"], "simple");
    assert_eq!(rec["solver"], "kernel");
    assert_eq!(rec["status"], "optimal");
    for (got, want) in x_of(rec).iter().zip(SIMPLE_X) {
        assert!((got - want).abs() <= 1e-9, "x = {:?}", x_of(rec));
    }
    let obj = rec["objective"].as_f64().expect("objective");
    assert!((obj - SIMPLE_OBJ).abs() <= 1e-9, "{obj}");
    assert!(rec["iterations"].as_u64().expect("int") >= 1);
    assert!(rec["solve_time_us"].as_f64().expect("number") > 0.0);
}

#[test]
fn shipped_example_solves_by_both_solvers() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/qp/simple.json");
    let r = run_path(&path, &["--solver", "both"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let recs = r.records();
    assert_eq!(recs.len(), 3, "{}", r.stdout);
    assert_eq!(recs[0]["solver"], "kernel");
    assert_eq!(recs[1]["solver"], "clarabel");
    assert_eq!(recs[2]["solver"], "both");
    for rec in &recs[..2] {
        assert_eq!(rec["status"], "optimal", "{rec}");
        for (got, want) in x_of(rec).iter().zip(SIMPLE_X) {
            assert!((got - want).abs() <= 1e-6 * (1.0 + want.abs()), "{rec}");
        }
    }
    let diff = recs[2]["max_abs_diff_x"].as_f64().expect("number");
    let direct = x_of(&recs[0])
        .iter()
        .zip(x_of(&recs[1]))
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert_eq!(diff, direct);
    assert!(diff < 1e-6, "{diff}");
    assert_eq!(recs[2]["kernel_status"], "optimal");
    assert_eq!(recs[2]["clarabel_status"], "optimal");
    assert!(recs[2]["abs_diff_objective"].as_f64().expect("number") < 1e-6);
    assert_eq!(recs[2]["agree"], true, "{}", recs[2]);
}

#[test]
fn shipped_batch_solves_cold_and_warm_alike() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/qp/batch.jsonl");
    let cold = run_path(&path, &[]);
    let warm = run_path(&path, &["--warm"]);
    assert_eq!(cold.code, 0, "{}", cold.stderr);
    assert_eq!(warm.code, 0, "{}", warm.stderr);
    let (c, w) = (cold.records(), warm.records());
    assert_eq!(c.len(), 5);
    assert_eq!(w.len(), 5);
    let want: [&[f64]; 5] = [
        &[2.0, 0.0],
        &[1.0, 2.0],
        &SIMPLE_X,
        &[0.55, 1.05, 1.4],
        &[0.0, 3.0],
    ];
    for ((rc, rw), want) in c.iter().zip(&w).zip(want) {
        assert_eq!(rc["name"], rw["name"]);
        for x in [x_of(rc), x_of(rw)] {
            for (got, want) in x.iter().zip(want) {
                assert!((got - want).abs() <= 1e-8, "{rc} / {rw}");
            }
        }
    }
}

#[test]
fn malformed_json_exits_2() {
    let r = run_json(r#"{"n": 3, "H": [[1, 0, 0], "#, &[]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("line 1"), "{}", r.stderr);
    assert_eq!(r.records()[0]["status"], "invalid_input");
    let r = run_json("", &[]);
    assert_eq!(r.code, 2);
    let r = run_json("[]", &["--solver", "both"]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("expected a JSON object"), "{}", r.stderr);
    // One record per selected solver, no comparison for a refused problem.
    assert_eq!(r.records().len(), 2);
}

#[test]
fn wrong_lengths_exit_2_naming_the_field() {
    expect_invalid(
        &simple_with("f", "[1, 2]"),
        &["f: expected 3 numbers, got 2"],
    );
    expect_invalid(
        &simple_with("H", "[[1, 0, 0], [0, 1], [0, 0, 1]]"),
        &["H[1]: expected 3 numbers, got 2"],
    );
    expect_invalid(&simple_with("bu", "[3]"), &["bu: expected 2"]);
    expect_invalid(&simple_with("n", "0"), &["n: must be at least 1"]);
    expect_invalid(&simple_with("n", "4"), &["H: expected 4 rows, got 3"]);
    expect_invalid(r#"{"H": [[1]], "f": [1]}"#, &["n: missing"]);
}

#[test]
fn nan_and_inf_smuggled_as_strings_exit_2() {
    expect_invalid(
        &simple_with("H", r#"[[1, 0, 0], [0, "NaN", 0], [0, 0, 1]]"#),
        &["H[1][1]", "NaN"],
    );
    expect_invalid(&simple_with("ub", r#"[null, "Infinity", 1.5]"#), &["ub[1]"]);
    expect_invalid(&simple_with("f", r#"[-1, -2, "-inf"]"#), &["f[2]"]);
    // NaN / Infinity as bare words are not JSON at all.
    let r = run_json(&simple_with("f", "[NaN, 0, 0]"), &[]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("f[0]"), "{}", r.stderr);
}

#[test]
fn overflowing_number_exits_2() {
    expect_invalid(
        &simple_with("f", "[-1, 1e999, -3]"),
        &["f[1]", "out of range"],
    );
    let huge_int = format!("[-1, -2, {}]", "9".repeat(400));
    expect_invalid(&simple_with("f", &huge_int), &["f[2]"]);
}

#[test]
fn empty_interval_exits_2() {
    expect_invalid(&simple_with("bu", "[3, -1]"), &["bl[1] > bu[1]"]);
    expect_invalid(&simple_with("bu", "[2, null]"), &["bl[0] > bu[0]"]);
    expect_invalid(&simple_with("lb", "[0, 0, 2]"), &["lb[2] > ub[2]"]);
}

#[test]
fn asymmetric_and_nonconvex_h_exit_2() {
    expect_invalid(
        &simple_with("H", "[[1, 0, 0], [0.5, 1, 0], [0, 0, 1]]"),
        &["H[1][0]", "not symmetric"],
    );
    expect_invalid(
        &simple_with("H", "[[1, 0, 0], [0, -1, 0], [0, 0, 1]]"),
        &["H: not positive semidefinite"],
    );
}

/// The kernel's convexity test is its own, and the tool keeps it: `H = 11' - 2e-6 I` (4 x 4,
/// eigenvalues `4 - 2e-6` and `-2e-6`) is inside the reader's tolerance (relative to
/// `||H||_2 = 4`: `4e-6`), so the reader accepts it with a warning, but beyond the
/// kernel's allowance (`prox_rho = 1e-6` times `max H_ii = 1`), so the kernel
/// refuses it. The kernel's `invalid_input` exits 2, the reader's warning stays on the message.
#[test]
fn kernel_invalid_input_exits_2() {
    let d = 1.0 - 2e-6;
    let h: Vec<Vec<f64>> = (0..4)
        .map(|i| (0..4).map(|j| if i == j { d } else { 1.0 }).collect())
        .collect();
    let text = serde_json::json!({"name": "k", "n": 4, "H": h, "f": [1, 1, 1, 1],
        "lb": [-1, -1, -1, -1], "ub": [1, 1, 1, 1]})
    .to_string();
    let r = run_json(&text, &[]);
    assert_eq!(r.code, 2, "{} {}", r.stdout, r.stderr);
    let rec = &r.records()[0];
    assert_eq!(rec["status"], "invalid_input");
    let msg = rec["message"].as_str().expect("str");
    assert!(msg.starts_with("invalid input: H"), "{msg}");
    assert!(
        msg.contains("warning: H is not positive semidefinite"),
        "{msg}"
    );
    assert!(
        r.stderr.contains("kernel: invalid input: H"),
        "{}",
        r.stderr
    );
}

/// The kernel's input range, `Settings::max_abs_input`.
fn kernel_limit() -> f64 {
    wbc_kernel::qp::Settings::<f64>::default().max_abs_input
}

/// A finite number beyond the kernel's range is valid in the format: the kernel reports its
/// limit (`unsupported`, exit 5, naming the entry, its value and the limit) and Clarabel
/// solves the problem.
#[test]
fn beyond_the_kernel_range_is_the_kernel_limit_and_clarabel_solves_it() {
    let limit = kernel_limit();
    let big = 2.0 * limit;
    // An upper bound SIMPLE's solution does not touch: the solution stays SIMPLE_X.
    let text = simple_with("ub", &format!("[{big:e}, null, 1.5]"));
    let want = format!(
        "ub[0] = {big:e} is beyond the kernel's input range {limit:e} (Settings::max_abs_input)"
    );
    let r = run_json(&text, &[]);
    assert_eq!(r.code, 5, "{} {}", r.stdout, r.stderr);
    let rec = &r.records()[0];
    assert_eq!(rec["status"], "unsupported");
    assert!(rec["x"].is_null());
    let msg = rec["message"].as_str().expect("str");
    assert!(msg.starts_with(&want), "{msg}");
    assert!(r.stderr.contains(&want), "{}", r.stderr);

    // Clarabel: SIMPLE_X, to the tolerance the shipped example is checked to (its tight
    // 1e-12 stopping tolerances keep it within 1e-6 relative of the exact point).
    let r = run_json(&text, &["--solver", "clarabel"]);
    assert_eq!(r.code, 0, "{} {}", r.stdout, r.stderr);
    let rec = &r.records()[0];
    assert_eq!(rec["status"], "optimal", "{rec}");
    for (got, want) in x_of(rec).iter().zip(SIMPLE_X) {
        assert!((got - want).abs() <= 1e-6 * (1.0 + want.abs()), "{rec}");
    }
    // Both: Clarabel's answer is printed, the kernel's limit decides the code, no verdict.
    let r = run_json(&text, &["--solver", "both"]);
    assert_eq!(r.code, 5, "{}", r.stdout);
    let recs = r.records();
    assert_eq!(recs[1]["status"], "optimal");
    assert!(recs[2]["agree"].is_null(), "{}", recs[2]);

    // A matrix entry is named by row and column; a value at the limit itself is accepted.
    let h = format!("[[1, 0, 0], [0, 1, 0], [0, 0, {big:e}]]");
    let r = run_json(&simple_with("H", &h), &[]);
    assert_eq!(r.code, 5, "{}", r.stdout);
    let msg = r.records()[0]["message"].as_str().expect("str").to_string();
    assert!(
        msg.starts_with(&format!("H[2][2] = {big:e} is beyond")),
        "{msg}"
    );
    let r = run_json(&simple_with("ub", &format!("[{limit:e}, null, 1.5]")), &[]);
    assert_eq!(r.code, 0, "{} {}", r.stdout, r.stderr);
}

/// A leading UTF-8 byte-order mark is skipped in a .json file, a .jsonl file and on stdin.
#[test]
fn leading_byte_order_mark_is_accepted() {
    let bom = b"\xef\xbb\xbf";
    let json = [&bom[..], SIMPLE.as_bytes()].concat();
    let one = SIMPLE.replace('\n', " ");
    let jsonl = [&bom[..], format!("{one}\n{one}\n").as_bytes()].concat();
    let runs = [
        run_bytes(&json, "json", &[]),
        run_bytes(&jsonl, "jsonl", &[]),
        solve_stdin(&json),
        solve_stdin(&jsonl),
    ];
    for (k, r) in runs.iter().enumerate() {
        assert_eq!(r.code, 0, "run {k}: {}", r.stderr);
        let recs = r.records();
        assert_eq!(recs.len(), if k % 2 == 0 { 1 } else { 2 }, "run {k}");
        for rec in &recs {
            for (got, want) in x_of(rec).iter().zip(SIMPLE_X) {
                assert!((got - want).abs() <= 1e-9, "run {k}: {rec}");
            }
        }
    }
    // A mark at the start of a later line (concatenated files) is refused by name.
    let text = [&jsonl[..], &bom[..], one.as_bytes(), b"\n"].concat();
    let r = run_bytes(&text, "jsonl", &[]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr.contains("line 3: unexpected byte-order mark"),
        "{}",
        r.stderr
    );
}

/// An input with no problem in it is an error, not a silent success.
#[test]
fn input_without_problems_exits_2() {
    for (bytes, ext) in [
        (&b""[..], "jsonl"),
        (b"\n\n   \r\n\n", "jsonl"),
        (b"", "json"),
        (b"\xef\xbb\xbf\n", "jsonl"),
    ] {
        let path = tmp_path(ext);
        std::fs::write(&path, bytes).expect("write");
        let r = run_path(&path, &[]);
        assert_eq!(r.code, 2, "{bytes:?} .{ext}: {}", r.stdout);
        let want = format!("wbc: {}: no problems", path.display());
        assert!(r.stderr.starts_with(&want), "{}", r.stderr);
        assert!(r.stdout.is_empty(), "{}", r.stdout);
    }
    for input in [&b""[..], b"\n \n"] {
        let r = solve_stdin(input);
        assert_eq!(r.code, 2, "{input:?}");
        assert!(
            r.stderr.starts_with("wbc: standard input: no problems"),
            "{}",
            r.stderr
        );
        assert!(r.stdout.is_empty());
    }
}

/// SIMPLE with `H[1][1]` replaced.
fn simple_with_h11(v: f64) -> String {
    simple_with("H", &format!("[[1, 0, 0], [0, {v:e}, 0], [0, 0, 1]]"))
}

/// An H with a negative eigenvalue is never silently optimal: inside the reader's tolerance it
/// is solved with a warning in every result, beyond it refused with the eigenvalue.
#[test]
fn indefinite_h_is_warned_about_or_refused() {
    use wbc_host::qpjson::PSD_TOL;
    // ||H||_2 = 1, so the tolerance is PSD_TOL: the issue's -5e-7 is inside it.
    for lam in [-5e-7, -0.99 * PSD_TOL] {
        let r = run_json(&simple_with_h11(lam), &["--solver", "both"]);
        let want = format!("warning: H is not positive semidefinite: smallest eigenvalue {lam:e}");
        let recs = r.records();
        assert_eq!(recs.len(), 3, "{}", r.stdout);
        for rec in &recs[..2] {
            let msg = rec["message"].as_str().expect("str");
            assert!(msg.contains(&want), "{lam:e}: {msg}");
        }
        assert_eq!(r.stderr.matches(&want).count(), 1, "{}", r.stderr);
        // The kernel decides as before: it solves these.
        assert_eq!(recs[0]["status"], "optimal", "{}", recs[0]);
    }
    let lam = -1.01 * PSD_TOL;
    let want = format!("H: not positive semidefinite: smallest eigenvalue {lam:e}");
    expect_invalid(&simple_with_h11(lam), &[&want]);
    // A semidefinite H (an exact zero eigenvalue) gets no warning.
    let r = run_json(&simple_with_h11(0.0), &[]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        !r.stdout.contains("warning") && r.stderr.is_empty(),
        "{}",
        r.stderr
    );
}

/// Three equality rows that differ by 2e-5 and 3e-5: only x = (0, 2, 0) satisfies all three
/// (rows 1 - 2: 2e-5 x1 = 4e-5; rows 1 - 3: 3e-5 x2 = 0; then row 1), so that is the
/// optimum, objective 1/2 * 4 * 2^2 + 2 * 2 = 12. Found by a search over near-dependent
/// equalities: Clarabel 0.11 stalls on it (AlmostSolved after its tolerance retries) and
/// returns a point that violates the rows by 2.5e-6 relative with objective 11.0.
const NEAR_DEPENDENT: &str = r#"{"name": "near_dependent", "n": 3,
  "H": [[1, 0, 0], [0, 4, 0], [0, 0, 2]], "f": [-1, 2, -3],
  "A": [[-1, -1, 1], [-1, -0.99998, 1], [-1, -1, 0.99997]],
  "bl": [-2, -1.99996, -2], "bu": [-2, -1.99996, -2],
  "lb": [-10, -10, -10], "ub": [10, 10, 10]}"#;
const NEAR_DEPENDENT_X: [f64; 3] = [0.0, 2.0, 0.0];
const NEAR_DEPENDENT_OBJ: f64 = 12.0;

#[test]
fn both_solvers_agreeing_exit_0_with_the_verdict() {
    let r = run_json(SIMPLE, &["--solver", "both"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let cmp = &r.records()[2];
    assert_eq!(cmp["agree"], true, "{cmp}");
    assert!(cmp["better"].is_null());
    assert_eq!(cmp["message"], "agree");
    use wbc_host::cli::AGREE_FEASIBILITY_TOL;
    for key in ["kernel_violation", "clarabel_violation"] {
        let v = cmp[key].as_f64().expect("number");
        assert!((0.0..=AGREE_FEASIBILITY_TOL).contains(&v), "{cmp}");
    }
}

#[test]
fn both_solvers_disagreeing_exit_6_naming_the_better() {
    use wbc_host::cli::{AGREE_FEASIBILITY_TOL, AGREE_OBJECTIVE_TOL};
    let r = run_json(NEAR_DEPENDENT, &["--solver", "both"]);
    let recs = r.records();
    assert_eq!(recs.len(), 3, "{}", r.stdout);
    // The kernel finds the only feasible point (1e-9: the rows' differences, 2e-5 and 3e-5,
    // amplify the round-off of 1e-16 by about 1e5, to 1e-11).
    assert_eq!(recs[0]["status"], "optimal", "{}", recs[0]);
    for (got, want) in x_of(&recs[0]).iter().zip(NEAR_DEPENDENT_X) {
        assert!((got - want).abs() <= 1e-9, "{}", recs[0]);
    }
    let obj = recs[0]["objective"].as_f64().expect("number");
    assert!((obj - NEAR_DEPENDENT_OBJ).abs() <= 1e-8, "{obj}");
    // Clarabel calls its answer optimal, but it is off by more than the tolerances.
    assert_eq!(recs[1]["status"], "optimal", "{}", recs[1]);
    let cmp = &recs[2];
    let cv = cmp["clarabel_violation"].as_f64().expect("number");
    let cobj = recs[1]["objective"].as_f64().expect("number");
    let off_obj = (cobj - obj).abs() > AGREE_OBJECTIVE_TOL * (1.0 + obj.abs().max(cobj.abs()));
    assert!(
        cv > AGREE_FEASIBILITY_TOL || off_obj,
        "this instance must disagree: {cmp}"
    );
    assert_eq!(r.code, 6, "{}", r.stderr);
    assert_eq!(cmp["agree"], false);
    assert_eq!(cmp["better"], "kernel", "{cmp}");
    let msg = cmp["message"].as_str().expect("str");
    assert!(msg.starts_with("disagree: "), "{msg}");
    assert!(msg.contains("kernel is better on the data"), "{msg}");
    assert!(
        r.stderr.contains("near_dependent: solvers disagree: "),
        "{}",
        r.stderr
    );
    // One solver alone has nothing to disagree with.
    assert_eq!(run_json(NEAR_DEPENDENT, &[]).code, 0);

    // Most severe wins: 6 beats 5 and 3; 2 beats 6.
    let one = |s: &str| s.replace('\n', " ");
    let text = format!(
        "{}\n{}\n{}\n",
        one(INFEASIBLE),
        one(NEAR_DEPENDENT),
        identity_problem(200, 0)
    );
    let r = run_bytes(text.as_bytes(), "jsonl", &["--solver", "both"]);
    assert_eq!(r.code, 6, "{}", r.stderr);
    let text = format!("{}\n{{}}\n", one(NEAR_DEPENDENT));
    let r = run_bytes(text.as_bytes(), "jsonl", &["--solver", "both"]);
    assert_eq!(r.code, 2, "{}", r.stderr);
}

#[test]
fn unknown_and_duplicate_keys_exit_2() {
    expect_invalid(&simple_with("Ub", "[1, 1, 1]"), &["Ub: unknown key"]);
    let dup = SIMPLE.replacen(r#""n": 3,"#, r#""n": 3, "n": 3,"#, 1);
    expect_invalid(&dup, &["n: duplicate key"]);
}

fn identity_problem(n: usize, m: usize) -> String {
    let h: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
        .collect();
    let a: Vec<Vec<f64>> = (0..m)
        .map(|i| (0..n).map(|j| if j == i % n { 1.0 } else { 0.0 }).collect())
        .collect();
    serde_json::json!({
        "name": format!("big{n}x{m}"),
        "n": n,
        "H": h,
        "f": vec![-1.0; n],
        "A": a,
        "bl": vec![Value::Null; m],
        "bu": vec![10.0; m],
    })
    .to_string()
}

#[test]
fn too_large_problem_exits_5() {
    let r = run_json(&identity_problem(200, 0), &[]);
    assert_eq!(r.code, 5, "{} {}", r.stdout, r.stderr);
    let rec = &r.records()[0];
    assert_eq!(rec["status"], "unsupported");
    assert!(r.stderr.contains("n = 200"), "{}", r.stderr);
    assert!(r.stderr.contains("capacity of 128"), "{}", r.stderr);

    let r = run_json(&identity_problem(4, 513), &[]);
    assert_eq!(r.code, 5, "{}", r.stderr);
    assert!(r.stderr.contains("m = 513"), "{}", r.stderr);

    // At capacity exactly it is solved.
    let r = run_json(&identity_problem(128, 0), &[]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let x = x_of(&r.records()[0]);
    assert!(x.iter().all(|v| (v - 1.0).abs() < 1e-12));

    // Clarabel alone has no such capacity; both: kernel refuses, Clarabel solves.
    let big = identity_problem(200, 0);
    assert_eq!(run_json(&big, &["--solver", "clarabel"]).code, 0);
    let r = run_json(&big, &["--solver", "both"]);
    assert_eq!(r.code, 5);
    let recs = r.records();
    assert_eq!(recs[1]["status"], "optimal");
    assert!(recs[2]["max_abs_diff_x"].is_null());
}

#[test]
fn infeasible_problem_exits_3() {
    for solver in ["kernel", "clarabel", "both"] {
        let r = run_json(INFEASIBLE, &["--solver", solver]);
        assert_eq!(r.code, 3, "{solver}: {}", r.stdout);
        for rec in r.records().iter().filter(|r| r["solver"] != "both") {
            assert_eq!(rec["status"], "infeasible", "{rec}");
            assert!(rec["x"].is_null() && rec["objective"].is_null());
        }
    }
}

#[test]
fn unbounded_problem_exits_3_with_message() {
    let text = r#"{"n": 1, "H": [[0]], "f": [-1], "lb": [0]}"#;
    let r = run_json(text, &[]);
    assert_eq!(r.code, 3, "{}", r.stdout);
    let rec = &r.records()[0];
    assert_eq!(rec["status"], "infeasible");
    assert_eq!(rec["message"], "unbounded (dual infeasible)");
}

#[test]
fn iteration_limit_exits_4() {
    let r = run_json(SIMPLE, &["--max-iter", "1"]);
    assert_eq!(r.code, 4, "{}", r.stdout);
    let rec = &r.records()[0];
    assert_eq!(rec["status"], "iteration_limit");
    assert!(rec["iterations"].as_u64().expect("int") <= 1);
    assert_eq!(x_of(rec).len(), 3);
    let r = run_json(SIMPLE, &["--max-iter", "1", "--solver", "clarabel"]);
    assert_eq!(r.code, 4, "{}", r.stdout);
    // Enough iterations: optimal again.
    assert_eq!(run_json(SIMPLE, &["--max-iter", "50"]).code, 0);
}

#[test]
fn unreadable_file_exits_2() {
    let missing = tmp_path("json").with_file_name("does-not-exist.json");
    let r = run_path(&missing, &[]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("cannot read"), "{}", r.stderr);
    assert!(r.stdout.is_empty());
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
    assert_eq!(run_path(dir, &[]).code, 2);
    let r = run_bytes(&[0xff, 0xfe, b'{', 0x80], "json", &[]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("UTF-8"), "{}", r.stderr);
}

#[test]
fn jsonl_reports_lines_and_most_severe_code() {
    let one = |s: &str| s.replace('\n', " ");
    let bad = simple_with("bu", "[3, -1]");
    // good, blank, infeasible, bad (line 4), too big (line 5)
    let text = format!(
        "{}\n\n{}\n{}\n{}\n",
        one(SIMPLE),
        one(INFEASIBLE),
        bad,
        identity_problem(200, 0)
    );
    let r = run_bytes(text.as_bytes(), "jsonl", &[]);
    assert_eq!(r.code, 2, "2 beats 5 and 3: {}", r.stdout);
    let recs = r.records();
    assert_eq!(recs.len(), 4, "blank line skipped: {}", r.stdout);
    let statuses: Vec<&str> = recs
        .iter()
        .map(|r| r["status"].as_str().unwrap_or(""))
        .collect();
    assert_eq!(
        statuses,
        ["optimal", "infeasible", "invalid_input", "unsupported"]
    );
    assert!(r.stderr.contains("line 4: bl[1] > bu[1]"), "{}", r.stderr);
    assert_eq!(
        recs[2]["name"].as_str().expect("name").rsplit(':').next(),
        Some("4")
    );

    let text = format!("{}\n{}\n", one(INFEASIBLE), identity_problem(200, 0));
    assert_eq!(
        run_bytes(text.as_bytes(), "jsonl", &[]).code,
        5,
        "5 beats 3"
    );
    // SIMPLE needs 3 working-set changes, this infeasible one is detected within 2.
    let quick_infeasible =
        r#"{"name":"inf1","n":1,"H":[[1]],"f":[0],"A":[[1]],"bl":[1],"bu":[null],"ub":[0]}"#;
    let text = format!("{}\n{quick_infeasible}\n", one(SIMPLE));
    let r = run_bytes(text.as_bytes(), "jsonl", &["--max-iter", "2"]);
    let statuses: Vec<Value> = r.records().iter().map(|r| r["status"].clone()).collect();
    assert_eq!(statuses, ["iteration_limit", "infeasible"], "{}", r.stdout);
    assert_eq!(r.code, 3, "3 beats 4");
}

#[test]
fn garbage_never_panics() {
    let inputs: [&[u8]; 8] = [
        b"\0\0\0",
        b"{{{{{{{{{{{{{{{{{{",
        b"{\"n\":",
        b"null",
        b"{\"n\": 1e3}",
        b"{\"n\": 18446744073709551616, \"H\": [], \"f\": []}",
        b"\xef\xbb\xbf{}",
        b"{\"n\": 1, \"H\": [[1]], \"f\": [1], \"A\": [[1]], \"bl\": [null], \"bu\": [null]} x",
    ];
    for bytes in inputs {
        for ext in ["json", "jsonl"] {
            let r = run_bytes(bytes, ext, &["--solver", "both"]);
            assert_eq!(r.code, 2, "{:?}: {} {}", bytes, r.stdout, r.stderr);
        }
    }
    let deep = "[".repeat(100_000);
    assert_eq!(run_json(&deep, &[]).code, 2);
}

#[test]
fn usage_errors_exit_2() {
    let out = Command::new(env!("CARGO_BIN_EXE_wbc"))
        .args(["qp", "solve", "x.json", "--solver", "gurobi"])
        .output()
        .expect("run");
    assert_eq!(out.status.code(), Some(2));
    let out = Command::new(env!("CARGO_BIN_EXE_wbc"))
        .args(["qp", "solve", "--help"])
        .output()
        .expect("run");
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stdout).contains("--max-iter"));
}

/// `wbc qp solve -` with `input` on standard input.
fn solve_stdin(input: &[u8]) -> Run {
    use std::io::Write as _;
    let mut child = Command::new(env!("CARGO_BIN_EXE_wbc"))
        .args(["qp", "solve", "-"])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run wbc");
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(input)
        .expect("write stdin");
    let out = child.wait_with_output().expect("wait");
    finished(out)
}

/// `-` reads standard input: one JSON document (over several lines), or one problem per line.
#[test]
fn dash_reads_standard_input() {
    let solve = |input: &str| solve_stdin(input.as_bytes());
    // SIMPLE as written spans several lines: one document.
    let r = solve(SIMPLE);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let recs = r.records();
    assert_eq!(recs.len(), 1);
    assert_eq!(recs[0]["name"], "simple");
    let x: Vec<f64> = serde_json::from_value(recs[0]["x"].clone()).unwrap();
    for (a, b) in x.iter().zip(SIMPLE_X) {
        assert!((a - b).abs() < 1e-9);
    }
    // Two problems, one per line; the unnamed one is labelled by its line.
    let one_line = SIMPLE.replace('\n', " ");
    let unnamed = INFEASIBLE
        .replace("\"name\": \"infeasible\", ", "")
        .replace('\n', " ");
    let r = solve(&format!("{one_line}\n{unnamed}\n"));
    assert_eq!(r.code, 3, "{}", r.stderr);
    let recs = r.records();
    assert_eq!(recs.len(), 2);
    assert_eq!(recs[1]["name"], "stdin:2");
    assert_eq!(recs[1]["status"], "infeasible");
    // Garbage on stdin is invalid input, not a panic.
    let r = solve("{ not json");
    assert_eq!(r.code, 2);
}
