//! report.html in a real browser: headless Chromium loads the page of a
//! synthetic engine run and of a run that is not an engine run, with no script
//! error, sets `data-plots-drawn` to the number of plots the page holds, and
//! its screenshot shows plot lines (pixels of the palette's first colour).
//!
//! Needs `chromium` (Debian's package; `$COSIM_CHROMIUM` names another binary).
//! Without it the tests fail and say how to install it: a test without its
//! assets never passes silently.

use engine_report::{engine_report, html_report, ReportOptions};
use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

fn chromium() -> PathBuf {
    const HOW: &str = "install it (`apt-get install -y chromium`) or set COSIM_CHROMIUM to a Chromium or Chrome binary";
    if let Some(p) = std::env::var_os("COSIM_CHROMIUM") {
        let p = PathBuf::from(p);
        assert!(p.is_file(), "COSIM_CHROMIUM={} is not a file: {HOW}", p.display());
        return p;
    }
    let path = std::env::var_os("PATH").unwrap_or_default();
    for dir in std::env::split_paths(&path) {
        for name in ["chromium", "chromium-browser", "google-chrome"] {
            if dir.join(name).is_file() {
                return dir.join(name);
            }
        }
    }
    panic!("headless Chromium is needed for the report.html tests and was not found on PATH: {HOW}");
}

fn chromium_args(profile: &Path) -> Vec<String> {
    [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--hide-scrollbars",
        "--virtual-time-budget=10000",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain([format!("--user-data-dir={}", profile.display())])
    .collect()
}

/// The DOM after load (scripts run), and the console lines Chromium logged.
fn dump_dom(page: &Path) -> (String, String) {
    let profile = tempfile::tempdir().unwrap();
    let out = Command::new(chromium())
        .args(chromium_args(profile.path()))
        .args(["--enable-logging=stderr", "--v=0", "--dump-dom"])
        .arg(format!("file://{}", page.display()))
        .output()
        .expect("start chromium");
    assert!(out.status.success(), "chromium --dump-dom failed: {}", String::from_utf8_lossy(&out.stderr));
    (String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// Pixels of the screenshot of `url` (1200 x `height`) within 40 (per channel) of
/// the palette's first colour (31, 119, 180), the first line of every plot;
/// text, tables and the shading are grey or black.
fn line_pixels(url: &str, height: u32) -> usize {
    let profile = tempfile::tempdir().unwrap();
    let shot = profile.path().join("shot.png");
    let out = Command::new(chromium())
        .args(chromium_args(profile.path()))
        .arg(format!("--screenshot={}", shot.display()))
        .arg(format!("--window-size=1200,{height}"))
        .arg(url)
        .output()
        .expect("start chromium");
    assert!(out.status.success() && shot.exists(), "chromium --screenshot failed: {}", String::from_utf8_lossy(&out.stderr));
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&shot).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    assert!(channels >= 3, "screenshot is not RGB: {:?}", info.color_type);
    buf[..info.buffer_size()]
        .chunks(channels)
        .filter(|p| (p[0] as i32 - 31).abs() < 40 && (p[1] as i32 - 119).abs() < 40 && (p[2] as i32 - 180).abs() < 40)
        .count()
}

fn attr(dom: &str, name: &str) -> Option<String> {
    let at = dom.find(&format!("{name}=\""))? + name.len() + 2;
    Some(dom[at..].split('"').next()?.to_string())
}

/// Console errors and uncaught exceptions Chromium printed (`--enable-logging=stderr`).
fn console_errors(log: &str) -> Vec<&str> {
    log.lines().filter(|l| l.contains("CONSOLE") || l.contains("Uncaught")).collect()
}

/// An engine run: 1800 rpm, every 1 deg from -360 to 1080 deg (two cycles), gas
/// pressure, gas force, crank speed, a front bearing orbit and load (no power
/// losses: the bar chart's first bar has the colour the screenshot counts).
fn write_engine_run(dir: &Path) {
    std::fs::create_dir_all(dir).unwrap();
    let w0 = 60.0 * PI;
    let mut csv = String::from("time,crank.theta,crank.omega,combustion.p_gas,combustion.f_gas,crank.mb1_x,crank.mb1_y,bearing_front.fx,bearing_front.fy\n");
    for k in 0..=1440 {
        let phi = (k as f64 - 360.0).to_radians();
        let t = (phi + 2.0 * PI) / w0;
        let bump = (-(phi.to_degrees().rem_euclid(720.0) - 370.0).powi(2) / 400.0).exp();
        let _ = writeln!(
            csv,
            "{t},{phi},{},{},{},{},{},{},{}",
            w0 + 2.0 * (phi / 2.0).cos(),
            1e5 + 5e6 * bump,
            4e4 * bump,
            10e-6 * phi.cos(),
            10e-6 * phi.sin(),
            300.0 * phi.cos(),
            -500.0 - 6000.0 * bump
        );
    }
    std::fs::write(dir.join("results.csv"), csv).unwrap();
}

#[test]
fn engine_run_page_draws_every_plot_without_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("engine run");
    write_engine_run(&dir);
    let m = engine_report(&dir, &ReportOptions::default()).unwrap();
    assert!(m.warnings.iter().all(|w| !w.contains("report.html")), "{:?}", m.warnings);
    let page = dir.join("report.html");
    let html = std::fs::read_to_string(&page).unwrap();
    // Self-contained: nothing is fetched (no external script, style or image).
    assert!(!html.contains("src=\"http") && !html.contains("href=\"http") && !html.contains("<link"), "the page refers to something outside it");
    // The figures report.md shows, each as an interactive plot.
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let images = md.matches("](plots/").count() - md.matches("[SVG](plots/").count();
    assert!(images >= 3, "report.md shows {images} figures");
    assert_eq!(html.matches("data-figure=\"").count(), images);
    let (dom, log) = dump_dom(&page);
    assert_eq!(attr(&dom, "data-report-error"), None, "script error; console:\n{log}");
    assert!(console_errors(&log).is_empty(), "console output:\n{}", console_errors(&log).join("\n"));
    // Plots: one per non-empty panel of the figures except bar charts (tables),
    // plus the four preselected time series; each is a uPlot canvas.
    let drawn: usize = attr(&dom, "data-plots-drawn").unwrap_or_else(|| panic!("plots not drawn; console:\n{log}")).parse().unwrap();
    let canvases = dom.matches("<canvas").count();
    assert_eq!(drawn, canvases, "every plot drawn once");
    assert!(drawn >= 4 + 4, "{drawn} plots");
    // The top 6000 px (tables, then the figures) show the plots' lines: measured
    // 6,194 line pixels; an empty page or plots without lines have none.
    let url = format!("file://{}", page.display());
    let px = line_pixels(&url, 6000);
    assert!(px > 2000, "{px} line pixels in the screenshot of {url}");
}

#[test]
fn any_run_gets_a_page_with_its_time_series() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("oscillator");
    std::fs::create_dir_all(&dir).unwrap();
    let mut csv = String::from("time,mass1.x,mass1.v,mass2.x\n");
    for k in 0..=20_000 {
        let t = k as f64 * 5e-4;
        let _ = writeln!(csv, "{t},{},{},{}", (3.0 * t).sin(), 3.0 * (3.0 * t).cos(), 0.1 * (7.0 * t).sin());
    }
    std::fs::write(dir.join("results.csv"), csv).unwrap();
    let page = html_report(&dir).unwrap();
    let html = std::fs::read_to_string(&page).unwrap();
    // 20,001 rows thinned to MAX_POINTS (2000) per column: the page stays small
    // (measured 108 kB: 51 kB of it uPlot).
    assert!(html.len() < 300_000, "{} bytes", html.len());
    let (dom, log) = dump_dom(&page);
    assert_eq!(attr(&dom, "data-report-error"), None, "script error; console:\n{log}");
    assert!(console_errors(&log).is_empty(), "console output:\n{}", console_errors(&log).join("\n"));
    // Three columns, all preselected: three plots.
    assert_eq!(attr(&dom, "data-plots-drawn").as_deref(), Some("3"), "console:\n{log}");
    assert_eq!(dom.matches("<option").count(), 3);
    let px = line_pixels(&format!("file://{}", page.display()), 2000);
    // Measured 5,240 line pixels (three panels).
    assert!(px > 1700, "{px} line pixels");
}
