//! The QP benchmark families (issue 11, "faster than DAQP, measured side by side"), defined once.
//!
//! `benches/qp.rs`, `wbc qp gen` and `benches/compare_solvers.sh` all take their problems from
//! here, so the criterion bench and the side-by-side comparison cannot drift apart.
//!
//! Two sizes of the robot-like least-squares QPs of [`random_qp`] (`H = J'J + 1e-3 I`, a box on
//! every variable: [`options`]), each as a pool of independent problems (cold) or as a
//! drifting sequence ([`drifting_sequence_opts`], drift [`DRIFT`]) for warm starts:
//!
//! | family | n | equalities | inequality rows | default seed | problem `k` |
//! |---|---|---|---|---|---|
//! | `n8` | 8 | 4 | 8 | 8 000 | `random_qp(seed + k, ..)` |
//! | `n40` | 40 | 20 | 60 | 40 000 | `random_qp(seed + k, ..)` |
//! | `n8-drift` | 8 | 4 | 8 | 9 000 | step `k` of `drifting_sequence_opts(seed, ..)` |
//! | `n40-drift` | 40 | 20 | 60 | 41 000 | step `k` of `drifting_sequence_opts(seed, ..)` |
//!
//! `benches/qp.rs` times a cold pool of [`COLD_POOL`] problems from the size's seed and
//! [`DRIFT_SEQUENCES`] sequences of [`DRIFT_STEPS`] steps seeded
//! [`Size::drift_seed`]`(0..8)`; a drift family's default seed is the first of those, so
//! `wbc qp gen n8-drift` writes the bench's first drifting sequence. Everything is a pure
//! function of the seed (see [`crate::gen`]): the same arguments give the same problems, bit
//! for bit.

use crate::dense::DenseQp;
use crate::gen::{drifting_sequence_opts, random_qp, DriftingSequence, RandomQpOptions};

/// Drift per step of the drifting sequences (see [`drifting_sequence_opts`]).
pub const DRIFT: f64 = 0.01;
/// Problems in a cold pool of `benches/qp.rs`; the default `--count` of a cold family.
pub const COLD_POOL: usize = 64;
/// Drifting sequences per size in `benches/qp.rs`.
pub const DRIFT_SEQUENCES: usize = 8;
/// Steps per drifting sequence in `benches/qp.rs`; the default `--count` of a drift family.
pub const DRIFT_STEPS: usize = 32;
/// Offset of the drifting sequences' seeds from the size's cold seed, so that no sequence's
/// base problem repeats a cold problem of the pool.
pub const DRIFT_SEED_OFFSET: u64 = 1_000;

/// The generator options of every family: [`RandomQpOptions::default`] with
/// `bounded_var_prob = 1.0` (every variable gets a box, each side finite with probability
/// 0.9, like a robot's joint limits).
pub fn options() -> RandomQpOptions {
    RandomQpOptions {
        bounded_var_prob: 1.0,
        ..RandomQpOptions::default()
    }
}

/// A problem size: variables, rows and the seed its cold pool starts from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Size {
    /// `"n8"` or `"n40"`.
    pub label: &'static str,
    /// Variables.
    pub n: usize,
    /// Equality rows (`bl == bu`).
    pub m_eq: usize,
    /// Inequality rows (after the equalities).
    pub m_ineq: usize,
    /// Seed of the cold pool's first problem (problem `k` is seeded `seed + k`).
    pub seed: u64,
}

/// `n = 8`, 4 equalities, 8 inequality rows, seeds from 8 000.
pub const N8: Size = Size {
    label: "n8",
    n: 8,
    m_eq: 4,
    m_ineq: 8,
    seed: 8_000,
};

/// `n = 40`, 20 equalities, 60 inequality rows, seeds from 40 000.
pub const N40: Size = Size {
    label: "n40",
    n: 40,
    m_eq: 20,
    m_ineq: 60,
    seed: 40_000,
};

impl Size {
    /// The cold problem seeded `seed`: `random_qp(seed, n, m_eq, m_ineq, &options())`.
    pub fn cold_problem(&self, seed: u64) -> DenseQp {
        random_qp(seed, self.n, self.m_eq, self.m_ineq, &options())
    }

    /// The drifting sequence seeded `seed`, `steps` long:
    /// `drifting_sequence_opts(seed, n, m_eq, m_ineq, steps, DRIFT, &options())`.
    pub fn drift_sequence(&self, seed: u64, steps: usize) -> Vec<DenseQp> {
        drifting_sequence_opts(
            seed,
            self.n,
            self.m_eq,
            self.m_ineq,
            steps,
            DRIFT,
            &options(),
        )
    }

    /// Seed of the bench's `k`-th drifting sequence: `seed + DRIFT_SEED_OFFSET + k`.
    pub fn drift_seed(&self, k: u64) -> u64 {
        self.seed + DRIFT_SEED_OFFSET + k
    }
}

/// Independent problems or one drifting sequence.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Problem `k` is the cold problem seeded `seed + k`.
    Cold,
    /// Problem `k` is step `k` of the drifting sequence seeded `seed` (for warm starts).
    Drift,
}

/// A family of `wbc qp gen`: a size and a mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Family {
    /// The name on the command line and in the problems' names: `n8`, `n8-drift`, ...
    pub name: &'static str,
    /// The problems' size.
    pub size: Size,
    /// Cold pool or drifting sequence.
    pub mode: Mode,
}

/// Every family, in the order of the tables: `n8`, `n40`, `n8-drift`, `n40-drift`.
pub const FAMILIES: [Family; 4] = [
    Family {
        name: "n8",
        size: N8,
        mode: Mode::Cold,
    },
    Family {
        name: "n40",
        size: N40,
        mode: Mode::Cold,
    },
    Family {
        name: "n8-drift",
        size: N8,
        mode: Mode::Drift,
    },
    Family {
        name: "n40-drift",
        size: N40,
        mode: Mode::Drift,
    },
];

/// The family called `name`, if there is one.
pub fn family(name: &str) -> Option<Family> {
    FAMILIES.iter().copied().find(|f| f.name == name)
}

/// The families' names, comma-separated, for messages.
pub fn family_names() -> String {
    FAMILIES.map(|f| f.name).join(", ")
}

impl Family {
    /// The seed the benchmark uses: the size's seed for a cold family, its first drifting
    /// sequence's ([`Size::drift_seed`]`(0)`) for a drift family.
    pub fn default_seed(&self) -> u64 {
        match self.mode {
            Mode::Cold => self.size.seed,
            Mode::Drift => self.size.drift_seed(0),
        }
    }

    /// The benchmark's number of problems: [`COLD_POOL`] or [`DRIFT_STEPS`].
    pub fn default_count(&self) -> u64 {
        match self.mode {
            Mode::Cold => COLD_POOL as u64,
            Mode::Drift => DRIFT_STEPS as u64,
        }
    }

    /// The name of problem `k` from seed `seed`: `NAME-sSEED-kK` (`n8-s8000-k3`,
    /// `n8-drift-s9000-k3`).
    pub fn problem_name(&self, seed: u64, k: u64) -> String {
        format!("{}-s{seed}-k{k}", self.name)
    }

    /// The `count` problems of this family from `seed`, named by [`Family::problem_name`],
    /// generated one at a time (a long drifting sequence is never held in memory). An error
    /// in words for `count == 0`, and for a cold family whose last seed `seed + count - 1`
    /// does not fit in a `u64`.
    pub fn problems(
        &self,
        seed: u64,
        count: u64,
    ) -> Result<Box<dyn Iterator<Item = DenseQp>>, String> {
        if count == 0 {
            return Err("--count must be at least 1".into());
        }
        let this = *self;
        let named = move |k: u64, mut qp: DenseQp| {
            qp.name = Some(this.problem_name(seed, k));
            qp
        };
        match self.mode {
            Mode::Cold => {
                if seed.checked_add(count - 1).is_none() {
                    return Err(format!(
                        "--seed {seed} with --count {count}: the last problem's seed (seed + \
                         count - 1) does not fit in 64 bits"
                    ));
                }
                let size = self.size;
                Ok(Box::new(
                    (0..count).map(move |k| named(k, size.cold_problem(seed + k))),
                ))
            }
            Mode::Drift => {
                let s = self.size;
                let seq = DriftingSequence::new(seed, s.n, s.m_eq, s.m_ineq, DRIFT, &options());
                Ok(Box::new(
                    (0..count).zip(seq).map(move |(k, qp)| named(k, qp)),
                ))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn families_are_found_by_name_and_unique() {
        for f in FAMILIES {
            assert_eq!(family(f.name), Some(f));
        }
        assert_eq!(family("n9"), None);
        assert_eq!(family_names(), "n8, n40, n8-drift, n40-drift");
    }

    #[test]
    fn defaults_are_the_benchmarks() {
        let n8 = family("n8").expect("n8");
        assert_eq!((n8.default_seed(), n8.default_count()), (8_000, 64));
        let d = family("n40-drift").expect("n40-drift");
        assert_eq!((d.default_seed(), d.default_count()), (41_000, 32));
    }

    #[test]
    fn problems_are_the_generators_with_names() {
        let f = family("n8").expect("n8");
        let got: Vec<DenseQp> = f.problems(5, 3).expect("ok").collect();
        for (k, qp) in got.iter().enumerate() {
            let mut want = N8.cold_problem(5 + k as u64);
            want.name = Some(format!("n8-s5-k{k}"));
            assert_eq!(qp, &want);
        }
        let f = family("n40-drift").expect("n40-drift");
        let got: Vec<DenseQp> = f.problems(7, 4).expect("ok").collect();
        let want = N40.drift_sequence(7, 4);
        assert_eq!(got.len(), 4);
        for (k, (g, w)) in got.iter().zip(want).enumerate() {
            assert_eq!(
                g.name.as_deref(),
                Some(format!("n40-drift-s7-k{k}").as_str())
            );
            assert_eq!(
                (&g.h, &g.f, &g.a, &g.bl, &g.bu),
                (&w.h, &w.f, &w.a, &w.bl, &w.bu)
            );
            assert_eq!((&g.lb, &g.ub), (&w.lb, &w.ub));
        }
    }

    #[test]
    fn bad_counts_and_seeds_are_errors() {
        let f = family("n8").expect("n8");
        assert!(f.problems(1, 0).is_err());
        assert!(f.problems(u64::MAX, 2).is_err());
        assert!(f.problems(u64::MAX, 1).is_ok());
        let d = family("n8-drift").expect("n8-drift");
        assert!(d.problems(u64::MAX, 2).is_ok());
    }
}
