//! Helpers shared by the benchmark summaries (`qp`, `arm`): robust statistics, the machine
//! load, where the summary goes, and whether this is a benchmarking run.

use std::path::PathBuf;
use std::time::Duration;

use criterion::Criterion;

/// Median and 90th percentile of `v` (sorted in place; `v` must not be empty).
pub fn stats(v: &mut [f64]) -> (f64, f64) {
    v.sort_by(|a, b| a.total_cmp(b));
    let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    (at(0.5), at(0.9))
}

/// Median of each series of `times[series][rep]`, then the median and 90th percentile of
/// those medians.
pub fn median_of_medians(times: &mut [Vec<f64>]) -> (f64, f64) {
    let mut med: Vec<f64> = times.iter_mut().map(|t| stats(t).0).collect();
    stats(&mut med)
}

/// Criterion settings of both benchmarks: short runs for a shared 2-core machine.
pub fn config() -> Criterion {
    Criterion::default()
        .sample_size(30)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
}

/// `count` empty time series with room for `reps` entries each.
pub fn slots(count: usize, reps: usize) -> Vec<Vec<f64>> {
    (0..count).map(|_| Vec::with_capacity(reps)).collect()
}

/// `/proc/loadavg` (Linux), to judge how noisy the machine was; `"unknown"` elsewhere.
pub fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

/// `<target dir>/NAME` (`CARGO_TARGET_TMPDIR` is `<target dir>/tmp`).
pub fn summary_path(name: &str) -> PathBuf {
    let tmp = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    tmp.parent()
        .map(|t| t.to_path_buf())
        .unwrap_or(tmp)
        .join(name)
}

/// Prints the summary and writes it to `<target dir>/NAME`.
pub fn publish(out: &str, name: &str) {
    println!("\n{out}");
    let path = summary_path(name);
    match std::fs::write(&path, out) {
        Ok(()) => println!("summary written to {}", path.display()),
        Err(e) => eprintln!("could not write {}: {e}", path.display()),
    }
}

/// `true` for a benchmarking run (`cargo bench`), not `cargo test --benches`, `--list` or
/// `--profile-time`.
pub fn bench_mode() -> bool {
    let args: Vec<String> = std::env::args().collect();
    let has = |s: &str| args.iter().any(|a| a == s);
    has("--bench") && !has("--test") && !has("--list") && !has("--profile-time")
}
