//! Plots of any run, engine or not: every recorded variable against time,
//! one panel each (at most [`MAX_PANELS`], in `results.csv` order), written
//! to `plots/timeseries.png` and `.svg`. Each axis is in its variable's unit
//! (`summary.json` `results.units`) with an engineering prefix chosen so
//! that its values lie in [1, 1000) (`p_gas [MPa]`, `h_min [um]`).
//!
//! Architecture invariant: reads `results.csv` and `summary.json` only; a
//! run with no finite samples gives an error string, never a panic.

use crate::table::Table;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Most panels in one overview figure.
pub const MAX_PANELS: usize = 12;

/// Write `run_dir/plots/timeseries.{png,svg}`; returns the files written.
pub fn time_series_overview(run_dir: &Path) -> Result<Vec<PathBuf>, String> {
    let t = Table::read(&run_dir.join("results.csv")).map_err(|e| e.to_string())?;
    let time = t.columns.first().ok_or("no time column")?;
    let units = column_units(run_dir);
    let panels: Vec<(String, Vec<(f64, f64)>)> = t
        .names
        .iter()
        .zip(&t.columns)
        .skip(1)
        .enumerate()
        .map(|(k, (n, c))| (n, c, units.get(k).map(String::as_str).unwrap_or("")))
        .map(|(n, c, unit)| {
            let pts: Vec<(f64, f64)> = time.iter().zip(c).filter(|(a, b)| a.is_finite() && b.is_finite()).map(|(a, b)| (*a, *b)).collect();
            let (factor, label) = engineering(pts.iter().map(|p| p.1.abs()).fold(0.0, f64::max), unit);
            (format!("{n} [{label}]"), pts.into_iter().map(|(a, b)| (a, b / factor)).collect::<Vec<_>>())
        })
        .filter(|(_, pts)| pts.len() >= 2)
        .take(MAX_PANELS)
        .collect();
    if panels.is_empty() {
        return Err("no variable with two finite samples to plot".into());
    }
    crate::plot::register_fonts();
    let dir = run_dir.join("plots");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let size = (1000, 60 + 180 * panels.len() as u32);
    let png = dir.join("timeseries.png");
    let svg = dir.join("timeseries.svg");
    draw(&BitMapBackend::new(&png, size).into_drawing_area(), &panels)?;
    draw(&SVGBackend::new(&svg, size).into_drawing_area(), &panels)?;
    Ok(vec![png, svg])
}

/// The units of the recorded columns from `summary.json` (empty when absent).
pub(crate) fn column_units(run_dir: &Path) -> Vec<String> {
    let Ok(text) = std::fs::read_to_string(run_dir.join("summary.json")) else { return Vec::new() };
    let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) else { return Vec::new() };
    v["results"]["units"].as_array().map(|a| a.iter().map(|u| u.as_str().unwrap_or("").to_string()).collect()).unwrap_or_default()
}

/// Engineering notation for values up to `max_abs` in `unit`: the divisor
/// 10^(3k) that brings them into [1, 1000), and the axis label, the unit with
/// its SI prefix (`MPa`, `um`) or, for units that take none (K, rad, deg) and
/// for dimensionless values, `x1e-6 K` style.
pub fn engineering(max_abs: f64, unit: &str) -> (f64, String) {
    let k = if max_abs > 0.0 && max_abs.is_finite() { (max_abs.log10() / 3.0).floor().clamp(-5.0, 4.0) as i32 } else { 0 };
    let factor = 10f64.powi(3 * k);
    if k == 0 {
        return (1.0, if unit.is_empty() { "-".into() } else { unit.into() });
    }
    const PREFIXES: [(i32, &str); 10] = [(-5, "f"), (-4, "p"), (-3, "n"), (-2, "u"), (-1, "m"), (0, ""), (1, "k"), (2, "M"), (3, "G"), (4, "T")];
    let prefix = PREFIXES.iter().find(|(e, _)| *e == k).map(|p| p.1).unwrap_or("");
    let takes_prefix = !unit.is_empty() && !matches!(unit, "K" | "degC" | "rad" | "deg" | "1" | "-" | "%") && !unit.starts_with('1');
    let label = if takes_prefix { format!("{prefix}{unit}") } else { format!("x1e{} {}", 3 * k, if unit.is_empty() { "-" } else { unit }) };
    (factor, label)
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, panels: &[(String, Vec<(f64, f64)>)]) -> Result<(), String> {
    let e = |x: String| x;
    root.fill(&WHITE).map_err(|x| e(format!("{x:?}")))?;
    let (t0, t1) = panels.iter().flat_map(|(_, p)| p.iter().map(|q| q.0)).fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
    let t1 = if t1 > t0 { t1 } else { t0 + 1.0 };
    for (area, (name, pts)) in root.split_evenly((panels.len(), 1)).iter().zip(panels) {
        let (lo, hi) = pts.iter().fold((f64::MAX, f64::MIN), |(a, b), q| (a.min(q.1), b.max(q.1)));
        let pad = if hi > lo { 0.05 * (hi - lo) } else { lo.abs().max(1.0) * 0.05 };
        let mut chart = ChartBuilder::on(area)
            .margin(8)
            .x_label_area_size(28)
            .y_label_area_size(80)
            .caption(name, ("sans-serif", 15))
            .build_cartesian_2d(t0..t1, (lo - pad)..(hi + pad))
            .map_err(|x| format!("{x:?}"))?;
        chart.configure_mesh().x_desc("time [s]").label_style(("sans-serif", 12)).draw().map_err(|x| format!("{x:?}"))?;
        chart.draw_series(LineSeries::new(pts.iter().cloned(), crate::plot::color(0).stroke_width(2))).map_err(|x| format!("{x:?}"))?;
    }
    root.present().map_err(|x| format!("{x:?}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn any_run_gets_a_time_series_figure() {
        let dir = tempfile::tempdir().unwrap();
        let mut csv = String::from("time,a.x,a.v,b.nan\n");
        for k in 0..50 {
            let t = k as f64 * 0.01;
            csv.push_str(&format!("{t},{},{},NaN\n", (6.0 * t).sin(), 6.0 * (6.0 * t).cos()));
        }
        std::fs::write(dir.path().join("results.csv"), csv).unwrap();
        let files = time_series_overview(dir.path()).unwrap();
        assert_eq!(files.len(), 2);
        assert!(files.iter().all(|f| std::fs::metadata(f).unwrap().len() > 1000));
    }

    /// The prefix brings the largest value into [1, 1000): 3.47e6 Pa is
    /// 3.47 MPa, a 15e-6 m film 15 um, 400 K stays K; a unit without prefixes
    /// gets a power of ten.
    #[test]
    fn engineering_prefixes_bring_values_into_one_to_a_thousand() {
        assert_eq!(engineering(3.47e6, "Pa"), (1e6, "MPa".to_string()));
        let (f, l) = engineering(15e-6, "m");
        assert!((f - 1e-6).abs() < 1e-21 && l == "um" && (15e-6 / f - 15.0).abs() < 1e-9);
        assert_eq!(engineering(400.0, "K"), (1.0, "K".to_string()));
        assert_eq!(engineering(2500.0, "rad"), (1e3, "x1e3 rad".to_string()));
        assert_eq!(engineering(0.5, ""), (1e-3, "x1e-3 -".to_string()));
        assert_eq!(engineering(0.0, "N"), (1.0, "N".to_string()));
    }

    #[test]
    fn a_run_without_samples_is_an_error_not_a_panic() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("results.csv"), "time,a.x\n0,NaN\n").unwrap();
        assert!(time_series_overview(dir.path()).is_err());
    }
}
