//! `engine_report`: the results of an E6 engine co-simulation as a tribologist
//! reads them.
//!
//! Input: a run folder written by `cosim run` (`results.csv`: `time` then one
//! column per recorded variable named `instance.variable`; `summary.json`).
//! Output: [`EngineMetrics`] (to be merged into summary.json under `"engine"`,
//! see [`merge_into_summary`]), `report.md` with tables and embedded plots, and
//! the plots as PNG and SVG under `plots/`, and `report.html` (the same tables
//! and figures as interactive plots, plus a time-series view of any column;
//! [`html_report`] writes it for a run that is not an engine run). [`compare_runs`] puts several runs
//! side by side (the bearing swap, design sweeps): `comparison.md`,
//! `comparison.csv` and overlay plots; [`compare_study`] adds what a design
//! study is read with (scatter plots, rank correlations, the best point).
//!
//! Which run is an engine run is the scenario's to say (`[engine] crank`, the
//! command line's after-run hook passes the instance as [`ReportOptions::crank`]).
//! Crank angle: from `<crank>.theta` (unwrapped, rad, 0 = firing TDC), shown as
//! the cycle angle -360..360 deg (suction -360..-180, compression -180..0,
//! power 0..180, exhaust 180..360); the last `cycles` complete cycles are
//! analysed (see `signal`).
//!
//! Graceful degradation: a missing column leaves its metric `None` and its line
//! out of the plots, and is listed in the report; rows of a failed run that were
//! cut or hold NaN are repaired or dropped and the repair is reported. The only
//! fatal errors are an unreadable `results.csv`, a missing `crank.theta`, or no
//! usable rows.
//!
//! Code map: `table` (CSV reading), `signal` (cycle window, statistics,
//! spectra), `run` (a loaded run), `metrics` (the numbers), `figures` (which
//! plots, from which columns), `plot` (drawing), `markdown` (report.md),
//! `html` (report.html),
//! `compare` (several runs).
//!
//! Architecture invariant: reads results and writes only report.md, report.html, plots/,
//! comparison files and (on request) the `engine` key of summary.json; never
//! panics on any input data.

#![forbid(unsafe_code)]
mod compare;
mod energy;
mod figures;
mod html;
mod markdown;
mod metrics;
mod overview;
mod plot;
mod run;
mod signal;
mod study;
mod table;

pub use overview::time_series_overview;
pub use table::csv_fields;
pub use compare::{compare_runs, compare_study, key_metrics, ComparedRun, Comparison};
pub use study::{parse_best, spearman, BestPoint, Goal, StudyDesign};
pub use metrics::{
    AtAngle, BearingMetrics, EngineMetrics, FilmMinimum, FrictionRange, OrderAmplitude, PowerShare,
    Range, RingMetrics, SkirtMetrics,
};

use std::path::{Path, PathBuf};

/// A main bearing: its unit instance and the crank-train prefix of its journal
/// outputs (`mb1` for `crank.mb1_x`, ...).
#[derive(Debug, Clone, PartialEq)]
pub struct BearingNames {
    pub instance: String,
    pub journal: String,
}

/// What to analyse and how.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportOptions {
    /// Complete cycles analysed, counted back from the last one recorded (default 2).
    pub cycles: usize,
    /// Draw plots (PNG and SVG, and report.html). Off: metrics and report.md only.
    pub plots: bool,
    /// Instance names (defaults: the E6 scenario's); `crank` is the scenario's `[engine] crank`.
    pub crank: String,
    pub combustion: String,
    pub skirt: String,
    pub ring: String,
    pub bearings: Vec<BearingNames>,
    /// Radial clearance for the orbit plot when it cannot be inferred from the data [m].
    pub bearing_clearance_m: f64,
    /// Highest engine order drawn in the crank speed spectrum.
    pub max_order_speed: f64,
    /// Highest engine order drawn in the tilt acceleration spectrum.
    pub max_order_tilt: f64,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            cycles: 2,
            plots: true,
            crank: "crank".into(),
            combustion: "combustion".into(),
            skirt: "skirt".into(),
            ring: "ring".into(),
            bearings: vec![
                BearingNames {
                    instance: "bearing_front".into(),
                    journal: "mb1".into(),
                },
                BearingNames {
                    instance: "bearing_rear".into(),
                    journal: "mb2".into(),
                },
            ],
            bearing_clearance_m: 30e-6,
            max_order_speed: 12.0,
            max_order_tilt: 30.0,
        }
    }
}

/// The big-end bearing's instance in the E6 big-end scenario, and the crank train's
/// prefix of its rod-frame journal outputs (`crank.be_x`, ...).
pub const BIG_END: (&str, &str) = ("bearing_big_end", "be");

/// `opts` with the big-end bearing appended to the bearings when the results hold its
/// instance (`scenarios/e6_1800rpm_big_end.toml`) and `opts` does not name it already:
/// runs without a big end report as before.
fn with_big_end_if_present(run: &run::Run, opts: &ReportOptions) -> ReportOptions {
    let mut o = opts.clone();
    let (instance, journal) = BIG_END;
    if run.has_instance(instance) && !o.bearings.iter().any(|b| b.instance == instance) {
        o.bearings.push(BearingNames { instance: instance.into(), journal: journal.into() });
    }
    o
}

/// `opts` with the main bearings of a multi-cylinder run (`bearing_1`, `bearing_2`, ...
/// on the crank train's `mb1`, `mb2`, ...; `scenarios/i4_1800rpm.toml`) in place of the
/// E6's two when the results hold none of the bearings `opts` names but `bearing_1`.
fn with_numbered_bearings_if_present(run: &run::Run, opts: &ReportOptions) -> ReportOptions {
    let mut o = opts.clone();
    if !o.bearings.iter().any(|b| run.has_instance(&b.instance)) && run.has_instance("bearing_1") {
        o.bearings = (1..).take_while(|j| run.has_instance(&format!("bearing_{j}"))).map(|j| BearingNames { instance: format!("bearing_{j}"), journal: format!("mb{j}") }).collect();
    }
    o
}

/// Why a report could not be made at all.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: {message}", path.display())]
    Csv { path: PathBuf, message: String },
    #[error("{}: no column `{column}`: samples cannot be placed in the engine cycle", path.display())]
    MissingColumn { path: PathBuf, column: String },
    #[error("{}: no usable rows (need at least two samples with a finite crank angle)", path.display())]
    NoData { path: PathBuf },
    #[error("compare: none of the {count} runs could be read: {first}")]
    NoRuns { count: usize, first: String },
}

fn write(path: &Path, text: &str) -> Result<(), ReportError> {
    std::fs::write(path, text).map_err(|source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Analyses `run_dir/results.csv`, writes `run_dir/report.md` and (with
/// `opts.plots`) `run_dir/plots/*.png|svg` and `run_dir/report.html`, and
/// returns the metrics.
pub fn engine_report(run_dir: &Path, opts: &ReportOptions) -> Result<EngineMetrics, ReportError> {
    let run = run::Run::load(run_dir, opts)?;
    let with_big_end = with_big_end_if_present(&run, &with_numbered_bearings_if_present(&run, opts));
    let opts = &with_big_end;
    let mut m = metrics::compute(&run, opts);
    let planned = figures::plan(&run, &m, opts);
    let mut drawn = Vec::new();
    for p in &planned {
        let outcome = if !opts.plots {
            Err("plots switched off".to_string())
        } else {
            plot::write_figure(&run_dir.join("plots"), &p.figure).map(|_| ())
        };
        if let Err(msg) = &outcome {
            if opts.plots && !msg.contains("no data to plot") {
                m.warnings.push(format!("plot {}: {msg}", p.figure.stem));
            }
        }
        drawn.push(outcome);
    }
    // Columns first asked for by the figures.
    for extra in run.missing() {
        if !m.missing_columns.contains(&extra) {
            m.missing_columns.push(extra);
        }
    }
    let title = run_dir
        .file_name()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| run_dir.display().to_string());
    let text = markdown::report(&title, &run, &m, &planned, &drawn);
    write(&run_dir.join("report.md"), &text)?;
    // The page shows the figures report.md shows, from the same data.
    if opts.plots {
        let figures: Vec<&plot::Figure> = planned.iter().map(|p| &p.figure).collect();
        if let Err(msg) = html::write_report(run_dir, Some((&text, &figures))) {
            m.warnings.push(format!("report.html: {msg}"));
        }
    }
    Ok(m)
}

/// Writes `run_dir/report.html` for a run that is not an engine run: the
/// time-series view of every recorded variable (an engine run gets its page
/// from [`engine_report`]). Returns the path written.
pub fn html_report(run_dir: &Path) -> Result<PathBuf, String> {
    html::write_report(run_dir, None)
}

/// Inserts `metrics` into `run_dir/summary.json` under `"engine"` (creates the
/// file with just that key when it does not exist or is not a JSON object).
pub fn merge_into_summary(run_dir: &Path, metrics: &EngineMetrics) -> Result<(), ReportError> {
    let path = run_dir.join("summary.json");
    let mut v: serde_json::Value = std::fs::read_to_string(&path)
        .ok()
        .and_then(|s| serde_json::from_str(&s).ok())
        .unwrap_or(serde_json::json!({}));
    if !v.is_object() {
        v = serde_json::json!({});
    }
    let m = serde_json::to_value(metrics).map_err(|x| ReportError::Csv {
        path: path.clone(),
        message: x.to_string(),
    })?;
    v["engine"] = m;
    let text = serde_json::to_string_pretty(&v).map_err(|x| ReportError::Csv {
        path: path.clone(),
        message: x.to_string(),
    })?;
    write(&path, &text)
}
