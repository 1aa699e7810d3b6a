//! Prints the memory footprint of the kernel's QP types at the arm's capacity
//! (8 variables, 16 rows) and at the `wbc` tool's capacity (128 variables, 512 rows).
//!
//! `cargo run --example sizes`

use core::mem::size_of;
use wbc_kernel::qp::{QpProblem, QpSolver};

fn main() {
    println!("type                          f32 bytes   f64 bytes");
    println!(
        "QpSolver<_, 8, 16>          {:>10}  {:>10}",
        size_of::<QpSolver<f32, 8, 16>>(),
        size_of::<QpSolver<f64, 8, 16>>()
    );
    println!(
        "QpProblem<_, 8, 16>         {:>10}  {:>10}",
        size_of::<QpProblem<f32, 8, 16>>(),
        size_of::<QpProblem<f64, 8, 16>>()
    );
    println!(
        "QpSolver<_, 128, 512>       {:>10}  {:>10}",
        size_of::<QpSolver<f32, 128, 512>>(),
        size_of::<QpSolver<f64, 128, 512>>()
    );
    println!(
        "QpProblem<_, 128, 512>      {:>10}  {:>10}",
        size_of::<QpProblem<f32, 128, 512>>(),
        size_of::<QpProblem<f64, 128, 512>>()
    );
}
