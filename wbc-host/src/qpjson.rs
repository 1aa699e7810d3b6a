//! Reader and writer of the QP exchange format (`docs/qp-json.md`).
//!
//! One dense convex QP per `.json` file, or one per line of a `.jsonl` file:
//!
//! ```text
//! {"name": "demo", "n": 2, "H": [[1, 0], [0, 1]], "f": [-1, -1],
//!  "A": [[1, 1]], "bl": [null], "bu": [1], "lb": [0, 0], "ub": [10, null]}
//! ```
//!
//! # What the reader accepts
//!
//! The reader is strict: every deviation from the spec is a [`QpFormatError`] whose
//! [`path`](QpFormatError::path) names the field (`H[2][1]`, `f`, `bl[3]`, ...). In detail:
//!
//! * The document must be one JSON object; anything after it (other than whitespace) is an
//!   error. Nesting deeper than 128 levels is refused (serde_json's recursion limit).
//! * **Keys**: `name`, `n`, `H`, `f`, `A`, `bl`, `bu`, `lb`, `ub`, case-sensitive. An
//!   **unknown key** is an error (a misspelt `"Ub"` would otherwise silently drop constraints),
//!   and so is a **duplicate key** (JSON leaves its meaning open).
//! * `name` (optional): a string.
//! * `n` (required): an integer `>= 1` written without fraction or exponent (`3`, not `3.0`).
//! * `H` (required): `n` arrays of `n` finite numbers, symmetric within
//!   [`SYMMETRY_TOL`]` * max|H|` (the kernel's default tolerance) and positive
//!   semidefinite within [`PSD_TOL`]: see [Convexity](#convexity).
//! * `f` (required): `n` finite numbers.
//! * `A` (optional, default no rows): `m >= 0` arrays of `n` finite numbers.
//! * `bl`, `bu`: required when `A` has rows (each of length `m`), optional (and then empty)
//!   when `A` is absent or `[]`; each entry a finite number or `null` (unbounded). `bl[i] >
//!   bu[i]` is an error; `bl[i] == bu[i]` is an equality.
//! * `lb`, `ub` (optional, default unbounded): `n` entries, each a finite number or `null`;
//!   `lb[j] > ub[j]` is an error.
//! * **Numbers** must be finite JSON numbers. A number too large for `f64` (`1e999`) is an
//!   error naming its position; so are strings (`"NaN"`, `"Infinity"`, `"1.5"`), booleans,
//!   objects, and `null` where a bound is not allowed.
//! * **Byte-order mark**: one UTF-8 byte-order mark (`EF BB BF`, U+FEFF) at the very start of
//!   the input is skipped, as editors on Windows write it. Anywhere else (at the start of a
//!   later `.jsonl` line, say, after concatenating files) it is refused with a message that
//!   names it.
//! * **Empty input**: [`parse_bytes`] and [`parse_file`] refuse an input with no problem in it
//!   (empty, or only whitespace and blank lines) with the message `SOURCE: no problems`.
//!
//! Sizes and magnitudes are not checked against any solver's limits; that is the caller's
//! business. In particular every finite `f64` is accepted, also beyond the kernel solver's
//! input range (`Settings::max_abs_input`, `1e100` in `f64`): the `wbc` tool reports that as
//! the kernel's limit, and Clarabel solves such problems.
//!
//! # Convexity
//!
//! The reader computes the eigenvalues of the symmetrised `(H + H') / 2` in `f64` (nalgebra's
//! symmetric eigen decomposition, on `H / max|H|` so that nothing overflows) and compares the
//! smallest, `lambda_min`, with the scale `s = ||H||_2` (the largest eigenvalue magnitude;
//! relative, so the verdict is the same for `H` scaled by any power of ten):
//!
//! * `lambda_min < -`[`PSD_TOL`]` * s`: refused, the message giving `lambda_min`;
//! * `-PSD_TOL * s <= lambda_min < -`[`PSD_ROUNDOFF`]` * s`: accepted with a warning
//!   ([`FileEntry::warning`], see [`convexity_warning`]) that results must carry: `H` is
//!   indefinite, only slightly, and a solver's "optimal" point is a KKT point, not necessarily
//!   the minimum;
//! * `lambda_min >= -PSD_ROUNDOFF * s`: positive semidefinite up to the round-off of the
//!   eigenvalue computation itself; accepted silently.
//!
//! # Robustness
//!
//! No input makes the reader panic: any bytes give `Ok` or a [`QpFormatError`]
//! (see `tests/qpjson_proptest.rs`). Memory use is proportional to the input's length.

use std::cell::RefCell;
use std::fmt;
use std::path::Path;

use serde::de::{self, DeserializeSeed, MapAccess, SeqAccess, Visitor};
use serde::Serialize;

use crate::dense::DenseQp;

/// Symmetry tolerance of the reader: `|H[i][j] - H[j][i]| <= SYMMETRY_TOL * max|H|`
/// (relative, as the kernel's: the same for `H` scaled by any power of ten).
/// Equal to the kernel's default `Settings::<f64>::symmetry_tol`.
pub const SYMMETRY_TOL: f64 = 1e-9;

/// Convexity tolerance of the reader: `H` is refused as not positive semidefinite when the
/// smallest eigenvalue of `(H + H') / 2` is below `-PSD_TOL * ||H||_2`.
///
/// `1e-6` is the allowance the kernel solver itself grants (it takes `H` as convex when
/// `H + prox_rho * max H_ii * I` has a Cholesky factor, `prox_rho = 1e-6`; `max H_ii <=
/// ||H||_2`, so the kernel may still refuse what the reader lets through, never the other way
/// round for a diagonal `H`). It also admits data
/// rounded to `f32`, as the firmware's QPs are: rounding moves the eigenvalues of a
/// semidefinite `H` by at most `n * 6e-8 * ||H||_2` (Weyl), below `1e-6 * ||H||_2` up to
/// `n = 16`. Between [`PSD_ROUNDOFF`] and this tolerance a problem is accepted with a
/// warning.
pub const PSD_TOL: f64 = 1e-6;

/// Round-off floor of the convexity test: a smallest eigenvalue at or above
/// `-PSD_ROUNDOFF * ||H||_2` counts as zero and gives no warning.
///
/// The eigenvalues of a symmetric matrix computed in `f64` are the exact ones of a matrix
/// within a small multiple of `n * eps * ||H||_2` (`eps = 2.2e-16`): `2.8e-14 * ||H||_2` for
/// the kernel's largest `n = 128`, `2.2e-13` for `n = 1000`; so a semidefinite `H` (a
/// rank-deficient `B'B`, say) shows eigenvalues of that size and either sign, and `1e-12`
/// leaves a margin above them.
pub const PSD_ROUNDOFF: f64 = 1e-12;

/// Why a text is not a valid exchange-format problem.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct QpFormatError {
    /// 1-based line of the input where the problem is: the line of a `.jsonl` file, or the
    /// line of a JSON syntax error in a `.json` document. `None` when not known.
    pub line: Option<usize>,
    /// 1-based column of a JSON syntax error within its line, when known.
    pub column: Option<usize>,
    /// The offending field with indices, e.g. `H[2][1]`, `bl[3]`, `n`; empty when the error
    /// concerns the document as a whole (e.g. it is not an object).
    pub path: String,
    /// What is wrong.
    pub message: String,
}

impl QpFormatError {
    /// An error about the input as a whole (no field, no position).
    pub fn message(message: impl Into<String>) -> Self {
        Self::at("", message)
    }

    fn at(path: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            line: None,
            column: None,
            path: path.into(),
            message: message.into(),
        }
    }

    /// The same error, attributed to line `line` of a file (keeps a column if one is known).
    pub fn on_line(mut self, line: usize) -> Self {
        self.line = Some(line);
        self
    }
}

impl fmt::Display for QpFormatError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.line, self.column) {
            (Some(l), Some(c)) => write!(f, "line {l}, column {c}: ")?,
            (Some(l), None) => write!(f, "line {l}: ")?,
            (None, Some(c)) => write!(f, "column {c}: ")?,
            (None, None) => {}
        }
        // Messages such as "bl[3] > bu[3] (...)" already start with their path.
        if self.path.is_empty() || self.message.starts_with(&self.path) {
            f.write_str(&self.message)
        } else {
            write!(f, "{}: {}", self.path, self.message)
        }
    }
}

impl std::error::Error for QpFormatError {}

// ---------------------------------------------------------------------------------------------
// A JSON tree that keeps duplicate keys, and records where the parser was when it failed.

#[derive(Debug)]
enum Node {
    Null,
    Bool(bool),
    U64(u64),
    I64(i64),
    F64(f64),
    Str(String),
    Arr(Vec<Node>),
    Obj(Vec<(String, Node)>),
}

#[derive(Debug, Clone)]
enum Seg {
    Key(String),
    Index(usize),
}

fn path_string(segs: &[Seg]) -> String {
    let mut s = String::new();
    for seg in segs {
        match seg {
            Seg::Key(k) if s.is_empty() => s.push_str(k),
            Seg::Key(k) => {
                s.push('.');
                s.push_str(k);
            }
            Seg::Index(i) => {
                s.push('[');
                s.push_str(&i.to_string());
                s.push(']');
            }
        }
    }
    s
}

/// Deserializes one [`Node`], pushing path segments while descending; on success every
/// segment is popped again, so after an error the stack names the place of the failure.
struct NodeSeed<'a> {
    path: &'a RefCell<Vec<Seg>>,
}

impl<'de> DeserializeSeed<'de> for NodeSeed<'_> {
    type Value = Node;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Node, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for NodeSeed<'_> {
    type Value = Node;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("any JSON value")
    }
    fn visit_unit<E>(self) -> Result<Node, E> {
        Ok(Node::Null)
    }
    fn visit_none<E>(self) -> Result<Node, E> {
        Ok(Node::Null)
    }
    fn visit_bool<E>(self, v: bool) -> Result<Node, E> {
        Ok(Node::Bool(v))
    }
    fn visit_u64<E>(self, v: u64) -> Result<Node, E> {
        Ok(Node::U64(v))
    }
    fn visit_i64<E>(self, v: i64) -> Result<Node, E> {
        Ok(Node::I64(v))
    }
    fn visit_f64<E>(self, v: f64) -> Result<Node, E> {
        Ok(Node::F64(v))
    }
    fn visit_str<E>(self, v: &str) -> Result<Node, E> {
        Ok(Node::Str(v.to_owned()))
    }
    fn visit_string<E>(self, v: String) -> Result<Node, E> {
        Ok(Node::Str(v))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Node, A::Error> {
        let mut out = Vec::new();
        loop {
            self.path.borrow_mut().push(Seg::Index(out.len()));
            let next = seq.next_element_seed(NodeSeed { path: self.path })?;
            self.path.borrow_mut().pop();
            match next {
                Some(v) => out.push(v),
                None => return Ok(Node::Arr(out)),
            }
        }
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Node, A::Error> {
        let mut out = Vec::new();
        while let Some(k) = map.next_key::<String>()? {
            self.path.borrow_mut().push(Seg::Key(k.clone()));
            let v = map.next_value_seed(NodeSeed { path: self.path })?;
            self.path.borrow_mut().pop();
            out.push((k, v));
        }
        Ok(Node::Obj(out))
    }
}

/// Parses `text` as exactly one JSON value.
fn parse_node(text: &str) -> Result<Node, QpFormatError> {
    let path = RefCell::new(Vec::new());
    let mut de = serde_json::Deserializer::from_str(text);
    let res = NodeSeed { path: &path }
        .deserialize(&mut de)
        .and_then(|node| de.end().map(|()| node));
    res.map_err(|e| {
        let full = e.to_string();
        let suffix = format!(" at line {} column {}", e.line(), e.column());
        let msg = full.strip_suffix(&suffix).unwrap_or(&full).to_string();
        let msg = if msg == "trailing characters" {
            "trailing characters after the JSON object".to_string()
        } else {
            msg
        };
        QpFormatError {
            line: (e.line() > 0).then_some(e.line()),
            column: (e.line() > 0).then_some(e.column()),
            path: path_string(&path.borrow()),
            message: msg,
        }
    })
}

// ---------------------------------------------------------------------------------------------
// Node -> DenseQp with field-naming validation.

fn describe(node: &Node) -> String {
    match node {
        Node::Null => "null".into(),
        Node::Bool(b) => format!("the boolean {b}"),
        Node::U64(_) | Node::I64(_) | Node::F64(_) => "a number".into(),
        Node::Str(s) => {
            let short: String = s.chars().take(24).collect();
            let more = if s.chars().count() > 24 { "..." } else { "" };
            format!("a string ({:?}{more})", short)
        }
        Node::Arr(a) => format!("an array of {} elements", a.len()),
        Node::Obj(_) => "an object".into(),
    }
}

/// A finite number, or (when `null_as` is given) `null` meaning that value.
fn number(node: &Node, path: &str, null_as: Option<f64>) -> Result<f64, QpFormatError> {
    let v = match node {
        Node::U64(u) => *u as f64,
        Node::I64(i) => *i as f64,
        Node::F64(f) => *f,
        Node::Null => {
            return null_as.ok_or_else(|| {
                QpFormatError::at(
                    path,
                    "expected a finite number, got null (only bounds may be null)",
                )
            })
        }
        Node::Str(_) => {
            return Err(QpFormatError::at(
                path,
                format!(
                    "expected a finite number, got {} (JSON has no NaN or Inf; write numbers \
                     unquoted, and unbounded bounds as null)",
                    describe(node)
                ),
            ))
        }
        other => {
            return Err(QpFormatError::at(
                path,
                format!("expected a finite number, got {}", describe(other)),
            ))
        }
    };
    if v.is_finite() {
        Ok(v)
    } else {
        Err(QpFormatError::at(path, "number out of range of f64"))
    }
}

/// An array of exactly `len` numbers (bounds: `null_as` for `null`).
fn vector(
    node: &Node,
    path: &str,
    len: usize,
    null_as: Option<f64>,
) -> Result<Vec<f64>, QpFormatError> {
    let what = if null_as.is_some() {
        "numbers or nulls"
    } else {
        "numbers"
    };
    let Node::Arr(items) = node else {
        return Err(QpFormatError::at(
            path,
            format!("expected an array of {len} {what}, got {}", describe(node)),
        ));
    };
    if items.len() != len {
        return Err(QpFormatError::at(
            path,
            format!("expected {len} {what}, got {}", items.len()),
        ));
    }
    items
        .iter()
        .enumerate()
        .map(|(i, it)| number(it, &format!("{path}[{i}]"), null_as))
        .collect()
}

/// An array of `rows` (or any number when `None`) arrays of `cols` numbers, flattened
/// row-major. Returns the number of rows and the data.
fn matrix(
    node: &Node,
    path: &str,
    rows: Option<usize>,
    cols: usize,
) -> Result<(usize, Vec<f64>), QpFormatError> {
    let Node::Arr(items) = node else {
        return Err(QpFormatError::at(
            path,
            format!("expected an array of arrays, got {}", describe(node)),
        ));
    };
    if let Some(r) = rows {
        if items.len() != r {
            return Err(QpFormatError::at(
                path,
                format!("expected {r} rows, got {}", items.len()),
            ));
        }
    }
    let mut out = Vec::with_capacity(items.len().saturating_mul(cols).min(1 << 20));
    for (i, row) in items.iter().enumerate() {
        out.extend(vector(row, &format!("{path}[{i}]"), cols, None)?);
    }
    Ok((items.len(), out))
}

/// The spread of the eigenvalues of a Hessian: what the convexity test looks at.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Curvature {
    /// Smallest eigenvalue of `(H + H') / 2`.
    pub min_eigenvalue: f64,
    /// `||H||_2` of the symmetrised `H`: the largest eigenvalue magnitude.
    pub norm: f64,
}

impl Curvature {
    /// The eigenvalues of the symmetrised `H` (`n x n`, row-major), computed in `f64` with
    /// nalgebra's symmetric eigen decomposition on `H / max|H|` (so that no intermediate
    /// overflows) and scaled back. `None` when `h` does not have `n * n` entries or an
    /// eigenvalue comes out non-finite (not for finite input).
    pub fn of(h: &[f64], n: usize) -> Option<Self> {
        if n.checked_mul(n) != Some(h.len()) {
            return None;
        }
        let hmax = h.iter().fold(0.0_f64, |acc, v| acc.max(v.abs()));
        if hmax == 0.0 {
            return Some(Self {
                min_eigenvalue: 0.0,
                norm: 0.0,
            });
        }
        if !hmax.is_finite() {
            return None;
        }
        let sym = nalgebra::DMatrix::from_fn(n, n, |i, j| {
            0.5 * (h[i * n + j] / hmax + h[j * n + i] / hmax)
        });
        let eig = sym.symmetric_eigenvalues();
        if !eig.iter().all(|v| v.is_finite()) {
            return None;
        }
        let min = eig.iter().copied().fold(f64::INFINITY, f64::min);
        let norm = eig.iter().fold(0.0_f64, |acc, v| acc.max(v.abs()));
        Some(Self {
            min_eigenvalue: min * hmax,
            norm: norm * hmax,
        })
    }

    /// `||H||_2`, the scale both convexity tolerances are relative to.
    pub fn scale(&self) -> f64 {
        self.norm
    }
}

/// The warning an accepted problem carries when its `H` is indefinite beyond round-off
/// ([`PSD_ROUNDOFF`]) but within the reader's tolerance ([`PSD_TOL`]); `None` otherwise.
pub fn convexity_warning(c: &Curvature) -> Option<String> {
    let s = c.scale();
    (c.min_eigenvalue < -PSD_ROUNDOFF * s).then(|| {
        format!(
            "warning: H is not positive semidefinite: smallest eigenvalue {:e} (||H||_2 = {:e}), \
             within the reader's tolerance -{PSD_TOL:e} * ||H||_2, so it was solved; \
             an \"optimal\" point of a non-convex QP is a KKT point, not necessarily the minimum",
            c.min_eigenvalue, c.norm
        )
    })
}

/// Applies the convexity test of the [module documentation](self#convexity) to a symmetric
/// (within [`SYMMETRY_TOL`]) `H`: the refusal, or the warning (if any) of an accepted `H`.
fn convexity(h: &[f64], n: usize) -> Result<Option<String>, QpFormatError> {
    let Some(c) = Curvature::of(h, n) else {
        return Err(QpFormatError::at(
            "H",
            "the eigenvalue computation failed (non-finite result)",
        ));
    };
    if c.min_eigenvalue < -PSD_TOL * c.scale() {
        return Err(QpFormatError::at(
            "H",
            format!(
                "not positive semidefinite: smallest eigenvalue {:e} < -{PSD_TOL:e} * \
                 ||H||_2 = {:e} (eigenvalues of (H + H')/2 in f64)",
                c.min_eigenvalue, c.norm
            ),
        ));
    }
    Ok(convexity_warning(&c))
}

const KEYS: [&str; 10] = ["name", "n", "H", "f", "A", "bl", "bu", "lb", "ub", "form"];

/// The values the optional `"form"` key may take.
const FORMS: [&str; 2] = ["reduced", "paper"];

/// A validated problem and the warning (if any) that its results must carry.
type Checked = (DenseQp, Option<String>);

fn problem_from_node(node: &Node) -> Result<Checked, QpFormatError> {
    let Node::Obj(entries) = node else {
        return Err(QpFormatError::at(
            "",
            format!("expected a JSON object, got {}", describe(node)),
        ));
    };
    let mut fields: [Option<&Node>; 10] = [None; 10];
    for (k, v) in entries {
        let Some(slot) = KEYS.iter().position(|key| key == k) else {
            let short: String = k.chars().take(40).collect();
            return Err(QpFormatError::at(
                short,
                "unknown key (allowed: name, n, H, f, A, bl, bu, lb, ub, form)",
            ));
        };
        if fields[slot].is_some() {
            return Err(QpFormatError::at(k.as_str(), "duplicate key"));
        }
        fields[slot] = Some(v);
    }
    let [name, n, h, f, a, bl, bu, lb, ub, form] = fields;
    // Informational (which formulation's coordinates the problem is in), checked, not kept.
    match form {
        None => {}
        Some(Node::Str(v)) if FORMS.contains(&v.as_str()) => {}
        Some(other) => {
            return Err(QpFormatError::at(
                "form",
                format!("expected \"reduced\" or \"paper\", got {}", describe(other)),
            ))
        }
    }

    let name = match name {
        None => None,
        Some(Node::Str(s)) => Some(s.clone()),
        Some(other) => {
            return Err(QpFormatError::at(
                "name",
                format!("expected a string, got {}", describe(other)),
            ))
        }
    };
    let n = match n {
        None => return Err(QpFormatError::at("n", "missing (required)")),
        Some(Node::U64(0)) => return Err(QpFormatError::at("n", "must be at least 1, got 0")),
        Some(Node::U64(v)) => {
            usize::try_from(*v).map_err(|_| QpFormatError::at("n", format!("{v} is too large")))?
        }
        Some(Node::I64(v)) => {
            return Err(QpFormatError::at(
                "n",
                format!("must be at least 1, got {v}"),
            ))
        }
        Some(other) => {
            return Err(QpFormatError::at(
                "n",
                format!(
                    "expected an integer >= 1 (no fraction or exponent), got {}",
                    describe(other)
                ),
            ))
        }
    };
    let h = match h {
        None => return Err(QpFormatError::at("H", "missing (required)")),
        Some(node) => matrix(node, "H", Some(n), n)?.1,
    };
    let f = match f {
        None => return Err(QpFormatError::at("f", "missing (required)")),
        Some(node) => vector(node, "f", n, None)?,
    };
    let (m, a) = match a {
        None => (0, Vec::new()),
        Some(node) => matrix(node, "A", None, n)?,
    };
    let row_bound = |node: Option<&Node>, key: &str, inf: f64| -> Result<Vec<f64>, QpFormatError> {
        match node {
            Some(node) => vector(node, key, m, Some(inf)),
            None if m == 0 => Ok(Vec::new()),
            None => Err(QpFormatError::at(
                key,
                format!("missing: required with A ({m} rows; use null for an unbounded side)"),
            )),
        }
    };
    let bl = row_bound(bl, "bl", f64::NEG_INFINITY)?;
    let bu = row_bound(bu, "bu", f64::INFINITY)?;
    let var_bound = |node: Option<&Node>, key: &str, inf: f64| -> Result<Vec<f64>, QpFormatError> {
        match node {
            Some(node) => vector(node, key, n, Some(inf)),
            None => Ok(vec![inf; n]),
        }
    };
    let lb = var_bound(lb, "lb", f64::NEG_INFINITY)?;
    let ub = var_bound(ub, "ub", f64::INFINITY)?;

    let hmax = h.iter().fold(0.0_f64, |acc, v| acc.max(v.abs()));
    let stol = SYMMETRY_TOL * hmax;
    for i in 0..n {
        for j in 0..i {
            let (hij, hji) = (h[i * n + j], h[j * n + i]);
            if (hij - hji).abs() > stol {
                return Err(QpFormatError::at(
                    format!("H[{i}][{j}]"),
                    format!("H is not symmetric: H[{i}][{j}] = {hij} but H[{j}][{i}] = {hji}"),
                ));
            }
        }
    }
    let warning = convexity(&h, n)?;
    for i in 0..m {
        if bl[i] > bu[i] {
            return Err(QpFormatError::at(
                format!("bl[{i}]"),
                format!("bl[{i}] > bu[{i}] ({} > {})", bl[i], bu[i]),
            ));
        }
    }
    for j in 0..n {
        if lb[j] > ub[j] {
            return Err(QpFormatError::at(
                format!("lb[{j}]"),
                format!("lb[{j}] > ub[{j}] ({} > {})", lb[j], ub[j]),
            ));
        }
    }
    let qp = DenseQp {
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
    };
    Ok((qp, warning))
}

/// The UTF-8 byte-order mark, U+FEFF (bytes `EF BB BF`).
const BOM: char = '\u{feff}';

/// `text` without one leading byte-order mark.
fn strip_bom(text: &str) -> &str {
    text.strip_prefix(BOM).unwrap_or(text)
}

/// One document or `.jsonl` line whose leading byte-order mark (if the input had one) is gone:
/// a byte-order mark where JSON expects a value is refused by name, not as serde_json's
/// "expected value".
fn parse_checked(text: &str) -> Result<Checked, QpFormatError> {
    if text.trim_start().starts_with(BOM) {
        return Err(QpFormatError::message(
            "unexpected byte-order mark (U+FEFF): one is allowed only at the very start of \
             the input",
        ));
    }
    problem_from_node(&parse_node(text)?)
}

/// Parses one problem from the text of a `.json` document (or one `.jsonl` line), validating
/// everything listed in the [module documentation](self). One leading byte-order mark is
/// skipped. A warning about an indefinite `H` within tolerance is dropped here; the file
/// readers keep it in [`FileEntry::warning`].
pub fn parse_problem(text: &str) -> Result<DenseQp, QpFormatError> {
    parse_checked(strip_bom(text)).map(|(qp, _)| qp)
}

/// [`parse_problem`] on raw bytes: invalid UTF-8 is an error, not a panic.
pub fn parse_problem_bytes(bytes: &[u8]) -> Result<DenseQp, QpFormatError> {
    match std::str::from_utf8(bytes) {
        Ok(text) => parse_problem(text),
        Err(e) => Err(QpFormatError::at(
            "",
            format!("not valid UTF-8 (byte {})", e.valid_up_to()),
        )),
    }
}

/// One problem of a file with where it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct FileEntry {
    /// 1-based line of a `.jsonl` file; `None` for a `.json` file.
    pub line: Option<usize>,
    /// The problem, or why that line (or document) is not one; errors carry the line.
    pub problem: Result<DenseQp, QpFormatError>,
    /// For an accepted problem, what every result of it must say as well: the
    /// [`convexity_warning`] of an `H` indefinite within [`PSD_TOL`]. `None` when there is
    /// nothing to say (and for a refused problem).
    pub warning: Option<String>,
}

impl FileEntry {
    fn new(line: Option<usize>, parsed: Result<Checked, QpFormatError>) -> Self {
        let (problem, warning) = match parsed {
            Ok((qp, w)) => (Ok(qp), w),
            Err(e) => (Err(e), None),
        };
        Self {
            line,
            problem,
            warning,
        }
    }
}

/// Splits the text of a `.jsonl` file into problems: one per non-blank line (lines holding
/// only whitespace are skipped; `\r\n` endings are accepted; one byte-order mark at the start
/// of the text is skipped). Errors carry their 1-based line. Text without a problem gives no
/// entries (the file readers make that an error).
pub fn parse_jsonl(text: &str) -> Vec<FileEntry> {
    strip_bom(text)
        .split('\n')
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            let parsed = parse_checked(l).map_err(|e| e.on_line(i + 1));
            FileEntry::new(Some(i + 1), parsed)
        })
        .collect()
}

/// Reads a problem file: `.jsonl` (extension, case-insensitive) is one problem per line via
/// [`parse_jsonl`]; anything else is one JSON document via [`parse_problem`]. The outer error
/// is for a file that cannot be read, is not UTF-8, or holds no problem (see [`parse_bytes`]);
/// per-problem errors are in the entries.
pub fn parse_file(path: &Path) -> Result<Vec<FileEntry>, QpFormatError> {
    let bytes = std::fs::read(path)
        .map_err(|e| QpFormatError::at("", format!("cannot read {}: {e}", path.display())))?;
    let jsonl = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("jsonl"));
    parse_bytes(&bytes, &path.display().to_string(), Some(jsonl))
}

/// Problems from bytes read elsewhere (standard input): `source` names them in messages;
/// `jsonl` says whether they are one problem per line, `None` decides from the text (one JSON
/// document, possibly over several lines, or else one problem per line). One leading UTF-8
/// byte-order mark is skipped. Bytes that are not UTF-8, and bytes with no problem in them
/// (nothing, or only whitespace and blank lines: `SOURCE: no problems`), are an error.
pub fn parse_bytes(
    bytes: &[u8],
    source: &str,
    jsonl: Option<bool>,
) -> Result<Vec<FileEntry>, QpFormatError> {
    let text = match std::str::from_utf8(bytes) {
        Ok(t) => strip_bom(t),
        Err(e) => {
            let bad = e.valid_up_to();
            return Err(QpFormatError::at(
                "",
                format!("{source} is not valid UTF-8 (byte {bad})"),
            ));
        }
    };
    if text.trim().is_empty() {
        return Err(QpFormatError::message(format!(
            "{source}: no problems (the input is empty or holds only blank lines)"
        )));
    }
    let jsonl = jsonl.unwrap_or_else(|| {
        serde_json::from_str::<serde::de::IgnoredAny>(text).is_err()
            && text.lines().filter(|l| !l.trim().is_empty()).count() > 1
    });
    if jsonl {
        Ok(parse_jsonl(text))
    } else {
        Ok(vec![FileEntry::new(None, parse_checked(text))])
    }
}

// ---------------------------------------------------------------------------------------------
// Writer.

#[derive(Serialize)]
struct Out<'a> {
    #[serde(skip_serializing_if = "Option::is_none")]
    name: Option<&'a str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    form: Option<&'a str>,
    n: usize,
    #[serde(rename = "H")]
    h: Vec<&'a [f64]>,
    f: &'a [f64],
    #[serde(rename = "A", skip_serializing_if = "Option::is_none")]
    a: Option<Vec<&'a [f64]>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    bl: Option<Vec<Option<f64>>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    bu: Option<Vec<Option<f64>>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    lb: Option<Vec<Option<f64>>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    ub: Option<Vec<Option<f64>>>,
}

fn bounds(v: &[f64]) -> Vec<Option<f64>> {
    v.iter().map(|x| x.is_finite().then_some(*x)).collect()
}

fn rows(v: &[f64], n: usize) -> Vec<&[f64]> {
    if n == 0 {
        Vec::new()
    } else {
        v.chunks(n).collect()
    }
}

/// Writes `qp` as one line of exchange-format JSON (no trailing newline), suitable for a
/// `.json` file or a `.jsonl` line. Keys come in the order `name, n, H, f, A, bl, bu, lb, ub`;
/// `A`, `bl`, `bu` are omitted when `m == 0`, `lb` / `ub` when every entry is unbounded.
/// Infinite bounds are written as `null`; numbers use the shortest representation that reads
/// back to the same `f64`, so [`parse_problem`]`(&to_json(qp)) == Ok(qp)` for every valid
/// `qp`. A non-finite entry of `H`, `f` or `A` (which the format cannot express) is written as
/// `null` and is refused when read back.
pub fn to_json(qp: &DenseQp) -> String {
    to_json_form(qp, None)
}

/// [`to_json`] with a `"form"` key after `name` when `form` is given (`"reduced"` or
/// `"paper"`: which formulation's coordinates the problem is in, see `docs/qp-json.md`).
pub fn to_json_form(qp: &DenseQp, form: Option<&str>) -> String {
    let any_finite = |v: &[f64]| v.iter().any(|x| x.is_finite());
    let has_var_bounds = any_finite(&qp.lb) || any_finite(&qp.ub);
    let out = Out {
        name: qp.name.as_deref(),
        form,
        n: qp.n,
        h: rows(&qp.h, qp.n),
        f: &qp.f,
        a: (qp.m > 0).then(|| rows(&qp.a, qp.n)),
        bl: (qp.m > 0).then(|| bounds(&qp.bl)),
        bu: (qp.m > 0).then(|| bounds(&qp.bu)),
        lb: has_var_bounds.then(|| bounds(&qp.lb)),
        ub: has_var_bounds.then(|| bounds(&qp.ub)),
    };
    // Serialising plain strings, numbers and arrays cannot fail.
    serde_json::to_string(&out).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    const SIMPLE: &str = r#"{"name": "s", "n": 2, "H": [[1, 0], [0, 1]], "f": [-1, -1],
        "A": [[1, 1]], "bl": [null], "bu": [1], "lb": [0, 0], "ub": [10, null]}"#;

    fn err(text: &str) -> QpFormatError {
        parse_problem(text).expect_err("should be refused")
    }

    fn with(key: &str, value: &str) -> String {
        // SIMPLE with `key` replaced (or added) by `value`.
        let mut v: serde_json::Map<String, serde_json::Value> =
            serde_json::from_str(SIMPLE).expect("valid");
        v.remove(key);
        let mut s = serde_json::to_string(&v).expect("ser");
        s.pop();
        format!("{s},\"{key}\":{value}}}")
    }

    #[test]
    fn parses_simple() {
        let qp = parse_problem(SIMPLE).expect("valid");
        assert_eq!(qp.name.as_deref(), Some("s"));
        assert_eq!((qp.n, qp.m), (2, 1));
        assert_eq!(qp.h, vec![1.0, 0.0, 0.0, 1.0]);
        assert_eq!(qp.bl, vec![f64::NEG_INFINITY]);
        assert_eq!(qp.bu, vec![1.0]);
        assert_eq!(qp.ub, vec![10.0, f64::INFINITY]);
    }

    #[test]
    fn optional_fields_default() {
        let qp = parse_problem(r#"{"n":1,"H":[[2]],"f":[1]}"#).expect("valid");
        assert_eq!(qp.m, 0);
        assert_eq!(qp.lb, vec![f64::NEG_INFINITY]);
        assert_eq!(qp.ub, vec![f64::INFINITY]);
        assert!(qp.name.is_none());
        let qp = parse_problem(r#"{"n":1,"H":[[2]],"f":[1],"A":[]}"#).expect("valid");
        assert_eq!(qp.m, 0);
    }

    #[test]
    fn field_errors_name_the_field() {
        let cases: &[(String, &str, &str)] = &[
            (with("f", "[1,2,3]"), "f", "expected 2 numbers, got 3"),
            (
                with("H", "[[1,0],[0]]"),
                "H[1]",
                "expected 2 numbers, got 1",
            ),
            (with("H", "[[1,0],[0,\"NaN\"]]"), "H[1][1]", "NaN"),
            (with("H", "[[1,0.5],[0,1]]"), "H[1][0]", "not symmetric"),
            (with("H", "[[1,2],[2,1]]"), "H", "not positive semidefinite"),
            (with("H", "[[1,0],[0,null]]"), "H[1][1]", "got null"),
            (with("bl", "[2]"), "bl[0]", "bl[0] > bu[0]"),
            (with("lb", "[11, 0]"), "lb[0]", "lb[0] > ub[0]"),
            (with("ub", "[\"Infinity\", 1]"), "ub[0]", "a string"),
            (with("bu", "[true]"), "bu[0]", "boolean"),
            (with("n", "0"), "n", "at least 1"),
            (with("n", "-2"), "n", "at least 1"),
            (with("n", "2.0"), "n", "integer"),
            (with("n", "3"), "H", "expected 3 rows, got 2"),
            (with("name", "7"), "name", "expected a string"),
            (
                with("A", "[[1,1],[1,0]]"),
                "bl",
                "expected 2 numbers or nulls, got 1",
            ),
            (with("A", "{}"), "A", "array of arrays"),
        ];
        for (text, path, needle) in cases {
            let e = err(text);
            assert_eq!(&e.path, path, "{text}: {e}");
            assert!(e.message.contains(needle), "{text}: {e}");
        }
    }

    #[test]
    fn missing_required() {
        assert_eq!(err(r#"{"H":[[1]],"f":[1]}"#).path, "n");
        assert_eq!(err(r#"{"n":1,"f":[1]}"#).path, "H");
        assert_eq!(err(r#"{"n":1,"H":[[1]]}"#).path, "f");
        let e = err(r#"{"n":1,"H":[[1]],"f":[1],"A":[[1]]}"#);
        assert_eq!(e.path, "bl");
        let e = err(r#"{"n":1,"H":[[1]],"f":[1],"A":[[1]],"bl":[1]}"#);
        assert_eq!(e.path, "bu");
    }

    #[test]
    fn unknown_and_duplicate_keys() {
        let e = err(&with("Ub", "[1,1]"));
        assert_eq!(e.path, "Ub");
        assert!(e.message.contains("unknown key"), "{e}");
        let e = err(r#"{"n":1,"H":[[1]],"f":[1],"f":[2]}"#);
        assert_eq!(e.path, "f");
        assert!(e.message.contains("duplicate"), "{e}");
    }

    #[test]
    fn the_form_key_is_checked_and_written() {
        let qp = parse_problem(SIMPLE).expect("valid");
        for form in FORMS {
            let text = to_json_form(&qp, Some(form));
            assert!(text.contains(&format!("\"form\":\"{form}\"")), "{text}");
            assert_eq!(parse_problem(&text).expect("readable"), qp);
        }
        assert!(!to_json(&qp).contains("form"));
        for bad in ["\"Paper\"", "1", "null", "[\"paper\"]"] {
            let e = err(&with("form", bad));
            assert_eq!(e.path, "form", "{bad}: {e}");
            assert!(e.message.contains("\"reduced\" or \"paper\""), "{e}");
        }
    }

    #[test]
    fn syntax_errors_carry_position_and_path() {
        let e = err(r#"{"n":1,"H":[[1e999]],"f":[1]}"#);
        assert_eq!(e.path, "H[0][0]", "{e}");
        assert!(e.message.contains("out of range"), "{e}");
        assert_eq!(e.line, Some(1));
        assert!(e.column.is_some());
        let e = err("{\"n\":1,\n\"H\":[[1]],\n\"f\":[1,]}");
        assert_eq!(e.line, Some(3), "{e}");
        let e = err(r#"{"n":1,"H":[[1]],"f":[1]} {}"#);
        assert!(e.message.contains("trailing"), "{e}");
        let e = err("[1,2]");
        assert!(e.message.contains("expected a JSON object"), "{e}");
        assert!(parse_problem("").is_err());
        assert!(parse_problem_bytes(&[0xff, 0xfe]).is_err());
        let deep = "[".repeat(10_000);
        assert!(parse_problem(&deep).is_err());
    }

    #[test]
    fn jsonl_skips_blank_lines_and_numbers_them() {
        let text = format!("{SIMPLE_LINE}\n\n  \n{{\"n\":0}}\r\n{SIMPLE_LINE}\r\n");
        let entries = parse_jsonl(&text);
        assert_eq!(entries.len(), 3);
        assert_eq!(entries[0].line, Some(1));
        assert!(entries[0].problem.is_ok());
        assert_eq!(entries[1].line, Some(4));
        let e = entries[1].problem.clone().expect_err("n = 0");
        assert_eq!(e.line, Some(4));
        assert!(e.to_string().starts_with("line 4: n: "), "{e}");
        assert_eq!(entries[2].line, Some(5));
        assert!(entries[2].problem.is_ok());
    }

    const SIMPLE_LINE: &str = r#"{"n":1,"H":[[1]],"f":[0],"lb":[1]}"#;

    #[test]
    fn round_trip() {
        let qp = parse_problem(SIMPLE).expect("valid");
        let text = to_json(&qp);
        assert!(!text.contains('\n'));
        assert_eq!(parse_problem(&text), Ok(qp));
        let qp = DenseQp {
            name: None,
            n: 2,
            h: vec![0.1 + 0.2, 1e-300, 1e-300, 7.0],
            f: vec![-1.0 / 3.0, 1e300],
            m: 2,
            a: vec![1.0, -2.5, 0.0, 1e-17],
            bl: vec![f64::NEG_INFINITY, 3.0],
            bu: vec![4.0, 3.0],
            lb: vec![f64::NEG_INFINITY; 2],
            ub: vec![f64::INFINITY; 2],
        };
        let text = to_json(&qp);
        assert!(!text.contains("lb"), "{text}");
        assert_eq!(parse_problem(&text), Ok(qp));
    }

    const BOM_BYTES: &[u8] = b"\xef\xbb\xbf";

    fn with_bom(text: &str) -> Vec<u8> {
        [BOM_BYTES, text.as_bytes()].concat()
    }

    #[test]
    fn leading_byte_order_mark_is_skipped() {
        let plain = parse_problem(SIMPLE).expect("valid");
        assert_eq!(
            parse_problem(&format!("\u{feff}{SIMPLE}")),
            Ok(plain.clone())
        );
        assert_eq!(parse_problem_bytes(&with_bom(SIMPLE)), Ok(plain.clone()));
        // A .json document, a .jsonl file, and standard input (jsonl: None) both ways.
        for jsonl in [Some(false), None] {
            let e = parse_bytes(&with_bom(SIMPLE), "x.json", jsonl).expect("readable");
            assert_eq!(e.len(), 1);
            assert_eq!(e[0].problem, Ok(plain.clone()), "{jsonl:?}");
        }
        let two = format!("{SIMPLE_LINE}\n{SIMPLE_LINE}\n");
        for jsonl in [Some(true), None] {
            let e = parse_bytes(&with_bom(&two), "x.jsonl", jsonl).expect("readable");
            assert_eq!(e.len(), 2, "{jsonl:?}");
            assert!(e.iter().all(|e| e.problem.is_ok()), "{e:?}");
            assert_eq!(e[0].line, Some(1));
        }
        // After the mark the document is judged as usual.
        let e = parse_bytes(&with_bom("{}"), "x.json", Some(false)).expect("readable");
        let err = e[0].problem.clone().expect_err("n missing");
        assert_eq!(err.path, "n", "{err}");
    }

    #[test]
    fn byte_order_mark_elsewhere_is_refused_by_name() {
        // Two files concatenated: the second one's mark starts line 2.
        let text = format!("{SIMPLE_LINE}\n\u{feff}{SIMPLE_LINE}\n");
        let e = parse_jsonl(&text);
        assert!(e[0].problem.is_ok());
        let err = e[1].problem.clone().expect_err("mark on line 2");
        assert_eq!(err.line, Some(2));
        assert!(err.message.contains("byte-order mark (U+FEFF)"), "{err}");
        // Two marks at the start: the first is skipped, the second refused.
        let err = parse_problem(&format!("\u{feff}\u{feff}{SIMPLE}")).expect_err("two marks");
        assert!(err.message.contains("byte-order mark"), "{err}");
        // A mark inside a string is just a character.
        let text = format!(r#"{{"name":"a{BOM}b","n":1,"H":[[1]],"f":[0]}}"#);
        let qp = parse_problem(&text).expect("a string may hold U+FEFF");
        assert_eq!(qp.name.as_deref(), Some("a\u{feff}b"));
    }

    #[test]
    fn input_without_problems_is_an_error() {
        let inputs: [&[u8]; 5] = [b"", b"\n", b"  \n\r\n\t\n", BOM_BYTES, b"\xef\xbb\xbf\n\n"];
        for bytes in inputs {
            for jsonl in [Some(true), Some(false), None] {
                let err = parse_bytes(bytes, "in.jsonl", jsonl).expect_err("no problems");
                assert!(
                    err.to_string().starts_with("in.jsonl: no problems"),
                    "{bytes:?} {jsonl:?}: {err}"
                );
            }
        }
        // One problem among blank lines is enough.
        let e = parse_bytes(format!("\n\n{SIMPLE_LINE}\n\n").as_bytes(), "f", Some(true));
        assert_eq!(e.expect("one problem").len(), 1);
    }

    /// `{"n": 2, "H": diag(h0, h1), ...}` with boxed variables.
    fn diag(h0: f64, h1: f64) -> String {
        format!(r#"{{"n":2,"H":[[{h0:e},0],[0,{h1:e}]],"f":[1,-1],"lb":[-1,-1],"ub":[1,1]}}"#)
    }

    /// The warning a one-problem `.json` text comes with.
    fn warning_of(text: &str) -> Option<String> {
        let e = parse_bytes(text.as_bytes(), "t.json", Some(false)).expect("readable");
        assert!(e[0].problem.is_ok(), "{:?}", e[0].problem);
        e[0].warning.clone()
    }

    #[test]
    fn indefinite_h_beyond_the_tolerance_is_refused_with_its_eigenvalue() {
        // ||H||_2 = 1, so the tolerance is PSD_TOL itself: just outside it is refused ...
        let lam = -1.01 * PSD_TOL;
        let e = err(&diag(1.0, lam));
        assert_eq!(e.path, "H", "{e}");
        assert!(e.message.contains("not positive semidefinite"), "{e}");
        assert!(
            e.message.contains(&format!("smallest eigenvalue {lam:e}")),
            "{e}"
        );
        // ... just inside it is accepted, with a warning naming the eigenvalue.
        let lam = -0.99 * PSD_TOL;
        let w = warning_of(&diag(1.0, lam)).expect("a warning");
        assert!(w.contains(&format!("smallest eigenvalue {lam:e}")), "{w}");
        assert!(w.contains("not positive semidefinite"), "{w}");
        // The issue's case: -5e-7 is inside the tolerance and so gets the warning.
        assert!(warning_of(&diag(1.0, -5e-7)).is_some());
        // The tolerance is relative to ||H||_2, at every scale: the same verdicts for H
        // scaled by 10^k, k = -20..=20.
        for k in -20..=20 {
            let sc = 10f64.powi(k);
            assert!(
                warning_of(&diag(sc, -0.99 * PSD_TOL * sc)).is_some(),
                "k = {k}"
            );
            assert!(
                parse_problem(&diag(sc, -1.01 * PSD_TOL * sc)).is_err(),
                "k = {k}"
            );
            assert_eq!(
                warning_of(&diag(sc, -0.99 * PSD_ROUNDOFF * sc)),
                None,
                "k = {k}"
            );
        }
        // An off-diagonal indefinite H: eigenvalues 3 and -1.
        let e = err(r#"{"n":2,"H":[[1,2],[2,1]],"f":[0,0]}"#);
        assert!(e.message.contains("smallest eigenvalue -1"), "{e}");
    }

    #[test]
    fn round_off_negative_eigenvalues_give_no_warning() {
        // Just inside PSD_ROUNDOFF: silent; just outside: a warning.
        assert_eq!(warning_of(&diag(1.0, -0.99 * PSD_ROUNDOFF)), None);
        assert!(warning_of(&diag(1.0, -1.01 * PSD_ROUNDOFF)).is_some());
        assert_eq!(warning_of(&diag(1.0, 0.0)), None);
        // Rank-deficient B'B (rank 2 in 5 dimensions) computed in f64: semidefinite up to the
        // round-off of the product and of the eigenvalue computation, both far below
        // PSD_ROUNDOFF.
        let b = [[0.3, -1.7, 2.2, 0.9, -0.4], [1.1, 0.6, -0.8, 2.5, 1.3]];
        let n = 5;
        let h: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| b[0][i] * b[0][j] + b[1][i] * b[1][j])
                    .collect()
            })
            .collect();
        let text = serde_json::json!({"n": n, "H": h, "f": vec![0.0; n]}).to_string();
        assert_eq!(warning_of(&text), None);
        let c = Curvature::of(&h.concat(), n).expect("finite");
        assert!(c.min_eigenvalue.abs() <= PSD_ROUNDOFF * c.scale(), "{c:?}");
        // The same H rounded to f32, as data from an f32 controller is: its zero eigenvalues
        // move by up to about n * 6e-8 * ||H||_2 (Weyl), inside PSD_TOL, so it is accepted.
        let h32: Vec<f64> = h.concat().iter().map(|&v| v as f32 as f64).collect();
        let c32 = Curvature::of(&h32, n).expect("finite");
        let bound = n as f64 * f32::EPSILON as f64 * c32.norm;
        assert!(c32.min_eigenvalue >= -bound, "{c32:?} vs {bound:e}");
        assert!(bound < PSD_TOL * c32.scale(), "{bound:e}");
    }

    #[test]
    fn huge_hessians_do_not_overflow_the_eigenvalues() {
        let c = Curvature::of(&[1e300, 2e300, 2e300, 1e300], 2).expect("finite");
        assert!((c.min_eigenvalue + 1e300).abs() <= 1e285, "{c:?}");
        assert!((c.norm - 3e300).abs() <= 1e286, "{c:?}");
        let e = err(r#"{"n":2,"H":[[1e300,2e300],[2e300,1e300]],"f":[0,0]}"#);
        assert!(e.message.contains("not positive semidefinite"), "{e}");
        assert!(parse_problem(&diag(1.7e308, 1.7e308)).is_ok());
        assert_eq!(Curvature::of(&[0.0; 4], 2).map(|c| c.norm), Some(0.0));
        assert_eq!(Curvature::of(&[1.0; 3], 2), None);
    }

    #[test]
    fn jsonl_entries_carry_the_warning_of_their_line() {
        let indefinite = diag(1.0, -5e-7);
        let text = format!("{SIMPLE_LINE}\n{indefinite}\n");
        let e = parse_jsonl(&text);
        assert_eq!(e[0].warning, None);
        let w = e[1].warning.as_deref().expect("line 2 warns");
        assert!(
            w.starts_with("warning: H is not positive semidefinite"),
            "{w}"
        );
    }
}
