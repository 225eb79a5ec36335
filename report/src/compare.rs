//! Several runs side by side: the bearing swap (short against finite-width
//! bearing) and design sweeps (crank offset, ring height).
//!
//! Writes `out_dir/comparison.md` (table of the key metrics, one column per
//! run, plus the overlay plots), `out_dir/comparison.csv` (the same table:
//! `metric,unit,LABEL1,LABEL2,...`, empty where a run lacks the metric) and
//! `out_dir/plots/compare_*.png|svg` overlays of the last analysed cycle of each
//! run: bearing loads, eccentricity, skirt forces and friction, ring film and
//! temperature. A run that cannot be read is listed with its error and left out.
//!
//! Architecture invariant: writes only inside `out_dir`; never fails because one
//! run is bad (only when none can be read or `out_dir` cannot be written).

use crate::figures::last_cycle;
use crate::markdown::num;
use crate::metrics::{self, EngineMetrics};
use crate::plot::{self, Figure, Kind, Panel};
use crate::run::Run;
use crate::{write, ReportError, ReportOptions};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Per-cycle segments of one line of an overlay.
type Segments = Vec<Vec<(f64, f64)>>;
/// A panel of an overlay: y label and how to get its line from a run.
type OverlayPanel<'a> = (String, Box<dyn Fn(&Run) -> Option<Segments> + 'a>);

/// One run of a comparison.
#[derive(Debug, Clone, Serialize)]
pub struct ComparedRun {
    pub label: String,
    pub dir: PathBuf,
    pub metrics: Option<EngineMetrics>,
    /// Why the run could not be read.
    pub error: Option<String>,
}

/// What [`compare_runs`] returns.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    pub runs: Vec<ComparedRun>,
    /// Files written (comparison.md, comparison.csv, plots).
    pub files: Vec<PathBuf>,
    pub warnings: Vec<String>,
    /// The best point of a design study ([`compare_study`]), if one was picked.
    pub best: Option<crate::study::BestPoint>,
}

/// The key metrics of a run as (name, unit, value) rows, in a fixed order.
pub fn key_metrics(m: &EngineMetrics) -> Vec<(String, String, Option<f64>)> {
    let mut r: Vec<(String, String, Option<f64>)> = Vec::new();
    let mut add = |n: String, u: &str, v: Option<f64>| {
        r.push((n, u.to_string(), v.filter(|x| x.is_finite())))
    };
    add("mean crank speed".into(), "rpm", m.mean_speed_rpm);
    add("crank speed fluctuation".into(), "-", m.speed_fluctuation);
    add("mean indicated torque".into(), "N m", m.indicated_torque_nm);
    add("mean brake torque".into(), "N m", m.brake_torque_nm);
    add(
        "peak gas pressure".into(),
        "Pa",
        m.peak_gas_pressure_pa.map(|a| a.value),
    );
    for b in &m.bearings {
        add(
            format!("{} peak load", b.instance),
            "N",
            b.peak_load_n.map(|a| a.value),
        );
        add(
            format!("{} peak load angle", b.instance),
            "deg",
            b.peak_load_n.map(|a| a.angle_deg),
        );
        add(format!("{} mean load", b.instance), "N", b.mean_load_n);
        add(
            format!("{} eccentricity ratio min", b.instance),
            "-",
            b.eccentricity_ratio.map(|x| x.min),
        );
        add(
            format!("{} eccentricity ratio max", b.instance),
            "-",
            b.eccentricity_ratio.map(|x| x.max),
        );
        add(
            format!("{} friction coefficient max", b.instance),
            "-",
            b.friction_coefficient.map(|x| x.max),
        );
    }
    for f in &m.min_films {
        add(
            format!("{} minimum film", f.conjunction),
            "m",
            Some(f.h_min_m),
        );
        add(
            format!("{} minimum film angle", f.conjunction),
            "deg",
            Some(f.angle_deg),
        );
    }
    for f in &m.friction_coefficients {
        if !m.bearings.iter().any(|b| b.instance == f.conjunction) {
            add(
                format!("{} friction coefficient min", f.conjunction),
                "-",
                Some(f.min),
            );
            add(
                format!("{} friction coefficient max", f.conjunction),
                "-",
                Some(f.max),
            );
        }
    }
    if let Some(k) = &m.skirt {
        add(
            "skirt peak side force".into(),
            "N",
            k.peak_side_force_n.map(|a| a.value),
        );
        add(
            "skirt peak side force angle".into(),
            "deg",
            k.peak_side_force_n.map(|a| a.angle_deg),
        );
        add("skirt mean abs friction".into(), "N", k.mean_abs_friction_n);
    }
    if let Some(g) = &m.ring {
        add(
            "ring peak film pressure".into(),
            "Pa",
            g.peak_pressure_pa.map(|a| a.value),
        );
        add(
            "ring max contact temperature".into(),
            "K",
            g.max_contact_temperature_k.map(|a| a.value),
        );
        add(
            "ring max temperature rise".into(),
            "K",
            g.max_temperature_rise_k.map(|a| a.value),
        );
        add("ring mean abs friction".into(), "N", g.mean_abs_friction_n);
    }
    for p in &m.power_loss {
        add(
            format!("{} mean power loss", p.instance),
            "W",
            Some(p.mean_w),
        );
        add(format!("{} power loss share", p.instance), "-", p.share);
    }
    add(
        "total friction power loss".into(),
        "W",
        m.power_loss_total_w,
    );
    for o in &m.crank_speed_orders {
        add(
            format!("crank speed order {:.1}", o.order),
            "rad/s",
            Some(o.amplitude),
        );
    }
    r
}

pub(crate) fn csv_field(s: &str) -> String {
    if s.contains(',') || s.contains('"') {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Display scale and unit for the markdown table (SI in the CSV).
fn display(unit: &str) -> (f64, &'static str, usize) {
    match unit {
        "m" => (1e6, "um", 3),
        "Pa" => (1e-6, "MPa", 3),
        "N" => (1.0, "N", 1),
        "W" => (1.0, "W", 2),
        "K" => (1.0, "K", 2),
        "deg" => (1.0, "deg", 1),
        "rpm" => (1.0, "rpm", 1),
        "N m" => (1.0, "N m", 2),
        "rad/s" => (1.0, "rad/s", 4),
        _ => (1.0, "-", 4),
    }
}

/// Compares runs given as (label, run folder): see the module docs.
pub fn compare_runs(
    runs: &[(String, PathBuf)],
    out_dir: &Path,
    opts: &ReportOptions,
) -> Result<Comparison, ReportError> {
    compare_study(runs, out_dir, opts, None)
}

/// [`compare_runs`], and for a design study (the parameters' values of each
/// run, in the order of `runs`) the design section of `comparison.md`:
/// scatter plots, rank correlations (`correlations.csv`) and the best point
/// (see the `study` module).
pub fn compare_study(
    runs: &[(String, PathBuf)],
    out_dir: &Path,
    opts: &ReportOptions,
    design: Option<&crate::study::StudyDesign>,
) -> Result<Comparison, ReportError> {
    std::fs::create_dir_all(out_dir).map_err(|source| ReportError::Io {
        path: out_dir.to_path_buf(),
        source,
    })?;
    let mut loaded: Vec<(String, Run, EngineMetrics)> = Vec::new();
    let mut loaded_index: Vec<usize> = Vec::new();
    let mut compared = Vec::new();
    for (k, (label, dir)) in runs.iter().enumerate() {
        match Run::load(dir, opts) {
            Ok(run) => {
                loaded_index.push(k);
                let m = metrics::compute(&run, opts);
                compared.push(ComparedRun {
                    label: label.clone(),
                    dir: dir.clone(),
                    metrics: Some(m.clone()),
                    error: None,
                });
                loaded.push((label.clone(), run, m));
            }
            Err(e) => compared.push(ComparedRun {
                label: label.clone(),
                dir: dir.clone(),
                metrics: None,
                error: Some(e.to_string()),
            }),
        }
    }
    if loaded.is_empty() {
        let first = compared
            .iter()
            .find_map(|c| c.error.clone())
            .unwrap_or_else(|| "no runs given".into());
        return Err(ReportError::NoRuns {
            count: runs.len(),
            first,
        });
    }

    // Table: union of metric names in first-seen order.
    let per_run: Vec<Vec<(String, String, Option<f64>)>> =
        loaded.iter().map(|(_, _, m)| key_metrics(m)).collect();
    let mut rows: Vec<(String, String)> = Vec::new();
    for km in &per_run {
        for (n, u, _) in km {
            if !rows.iter().any(|(rn, _)| rn == n) {
                rows.push((n.clone(), u.clone()));
            }
        }
    }
    let value = |k: usize, name: &str| {
        per_run[k]
            .iter()
            .find(|(n, _, _)| n == name)
            .and_then(|(_, _, v)| *v)
    };
    let mut csv = String::from("metric,unit");
    for (l, _, _) in &loaded {
        csv.push(',');
        csv.push_str(&csv_field(l));
    }
    csv.push('\n');
    for (n, u) in &rows {
        csv.push_str(&format!("{},{}", csv_field(n), csv_field(u)));
        for k in 0..loaded.len() {
            csv.push(',');
            if let Some(v) = value(k, n) {
                csv.push_str(&format!("{v:e}"));
            }
        }
        csv.push('\n');
    }
    let mut files = Vec::new();
    let csv_path = out_dir.join("comparison.csv");
    write(&csv_path, &csv)?;
    files.push(csv_path);

    // Overlays (last analysed cycle of each run; one colour per run, in the order given).
    let mut warnings = Vec::new();
    let mut figs = Vec::new();
    let col = |run: &Run, name: &str, f: &dyn Fn(f64) -> f64| {
        run.get(name).map(|y| last_cycle(run.segments(y, f)))
    };
    let sum_cols = |run: &Run, a: &str, b: &str| -> Option<Segments> {
        let (x, y) = (run.get(a)?, run.get(b)?);
        let s: Vec<f64> = x.iter().zip(y).map(|(p, q)| p + q).collect();
        Some(last_cycle(run.segments(&s, |v| v)))
    };
    let overlay = |stem: &str, title: &str, panels: Vec<OverlayPanel<'_>>| {
        let mut ps = Vec::new();
        for (ylab, get) in &panels {
            let mut p = Panel::new(ylab);
            for (k, (label, run, _)) in loaded.iter().enumerate() {
                if let Some(seg) = get(run) {
                    p.add(label, seg);
                    if let Some(l) = p.lines.last_mut() {
                        l.color = k;
                    }
                }
            }
            ps.push(p);
        }
        Figure {
            stem: stem.into(),
            title: title.into(),
            kind: Kind::CrankAngle,
            panels: ps,
        }
    };
    let mut load_panels: Vec<OverlayPanel<'_>> = Vec::new();
    let mut ecc_panels: Vec<OverlayPanel<'_>> = Vec::new();
    for b in &opts.bearings {
        let i = b.instance.clone();
        let i2 = b.instance.clone();
        load_panels.push((
            format!("{i} |F| [kN]"),
            Box::new(move |run: &Run| {
                let (x, y) = (run.get(&format!("{i}.fx"))?, run.get(&format!("{i}.fy"))?);
                let l: Vec<f64> = x.iter().zip(y).map(|(a, b)| a.hypot(*b) * 1e-3).collect();
                Some(last_cycle(run.segments(&l, |v| v)))
            }),
        ));
        ecc_panels.push((
            format!("{i2} eccentricity ratio [-]"),
            Box::new(move |run: &Run| col(run, &format!("{i2}.eccentricity_ratio"), &|v| v)),
        ));
    }
    figs.push(overlay(
        "compare_bearing_loads",
        "Main bearing loads: comparison (last cycle)",
        load_panels,
    ));
    figs.push(overlay(
        "compare_eccentricity",
        "Main bearing eccentricity ratio: comparison (last cycle)",
        ecc_panels,
    ));
    let sk = opts.skirt.clone();
    let (s1, s2, s3) = (sk.clone(), sk.clone(), sk.clone());
    figs.push(overlay(
        "compare_skirt",
        "Piston skirt: comparison (last cycle)",
        vec![
            (
                "thrust side f_tt + f_bt [N]".into(),
                Box::new(move |r: &Run| sum_cols(r, &format!("{s1}.f_tt"), &format!("{s1}.f_bt"))),
            ),
            (
                "anti-thrust side f_ta + f_ba [N]".into(),
                Box::new(move |r: &Run| sum_cols(r, &format!("{s2}.f_ta"), &format!("{s2}.f_ba"))),
            ),
            (
                "skirt friction [N]".into(),
                Box::new(move |r: &Run| col(r, &format!("{s3}.friction"), &|v| v)),
            ),
        ],
    ));
    let rg = opts.ring.clone();
    let (r1, r2) = (rg.clone(), rg.clone());
    figs.push(overlay(
        "compare_ring",
        "Compression ring: comparison (last cycle)",
        vec![
            (
                "ring minimum film [um]".into(),
                Box::new(move |r: &Run| col(r, &format!("{r1}.h_min"), &|v| v * 1e6)),
            ),
            (
                "ring contact temperature [C]".into(),
                Box::new(move |r: &Run| col(r, &format!("{r2}.t_contact"), &|v| v - 273.15)),
            ),
        ],
    ));
    let mut drawn = Vec::new();
    for f in &figs {
        if !opts.plots {
            drawn.push(false);
            continue;
        }
        match plot::write_figure(&out_dir.join("plots"), f) {
            Ok(p) => {
                files.extend(p);
                drawn.push(true);
            }
            Err(e) => {
                warnings.push(format!("plot {}: {e}", f.stem));
                drawn.push(false);
            }
        }
    }

    // Markdown.
    let mut md = String::from("# E6 engine: comparison of runs\n\n");
    let _ = writeln!(
        md,
        "| run | folder | status | cycles analysed |\n|---|---|---|---|"
    );
    for c in &compared {
        let status = match (&c.metrics, &c.error) {
            (_, Some(e)) => format!("not read: {e}"),
            (Some(m), None) => {
                let st = loaded
                    .iter()
                    .find(|(l, _, _)| *l == c.label)
                    .and_then(|(_, r, _)| r.summary.as_ref())
                    .and_then(|s| s.get("status")?.as_str().map(str::to_string));
                let _ = m;
                st.unwrap_or_else(|| "no summary.json".into())
            }
            _ => "-".into(),
        };
        let cyc = c
            .metrics
            .as_ref()
            .map_or("-".into(), |m| m.cycles_analysed.to_string());
        let _ = writeln!(
            md,
            "| {} | `{}` | {} | {} |",
            c.label,
            c.dir.display(),
            status,
            cyc
        );
    }
    let _ = writeln!(md, "\n## Key metrics\n");
    let mut head = String::from("| metric | unit |");
    let mut sep = String::from("|---|---|");
    for (l, _, _) in &loaded {
        head.push_str(&format!(" {l} |"));
        sep.push_str("---|");
    }
    let _ = writeln!(md, "{head}\n{sep}");
    for (n, u) in &rows {
        let (scale, du, dec) = display(u);
        let mut line = format!("| {n} | {du} |");
        for k in 0..loaded.len() {
            line.push_str(&format!(" {} |", num(value(k, n), scale, dec)));
        }
        let _ = writeln!(md, "{line}");
    }
    let _ = writeln!(
        md,
        "\nThe same table in SI units: `comparison.csv`.\n\n## Overlays\n"
    );
    for (f, ok) in figs.iter().zip(&drawn) {
        if *ok {
            let _ = writeln!(
                md,
                "![{}](plots/{}.png)\n\n[SVG](plots/{}.svg)\n",
                f.title, f.stem, f.stem
            );
        } else {
            let _ = writeln!(
                md,
                "{}: not drawn (no data in any run, or plots off).\n",
                f.title
            );
        }
    }
    let mut best = None;
    if let Some(d) = design {
        let labels: Vec<String> = loaded.iter().map(|(l, _, _)| l.clone()).collect();
        let values: Vec<Vec<Option<f64>>> = loaded_index.iter().map(|&k| d.values.get(k).cloned().unwrap_or_default()).collect();
        let responses: Vec<crate::study::Response> = rows
            .iter()
            .map(|(n, u)| crate::study::Response { name: n.clone(), unit: u.clone(), values: (0..loaded.len()).map(|k| value(k, n)).collect() })
            .collect();
        let (section, b) = crate::study::design_section(&labels, &values, d, &responses, out_dir, opts.plots, &display, &mut files, &mut warnings)?;
        md.push_str(&section);
        best = b;
    }
    if !warnings.is_empty() {
        let _ = writeln!(md, "## Warnings\n");
        for w in &warnings {
            let _ = writeln!(md, "- {w}");
        }
    }
    let md_path = out_dir.join("comparison.md");
    write(&md_path, &md)?;
    files.push(md_path);
    Ok(Comparison {
        runs: compared,
        files,
        warnings,
        best,
    })
}
