//! Test support for the CLI tests: runs the built `wbc` binary and hands out fresh temporary
//! paths (one copy per test binary, as for the rest of `common`).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A finished `wbc` run: its exit code and its output as text.
pub struct Run {
    /// The exit code (a run killed by a signal fails in [`finished`]).
    pub code: i32,
    /// Standard output.
    pub stdout: String,
    /// Standard error.
    pub stderr: String,
}

impl Run {
    /// Standard output as one JSON value per line; a line that is not JSON fails the test.
    pub fn records(&self) -> Vec<serde_json::Value> {
        self.stdout
            .lines()
            .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("bad line {l:?}: {e}")))
            .collect()
    }
}

/// The exit code and output of a finished `wbc`, which must have exited normally (not by a
/// signal) with UTF-8 output, and must not have panicked.
pub fn finished(out: Output) -> Run {
    let run = Run {
        code: out.status.code().expect("exited normally, not by a signal"),
        stdout: String::from_utf8(out.stdout).expect("utf-8 stdout"),
        stderr: String::from_utf8(out.stderr).expect("utf-8 stderr"),
    };
    assert!(
        !run.stderr.contains("panicked"),
        "wbc panicked: {}",
        run.stderr
    );
    run
}

/// Runs `wbc ARGS` to the end ([`finished`]).
pub fn wbc(args: &[&str]) -> Run {
    let out = Command::new(env!("CARGO_BIN_EXE_wbc"))
        .args(args)
        .output()
        .expect("run wbc");
    finished(out)
}

/// A number unique within this test process, for fresh paths.
fn next() -> usize {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    COUNTER.fetch_add(1, Ordering::SeqCst)
}

/// A fresh file path `p<pid>_<k>.<ext>` in the folder `group` of the tests' temporary
/// directory (the folder is created, the file is not).
pub fn tmp_path(group: &str, ext: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(group);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(format!("p{}_{}.{ext}", std::process::id(), next()))
}

/// A fresh directory path `r<pid>_<k>` in the folder `group` of the tests' temporary
/// directory, removed if a previous run left it (not created: the tool under test does).
pub fn tmp_dir(group: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(group)
        .join(format!("r{}_{}", std::process::id(), next()));
    let _ = std::fs::remove_dir_all(&d);
    d
}
