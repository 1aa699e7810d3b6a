//! `wbc sim`: the closed-loop arm simulations of Sect. 4.
//!
//! ```text
//! wbc sim --scenario fixed|transition|both (--algo NAME | --all) --out DIR
//!         [--plot] [--export-qps FILE.jsonl [--export-form solved|paper]]
//!         [--export-hierarchy FILE.jsonl] [--steps N] [--max-iter K] [--f32]
//! wbc sim --scenario reach --robot FILE --tip LINK (--algo wqp|hqp-nullspace | --all)
//!         --out DIR [--plot] [--steps N]
//! ```
//!
//! One algorithm writes `DIR/trajectory.csv` and `DIR/summary.json` and prints the summary;
//! `--all` runs every algorithm of the scenario into `DIR/NAME/` and prints the comparison
//! table (scenario A: the paper's Table 2 layout with its values in brackets; scenario B:
//! the joint limit's activation, the range of `q1` and the final errors). `--scenario both`
//! does this for both scenarios, into `DIR/fixed/` and `DIR/transition/`. `--plot` draws the
//! paper's figures of the runs into `DIR/figures/` (scenario A: Fig. 6-9; scenario B:
//! Fig. 10, 11 and its own Fig. 8-9). `--export-qps` writes every QP the controller solved
//! (every level of every cycle) in the exchange format, one per line, for `wbc qp solve`;
//! `--export-form paper` writes the kernel WQP's QPs in the paper's form instead (eq. 8 over
//! `[qdd; tau; v]`, the dynamics as equality rows), for solvers that take that problem.
//! `--export-hierarchy` writes every cycle's task stack as prioritised constraint levels with
//! the controller's command, for hierarchical solvers (docs/qp-json.md). Either export's work
//! runs inside the sim's per-cycle clock: time a run without one.
//!
//! Exit status: 0 when every cycle of every run ended optimal; 1 when some did not (every run
//! still completes and is written; stderr gives the count per run, the trajectory's `status`
//! column the cycles); 2 for a usage error (an algorithm the scenario does not run, `--f32`
//! with HQP-original, `--steps` out of range) or an output that cannot be written.
//!
//! `--scenario reach --robot FILE --tip LINK (--algo wqp|hqp-nullspace | --all)` runs the
//! reaching scenario of any URDF robot instead ([`crate::sim::reach`]): `trajectory.csv`,
//! `summary.json`, and with `--plot` `figures/reach_errors` and `figures/reach_joints`.

use std::io::Write;
use std::path::PathBuf;

use clap::{Args, ValueEnum};

use crate::dense::DenseQp;
use crate::qpjson;
use crate::sim::arm::{self, SimOptions, SimResult};
use crate::sim::output::{self, Summary};
use crate::sim::scenario::{Algo, ScenarioId};

/// Which scenarios `wbc sim` runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SimScenario {
    /// Scenario A: fixed priorities, step response (Table 2, Fig. 6-9).
    Fixed,
    /// Scenario B: joint-1 limit with a continuous priority transition (Fig. 10-11).
    Transition,
    /// Both, into `OUT/fixed/` and `OUT/transition/`.
    Both,
    /// Any robot from `--robot FILE --tip LINK` reaching a pose (`wbc_host::sim::reach`),
    /// with `--algo wqp|hqp-nullspace` or `--all` (both).
    Reach,
}

/// Arguments of `wbc sim`.
#[derive(Debug, Args)]
pub struct SimArgs {
    /// Scenario to run.
    #[arg(long, value_enum, default_value_t = SimScenario::Fixed)]
    pub scenario: SimScenario,
    /// Algorithm. Scenario A runs wqp1, wqp2, the HQPs, ghc, rhp and no-priority; scenario B
    /// wqp1, ghc, rhp1 and rhp2.
    #[arg(long, value_enum, conflicts_with = "all")]
    pub algo: Option<Algo>,
    /// Run every algorithm of the scenario and print the comparison table.
    #[arg(long)]
    pub all: bool,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Draw the paper's figures of the runs into OUT/figures/ (PNG and SVG).
    #[arg(long)]
    pub plot: bool,
    /// Write every QP solved to this `.jsonl` file (one algorithm, one scenario).
    #[arg(long, conflicts_with = "all")]
    pub export_qps: Option<PathBuf>,
    /// The form of the exported QPs: `solved` (what the controller solves; the kernel's WQP
    /// and HQP-nullspace over the nullspace of the dynamics) or `paper` (WQP only: eq. 8 over
    /// [qdd; tau; v], dynamics as equality rows). Each line carries it as `"form"`.
    #[arg(long, value_enum, default_value_t = ExportForm::Solved, requires = "export_qps")]
    pub export_form: ExportForm,
    /// Write every cycle's task hierarchy to this `.jsonl` file (kernel controllers: wqp1,
    /// wqp2, hqp-nullspace): the hard rows and bounds, then one level per priority level,
    /// rows scaled by the square root of their weight, with the controller's [qdd; tau], for
    /// solvers with a hierarchical mode (docs/qp-json.md).
    #[arg(long, conflicts_with_all = ["all", "export_qps"])]
    pub export_hierarchy: Option<PathBuf>,
    /// Control cycles (default 10 000 = 10 s).
    #[arg(long, default_value_t = 10_000)]
    pub steps: usize,
    /// Working-set changes allowed per QP of the kernel's solver (default 1000): what an
    /// iteration budget does to the closed loop. A QP that needs more ends `IterationLimit`.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub max_iter: Option<u32>,
    /// Run the controllers and the plant in `f32` (the microcontroller path). HQP-original is
    /// a host reference in `f64` only: refused with `--algo`, left out with `--all`.
    #[arg(long)]
    pub f32: bool,
    /// The robot of `--scenario reach`: a URDF file.
    #[arg(long, value_name = "FILE", requires = "tip")]
    pub robot: Option<PathBuf>,
    /// The tip link of `--robot`'s chain.
    #[arg(long, value_name = "LINK", requires = "robot")]
    pub tip: Option<String>,
}

/// `--export-form`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ExportForm {
    /// The QPs the controller solves.
    Solved,
    /// The kernel WQP's QPs in the paper's form (eq. 8 over `[qdd; tau; v]`).
    Paper,
}

/// `wbc sim --scenario reach --robot FILE --tip LINK (--algo wqp|hqp-nullspace | --all)`:
/// runs the reaching scenario, writes `trajectory.csv` and `summary.json` (and with `--plot`
/// `figures/reach_errors` and `figures/reach_joints`) into `OUT` (`OUT/NAME/` with `--all`),
/// prints each summary as a JSON line. Exit 0 when every cycle was optimal, 1 otherwise, 2
/// for a usage error or a refused URDF.
fn run_reach_cli(args: &SimArgs, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    use crate::sim::reach::{self, ReachAlgo};
    let (Some(robot), Some(tip)) = (&args.robot, &args.tip) else {
        let _ = writeln!(
            err,
            "wbc sim: --scenario reach needs --robot FILE and --tip LINK"
        );
        return 2;
    };
    if args.scenario != SimScenario::Reach {
        let _ = writeln!(err, "wbc sim: --robot runs --scenario reach only");
        return 2;
    }
    if args.export_qps.is_some()
        || args.export_hierarchy.is_some()
        || args.f32
        || args.max_iter.is_some()
    {
        let _ = writeln!(
            err,
            "wbc sim: --export-qps, --export-hierarchy, --f32 and --max-iter are options of the arm's scenarios"
        );
        return 2;
    }
    let algos = match (args.all, args.algo) {
        (true, _) => vec![ReachAlgo::Wqp, ReachAlgo::HqpNullspace],
        (false, Some(Algo::Wqp1)) => vec![ReachAlgo::Wqp],
        (false, Some(Algo::HqpNullspace)) => vec![ReachAlgo::HqpNullspace],
        (false, Some(a)) => {
            let _ = writeln!(
                err,
                "wbc sim: algorithm '{}' does not run in scenario 'reach' (available: wqp, hqp-nullspace)",
                a.name()
            );
            return 2;
        }
        (false, None) => {
            let _ = writeln!(err, "wbc sim: give --algo NAME or --all");
            return 2;
        }
    };
    let chain = match crate::urdf::load_file(robot, tip) {
        Ok(c) => c,
        Err(e) => {
            let _ = writeln!(err, "wbc sim: {}: {e}", robot.display());
            return 2;
        }
    };
    let mut code = 0;
    for algo in algos {
        let dir = if args.all {
            args.out.join(algo.name())
        } else {
            args.out.clone()
        };
        let r = match reach::run_reach(&chain, tip, algo, args.steps) {
            Ok(r) => r,
            Err(e) => {
                let _ = writeln!(err, "wbc sim: {}: {e}", robot.display());
                return 2;
            }
        };
        if let Err(e) = reach::write_reach_outputs(&dir, &r) {
            let _ = writeln!(err, "wbc sim: {}: {e}", dir.display());
            return 2;
        }
        if args.plot {
            if let Err(e) = crate::sim::plots::reach_figures(&r.plot(), &dir.join("figures")) {
                let _ = writeln!(err, "wbc sim: {e}");
                return 2;
            }
        }
        let s = r.summary();
        if s.non_optimal_cycles > 0 {
            let _ = writeln!(
                err,
                "wbc sim: reach {}: {} of {} cycles not optimal",
                algo.name(),
                s.non_optimal_cycles,
                s.steps
            );
            code = 1;
        }
        let _ = writeln!(out, "{}", serde_json::to_string(&s).unwrap_or_default());
    }
    code
}

/// Runs `wbc sim`; returns the exit code (module docs).
pub fn run_sim(args: &SimArgs, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    if args.steps == 0 || args.steps > 1_000_000 {
        let _ = writeln!(err, "wbc sim: --steps must be in 1..=1000000");
        return 2;
    }
    if args.scenario == SimScenario::Reach || args.robot.is_some() {
        return run_reach_cli(args, out, err);
    }
    if args.steps == 0 || args.steps > 1_000_000 {
        let _ = writeln!(err, "wbc sim: --steps must be in 1..=1000000");
        return 2;
    }
    let scenarios: &[ScenarioId] = match args.scenario {
        SimScenario::Fixed => &[ScenarioId::Fixed],
        SimScenario::Transition => &[ScenarioId::Transition],
        SimScenario::Both => &[ScenarioId::Fixed, ScenarioId::Transition],
        // Handled above.
        SimScenario::Reach => &[],
    };
    if (args.export_qps.is_some() || args.export_hierarchy.is_some()) && scenarios.len() > 1 {
        let _ = writeln!(
            err,
            "wbc sim: --export-qps and --export-hierarchy need one scenario"
        );
        return 2;
    }
    let mut plan: Vec<(ScenarioId, Vec<Algo>)> = Vec::new();
    for &sc in scenarios {
        let f64_only = |a: &Algo| matches!(a, Algo::HqpOriginal | Algo::HqpOriginalClarabel);
        let algos = match (args.all, args.algo) {
            (true, _) if args.f32 => {
                let skipped: Vec<&str> = sc
                    .algorithms()
                    .iter()
                    .filter(|a| f64_only(a))
                    .map(|a| a.name())
                    .collect();
                if !skipped.is_empty() {
                    let _ = writeln!(
                        err,
                        "wbc sim: --f32 leaves out {} (host-only f64 references)",
                        skipped.join(", ")
                    );
                }
                sc.algorithms()
                    .iter()
                    .copied()
                    .filter(|a| !f64_only(a))
                    .collect()
            }
            (true, _) => sc.algorithms().to_vec(),
            (false, Some(a)) if args.f32 && f64_only(&a) => {
                let _ = writeln!(
                    err,
                    "wbc sim: --f32 does not apply to {}: it is a host-only f64 reference",
                    a.name()
                );
                return 2;
            }
            (false, Some(a)) if sc.supports(a) => vec![a],
            (false, Some(a)) => {
                let _ = writeln!(
                    err,
                    "wbc sim: algorithm '{}' does not run in scenario '{}' (available: {})",
                    a.name(),
                    sc.name(),
                    sc.algorithm_names()
                );
                return 2;
            }
            (false, None) => {
                let _ = writeln!(err, "wbc sim: give --algo NAME or --all");
                return 2;
            }
        };
        plan.push((sc, algos));
    }
    // The exports that only the kernel's controllers have, refused before any file is made.
    for a in plan.iter().flat_map(|(_, algos)| algos) {
        let paper = args.export_qps.is_some() && args.export_form == ExportForm::Paper;
        let refused = match (paper, args.export_hierarchy.is_some()) {
            (true, _) => arm::paper_form_supported(*a).err(),
            (_, true) => arm::hierarchy_supported(*a).err(),
            _ => None,
        };
        if let Some(e) = refused {
            let _ = writeln!(err, "wbc sim: {e}");
            return 2;
        }
    }
    let opts = SimOptions {
        steps: args.steps,
        max_iterations: args.max_iter,
        qp_form: match args.export_form {
            ExportForm::Solved => arm::QpForm::Solved,
            ExportForm::Paper => arm::QpForm::Paper,
        },
        ..SimOptions::default()
    };
    let (Ok(mut export), Ok(mut hierarchy)) = (
        create_export(args.export_qps.as_ref(), err),
        create_export(args.export_hierarchy.as_ref(), err),
    ) else {
        return 2;
    };
    let nested = scenarios.len() > 1;
    let mut code = 0;
    for (sc, algos) in &plan {
        let base = if nested {
            args.out.join(sc.name())
        } else {
            args.out.clone()
        };
        let mut results: Vec<SimResult> = Vec::new();
        for &algo in algos {
            let name = algo.name();
            // The kernel's WQP and HQP-nullspace QPs are reduced to the dynamics' nullspace;
            // the host formulations' have their own variables (no "form" on their lines).
            let form = match (args.export_form, algo) {
                (ExportForm::Paper, _) => Some("paper"),
                (_, Algo::Wqp1 | Algo::Wqp2 | Algo::HqpNullspace) => Some("reduced"),
                _ => None,
            };
            let mut write_qp = |k: usize, lev: usize, qp: &DenseQp, _x: &[f64]| {
                if let Some(w) = export.as_mut() {
                    let mut qp = qp.clone();
                    qp.name = Some(format!("{name} cycle {k} level {}", lev + 1));
                    let _ = writeln!(w, "{}", qpjson::to_json_form(&qp, form));
                }
            };
            let obs: Option<&mut arm::QpObserver> = if args.export_qps.is_some() {
                Some(&mut write_qp)
            } else {
                None
            };
            let result = if let Some(hw) = hierarchy.as_mut() {
                let mut on = |k: usize, h: &arm::Hierarchy| {
                    let _ = writeln!(hw, "{}", hierarchy_json(name, k, h));
                };
                if args.f32 {
                    arm::run_arm_hierarchies::<f32>(*sc, algo, &opts, &mut on)
                } else {
                    arm::run_arm_hierarchies::<f64>(*sc, algo, &opts, &mut on)
                }
            } else if args.f32 {
                arm::run_arm::<f32>(*sc, algo, &opts, obs)
            } else {
                arm::run_arm::<f64>(*sc, algo, &opts, obs)
            };
            let result = match result {
                Ok(r) => r,
                Err(e) => {
                    let _ = writeln!(err, "wbc sim: {e}");
                    return 2;
                }
            };
            let dir = if args.all {
                base.join(name)
            } else {
                base.clone()
            };
            if let Err(e) = output::write_outputs(&dir, &result) {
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
            let bad = result.summary.non_optimal_cycles;
            if bad > 0 {
                let _ = writeln!(
                    err,
                    "wbc sim: {bad} of {} cycles of {} in scenario {} did not end optimal \
                     (the status column of {})",
                    result.summary.cycles,
                    name,
                    sc.name(),
                    dir.join("trajectory.csv").display()
                );
                code = 1;
            }
            results.push(result);
        }
        if args.all {
            let summaries: Vec<Summary> = results.iter().map(|r| r.summary.clone()).collect();
            let table = match sc {
                ScenarioId::Fixed => output::table2(&summaries),
                ScenarioId::Transition => output::table_transition(&summaries),
            };
            let _ = write!(out, "{table}");
            let _ = writeln!(
                out,
                "trajectories and summaries in {}/<algo>/",
                base.display()
            );
        }
        if args.plot {
            match output::write_figures(*sc, &results, &args.out.join("figures")) {
                Ok(files) => {
                    let _ = writeln!(
                        out,
                        "figures: {}",
                        files
                            .iter()
                            .map(|p| p.display().to_string())
                            .collect::<Vec<_>>()
                            .join(", ")
                    );
                }
                Err(e) => {
                    let _ = writeln!(err, "wbc sim: cannot draw the figures: {e}");
                    return 2;
                }
            }
        }
    }
    if let Some(mut w) = export {
        if let Err(e) = w.flush() {
            let _ = writeln!(err, "wbc sim: cannot write the QP export: {e}");
            return 2;
        }
    }
    code
}

/// The export file at `path`, if one is asked for; `Err` (after saying why on `err`) when it
/// cannot be created.
fn create_export(
    path: Option<&PathBuf>,
    err: &mut dyn Write,
) -> Result<Option<std::io::BufWriter<std::fs::File>>, ()> {
    let Some(p) = path else {
        return Ok(None);
    };
    match std::fs::File::create(p) {
        Ok(f) => Ok(Some(std::io::BufWriter::new(f))),
        Err(e) => {
            let _ = writeln!(err, "wbc sim: cannot create {}: {e}", p.display());
            Err(())
        }
    }
}

/// One line of `--export-hierarchy`: `{"name", "n", "levels": [{"A", "bl", "bu"}], "x"}`,
/// open sides as `null`, numbers in shortest round-trip form.
fn hierarchy_json(algo: &str, k: usize, h: &arm::Hierarchy) -> String {
    let side =
        |v: &[f64]| -> Vec<Option<f64>> { v.iter().map(|b| b.is_finite().then_some(*b)).collect() };
    let levels: Vec<serde_json::Value> = h
        .levels
        .iter()
        .map(|l| {
            let rows: Vec<&[f64]> = l.a.chunks(h.n.max(1)).collect();
            serde_json::json!({"A": rows, "bl": side(&l.bl), "bu": side(&l.bu)})
        })
        .collect();
    serde_json::json!({
        "name": format!("{algo} cycle {k}"),
        "n": h.n,
        "levels": levels,
        "x": h.x,
    })
    .to_string()
}
