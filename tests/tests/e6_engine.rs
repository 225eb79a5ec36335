//! The E6 engine end to end: the shipped scenarios run by `cosim` over the
//! exported FMUs. The coupled scenario as shipped (settled, two recorded
//! cycles): its energy balance closes, it is periodic, and its answers sit
//! where the README's table says (the thesis's ranges, or the documented
//! departures). Shortened to one unsettled cycle: finite outputs everywhere,
//! a run that fails mid-cycle still writes results and says where, bad
//! parameters are refused naming the parameter. The coupled engine with its
//! film units (bearings, skirt, ring) as FMI 3.0 FMUs gives the FMI 2.0 run's
//! results bit for bit; with every unit FMI 3.0 (the crank train's inputs
//! interpolated through intermediate update), to rounding at a fixed step and
//! within the tolerance under error control.

use e2e_tests::{cosim, fmu, fmu3, fmu3_dir, fmu_dir, workspace, Table};
use std::path::{Path, PathBuf};

const UNITS: [&str; 7] = ["combustion", "crank_train", "journal_bearing", "journal_bearing_fd", "piston_skirt", "ring_pack", "test_faulty"];

/// The shipped scenario with FMU and table paths made absolute, `edit` applied.
fn scenario(dir: &Path, edit: impl Fn(String) -> String) -> PathBuf {
    scenario_file(dir, "e6_1800rpm.toml", edit)
}

/// `scenarios/<file>` with FMU and table paths made absolute, `edit` applied.
fn scenario_file(dir: &Path, file: &str, edit: impl Fn(String) -> String) -> PathBuf {
    for u in UNITS {
        fmu(u);
    }
    let text = std::fs::read_to_string(workspace().join("scenarios").join(file)).unwrap();
    let text = text
        .replace("\"../dist/", &format!("\"{}/", fmu_dir().display()))
        .replace("\"e6_dyno_load.csv\"", &format!("\"{}\"", workspace().join("scenarios/e6_dyno_load.csv").display()));
    let path = dir.join(file);
    std::fs::write(&path, edit(text)).unwrap();
    path
}

/// The `[simulation]` lines of adaptive settling in the shipped scenarios.
const SETTLE_KEYS: [&str; 5] = ["settle_tolerance", "settle_signals", "settle_energy =", "settle_energy_tolerance", "max_settle_cycles"];

fn short(text: String) -> String {
    // One recorded cycle, no settling, at the scenario's tolerance.
    text.lines()
        .filter(|l| !SETTLE_KEYS.iter().any(|k| l.starts_with(k)))
        .map(|l| l.replace("settle_cycles = 1", "settle_cycles = 0").replace("cycles = 2 ", "cycles = 1 "))
        .collect::<Vec<_>>()
        .join("\n")
}

fn run(scenario: &Path, out: &Path) -> (i32, String) {
    run_args(scenario, out, &[])
}

fn run_args(scenario: &Path, out: &Path, extra: &[&str]) -> (i32, String) {
    let o = cosim().arg("run").arg(scenario).arg("--out").arg(out).args(extra).output().unwrap();
    (o.status.code().unwrap_or(-1), format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr)))
}

fn max_abs(t: &Table, c: &str) -> f64 {
    t.col(c).iter().fold(0.0, |m, x| m.max(x.abs()))
}

#[test]
fn one_cycle_of_the_e6_engine_is_finite_and_in_the_thesis_ranges() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), short);
    let out = dir.path().join("out");
    let (code, log) = run(&sc, &out);
    assert_eq!(code, 0, "{log}");
    let t = Table::read(&out.join("results.csv"));
    assert!(t.rows.len() > 600, "one cycle at 1e-4 s sampling has about 667 rows, got {}", t.rows.len());
    // Every recorded output finite.
    for (j, c) in t.columns.iter().enumerate() {
        assert!(t.rows.iter().all(|r| r[j].is_finite()), "column {c} has a non-finite value");
    }
    // Gas force: about 15 kN peak near TDC of the power stroke (docs/model.md section 2).
    let f_gas = max_abs(&t, "combustion.f_gas");
    assert!((12e3..18e3).contains(&f_gas), "peak gas force {f_gas}");
    // Main bearings against the thesis (ch. 7): peaks of about 6000 N (front) and
    // 7500 N (flywheel end), eccentricity ratios within 0.09-0.6. Measured on this
    // one unsettled cycle: 5822 N (-3.0 %) and 7997 N (+6.6 %), eccentricities
    // 0.43 and 0.50; the bounds are 3x those deviations.
    for (b, thesis, rel) in [("bearing_front", 6000.0, 0.09), ("bearing_rear", 7500.0, 0.2)] {
        let peak = t.col(&format!("{b}.fx")).iter().zip(t.col(&format!("{b}.fy"))).map(|(x, y)| x.hypot(y)).fold(0.0, f64::max);
        assert!((peak / thesis - 1.0).abs() < rel, "{b} peak load {peak} N, thesis about {thesis} N");
        let eps = t.col(&format!("{b}.eccentricity_ratio")).iter().cloned().fold(0.0, f64::max);
        assert!(eps > 0.09 && eps < 0.6, "{b} max eccentricity ratio {eps}, thesis 0.09-0.6");
    }
    // The crank speed stays near 1800 rpm (the dynamometer holds it).
    for w in t.col("crank.omega") {
        assert!((170.0..210.0).contains(&w), "omega {w}");
    }
    // The piston stays inside its skirt clearance (40 um) give or take asperity contact.
    assert!(max_abs(&t, "crank.piston_e_top") < 45e-6 && max_abs(&t, "crank.piston_e_bot") < 45e-6);
    // Summary: status and the engine section the report merged in.
    let s = summary(&out);
    assert_eq!(s["status"], "completed");
    assert!(s["engine"].is_object(), "no engine section: {s}");
    assert!(out.join("report.md").exists() && out.join("plots/bearing_loads.png").exists());
    // Friction power losses are positive for every conjunction that has one.
    for u in ["bearing_front", "bearing_rear", "skirt", "ring"] {
        let p = s["instances"][u]["mean_power_loss"].as_f64().or_else(|| s["instances"][u]["power_loss"].as_f64());
        assert!(p.is_some_and(|p| p > 0.0), "{u}: mean power loss {p:?} in {}", s["instances"][u]);
    }
}

#[test]
fn a_unit_failing_mid_cycle_still_writes_results_and_says_where() {
    let dir = tempfile::tempdir().unwrap();
    let faulty = fmu_dir().join("test_faulty.fmu");
    let sc = scenario(dir.path(), |t| {
        short(t) + &format!("\n[[unit]]\nname = \"fault\"\nfmu = \"{}\"\n[unit.parameters]\nerror_time = 0.005\n", faulty.display())
    });
    let out = dir.path().join("out");
    let (code, log) = run_args(&sc, &out, &[]);
    assert_eq!(code, 1, "{log}");
    let t = Table::read(&out.join("results.csv"));
    assert!(t.rows.len() >= 45, "results up to the failure are kept: {} rows", t.rows.len());
    let s = summary(&out);
    assert_eq!(s["status"], "failed");
    assert_eq!(s["failure"]["unit"], "fault");
    assert_eq!(s["failure"]["call"], "fmi2DoStep");
    let angle = s["failure"]["cycle_angle_deg"].as_f64().unwrap();
    // The run starts at the start of suction (-360 deg); 5 ms at 1800 rpm is 54 deg of crank.
    assert!((-310.0..-300.0).contains(&angle), "failure at {angle} deg");
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn interface_jacobian_coupling_gives_the_same_engine_in_ten_times_fewer_steps() {
    // The shipped coupled scenario against the same scenario without its
    // [[coupling]] tables (explicit coupling, the same rtol and atol_for, at its best
    // extrapolation order 1), one cycle each. Step counts are deterministic.
    let dir = tempfile::tempdir().unwrap();
    let coupled = scenario_file(dir.path(), "e6_1800rpm_coupled.toml", short);
    let explicit_dir = dir.path().join("explicit");
    std::fs::create_dir_all(&explicit_dir).unwrap();
    let explicit = scenario_file(&explicit_dir, "e6_1800rpm_coupled.toml", |t| {
        let t = short(t);
        let cut = t.find("\n[[coupling]]").expect("the coupled scenario has [[coupling]] tables");
        t[..cut].replace("extrapolation = 2", "extrapolation = 1")
    });
    let (out_c, out_e) = (dir.path().join("out_c"), dir.path().join("out_e"));
    let (code, log) = run(&coupled, &out_c);
    assert_eq!(code, 0, "{log}");
    let (code, log) = run(&explicit, &out_e);
    assert_eq!(code, 0, "{log}");
    let (sc, se) = (summary(&out_c), summary(&out_e));
    let steps = |s: &serde_json::Value| s["macro_steps"].as_f64().unwrap();
    let ratio = steps(&se) / steps(&sc);
    eprintln!("macro steps: explicit {}, coupled {}, ratio {ratio:.2}", steps(&se), steps(&sc));
    assert!(ratio >= 10.0, "explicit {} vs coupled {} macro steps: {ratio:.2}x", steps(&se), steps(&sc));
    // The same engine: bearing peaks and eccentricities, and the minimum films.
    assert_same_engine(&out_c, &out_e);
}

/// The coupled run in `out_c` gives the engine of the explicit run in `out_e`:
/// peak bearing loads and eccentricities within 0.5 %, the smallest bearing and
/// skirt films within 1 %.
fn assert_same_engine(out_c: &Path, out_e: &Path) {
    let (sc, se) = (summary(out_c), summary(out_e));
    let (ec, ee) = (&sc["engine"], &se["engine"]);
    for b in 0..2 {
        let (bc, be) = (&ec["bearings"][b], &ee["bearings"][b]);
        let rel = |k: &str, sub: &str| {
            let (c, e) = (bc[k][sub].as_f64().unwrap(), be[k][sub].as_f64().unwrap());
            (c - e).abs() / e.abs()
        };
        eprintln!("{}: peak load {:.2e}, eps max {:.2e}", be["instance"], rel("peak_load_n", "value"), rel("eccentricity_ratio", "max"));
        assert!(rel("peak_load_n", "value") < 5e-3, "{}: peak load {} vs {}", be["instance"], bc["peak_load_n"], be["peak_load_n"]);
        assert!(rel("eccentricity_ratio", "max") < 5e-3, "{}: eps {} vs {}", be["instance"], bc["eccentricity_ratio"], be["eccentricity_ratio"]);
    }
    let (tc, te) = (Table::read(&out_c.join("results.csv")), Table::read(&out_e.join("results.csv")));
    for c in ["bearing_front.h_min", "bearing_rear.h_min", "skirt.h_min"] {
        let min = |t: &Table| t.col(c).iter().cloned().fold(f64::INFINITY, f64::min);
        let (a, b) = (min(&tc), min(&te));
        eprintln!("{c}: {:.2e}", (a - b).abs() / b);
        assert!((a - b).abs() < 1e-2 * b, "{c}: smallest film {a} coupled vs {b} explicit");
    }
}

#[test]
fn adaptive_settling_runs_until_two_cycles_agree_or_says_it_did_not() {
    // The shipped coupled scenario settles adaptively: settling ends at the first
    // cycle boundary where the last two settling cycles agree to the tolerance
    // (crank speed and bearing forces at equal crank angle) and the last one
    // changed the kinetic energy by at most 1e-3 of its gas work; with a
    // tolerance the engine cannot meet in two cycles and `max_settle_cycles = 2`,
    // the run still records, warns and reports `converged = false`.
    for (tol, max, converged) in [(2e-3, 8, true), (1e-7, 2, false)] {
        let dir = tempfile::tempdir().unwrap();
        let sc = scenario_file(dir.path(), "e6_1800rpm_coupled.toml", |t| {
            t.replace("cycles = 2 ", "cycles = 1 ")
                .replace("settle_tolerance = 2e-3", &format!("settle_tolerance = {tol}"))
                .replace("max_settle_cycles = 8", &format!("max_settle_cycles = {max}"))
        });
        let out = dir.path().join("out");
        let (code, log) = run(&sc, &out);
        assert_eq!(code, 0, "{log}");
        let s = summary(&out);
        let st = &s["settling"];
        eprintln!("tolerance {tol}: {st}");
        assert_eq!(st["converged"], converged, "{st}");
        let cycles = st["cycles"].as_u64().unwrap();
        let d = st["difference"].as_f64().unwrap();
        if converged {
            assert!((2..=max).contains(&cycles) && d <= tol, "{st}");
            assert!(st["kinetic_energy_change"].as_f64().unwrap() <= 1e-3, "{st}");
        } else {
            assert!(cycles == 2 && d > tol, "{st}");
            let warned = s["warnings"].as_array().unwrap().iter().any(|w| w.as_str().unwrap_or("").contains("not periodic after 2 settling cycles"));
            assert!(warned, "{}", s["warnings"]);
        }
        // One recorded cycle after settling: about 334 rows at 2e-4 s.
        let t = Table::read(&out.join("results.csv"));
        assert!((300..375).contains(&t.rows.len()), "{} rows", t.rows.len());
        let theta = t.col("crank.theta");
        let span = theta.last().unwrap() - theta[0];
        assert!((span - 4.0 * std::f64::consts::PI).abs() < 0.05, "recorded span {span} rad");
    }
}

/// A figure the README quotes from a run, against the run. `digit` is the
/// value of the figure's last printed digit (10 for "5800 N", 0.1 for "35.0
/// bar"). Tolerance: half that digit (the README's rounding) plus 1e-4 of the
/// value, which covers a different platform's round-off moving the step
/// sequence (the run's own accuracy is coarser, and not what a pin checks: the
/// shipped coupled run is within 6e-4 of the explicit rtol 1e-5 run, README
/// "Benchmarks"). These are **regression pins** (the
/// values were read off this run to write the README): a physics change that
/// moves a figure beyond its printed rounding fails here and means a README
/// update. The independent checks of the same run are the energy balance
/// (conservation of energy), the hand checks (indicated work = torque x 4 pi,
/// friction torque = losses / 4 pi, IMEP = work / swept volume) and the unit
/// tests the inventory (docs/test-inventory.md) lists beside each figure.
#[track_caller]
fn pin(what: &str, value: f64, quoted: f64, digit: f64) {
    let tol = 0.5 * digit + 1e-4 * quoted.abs();
    assert!((value - quoted).abs() <= tol, "{what}: the run gives {value}, the README says {quoted} (tolerance {tol:e}); update the README if the physics changed");
}

/// A run of the shipped coupled scenario (adaptive settling, two recorded
/// cycles, the last one analysed by the report) with `--set` overrides.
struct Run {
    _dir: tempfile::TempDir,
    out: PathBuf,
    summary: serde_json::Value,
}

fn coupled_run(file: &str, sets: &[&str]) -> Run {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario_file(dir.path(), file, |t| t);
    let out = dir.path().join("out");
    let mut args = Vec::new();
    for s in sets {
        args.extend(["--set", s]);
    }
    let (code, log) = run_args(&sc, &out, &args);
    assert_eq!(code, 0, "{sets:?}: {log}");
    let summary = summary(&out);
    Run { _dir: dir, out, summary }
}

impl Run {
    fn e(&self) -> &serde_json::Value {
        &self.summary["engine"]
    }
    fn bearing(&self, i: usize, k: &str, sub: &str) -> f64 {
        self.e()["bearings"][i][k][sub].as_f64().unwrap()
    }
    fn film(&self, column: &str) -> f64 {
        self.e()["min_films"].as_array().unwrap().iter().find(|f| f["column"] == column).unwrap()["h_min_m"].as_f64().unwrap()
    }
    fn power(&self, instance: &str) -> (f64, f64) {
        let p = self.e()["power_loss"].as_array().unwrap().iter().find(|p| p["instance"] == instance).unwrap().clone();
        (p["mean_w"].as_f64().unwrap(), p["share"].as_f64().unwrap())
    }
    fn friction(&self, conjunction: &str) -> (f64, f64) {
        let f = self.e()["friction_coefficients"].as_array().unwrap().iter().find(|f| f["conjunction"] == conjunction).unwrap().clone();
        (f["min"].as_f64().unwrap(), f["max"].as_f64().unwrap())
    }
    /// The analysed (last recorded) cycle's rows of results.csv, with the cycle
    /// angle in degrees (0 = firing TDC, -360..360).
    fn last_cycle(&self) -> (Table, Vec<usize>, Vec<f64>) {
        let t = Table::read(&self.out.join("results.csv"));
        let w = &self.e()["window_time_s"];
        let (t0, t1) = (w[0].as_f64().unwrap(), w[1].as_f64().unwrap());
        let start = 0.5 * (t0 + t1); // two recorded cycles: the last is the second half
        let time = t.col("time");
        let rows: Vec<usize> = (0..time.len()).filter(|&k| time[k] >= start - 1e-9).collect();
        let ca = t.col("combustion.cycle_angle");
        let deg = rows.iter().map(|&k| (ca[k].to_degrees() + 360.0).rem_euclid(720.0) - 360.0).collect();
        (t, rows, deg)
    }
}

/// `column` in the last cycle at `angle` deg, linearly interpolated between samples.
fn at_angle(t: &Table, rows: &[usize], deg: &[f64], column: &str, angle: f64) -> f64 {
    let c = t.col(column);
    for w in 0..rows.len() - 1 {
        if deg[w] <= angle && angle <= deg[w + 1] {
            let f = (angle - deg[w]) / (deg[w + 1] - deg[w]);
            return c[rows[w]] + f * (c[rows[w + 1]] - c[rows[w]]);
        }
    }
    panic!("{angle} deg not in the last cycle");
}

#[test]
fn the_shipped_coupled_run_is_periodic_closes_its_energy_balance_and_matches_the_readme() {
    // The README's E6 table, its energy balance and its settling figures come from
    // this run (scenarios/e6_1800rpm_coupled.toml as shipped: adaptive settling, two
    // recorded cycles, the last one analysed).
    let r = coupled_run("e6_1800rpm_coupled.toml", &[]);
    let (s, e) = (&r.summary, r.e());
    eprintln!("{}", serde_json::to_string_pretty(e).unwrap());
    // Energy balance of each recorded cycle: indicated work = conjunction losses +
    // dynamometer + dKE + dPE to 5.7e-6 (conservation of energy; the crank train
    // integrates every input's power on its own steps), and periodic: |dKE| below
    // 0.1 % of the indicated work.
    let cycles = e["energy"]["cycles"].as_array().unwrap();
    assert_eq!(cycles.len(), 2, "{}", e["energy"]);
    for c in cycles {
        let w = c["indicated_work_j"].as_f64().unwrap();
        // Hand estimate: 37.1 N m x 4 pi = 466 J per cycle (the calibration target).
        assert!((w / (37.1 * 4.0 * std::f64::consts::PI) - 1.0).abs() < 5e-3, "indicated work {w} J");
        // Energy residual of each recorded cycle: measured 6.5e-4 and 8.8e-4 J of 466.4 J
        // (1.9e-6 of the indicated work); bound 3x that.
        assert!(c["residual_j"].as_f64().unwrap().abs() < 5.7e-6 * w, "{c}");
        assert!(c["kinetic_energy_change_j"].as_f64().unwrap().abs() < 1e-3 * w, "{c}");
    }
    assert!(e["warnings"].as_array().unwrap().is_empty(), "{}", e["warnings"]);
    // The operating point holds: 1800 rpm, and the friction torque is the one the
    // combustion calibration assumed (e6_data::combustion::FRICTION_TORQUE = 2.10 N m).
    let rpm = e["mean_speed_rpm"].as_f64().unwrap();
    assert!((rpm - 1800.0).abs() < 0.5, "{rpm} rpm");
    let tf = e["energy"]["mean_friction_torque_nm"].as_f64().unwrap();
    assert!((tf - 2.10).abs() < 0.03, "friction torque {tf} N m");
    // The same friction torque from the mean power losses (395 W / 188.5 rad/s):
    // two independent reductions of the run (time means of the units' power
    // outputs against the crank train's work integrals), equal to the 1e-2
    // left by the power outputs' sampling at 2e-4 s and the 0.5 % speed swing.
    let total = e["power_loss_total_w"].as_f64().unwrap();
    let omega = rpm * std::f64::consts::PI / 30.0;
    assert!((total / omega / tf - 1.0).abs() < 1e-2, "{total} W / {omega} rad/s vs {tf} N m");

    // README "What the E6 run gives" table: regression pins (see `pin`).
    let pg = &e["peak_gas_pressure_pa"];
    pin("peak gas pressure [bar]", pg["value"].as_f64().unwrap() / 1e5, 35.0, 0.1);
    pin("peak gas pressure angle [deg]", pg["angle_deg"].as_f64().unwrap(), 12.0, 0.1);
    let ti = e["indicated_torque_nm"].as_f64().unwrap();
    pin("indicated torque [N m]", ti, 37.1, 0.1);
    pin("brake torque [N m]", e["brake_torque_nm"].as_f64().unwrap(), 35.0, 0.1);
    pin("mean speed [rpm]", rpm, 1800.0, 0.1);
    pin("friction torque [N m]", tf, 2.10, 0.01);
    // IMEP = indicated work per cycle / swept volume (bore 76.2 mm, stroke 2 x 55.5625 mm,
    // docs/model.md section 2)
    let swept = std::f64::consts::PI / 4.0 * 0.0762f64.powi(2) * 2.0 * 0.0555625;
    pin("IMEP [bar]", ti * 4.0 * std::f64::consts::PI / swept / 1e5, 9.2, 0.1);
    pin("front bearing peak load [N]", r.bearing(0, "peak_load_n", "value"), 5800.0, 10.0);
    pin("front bearing peak angle [deg]", r.bearing(0, "peak_load_n", "angle_deg"), 12.5, 0.1);
    pin("rear bearing peak load [N]", r.bearing(1, "peak_load_n", "value"), 8040.0, 10.0);
    pin("rear bearing peak angle [deg]", r.bearing(1, "peak_load_n", "angle_deg"), 13.1, 0.1);
    for (i, lo, hi) in [(0, 0.31, 0.51), (1, 0.20, 0.50)] {
        pin("eccentricity ratio min", r.bearing(i, "eccentricity_ratio", "min"), lo, 0.01);
        pin("eccentricity ratio max", r.bearing(i, "eccentricity_ratio", "max"), hi, 0.01);
    }
    let side = &e["skirt"]["peak_side_force_n"];
    let side_angle = side["angle_deg"].as_f64().unwrap();
    pin("skirt peak side force [N]", side["value"].as_f64().unwrap(), 1040.0, 10.0);
    pin("skirt peak side force angle [deg]", side_angle, 37.5, 0.1);
    pin("skirt minimum film [um]", r.film("skirt.h_tt") * 1e6, 4.2, 0.1);
    let (f_lo, f_hi) = r.friction("skirt");
    pin("skirt friction coefficient min", f_lo, 0.0013, 0.0001);
    pin("skirt friction coefficient max", f_hi, 0.016, 0.001);
    pin("ring mean gap at firing TDC [um]", r.film("ring.h_min") * 1e6, 0.11, 0.01);
    let rp = &e["ring"]["peak_pressure_pa"];
    pin("ring peak film pressure [MPa]", rp["value"].as_f64().unwrap() / 1e6, 171.0, 1.0);
    pin("ring peak film pressure angle [deg]", rp["angle_deg"].as_f64().unwrap(), 6.0, 1.0);
    pin("ring friction power [W]", r.power("ring").0, 46.0, 1.0);
    pin("total friction power [W]", total, 395.0, 1.0);
    pin("bearings' share [%]", 100.0 * (r.power("bearing_front").1 + r.power("bearing_rear").1), 79.0, 1.0);
    pin("skirt's share [%]", 100.0 * r.power("skirt").1, 9.0, 1.0);
    pin("ring's share [%]", 100.0 * r.power("ring").1, 12.0, 1.0);
    // the units' bearing friction power, "155-158 W"
    pin("front bearing power [W]", r.power("bearing_front").0, 158.0, 1.0);
    pin("rear bearing power [W]", r.power("bearing_rear").0, 155.0, 1.0);
    let orders = e["crank_speed_orders"].as_array().unwrap();
    for (order, amp) in [(0.5, 0.33), (1.0, 0.20), (1.5, 0.11)] {
        let a = orders.iter().find(|o| o["order"].as_f64() == Some(order)).unwrap()["amplitude"].as_f64().unwrap();
        pin(&format!("crank speed order {order} [rad/s]"), a, amp, 0.01);
    }
    // ... and the strongest orders are 0.5 and 1 (the thesis's statement).
    let mut by_amp: Vec<(f64, f64)> = orders.iter().map(|o| (o["amplitude"].as_f64().unwrap(), o["order"].as_f64().unwrap())).collect();
    by_amp.sort_by(|a, b| b.0.partial_cmp(&a.0).unwrap());
    assert_eq!((by_amp[0].1, by_amp[1].1), (0.5, 1.0), "{by_amp:?}");
    // figures in the table's comments, from the last cycle's time series
    let (t, rows, deg) = r.last_cycle();
    pin("gas force at the side-force peak [kN]", at_angle(&t, &rows, &deg, "combustion.f_gas", side_angle) / 1e3, 10.4, 0.1);
    let burn = t.col("combustion.burn_fraction");
    let crossing = |x: f64| {
        let k = (0..rows.len() - 1).find(|&k| burn[rows[k]] < x && burn[rows[k + 1]] >= x).unwrap();
        let f = (x - burn[rows[k]]) / (burn[rows[k + 1]] - burn[rows[k]]);
        deg[k] + f * (deg[k + 1] - deg[k])
    };
    pin("10-90 % burn duration [deg]", crossing(0.9) - crossing(0.1), 83.0, 1.0);
    // the ring's radial load (tension + gas behind it = film + asperities) at +30 deg
    // and at the peak film pressure, and that load per metre of bore circumference
    pin("ring radial load at +30 deg [kN]", at_angle(&t, &rows, &deg, "ring.f_net", 30.0) / 1e3, 2.0, 0.1);
    let w_peak = at_angle(&t, &rows, &deg, "ring.f_net", rp["angle_deg"].as_f64().unwrap());
    pin("ring load at the peak pressure [kN]", w_peak / 1e3, 2.4, 0.1);
    // per metre of the ring's circumference (mean radius 37 mm, thesis Table 5.10), and
    // the Hertz line contact of the rigid 10 mm crown on the liner (Johnson, Contact
    // Mechanics, 1985, sec. 4.3: p0 = sqrt(w E* / (pi R)), half-width b = sqrt(4 w R / (pi E*));
    // E* of two steel surfaces, 200 GPa and nu 0.3, e6_data::ring)
    let w_line = w_peak / (2.0 * std::f64::consts::PI * 0.037);
    pin("ring line load at the peak pressure [kN/m]", w_line / 1e3, 10.2, 0.1);
    let e_star = 1.0 / (2.0 * (1.0 - 0.3f64.powi(2)) / 200e9);
    pin("Hertz pressure of the crown [MPa]", (w_line * e_star / (std::f64::consts::PI * 0.01)).sqrt() / 1e6, 190.0, 10.0);
    pin("Hertz band [um]", 2.0 * (4.0 * w_line * 0.01 / (std::f64::consts::PI * e_star)).sqrt() * 1e6, 70.0, 10.0);

    // README "Energy balance of a cycle": the last cycle's terms
    let last = &cycles[1];
    pin("indicated work [J]", last["indicated_work_j"].as_f64().unwrap(), 466.36, 0.01);
    let loss = |name: &str| last["losses"].as_array().unwrap().iter().find(|l| l["name"] == name).unwrap()["loss_j"].as_f64().unwrap();
    for (name, j) in [("bearing_front", 10.55), ("bearing_rear", 10.34), ("ring", 3.09), ("skirt", 2.47)] {
        pin(&format!("{name} loss [J]"), loss(name), j, 0.01);
    }
    pin("dynamometer [J]", last["dyno_work_j"].as_f64().unwrap(), 439.89, 0.01);
    pin("change of kinetic energy [J]", last["kinetic_energy_change_j"].as_f64().unwrap(), -0.005, 0.001);
    pin("residual [J]", last["residual_j"].as_f64().unwrap(), -0.001, 0.001);

    // README "Scenario files": the coupled E6 settles in 3 cycles, the last two
    // differing by 1.9e-3, the kinetic energy by 1.4e-5 of the gas work
    let st = &s["settling"];
    assert_eq!(st["converged"], true, "{st}");
    assert_eq!(st["cycles"].as_u64(), Some(3), "{st}");
    pin("settling difference", st["difference"].as_f64().unwrap(), 1.9e-3, 0.1e-3);
    pin("settling kinetic energy change", st["kinetic_energy_change"].as_f64().unwrap(), 1.4e-5, 0.1e-5);
}

#[test]
fn the_thesis_ring_model_run_gives_the_readme_column() {
    // README table, last column: the same run with the thesis's ring model.
    let r = coupled_run("e6_1800rpm_coupled.toml", &["ring.film_model=thesis", "ring.heat_source=thesis_eq_4_63", "ring.back_pressure=piston_speed"]);
    pin("ring minimum film, thesis model [um]", r.film("ring.h_min") * 1e6, 0.16, 0.01);
    pin("ring peak film pressure, thesis model [MPa]", r.e()["ring"]["peak_pressure_pa"]["value"].as_f64().unwrap() / 1e6, 859.0, 1.0);
    pin("ring friction power, thesis model [W]", r.power("ring").0, 21.0, 1.0);
    pin("bearings' share, thesis model [%]", 100.0 * (r.power("bearing_front").1 + r.power("bearing_rear").1), 85.0, 1.0);
    // the piston-speed rule leaves the ring its tension alone (65 N) at +30 deg
    let (t, rows, deg) = r.last_cycle();
    pin("ring radial load at +30 deg, thesis rule [N]", at_angle(&t, &rows, &deg, "ring.f_net", 30.0), 65.0, 1.0);
}

#[test]
fn the_flexible_crank_train_shares_the_load_as_the_readme_says() {
    // README "Flexible bodies": coupled, settled, two recorded cycles, flexible = true.
    let rigid = coupled_run("e6_1800rpm_coupled.toml", &[]);
    let flex = coupled_run("e6_1800rpm_coupled.toml", &["crank.flexible=true"]);
    pin("flexible front peak [N]", flex.bearing(0, "peak_load_n", "value"), 5905.0, 1.0);
    pin("flexible rear peak [N]", flex.bearing(1, "peak_load_n", "value"), 7876.0, 1.0);
    pin("rigid front peak [N]", rigid.bearing(0, "peak_load_n", "value"), 5797.0, 1.0);
    pin("rigid rear peak [N]", rigid.bearing(1, "peak_load_n", "value"), 8036.0, 1.0);
    assert_eq!(flex.summary["settling"]["cycles"].as_u64(), Some(5), "{}", flex.summary["settling"]);
    // bearing and skirt films within 1 %
    for c in ["bearing_front.h_min", "bearing_rear.h_min", "skirt.h_tt"] {
        let (a, b) = (flex.film(c), rigid.film(c));
        assert!((a / b - 1.0).abs() < 1e-2, "{c}: flexible {a} vs rigid {b}");
    }
}

#[test]
fn the_bearing_swap_gives_the_readme_figures() {
    // README "Swap a unit": scenarios/e6_finite_bearing.toml (explicit coupling, settled,
    // two recorded cycles) against the shipped short-bearing run. The finite-width
    // bearing carries less than the short-bearing approximation at L/D = 0.67 (unit
    // test journal_bearing_fd::tests::finite_width_carries_less_than_both_limits_at_the_e6_length),
    // so the journals run more eccentric on thinner films under the same loads.
    let short = coupled_run("e6_1800rpm_coupled.toml", &[]);
    let fd = coupled_run("e6_finite_bearing.toml", &[]);
    for (i, load) in [(0, 5790.0), (1, 8040.0)] {
        pin("finite-bearing peak load [N]", fd.bearing(i, "peak_load_n", "value"), load, 10.0);
    }
    for (i, eps_fd, eps_short) in [(0, 0.56, 0.51), (1, 0.56, 0.50)] {
        pin("finite-bearing eccentricity max", fd.bearing(i, "eccentricity_ratio", "max"), eps_fd, 0.01);
        pin("short-bearing eccentricity max", short.bearing(i, "eccentricity_ratio", "max"), eps_short, 0.01);
        assert!(fd.bearing(i, "eccentricity_ratio", "max") > short.bearing(i, "eccentricity_ratio", "max"));
    }
    for (c, h_fd, h_short) in [("bearing_front.h_min", 13.2, 14.8), ("bearing_rear.h_min", 13.2, 15.0)] {
        pin("finite-bearing minimum film [um]", fd.film(c) * 1e6, h_fd, 0.1);
        pin("short-bearing minimum film [um]", short.film(c) * 1e6, h_short, 0.1);
    }
    for (b, p_fd, p_short) in [("bearing_front", 161.0, 158.0), ("bearing_rear", 160.0, 155.0)] {
        pin("finite-bearing friction power [W]", fd.power(b).0, p_fd, 1.0);
        pin("short-bearing friction power [W]", short.power(b).0, p_short, 1.0);
    }
}

#[test]
fn the_big_end_run_carries_the_rod_force_and_gives_the_readme_table() {
    // README "The big-end bearing": scenarios/e6_1800rpm_big_end.toml as shipped
    // (interface-Jacobian coupling of three journal bearings and the skirt, settled, two
    // recorded cycles; about 1.2 s of run). One run, all assertions on it.
    let r = coupled_run("e6_1800rpm_big_end.toml", &[]);
    assert_eq!(r.e()["bearings"][2]["instance"], "bearing_big_end", "{}", r.e()["bearings"]);
    let (t, rows, deg) = r.last_cycle();
    // hand estimates (README): at the gas-exchange TDC the load is pure inertia, the
    // reciprocating mass (piston + rod share a/L) r w^2 (1 + lambda) plus the rod's rotating
    // share r w^2: 5461 N at 188.5 rad/s (a two-mass rod: within 2 %); at firing the peak
    // gas force less that inertia, 14.62 - 5.46 = 9.16 kN (the peak, 13.8 deg ATDC, where
    // the inertia is smaller: within 5 %). Measured: -1.1 % and +2.5 %. (The bearing's
    // load equal to the crank train's recovered rod force is no check: the same solve
    // gives both.)
    let load = |a: f64| at_angle(&t, &rows, &deg, "bearing_big_end.fx", a).hypot(at_angle(&t, &rows, &deg, "bearing_big_end.fy", a));
    assert!((load(358.0) / 5461.0 - 1.0).abs() < 0.02, "gas-exchange TDC load {}", load(358.0));
    let peak = r.bearing(2, "peak_load_n", "value");
    assert!((peak / 9160.0 - 1.0).abs() < 0.05, "peak big-end load {peak}");
    // the README's figures
    pin("big-end peak load [N]", peak, 9387.0, 1.0);
    pin("big-end peak load angle [deg]", r.bearing(2, "peak_load_n", "angle_deg"), 13.8, 0.1);
    pin("big-end eccentricity min", r.bearing(2, "eccentricity_ratio", "min"), 0.508, 0.001);
    pin("big-end eccentricity max", r.bearing(2, "eccentricity_ratio", "max"), 0.863, 0.001);
    pin("big-end minimum film [um]", r.film("bearing_big_end.h_min") * 1e6, 4.12, 0.01);
    let (p_be, share_be) = r.power("bearing_big_end");
    pin("big-end friction power [W]", p_be, 73.9, 0.1);
    pin("big-end share [%]", share_be * 100.0, 15.8, 0.1);
    for (b, p, share) in [("bearing_front", 157.7, 33.6), ("bearing_rear", 154.6, 33.0), ("skirt", 36.2, 7.7), ("ring", 46.4, 9.9)] {
        pin(&format!("{b} power [W]"), r.power(b).0, p, 0.1);
        pin(&format!("{b} share [%]"), r.power(b).1 * 100.0, share, 0.1);
    }
    // the main bearings and the piston hardly notice the big end (the rod force is the
    // same; the speed is held by the dynamometer): within 0.5 % of the shipped run's
    let front = r.bearing(0, "peak_load_n", "value");
    assert!((front / 5797.0 - 1.0).abs() < 5e-3, "front peak {front}");
    let periodic = r.e()["cycle_to_cycle"]["bearing_load"].as_f64().unwrap_or(f64::NAN);
    assert!(periodic < 0.02, "cycle to cycle {periodic}");
}

#[test]
fn the_design_studies_give_the_readme_tables() {
    // README "Design studies": each point is the shipped coupled scenario with one
    // --set (what `cosim sweep` runs per point).
    let offsets = [(0.0, 1042.0, 4.15, 36.17), (0.001, 1008.0, 4.36, 36.02), (0.002, 973.0, 4.58, 35.88), (0.003, 939.0, 4.82, 35.76), (0.004, 906.0, 5.07, 35.66)];
    let mut side = Vec::new();
    let mut torque = Vec::new();
    for (offset, f, h, w) in offsets {
        let r = coupled_run("e6_1800rpm_coupled.toml", &[&format!("crank.crank_offset={offset}")]);
        let fs = r.e()["skirt"]["peak_side_force_n"]["value"].as_f64().unwrap();
        pin(&format!("offset {offset}: peak side force [N]"), fs, f, 1.0);
        pin(&format!("offset {offset}: top thrust film [um]"), r.film("skirt.h_tt") * 1e6, h, 0.01);
        pin(&format!("offset {offset}: skirt power [W]"), r.power("skirt").0, w, 0.01);
        side.push(fs);
        torque.push(r.e()["indicated_torque_nm"].as_f64().unwrap());
    }
    // "lowers the side force 13 % at 4 mm", "the indicated torque falls by 1 N m at 4 mm"
    pin("side force reduction at 4 mm [%]", 100.0 * (1.0 - side[4] / side[0]), 13.0, 1.0);
    pin("indicated torque fall at 4 mm [N m]", torque[0] - torque[4], 1.0, 0.1);
    assert!(side.windows(2).all(|w| w[1] < w[0]), "{side:?}");
    let mut ring = Vec::new();
    for (height, power, rise, rise_thesis) in [(0.003, 46.4, 1.18, 6.63), (0.004, 55.5, 0.96, 6.67)] {
        let h = format!("ring.height={height}");
        let r = coupled_run("e6_1800rpm_coupled.toml", &[&h]);
        let t = coupled_run("e6_1800rpm_coupled.toml", &[&h, "ring.heat_source=thesis_eq_4_63"]);
        let dt = |r: &Run| r.e()["ring"]["max_temperature_rise_k"]["value"].as_f64().unwrap();
        pin(&format!("ring {height}: friction power [W]"), r.power("ring").0, power, 0.1);
        pin(&format!("ring {height}: temperature rise [K]"), dt(&r), rise, 0.01);
        pin(&format!("ring {height}: temperature rise, thesis heat source [K]"), dt(&t), rise_thesis, 0.01);
        ring.push((r.power("ring").0, dt(&r), dt(&t)));
    }
    // "the 4 mm ring dissipates 19 % more", "runs 0.2 K cooler", hotter with the thesis's source
    pin("4 mm ring extra dissipation [%]", 100.0 * (ring[1].0 / ring[0].0 - 1.0), 19.0, 1.0);
    pin("4 mm ring cooler by [K]", ring[0].1 - ring[1].1, 0.2, 0.1);
    assert!(ring[1].2 > ring[0].2, "{ring:?}");
}

#[test]
fn inadmissible_or_unphysical_parameters_are_refused_naming_them() {
    // Bad input is exit 2 with the parameter named, at instantiation, never a NaN
    // mid-run: an impossible rod inertia (0.045745 kg m^2 about the centre of mass
    // exceeds m a b = 0.0288), principal moments breaking the triangle inequality,
    // clearances and roughness that are not positive, an unknown model name.
    // The big end's (scenarios/e6_1800rpm_big_end.toml): a negative big-end clearance, and
    // a floating big end on a massless rod (its coordinates would carry no mass).
    let dir = tempfile::tempdir().unwrap();
    let coupled = scenario_file(dir.path(), "e6_1800rpm_coupled.toml", short);
    let big_end = scenario_file(dir.path(), "e6_1800rpm_big_end.toml", short);
    for (sc, set, name) in [
        (&big_end, "bearing_big_end.clearance=-3e-5", "clearance"),
        (&big_end, "crank.conrod_mass=0", "conrod_mass"),
    ]
    .into_iter()
    .chain(
        [
        ("crank.conrod_inertia=0.045745", "conrod_inertia"),
        ("crank.crankshaft_izz=0.6", "crankshaft_izz"),
        ("bearing_front.clearance=0", "clearance"),
        ("skirt.clearance=-1e-6", "clearance"),
        ("ring.sigma=0", "sigma"),
        ("ring.zeta_beta_sigma=-1", "zeta_beta_sigma"),
        ("ring.film_model=smooth", "film_model"),
        ("bearing_rear.viscosity=-0.01", "viscosity"),
        ("skirt.width=nan", "width"),
        ("crank.load_table_file=no_such_load.csv", "no_such_load.csv"),
        ]
        .map(|(set, name)| (&coupled, set, name)),
    ) {
        let out = dir.path().join(set.replace(['=', '.'], "_"));
        let (code, log) = run_args(sc, &out, &["--set", set, "--stop", "1e-4"]);
        assert_eq!(code, 2, "{set}: {log}");
        assert!(log.contains(&format!("`{name}`")) || log.contains(name), "{set}: {log}");
        // `cosim check` refuses it too (it instantiates and initializes the units).
        let o = cosim().arg("check").arg(sc).args(["--set", set]).output().unwrap();
        let check_log = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "check {set}: {check_log}");
        assert!(check_log.contains(name), "check {set}: {check_log}");
    }
}

/// A real SIGINT to a running E6 (the coupled scenario asked for 500
/// cycles): exit 130 (contract), `summary.json` `interrupted` with the time
/// and crank angle reached, and results.csv complete up to that time.
#[test]
fn sigint_to_a_running_engine_keeps_its_record() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario_file(dir.path(), "e6_1800rpm_coupled.toml", |t| t.replace("cycles = 2 ", "cycles = 500 "));
    let out = dir.path().join("out");
    let mut child = cosim().arg("run").arg(&s).arg("--out").arg(&out).stdout(std::process::Stdio::null()).stderr(std::process::Stdio::null()).spawn().unwrap();
    let t0 = std::time::Instant::now();
    // Rows reach the file at least once a second; wait for two.
    while std::fs::read_to_string(out.join("results.csv")).map(|s| s.lines().count()).unwrap_or(0) < 3 {
        assert!(child.try_wait().unwrap().is_none(), "the run ended before the signal");
        assert!(t0.elapsed().as_secs() < 300, "no results after 300 s");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    assert!(std::process::Command::new("kill").arg("-INT").arg(child.id().to_string()).status().unwrap().success());
    let code = child.wait().unwrap().code();
    assert_eq!(code, Some(130));
    let s = summary(&out);
    assert_eq!(s["status"], "interrupted");
    assert_eq!(s["interrupted_by"]["signal"], "SIGINT");
    let t = s["stop_time"].as_f64().unwrap();
    let angle = s["interrupted_by"]["crank_angle_deg"].as_f64().unwrap();
    // From -360 deg at 1800 rpm = 10800 deg/s: the angle reached is -360 deg plus
    // the time times that (the speed varies by a few % within a cycle).
    assert!(((angle + 360.0) / (10800.0 * t) - 1.0).abs() < 0.05, "angle {angle} deg at t = {t} s");
    let table = Table::read(&out.join("results.csv"));
    assert_eq!(table.rows.len() as u64, s["results"]["rows"].as_u64().unwrap());
    assert_eq!(*table.col("time").last().unwrap(), t);
}

/// One unsettled cycle of the coupled engine with the bearings, the skirt and
/// the ring swapped to their FMI 3.0 builds (none of them interpolates inputs,
/// so nothing differs but the FMI version): `results.csv` byte for byte the
/// FMI 2.0 run's, the same steps, and the couplings' directional derivatives
/// through `fmi3GetDirectionalDerivative`.
#[test]
fn the_coupled_engine_with_fmi3_film_units_equals_the_fmi2_run_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let fmi2 = scenario_file(dir.path(), "e6_1800rpm_coupled.toml", short);
    let d3 = dir.path().join("fmi3");
    std::fs::create_dir_all(&d3).unwrap();
    let swapped = ["journal_bearing", "piston_skirt", "ring_pack"];
    let fmi3 = scenario_file(&d3, "e6_1800rpm_coupled.toml", |t| {
        let mut t = short(t);
        for u in swapped {
            let (from, to) = (fmu_dir().join(format!("{u}.fmu")), fmu3(u));
            assert!(t.contains(&from.display().to_string()), "{u} is in the scenario");
            t = t.replace(&from.display().to_string(), &to.display().to_string());
        }
        t
    });
    let (o2, o3) = (dir.path().join("out2"), dir.path().join("out3"));
    let (code, log) = run(&fmi2, &o2);
    assert_eq!(code, 0, "{log}");
    let (code, log) = run(&fmi3, &o3);
    assert_eq!(code, 0, "{log}");
    let (s2, s3) = (summary(&o2), summary(&o3));
    assert_eq!((&s2["macro_steps"], &s2["rejected_steps"]), (&s3["macro_steps"], &s3["rejected_steps"]));
    let (r2, r3) = (std::fs::read_to_string(o2.join("results.csv")).unwrap(), std::fs::read_to_string(o3.join("results.csv")).unwrap());
    assert!(r2.lines().count() > 100);
    assert!(r2 == r3, "results.csv differs between the FMI 2.0 and the FMI 3.0 film units");
    let calls = &s3["instances"]["bearing_front"]["calls"];
    assert!(calls["fmi3GetDirectionalDerivative"].as_u64().unwrap_or(0) > 0, "{calls}");
    assert!(calls["fmi3DoStep"].as_u64().unwrap_or(0) > 0 && calls.get("fmi2DoStep").is_none(), "{calls}");
}

/// `scenarios/e6_1800rpm_fmi3.toml` (every unit an FMI 3.0 FMU), with its FMUs
/// and `edit` applied, and the FMI 2.0 coupled scenario edited alike.
fn fmi2_and_fmi3_scenarios(dir: &Path, edit: impl Fn(String) -> String) -> (PathBuf, PathBuf) {
    let d3 = dir.join("fmi3");
    std::fs::create_dir_all(&d3).unwrap();
    for u in ["combustion", "crank_train", "journal_bearing", "piston_skirt", "ring_pack"] {
        fmu3(u);
    }
    let fmi2 = scenario_file(dir, "e6_1800rpm_coupled.toml", &edit);
    let fmi3 = scenario_file(&d3, "e6_1800rpm_fmi3.toml", |t| {
        let t = t.replace("\"../dist-fmi3/", &format!("\"{}/", fmu3_dir().display()));
        assert!(!t.contains(&format!("\"{}/", fmu_dir().display())), "every unit of the FMI 3.0 scenario is FMI 3.0");
        edit(t)
    });
    // The two files differ only in their FMU paths (and the header comment).
    let body = |p: &Path| -> Vec<String> {
        std::fs::read_to_string(p).unwrap().lines().filter(|l| !l.starts_with('#') && !l.starts_with("fmu =")).map(str::to_string).collect()
    };
    assert_eq!(body(&fmi2), body(&fmi3), "e6_1800rpm_fmi3.toml is e6_1800rpm_coupled.toml with other FMUs");
    (fmi2, fmi3)
}

/// Every unit FMI 3.0: at a fixed step (2 ms of the coupled engine at 2 us,
/// quadratic extrapolation) `results.csv` equals the FMI 2.0 run's to
/// rounding, 1e-12 relative: the crank train's inputs, sampled at t + h/2 and
/// t + h in intermediate update mode, give it the input derivatives the FMI 2.0
/// master passes (the quadratic through three samples is the master's
/// polynomial of degree 2). Under error control (one unsettled cycle, the
/// shipped tolerance rtol 1e-4, rejections rolled back) the same steps are
/// taken and rejected, and the answers agree to rounding carried through the
/// cycle, bounded as the fixed-step run is, 1e-12 relative. Rounding noise is not
/// a figure to pin at 3x: the same comparison measured eccentricities 2.6e-16,
/// 5.6e-16 and 2.6e-15 and friction powers 5.9e-16, 4.4e-15 and 3.7e-15 as the
/// ring's film balance and the skirt's asperity integrals changed their last
/// digits (cycle extremes and means of thousands of samples, each off by about
/// an ulp, wander by tens of ulp); minimum films 2.6e-13. What the test guards,
/// FMI 3.0's input derivatives and rollback doing what FMI 2.0's do, would show
/// as differences of the coupling error, 1e-6 and more.
#[test]
fn the_coupled_engine_with_every_unit_fmi3_equals_the_fmi2_run() {
    let dir = tempfile::tempdir().unwrap();
    let fixed = |t: String| -> String {
        let t = short(t).replacen("rtol = 1e-4", "", 1).replace("atol = 1e-9", "").replace("on_jump = \"min_step\"", "");
        let t: Vec<&str> = t.lines().filter(|l| !["min_step", "max_step", "cycles", "settle_cycles"].iter().any(|k| l.starts_with(k))).collect();
        let t = t.join("\n").replacen("[simulation]\n", "[simulation]\nstop_time = 0.002\n", 1);
        // atol_for needs error control: dropped with it.
        let start = t.find("[algorithm.atol_for]").unwrap();
        let end = start + t[start..].find("\n\n").unwrap();
        format!("{}{}", &t[..start], &t[end..])
    };
    let (f2, f3) = fmi2_and_fmi3_scenarios(&dir.path().join("fixed"), fixed);
    let (o2, o3) = (dir.path().join("fixed2"), dir.path().join("fixed3"));
    for (s, o) in [(&f2, &o2), (&f3, &o3)] {
        let (code, log) = run(s, o);
        assert_eq!(code, 0, "{log}");
    }
    let (a, b) = (Table::read(&o2.join("results.csv")), Table::read(&o3.join("results.csv")));
    assert_eq!(a.columns, b.columns);
    assert_eq!(a.rows.len(), 11); // 0..2 ms on the scenario's 2e-4 s output grid
    for (ra, rb) in a.rows.iter().zip(&b.rows) {
        for ((c, x), y) in a.columns.iter().zip(ra).zip(rb) {
            assert!((x - y).abs() <= 1e-12 * x.abs().max(y.abs()) + 1e-300, "{c}: {x} (FMI 2.0) vs {y} (FMI 3.0)");
        }
    }
    let calls = &summary(&o3)["instances"]["crank"]["calls"];
    assert!(calls["fmi3IntermediateUpdate"].as_u64().unwrap_or(0) > 900, "{calls}");

    let (s2, s3) = fmi2_and_fmi3_scenarios(&dir.path().join("controlled"), short);
    let (o2, o3) = (dir.path().join("controlled2"), dir.path().join("controlled3"));
    for (s, o) in [(&s2, &o2), (&s3, &o3)] {
        let (code, log) = run(s, o);
        assert_eq!(code, 0, "{log}");
    }
    let (sum2, sum3) = (summary(&o2), summary(&o3));
    assert_eq!((&sum2["macro_steps"], &sum2["rejected_steps"]), (&sum3["macro_steps"], &sum3["rejected_steps"]));
    assert!(sum3["rejected_steps"].as_u64().unwrap() > 0, "the comparison needs rollbacks");
    let (e2, e3) = (&sum2["engine"], &sum3["engine"]);
    let close = |what: &str, x: f64, y: f64, tol: f64| {
        eprintln!("{what}: relative difference {:.2e} (bound {tol:e})", (x - y).abs() / x.abs());
        assert!((x - y).abs() <= tol * x.abs(), "{what}: {x} (FMI 2.0) vs {y} (FMI 3.0), tolerance {tol}");
    };
    for k in 0..2 {
        let (b2, b3) = (&e2["bearings"][k], &e3["bearings"][k]);
        close("peak bearing load", b2["peak_load_n"]["value"].as_f64().unwrap(), b3["peak_load_n"]["value"].as_f64().unwrap(), 1e-12);
        close("eccentricity", b2["eccentricity_ratio"]["max"].as_f64().unwrap(), b3["eccentricity_ratio"]["max"].as_f64().unwrap(), 1e-12);
    }
    let films = |e: &serde_json::Value| -> Vec<f64> { e["min_films"].as_array().unwrap().iter().map(|f| f["h_min_m"].as_f64().unwrap()).collect() };
    for (x, y) in films(e2).iter().zip(films(e3)) {
        close("minimum film", *x, y, 1e-12);
    }
    close("friction power", e2["power_loss_total_w"].as_f64().unwrap(), e3["power_loss_total_w"].as_f64().unwrap(), 1e-12);
}

/// The E6 with both parts beyond the thesis (`scenarios/e6_1800rpm_big_end_ring_pack.toml`:
/// the floating big end on its bearing and the three-ring pack), one unsettled
/// cycle: it runs; the energy balance of the cycle closes to 3.2e-6 of the
/// indicated work (conservation of energy: the big end's and every ring's
/// losses are in the crank train's work integrals); the friction power is
/// shared by the three bearings, the skirt and the pack, the report's mean
/// powers are those of the power columns and the pack's is its friction force
/// times the piston speed (both computed here from results.csv); the big end carries the largest
/// peak load of the three bearings (it takes the whole gas force; a main
/// bearing shares it with the other).
#[test]
fn the_big_end_and_the_three_ring_pack_run_together() {
    fmu("ring_pack3");
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario_file(dir.path(), "e6_1800rpm_big_end_ring_pack.toml", short);
    let out = dir.path().join("out");
    let (code, log) = run(&sc, &out);
    assert_eq!(code, 0, "{log}");
    let s = summary(&out);
    let e = &s["engine"];
    eprintln!("{}", serde_json::to_string_pretty(&e["power_loss"]).unwrap());
    let c = &e["energy"]["cycles"][0];
    let w = c["indicated_work_j"].as_f64().unwrap();
    eprintln!("energy residual {} J of {w} J", c["residual_j"]);
    // Measured: 7.2e-4 J of 466.6 J (1.5e-6 of the indicated work; 5.0e-4 J
    // before the big end got its own 1 N atol); bound 3.2e-6, about twice that.
    assert!(c["residual_j"].as_f64().unwrap().abs() < 3.2e-6 * w, "{c}");
    let shares: Vec<(String, f64, f64)> = e["power_loss"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p["instance"].as_str().unwrap().to_string(), p["mean_w"].as_f64().unwrap(), p["share"].as_f64().unwrap()))
        .collect();
    let names: Vec<&str> = shares.iter().map(|(n, _, _)| n.as_str()).collect();
    for n in ["bearing_front", "bearing_rear", "bearing_big_end", "skirt", "ring"] {
        assert!(names.contains(&n), "{n} missing from {names:?}");
    }
    let peak = |k: usize| e["bearings"][k]["peak_load_n"]["value"].as_f64().unwrap();
    assert_eq!(e["bearings"][2]["instance"], "bearing_big_end");
    assert!(peak(2) > peak(0) && peak(2) > peak(1), "big end {} N, mains {} / {} N", peak(2), peak(0), peak(1));
    // The report's mean powers against the test's own trapezoidal means of the
    // power columns (one recorded cycle, no settling: every row is in it), and
    // the pack's power against its friction force times the piston speed (what
    // the crank train's work integral sees), both computed here from results.csv.
    let t = Table::read(&out.join("results.csv"));
    let time = t.col("time");
    let mean = |v: &[f64]| {
        (1..v.len()).map(|k| 0.5 * (v[k - 1] + v[k]) * (time[k] - time[k - 1])).sum::<f64>() / (time[time.len() - 1] - time[0])
    };
    for (name, mean_w, _) in &shares {
        let ours = mean(&t.col(&format!("{name}.power_loss")));
        eprintln!("{name}: report {mean_w} W, trapezoid {ours} W, relative {:e}", (mean_w - ours).abs() / ours);
        assert!((mean_w - ours).abs() <= MEAN_POWER_REL * ours, "{name}: report {mean_w} W, trapezoid of results.csv {ours} W");
    }
    let (friction, speed) = (t.col("ring.friction"), t.col("crank.piston_v"));
    let fv = mean(&friction.iter().zip(&speed).map(|(f, v)| -f * v).collect::<Vec<_>>());
    let pack = mean(&t.col("ring.power_loss"));
    assert!((pack - fv).abs() <= 1e-9 * fv, "ring pack: power_loss {pack} W, friction x piston speed {fv} W");
}

/// The report's cycle-mean friction power against a trapezoid of the same
/// column by the test (the report places the cycle by crank angle): measured
/// 8.6e-9 (front main) to 2.5e-6 (skirt, ring pack) relative since the big end
/// got its own atol (before: 2.5e-9 to 7.2e-7, at a bound of 2.2e-6).
const MEAN_POWER_REL: f64 = 7.5e-6;

#[test]
fn the_coupled_finite_width_bearings_give_the_explicit_engine() {
    // scenarios/e6_1800rpm_coupled_fd.toml (interface-Jacobian coupling, the
    // finite-width unit's frozen-cavitation-set Jacobian) against the explicit
    // finite-bearing scenario e6_finite_bearing.toml, one unsettled cycle each
    // from the same start: the criteria of the short-bearing comparison above
    // (peak bearing loads and eccentricities within 0.5 %, minimum films within 1 %).
    let dir = tempfile::tempdir().unwrap();
    let coupled = scenario_file(dir.path(), "e6_1800rpm_coupled_fd.toml", short);
    let explicit = scenario_file(dir.path(), "e6_finite_bearing.toml", short);
    let (out_c, out_e) = (dir.path().join("out_c"), dir.path().join("out_e"));
    let (code, log) = run(&coupled, &out_c);
    assert_eq!(code, 0, "{log}");
    let (code, log) = run(&explicit, &out_e);
    assert_eq!(code, 0, "{log}");
    let (sc, se) = (summary(&out_c), summary(&out_e));
    let steps = |s: &serde_json::Value| s["macro_steps"].as_f64().unwrap();
    eprintln!("macro steps: explicit {}, coupled {}", steps(&se), steps(&sc));
    assert!(steps(&sc) * 10.0 < steps(&se), "explicit {} vs coupled {} macro steps", steps(&se), steps(&sc));
    assert_same_engine(&out_c, &out_e);
}
