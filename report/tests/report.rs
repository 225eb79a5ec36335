//! End-to-end tests of the report on a synthetic run folder.
//!
//! The synthetic `results.csv`: 1800 rpm (omega0 = 60 pi rad/s), crank angle
//! sampled every 1 deg exactly (dt = 1/10800 s) from -500 deg to 1500 deg, so
//! cycles 0 (-360..360) and 1 (360..1080) are complete and the last two whole
//! cycles are those. Every signal is an analytic function of the cycle angle
//! with known peaks, minima and means (the expected values below are derived
//! in the comment beside each one).

use engine_report::{
    compare_runs, engine_report, merge_into_summary, EngineMetrics, ReportOptions,
};
use std::f64::consts::PI;
use std::fmt::Write;
use std::path::Path;

const W0: f64 = 60.0 * PI; // 1800 rpm in rad/s
const A1: f64 = 2.0; // order 0.5 amplitude of omega [rad/s]
const A2: f64 = 1.0; // order 1 amplitude of omega [rad/s]
const R: f64 = 0.0555625; // crank radius [m]
const F1: f64 = 1000.0; // gas force amplitude [N]
const P_FRONT: f64 = 6000.0; // front bearing load bump [N]
const TILT: f64 = 1e-3; // tilt amplitude [rad]

fn gauss(a_deg: f64, centre: f64, width: f64) -> f64 {
    (-((a_deg - centre) / width).powi(2)).exp()
}

/// Cycle angle in -360..360 deg of an unwrapped angle in deg.
fn cyc(phi: f64) -> f64 {
    phi - 720.0 * ((phi + 360.0) / 720.0).floor()
}

/// The columns and a function giving each value at unwrapped crank angle phi [deg].
/// A column name and its value as a function of the unwrapped crank angle [deg].
type Signal = (&'static str, Box<dyn Fn(f64) -> f64>);

fn signals(scale: f64) -> Vec<Signal> {
    let v: Vec<Signal> = vec![
        ("crank.theta", Box::new(|p: f64| p.to_radians())),
        (
            "crank.omega",
            Box::new(|p: f64| W0 + A1 * (p.to_radians() / 2.0).cos() + A2 * p.to_radians().cos()),
        ),
        (
            "crank.piston_v",
            Box::new(|p: f64| -R * W0 * p.to_radians().sin()),
        ),
        (
            "crank.piston_s",
            Box::new(|p: f64| R * (1.0 - p.to_radians().cos())),
        ),
        (
            "crank.piston_tilt",
            Box::new(|p: f64| TILT * p.to_radians().sin()),
        ),
        (
            "crank.piston_e_top",
            Box::new(|p: f64| 20e-6 * p.to_radians().sin()),
        ),
        (
            "crank.piston_e_bot",
            Box::new(|p: f64| -10e-6 * p.to_radians().sin()),
        ),
        (
            "crank.load_torque_applied",
            Box::new(|p: f64| 25.0 + 5.0 * p.to_radians().cos()),
        ),
        (
            "crank.mb1_x",
            Box::new(|p: f64| {
                30e-6 * (0.3 + 0.3 * gauss(cyc(p), 10.0, 20.0)) * p.to_radians().cos()
            }),
        ),
        (
            "crank.mb1_y",
            Box::new(|p: f64| {
                30e-6 * (0.3 + 0.3 * gauss(cyc(p), 10.0, 20.0)) * p.to_radians().sin()
            }),
        ),
        (
            "crank.mb2_x",
            Box::new(|p: f64| 30e-6 * 0.4 * p.to_radians().cos()),
        ),
        (
            "crank.mb2_y",
            Box::new(|p: f64| -30e-6 * 0.4 * p.to_radians().sin()),
        ),
        (
            "combustion.f_gas",
            Box::new(|p: f64| F1 * (1.0 + p.to_radians().sin())),
        ),
        (
            "combustion.p_gas",
            Box::new(|p: f64| 1e5 + F1 * (1.0 + p.to_radians().sin()) / 4.3e-3),
        ),
        ("bearing_front.fx", Box::new(|_p: f64| 0.0)),
        (
            "bearing_front.fy",
            Box::new(move |p: f64| -(500.0 + scale * P_FRONT * gauss(cyc(p), 10.0, 20.0))),
        ),
        (
            "bearing_front.eccentricity_ratio",
            Box::new(|p: f64| 0.3 + 0.3 * gauss(cyc(p), 10.0, 20.0)),
        ),
        (
            "bearing_front.h_min",
            Box::new(|p: f64| 30e-6 * (1.0 - (0.3 + 0.3 * gauss(cyc(p), 10.0, 20.0)))),
        ),
        (
            "bearing_front.friction_coefficient",
            Box::new(|p: f64| 0.002 + 0.001 * p.to_radians().cos()),
        ),
        (
            "bearing_front.sommerfeld",
            Box::new(|p: f64| 0.5 + 0.4 * p.to_radians().cos()),
        ),
        (
            "bearing_front.power_loss",
            Box::new(|p: f64| 50.0 + 20.0 * p.to_radians().cos()),
        ),
        (
            "bearing_rear.fx",
            Box::new(|p: f64| 300.0 * p.to_radians().cos()),
        ),
        (
            "bearing_rear.fy",
            Box::new(|p: f64| -2000.0 - 1000.0 * p.to_radians().sin()),
        ),
        ("bearing_rear.eccentricity_ratio", Box::new(|_p: f64| 0.4)),
        ("bearing_rear.h_min", Box::new(|_p: f64| 18e-6)),
        (
            "bearing_rear.power_loss",
            Box::new(|p: f64| 70.0 + 10.0 * p.to_radians().sin()),
        ),
        (
            "skirt.f_tt",
            Box::new(|p: f64| 200.0 * p.to_radians().sin().max(0.0)),
        ),
        (
            "skirt.f_ta",
            Box::new(|p: f64| 100.0 * (-p.to_radians().sin()).max(0.0)),
        ),
        (
            "skirt.f_bt",
            Box::new(|p: f64| 50.0 * p.to_radians().sin().max(0.0)),
        ),
        (
            "skirt.f_ba",
            Box::new(|p: f64| 20.0 * (-p.to_radians().sin()).max(0.0)),
        ),
        (
            "skirt.friction",
            Box::new(|p: f64| 5.0 * p.to_radians().sin()),
        ),
        (
            "skirt.h_tt",
            Box::new(|p: f64| 20e-6 - 10e-6 * gauss(cyc(p), 225.0, 40.0)),
        ),
        (
            "skirt.h_ta",
            Box::new(|p: f64| 25e-6 + 10e-6 * (cyc(p) - 45.0).to_radians().cos()),
        ),
        (
            "skirt.h_bt",
            Box::new(|p: f64| 30e-6 - 5e-6 * gauss(cyc(p), -90.0, 30.0)),
        ),
        ("skirt.h_ba", Box::new(|_p: f64| 40e-6)),
        (
            "skirt.power_loss",
            Box::new(|p: f64| 30.0 + 30.0 * (p.to_radians() / 2.0).cos()),
        ),
        (
            "ring.friction",
            Box::new(|p: f64| 10.0 * p.to_radians().sin()),
        ),
        (
            "ring.h_min",
            Box::new(|p: f64| 1e-6 - 0.99e-6 * gauss(cyc(p), 180.0, 30.0)),
        ),
        (
            "ring.t_inlet",
            Box::new(|p: f64| 380.0 + 10.0 * p.to_radians().cos()),
        ),
        (
            "ring.t_contact",
            Box::new(|p: f64| 385.0 + 10.0 * p.to_radians().cos() + 3.0 * gauss(cyc(p), 0.0, 30.0)),
        ),
        (
            "ring.viscosity",
            Box::new(|p: f64| 0.01 + 0.002 * p.to_radians().cos()),
        ),
        (
            "ring.w_hydro",
            Box::new(|p: f64| 65.0 * (1.0 - 0.5 * gauss(cyc(p), 180.0, 30.0))),
        ),
        (
            "ring.w_asperity",
            Box::new(|p: f64| 32.5 * gauss(cyc(p), 180.0, 30.0)),
        ),
        (
            "ring.q_convection",
            Box::new(|p: f64| 2.0 + p.to_radians().sin().abs()),
        ),
        (
            "ring.q_conduction",
            Box::new(|p: f64| 1.0 + 0.5 * p.to_radians().sin().abs()),
        ),
        (
            "ring.peclet",
            Box::new(|p: f64| 5.0 * p.to_radians().sin().abs()),
        ),
        (
            "ring.p_max",
            Box::new(|p: f64| 9e6 * p.to_radians().sin().abs()),
        ),
        (
            "ring.power_loss",
            Box::new(|p: f64| 100.0 + 50.0 * p.to_radians().sin().abs()),
        ),
    ];
    v
}

/// Writes a synthetic run folder; `drop` names columns to leave out.
fn write_run(dir: &Path, drop: &[&str], scale: f64) {
    std::fs::create_dir_all(dir).unwrap();
    let sig: Vec<_> = signals(scale)
        .into_iter()
        .filter(|(n, _)| !drop.iter().any(|d| n.starts_with(d)))
        .collect();
    let mut s = String::from("time");
    for (n, _) in &sig {
        s.push(',');
        s.push_str(n);
    }
    s.push('\n');
    let dt = 1.0 / 10800.0; // 1 deg of crank angle at 1800 rpm
    for i in 0..=2000 {
        let phi = -500.0 + i as f64;
        let _ = write!(s, "{}", i as f64 * dt);
        for (_, f) in &sig {
            let _ = write!(s, ",{}", f(phi));
        }
        s.push('\n');
    }
    std::fs::write(dir.join("results.csv"), s).unwrap();
}

fn opts_no_plots() -> ReportOptions {
    ReportOptions {
        plots: false,
        ..ReportOptions::default()
    }
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-300)
}

fn check_metrics(m: &EngineMetrics) {
    // Window: cycles 0 and 1 are the last complete ones (see module docs).
    assert_eq!(m.cycles_analysed, 2);
    assert_eq!(m.window_deg, [-360.0, 1080.0]);

    // Crank speed orders: omega = W0 + A1 cos(theta/2) + A2 cos(theta): order 0.5 reads A1, order 1 reads A2.
    let o = |k: f64| {
        m.crank_speed_orders
            .iter()
            .find(|x| x.order == k)
            .unwrap()
            .amplitude
    };
    assert!(close(o(0.5), A1, 0.01), "order 0.5: {}", o(0.5));
    assert!(close(o(1.0), A2, 0.01), "order 1: {}", o(1.0));
    assert!(o(2.0) < 0.01 * A2, "order 2 should be empty: {}", o(2.0));
    assert_eq!(m.crank_speed_orders.len(), 12);

    // Speed: mean W0 (cosines average out over whole cycles) = 1800 rpm;
    // fluctuation: 2 cos x + cos 2x spans 3 (x = 0) to -1.5 (cos x = -1/2), so 4.5 / W0.
    assert!(close(m.mean_speed_rpm.unwrap(), 1800.0, 1e-4));
    assert!(
        close(m.speed_fluctuation.unwrap(), 4.5 / W0, 1e-3),
        "{:?}",
        m.speed_fluctuation
    );

    // Indicated torque: -f v / omega0 = F1 (1 + sin) R sin -> mean F1 R / 2.
    assert!(
        close(m.indicated_torque_nm.unwrap(), F1 * R / 2.0, 5e-3),
        "{:?}",
        m.indicated_torque_nm
    );
    // Brake torque: mean of 25 + 5 cos = 25.
    assert!(close(m.brake_torque_nm.unwrap(), 25.0, 1e-3));

    // Front bearing: |F| = 500 + 6000 gauss(angle - 10): peak 6500 N at 10 deg.
    let bf = m
        .bearings
        .iter()
        .find(|b| b.instance == "bearing_front")
        .unwrap();
    let pk = bf.peak_load_n.unwrap();
    assert!(
        close(pk.value, 500.0 + P_FRONT, 1e-9) && (pk.angle_deg - 10.0).abs() < 1e-6,
        "{pk:?}"
    );
    let ecc = bf.eccentricity_ratio.unwrap();
    assert!(
        close(ecc.min, 0.3, 1e-6) && close(ecc.max, 0.6, 1e-9),
        "{ecc:?}"
    );
    // Clearance: journal e = 30 um * eps, so e / eps = 30 um.
    assert!(close(bf.clearance_m.unwrap(), 30e-6, 1e-6));
    // Rear bearing: |F| = hypot(300 cos, 2000 + 1000 sin): peak at theta = 90 deg -> 3000 N.
    let br = m
        .bearings
        .iter()
        .find(|b| b.instance == "bearing_rear")
        .unwrap();
    assert!(close(br.peak_load_n.unwrap().value, 3000.0, 1e-9));

    // Minimum films with the angle where they occur.
    let film = |c: &str| {
        m.min_films
            .iter()
            .find(|f| f.conjunction == c)
            .unwrap_or_else(|| panic!("no film {c}"))
    };
    // bearing_front: 30 um (1 - 0.6) = 12 um at 10 deg.
    assert!(
        close(film("bearing_front").h_min_m, 12e-6, 1e-9)
            && (film("bearing_front").angle_deg - 10.0).abs() < 1e-6
    );
    // skirt top thrust: 20 - 10 um = 10 um at the centre of the dip, 225 deg.
    let tt = film("skirt top thrust");
    assert!(
        close(tt.h_min_m, 10e-6, 1e-9) && (tt.angle_deg - 225.0).abs() < 1e-6,
        "{tt:?}"
    );
    // skirt bottom thrust: 25 um at -90 deg.
    let bt = film("skirt bottom thrust");
    assert!(
        close(bt.h_min_m, 25e-6, 1e-9) && (bt.angle_deg + 90.0).abs() < 1e-6,
        "{bt:?}"
    );
    assert!(m
        .min_films
        .iter()
        .any(|f| f.conjunction == "skirt top anti-thrust"));
    assert!(m
        .min_films
        .iter()
        .any(|f| f.conjunction == "skirt bottom anti-thrust"));
    // ring: 1 - 0.99 um = 0.01 um at BDC of the power stroke, 180 deg.
    let rg = film("ring");
    assert!(
        close(rg.h_min_m, 0.01e-6, 1e-6) && (rg.angle_deg - 180.0).abs() < 1e-6,
        "{rg:?}"
    );

    // Power loss means: 50, 70, 30 (cosines average out), ring 100 + 50 * 2/pi (mean of |sin|).
    let pl = |i: &str| m.power_loss.iter().find(|p| p.instance == i).unwrap();
    let ring_mean = 100.0 + 50.0 * 2.0 / PI;
    assert!(close(pl("bearing_front").mean_w, 50.0, 1e-6));
    assert!(close(pl("bearing_rear").mean_w, 70.0, 1e-6));
    assert!(close(pl("skirt").mean_w, 30.0, 1e-6));
    assert!(close(pl("ring").mean_w, ring_mean, 1e-4));
    let total = 150.0 + ring_mean;
    assert!(close(m.power_loss_total_w.unwrap(), total, 1e-4));
    let shares: f64 = m.power_loss.iter().map(|p| p.share.unwrap()).sum();
    assert!((shares - 1.0).abs() < 1e-12);
    assert!(close(pl("ring").share.unwrap(), ring_mean / total, 1e-4));

    // Friction coefficients: bearing column 0.001..0.003; ring computed |10 sin| / (65 (1 - g/2) + 32.5 g) = |10 sin| / 65:
    // max 10/65 at 90 deg, min 0 at the dead centres.
    let fc = |c: &str| {
        m.friction_coefficients
            .iter()
            .find(|f| f.conjunction == c)
            .unwrap()
    };
    assert!(
        close(fc("bearing_front").min, 0.001, 1e-6) && close(fc("bearing_front").max, 0.003, 1e-6)
    );
    assert!(close(fc("ring").max, 10.0 / 65.0, 1e-6), "{:?}", fc("ring"));
    assert!(fc("ring").source.starts_with("computed"));
    // Skirt computed: |5 sin| / (250 sin) for sin > 0 = 0.02, |5 sin| / (120 |sin|) = 1/24 otherwise
    // (loads below 1 % of the peak excluded).
    assert!(
        close(fc("skirt").min, 0.02, 1e-6) && close(fc("skirt").max, 5.0 / 120.0, 1e-6),
        "{:?}",
        fc("skirt")
    );

    // Skirt side force: (f_ta + f_ba) - (f_tt + f_bt): magnitude 250 at 90 deg.
    let sk = m.skirt.as_ref().unwrap();
    assert!(close(sk.peak_side_force_n.unwrap().value, 250.0, 1e-9));
    // Ring: temperature rise 5 + 3 gauss(angle) peaks at 8 K at 0 deg; peak pressure 9 MPa.
    let r = m.ring.as_ref().unwrap();
    assert!(
        close(r.max_temperature_rise_k.unwrap().value, 8.0, 1e-9)
            && r.max_temperature_rise_k.unwrap().angle_deg.abs() < 1e-6
    );
    assert!(close(r.peak_pressure_pa.unwrap().value, 9e6, 1e-9));

    // Tilt acceleration: d2/dt2 of TILT sin(theta) = -TILT W0^2 sin: order 1 amplitude TILT W0^2
    // (three-point formula error (h/2)^2/3 with h = 1 deg: 2.5e-5).
    let ta = m
        .tilt_acceleration_orders
        .iter()
        .find(|x| x.order == 1.0)
        .unwrap()
        .amplitude;
    assert!(close(ta, TILT * W0 * W0, 0.01), "{ta}");
}

#[test]
fn metrics_of_synthetic_run_equal_the_analytic_values() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    write_run(&dir, &[], 1.0);
    let m = engine_report(&dir, &opts_no_plots()).unwrap();
    check_metrics(&m);
    // The synthetic signals are periodic in the cycle: the last two cycles agree
    // (to the interpolation error of the 1 deg sampling).
    let c = m.cycle_to_cycle.as_ref().expect("two cycles analysed");
    assert!(c.speed.unwrap() < 1e-4 && c.bearing_load.unwrap() < 1e-3, "{c:?}");
    assert!(
        m.missing_columns
            .iter()
            .any(|c| c.contains("friction_viscous")),
        "{:?}",
        m.missing_columns
    );
    // Serialisable and mergeable into summary.json.
    std::fs::write(
        dir.join("summary.json"),
        r#"{"status":"completed","macro_steps":10}"#,
    )
    .unwrap();
    merge_into_summary(&dir, &m).unwrap();
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(v["macro_steps"], 10);
    assert_eq!(v["engine"]["cycles_analysed"], 2);
}

const SECTIONS: [&str; 12] = [
    "## Run",
    "## Speed and torque",
    "## Main bearings",
    "## Minimum films",
    "## Friction coefficients",
    "## Friction power loss",
    "## Piston skirt",
    "## Compression ring",
    "## Crank speed engine orders",
    "## Skirt tilt acceleration engine orders",
    "## Plots",
    "## Missing columns",
];

const FIGURES: [&str; 13] = [
    "gas",
    "bearing_loads",
    "journal_orbits",
    "bearing_eccentricity",
    "skirt_forces",
    "skirt_films_friction",
    "piston_secondary",
    "ring_load",
    "ring_film_friction",
    "ring_thermal",
    "spectrum_crank_speed",
    "spectrum_tilt_acceleration",
    "power_loss_shares",
];

#[test]
fn plots_and_report_are_written() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    write_run(&dir, &[], 1.0);
    engine_report(&dir, &ReportOptions::default()).unwrap();
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for s in SECTIONS {
        assert!(md.contains(s), "report.md lacks {s}");
    }
    for f in FIGURES {
        let png = std::fs::read(dir.join("plots").join(format!("{f}.png"))).unwrap();
        assert!(
            png.len() > 10_000 && png.starts_with(b"\x89PNG"),
            "{f}.png: {} bytes",
            png.len()
        );
        let svg = std::fs::read_to_string(dir.join("plots").join(format!("{f}.svg"))).unwrap();
        assert!(
            svg.contains("<svg") && svg.contains("<text") && svg.len() > 5_000,
            "{f}.svg"
        );
        assert!(
            md.contains(&format!("(plots/{f}.png)")),
            "report.md does not embed {f}.png"
        );
    }
    // Stroke names and axis labels are drawn as text (SVG keeps them as text).
    let svg = std::fs::read_to_string(dir.join("plots/gas.svg")).unwrap();
    for t in [
        "suction",
        "compression",
        "power",
        "exhaust",
        "crank angle [deg]",
        "gas pressure [bar]",
    ] {
        assert!(svg.contains(t), "gas.svg lacks `{t}`");
    }
}

#[test]
fn missing_columns_are_reported_not_fatal() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    write_run(
        &dir,
        &[
            "skirt.",
            "ring.",
            "crank.omega",
            "bearing_rear.",
            "combustion.p_gas",
        ],
        1.0,
    );
    let m = engine_report(&dir, &ReportOptions::default()).unwrap();
    assert!(m.skirt.is_none() && m.ring.is_none());
    assert!(m.crank_speed_orders.is_empty() && m.speed_fluctuation.is_none());
    // Mean speed falls back to delta theta / delta t = 1800 rpm.
    assert!(close(m.mean_speed_rpm.unwrap(), 1800.0, 1e-6));
    for c in [
        "skirt.*",
        "ring.*",
        "crank.omega",
        "bearing_rear.*",
        "combustion.p_gas",
    ] {
        assert!(
            m.missing_columns.iter().any(|x| x.starts_with(c)),
            "{c} not reported: {:?}",
            m.missing_columns
        );
    }
    // What remains is still right.
    assert!(close(
        m.bearings[0].peak_load_n.unwrap().value,
        6500.0,
        1e-9
    ));
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("`crank.omega`") && md.contains("No skirt instance"));
    assert!(md.contains("Plot skipped"));
    assert!(dir.join("plots/bearing_loads.png").exists());
    assert!(!dir.join("plots/ring_thermal.png").exists());
    // Power-loss shares still sum to 1 over the instances that have one.
    let shares: f64 = m.power_loss.iter().map(|p| p.share.unwrap()).sum();
    assert!((shares - 1.0).abs() < 1e-12 && m.power_loss.len() == 1);
}

#[test]
fn failed_run_with_nan_row_and_truncated_line_still_reports() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    write_run(&dir, &[], 1.0);
    let text = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    // A NaN row in the middle (away from the known extrema), then cut the last line in half.
    let n = lines[0].split(',').count();
    let t = lines[1000].split(',').next().unwrap().to_string();
    lines[1000] = std::iter::once(t)
        .chain((1..n).map(|_| "NaN".to_string()))
        .collect::<Vec<_>>()
        .join(",");
    let last = lines.pop().unwrap();
    let mut cut = lines.join("\n");
    cut.push('\n');
    cut.push_str(&last[..last.len() / 2]);
    std::fs::write(dir.join("results.csv"), cut).unwrap();
    std::fs::write(
        dir.join("summary.json"),
        r#"{"status":"failed","failure":{"unit":"ring","time":0.1851,"cycle_angle_deg":-0.5,"message":"film collapse"}}"#,
    )
    .unwrap();
    let m = engine_report(&dir, &ReportOptions::default()).unwrap();
    // The NaN row (cycle angle 139 deg of cycle 1) is away from every extremum, and each
    // extremum occurs in both cycles: peaks, minima and spectra are unchanged.
    assert_eq!(m.cycles_analysed, 2);
    assert!(close(
        m.bearings[0].peak_load_n.unwrap().value,
        6500.0,
        1e-9
    ));
    assert!(close(m.min_films[0].h_min_m, 12e-6, 1e-9));
    assert!(close(m.crank_speed_orders[0].amplitude, A1, 0.01));
    let shares: f64 = m.power_loss.iter().map(|p| p.share.unwrap()).sum();
    assert!((shares - 1.0).abs() < 1e-12);
    assert!(
        m.warnings.iter().any(|w| w.contains("incomplete")),
        "{:?}",
        m.warnings
    );
    assert!(
        m.warnings
            .iter()
            .any(|w| w.contains("failed") && w.contains("ring") && w.contains("film collapse")),
        "{:?}",
        m.warnings
    );
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("**failed**") && md.contains("cycle angle -0.5 deg"));
    assert!(dir.join("plots/gas.png").exists());

    // A run that died in its first cycle: a partial window, still a report.
    let short = tmp.path().join("short");
    std::fs::create_dir_all(&short).unwrap();
    let head: Vec<&str> = text.lines().take(200).collect();
    std::fs::write(short.join("results.csv"), head.join("\n") + "\n").unwrap();
    let m = engine_report(&short, &opts_no_plots()).unwrap();
    assert_eq!(m.cycles_analysed, 0);
    assert!(m
        .warnings
        .iter()
        .any(|w| w.contains("no complete engine cycle")));

    // Unreadable input is an error, not a panic.
    assert!(engine_report(&tmp.path().join("nothing"), &opts_no_plots()).is_err());
    let bad = tmp.path().join("bad");
    std::fs::create_dir_all(&bad).unwrap();
    std::fs::write(bad.join("results.csv"), "time,a.b\n0,1\n").unwrap();
    assert!(engine_report(&bad, &opts_no_plots()).is_err());
}

#[test]
fn comparison_of_two_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (
        tmp.path().join("short_bearing"),
        tmp.path().join("finite_bearing"),
    );
    write_run(&a, &[], 1.0);
    write_run(&b, &["ring."], 1.2);
    let out = tmp.path().join("cmp");
    let runs = vec![
        ("short".to_string(), a),
        ("finite".to_string(), b),
        ("broken".to_string(), tmp.path().join("missing")),
    ];
    let c = compare_runs(&runs, &out, &ReportOptions::default()).unwrap();
    assert_eq!(c.runs.len(), 3);
    assert!(c.runs[2].error.is_some());
    let csv = std::fs::read_to_string(out.join("comparison.csv")).unwrap();
    assert!(csv.starts_with("metric,unit,short,finite\n"));
    // Peak front load: 500 + 6000 = 6500 N and 500 + 1.2 * 6000 = 7700 N.
    let row = csv
        .lines()
        .find(|l| l.starts_with("bearing_front peak load,"))
        .unwrap();
    let v: Vec<f64> = row.split(',').skip(2).map(|x| x.parse().unwrap()).collect();
    assert!(
        close(v[0], 6500.0, 1e-9) && close(v[1], 7700.0, 1e-9),
        "{row}"
    );
    // The second run has no ring: its cell is empty.
    let row = csv
        .lines()
        .find(|l| l.starts_with("ring minimum film,"))
        .unwrap();
    assert!(row.ends_with(','), "{row}");
    let md = std::fs::read_to_string(out.join("comparison.md")).unwrap();
    assert!(md.contains("| short |") && md.contains("not read"));
    for f in [
        "compare_bearing_loads",
        "compare_eccentricity",
        "compare_skirt",
        "compare_ring",
    ] {
        let png = std::fs::read(out.join("plots").join(format!("{f}.png"))).unwrap();
        assert!(png.len() > 10_000, "{f}");
        assert!(out.join("plots").join(format!("{f}.svg")).exists());
    }
}

#[test]
fn rows_without_crank_angle_do_not_give_extrema_an_angle_of_nan() {
    // A row whose theta is NaN but whose load is the largest of the record: it is not
    // placed in the cycle, so the peak is the analytic one (6500 N at 10 deg).
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    write_run(&dir, &[], 1.0);
    let text = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let names: Vec<&str> = lines[0].split(',').collect();
    let (it, ify) = (
        names.iter().position(|n| *n == "crank.theta").unwrap(),
        names.iter().position(|n| *n == "bearing_front.fy").unwrap(),
    );
    let mut f: Vec<String> = lines[800].split(',').map(str::to_string).collect();
    f[it] = "NaN".into();
    f[ify] = "-1e9".into();
    lines[800] = f.join(",");
    std::fs::write(dir.join("results.csv"), lines.join("\n") + "\n").unwrap();
    let m = engine_report(&dir, &opts_no_plots()).unwrap();
    let pk = m.bearings[0].peak_load_n.unwrap();
    assert!(
        close(pk.value, 6500.0, 1e-9) && (pk.angle_deg - 10.0).abs() < 1e-6,
        "{pk:?}"
    );
    let json = serde_json::to_string(&m).unwrap();
    assert!(!json.contains("null,\"angle") && !json.contains("NaN"));
}

#[test]
fn energy_balance_closes_and_a_drifting_kinetic_energy_is_not_periodic() {
    // Cumulative works built so the balance per 720 deg cycle is known exactly:
    // gas +500 J, front bearing -20 J, skirt -5 J, dynamometer -470 J (each a
    // linear trend plus a swing that is periodic in the cycle, so it cancels at
    // equal cycle angle), kinetic energy +5 J per cycle on a 1000 J swing,
    // potential energy periodic: 500 = 20 + 5 + 470 + 5 + 0, residual 0.
    // dKE / W = 1 % > 0.1 %: not periodic. Friction torque 25 J / 4 pi = 1.9894 N m.
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    std::fs::create_dir_all(&dir).unwrap();
    let cols: Vec<(&str, Box<dyn Fn(f64) -> f64>)> = vec![
        ("crank.theta", Box::new(|p: f64| p.to_radians())),
        ("crank.work_gas", Box::new(|p: f64| 500.0 * p / 720.0 + 30.0 * p.to_radians().sin())),
        ("crank.work_mb1", Box::new(|p: f64| -20.0 * p / 720.0 - 2.0 * (2.0 * p.to_radians()).sin())),
        ("crank.work_skirt", Box::new(|p: f64| -5.0 * p / 720.0)),
        ("crank.work_load", Box::new(|p: f64| -470.0 * p / 720.0 + 7.0 * (p.to_radians() / 2.0).cos())),
        ("crank.kinetic_energy", Box::new(|p: f64| 44_000.0 + 1000.0 * (p.to_radians() / 2.0).sin() + 5.0 * p / 720.0)),
        ("crank.potential_energy", Box::new(|p: f64| 10.0 * p.to_radians().cos())),
    ];
    let mut s = String::from("time");
    for (n, _) in &cols {
        let _ = write!(s, ",{n}");
    }
    s.push('\n');
    for i in 0..=2000 {
        let phi = -500.0 + i as f64;
        let _ = write!(s, "{}", i as f64 / 10800.0);
        for (_, f) in &cols {
            let _ = write!(s, ",{}", f(phi));
        }
        s.push('\n');
    }
    std::fs::write(dir.join("results.csv"), s).unwrap();
    let m = engine_report(&dir, &opts_no_plots()).unwrap();
    assert_eq!(m.energy.cycles.len(), 2, "{:?}", m.energy);
    for c in &m.energy.cycles {
        assert!(close(c.indicated_work_j, 500.0, 1e-9), "{c:?}");
        assert!(close(c.dyno_work_j, 470.0, 1e-9), "{c:?}");
        assert!(close(c.kinetic_energy_change_j, 5.0, 1e-9), "{c:?}");
        assert!(c.potential_energy_change_j.abs() < 1e-9, "{c:?}");
        assert!(c.residual_j.abs() < 1e-9, "{c:?}");
        let front = c.losses.iter().find(|t| t.name == "bearing_front").expect("mb1 is labelled by its instance");
        assert!(close(front.loss_j, 20.0, 1e-9));
        let skirt = c.losses.iter().find(|t| t.name == "skirt").unwrap();
        assert!(close(skirt.loss_j, 5.0, 1e-9));
    }
    assert!(close(m.energy.mean_friction_torque_nm.unwrap(), 25.0 / (4.0 * PI), 1e-9));
    // The indicated torque from the cumulative gas work: 500 J per 4 pi (the swing cancels over whole cycles).
    assert!(close(m.indicated_torque_nm.unwrap(), 500.0 / (4.0 * PI), 1e-9), "{:?}", m.indicated_torque_nm);
    assert!(m.warnings.iter().any(|w| w.contains("not periodic") && w.contains("1.000 %")), "{:?}", m.warnings);
    // No work columns were asked for and "missing" for a run that has none.
    let dir2 = tmp.path().join("plain");
    write_run(&dir2, &[], 1.0);
    let m2 = engine_report(&dir2, &opts_no_plots()).unwrap();
    assert!(m2.energy.cycles.is_empty());
    assert!(!m2.missing_columns.iter().any(|c| c.contains("work_")), "{:?}", m2.missing_columns);
}

/// A design study of three runs whose loads scale with a parameter: the
/// peak front load rises with it (Spearman +1), the best point by the
/// largest peak load is the last, and the scatter plot and correlations.csv
/// are written; an unknown response is a warning listing the responses.
#[test]
fn design_study_section_correlations_best_point_and_scatter() {
    let tmp = tempfile::tempdir().unwrap();
    let mut runs = Vec::new();
    for (k, scale) in [1.0, 1.1, 1.3].into_iter().enumerate() {
        let dir = tmp.path().join(format!("p{k}"));
        write_run(&dir, &[], scale);
        runs.push((format!("x={scale}"), dir));
    }
    let out = tmp.path().join("study");
    let design = engine_report::StudyDesign {
        parameters: vec!["crank.x".into()],
        values: vec![vec![Some(1.0)], vec![Some(1.1)], vec![Some(1.3)]],
        best: Some("max:bearing_front peak load".into()),
    };
    let c = engine_report::compare_study(&runs, &out, &ReportOptions::default(), Some(&design)).unwrap();
    let best = c.best.unwrap();
    assert_eq!((best.label.as_str(), best.goal.as_str()), ("x=1.3", "max"));
    assert!(close(best.value, 500.0 + 1.3 * 6000.0, 1e-9), "{}", best.value);
    let csv = std::fs::read_to_string(out.join("correlations.csv")).unwrap();
    assert!(csv.starts_with("response,unit,crank.x\n"), "{csv}");
    let row = csv.lines().find(|l| l.starts_with("bearing_front peak load,")).unwrap();
    assert_eq!(row, "bearing_front peak load,N,1e0");
    let md = std::fs::read_to_string(out.join("comparison.md")).unwrap();
    assert!(md.contains("## Design study") && md.contains("**x=1.3**") && md.contains("| bearing_front peak load | N | +1.00 |"), "{md}");
    assert!(std::fs::read(out.join("plots/scatter_crank.x.png")).unwrap().len() > 10_000);
    assert!(out.join("plots/scatter_crank.x.svg").exists());
    let unknown = engine_report::StudyDesign { best: Some("min:nothing".into()), ..design };
    let c = engine_report::compare_study(&runs, &out, &ReportOptions::default(), Some(&unknown)).unwrap();
    assert!(c.best.is_none() && c.warnings.iter().any(|w| w.contains("no response `nothing`")), "{:?}", c.warnings);
}

#[test]
fn a_multi_cylinder_run_is_reported_per_cylinder_and_per_numbered_bearing() {
    // Synthetic inline-2 (instances of scenarios/i4_1800rpm.toml's naming): analytic
    // signals whose minima, peaks and means are known exactly.
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    std::fs::create_dir_all(&dir).unwrap();
    let mut cols: Vec<Signal> = vec![
        ("crank.theta", Box::new(|p: f64| p.to_radians())),
        ("crank.omega", Box::new(|_| W0)),
        // the crankshaft's twist: orders 2 (1.5 mrad) and 6.5 (0.2 mrad) exactly
        ("crank.twist", Box::new(|p: f64| 1.5e-3 * (2.0 * p.to_radians()).cos() + 0.2e-3 * (6.5 * p.to_radians() + 0.3).sin())),
    ];
    for c in 1..=2usize {
        let shift = 360.0 * (c - 1) as f64;
        let k = c as f64;
        let leak = |s: String| -> &'static str { Box::leak(s.into_boxed_str()) };
        // film minimum 2 um x c at the cylinder's firing TDC, peak pressure 30 bar x c
        cols.push((leak(format!("skirt_{c}.h_min")), Box::new(move |p: f64| k * 2e-6 + 1e-6 * (1.0 - (cyc(p - shift)).to_radians().cos()))));
        cols.push((leak(format!("skirt_{c}.power_loss")), Box::new(move |_| 10.0 * k)));
        cols.push((leak(format!("ring_{c}.h_min")), Box::new(move |p: f64| k * 0.1e-6 + 0.5e-6 * (1.0 - (cyc(p - shift)).to_radians().cos()))));
        cols.push((leak(format!("combustion_{c}.p_gas")), Box::new(move |p: f64| 1e5 + k * 29e5 * gauss(cyc(p - shift), 0.0, 20.0))));
    }
    for j in 1..=3usize {
        let leak = |s: String| -> &'static str { Box::leak(s.into_boxed_str()) };
        let f = 1000.0 * j as f64;
        cols.push((leak(format!("bearing_{j}.fx")), Box::new(|_| 0.0)));
        cols.push((leak(format!("bearing_{j}.fy")), Box::new(move |_| f)));
    }
    let mut s = String::from("time");
    for (n, _) in &cols {
        s.push(',');
        s.push_str(n);
    }
    s.push('\n');
    for i in 0..=2000 {
        let phi = -500.0 + i as f64;
        let _ = write!(s, "{}", i as f64 / 10800.0);
        for (_, f) in &cols {
            let _ = write!(s, ",{}", f(phi));
        }
        s.push('\n');
    }
    std::fs::write(dir.join("results.csv"), s).unwrap();
    let m = engine_report(&dir, &opts_no_plots()).unwrap();
    assert_eq!(m.cylinders.len(), 2, "{:?}", m.cylinders);
    for (i, c) in m.cylinders.iter().enumerate() {
        let k = (i + 1) as f64;
        assert_eq!(c.cylinder, i + 1);
        assert!(close(c.skirt_min_film_m.unwrap(), k * 2e-6, 1e-9), "{c:?}");
        assert!(close(c.ring_min_film_m.unwrap(), k * 0.1e-6, 1e-9), "{c:?}");
        assert!(close(c.skirt_power_loss_w.unwrap(), 10.0 * k, 1e-9), "{c:?}");
        assert!(close(c.peak_gas_pressure_pa.unwrap(), 1e5 + k * 29e5, 1e-6), "{c:?}");
    }
    let names: Vec<&str> = m.bearings.iter().map(|b| b.instance.as_str()).collect();
    assert_eq!(names, ["bearing_1", "bearing_2", "bearing_3"]);
    assert!(close(m.bearings[2].mean_load_n.unwrap(), 3000.0, 1e-9));
    // independent values: the twist's orders are the amplitudes it was made of (the Hann
    // window over whole cycles reads orders on bins exactly; measured 1.1e-15, bound 1e-9
    // as the crank speed's orders elsewhere in this file), the others 0 (measured 4e-20)
    let twist = |o: f64| m.twist_orders.iter().find(|a| a.order == o).unwrap().amplitude;
    assert_eq!(m.twist_orders.len(), 24);
    assert!(close(twist(2.0), 1.5e-3, 1e-9) && close(twist(6.5), 0.2e-3, 1e-9), "{:?}", m.twist_orders);
    assert!(twist(1.0) < 1e-15 && twist(4.0) < 1e-15 && twist(12.0) < 1e-15, "{:?}", m.twist_orders);
    // the largest |twist|: at most the sum of the amplitudes, 1.7 mrad (measured 1.696)
    let peak = m.twist_peak_rad.unwrap();
    assert!(peak <= 1.7e-3 + 1e-12 && peak > 1.69e-3, "{peak}");
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("## Cylinders") && md.contains("| 2 | 59.00 |"), "{md}");
    assert!(md.starts_with("# Inline-2 engine report: run"), "{md}");
    assert!(md.contains("## Crankshaft twist engine orders") && md.contains("| 2.0 | 1.5000 | 85.944 |"), "{md}");
}
