//! Prints the per-class correctness table of the hard QP classes of issue 10 (markdown), or
//! writes the classes as exchange-format files for other solvers.
//!
//! ```text
//! cargo run --release --example hard_classes                  # the table, every class
//! cargo run --release --example hard_classes -- --class lp    # one class
//! cargo run --release --example hard_classes -- --write DIR   # the files, no solving
//! ```
//!
//! The table has, per class, the kernel in f64 (cold starts, and warm starts from the previous
//! problem of the class), in f32 (the problems that are meaningful in f32, see
//! `wbc_host::gen_hard::HardClass`) and Clarabel, each judged by `wbc_host::hard_check::judge`
//! (the tolerances are documented there). `--write DIR` writes, per class, `DIR/CLASS.jsonl`
//! (one problem per line, `wbc_host::qpjson::to_json`) and `DIR/CLASS.known.jsonl` (the known
//! answer and the tolerances of the same line, `wbc_host::hard_check::known_json`), which is
//! what `benches/hard_classes.py` reads.

use std::io::Write;
use std::path::PathBuf;

use wbc_host::gen_hard::HardClass;
use wbc_host::hard_check::{
    kernel_tallies, known_json, run_clarabel, table_header, table_row, tally, TOL_F64,
};
use wbc_host::qpjson::to_json;

fn usage() -> ! {
    eprintln!("usage: hard_classes [--class NAME] [--write DIR]");
    eprintln!("classes: {}", HardClass::ALL.map(|c| c.name()).join(", "));
    std::process::exit(2);
}

fn write(dir: &PathBuf, classes: &[HardClass]) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    for &c in classes {
        let problems = c.problems();
        let mut qp = std::fs::File::create(dir.join(format!("{}.jsonl", c.name())))?;
        let mut known = std::fs::File::create(dir.join(format!("{}.known.jsonl", c.name())))?;
        for p in &problems {
            writeln!(qp, "{}", to_json(&p.qp))?;
            writeln!(known, "{}", known_json(p))?;
        }
        eprintln!("{}: {} problems", c.name(), problems.len());
    }
    Ok(())
}

fn main() {
    let mut args = std::env::args().skip(1);
    let mut classes: Vec<HardClass> = HardClass::ALL.to_vec();
    let mut dir: Option<PathBuf> = None;
    while let Some(a) = args.next() {
        match a.as_str() {
            "--class" => {
                let name = args.next().unwrap_or_else(|| usage());
                classes = vec![HardClass::from_name(&name).unwrap_or_else(|| usage())];
            }
            "--write" => dir = Some(PathBuf::from(args.next().unwrap_or_else(|| usage()))),
            _ => usage(),
        }
    }
    if let Some(dir) = dir {
        if let Err(e) = write(&dir, &classes) {
            eprintln!("hard_classes: {}: {e}", dir.display());
            std::process::exit(1);
        }
        return;
    }
    println!("{}", table_header());
    for c in classes {
        let problems = c.problems();
        let mut rows = kernel_tallies(&problems);
        rows.push((
            "clarabel",
            tally(&problems, &run_clarabel(&problems), &TOL_F64),
        ));
        for (solver, t) in &rows {
            println!("{}", table_row(c.name(), solver, t));
        }
        if std::env::var_os("HARD_CLASSES_VERBOSE").is_some() {
            for (solver, t) in &rows {
                for f in &t.failures {
                    eprintln!("{solver}: {f}");
                }
            }
        }
    }
}
