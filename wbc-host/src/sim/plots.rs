//! Figures of the arm simulations (the paper's Fig. 6-11), as PNG and SVG with plotters.
//!
//! The last stage of the simulation pipeline: a simulation reduces each algorithm's run to a
//! [`PlotRun`] (one entry per control cycle), and the functions here draw the figures of
//! Li et al., *An Overview of Multi-task Control for Redundant Robot Based on Quadratic
//! Programming* (CIAC 2023), Sect. 4:
//!
//! | function | file stem | paper | content |
//! | --- | --- | --- | --- |
//! | [`fig6_task_errors`] | `fig6_task_errors` | Fig. 6 | scenario A: task errors x, y, theta, joint-space error |
//! | [`fig7_acceleration_loss`] | `fig7_acceleration_loss` | Fig. 7 | scenario A: acceleration loss per task |
//! | [`fig8_time_histogram`] | `fig8_time_histogram` | Fig. 8 | histogram of the compute time per cycle |
//! | [`fig9_time_split`] | `fig9_time_split` | Fig. 9 | mean time per cycle: building the problem vs solving the QPs |
//! | [`fig10_alpha_q1`] | `fig10_alpha_q1` | Fig. 10 | scenario B: joint-limit activation alpha and joint 1 in its limit band |
//! | [`fig11_task_errors_limit`] | `fig11_task_errors_limit` | Fig. 11 | scenario B: task errors |
//!
//! [`write_all_scenario_a`] writes Fig. 6-9; [`write_all_scenario_b`] writes Fig. 10, 11 and
//! Fig. 8, 9 of the scenario B runs (`fig8_time_histogram_b`, `fig9_time_split_b`).
//!
//! Every figure is written twice into the output folder, as `STEM.png` (the size of its
//! `FIG*_SIZE` constant, in pixels) and as `STEM.svg` (same size in user units). Text uses
//! DejaVu Sans, embedded in the crate (`wbc-host/assets/DejaVuSans.ttf`, Bitstream Vera
//! licence) and registered with plotters under the family [`FONT_FAMILY`], so drawing needs no
//! system font library and gives the same pictures whatever fonts the machine has.
//!
//! Data are taken as they come: non-finite points are skipped (a line is broken there), a run
//! without data keeps its legend entry and draws nothing, and empty or NaN-only input gives
//! empty axes, never a panic. Runs get the colours of [`PALETTE`] in order (at most
//! [`MAX_RUNS`] runs per figure).

use std::error::Error;
use std::fmt;
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// One algorithm's run, reduced to what the figures show. All vectors have one entry per
/// control cycle.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlotRun {
    /// Legend entry (the CLI's algorithm name, e.g. "hqp-nullspace").
    pub label: String,
    /// Time of each cycle (s).
    pub t: Vec<f64>,
    /// Task errors, reference minus actual: x (m), y (m), theta (rad), ||q_ref - q||_2 (rad).
    pub task_error: Vec<[f64; 4]>,
    /// Acceleration loss per task, PD-expected minus achieved task acceleration: x, y
    /// (m/s^2), theta (rad/s^2), posture as the 2-norm over the 4 joints (rad/s^2).
    pub acc_loss: Vec<[f64; 4]>,
    /// Compute time of each control step, split into building the WBC problem and solving
    /// its QPs (microseconds).
    pub build_us: Vec<f64>,
    /// See `build_us`.
    pub solve_us: Vec<f64>,
    /// Activation alpha of the joint-limit task (scenario B; empty for scenario A).
    pub alpha: Vec<f64>,
    /// Joint 1 angle in degrees (scenario B; may be empty for scenario A).
    pub q1_deg: Vec<f64>,
}

/// The joint-1 limit band of scenario B, in degrees: hard limits `lo`, `hi` and buffer width
/// `beta`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimitBand {
    /// Lower hard limit (deg).
    pub lo: f64,
    /// Upper hard limit (deg).
    pub hi: f64,
    /// Width of the buffer zone inside each limit (deg): the zone edges are `lo + beta` and
    /// `hi - beta`.
    pub beta: f64,
}

/// Size in pixels (width, height) of Fig. 6, task errors of scenario A (2 x 2 panels).
pub const FIG6_SIZE: (u32, u32) = (1400, 900);
/// Size in pixels (width, height) of Fig. 7, acceleration loss of scenario A (2 x 2 panels).
pub const FIG7_SIZE: (u32, u32) = (1400, 900);
/// Size in pixels (width, height) of Fig. 8, histogram of the compute time (one panel).
pub const FIG8_SIZE: (u32, u32) = (1400, 800);
/// Size in pixels (width, height) of Fig. 9, mean build and solve time (one panel).
pub const FIG9_SIZE: (u32, u32) = (1400, 800);
/// Size in pixels (width, height) of Fig. 10, alpha and q1 of scenario B (2 panels, stacked).
pub const FIG10_SIZE: (u32, u32) = (1400, 900);
/// Size in pixels (width, height) of Fig. 11, task errors of scenario B (2 x 2 panels).
pub const FIG11_SIZE: (u32, u32) = (1400, 900);

/// Most runs one figure takes: one colour of [`PALETTE`] each.
pub const MAX_RUNS: usize = 8;

/// Colours of the runs, in order (RGB): the Okabe-Ito colour-blind-safe palette, ordered so
/// that the first five stay clearly apart on white; yellow, the faintest, comes last.
pub const PALETTE: [(u8, u8, u8); MAX_RUNS] = [
    (0, 114, 178),   // blue
    (213, 94, 0),    // vermillion
    (0, 158, 115),   // bluish green
    (204, 121, 167), // reddish purple
    (230, 159, 0),   // orange
    (86, 180, 233),  // sky blue
    (0, 0, 0),       // black
    (240, 228, 66),  // yellow
];

/// Line width of the data curves, in pixels.
pub const LINE_WIDTH: u32 = 2;

/// Font family under which the embedded DejaVu Sans is registered; all text uses it.
pub const FONT_FAMILY: &str = "sans-serif";

/// Percentiles (of the finite values of all runs) that bound the y range of Fig. 7.
pub const ACC_LOSS_PERCENTILES: (f64, f64) = (1.0, 99.0);

/// Percentile of the compute times (all runs) at which Fig. 8 clips its x axis.
pub const TIME_CLIP_PERCENTILE: f64 = 99.5;

/// Fig. 7 clips to [`ACC_LOSS_PERCENTILES`] only when the full range of a panel's data is
/// more than this many times the span between them (there are spikes).
pub const SPIKE_RATIO: f64 = 3.0;

/// Number of histogram bins of Fig. 8, shared by all runs.
pub const HISTOGRAM_BINS: usize = 60;

/// DejaVu Sans, Bitstream Vera licence (`wbc-host/assets/LICENSE-DejaVu.txt`).
static FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

// Font sizes in pixels: the figures are shown about 900 px wide (scale ~0.64), where these
// become ~19, 17, 14, 12 and 14 px.
const TITLE_FONT: u32 = 30;
const CAPTION_FONT: u32 = 26;
const AXIS_FONT: u32 = 22;
const TICK_FONT: u32 = 19;
const LEGEND_FONT: u32 = 22;

/// Colour of the hard limits and buffer-zone edges of Fig. 10.
const LIMIT_COLOR: RGBColor = RGBColor(90, 90, 90);
/// Colours of the two parts of Fig. 9's bars.
const BUILD_COLOR: RGBColor = RGBColor(0, 114, 178);
const SOLVE_COLOR: RGBColor = RGBColor(230, 159, 0);

/// Finite data are clamped to this magnitude before clipping, so that segment arithmetic on
/// absurd values (1e300) cannot overflow.
const DATA_CLAMP: f64 = 1e15;
/// Axis ranges never exceed this magnitude.
const RANGE_CAP: f64 = 1e12;

/// Why a figure could not be written.
#[derive(Debug)]
pub enum PlotError {
    /// The output folder could not be created.
    CreateDir {
        /// The folder.
        dir: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// Drawing or writing one file failed.
    Draw {
        /// The file being written.
        path: PathBuf,
        /// What plotters reported.
        message: String,
    },
    /// The embedded font could not be registered with plotters.
    Font,
    /// More runs than [`MAX_RUNS`]: their colours could not be told apart.
    TooManyRuns {
        /// The file stem of the figure.
        stem: String,
        /// Number of runs given.
        runs: usize,
    },
}

impl fmt::Display for PlotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlotError::CreateDir { dir, source } => {
                write!(f, "cannot create folder {}: {source}", dir.display())
            }
            PlotError::Draw { path, message } => {
                write!(f, "cannot write {}: {message}", path.display())
            }
            PlotError::Font => write!(f, "cannot register the embedded font DejaVuSans.ttf"),
            PlotError::TooManyRuns { stem, runs } => write!(
                f,
                "{stem}: {runs} runs, but at most {MAX_RUNS} can be told apart by colour"
            ),
        }
    }
}

impl Error for PlotError {
    fn source(&self) -> Option<&(dyn Error + 'static)> {
        match self {
            PlotError::CreateDir { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// Result of the drawing code; the error of either backend, boxed.
type DrawResult<T = ()> = Result<T, Box<dyn Error>>;

/// Registers the embedded font once per process; later calls return the first outcome.
fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}

/// Colour of run `i`.
fn run_color(i: usize) -> RGBColor {
    let (r, g, b) = PALETTE[i % MAX_RUNS];
    RGBColor(r, g, b)
}

// ---------------------------------------------------------------------------------------------
// Public figure functions.

/// Fig. 6: scenario A's task errors against time, 2 x 2 panels (x, y, theta,
/// ||q_ref - q||_2), one line per run, time axis from 0 to `t_max` (s). Writes
/// `fig6_task_errors.png` and `.svg` ([`FIG6_SIZE`]) into `dir` and returns their paths.
pub fn fig6_task_errors(
    runs: &[PlotRun],
    t_max: f64,
    dir: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let stem = "fig6_task_errors";
    check_runs(runs, stem)?;
    let fig = task_error_figure(
        runs,
        t_max,
        "Fig. 6 - task errors (reference minus actual), scenario A",
    );
    write_figure(&fig, FIG6_SIZE, dir, stem)
}

/// Fig. 7: scenario A's acceleration loss per task (PD-expected minus achieved task
/// acceleration) against time, 2 x 2 panels like Fig. 6. When a panel's data (all runs,
/// finite values) span more than [`SPIKE_RATIO`] times their [`ACC_LOSS_PERCENTILES`], its
/// y range is that percentile span plus a margin, so that the initial spikes do not flatten
/// the curves, and its caption says "clipped"; otherwise it shows all data. Writes
/// `fig7_acceleration_loss.png` and `.svg` ([`FIG7_SIZE`]).
pub fn fig7_acceleration_loss(
    runs: &[PlotRun],
    t_max: f64,
    dir: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let stem = "fig7_acceleration_loss";
    check_runs(runs, stem)?;
    let x = time_range(runs, Some(t_max));
    let specs = [
        ("(a) x", "x acc. loss (m/s²)"),
        ("(b) y", "y acc. loss (m/s²)"),
        ("(c) θ", "θ acc. loss (rad/s²)"),
        ("(d) posture", "posture acc. loss, 2-norm (rad/s²)"),
    ];
    let mut panels = Vec::with_capacity(4);
    for (c, (caption, y_desc)) in specs.iter().enumerate() {
        let lines = runs
            .iter()
            .map(|r| split_finite(&r.t, r.acc_loss.iter().map(|a| a[c])))
            .collect::<Vec<_>>();
        let visible = visible_values(&lines, x);
        let (y, clipped) = percentile_range(&visible, ACC_LOSS_PERCENTILES, 0.15);
        let caption = if clipped {
            format!(
                "{caption} - clipped to the {}-{}th percentile",
                ACC_LOSS_PERCENTILES.0, ACC_LOSS_PERCENTILES.1
            )
        } else {
            caption.to_string()
        };
        panels.push(LinePanel {
            caption,
            x_desc: "t (s)".into(),
            y_desc: y_desc.to_string(),
            x,
            y,
            runs: lines,
            zero_line: true,
            ..LinePanel::default()
        });
    }
    let fig = PanelsFigure {
        title: "Fig. 7 - acceleration loss (PD-expected minus achieved), scenario A".into(),
        legend: run_legend(runs),
        grid: (2, 2),
        panels,
    };
    write_figure(&fig, FIG7_SIZE, dir, stem)
}

/// Fig. 8: histogram of the compute time per cycle (`build_us[k] + solve_us[k]`, µs), one
/// outlined, lightly filled step histogram per run over [`HISTOGRAM_BINS`] bins shared by all
/// runs; the x axis ends at the [`TIME_CLIP_PERCENTILE`] of all runs' times (said in its
/// label). Writes `fig8_time_histogram.png` and `.svg` ([`FIG8_SIZE`]).
pub fn fig8_time_histogram(runs: &[PlotRun], dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    time_histogram(runs, dir, "fig8_time_histogram", "")
}

/// Fig. 9: mean compute time per cycle of each run, as a stacked bar (building the WBC
/// problem below, solving its QPs above, µs), one bar per run labelled with its name.
/// Writes `fig9_time_split.png` and `.svg` ([`FIG9_SIZE`]).
pub fn fig9_time_split(runs: &[PlotRun], dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    time_split(runs, dir, "fig9_time_split", "")
}

/// Fig. 10: scenario B, two panels stacked: (a) the activation alpha of the joint-limit task
/// and (b) joint 1 (deg) against time, with the hard limits `band.lo`, `band.hi` ("limit")
/// and the buffer zones up to `lo + beta` and from `hi - beta` (shaded, "buffer zone").
/// The time axis spans the runs' data. Writes `fig10_alpha_q1.png` and `.svg`
/// ([`FIG10_SIZE`]).
pub fn fig10_alpha_q1(
    runs: &[PlotRun],
    band: &LimitBand,
    dir: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let stem = "fig10_alpha_q1";
    check_runs(runs, stem)?;
    let x = time_range(runs, None);
    let alpha_lines = runs
        .iter()
        .map(|r| split_finite(&r.t, r.alpha.iter().copied()))
        .collect::<Vec<_>>();
    let q1_lines = runs
        .iter()
        .map(|r| split_finite(&r.t, r.q1_deg.iter().copied()))
        .collect::<Vec<_>>();

    let band_ok = band.lo.is_finite() && band.hi.is_finite() && band.lo < band.hi;
    let beta_ok = band_ok && band.beta.is_finite() && band.beta > 0.0;
    let mut q1_values = visible_values(&q1_lines, x);
    let mut hlines = Vec::new();
    let mut bands = Vec::new();
    if band_ok {
        q1_values.extend([band.lo, band.hi]);
        hlines.push(HLine {
            y: band.lo,
            dashed: false,
        });
        hlines.push(HLine {
            y: band.hi,
            dashed: false,
        });
    }
    if beta_ok {
        let (lo_edge, hi_edge) = (band.lo + band.beta, band.hi - band.beta);
        bands.push((band.lo, lo_edge));
        bands.push((hi_edge, band.hi));
        hlines.push(HLine {
            y: lo_edge,
            dashed: true,
        });
        hlines.push(HLine {
            y: hi_edge,
            dashed: true,
        });
    }
    let (q_lo, q_hi) = min_max(&q1_values);
    let q_range = padded_range(q_lo, q_hi, 0.08);

    let mut legend = run_legend(runs);
    if band_ok {
        legend.push(LegendEntry {
            label: "limit".into(),
            mark: Mark::Line(LIMIT_COLOR),
        });
    }
    if beta_ok {
        legend.push(LegendEntry {
            label: "buffer zone".into(),
            mark: Mark::Zone(LIMIT_COLOR),
        });
    }
    let panels = vec![
        LinePanel {
            caption: "(a) activation of the joint-limit task".into(),
            x_desc: "t (s)".into(),
            y_desc: "α (-)".into(),
            x,
            y: (-0.05, 1.05),
            runs: alpha_lines,
            ..LinePanel::default()
        },
        LinePanel {
            caption: "(b) joint 1 angle".into(),
            x_desc: "t (s)".into(),
            y_desc: "q1 (deg)".into(),
            x,
            y: q_range,
            runs: q1_lines,
            hlines,
            bands,
            ..LinePanel::default()
        },
    ];
    let fig = PanelsFigure {
        title: "Fig. 10 - joint-limit task activation and joint 1, scenario B".into(),
        legend,
        grid: (2, 1),
        panels,
    };
    write_figure(&fig, FIG10_SIZE, dir, stem)
}

/// Fig. 11: scenario B's task errors against time, 2 x 2 panels like Fig. 6 (x, y, theta,
/// ||q_ref - q||_2), time axis from 0 to `t_max` (s). Writes `fig11_task_errors_limit.png`
/// and `.svg` ([`FIG11_SIZE`]).
pub fn fig11_task_errors_limit(
    runs: &[PlotRun],
    t_max: f64,
    dir: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let stem = "fig11_task_errors_limit";
    check_runs(runs, stem)?;
    let fig = task_error_figure(
        runs,
        t_max,
        "Fig. 11 - task errors (reference minus actual), scenario B (joint limit)",
    );
    write_figure(&fig, FIG11_SIZE, dir, stem)
}

/// Scenario A's figures: Fig. 6, 7 (time axis 0 to `t_max`), 8 and 9. Returns every written
/// path (PNG and SVG of each figure, in figure order).
pub fn write_all_scenario_a(
    runs: &[PlotRun],
    t_max: f64,
    dir: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let mut paths = fig6_task_errors(runs, t_max, dir)?;
    paths.extend(fig7_acceleration_loss(runs, t_max, dir)?);
    paths.extend(fig8_time_histogram(runs, dir)?);
    paths.extend(fig9_time_split(runs, dir)?);
    Ok(paths)
}

/// Scenario B's figures: Fig. 10, 11 (time axis over the runs' data) and Fig. 8, 9 of the
/// scenario B runs as `fig8_time_histogram_b` and `fig9_time_split_b`. Returns every written
/// path (PNG and SVG of each figure, in that order).
pub fn write_all_scenario_b(
    runs: &[PlotRun],
    band: &LimitBand,
    dir: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let mut paths = fig10_alpha_q1(runs, band, dir)?;
    let t_max = time_range(runs, None).1;
    paths.extend(fig11_task_errors_limit(runs, t_max, dir)?);
    paths.extend(time_histogram(
        runs,
        dir,
        "fig8_time_histogram_b",
        ", scenario B",
    )?);
    paths.extend(time_split(runs, dir, "fig9_time_split_b", ", scenario B")?);
    Ok(paths)
}

// ---------------------------------------------------------------------------------------------
// Figure builders shared by the public functions.

fn check_runs(runs: &[PlotRun], stem: &str) -> Result<(), PlotError> {
    if runs.len() > MAX_RUNS {
        Err(PlotError::TooManyRuns {
            stem: stem.to_string(),
            runs: runs.len(),
        })
    } else {
        Ok(())
    }
}

/// The 2 x 2 task-error figure of Fig. 6 and Fig. 11.
fn task_error_figure(runs: &[PlotRun], t_max: f64, title: &str) -> PanelsFigure {
    let x = time_range(runs, Some(t_max));
    let specs = [
        ("(a) x error", "x error (m)"),
        ("(b) y error", "y error (m)"),
        ("(c) θ error", "θ error (rad)"),
        ("(d) joint-space error", "||q_ref - q||_2 (rad)"),
    ];
    let panels = specs
        .iter()
        .enumerate()
        .map(|(c, (caption, y_desc))| {
            let lines = runs
                .iter()
                .map(|r| split_finite(&r.t, r.task_error.iter().map(|e| e[c])))
                .collect::<Vec<_>>();
            let (lo, hi) = min_max(&visible_values(&lines, x));
            LinePanel {
                caption: caption.to_string(),
                x_desc: "t (s)".into(),
                y_desc: y_desc.to_string(),
                x,
                y: padded_range(lo, hi, 0.05),
                runs: lines,
                zero_line: true,
                ..LinePanel::default()
            }
        })
        .collect();
    PanelsFigure {
        title: title.to_string(),
        legend: run_legend(runs),
        grid: (2, 2),
        panels,
    }
}

/// Fig. 8 under any file stem (`title_suffix` names the scenario).
fn time_histogram(
    runs: &[PlotRun],
    dir: &Path,
    stem: &str,
    title_suffix: &str,
) -> Result<Vec<PathBuf>, PlotError> {
    check_runs(runs, stem)?;
    let per_run: Vec<Vec<f64>> = runs.iter().map(cycle_times).collect();
    let mut all: Vec<f64> = per_run.iter().flatten().copied().collect();
    all.sort_by(f64::total_cmp);

    let (lo, hi) = if all.is_empty() {
        (0.0, 1.0)
    } else {
        let lo = all[0].max(-RANGE_CAP);
        let hi = percentile(&all, TIME_CLIP_PERCENTILE).min(RANGE_CAP);
        if hi > lo {
            (lo, hi)
        } else {
            // All times (nearly) equal: one bin-width band around them.
            let half = (lo.abs() * 0.05).max(0.5);
            (lo - half, lo + half)
        }
    };
    let width = (hi - lo) / HISTOGRAM_BINS as f64;
    let mut beyond = 0usize;
    let counts: Vec<Vec<u64>> = per_run
        .iter()
        .map(|times| {
            let mut c = vec![0u64; HISTOGRAM_BINS];
            for &v in times {
                if v > hi || v < lo {
                    beyond += 1;
                    continue;
                }
                let k = (((v - lo) / width) as usize).min(HISTOGRAM_BINS - 1);
                c[k] += 1;
            }
            c
        })
        .collect();
    let ymax = counts.iter().flatten().copied().max().unwrap_or(0);
    let x_desc = if all.is_empty() {
        "compute time per cycle, build + solve (µs) - no data".to_string()
    } else {
        format!(
            "compute time per cycle, build + solve (µs) - axis clipped at the {}th percentile \
             of all runs, {} µs; {beyond} cycles beyond",
            TIME_CLIP_PERCENTILE,
            fmt_value(hi),
        )
    };
    let fig = HistogramFigure {
        title: format!("Fig. 8 - distribution of the compute time per cycle{title_suffix}"),
        legend: run_legend(runs),
        x_desc,
        x: (lo, hi),
        ymax: (ymax as f64 * 1.1).max(1.0),
        counts,
    };
    write_figure(&fig, FIG8_SIZE, dir, stem)
}

/// Fig. 9 under any file stem (`title_suffix` names the scenario).
fn time_split(
    runs: &[PlotRun],
    dir: &Path,
    stem: &str,
    title_suffix: &str,
) -> Result<Vec<PathBuf>, PlotError> {
    check_runs(runs, stem)?;
    let bars = runs
        .iter()
        .map(|r| {
            let (b, s) = (finite_mean(&r.build_us), finite_mean(&r.solve_us));
            match (b, s) {
                (None, None) => None,
                (b, s) => Some((
                    b.unwrap_or(0.0).clamp(0.0, RANGE_CAP),
                    s.unwrap_or(0.0).clamp(0.0, RANGE_CAP),
                )),
            }
        })
        .collect::<Vec<_>>();
    let fig = SplitFigure {
        title: format!("Fig. 9 - mean compute time per cycle{title_suffix}"),
        legend: vec![
            LegendEntry {
                label: "build WBC problem".into(),
                mark: Mark::Bar(BUILD_COLOR),
            },
            LegendEntry {
                label: "solve QPs".into(),
                mark: Mark::Bar(SOLVE_COLOR),
            },
        ],
        labels: runs.iter().map(|r| r.label.clone()).collect(),
        bars,
    };
    write_figure(&fig, FIG9_SIZE, dir, stem)
}

fn run_legend(runs: &[PlotRun]) -> Vec<LegendEntry> {
    runs.iter()
        .enumerate()
        .map(|(i, r)| LegendEntry {
            label: r.label.clone(),
            mark: Mark::Line(run_color(i)),
        })
        .collect()
}

/// Per-cycle compute time `build + solve` of one run, finite values only.
fn cycle_times(r: &PlotRun) -> Vec<f64> {
    r.build_us
        .iter()
        .zip(&r.solve_us)
        .map(|(b, s)| b + s)
        .filter(|v| v.is_finite())
        .collect()
}

fn finite_mean(v: &[f64]) -> Option<f64> {
    let (sum, n) = v
        .iter()
        .filter(|x| x.is_finite())
        .fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    let mean = sum / n as f64;
    (n > 0 && mean.is_finite()).then_some(mean)
}

// ---------------------------------------------------------------------------------------------
// Data helpers: ranges, percentiles, splitting, decimation, clipping.

/// Time axis: 0 to `t_max` when that is a positive finite number, else over the data
/// (from min(0, first t) to the last t); (0, 1) without data.
fn time_range(runs: &[PlotRun], t_max: Option<f64>) -> (f64, f64) {
    let ts: Vec<f64> = runs
        .iter()
        .flat_map(|r| r.t.iter().copied())
        .filter(|t| t.is_finite())
        .collect();
    let (t_lo, t_hi) = min_max(&ts);
    let lo = if t_lo.is_finite() {
        t_lo.clamp(-RANGE_CAP, 0.0)
    } else {
        0.0
    };
    let hi = match t_max {
        Some(t) if t.is_finite() && t > lo => t.min(RANGE_CAP),
        _ if t_hi.is_finite() && t_hi > lo => t_hi.min(RANGE_CAP),
        _ => lo + 1.0,
    };
    (lo, hi)
}

/// Polylines of `(t, y)` with every non-finite point removed (the line breaks there);
/// values are clamped to [`DATA_CLAMP`].
fn split_finite(t: &[f64], y: impl Iterator<Item = f64>) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for (&t, y) in t.iter().zip(y) {
        if t.is_finite() && y.is_finite() {
            cur.push((
                t.clamp(-DATA_CLAMP, DATA_CLAMP),
                y.clamp(-DATA_CLAMP, DATA_CLAMP),
            ));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// The y values of all points whose time lies in `x`.
fn visible_values(lines: &[Vec<Vec<(f64, f64)>>], x: (f64, f64)) -> Vec<f64> {
    lines
        .iter()
        .flatten()
        .flatten()
        .filter(|(t, _)| *t >= x.0 && *t <= x.1)
        .map(|&(_, y)| y)
        .collect()
}

/// Smallest and largest value; (NaN, NaN) for none.
fn min_max(v: &[f64]) -> (f64, f64) {
    v.iter()
        .filter(|x| x.is_finite())
        .fold((f64::NAN, f64::NAN), |(lo, hi), &x| (lo.min(x), hi.max(x)))
}

/// `[lo, hi]` widened by `margin` of its span on each side; a safe default for empty,
/// non-finite or degenerate input (never empty, never NaN, magnitude capped).
fn padded_range(lo: f64, hi: f64, margin: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) || lo > hi {
        return (-1.0, 1.0);
    }
    let (lo, hi) = (
        lo.clamp(-RANGE_CAP, RANGE_CAP),
        hi.clamp(-RANGE_CAP, RANGE_CAP),
    );
    let span = hi - lo;
    let scale = lo.abs().max(hi.abs());
    if span < 1e-12 || span <= 1e-9 * scale {
        // Constant data: a band of +-10 % around it, or [-1, 1] around (numerical) zero.
        let mid = 0.5 * (lo + hi);
        let half = if scale < 1e-12 { 1.0 } else { 0.1 * scale };
        return (mid - half, mid + half);
    }
    (lo - margin * span, hi + margin * span)
}

/// Linear-interpolated percentile `p` (0..100) of sorted, finite, non-empty data.
fn percentile(sorted: &[f64], p: f64) -> f64 {
    let pos = (p / 100.0).clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let (i, frac) = (pos.floor() as usize, pos - pos.floor());
    let j = (i + 1).min(sorted.len() - 1);
    sorted[i] + frac * (sorted[j] - sorted[i])
}

/// The y range of data with possible spikes: the full range (5 % margin) when it is at most
/// [`SPIKE_RATIO`] times the span between the percentiles `p`; otherwise that span plus
/// `margin` of it on each side, and `true` (values are clipped).
fn percentile_range(values: &[f64], p: (f64, f64), margin: f64) -> ((f64, f64), bool) {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return (padded_range(f64::NAN, f64::NAN, margin), false);
    }
    v.sort_by(f64::total_cmp);
    let (lo, hi) = (v[0], v[v.len() - 1]);
    let (p_lo, p_hi) = (percentile(&v, p.0), percentile(&v, p.1));
    if hi - lo <= SPIKE_RATIO * (p_hi - p_lo) {
        return (padded_range(lo, hi, 0.05), false);
    }
    let range = padded_range(p_lo, p_hi, margin);
    let clipped = lo < range.0 || hi > range.1;
    (range, clipped)
}

/// Keeps, of each run of consecutive points that fall into the same of `buckets` equal
/// x intervals over `x`, the first, lowest, highest and last. With one bucket per pixel
/// column the drawn line looks the same, with at most four points per column (10 000 cycles
/// of several runs keep the SVG small).
fn decimate(pts: &[(f64, f64)], x: (f64, f64), buckets: usize) -> Vec<(f64, f64)> {
    if buckets == 0 || pts.len() <= 4 * buckets {
        return pts.to_vec();
    }
    let w = (x.1 - x.0) / buckets as f64;
    let key = |t: f64| ((t - x.0) / w).floor() as i64;
    let mut out = Vec::with_capacity(4 * buckets);
    let mut i = 0;
    while i < pts.len() {
        let k = key(pts[i].0);
        let (mut lo, mut hi, mut j) = (i, i, i);
        while j < pts.len() && key(pts[j].0) == k {
            if pts[j].1 < pts[lo].1 {
                lo = j;
            }
            if pts[j].1 > pts[hi].1 {
                hi = j;
            }
            j += 1;
        }
        let mut idx = [i, lo, hi, j - 1];
        idx.sort_unstable();
        let mut last = usize::MAX;
        for n in idx {
            if n != last {
                out.push(pts[n]);
                last = n;
            }
        }
        i = j;
    }
    out
}

/// The part of segment `a`-`b` inside the rectangle `x` by `y` (Liang-Barsky).
fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    x: (f64, f64),
    y: (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - x.0),
        (dx, x.1 - a.0),
        (-dy, a.1 - y.0),
        (dy, y.1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                if r > t1 {
                    return None;
                }
                t0 = t0.max(r);
            } else {
                if r < t0 {
                    return None;
                }
                t1 = t1.min(r);
            }
        }
    }
    let at = |t: f64| (a.0 + t * dx, a.1 + t * dy);
    Some((at(t0), at(t1)))
}

/// The pieces of a polyline inside the rectangle `x` by `y` (plotters does not clip lines
/// to the plotting area, so curves beyond a clipped axis would cross the labels).
fn clip_polyline(pts: &[(f64, f64)], x: (f64, f64), y: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let flush = |cur: &mut Vec<(f64, f64)>, out: &mut Vec<Vec<(f64, f64)>>| {
        if cur.len() >= 2 {
            out.push(std::mem::take(cur));
        } else {
            cur.clear();
        }
    };
    for w in pts.windows(2) {
        match clip_segment(w[0], w[1], x, y) {
            None => flush(&mut cur, &mut out),
            Some((p, q)) => {
                if cur.last() != Some(&p) {
                    flush(&mut cur, &mut out);
                    cur.push(p);
                }
                cur.push(q);
                if q != w[1] {
                    flush(&mut cur, &mut out);
                }
            }
        }
    }
    flush(&mut cur, &mut out);
    out
}

/// `label` in lines that `fits`, broken after '-', '_' or ' ' (a piece that does not fit by
/// itself gets a line of its own).
fn wrap_label(label: &str, fits: &dyn Fn(&str) -> bool) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut cur = String::new();
    for piece in label.split_inclusive(['-', '_', ' ']) {
        let joined = format!("{cur}{piece}");
        if cur.is_empty() || fits(joined.trim_end()) {
            cur = joined;
        } else {
            lines.push(cur.trim_end().to_string());
            cur = piece.to_string();
        }
    }
    if !cur.is_empty() || lines.is_empty() {
        lines.push(cur.trim_end().to_string());
    }
    lines
}

/// Tick label with about four significant digits, scientific notation for very small or
/// large magnitudes.
fn fmt_tick(v: &f64) -> String {
    fmt_value(*v)
}

/// See [`fmt_tick`].
fn fmt_value(v: f64) -> String {
    let a = v.abs();
    if a < 1e-12 {
        return "0".into();
    }
    if !(1e-3..1e5).contains(&a) {
        return format!("{v:.1e}");
    }
    let decimals = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

// ---------------------------------------------------------------------------------------------
// Drawing.

/// A figure that can be drawn on any plotters backend.
trait Figure {
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static;
}

/// Writes `STEM.png` and `STEM.svg` of `fig` into `dir`.
fn write_figure<F: Figure>(
    fig: &F,
    size: (u32, u32),
    dir: &Path,
    stem: &str,
) -> Result<Vec<PathBuf>, PlotError> {
    ensure_font()?;
    fs::create_dir_all(dir).map_err(|source| PlotError::CreateDir {
        dir: dir.to_path_buf(),
        source,
    })?;
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));
    let err = |path: &Path| {
        let path = path.to_path_buf();
        move |e: Box<dyn Error>| PlotError::Draw {
            path,
            message: e.to_string(),
        }
    };
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        fig.draw_on(&root).map_err(err(&png))?;
        root.present().map_err(|e| err(&png)(e.into()))?;
    }
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        fig.draw_on(&root).map_err(err(&svg))?;
        root.present().map_err(|e| err(&svg)(e.into()))?;
    }
    Ok(vec![png, svg])
}

/// How a legend entry is marked.
#[derive(Clone, Copy)]
enum Mark {
    /// A line in this colour.
    Line(RGBColor),
    /// A filled box in this colour.
    Bar(RGBColor),
    /// A light shaded box with a dashed edge (a zone).
    Zone(RGBColor),
}

struct LegendEntry {
    label: String,
    mark: Mark,
}

const SWATCH_W: i32 = 40;
const SWATCH_GAP: i32 = 10;
const ITEM_GAP: i32 = 36;
const TITLE_H: i32 = 48;
const LEGEND_ROW_H: i32 = 36;
const HEADER_PAD: i32 = 10;

/// Draws the title and a one-or-more-row legend across the top of `root`; returns the
/// area below.
fn draw_header<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    legend: &[LegendEntry],
) -> DrawResult<DrawingArea<DB, Shift>>
where
    DB::ErrorType: 'static,
{
    let (w, _) = root.dim_in_pixel();
    let w = w as i32;
    let legend_font = TextStyle::from((FONT_FAMILY, LEGEND_FONT).into_font());

    // Lay the entries out in rows that fit the width.
    let mut rows: Vec<Vec<(usize, i32)>> = vec![Vec::new()];
    let mut row_w = 0;
    for (i, e) in legend.iter().enumerate() {
        let (tw, _) = root.estimate_text_size(&e.label, &legend_font)?;
        let item = SWATCH_W + SWATCH_GAP + tw as i32;
        let needed = if row_w == 0 {
            item
        } else {
            row_w + ITEM_GAP + item
        };
        if row_w > 0 && needed > w - 40 {
            rows.push(Vec::new());
            row_w = item;
        } else {
            row_w = needed;
        }
        if let Some(r) = rows.last_mut() {
            r.push((i, item));
        }
    }
    let n_rows = if legend.is_empty() {
        0
    } else {
        rows.len() as i32
    };
    let header_h = TITLE_H + n_rows * LEGEND_ROW_H + HEADER_PAD;
    let (head, body) = root.split_vertically(header_h);

    let title_style = TextStyle::from((FONT_FAMILY, TITLE_FONT).into_font())
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Center));
    head.draw(&Text::new(
        title.to_string(),
        (w / 2, TITLE_H / 2 + 2),
        title_style,
    ))?;

    let label_style = legend_font
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    for (r, row) in rows.iter().enumerate() {
        let total: i32 =
            row.iter().map(|(_, iw)| iw).sum::<i32>() + ITEM_GAP * (row.len() as i32 - 1).max(0);
        let mut x = (w - total) / 2;
        let yc = TITLE_H + r as i32 * LEGEND_ROW_H + LEGEND_ROW_H / 2;
        for &(i, item) in row {
            let e = &legend[i];
            match e.mark {
                Mark::Line(c) => {
                    head.draw(&PathElement::new(
                        vec![(x, yc), (x + SWATCH_W, yc)],
                        c.stroke_width(LINE_WIDTH + 2),
                    ))?;
                }
                Mark::Bar(c) => {
                    head.draw(&Rectangle::new(
                        [(x, yc - 10), (x + SWATCH_W, yc + 10)],
                        c.filled(),
                    ))?;
                }
                Mark::Zone(c) => {
                    head.draw(&Rectangle::new(
                        [(x, yc - 10), (x + SWATCH_W, yc + 10)],
                        c.mix(0.18).filled(),
                    ))?;
                    for dx in [0, 16, 32] {
                        head.draw(&PathElement::new(
                            vec![(x + dx, yc - 10), (x + dx + 8, yc - 10)],
                            c.stroke_width(LINE_WIDTH),
                        ))?;
                        head.draw(&PathElement::new(
                            vec![(x + dx, yc + 10), (x + dx + 8, yc + 10)],
                            c.stroke_width(LINE_WIDTH),
                        ))?;
                    }
                }
            }
            head.draw(&Text::new(
                e.label.clone(),
                (x + SWATCH_W + SWATCH_GAP, yc),
                label_style.clone(),
            ))?;
            x += item + ITEM_GAP;
        }
    }
    Ok(body)
}

/// A horizontal reference line across a panel.
struct HLine {
    y: f64,
    dashed: bool,
}

/// One panel of lines against time.
#[derive(Default)]
struct LinePanel {
    caption: String,
    x_desc: String,
    y_desc: String,
    x: (f64, f64),
    y: (f64, f64),
    /// Per run: its polylines (already split at non-finite points).
    runs: Vec<Vec<Vec<(f64, f64)>>>,
    /// Horizontal lines in [`LIMIT_COLOR`].
    hlines: Vec<HLine>,
    /// Shaded y bands `(from, to)` in [`LIMIT_COLOR`].
    bands: Vec<(f64, f64)>,
    /// A thin grey line at y = 0.
    zero_line: bool,
}

fn draw_line_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &LinePanel) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (x, y) = (p.x, p.y);
    let mut chart = ChartBuilder::on(area)
        .caption(&p.caption, (FONT_FAMILY, CAPTION_FONT))
        .margin(10)
        .margin_right(30)
        .x_label_area_size(64)
        .y_label_area_size(110)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)?;
    chart
        .configure_mesh()
        .x_desc(p.x_desc.as_str())
        .y_desc(p.y_desc.as_str())
        .label_style((FONT_FAMILY, TICK_FONT))
        .axis_desc_style((FONT_FAMILY, AXIS_FONT))
        .x_labels(8)
        .y_labels(6)
        .x_label_formatter(&fmt_tick)
        .y_label_formatter(&fmt_tick)
        .bold_line_style(RGBColor(215, 215, 215))
        .light_line_style(RGBColor(242, 242, 242))
        .draw()?;

    for &(from, to) in &p.bands {
        let (lo, hi) = (from.min(to).max(y.0), from.max(to).min(y.1));
        if lo < hi {
            chart.draw_series(std::iter::once(Rectangle::new(
                [(x.0, lo), (x.1, hi)],
                LIMIT_COLOR.mix(0.15).filled(),
            )))?;
        }
    }
    if p.zero_line && y.0 < 0.0 && y.1 > 0.0 {
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(x.0, 0.0), (x.1, 0.0)],
            RGBColor(110, 110, 110).stroke_width(1),
        )))?;
    }
    for h in &p.hlines {
        if !(h.y > y.0 && h.y < y.1) {
            continue;
        }
        let pts = vec![(x.0, h.y), (x.1, h.y)];
        if h.dashed {
            chart.draw_series(DashedLineSeries::new(
                pts,
                12,
                8,
                LIMIT_COLOR.stroke_width(LINE_WIDTH),
            ))?;
        } else {
            chart.draw_series(std::iter::once(PathElement::new(
                pts,
                LIMIT_COLOR.stroke_width(LINE_WIDTH),
            )))?;
        }
    }

    let plot_w = chart.plotting_area().dim_in_pixel().0 as usize;
    for (i, polys) in p.runs.iter().enumerate() {
        let style = run_color(i).stroke_width(LINE_WIDTH);
        let pieces: Vec<Vec<(f64, f64)>> = polys
            .iter()
            .flat_map(|poly| clip_polyline(&decimate(poly, x, plot_w), x, y))
            .collect();
        chart.draw_series(pieces.into_iter().map(|c| PathElement::new(c, style)))?;
    }
    Ok(())
}

/// Title, legend and panels on a grid (Fig. 6, 7, 10, 11).
struct PanelsFigure {
    title: String,
    legend: Vec<LegendEntry>,
    /// (rows, columns).
    grid: (usize, usize),
    panels: Vec<LinePanel>,
}

impl Figure for PanelsFigure {
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let body = draw_header(root, &self.title, &self.legend)?;
        for (area, panel) in body.split_evenly(self.grid).iter().zip(&self.panels) {
            draw_line_panel(area, panel)?;
        }
        Ok(())
    }
}

/// Fig. 8: step histograms on shared bins.
struct HistogramFigure {
    title: String,
    legend: Vec<LegendEntry>,
    x_desc: String,
    x: (f64, f64),
    ymax: f64,
    /// Per run, count per bin.
    counts: Vec<Vec<u64>>,
}

impl Figure for HistogramFigure {
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let body = draw_header(root, &self.title, &self.legend)?;
        let (x, ymax) = (self.x, self.ymax);
        let mut chart = ChartBuilder::on(&body)
            .margin(16)
            .margin_right(40)
            .x_label_area_size(70)
            .y_label_area_size(110)
            .build_cartesian_2d(x.0..x.1, 0.0..ymax)?;
        chart
            .configure_mesh()
            .x_desc(self.x_desc.as_str())
            .y_desc("cycles")
            .label_style((FONT_FAMILY, TICK_FONT))
            .axis_desc_style((FONT_FAMILY, AXIS_FONT))
            .x_labels(12)
            .y_labels(8)
            .x_label_formatter(&fmt_tick)
            .y_label_formatter(&fmt_tick)
            .bold_line_style(RGBColor(215, 215, 215))
            .light_line_style(RGBColor(242, 242, 242))
            .draw()?;
        let bins = HISTOGRAM_BINS;
        let width = (x.1 - x.0) / bins as f64;
        let edge = |k: usize| x.0 + k as f64 * width;
        for (i, counts) in self.counts.iter().enumerate() {
            if counts.iter().all(|&c| c == 0) {
                continue;
            }
            let color = run_color(i);
            chart.draw_series(counts.iter().enumerate().filter(|(_, &c)| c > 0).map(
                |(k, &c)| {
                    Rectangle::new(
                        [(edge(k), 0.0), (edge(k + 1), c as f64)],
                        color.mix(0.12).filled(),
                    )
                },
            ))?;
            let mut outline = Vec::with_capacity(2 * bins + 2);
            outline.push((edge(0), 0.0));
            for (k, &c) in counts.iter().enumerate() {
                outline.push((edge(k), c as f64));
                outline.push((edge(k + 1), c as f64));
            }
            outline.push((edge(bins), 0.0));
            chart.draw_series(std::iter::once(PathElement::new(
                outline,
                color.stroke_width(LINE_WIDTH),
            )))?;
        }
        Ok(())
    }
}

/// Fig. 9: one stacked bar (build, solve) per run.
struct SplitFigure {
    title: String,
    legend: Vec<LegendEntry>,
    labels: Vec<String>,
    /// Per run: mean build and solve time (µs), `None` without data.
    bars: Vec<Option<(f64, f64)>>,
}

impl Figure for SplitFigure {
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let body = draw_header(root, &self.title, &self.legend)?;
        let n = self.labels.len().max(1);
        let top = self
            .bars
            .iter()
            .flatten()
            .map(|(b, s)| b + s)
            .fold(0.0f64, f64::max);
        let ymax = if top > 0.0 { top * 1.15 } else { 1.0 };

        // Run names under the bars: wrapped after '-', '_' or ' ' to fit their slot, in the
        // largest font (22 down to 14 px) at which every name fits in three lines.
        let (w, _) = body.dim_in_pixel();
        let slot = (w as i32 - 170) / n as i32 - 12;
        let mut name_font = AXIS_FONT;
        let wrapped = loop {
            let style = TextStyle::from((FONT_FAMILY, name_font).into_font());
            let fits = |t: &str| {
                body.estimate_text_size(t, &style)
                    .map(|(tw, _)| tw as i32 <= slot)
                    .unwrap_or(true)
            };
            let wrapped: Vec<Vec<String>> =
                self.labels.iter().map(|l| wrap_label(l, &fits)).collect();
            let ok = wrapped
                .iter()
                .all(|lines: &Vec<String>| lines.len() <= 3 && lines.iter().all(|t| fits(t)));
            if ok || name_font <= 14 {
                break wrapped;
            }
            name_font -= 1;
        };

        // Room for the wrapped names and, below them, the axis description.
        let max_lines = wrapped.iter().map(Vec::len).max().unwrap_or(1) as u32;
        let name_area = 16 + max_lines * (name_font + 4) + AXIS_FONT + 16;
        let mut chart = ChartBuilder::on(&body)
            .margin(16)
            .margin_right(40)
            .x_label_area_size(name_area)
            .y_label_area_size(110)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), 0.0..ymax)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_desc("algorithm")
            .y_desc("mean time per cycle (µs)")
            .label_style((FONT_FAMILY, TICK_FONT))
            .axis_desc_style((FONT_FAMILY, AXIS_FONT))
            .x_labels(0)
            .y_labels(8)
            .y_label_formatter(&fmt_tick)
            .bold_line_style(RGBColor(215, 215, 215))
            .light_line_style(RGBColor(242, 242, 242))
            .draw()?;
        // `backend_coord` gives image pixels, and `root` covers the whole image.
        let name_style = TextStyle::from((FONT_FAMILY, name_font).into_font())
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Top));
        for (i, lines) in wrapped.iter().enumerate() {
            let (px, py) = chart.backend_coord(&(i as f64, 0.0));
            for (j, line) in lines.iter().enumerate() {
                let y = py + 10 + j as i32 * (name_font as i32 + 4);
                root.draw(&Text::new(line.clone(), (px, y), name_style.clone()))?;
            }
        }
        let half = 0.3;
        let value_style = TextStyle::from((FONT_FAMILY, TICK_FONT).into_font())
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Bottom));
        for (i, bar) in self.bars.iter().enumerate() {
            let Some((b, s)) = *bar else {
                chart.draw_series(std::iter::once(Text::new(
                    "no data",
                    (i as f64, ymax * 0.01),
                    value_style.clone(),
                )))?;
                continue;
            };
            let xc = i as f64;
            chart.draw_series([
                Rectangle::new([(xc - half, 0.0), (xc + half, b)], BUILD_COLOR.filled()),
                Rectangle::new([(xc - half, b), (xc + half, b + s)], SOLVE_COLOR.filled()),
            ])?;
            chart.draw_series(std::iter::once(Text::new(
                format!("{} + {} µs", fmt_value(b), fmt_value(s)),
                (xc, (b + s) + ymax * 0.01),
                value_style.clone(),
            )))?;
        }
        Ok(())
    }
}

/// One reaching run of any robot, as [`reach_figures`] draws it.
pub struct ReachPlot {
    /// Legend entry of the run (the algorithm).
    pub label: String,
    /// Time of each cycle (s).
    pub t: Vec<f64>,
    /// Tip position error `|p_ref - p|` (m) per cycle.
    pub position_error: Vec<f64>,
    /// Tip orientation error `|log(R_ref R')|` (rad) per cycle.
    pub orientation_error: Vec<f64>,
    /// Per joint, `(q - lo) / (hi - lo)` per cycle: 0 and 1 are the limits.
    pub joint_range: Vec<Vec<f64>>,
    /// Per joint, `tau / effort` per cycle: -1 and 1 are the limits.
    pub torque_ratio: Vec<Vec<f64>>,
}

/// The reaching scenario's figures: `reach_errors` (tip position and orientation error
/// against time) and `reach_joints` (each joint's position within its range and its torque
/// relative to its effort limit, the limits drawn as lines), PNG and SVG, into `dir`.
pub fn reach_figures(r: &ReachPlot, dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let joints = r.joint_range.len();
    if joints > MAX_RUNS {
        return Err(PlotError::TooManyRuns {
            stem: "reach_joints".into(),
            runs: joints,
        });
    }
    let x = min_max(&r.t);
    let panel = |caption: &str, y_desc: &str, lines: Vec<Vec<Vec<(f64, f64)>>>, hl: &[f64]| {
        let mut v = visible_values(&lines, x);
        v.extend_from_slice(hl);
        let (lo, hi) = min_max(&v);
        LinePanel {
            caption: caption.to_string(),
            x_desc: "t (s)".into(),
            y_desc: y_desc.to_string(),
            x,
            y: padded_range(lo, hi, 0.05),
            runs: lines,
            hlines: hl.iter().map(|&y| HLine { y, dashed: true }).collect(),
            zero_line: true,
            ..LinePanel::default()
        }
    };
    let errors = PanelsFigure {
        title: format!("Reaching: tip errors ({})", r.label),
        legend: vec![LegendEntry {
            label: r.label.clone(),
            mark: Mark::Line(run_color(0)),
        }],
        grid: (1, 2),
        panels: vec![
            panel(
                "(a) position error",
                "|p_ref - p| (m)",
                vec![split_finite(&r.t, r.position_error.iter().copied())],
                &[],
            ),
            panel(
                "(b) orientation error",
                "|log(R_ref R')| (rad)",
                vec![split_finite(&r.t, r.orientation_error.iter().copied())],
                &[],
            ),
        ],
    };
    let per_joint = |v: &[Vec<f64>]| {
        v.iter()
            .map(|j| split_finite(&r.t, j.iter().copied()))
            .collect::<Vec<_>>()
    };
    let joints_fig = PanelsFigure {
        title: format!(
            "Reaching: joints and torques against their limits ({})",
            r.label
        ),
        legend: (0..joints)
            .map(|i| LegendEntry {
                label: format!("joint {}", i + 1),
                mark: Mark::Line(run_color(i)),
            })
            .collect(),
        grid: (1, 2),
        panels: vec![
            panel(
                "(a) position within the range",
                "(q - lo) / (hi - lo)",
                per_joint(&r.joint_range),
                &[0.0, 1.0],
            ),
            panel(
                "(b) torque against the effort limit",
                "tau / effort",
                per_joint(&r.torque_ratio),
                &[-1.0, 1.0],
            ),
        ],
    };
    let mut files = write_figure(&errors, (1600, 700), dir, "reach_errors")?;
    files.extend(write_figure(&joints_fig, (1600, 700), dir, "reach_joints")?);
    Ok(files)
}
