//! Property tests of the exchange-format reader: whatever it is fed (arbitrary bytes, strings,
//! JSON-like token soup, mutated valid documents, valid documents with a field replaced by an
//! arbitrary JSON value) it returns `Ok` or a [`QpFormatError`] and never panics; every `Ok`
//! satisfies the format's invariants (convexity within `PSD_TOL` included); a leading UTF-8
//! byte-order mark changes no outcome; and writing then reading a valid problem is lossless.

use proptest::prelude::*;
use serde_json::Value;
use wbc_host::dense::DenseQp;
use wbc_host::qpjson::{
    parse_jsonl, parse_problem, parse_problem_bytes, to_json, Curvature, QpFormatError, PSD_TOL,
};

const SIMPLE: &str = r#"{"name": "simple", "n": 3,
  "H": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "f": [-1, -2, -3],
  "A": [[1, 1, 1], [1, -1, 0]], "bl": [3, -0.5], "bu": [3, null],
  "lb": [0, 0, 0], "ub": [null, null, 1.5]}"#;

const KEYS: [&str; 9] = ["name", "n", "H", "f", "A", "bl", "bu", "lb", "ub"];

/// What every accepted problem must satisfy.
fn check_invariants(qp: &DenseQp) -> Result<(), TestCaseError> {
    prop_assert!(qp.n >= 1);
    prop_assert!(qp.check_lengths().is_ok(), "{:?}", qp.check_lengths());
    prop_assert!(qp.h.iter().chain(&qp.f).chain(&qp.a).all(|v| v.is_finite()));
    for (l, u) in qp.bl.iter().zip(&qp.bu).chain(qp.lb.iter().zip(&qp.ub)) {
        prop_assert!(!l.is_nan() && !u.is_nan() && l <= u, "{l} > {u}");
        prop_assert!(*l < f64::INFINITY && *u > f64::NEG_INFINITY);
    }
    let n = qp.n;
    let hmax = qp.h.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    for i in 0..n {
        for j in 0..i {
            prop_assert!((qp.h[i * n + j] - qp.h[j * n + i]).abs() <= 1e-9 * (1.0 + hmax));
        }
    }
    // Convex within the reader's tolerance.
    let c = Curvature::of(&qp.h, n).expect("finite H has finite eigenvalues");
    prop_assert!(c.min_eigenvalue >= -PSD_TOL * c.scale(), "{c:?}");
    // Writing an accepted problem and reading it back gives it again.
    prop_assert_eq!(parse_problem(&to_json(qp)), Ok(qp.clone()));
    Ok(())
}

/// An error must say something, and render without panicking.
fn check_error(e: &QpFormatError) -> Result<(), TestCaseError> {
    prop_assert!(!e.message.is_empty());
    prop_assert!(!e.to_string().is_empty());
    Ok(())
}

fn check_outcome(r: &Result<DenseQp, QpFormatError>) -> Result<(), TestCaseError> {
    match r {
        Ok(qp) => check_invariants(qp),
        Err(e) => check_error(e),
    }
}

/// Arbitrary JSON values, biased towards what the reader has to reject carefully.
fn json_value() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        any::<i64>().prop_map(Value::from),
        any::<u64>().prop_map(Value::from),
        (-4i32..4).prop_map(Value::from),
        any::<f64>().prop_filter_map("finite", |f| serde_json::Number::from_f64(f)
            .map(Value::Number)),
        prop::sample::select(vec!["NaN", "Infinity", "-Infinity", "1e999", "3", ""])
            .prop_map(|s| Value::String(s.into())),
        "\\PC{0,8}".prop_map(Value::String),
    ];
    leaf.prop_recursive(3, 32, 6, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(Value::Array),
            // Matrix-like: rows of small numbers, often of the right size.
            prop::collection::vec(prop::collection::vec(-3i32..3, 0..4), 0..4)
                .prop_map(|rows| serde_json::json!(rows)),
            prop::collection::vec(("[a-zA-Z]{1,3}", inner), 0..4)
                .prop_map(|kv| Value::Object(kv.into_iter().collect())),
        ]
    })
}

/// A valid problem: `H = B'B` (semidefinite, symmetric by construction), consistent bounds.
fn valid_problem() -> impl Strategy<Value = DenseQp> {
    (1usize..6, 0usize..5).prop_flat_map(|(n, m)| {
        let num = -10.0f64..10.0;
        let maybe = prop_oneof![3 => num.clone().prop_map(Some), 1 => Just(None)];
        (
            prop::collection::vec(num.clone(), n * n),
            prop::collection::vec(num.clone(), n),
            prop::collection::vec(num.clone(), m * n),
            prop::collection::vec((maybe.clone(), maybe.clone(), any::<bool>()), m),
            prop::collection::vec((maybe.clone(), maybe), n),
            prop::option::of("[a-z0-9 ]{0,10}"),
        )
            .prop_map(move |(b, f, a, rows, vars, name)| {
                let mut h = vec![0.0; n * n];
                for i in 0..n {
                    for j in 0..n {
                        h[i * n + j] = (0..n).map(|k| b[k * n + i] * b[k * n + j]).sum();
                    }
                }
                for i in 0..n {
                    for j in 0..i {
                        h[j * n + i] = h[i * n + j];
                    }
                }
                let order = |lo: Option<f64>, hi: Option<f64>| match (lo, hi) {
                    (Some(l), Some(u)) => (l.min(u), l.max(u)),
                    (l, u) => (l.unwrap_or(f64::NEG_INFINITY), u.unwrap_or(f64::INFINITY)),
                };
                let (mut bl, mut bu) = (Vec::new(), Vec::new());
                for (lo, hi, eq) in rows {
                    let (l, u) = order(lo, hi);
                    let (l, u) = if eq && l.is_finite() { (l, l) } else { (l, u) };
                    bl.push(l);
                    bu.push(u);
                }
                let (lb, ub) = vars.into_iter().map(|(l, u)| order(l, u)).unzip();
                DenseQp {
                    name,
                    n,
                    h,
                    f,
                    m,
                    a,
                    bl,
                    bu,
                    lb,
                    ub,
                }
            })
    })
}

#[derive(Clone, Debug)]
enum Mutation {
    Delete(usize),
    Insert(usize, u8),
    Replace(usize, u8),
    Duplicate(usize, usize),
    Truncate(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let byte = prop_oneof![
        prop::sample::select(b"[]{}\",:0123456789eE.+-nul \\".to_vec()),
        any::<u8>(),
    ];
    prop_oneof![
        any::<usize>().prop_map(Mutation::Delete),
        (any::<usize>(), byte.clone()).prop_map(|(p, b)| Mutation::Insert(p, b)),
        (any::<usize>(), byte).prop_map(|(p, b)| Mutation::Replace(p, b)),
        (any::<usize>(), 1usize..16).prop_map(|(p, l)| Mutation::Duplicate(p, l)),
        any::<usize>().prop_map(Mutation::Truncate),
    ]
}

fn apply(bytes: &mut Vec<u8>, m: &Mutation) {
    let len = bytes.len();
    if len == 0 {
        if let Mutation::Insert(_, b) = m {
            bytes.push(*b);
        }
        return;
    }
    match *m {
        Mutation::Delete(p) => {
            bytes.remove(p % len);
        }
        Mutation::Insert(p, b) => bytes.insert(p % (len + 1), b),
        Mutation::Replace(p, b) => bytes[p % len] = b,
        Mutation::Duplicate(p, l) => {
            let start = p % len;
            let end = (start + l).min(len);
            let piece = bytes[start..end].to_vec();
            let at = end;
            bytes.splice(at..at, piece);
        }
        Mutation::Truncate(p) => bytes.truncate(p % len),
    }
}

/// Positions where a number token starts in `text`.
fn number_starts(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = (b[i].is_ascii_digit() || b[i] == b'-')
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'.'));
        if starts {
            let mut j = i + 1;
            while j < b.len() && (b[j].is_ascii_digit() || b"eE.+-".contains(&b[j])) {
                j += 1;
            }
            out.push((i, j));
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
        check_outcome(&parse_problem_bytes(&bytes))?;
    }

    #[test]
    fn arbitrary_strings_never_panic(text in "\\PC{0,256}") {
        check_outcome(&parse_problem(&text))?;
        for entry in parse_jsonl(&text) {
            check_outcome(&entry.problem)?;
            if let Err(e) = &entry.problem {
                prop_assert_eq!(e.line, entry.line);
            }
        }
    }

    #[test]
    fn json_token_soup_never_panics(
        text in "[\\[\\]{}\",:0-9eE.+\\- nultrfsaHAbl]{0,200}",
    ) {
        check_outcome(&parse_problem(&text))?;
    }

    #[test]
    fn mutated_valid_documents_never_panic(
        qp in valid_problem(),
        use_simple in any::<bool>(),
        muts in prop::collection::vec(mutation(), 1..6),
    ) {
        let base = if use_simple { SIMPLE.to_string() } else { to_json(&qp) };
        let mut bytes = base.into_bytes();
        for m in &muts {
            apply(&mut bytes, m);
        }
        check_outcome(&parse_problem_bytes(&bytes))?;
    }

    #[test]
    fn hostile_number_substitution_is_refused_with_a_position(
        pick in any::<prop::sample::Index>(),
        token in prop::sample::select(vec![
            "1e999", "-1e999", "\"NaN\"", "NaN", "Infinity", "\"inf\"", "-", "1e", "01",
            "1.", ".5", "0x10", "true", "{}", "[]", "\"1\"",
        ]),
    ) {
        let spots = number_starts(SIMPLE);
        let (s, e) = spots[pick.index(spots.len())];
        let text = format!("{}{}{}", &SIMPLE[..s], token, &SIMPLE[e..]);
        let err = parse_problem(&text).expect_err("every token above is invalid somewhere");
        check_error(&err)?;
        // Either a field is named or the JSON syntax position is given.
        prop_assert!(!err.path.is_empty() || err.line.is_some(), "{}", err);
    }

    #[test]
    fn replaced_field_gives_ok_or_a_named_error(
        key in prop::sample::select(KEYS.iter().copied().chain(["x", "h"]).collect::<Vec<_>>()),
        value in json_value(),
        remove in any::<bool>(),
    ) {
        let mut doc: serde_json::Map<String, Value> =
            serde_json::from_str(SIMPLE).expect("valid");
        if remove {
            doc.remove(key);
        } else {
            doc.insert(key.to_string(), value);
        }
        let text = Value::Object(doc.clone()).to_string();
        match parse_problem(&text) {
            Ok(qp) => check_invariants(&qp)?,
            Err(e) => {
                check_error(&e)?;
                // The document is a syntactically valid object: the error names a field, and
                // that field (the root of its path) is one of the format's or the document's.
                let root = e.path.split('[').next().unwrap_or("");
                prop_assert!(!root.is_empty(), "unnamed error: {}", e);
                prop_assert!(
                    KEYS.contains(&root) || doc.contains_key(root),
                    "error names {root:?}: {e}"
                );
            }
        }
    }

    #[test]
    fn a_leading_byte_order_mark_changes_nothing(
        qp in valid_problem(),
        muts in prop::collection::vec(mutation(), 0..3),
    ) {
        let mut bytes = to_json(&qp).into_bytes();
        for m in &muts {
            apply(&mut bytes, m);
        }
        let plain = parse_problem_bytes(&bytes);
        let marked = parse_problem_bytes(&[b"\xef\xbb\xbf", &bytes[..]].concat());
        prop_assert_eq!(plain.is_ok(), marked.is_ok(), "{:?} / {:?}", plain, marked);
        if let (Ok(a), Ok(b)) = (&plain, &marked) {
            prop_assert_eq!(a, b);
        }
    }

    #[test]
    fn valid_problems_round_trip(qp in valid_problem()) {
        let text = to_json(&qp);
        let back = parse_problem(&text);
        prop_assert_eq!(back.as_ref(), Ok(&qp), "{}", text);
        check_invariants(&qp)?;
    }
}
