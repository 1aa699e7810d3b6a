//! `wbc model` and `wbc codegen`: a URDF robot's rigid-body model evaluated at given states,
//! or written as Rust source (model stage, the command-line face of [`crate::urdf`],
//! [`crate::codegen`] and the kernel's chain). `wbc codegen` is documented in
//! [`crate::codegen`]; it exits 2 for a refused URDF or an unwritable `--out`.
//!
//! ```text
//! wbc model --urdf FILE --tip LINK --states STATES.jsonl
//! ```
//!
//! Each line of `STATES.jsonl` (`-`: standard input; blank lines are skipped) is
//! `{"q": [...], "qd": [...]}`, the chain's movable joints from root to tip in that order.
//! For each, one JSON line goes to standard output:
//!
//! ```text
//! {"dof":7,"joint_names":[...],"M":[[...],...],"bias":[...],"tip_position":[x,y,z],
//!  "tip_rotation":[[...],[...],[...]],"jacobian":[[...] x 6],"jdot_qd":[...]}
//! ```
//!
//! `M` is `n x n` as a list of rows (symmetric), `bias` the `n` torques `c(q, qd)` (gravity
//! 9.81 m/s^2 along `-z` of the root), `tip_position` and `tip_rotation` (rows; columns are the
//! tip's axes) in root coordinates, `jacobian` the `6 x n` rows `vx, vy, vz, wx, wy, wz`,
//! `jdot_qd` the 6 entries of `Jdot qd`; all `f64`, printed to full precision (shortest
//! round trip).
//!
//! Exit status 0; 2 for a usage error, an unreadable or refused URDF (the message names the
//! element), or a malformed state line (`wbc: STATES:LINE: ...`; the lines before it are
//! printed). Chains of 1 to [`MODEL_MAX_DOF`] joints.

use std::io::{BufRead, Write};
use std::path::PathBuf;

use clap::Args;
use nalgebra::SVector;
use serde::{Deserialize, Serialize};
use wbc_kernel::model::{ModelState, RobotModel};

use crate::cli::{EXIT_INVALID, EXIT_OK};
use crate::urdf::{self, UrdfChain};

/// Largest number of movable joints `wbc model` evaluates (the kernel's chain has its length
/// at compile time; the tool instantiates 1 to this many).
pub const MODEL_MAX_DOF: usize = 12;

/// Arguments of `wbc model`.
#[derive(Clone, Debug, Args)]
pub struct ModelArgs {
    /// The robot's URDF file.
    #[arg(long, value_name = "FILE")]
    pub urdf: PathBuf,
    /// The tip link: the chain runs from the root link to it.
    #[arg(long, value_name = "LINK")]
    pub tip: String,
    /// One state per line, {"q": [...], "qd": [...]}; `-` reads standard input.
    #[arg(long, value_name = "STATES")]
    pub states: PathBuf,
}

/// Arguments of `wbc codegen`.
#[derive(Clone, Debug, Args)]
pub struct CodegenArgs {
    /// The robot's URDF file.
    #[arg(long, value_name = "FILE")]
    pub urdf: PathBuf,
    /// The tip link: the chain runs from the root link to it.
    #[arg(long, value_name = "LINK")]
    pub tip: String,
    /// Write to FILE instead of standard output.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// Runs `wbc codegen`; returns the exit status.
pub fn run_codegen(args: &CodegenArgs, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    let chain = match urdf::load_file(&args.urdf, &args.tip) {
        Ok(c) => c,
        Err(e) => {
            let _ = writeln!(err, "wbc: {}: {e}", args.urdf.display());
            return EXIT_INVALID;
        }
    };
    // The header names the file, not the path it was read from: the output does not depend
    // on where the command ran.
    let file = args
        .urdf
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default();
    let text = crate::codegen::render(
        &chain,
        &format!("wbc codegen --urdf {file} --tip {}", args.tip),
    );
    match &args.out {
        Some(path) => {
            if let Err(e) = std::fs::write(path, text) {
                let _ = writeln!(err, "wbc: {}: {e}", path.display());
                return EXIT_INVALID;
            }
        }
        None => {
            let _ = out.write_all(text.as_bytes());
        }
    }
    EXIT_OK
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StateLine {
    q: Vec<f64>,
    qd: Vec<f64>,
}

#[derive(Serialize)]
struct ModelRecord<'a> {
    dof: usize,
    joint_names: &'a [String],
    #[serde(rename = "M")]
    m: Vec<Vec<f64>>,
    bias: Vec<f64>,
    tip_position: [f64; 3],
    tip_rotation: [[f64; 3]; 3],
    jacobian: Vec<Vec<f64>>,
    jdot_qd: Vec<f64>,
}

fn record<'a, const N: usize>(c: &'a UrdfChain, s: &ModelState<f64, N>) -> ModelRecord<'a> {
    ModelRecord {
        dof: N,
        joint_names: &c.joint_names,
        m: (0..N)
            .map(|i| (0..N).map(|j| s.mass[(i, j)]).collect())
            .collect(),
        bias: s.bias.iter().copied().collect(),
        tip_position: [s.tip_position[0], s.tip_position[1], s.tip_position[2]],
        tip_rotation: std::array::from_fn(|i| std::array::from_fn(|j| s.tip_rotation[(i, j)])),
        jacobian: (0..6)
            .map(|i| (0..N).map(|j| s.jacobian[(i, j)]).collect())
            .collect(),
        jdot_qd: s.jdot_qd.iter().copied().collect(),
    }
}

/// Evaluates every state line with the chain of length `N`.
fn evaluate_all<const N: usize>(
    c: &UrdfChain,
    label: &str,
    lines: &[(usize, String)],
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> i32 {
    let Some(chain) = c.chain::<N>() else {
        let _ = writeln!(err, "wbc: {label}: the chain could not be built");
        return EXIT_INVALID;
    };
    for (no, line) in lines {
        let st: StateLine = match serde_json::from_str(line) {
            Ok(s) => s,
            Err(e) => {
                let _ = writeln!(
                    err,
                    "wbc: {label}:{no}: not a state line {{\"q\", \"qd\"}}: {e}"
                );
                return EXIT_INVALID;
            }
        };
        if st.q.len() != N || st.qd.len() != N {
            let _ = writeln!(
                err,
                "wbc: {label}:{no}: q has {} and qd {} entries; the chain has {N} joints ({})",
                st.q.len(),
                st.qd.len(),
                c.joint_names.join(", ")
            );
            return EXIT_INVALID;
        }
        let q = SVector::<f64, N>::from_column_slice(&st.q);
        let qd = SVector::<f64, N>::from_column_slice(&st.qd);
        let s = chain.evaluate(&q, &qd);
        let text = serde_json::to_string(&record(c, &s)).unwrap_or_default();
        let _ = writeln!(out, "{text}");
    }
    EXIT_OK
}

/// Runs `wbc model`; returns the exit status.
pub fn run_model(args: &ModelArgs, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    let chain = match urdf::load_file(&args.urdf, &args.tip) {
        Ok(c) => c,
        Err(e) => {
            let _ = writeln!(err, "wbc: {}: {e}", args.urdf.display());
            return EXIT_INVALID;
        }
    };
    let label = args.states.display().to_string();
    let reader: Box<dyn BufRead> = if args.states.as_os_str() == "-" {
        Box::new(std::io::BufReader::new(std::io::stdin()))
    } else {
        match std::fs::File::open(&args.states) {
            Ok(f) => Box::new(std::io::BufReader::new(f)),
            Err(e) => {
                let _ = writeln!(err, "wbc: {label}: {e}");
                return EXIT_INVALID;
            }
        }
    };
    let mut lines = vec![];
    for (i, l) in reader.lines().enumerate() {
        match l {
            Ok(l) if l.trim().is_empty() => {}
            Ok(l) => lines.push((i + 1, l)),
            Err(e) => {
                let _ = writeln!(err, "wbc: {label}:{}: {e}", i + 1);
                return EXIT_INVALID;
            }
        }
    }
    macro_rules! dispatch {
        ($($n:literal)*) => {
            match chain.dof() {
                $($n => evaluate_all::<$n>(&chain, &label, &lines, out, err),)*
                n => {
                    let _ = writeln!(
                        err,
                        "wbc: {}: the chain has {n} movable joints; `wbc model` evaluates 1 to {MODEL_MAX_DOF}",
                        args.urdf.display()
                    );
                    EXIT_INVALID
                }
            }
        };
    }
    dispatch!(1 2 3 4 5 6 7 8 9 10 11 12)
}
