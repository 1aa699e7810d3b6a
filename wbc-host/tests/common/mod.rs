//! Helpers shared by the wbc-host integration tests (each test binary compiles its own copy
//! and uses part of it).
#![allow(dead_code)]

pub mod cli;

use nalgebra::{SMatrix, Vector1};
use wbc_kernel::arm4_control::ArmTasks;

/// `max_i |x_i - r_i| / (1 + |r|_inf)`: the difference of `x` from the reference `r`,
/// relative to the reference's size.
pub fn rel(r: &[f64], x: &[f64]) -> f64 {
    assert_eq!(r.len(), x.len());
    let scale = 1.0 + r.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    r.iter()
        .zip(x)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / scale
}

/// `src`'s hard rows and bounds with the task levels `levels` of `src`, in that order (each
/// row with its own target and weight; equality rows only).
pub fn restack(src: &ArmTasks<f64>, levels: impl IntoIterator<Item = usize>) -> ArmTasks<f64> {
    let mut out = ArmTasks::<f64>::with_full_width();
    for r in 0..src.hard_rows() {
        let c = SMatrix::<f64, 1, 8>::from_row_slice(src.hard_row(r));
        let (lo, hi) = src.hard_bounds(r).unwrap();
        out.add_hard(&c, &Vector1::new(lo), &Vector1::new(hi))
            .unwrap();
    }
    for j in 0..src.nx() {
        let (lo, hi) = src.bounds(j).unwrap();
        out.set_bounds(j, lo, hi).unwrap();
    }
    for l in levels {
        out.begin_level().unwrap();
        for r in src.level_rows(l) {
            let a = SMatrix::<f64, 1, 8>::from_row_slice(src.task_row(r));
            let (_, w, b, _) = src.task_row_info(r).unwrap();
            out.add_task(&a, &Vector1::new(b), w).unwrap();
        }
    }
    out
}
