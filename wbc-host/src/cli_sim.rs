//! `wbc sim`: the closed-loop simulations of Sect. 4.
//!
//! ```text
//! wbc sim --scenario fixed --algo NAME --out DIR [--export-qps FILE.jsonl] [--steps N] [--f32]
//! wbc sim --scenario fixed --all --out DIR
//! ```
//!
//! One algorithm writes `DIR/trajectory.csv` and `DIR/summary.json`; `--all` runs every
//! algorithm of scenario A into `DIR/NAME/` and prints the paper's Table 2 layout, with the
//! paper's values in brackets. `--export-qps` writes every QP the controller solved (every
//! level of every cycle) in the exchange format, one per line, for `wbc qp solve`.

use std::io::Write;
use std::path::PathBuf;

use clap::Args;

use crate::arm_sim::{self, Algo, SimOptions, SimResult};
use crate::dense::DenseQp;
use crate::formulation::hqp_original::Backend;
use crate::qpjson;

/// Arguments of `wbc sim`.
#[derive(Debug, Args)]
pub struct SimArgs {
    /// Scenario: `fixed` (scenario A, fixed priorities).
    #[arg(long, default_value = "fixed")]
    pub scenario: String,
    /// Algorithm: wqp1, wqp2, hqp-original, hqp-original-clarabel, hqp-nullspace.
    #[arg(long, conflicts_with = "all")]
    pub algo: Option<String>,
    /// Run every algorithm of the scenario and print Table 2.
    #[arg(long)]
    pub all: bool,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Write every QP solved to this `.jsonl` file (one algorithm only).
    #[arg(long, conflicts_with = "all")]
    pub export_qps: Option<PathBuf>,
    /// Control cycles (default 10 000 = 10 s).
    #[arg(long, default_value_t = 10_000)]
    pub steps: usize,
    /// Run the kernel algorithms in `f32` (the microcontroller path).
    #[arg(long)]
    pub f32: bool,
}

/// Runs `wbc sim`; returns the exit code (0 ok, 2 usage or I/O error, 1 a run with
/// non-optimal cycles is still 0: the summary reports them).
pub fn run_sim(args: &SimArgs, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    if args.scenario != "fixed" {
        let _ = writeln!(
            err,
            "wbc sim: unknown scenario '{}' (available: fixed)",
            args.scenario
        );
        return 2;
    }
    if args.steps == 0 || args.steps > 1_000_000 {
        let _ = writeln!(err, "wbc sim: --steps must be in 1..=1000000");
        return 2;
    }
    let opts = SimOptions {
        steps: args.steps,
        ..SimOptions::default()
    };
    let algos: Vec<Algo> = if args.all {
        Algo::TABLE.to_vec()
    } else {
        match args.algo.as_deref().map(Algo::parse) {
            Some(Some(a)) => vec![a],
            Some(None) => {
                let _ = writeln!(
                    err,
                    "wbc sim: unknown algorithm '{}' (available: wqp1, wqp2, hqp-original, hqp-original-clarabel, hqp-nullspace)",
                    args.algo.as_deref().unwrap_or_default()
                );
                return 2;
            }
            None => {
                let _ = writeln!(err, "wbc sim: give --algo NAME or --all");
                return 2;
            }
        }
    };
    let mut export = match &args.export_qps {
        Some(p) => match std::fs::File::create(p) {
            Ok(f) => Some(std::io::BufWriter::new(f)),
            Err(e) => {
                let _ = writeln!(err, "wbc sim: cannot create {}: {e}", p.display());
                return 2;
            }
        },
        None => None,
    };
    let mut summaries = Vec::new();
    for algo in algos {
        let mut write_qp = |k: usize, lev: usize, qp: DenseQp| {
            if let Some(w) = export.as_mut() {
                let mut qp = qp;
                qp.name = Some(format!("{} cycle {k} level {}", algo.name(), lev + 1));
                let _ = writeln!(w, "{}", qpjson::to_json(&qp));
            }
        };
        let result: SimResult = match algo {
            Algo::HqpOriginal => arm_sim::run_hqp_original(Backend::Kernel, &opts, |k, l, qp| {
                write_qp(k, l, qp.clone())
            }),
            #[cfg(feature = "clarabel")]
            Algo::HqpOriginalClarabel => {
                arm_sim::run_hqp_original(Backend::Clarabel, &opts, |k, l, qp| {
                    write_qp(k, l, qp.clone())
                })
            }
            _ if args.f32 => arm_sim::run_kernel::<f32>(algo, &opts, |k, l, qp| {
                write_qp(k, l, DenseQp::from_kernel(qp, None))
            }),
            _ => arm_sim::run_kernel::<f64>(algo, &opts, |k, l, qp| {
                write_qp(k, l, DenseQp::from_kernel(qp, None))
            }),
        };
        let dir = if args.all {
            args.out.join(algo.name())
        } else {
            args.out.clone()
        };
        if let Err(e) = arm_sim::write_outputs(&dir, &result) {
            let _ = writeln!(err, "wbc sim: cannot write {}: {e}", dir.display());
            return 2;
        }
        if !args.all {
            let _ = writeln!(
                out,
                "{}",
                serde_json::to_string(&result.summary).unwrap_or_default()
            );
        }
        summaries.push(result.summary);
    }
    if let Some(mut w) = export {
        if let Err(e) = w.flush() {
            let _ = writeln!(err, "wbc sim: cannot write the QP export: {e}");
            return 2;
        }
    }
    if args.all {
        let _ = write!(out, "{}", arm_sim::table2(&summaries));
        let _ = writeln!(
            out,
            "trajectories and summaries in {}/<algo>/",
            args.out.display()
        );
    }
    0
}
