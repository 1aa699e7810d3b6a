//! A heap-allocated dense QP in `f64`, the host's common currency between the JSON reader,
//! the kernel and Clarabel.

/// `min 1/2 x'Hx + f'x  s.t.  lb <= x <= ub,  bl <= A x <= bu`, row-major, unbounded sides as
/// `-inf` / `+inf`.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct DenseQp {
    /// Label echoed in results.
    pub name: Option<String>,
    /// Number of variables.
    pub n: usize,
    /// Hessian, row-major, `n * n`.
    pub h: Vec<f64>,
    /// Linear term, `n`.
    pub f: Vec<f64>,
    /// Number of general rows.
    pub m: usize,
    /// Constraint matrix, row-major, `m * n`.
    pub a: Vec<f64>,
    /// Row lower bounds (`-inf` unbounded), `m`.
    pub bl: Vec<f64>,
    /// Row upper bounds (`+inf` unbounded), `m`.
    pub bu: Vec<f64>,
    /// Variable lower bounds (`-inf` unbounded), `n`.
    pub lb: Vec<f64>,
    /// Variable upper bounds (`+inf` unbounded), `n`.
    pub ub: Vec<f64>,
}
