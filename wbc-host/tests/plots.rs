//! The figures of `wbc_host::sim::plots` on synthetic runs: every function writes a PNG of the
//! stated size that is not blank and an SVG of the same size with lines and the legend
//! labels; empty, NaN-only and oversized input gives `Ok` or a clear `Err`, never a panic.

use std::collections::HashSet;
use std::fs;
use std::path::{Path, PathBuf};

use wbc_host::sim::plots::{self, LimitBand, PlotError, PlotRun, MAX_RUNS, PALETTE};

const DT: f64 = 1e-3;
const STEPS: usize = 3000;
const T_MAX: f64 = STEPS as f64 * DT;

const BAND: LimitBand = LimitBand {
    lo: -40.0,
    hi: 40.0,
    beta: 8.0,
};

/// Fresh output folder for one test, under Cargo's per-target temporary folder.
fn out_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("plots")
        .join(name);
    let _ = fs::remove_dir_all(&dir);
    dir
}

/// Damped sinusoid `a e^{-t/tau} cos(w t)`.
fn damped(t: f64, a: f64, tau: f64, w: f64) -> f64 {
    a * (-t / tau).exp() * (w * t).cos()
}

/// One synthetic run; `k` varies the shapes. Scenario B signals are filled too.
fn run(label: &str, k: f64) -> PlotRun {
    let t: Vec<f64> = (0..STEPS).map(|i| i as f64 * DT).collect();
    let task_error = t
        .iter()
        .map(|&t| {
            [
                damped(t, 0.05 * k, 0.4, 9.0),
                damped(t, -0.03 * k, 0.6, 6.0),
                0.2 * k * (-t / 0.3).exp(),
                0.5 * (-t / (0.5 * k)).exp(),
            ]
        })
        .collect();
    let acc_loss = t
        .iter()
        .map(|&t| {
            [
                damped(t, 2.0 * k, 0.2, 15.0) + 0.05 * (40.0 * t).sin(),
                damped(t, 1.5, 0.3, 11.0 * k),
                (-t / 0.1).exp() * 5.0 + 0.02 * (30.0 * t).cos(),
                3.0 * (-t / (0.2 * k)).exp() + 0.01,
            ]
        })
        .collect();
    let build_us = (0..STEPS)
        .map(|i| 6.0 * k + 1.5 * ((i as f64) * 0.37).sin())
        .collect();
    let solve_us = (0..STEPS)
        .map(|i| 20.0 * k + 8.0 * ((i as f64 * 0.11).sin()).abs())
        .collect();
    let alpha = t
        .iter()
        .map(|&t| 1.0 / (1.0 + (-(t - 1.0 * k) * 8.0).exp()))
        .collect();
    let q1_deg = t
        .iter()
        .map(|&t| 36.0 - 30.0 * (-t / (0.4 * k)).exp() + 2.0 * (5.0 * t).sin())
        .collect();
    PlotRun {
        label: label.to_string(),
        t,
        task_error,
        acc_loss,
        build_us,
        solve_us,
        alpha,
        q1_deg,
    }
}

/// Four runs: two clean, one with NaN, infinite entries and spikes (in every signal), one
/// without data.
fn runs() -> Vec<PlotRun> {
    let mut dirty = run("hqp-original", 1.6);
    for i in [10, 11, 500, 1700] {
        dirty.task_error[i] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, f64::NAN];
        dirty.acc_loss[i] = [f64::INFINITY, f64::NAN, f64::NAN, f64::NEG_INFINITY];
        dirty.build_us[i] = f64::NAN;
        dirty.solve_us[i + 1] = f64::INFINITY;
        dirty.alpha[i] = f64::NAN;
        dirty.q1_deg[i] = f64::INFINITY;
        dirty.t[i + 2] = f64::NAN;
    }
    // Spikes: the huge initial acceleration loss Fig. 7 must clip, a compute-time outlier
    // Fig. 8 must clip, and an absurd error value.
    dirty.acc_loss[0] = [1e4, -1e4, 5e3, 1e4];
    dirty.acc_loss[1] = [8e3, -6e3, 2e3, 7e3];
    dirty.build_us[100] = 5e4;
    dirty.task_error[2000][0] = 1e300;
    vec![
        run("wqp1", 1.0),
        dirty,
        PlotRun {
            label: "empty-run".into(),
            ..PlotRun::default()
        },
        run("hqp-nullspace", 0.7),
    ]
}

/// Decoded PNG as RGB triples.
fn decode_png(path: &Path) -> (u32, u32, Vec<[u8; 3]>) {
    let decoder = png::Decoder::new(fs::File::open(path).expect("open png"));
    let mut reader = decoder.read_info().expect("png header");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("png frame");
    let bytes = &buf[..info.buffer_size()];
    let channels = match info.color_type {
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        other => panic!("{}: unexpected colour type {other:?}", path.display()),
    };
    assert_eq!(info.bit_depth, png::BitDepth::Eight, "{}", path.display());
    let px = bytes
        .chunks_exact(channels)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (info.width, info.height, px)
}

/// Number of pixels of exactly this colour.
fn count_color(px: &[[u8; 3]], (r, g, b): (u8, u8, u8)) -> usize {
    px.iter().filter(|p| **p == [r, g, b]).count()
}

/// The PNG has the stated size and is not blank; returns its pixels.
fn check_png(path: &Path, size: (u32, u32)) -> Vec<[u8; 3]> {
    let (w, h, px) = decode_png(path);
    assert_eq!((w, h), size, "{}: size", path.display());
    assert_eq!(px.len(), (w * h) as usize);
    let distinct: HashSet<[u8; 3]> = px.iter().copied().collect();
    // A blank image has 1 colour. Anti-aliased text alone gives a few hundred greys (the
    // empty-input figures measure ~255), and each run adds its colour: 20 is far above blank
    // and far below any figure with text.
    assert!(
        distinct.len() >= 20,
        "{}: only {} distinct colours",
        path.display(),
        distinct.len()
    );
    let background = px.iter().filter(|p| **p == [255, 255, 255]).count();
    let ink = 1.0 - background as f64 / px.len() as f64;
    // Text, axes, grid lines and curves: measured 7-18 % of the pixels for empty axes and
    // 15-36 % with data. An all-white image has 0; a figure flooded by mistake (one opaque
    // rectangle over everything, a black background) is above 60 %.
    assert!(
        (0.03..0.6).contains(&ink),
        "{}: {:.3} of the pixels are not background",
        path.display(),
        ink
    );
    px
}

/// Value of attribute `name` in the first tag of `svg`.
fn svg_attr<'a>(svg: &'a str, name: &str) -> Option<&'a str> {
    let tag_end = svg.find('>')?;
    let tag = &svg[..tag_end];
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    let len = tag[start..].find('"')?;
    Some(&tag[start..start + len])
}

/// The contents of every `<text>` element, trimmed and unescaped.
fn svg_texts(svg: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(start) = rest.find("<text") {
        rest = &rest[start..];
        let Some(open_end) = rest.find('>') else {
            break;
        };
        let Some(close) = rest.find("</text>") else {
            break;
        };
        let raw = rest[open_end + 1..close].trim();
        out.push(
            raw.replace("&lt;", "<")
                .replace("&gt;", ">")
                .replace("&quot;", "\"")
                .replace("&apos;", "'")
                .replace("&amp;", "&"),
        );
        rest = &rest[close + "</text>".len()..];
    }
    out
}

/// The SVG starts with `<svg` of the stated size, draws lines and shows `texts` as text
/// (each whole in one element, or split over up to three consecutive ones).
fn check_svg(path: &Path, size: (u32, u32), texts: &[&str]) -> String {
    let svg = fs::read_to_string(path).expect("read svg");
    assert!(svg.starts_with("<svg"), "{}: not an SVG", path.display());
    assert_eq!(svg_attr(&svg, "width"), Some(size.0.to_string().as_str()));
    assert_eq!(svg_attr(&svg, "height"), Some(size.1.to_string().as_str()));
    assert!(
        svg.contains("<polyline") || svg.contains("<path"),
        "{}: no lines",
        path.display()
    );
    let found = svg_texts(&svg);
    for t in texts {
        assert!(
            // Whole, or wrapped over up to three consecutive lines (Fig. 9's bar names).
            (1..=3).any(|k| found.windows(k).any(|w| w.concat() == *t)),
            "{}: no text {t:?} among {found:?}",
            path.display()
        );
    }
    assert!(
        svg.trim_end().ends_with("</svg>"),
        "{}: truncated",
        path.display()
    );
    svg
}

/// The two written files are `dir/STEM.png` and `dir/STEM.svg` and exist.
fn check_paths(paths: &[PathBuf], dir: &Path, stem: &str) -> (PathBuf, PathBuf) {
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));
    assert_eq!(paths, [png.clone(), svg.clone()]);
    assert!(png.is_file() && svg.is_file(), "{stem}: files missing");
    (png, svg)
}

fn labels(runs: &[PlotRun]) -> Vec<&str> {
    runs.iter().map(|r| r.label.as_str()).collect()
}

/// Pixels in the colour of run `i`. A run with data shows it along its curves (measured:
/// 2800-8000 pixels per figure here), a run without data only in its legend swatch, a
/// 40 x 5 px line (exactly 200 pixels).
fn run_pixels(px: &[[u8; 3]], i: usize) -> usize {
    count_color(px, PALETTE[i])
}

#[test]
fn fig6_task_errors_draws_every_run_with_data() {
    let dir = out_dir("fig6");
    let runs = runs();
    let paths = plots::fig6_task_errors(&runs, T_MAX, &dir).unwrap();
    let (png, svg) = check_paths(&paths, &dir, "fig6_task_errors");
    let px = check_png(&png, plots::FIG6_SIZE);
    // Runs 0, 1, 3 have curves in four panels; run 2 is empty: its swatch only (200 px).
    for i in [0, 1, 3] {
        assert!(run_pixels(&px, i) > 2000, "run {i}: {}", run_pixels(&px, i));
    }
    assert!(
        run_pixels(&px, 2) > 0,
        "the empty run keeps its legend swatch"
    );
    assert!(run_pixels(&px, 2) <= 320, "the empty run draws no curve");
    let mut texts = labels(&runs);
    texts.extend(["t (s)", "x error (m)", "y error (m)", "θ error (rad)"]);
    texts.push("||q_ref - q||_2 (rad)");
    check_svg(&svg, plots::FIG6_SIZE, &texts);
}

#[test]
fn fig7_acceleration_loss_clips_the_spikes() {
    let dir = out_dir("fig7");
    let runs = runs();
    let paths = plots::fig7_acceleration_loss(&runs, T_MAX, &dir).unwrap();
    let (png, svg) = check_paths(&paths, &dir, "fig7_acceleration_loss");
    let px = check_png(&png, plots::FIG7_SIZE);
    for i in [0, 1, 3] {
        assert!(run_pixels(&px, i) > 2000, "run {i}: {}", run_pixels(&px, i));
    }
    let mut texts = labels(&runs);
    texts.extend([
        "x acc. loss (m/s²)",
        "posture acc. loss, 2-norm (rad/s²)",
        "t (s)",
    ]);
    let svg = check_svg(&svg, plots::FIG7_SIZE, &texts);
    // The 1e4 spikes lie far outside the 1st-99th percentile: every panel says it clips.
    assert_eq!(svg.matches("clipped to the 1-99th percentile").count(), 4);
}

#[test]
fn fig7_without_spikes_says_nothing_about_clipping() {
    let dir = out_dir("fig7_clean");
    // A constant loss per panel: the percentile range holds every value.
    let mut r = run("flat", 1.0);
    r.acc_loss
        .iter_mut()
        .for_each(|a| *a = [0.5, -0.5, 0.0, 1.0]);
    let paths = plots::fig7_acceleration_loss(&[r], T_MAX, &dir).unwrap();
    let (_, svg) = check_paths(&paths, &dir, "fig7_acceleration_loss");
    let svg = fs::read_to_string(svg).unwrap();
    assert!(!svg.contains("clipped"));
}

#[test]
fn fig8_time_histogram_has_shared_clipped_bins() {
    let dir = out_dir("fig8");
    let runs = runs();
    let paths = plots::fig8_time_histogram(&runs, &dir).unwrap();
    let (png, svg) = check_paths(&paths, &dir, "fig8_time_histogram");
    let px = check_png(&png, plots::FIG8_SIZE);
    for i in [0, 1, 3] {
        assert!(run_pixels(&px, i) > 500, "run {i}: {}", run_pixels(&px, i));
    }
    let mut texts = labels(&runs);
    texts.push("cycles");
    let svg = check_svg(&svg, plots::FIG8_SIZE, &texts);
    // The 5e4 µs outlier is beyond the axis, which says where it ends.
    assert!(svg.contains("clipped at the 99.5th percentile"));
    assert!(svg.contains("(µs)"));
}

#[test]
fn fig9_time_split_stacks_build_and_solve() {
    let dir = out_dir("fig9");
    let runs = runs();
    let paths = plots::fig9_time_split(&runs, &dir).unwrap();
    let (png, svg) = check_paths(&paths, &dir, "fig9_time_split");
    let px = check_png(&png, plots::FIG9_SIZE);
    // Build (blue) and solve (orange) bars of three runs: large filled areas.
    assert!(count_color(&px, PALETTE[0]) > 5000);
    assert!(count_color(&px, PALETTE[4]) > 5000);
    let mut texts = labels(&runs);
    texts.extend(["build WBC problem", "solve QPs", "mean time per cycle (µs)"]);
    check_svg(&svg, plots::FIG9_SIZE, &texts);
}

#[test]
fn fig10_alpha_q1_shows_the_limit_band() {
    let dir = out_dir("fig10");
    let runs = runs();
    let paths = plots::fig10_alpha_q1(&runs, &BAND, &dir).unwrap();
    let (png, svg) = check_paths(&paths, &dir, "fig10_alpha_q1");
    let px = check_png(&png, plots::FIG10_SIZE);
    for i in [0, 1, 3] {
        assert!(run_pixels(&px, i) > 1000, "run {i}: {}", run_pixels(&px, i));
    }
    let mut texts = labels(&runs);
    texts.extend(["limit", "buffer zone", "q1 (deg)", "t (s)"]);
    check_svg(&svg, plots::FIG10_SIZE, &texts);
}

#[test]
fn fig11_task_errors_limit_draws_every_run_with_data() {
    let dir = out_dir("fig11");
    let runs = runs();
    let paths = plots::fig11_task_errors_limit(&runs, T_MAX, &dir).unwrap();
    let (png, svg) = check_paths(&paths, &dir, "fig11_task_errors_limit");
    let px = check_png(&png, plots::FIG11_SIZE);
    for i in [0, 1, 3] {
        assert!(run_pixels(&px, i) > 2000, "run {i}: {}", run_pixels(&px, i));
    }
    let mut texts = labels(&runs);
    texts.extend(["x error (m)", "t (s)"]);
    check_svg(&svg, plots::FIG11_SIZE, &texts);
}

#[test]
fn write_all_writes_every_figure() {
    let dir = out_dir("all");
    let runs = runs();
    let a = plots::write_all_scenario_a(&runs, T_MAX, &dir).unwrap();
    let b = plots::write_all_scenario_b(&runs, &BAND, &dir).unwrap();
    let names = |paths: &[PathBuf]| -> Vec<String> {
        paths
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect()
    };
    let stems_a = [
        ("fig6_task_errors", plots::FIG6_SIZE),
        ("fig7_acceleration_loss", plots::FIG7_SIZE),
        ("fig8_time_histogram", plots::FIG8_SIZE),
        ("fig9_time_split", plots::FIG9_SIZE),
    ];
    let stems_b = [
        ("fig10_alpha_q1", plots::FIG10_SIZE),
        ("fig11_task_errors_limit", plots::FIG11_SIZE),
        ("fig8_time_histogram_b", plots::FIG8_SIZE),
        ("fig9_time_split_b", plots::FIG9_SIZE),
    ];
    for (paths, stems) in [(&a, &stems_a), (&b, &stems_b)] {
        let expected: Vec<String> = stems
            .iter()
            .flat_map(|(s, _)| [format!("{s}.png"), format!("{s}.svg")])
            .collect();
        assert_eq!(names(paths), expected);
        for (pair, (_, size)) in paths.chunks(2).zip(stems.iter()) {
            check_png(&pair[0], *size);
            check_svg(&pair[1], *size, &labels(&runs));
        }
    }
    // The scenario B variants say so in their titles.
    let svg = fs::read_to_string(dir.join("fig9_time_split_b.svg")).unwrap();
    assert!(svg.contains("scenario B"));
}

/// Every figure on this input: `Ok`, files of the right size, nothing drawn in run colours
/// beyond the legend swatches.
fn all_figures_ok(runs: &[PlotRun], band: &LimitBand, t_max: f64, dir: &Path) {
    let a = plots::write_all_scenario_a(runs, t_max, dir).unwrap();
    let b = plots::write_all_scenario_b(runs, band, dir).unwrap();
    assert_eq!(a.len() + b.len(), 16);
    let sizes = [
        plots::FIG6_SIZE,
        plots::FIG7_SIZE,
        plots::FIG8_SIZE,
        plots::FIG9_SIZE,
        plots::FIG10_SIZE,
        plots::FIG11_SIZE,
        plots::FIG8_SIZE,
        plots::FIG9_SIZE,
    ];
    for (pair, size) in a.chunks(2).chain(b.chunks(2)).zip(sizes) {
        let px = check_png(&pair[0], size);
        // The legend keeps every run, with or without data.
        check_svg(&pair[1], size, &labels(runs));
        // Fig. 9 uses palette colours 0 and 4 for its bar legend; elsewhere a run colour
        // appears in its legend swatch only (200 px; 320 leaves room for rounding).
        if !pair[0].to_string_lossy().contains("fig9") {
            for i in 0..runs.len() {
                assert!(
                    run_pixels(&px, i) <= 320,
                    "{}: run {i} drew {} pixels",
                    pair[0].display(),
                    run_pixels(&px, i)
                );
            }
        }
    }
}

#[test]
fn empty_runs_give_empty_axes() {
    let runs: Vec<PlotRun> = ["a", "b", "c"]
        .iter()
        .map(|l| PlotRun {
            label: l.to_string(),
            ..PlotRun::default()
        })
        .collect();
    all_figures_ok(&runs, &BAND, T_MAX, &out_dir("empty"));
}

#[test]
fn no_runs_at_all_give_empty_axes() {
    all_figures_ok(&[], &BAND, T_MAX, &out_dir("none"));
}

#[test]
fn nan_data_and_nan_parameters_give_empty_axes() {
    let mut r = run("all-nan", 1.0);
    r.task_error.iter_mut().for_each(|e| *e = [f64::NAN; 4]);
    r.acc_loss.iter_mut().for_each(|e| *e = [f64::INFINITY; 4]);
    r.build_us.iter_mut().for_each(|v| *v = f64::NAN);
    r.solve_us.iter_mut().for_each(|v| *v = f64::NEG_INFINITY);
    r.alpha.iter_mut().for_each(|v| *v = f64::NAN);
    r.q1_deg.iter_mut().for_each(|v| *v = f64::NAN);
    let nan_band = LimitBand {
        lo: f64::NAN,
        hi: f64::INFINITY,
        beta: f64::NAN,
    };
    all_figures_ok(&[r.clone()], &BAND, T_MAX, &out_dir("nan"));
    all_figures_ok(&[r.clone()], &nan_band, f64::NAN, &out_dir("nan_params"));
    all_figures_ok(&[r], &nan_band, -1.0, &out_dir("negative_t_max"));
}

#[test]
fn degenerate_data_does_not_panic() {
    // Constant signals, a single cycle, mismatched lengths and a NaN time axis.
    let mut constant = run("constant", 1.0);
    constant
        .task_error
        .iter_mut()
        .for_each(|e| *e = [1.0, 0.0, -2.0, 3.0]);
    constant.build_us.iter_mut().for_each(|v| *v = 7.0);
    constant.solve_us.iter_mut().for_each(|v| *v = 0.0);
    constant.alpha.iter_mut().for_each(|v| *v = 0.0);
    let mut single = run("single", 1.0);
    single.t.truncate(1);
    let mut ragged = run("ragged", 1.0);
    ragged.task_error.truncate(10);
    ragged.alpha.clear();
    ragged.solve_us.truncate(3);
    let mut nan_t = run("nan-time", 1.0);
    nan_t.t.iter_mut().for_each(|t| *t = f64::NAN);
    let tiny_band = LimitBand {
        lo: 1.0,
        hi: 1.0 + 1e-13,
        beta: 1e6,
    };
    let runs = [constant, single, ragged, nan_t];
    let dir = out_dir("degenerate");
    plots::write_all_scenario_a(&runs, T_MAX, &dir).unwrap();
    plots::write_all_scenario_b(&runs, &tiny_band, &dir).unwrap();
    plots::write_all_scenario_b(&runs, &BAND, &dir).unwrap();
}

#[test]
fn too_many_runs_is_a_clear_error() {
    let runs: Vec<PlotRun> = (0..=MAX_RUNS).map(|i| run(&format!("r{i}"), 1.0)).collect();
    let dir = out_dir("too_many");
    let err = plots::fig6_task_errors(&runs, T_MAX, &dir).unwrap_err();
    assert!(matches!(err, PlotError::TooManyRuns { runs: 9, .. }));
    let msg = err.to_string();
    assert!(
        msg.contains("fig6_task_errors") && msg.contains('9'),
        "{msg}"
    );
    assert!(plots::write_all_scenario_b(&runs, &BAND, &dir).is_err());
}

#[test]
fn eight_runs_with_long_names_fit() {
    // The most runs a figure takes, with names as long as the CLI's longest: the legend
    // wraps onto a second row, Fig. 9 shrinks its tick labels, every label stays text.
    let names = [
        "wqp1",
        "wqp2",
        "hqp-original",
        "hqp-original-clarabel",
        "hqp-nullspace",
        "ghc-weighted-blend",
        "rhp-recursive-hierarchy",
        "hqp-nullspace-f32",
    ];
    assert_eq!(names.len(), MAX_RUNS);
    let runs: Vec<PlotRun> = names
        .iter()
        .enumerate()
        .map(|(i, n)| run(n, 0.6 + 0.15 * i as f64))
        .collect();
    let dir = out_dir("eight");
    let paths = plots::write_all_scenario_a(&runs, T_MAX, &dir).unwrap();
    let sizes = [
        plots::FIG6_SIZE,
        plots::FIG7_SIZE,
        plots::FIG8_SIZE,
        plots::FIG9_SIZE,
    ];
    for (pair, size) in paths.chunks(2).zip(sizes) {
        check_png(&pair[0], size);
        check_svg(&pair[1], size, &names);
    }
    // Smooth decays without spikes: Fig. 7 shows all of them, unclipped.
    let svg7 = fs::read_to_string(dir.join("fig7_acceleration_loss.svg")).unwrap();
    assert!(!svg7.contains("clipped"));
}

#[test]
fn unwritable_folder_is_an_error_naming_it() {
    let dir = out_dir("blocked");
    fs::create_dir_all(dir.parent().unwrap()).unwrap();
    fs::write(&dir, b"a file where the folder should be").unwrap();
    let err = plots::fig9_time_split(&runs(), &dir).unwrap_err();
    assert!(matches!(err, PlotError::CreateDir { .. }));
    assert!(err.to_string().contains("blocked"), "{err}");
    assert!(std::error::Error::source(&err).is_some());
    fs::remove_file(&dir).unwrap();
}
