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

use wbc_kernel::qp::{InputError, InputErrorKind, QpProblem};
use wbc_kernel::Real;

impl DenseQp {
    /// Checks that every vector has the length that `n` and `m` imply, naming the first field
    /// that does not (`index` is the length found). Values are not inspected.
    pub fn check_lengths(&self) -> Result<(), InputError> {
        let (n, m) = (self.n, self.m);
        let expect = [
            ("H", self.h.len(), n.checked_mul(n)),
            ("f", self.f.len(), Some(n)),
            ("A", self.a.len(), m.checked_mul(n)),
            ("bl", self.bl.len(), Some(m)),
            ("bu", self.bu.len(), Some(m)),
            ("lb", self.lb.len(), Some(n)),
            ("ub", self.ub.len(), Some(n)),
        ];
        for (field, got, want) in expect {
            if want != Some(got) {
                return Err(InputError::new(field, got, InputErrorKind::Length));
            }
        }
        Ok(())
    }

    /// Copies this problem into a kernel container: `p.reset(n, m)` (so capacity errors,
    /// [`InputErrorKind::Capacity`], and `n == 0`, [`InputErrorKind::Length`], come from there),
    /// then every entry, converted with [`Real::c`]. `H` is copied as given, not symmetrised,
    /// so the kernel's own validation sees any asymmetry. Vectors of the wrong length give
    /// [`InputErrorKind::Length`] naming the field; on any error `p` may have been reset.
    pub fn fill_kernel<T: Real, const N: usize, const M: usize>(
        &self,
        p: &mut QpProblem<T, N, M>,
    ) -> Result<(), InputError> {
        let (n, m) = (self.n, self.m);
        p.reset(n, m)?;
        self.check_lengths()?;
        {
            let h = p.hessian_mut();
            for i in 0..n {
                for j in 0..n {
                    h[(i, j)] = T::c(self.h[i * n + j]);
                }
            }
        }
        {
            let f = p.linear_mut();
            for (j, &v) in self.f.iter().enumerate() {
                f[j] = T::c(v);
            }
        }
        for i in 0..m {
            for j in 0..n {
                p.set_a(i, j, T::c(self.a[i * n + j]))?;
            }
            p.set_row_bounds(i, T::c(self.bl[i]), T::c(self.bu[i]))?;
        }
        for j in 0..n {
            p.set_var_bounds(j, T::c(self.lb[j]), T::c(self.ub[j]))?;
        }
        Ok(())
    }

    /// `1/2 x'Hx + f'x`. Entries missing from `x` (or from a short `H` / `f`) count as zero.
    pub fn objective(&self, x: &[f64]) -> f64 {
        let n = self.n.min(x.len());
        let mut v = 0.0;
        for i in 0..n {
            let mut hx = 0.0;
            for (j, &xj) in x.iter().enumerate().take(n) {
                hx += self.h.get(i * self.n + j).copied().unwrap_or(0.0) * xj;
            }
            v += x[i] * (0.5 * hx + self.f.get(i).copied().unwrap_or(0.0));
        }
        v
    }

    /// Largest violation of any simple bound or row at `x`, in the units of the constraint
    /// (0 when `x` is feasible; NaN entries of `x` count as an infinite violation).
    /// Entries missing from `x` count as zero.
    pub fn max_violation(&self, x: &[f64]) -> f64 {
        let n = self.n;
        let xj = |j: usize| x.get(j).copied().unwrap_or(0.0);
        let viol = |lo: f64, v: f64, hi: f64| -> f64 {
            if v.is_nan() {
                f64::INFINITY
            } else {
                (lo - v).max(v - hi).max(0.0)
            }
        };
        let mut worst = 0.0_f64;
        for j in 0..n {
            let lo = self.lb.get(j).copied().unwrap_or(f64::NEG_INFINITY);
            let hi = self.ub.get(j).copied().unwrap_or(f64::INFINITY);
            worst = worst.max(viol(lo, xj(j), hi));
        }
        for i in 0..self.m {
            let mut ax = 0.0;
            for j in 0..n {
                ax += self.a.get(i * n + j).copied().unwrap_or(0.0) * xj(j);
            }
            let lo = self.bl.get(i).copied().unwrap_or(f64::NEG_INFINITY);
            let hi = self.bu.get(i).copied().unwrap_or(f64::INFINITY);
            worst = worst.max(viol(lo, ax, hi));
        }
        worst
    }
}

impl DenseQp {
    /// Copies the used part of a kernel problem (any scalar, widened to `f64`), for export
    /// in the exchange format and for solving it with Clarabel.
    pub fn from_kernel<T: Real, const N: usize, const M: usize>(
        p: &QpProblem<T, N, M>,
        name: Option<String>,
    ) -> Self {
        let (n, m) = (p.n(), p.m());
        let mut q = DenseQp {
            name,
            n,
            m,
            h: Vec::with_capacity(n * n),
            f: (0..n).map(|i| p.linear()[i].to_f64()).collect(),
            a: Vec::with_capacity(m * n),
            ..Default::default()
        };
        for i in 0..n {
            for j in 0..n {
                q.h.push(p.hessian()[(i, j)].to_f64());
            }
            let (lo, hi) = p.var_bounds(i).expect("i < n is a variable");
            q.lb.push(lo.to_f64());
            q.ub.push(hi.to_f64());
        }
        for r in 0..m {
            q.a.extend(p.row(r).iter().map(|v| v.to_f64()));
            let (lo, hi) = p.row_bounds(r).expect("r < m is a row");
            q.bl.push(lo.to_f64());
            q.bu.push(hi.to_f64());
        }
        q
    }
}
