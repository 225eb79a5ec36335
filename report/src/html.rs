//! `report.html`: one self-contained page per run folder, beside `report.md`.
//!
//! What it is for: reading a run in a browser, offline (from a cluster's file
//! share, no network): the report's text and tables (report.md converted, for an
//! engine run), the same figures the PNGs show as interactive plots (drag to zoom,
//! wheel to zoom, Shift+drag to pan, double-click to reset, the values of every
//! line under the cursor in the legend; crank-angle plots with the four strokes
//! named, compression and exhaust shaded, the dead centres dashed), and a
//! time-series view of any column of `results.csv` chosen in a selector. Every
//! run gets the time-series view; an engine run also gets the report.
//!
//! Plotting library: uPlot 1.6.32 (MIT, <https://github.com/leeoniya/uPlot>),
//! vendored unchanged as `report/vendor/uplot/` (from `npm pack uplot`) and
//! inlined into the page with `include_str!`. Chosen because it is one 51 kB
//! file with no dependencies, draws on a canvas (tens of thousands of points
//! stay fast), has zoom, cursor sync between panels and a live legend built in,
//! and is actively kept; Plotly or ECharts would add 1-3.5 MB to every page.
//!
//! Data: the figures are the [`Figure`]s `figures::plan` built for the PNGs
//! (nothing is recomputed); each trace is thinned to at most [`MAX_POINTS`]
//! points by keeping, per bucket of consecutive samples, the smallest and the
//! largest value in their order (peaks survive), and numbers are written with
//! the 7 to 8 significant digits of an `f32`. The browser aligns the traces of a
//! panel on the union of their x values (linear interpolation inside each
//! trace's own range), so the legend reads every line at the cursor.
//!
//! Test hook: once every plot is drawn the page sets the attribute
//! `data-plots-drawn` (the number of plots) on `<html>`; an uncaught script error
//! sets `data-report-error`.
//!
//! Architecture invariant: reads only what the caller hands over and the run
//! folder's `results.csv` and `summary.json`; writes only `report.html`; never
//! refers to anything outside the page (no network, no other file); never
//! panics on data (a run without usable samples is an error string).

use crate::plot::{color, Figure, Kind, Panel};
use crate::table::Table;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Most points per trace written into the page.
pub const MAX_POINTS: usize = 2000;
/// Most points per orbit trace: uPlot thins a path of more than 4 points per
/// pixel as if x were monotonic, which an orbit is not.
const MAX_ORBIT_POINTS: usize = 1200;

const UPLOT_JS: &str = include_str!("../vendor/uplot/uPlot.iife.min.js");
const UPLOT_CSS: &str = include_str!("../vendor/uplot/uPlot.min.css");
const UPLOT_LICENSE: &str = include_str!("../vendor/uplot/LICENSE");

/// Writes `run_dir/report.html`: `engine` is report.md's text and the figures it
/// shows (by stem, in its image lines), `None` for a run that is not an engine
/// run (title and time-series view only). Returns the path written.
pub fn write_report(run_dir: &Path, engine: Option<(&str, &[&Figure])>) -> Result<PathBuf, String> {
    let table = Table::read(&run_dir.join("results.csv")).map_err(|e| e.to_string())?;
    let units = crate::overview::column_units(run_dir);
    let ts = time_series_json(&table, &units)?;
    let title = run_dir
        .file_name()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| run_dir.display().to_string());
    let mut figures_json = String::from("{");
    let body = match engine {
        Some((md, figures)) => {
            for (k, f) in figures.iter().enumerate() {
                if k > 0 {
                    figures_json.push(',');
                }
                let _ = write!(figures_json, "{}:{}", js_str(&f.stem), figure_json(f));
            }
            markdown_to_html(md, |stem| figures.iter().any(|f| f.stem == stem))
        }
        None => format!("<h1>Run {}</h1>\n<p>Not an engine run (the scenario has no <code>[engine] crank</code>): the recorded variables only.</p>\n", esc(&title)),
    };
    figures_json.push('}');
    let data = format!("{{\"figures\":{figures_json},\"timeseries\":{ts}}}");
    let page = page(&title, &body, &data);
    let path = run_dir.join("report.html");
    std::fs::write(&path, page).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(path)
}

fn page(title: &str, body: &str, data: &str) -> String {
    let mut s = String::with_capacity(UPLOT_JS.len() + data.len() + body.len() + 16384);
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n<style>\n{UPLOT_CSS}\n{CSS}\n</style>\n</head>\n<body>\n<nav><a href=\"#top\">top</a> <a href=\"#timeseries\">time series</a></nav>\n<main id=\"top\">\n{body}\n{TS_SECTION}\n</main>\n<footer>Plots: uPlot 1.6.32, MIT licence (below). Self-contained page: no network, no other file.<details><summary>uPlot licence</summary><pre>{}</pre></details></footer>\n<script id=\"report-data\" type=\"application/json\">{}</script>\n<script>\n{}\n</script>\n<script>\n{JS}\n</script>\n</body>\n</html>\n",
        esc(title),
        esc(UPLOT_LICENSE),
        data.replace("</", "<\\/"),
        UPLOT_JS.replace("</script", "<\\/script"),
    );
    s
}

const TS_SECTION: &str = "<section id=\"timeseries\"><h2>Time series</h2>\n<p id=\"ts-note\"></p>\n<p>Variables (Ctrl/Shift+click for several): <br><select id=\"ts-select\" multiple size=\"10\"></select></p>\n<div id=\"ts-plots\"></div></section>";

const CSS: &str = r#"body{font-family:sans-serif;margin:0 auto;max-width:1250px;padding:0 16px;color:#222}
nav{position:sticky;top:0;background:#fff;padding:4px 0;border-bottom:1px solid #ddd;z-index:10}
nav a,footer a{color:#333;margin-right:12px}
table{border-collapse:collapse;margin:8px 0}td,th{border:1px solid #ccc;padding:3px 8px;text-align:left}th{background:#f4f4f4}
code{background:#f4f4f4;padding:0 3px}
.figure{margin:8px 0 24px 0}.figure h4{margin:4px 0}.panels-row{display:flex;flex-wrap:wrap;gap:12px}
.hint{color:#666;font-size:13px}.readout{font-family:monospace;font-size:13px;color:#333;min-height:1.2em}
.bars td.bar div{height:14px}
select{min-width:320px}footer{margin:32px 0;color:#666;font-size:13px}"#;

const JS: &str = include_str!("html.js");

/// A JSON string literal.
fn js_str(s: &str) -> String {
    serde_json::Value::String(s.to_string()).to_string()
}

/// A number as the shortest text that reads back as the same `f32`; `null` when not finite.
fn num(v: f64, out: &mut String) {
    if !v.is_finite() {
        out.push_str("null");
        return;
    }
    let f = v as f32;
    let a = f.abs();
    if a == 0.0 || (1e-3..1e7).contains(&a) {
        let _ = write!(out, "{f}");
    } else {
        let _ = write!(out, "{f:e}");
    }
}

fn nums(vs: impl IntoIterator<Item = f64>, out: &mut String) {
    out.push('[');
    for (k, v) in vs.into_iter().enumerate() {
        if k > 0 {
            out.push(',');
        }
        num(v, out);
    }
    out.push(']');
}

/// Indices kept when thinning `n` samples to at most `max` (about): all of them
/// when they fit, else per bucket the first index of its smallest and of its
/// largest value (by `value(i)`, non-finite values skipped), in order.
fn thin(n: usize, max: usize, value: impl Fn(usize) -> f64) -> Vec<usize> {
    if n <= max {
        return (0..n).collect();
    }
    let buckets = (max / 2).max(1);
    let mut out = Vec::with_capacity(2 * buckets);
    for b in 0..buckets {
        let (i0, i1) = (b * n / buckets, ((b + 1) * n / buckets).min(n));
        let (mut lo, mut hi) = (None::<usize>, None::<usize>);
        for i in i0..i1 {
            let v = value(i);
            if !v.is_finite() {
                continue;
            }
            if lo.is_none_or(|j| v < value(j)) {
                lo = Some(i);
            }
            if hi.is_none_or(|j| v > value(j)) {
                hi = Some(i);
            }
        }
        match (lo, hi) {
            (Some(a), Some(b)) if a == b => out.push(a),
            (Some(a), Some(b)) => {
                out.push(a.min(b));
                out.push(a.max(b));
            }
            // A bucket of gaps keeps one gap so the line breaks there.
            _ => out.push(i0),
        }
    }
    out
}

fn hex(i: usize) -> String {
    let c = color(i);
    format!("\"#{:02x}{:02x}{:02x}\"", c.0, c.1, c.2)
}

fn figure_json(f: &Figure) -> String {
    let mut s = String::new();
    let (kind, extra) = match &f.kind {
        Kind::CrankAngle => ("crank", String::new()),
        Kind::Orbit { clearance_um } => ("orbit", format!(",\"clearance\":{}", clearance_um)),
        Kind::Orders { max_order, x_label } => ("orders", format!(",\"max_order\":{max_order},\"x_label\":{}", js_str(x_label))),
        Kind::Bars => ("bars", String::new()),
        Kind::Scatter { x_label } => ("scatter", format!(",\"x_label\":{}", js_str(x_label))),
    };
    let max = if matches!(f.kind, Kind::Orbit { .. }) { MAX_ORBIT_POINTS } else { MAX_POINTS };
    let _ = write!(s, "{{\"title\":{},\"kind\":\"{kind}\"{extra},\"panels\":[", js_str(&f.title));
    let panels: Vec<&Panel> = f.panels.iter().filter(|p| !p.is_empty()).collect();
    for (k, p) in panels.iter().enumerate() {
        if k > 0 {
            s.push(',');
        }
        let _ = write!(s, "{{\"y_label\":{},\"lines\":[", js_str(&p.y_label));
        for (j, l) in p.lines.iter().enumerate() {
            if j > 0 {
                s.push(',');
            }
            let _ = write!(s, "{{\"label\":{},\"color\":{},\"segments\":[", js_str(&l.label), hex(l.color));
            for (m, seg) in l.segments.iter().enumerate() {
                if m > 0 {
                    s.push(',');
                }
                let keep = thin(seg.len(), max, |i| seg[i].1);
                s.push('[');
                nums(keep.iter().map(|&i| seg[i].0), &mut s);
                s.push(',');
                nums(keep.iter().map(|&i| seg[i].1), &mut s);
                s.push(']');
            }
            s.push_str("]}");
        }
        s.push_str("]}");
    }
    s.push_str("]}");
    s
}

/// The time-series view's data: time (thinned to the bucket bounds) and every
/// recorded column scaled to its engineering unit (as plots/timeseries.png).
fn time_series_json(t: &Table, units: &[String]) -> Result<String, String> {
    let time = t.columns.first().ok_or("results.csv has no time column")?;
    let n = time.len();
    if n < 2 {
        return Err("results.csv has fewer than two rows".into());
    }
    // Shared buckets: each bucket gives its first and last time, and each column its
    // smallest and largest value in their order (or the value twice).
    let buckets = (MAX_POINTS / 2).max(1);
    let thinned = n > MAX_POINTS;
    let bounds: Vec<(usize, usize)> = if thinned {
        (0..buckets).map(|b| (b * n / buckets, ((b + 1) * n / buckets).min(n))).collect()
    } else {
        Vec::new()
    };
    let mut s = String::new();
    let _ = write!(s, "{{\"rows\":{n},\"thinned\":{thinned},\"time\":");
    if thinned {
        nums(bounds.iter().flat_map(|&(a, b)| [time[a], time[b - 1]]), &mut s);
    } else {
        nums(time.iter().copied(), &mut s);
    }
    s.push_str(",\"columns\":[");
    for (k, (name, col)) in t.names.iter().zip(&t.columns).skip(1).enumerate() {
        if k > 0 {
            s.push(',');
        }
        let unit = units.get(k).map(String::as_str).unwrap_or("");
        let max_abs = col.iter().filter(|v| v.is_finite()).fold(0.0f64, |m, v| m.max(v.abs()));
        let (factor, label) = crate::overview::engineering(max_abs, unit);
        let _ = write!(s, "{{\"name\":{},\"label\":{},\"values\":", js_str(name), js_str(&format!("{name} [{label}]")));
        if thinned {
            let mut v = Vec::with_capacity(2 * buckets);
            for &(a, b) in &bounds {
                let keep = thin(b - a, 2, |i| col[a + i]);
                let first = keep.first().map(|&i| col[a + i]).unwrap_or(f64::NAN);
                let last = keep.last().map(|&i| col[a + i]).unwrap_or(f64::NAN);
                v.push(first / factor);
                v.push(last / factor);
            }
            nums(v, &mut s);
        } else {
            nums(col.iter().map(|v| v / factor), &mut s);
        }
        s.push('}');
    }
    s.push_str("]}");
    Ok(s)
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Inline Markdown of report.md: `code`, **bold**, [text](url); the rest escaped.
fn inline(s: &str) -> String {
    let mut out = String::new();
    let mut rest = s;
    let mut bold = false;
    while let Some(c) = rest.chars().next() {
        if c == '`' {
            if let Some(end) = rest[1..].find('`') {
                let _ = write!(out, "<code>{}</code>", esc(&rest[1..1 + end]));
                rest = &rest[2 + end..];
                continue;
            }
        }
        if rest.starts_with("**") {
            out.push_str(if bold { "</strong>" } else { "<strong>" });
            bold = !bold;
            rest = &rest[2..];
            continue;
        }
        if c == '[' {
            if let Some(close) = rest.find("](") {
                if let Some(end) = rest[close..].find(')') {
                    let text = &rest[1..close];
                    let url = &rest[close + 2..close + end];
                    let _ = write!(out, "<a href=\"{}\">{}</a>", esc(url), esc(text));
                    rest = &rest[close + end + 1..];
                    continue;
                }
            }
        }
        out.push_str(&esc(&c.to_string()));
        rest = &rest[c.len_utf8()..];
    }
    if bold {
        out.push_str("</strong>");
    }
    out
}

/// report.md as HTML: headings, pipe tables, lists, paragraphs; an image line
/// `![title](plots/STEM.png)` of a figure `has_figure(STEM)` becomes that
/// figure's interactive plot (with links to its PNG and SVG).
fn markdown_to_html(md: &str, has_figure: impl Fn(&str) -> bool) -> String {
    let mut out = String::new();
    let mut list = false;
    let mut table = 0usize; // rows written in the open table
    let close = |out: &mut String, list: &mut bool, table: &mut usize| {
        if *list {
            out.push_str("</ul>\n");
            *list = false;
        }
        if *table > 0 {
            out.push_str("</table>\n");
            *table = 0;
        }
    };
    for line in md.lines() {
        let l = line.trim_end();
        if l.starts_with('|') {
            if list {
                out.push_str("</ul>\n");
                list = false;
            }
            let cells: Vec<&str> = l.trim_matches('|').split('|').map(str::trim).collect();
            if cells.iter().all(|c| !c.is_empty() && c.chars().all(|ch| ch == '-' || ch == ':')) {
                continue;
            }
            let tag = if table == 0 { "th" } else { "td" };
            if table == 0 {
                out.push_str("<table>\n");
            }
            out.push_str("<tr>");
            for c in cells {
                let _ = write!(out, "<{tag}>{}</{tag}>", inline(c));
            }
            out.push_str("</tr>\n");
            table += 1;
            continue;
        }
        if let Some(item) = l.strip_prefix("- ") {
            if table > 0 {
                out.push_str("</table>\n");
                table = 0;
            }
            if !list {
                out.push_str("<ul>\n");
                list = true;
            }
            let _ = writeln!(out, "<li>{}</li>", inline(item));
            continue;
        }
        close(&mut out, &mut list, &mut table);
        if l.is_empty() {
            continue;
        }
        let heading = [("### ", "h3"), ("## ", "h2"), ("# ", "h1")].iter().find_map(|(p, h)| l.strip_prefix(p).map(|t| (t, *h)));
        if let Some((text, h)) = heading {
            let _ = writeln!(out, "<{h}>{}</{h}>", inline(text));
            continue;
        }
        if let Some(stem) = image_stem(l).filter(|s| has_figure(s)) {
            let _ = writeln!(
                out,
                "<div class=\"figure\" id=\"fig-{0}\" data-figure=\"{0}\"></div>\n<p class=\"hint\">Drag to zoom, wheel to zoom, Shift+drag to pan, double-click to reset. Static: <a href=\"plots/{0}.png\">PNG</a>, <a href=\"plots/{0}.svg\">SVG</a></p>",
                esc(stem)
            );
            continue;
        }
        if l.starts_with("[SVG](plots/") {
            continue; // the figure's hint line links it
        }
        let _ = writeln!(out, "<p>{}</p>", inline(l));
    }
    close(&mut out, &mut list, &mut table);
    out
}

/// `STEM` of a line `![...](plots/STEM.png)`.
fn image_stem(l: &str) -> Option<&str> {
    let rest = l.strip_prefix("![")?;
    let at = rest.find("](plots/")?;
    rest[at + 8..].strip_suffix(".png)")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Thinning keeps each bucket's extremes: a single spike among 100000
    /// samples survives, and the count stays within MAX_POINTS.
    #[test]
    fn thinning_keeps_peaks_and_bounds_the_count() {
        let n = 100_000;
        let v = |i: usize| if i == 54_321 { 7.0 } else { (i as f64 * 1e-3).sin() };
        let keep = thin(n, MAX_POINTS, v);
        assert!(keep.len() <= MAX_POINTS);
        assert!(keep.contains(&54_321));
        assert!(keep.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(thin(10, MAX_POINTS, v), (0..10).collect::<Vec<_>>());
    }

    #[test]
    fn markdown_tables_lists_and_figures() {
        let md = "# T\n\n- a **b** `c`\n\n| q | v |\n|---|---|\n| x<y | 1 |\n\n![Gas](plots/gas.png)\n\n[SVG](plots/gas.svg)\n\n![Other](plots/none.png)\n";
        let h = markdown_to_html(md, |s| s == "gas");
        assert!(h.contains("<h1>T</h1>"));
        assert!(h.contains("<li>a <strong>b</strong> <code>c</code></li>"));
        assert!(h.contains("<tr><th>q</th><th>v</th></tr>\n<tr><td>x&lt;y</td><td>1</td></tr>\n</table>"));
        assert!(h.contains("data-figure=\"gas\""));
        assert!(!h.contains("data-figure=\"none\""));
    }

    #[test]
    fn numbers_are_compact_and_non_finite_is_null() {
        let mut s = String::new();
        nums([0.1, 1234.5, 1.5e-9, f64::NAN, 0.0], &mut s);
        assert_eq!(s, "[0.1,1234.5,1.5e-9,null,0]");
    }
}
