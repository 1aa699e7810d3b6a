//! Issue 11's `wbc qp gen`, end to end: the built binary writes the benchmark families, which
//! read back through the exchange-format reader as the generators' problems bit for bit.

mod common;

use common::cli::wbc;
use wbc_host::bench_families::{self, Mode, FAMILIES, N40, N8};
use wbc_host::dense::DenseQp;
use wbc_host::gen::{drifting_sequence_opts, random_qp, RandomQpOptions};
use wbc_host::qpjson::parse_jsonl;

/// `wbc qp gen ARGS` on standard output, which must succeed, read back by the project's reader.
fn gen(args: &[&str]) -> (String, Vec<DenseQp>) {
    let run = wbc(&[&["qp", "gen"], args].concat());
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(run.stderr.is_empty(), "{}", run.stderr);
    let problems = parse_jsonl(&run.stdout)
        .into_iter()
        .map(|e| e.problem.expect("a valid problem"))
        .collect();
    (run.stdout, problems)
}

/// Every number of `qp` by its bits (so `-0.0` and `0.0` differ, and NaN would be seen).
fn bits(qp: &DenseQp) -> Vec<Vec<u64>> {
    [&qp.h, &qp.f, &qp.a, &qp.bl, &qp.bu, &qp.lb, &qp.ub]
        .iter()
        .map(|v| v.iter().map(|x| x.to_bits()).collect())
        .collect()
}

fn assert_same(got: &DenseQp, want: &DenseQp, name: &str) {
    assert_eq!(got.name.as_deref(), Some(name));
    assert_eq!((got.n, got.m), (want.n, want.m), "{name}");
    assert!(bits(got) == bits(want), "{name}: not bit for bit");
}

/// The definition, written out here independently of `bench_families`: `random_qp`
/// with a box on every variable.
fn opts() -> RandomQpOptions {
    RandomQpOptions {
        bounded_var_prob: 1.0,
        ..RandomQpOptions::default()
    }
}

#[test]
fn cold_families_read_back_as_the_bench_problems_bit_for_bit() {
    for (family, n, m_eq, m_ineq) in [("n8", 8, 4, 8), ("n40", 40, 20, 60)] {
        let (_, problems) = gen(&[family, "--seed", "123", "--count", "3"]);
        assert_eq!(problems.len(), 3);
        for (k, qp) in problems.iter().enumerate() {
            let want = random_qp(123 + k as u64, n, m_eq, m_ineq, &opts());
            assert_same(qp, &want, &format!("{family}-s123-k{k}"));
        }
    }
}

#[test]
fn drift_families_are_one_drifting_sequence_bit_for_bit() {
    for (family, n, m_eq, m_ineq) in [("n8-drift", 8, 4, 8), ("n40-drift", 40, 20, 60)] {
        let (_, problems) = gen(&[family, "--seed", "77", "--count", "5"]);
        let want = drifting_sequence_opts(77, n, m_eq, m_ineq, 5, 0.01, &opts());
        assert_eq!(problems.len(), 5);
        for (k, (qp, w)) in problems.iter().zip(&want).enumerate() {
            assert_same(qp, w, &format!("{family}-s77-k{k}"));
        }
        // Consecutive steps share H and A and differ in f.
        assert!(bits(&problems[0])[0] == bits(&problems[4])[0]);
        assert!(bits(&problems[0])[2] == bits(&problems[4])[2]);
        assert!(bits(&problems[0])[1] != bits(&problems[1])[1]);
    }
}

#[test]
fn defaults_are_the_benchmarks_seeds_and_pool_sizes() {
    let (_, n8) = gen(&["n8"]);
    assert_eq!(n8.len(), 64);
    assert_same(&n8[63], &random_qp(8_063, 8, 4, 8, &opts()), "n8-s8000-k63");
    let (text, _) = gen(&["n8", "--seed", "8000", "--count", "64"]);
    assert_eq!(gen(&["n8"]).0, text);
    let (_, n40) = gen(&["n40", "--count", "1"]);
    assert_same(
        &n40[0],
        &random_qp(40_000, 40, 20, 60, &opts()),
        "n40-s40000-k0",
    );
    // A drift family's default is the bench's first sequence (seed + 1000), 32 steps.
    let (_, d) = gen(&["n8-drift"]);
    assert_eq!(d.len(), 32);
    let want = drifting_sequence_opts(9_000, 8, 4, 8, 32, 0.01, &opts());
    assert_same(&d[31], &want[31], "n8-drift-s9000-k31");
    let (_, d) = gen(&["n40-drift", "--count", "2"]);
    let want = drifting_sequence_opts(41_000, 40, 20, 60, 2, 0.01, &opts());
    assert_same(&d[1], &want[1], "n40-drift-s41000-k1");
    // The module's constants say the same.
    assert_eq!((N8.n, N8.m_eq, N8.m_ineq, N8.seed), (8, 4, 8, 8_000));
    assert_eq!(
        (N40.n, N40.m_eq, N40.m_ineq, N40.seed),
        (40, 20, 60, 40_000)
    );
}

#[test]
fn every_family_has_its_sizes_and_boxes() {
    for f in FAMILIES {
        let (text, problems) = gen(&[f.name, "--count", "8"]);
        assert_eq!(text.lines().count(), 8, "{}: one problem per line", f.name);
        for qp in &problems {
            let s = f.size;
            assert_eq!((qp.n, qp.m), (s.n, s.m_eq + s.m_ineq), "{}", f.name);
            let eq = (0..qp.m).filter(|&i| qp.bl[i] == qp.bu[i]).count();
            assert_eq!(eq, s.m_eq, "{}: equalities", f.name);
            // The equalities come first; every row of A has a finite side.
            assert!((0..s.m_eq).all(|i| qp.bl[i] == qp.bu[i]));
            assert!((0..qp.m).all(|i| qp.bl[i].is_finite() || qp.bu[i].is_finite()));
            // A box on every variable: each side finite with probability 0.9.
            let finite = qp.lb.iter().chain(&qp.ub).filter(|v| v.is_finite()).count();
            assert!(finite >= qp.n, "{}: {finite} finite bounds", f.name);
        }
        // Unbounded sides are written as null (some rows are one-sided, some boxes open).
        assert!(text.contains("null"), "{}", f.name);
        assert!(!text.contains("inf") && !text.contains("NaN"), "{}", f.name);
        if f.mode == Mode::Drift {
            assert!(problems
                .windows(2)
                .all(|w| w[0].h == w[1].h && w[0].a == w[1].a));
        }
    }
}

#[test]
fn same_seed_same_output_other_seed_other_output() {
    for f in ["n8", "n8-drift"] {
        let a = gen(&[f, "--seed", "5", "--count", "4"]).0;
        assert_eq!(a, gen(&[f, "--seed", "5", "--count", "4"]).0, "{f}");
        let b = gen(&[f, "--seed", "6", "--count", "4"]).0;
        assert_ne!(a, b, "{f}");
        let (_, pa) = gen(&[f, "--seed", "5", "--count", "4"]);
        let (_, pb) = gen(&[f, "--seed", "6", "--count", "4"]);
        assert!(pa.iter().zip(&pb).all(|(p, q)| bits(p) != bits(q)), "{f}");
        // A shorter run is a prefix of a longer one.
        let short = gen(&[f, "--seed", "5", "--count", "2"]).0;
        assert!(a.starts_with(&short), "{f}");
    }
}

#[test]
fn out_writes_the_same_lines_to_a_file() {
    let path = common::cli::tmp_path("cli_qp_gen", "jsonl");
    let p = path.to_str().expect("utf-8 path");
    let run = wbc(&["qp", "gen", "n40-drift", "--count", "3", "--out", p]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(run.stdout.is_empty() && run.stderr.is_empty());
    let text = std::fs::read_to_string(&path).expect("written");
    assert_eq!(text, gen(&["n40-drift", "--count", "3"]).0);
    // `-` is standard output.
    assert_eq!(
        gen(&["n8", "--count", "2", "--out", "-"]).0,
        gen(&["n8", "--count", "2"]).0
    );
}

#[test]
fn generated_files_solve_cold_and_warm() {
    for (f, warm) in [("n8", false), ("n40", false), ("n8-drift", true)] {
        let path = common::cli::tmp_path("cli_qp_gen", "jsonl");
        let p = path.to_str().expect("utf-8 path");
        let run = wbc(&["qp", "gen", f, "--count", "4", "--out", p]);
        assert_eq!(run.code, 0, "{}", run.stderr);
        let mut args = vec!["qp", "solve", p];
        if warm {
            args.push("--warm");
        }
        let run = wbc(&args);
        assert_eq!(run.code, 0, "{f}: {}", run.stderr);
        assert_eq!(run.stdout.lines().count(), 4);
        let first: serde_json::Value =
            serde_json::from_str(run.stdout.lines().next().expect("a line")).expect("json");
        assert_eq!(first["name"], format!("{f}-s{}-k0", default_seed(f)));
        assert_eq!(first["status"], "optimal");
    }
}

/// A drifting sequence keeps `H` and `A`, so `--warm` solves its steps after the first with
/// the factors kept (`solve_update`): the answers must be the cold solves', to the agreement
/// of two certified solutions of a strictly convex QP (`1e3 kkt_tol`, as `tests/qp_update.rs`
/// justifies: `H`'s smallest eigenvalue is `1e-3`).
#[test]
fn a_drifting_sequence_warm_matches_cold() {
    let path = common::cli::tmp_path("cli_qp_gen", "jsonl");
    let p = path.to_str().expect("utf-8 path");
    let run = wbc(&["qp", "gen", "n40-drift", "--count", "12", "--out", p]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let lines = |args: &[&str]| -> Vec<serde_json::Value> {
        let run = wbc(&[&["qp", "solve", p], args].concat());
        assert_eq!(run.code, 0, "{args:?}: {}", run.stderr);
        run.stdout
            .lines()
            .map(|l| serde_json::from_str(l).expect("json"))
            .collect()
    };
    let (cold, warm) = (lines(&[]), lines(&["--warm"]));
    assert_eq!((cold.len(), warm.len()), (12, 12));
    let x = |v: &serde_json::Value| -> Vec<f64> {
        v["x"]
            .as_array()
            .expect("x")
            .iter()
            .map(|e| e.as_f64().expect("number"))
            .collect()
    };
    for (c, w) in cold.iter().zip(&warm) {
        assert_eq!(
            (&c["status"], &w["status"]),
            (&"optimal".into(), &"optimal".into())
        );
        let (xc, xw) = (x(c), x(w));
        let scale = 1.0 + xc.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let d = xc
            .iter()
            .zip(&xw)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(d <= 1e-5 * scale, "{}: {d:e}", c["name"]);
    }
}

fn default_seed(name: &str) -> u64 {
    bench_families::family(name).expect("family").default_seed()
}

/// `wbc qp gen ARGS` must fail with exit 2, nothing on standard output, and a message on
/// standard error containing every needle.
fn expect_usage_error(args: &[&str], needles: &[&str]) {
    let run = wbc(&[&["qp", "gen"], args].concat());
    assert_eq!(run.code, 2, "{args:?}: {}", run.stderr);
    assert!(run.stdout.is_empty(), "{args:?}: {}", run.stdout);
    for n in needles {
        assert!(
            run.stderr.contains(n),
            "{args:?}: {n:?} not in {}",
            run.stderr
        );
    }
}

#[test]
fn bad_arguments_exit_2_with_a_message() {
    expect_usage_error(
        &["n9"],
        &["unknown family 'n9'", "n8, n40, n8-drift, n40-drift"],
    );
    expect_usage_error(&[], &["FAMILY"]);
    expect_usage_error(&["n8", "--count", "0"], &["--count must be at least 1"]);
    expect_usage_error(&["n8", "--count", "two"], &["--count"]);
    expect_usage_error(&["n8", "--seed", "-3"], &["-3"]);
    expect_usage_error(&["n8", "--seed", "1.5"], &["--seed"]);
    expect_usage_error(
        &["n8", "--seed", &u64::MAX.to_string(), "--count", "2"],
        &["does not fit in 64 bits"],
    );
    expect_usage_error(&["n8", "--frobnicate"], &["--frobnicate"]);
    // Unwritable outputs: a missing folder, a folder.
    let missing = common::cli::tmp_path("cli_qp_gen", "d").join("no/such/dir/x.jsonl");
    let m = missing.to_str().expect("utf-8");
    expect_usage_error(&["n8", "--out", m], &["cannot create", "x.jsonl"]);
    let dir = std::env::temp_dir();
    let d = dir.to_str().expect("utf-8");
    expect_usage_error(&["n8", "--out", d], &["cannot create"]);
}
