//! What a design study is read with, beside the comparison table: a scatter
//! of each response against each parameter (`plots/scatter_<parameter>.png`),
//! Spearman rank correlations per response and parameter (in comparison.md
//! and `correlations.csv`), and the best point by a chosen response.
//!
//! Spearman's rho is the Pearson correlation of the ranks (ties get their
//! average rank): +1 when a response rises with a parameter in every pair of
//! points, whatever the shape of the rise; it needs at least three points.

use crate::plot::{self, Figure, Kind, Panel};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The design of a study, for [`crate::compare_study`].
#[derive(Debug, Clone, Default)]
pub struct StudyDesign {
    /// The varied parameters, `UNIT.VAR`.
    pub parameters: Vec<String>,
    /// Per run (in the order the runs are given), the value of each parameter
    /// (`None`: not a number).
    pub values: Vec<Vec<Option<f64>>>,
    /// `min:NAME`, `max:NAME` or `NAME` (smallest): the response that picks the
    /// best point (default: the smallest total friction power loss).
    pub best: Option<String>,
}

/// Whether the best point has the smallest or the largest response.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Goal {
    /// Smallest.
    Min,
    /// Largest.
    Max,
}

/// Parse `min:NAME`, `max:NAME` or `NAME` (smallest).
pub fn parse_best(s: &str) -> Result<(Goal, String), String> {
    let (goal, name) = match s.split_once(':') {
        Some(("min", n)) => (Goal::Min, n),
        Some(("max", n)) => (Goal::Max, n),
        _ => (Goal::Min, s),
    };
    let name = name.trim();
    if name.is_empty() {
        return Err(format!("`{s}`: no response named (expected [min:|max:]RESPONSE, a row of comparison.csv)"));
    }
    Ok((goal, name.to_string()))
}

fn ranks(v: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut k = 0;
    while k < idx.len() {
        let mut j = k;
        while j + 1 < idx.len() && v[idx[j + 1]] == v[idx[k]] {
            j += 1;
        }
        let avg = 0.5 * (k + j) as f64 + 1.0;
        for &i in &idx[k..=j] {
            r[i] = avg;
        }
        k = j + 1;
    }
    r
}

/// Spearman's rank correlation of the pairs where both values are finite;
/// `None` with fewer than three such pairs or a constant side.
pub fn spearman(x: &[Option<f64>], y: &[Option<f64>]) -> Option<f64> {
    let (a, b): (Vec<f64>, Vec<f64>) = x.iter().zip(y).filter_map(|(p, q)| Some((p.filter(|v| v.is_finite())?, q.filter(|v| v.is_finite())?))).unzip();
    if a.len() < 3 {
        return None;
    }
    let (ra, rb) = (ranks(&a), ranks(&b));
    let n = ra.len() as f64;
    let (ma, mb) = (ra.iter().sum::<f64>() / n, rb.iter().sum::<f64>() / n);
    let cov: f64 = ra.iter().zip(&rb).map(|(p, q)| (p - ma) * (q - mb)).sum();
    let (va, vb): (f64, f64) = (ra.iter().map(|p| (p - ma).powi(2)).sum(), rb.iter().map(|q| (q - mb).powi(2)).sum());
    (va > 0.0 && vb > 0.0).then(|| cov / (va * vb).sqrt())
}

/// One response over the runs: name, unit, value per run.
pub(crate) struct Response {
    pub name: String,
    pub unit: String,
    pub values: Vec<Option<f64>>,
}

/// The best point: label, response, goal, value, run index.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BestPoint {
    /// The run's label.
    pub label: String,
    /// The response it is best by.
    pub response: String,
    /// `min` or `max`.
    pub goal: String,
    /// Its value (SI).
    pub value: f64,
}

/// Pick the best run by `best` (or the default); Err: why not (for the warnings).
pub(crate) fn best_point(labels: &[String], responses: &[Response], best: Option<&str>) -> Result<Option<BestPoint>, String> {
    let (goal, name) = match best {
        Some(b) => parse_best(b)?,
        None => (Goal::Min, "total friction power loss".to_string()),
    };
    let Some(r) = responses.iter().find(|r| r.name.eq_ignore_ascii_case(&name)) else {
        if best.is_none() {
            return Ok(None);
        }
        let names: Vec<&str> = responses.iter().map(|r| r.name.as_str()).collect();
        return Err(format!("best point: no response `{name}` (responses: {})", names.join(", ")));
    };
    let pick = r.values.iter().enumerate().filter_map(|(k, v)| Some((k, v.filter(|x| x.is_finite())?)));
    let chosen = match goal {
        Goal::Min => pick.min_by(|a, b| a.1.total_cmp(&b.1)),
        Goal::Max => pick.max_by(|a, b| a.1.total_cmp(&b.1)),
    };
    Ok(chosen.map(|(k, value)| BestPoint { label: labels[k].clone(), response: r.name.clone(), goal: if goal == Goal::Min { "min" } else { "max" }.into(), value }))
}

/// The design section of comparison.md, with `correlations.csv` and the
/// scatter plots written into `out_dir` (their paths added to `files`).
pub(crate) fn design_section(
    labels: &[String],
    values: &[Vec<Option<f64>>],
    design: &StudyDesign,
    responses: &[Response],
    out_dir: &Path,
    plots: bool,
    display: &dyn Fn(&str) -> (f64, &'static str, usize),
    files: &mut Vec<PathBuf>,
    warnings: &mut Vec<String>,
) -> Result<(String, Option<BestPoint>), crate::ReportError> {
    let param = |j: usize| -> Vec<Option<f64>> { values.iter().map(|v| v.get(j).copied().flatten()).collect() };
    let mut md = String::from("\n## Design study\n\n");
    let _ = writeln!(md, "{} points with results over {}.\n", labels.len(), design.parameters.iter().map(|p| format!("`{p}`")).collect::<Vec<_>>().join(", "));
    let best = match best_point(labels, responses, design.best.as_deref()) {
        Ok(b) => b,
        Err(w) => {
            warnings.push(w);
            None
        }
    };
    if let Some(b) = &best {
        let (scale, du, dec) = display(responses.iter().find(|r| r.name == b.response).map_or("-", |r| r.unit.as_str()));
        let _ = writeln!(md, "Best point by the {} {}: **{}** ({} {du}).\n", if b.goal == "min" { "smallest" } else { "largest" }, b.response, b.label, crate::markdown::num(Some(b.value), scale, dec));
    }
    let _ = writeln!(md, "### Rank correlations (Spearman)\n\n+1: the response rises with the parameter over every pair of points; -1: it falls; `-` fewer than three points or a constant. The same in `correlations.csv`.\n");
    let mut head = String::from("| response | unit |");
    let mut sep = String::from("|---|---|");
    let mut csv = String::from("response,unit");
    for p in &design.parameters {
        head.push_str(&format!(" {p} |"));
        sep.push_str("---|");
        csv.push_str(&format!(",{p}"));
    }
    csv.push('\n');
    let _ = writeln!(md, "{head}\n{sep}");
    for r in responses {
        let (_, du, _) = display(&r.unit);
        let mut line = format!("| {} | {du} |", r.name);
        csv.push_str(&format!("{},{}", crate::compare::csv_field(&r.name), crate::compare::csv_field(&r.unit)));
        for j in 0..design.parameters.len() {
            let rho = spearman(&param(j), &r.values);
            line.push_str(&rho.map_or(" - |".into(), |x| format!(" {x:+.2} |")));
            csv.push(',');
            if let Some(x) = rho {
                csv.push_str(&format!("{x:e}"));
            }
        }
        csv.push('\n');
        let _ = writeln!(md, "{line}");
    }
    // A sampled design is not orthogonal: a response that depends on one
    // parameter alone correlates with another as much as the two parameters do.
    let mut pairs = Vec::new();
    for a in 0..design.parameters.len() {
        for b in a + 1..design.parameters.len() {
            let rho = spearman(&param(a), &param(b));
            pairs.push(format!("`{}` with `{}` {}", design.parameters[a], design.parameters[b], rho.map_or("-".into(), |x| format!("{x:+.2}"))));
        }
    }
    if !pairs.is_empty() {
        let _ = writeln!(md, "\nThe parameters' own rank correlation in this design: {}. A response driven by one parameter of a pair alone shows about that much correlation with the other.", pairs.join(", "));
    }
    let csv_path = out_dir.join("correlations.csv");
    crate::write(&csv_path, &csv)?;
    files.push(csv_path);
    let _ = writeln!(md, "\n### Scatter plots\n");
    for (j, p) in design.parameters.iter().enumerate() {
        let x = param(j);
        let mut panels = Vec::new();
        for r in responses {
            let (scale, du, _) = display(&r.unit);
            let pts: Vec<(f64, f64)> = x.iter().zip(&r.values).filter_map(|(a, b)| Some((a.filter(|v| v.is_finite())?, b.filter(|v| v.is_finite())? * scale))).collect();
            let varies = pts.iter().any(|q| q.1 != pts[0].1);
            if pts.len() >= 2 && varies {
                let mut panel = Panel::new(&format!("{} [{du}]", r.name));
                panel.add(&r.name, vec![pts]);
                panels.push(panel);
            }
        }
        let stem = format!("scatter_{}", p.replace(['/', ' '], "_"));
        let fig = Figure { stem: stem.clone(), title: format!("Responses against {p}"), kind: Kind::Scatter { x_label: p.clone() }, panels };
        let drawn = plots && !fig.panels.is_empty() && match plot::write_figure(&out_dir.join("plots"), &fig) {
            Ok(f) => {
                files.extend(f);
                true
            }
            Err(e) => {
                warnings.push(format!("plot {stem}: {e}"));
                false
            }
        };
        if drawn {
            let _ = writeln!(md, "![{}](plots/{stem}.png)\n\n[SVG](plots/{stem}.svg)\n", fig.title);
        } else {
            let _ = writeln!(md, "{}: not drawn (no response varies, or plots off).\n", fig.title);
        }
    }
    Ok((md, best))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spearman_is_one_for_any_rising_relation_and_averages_ties() {
        let x: Vec<Option<f64>> = [1.0, 2.0, 3.0, 4.0, 5.0].map(Some).to_vec();
        let y: Vec<Option<f64>> = [1.0, 8.0, 27.0, 64.0, 125.0].map(Some).to_vec();
        assert!((spearman(&x, &y).unwrap() - 1.0).abs() < 1e-15);
        let down: Vec<Option<f64>> = y.iter().map(|v| v.map(|v| -v)).collect();
        assert!((spearman(&x, &down).unwrap() + 1.0).abs() < 1e-15);
        // Ties: ranks 1, 2.5, 2.5, 4; by hand rho = 0.9486832980505138.
        let t: Vec<Option<f64>> = [1.0, 2.0, 2.0, 3.0].map(Some).to_vec();
        let r = spearman(&x[..4], &t).unwrap();
        assert!((r - 0.9486832980505138).abs() < 1e-12, "{r}");
        assert_eq!(ranks(&[3.0, 1.0, 3.0]), vec![2.5, 1.0, 2.5]);
        assert_eq!(spearman(&x[..2], &y[..2]), None);
        assert_eq!(spearman(&x, &[Some(1.0); 5]), None);
        assert_eq!(spearman(&[Some(1.0), None, Some(2.0), Some(3.0)], &[Some(1.0), Some(9.0), Some(2.0), Some(3.0)]).map(|r| r.round()), Some(1.0));
    }

    #[test]
    fn the_best_point_by_a_chosen_response() {
        let labels: Vec<String> = ["a", "b", "c"].map(String::from).to_vec();
        let resp = vec![Response { name: "total friction power loss".into(), unit: "W".into(), values: vec![Some(3.0), Some(1.0), None] }];
        assert_eq!(best_point(&labels, &resp, None).unwrap().unwrap().label, "b");
        assert_eq!(best_point(&labels, &resp, Some("max:Total friction power loss")).unwrap().unwrap().label, "a");
        assert!(best_point(&labels, &resp, Some("max:nope")).unwrap_err().contains("no response `nope`"));
        assert!(parse_best("min:").is_err());
    }
}
