//! The E6 engine end to end: the shipped scenarios run by `cosim` over the
//! exported FMUs. The coupled scenario as shipped (settled, two recorded
//! cycles): its energy balance closes, it is periodic, and its answers sit
//! where the README's table says (the thesis's ranges, or the documented
//! departures). Shortened to one unsettled cycle: finite outputs everywhere,
//! a run that fails mid-cycle still writes results and says where, bad
//! parameters are refused naming the parameter.

use e2e_tests::{cosim_bin, fmu, fmu_dir, workspace, Table};
use std::path::{Path, PathBuf};
use std::process::Command;

const UNITS: [&str; 6] = ["combustion", "crank_train", "journal_bearing", "piston_skirt", "ring_pack", "test_faulty"];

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
    let o = Command::new(cosim_bin()).arg("run").arg(scenario).arg("--out").arg(out).args(extra).output().unwrap();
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
    // Main bearings: the thesis reports peaks of about 6000 N (front) and 7500 N
    // (flywheel end), eccentricity ratio 0.09-0.6; accept the same order of magnitude.
    for b in ["bearing_front", "bearing_rear"] {
        let peak = t.col(&format!("{b}.fx")).iter().zip(t.col(&format!("{b}.fy"))).map(|(x, y)| x.hypot(y)).fold(0.0, f64::max);
        assert!((2e3..2e4).contains(&peak), "{b} peak load {peak}");
        let eps = t.col(&format!("{b}.eccentricity_ratio")).iter().cloned().fold(0.0, f64::max);
        assert!(eps > 0.05 && eps < 0.95, "{b} max eccentricity ratio {eps}");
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
    // Issue 10: the shipped coupled scenario against the same scenario without its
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
    let (ec, ee) = (&sc["engine"], &se["engine"]);
    for b in 0..2 {
        let (bc, be) = (&ec["bearings"][b], &ee["bearings"][b]);
        let rel = |k: &str, sub: &str| {
            let (c, e) = (bc[k][sub].as_f64().unwrap(), be[k][sub].as_f64().unwrap());
            (c - e).abs() / e.abs()
        };
        assert!(rel("peak_load_n", "value") < 5e-3, "{}: peak load {} vs {}", be["instance"], bc["peak_load_n"], be["peak_load_n"]);
        assert!(rel("eccentricity_ratio", "max") < 5e-3, "{}: eps {} vs {}", be["instance"], bc["eccentricity_ratio"], be["eccentricity_ratio"]);
    }
    let (tc, te) = (Table::read(&out_c.join("results.csv")), Table::read(&out_e.join("results.csv")));
    for c in ["bearing_front.h_min", "bearing_rear.h_min", "skirt.h_min"] {
        let min = |t: &Table| t.col(c).iter().cloned().fold(f64::INFINITY, f64::min);
        let (a, b) = (min(&tc), min(&te));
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
        // One recorded cycle after settling: about 667 rows at 1e-4 s.
        let t = Table::read(&out.join("results.csv"));
        assert!((600..750).contains(&t.rows.len()), "{} rows", t.rows.len());
        let theta = t.col("crank.theta");
        let span = theta.last().unwrap() - theta[0];
        assert!((span - 4.0 * std::f64::consts::PI).abs() < 0.05, "recorded span {span} rad");
    }
}

#[test]
fn the_shipped_coupled_run_is_periodic_closes_its_energy_balance_and_matches_the_readme() {
    // The README's E6 table comes from this run (scenarios/e6_1800rpm_coupled.toml as
    // shipped: adaptive settling, two recorded cycles, the last one analysed).
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario_file(dir.path(), "e6_1800rpm_coupled.toml", |t| t);
    let out = dir.path().join("out");
    let (code, log) = run(&sc, &out);
    assert_eq!(code, 0, "{log}");
    let s = summary(&out);
    let e = &s["engine"];
    eprintln!("{}", serde_json::to_string_pretty(e).unwrap());
    // Energy balance of each recorded cycle: indicated work = conjunction losses +
    // dynamometer + dKE + dPE to 0.1 % (conservation of energy; the crank train
    // integrates every input's power on its own steps), and periodic: |dKE| below
    // 0.1 % of the indicated work.
    let cycles = e["energy"]["cycles"].as_array().unwrap();
    assert_eq!(cycles.len(), 2, "{}", e["energy"]);
    for c in cycles {
        let w = c["indicated_work_j"].as_f64().unwrap();
        // Hand estimate: 37.1 N m x 4 pi = 466 J per cycle (the calibration target).
        assert!((w / (37.1 * 4.0 * std::f64::consts::PI) - 1.0).abs() < 5e-3, "indicated work {w} J");
        assert!(c["residual_j"].as_f64().unwrap().abs() < 1e-3 * w, "{c}");
        assert!(c["kinetic_energy_change_j"].as_f64().unwrap().abs() < 1e-3 * w, "{c}");
    }
    assert!(e["warnings"].as_array().unwrap().is_empty(), "{}", e["warnings"]);
    // The operating point holds: 1800 rpm, and the friction torque is the one the
    // combustion calibration assumed (e6_data::combustion::FRICTION_TORQUE = 2.10 N m).
    let rpm = e["mean_speed_rpm"].as_f64().unwrap();
    assert!((rpm - 1800.0).abs() < 0.5, "{rpm} rpm");
    let tf = e["energy"]["mean_friction_torque_nm"].as_f64().unwrap();
    assert!((tf - 2.10).abs() < 0.03, "friction torque {tf} N m");
    // The README table (rounded values; 1 % where it quotes three figures).
    let near = |v: f64, x: f64, rel: f64| (v - x).abs() <= rel * x.abs();
    let b = |i: usize, k: &str| e["bearings"][i][k]["value"].as_f64().unwrap();
    assert!(near(b(0, "peak_load_n"), 5800.0, 0.01), "front peak {}", b(0, "peak_load_n"));
    assert!(near(b(1, "peak_load_n"), 8030.0, 0.01), "rear peak {}", b(1, "peak_load_n"));
    let p = e["peak_gas_pressure_pa"]["value"].as_f64().unwrap();
    assert!(near(p, 35e5, 0.005), "peak pressure {p}");
    let side = e["skirt"]["peak_side_force_n"]["value"].as_f64().unwrap();
    assert!(near(side, 1040.0, 0.01), "side force {side}");
    let film = |c: &str| e["min_films"].as_array().unwrap().iter().find(|f| f["column"] == c).unwrap()["h_min_m"].as_f64().unwrap();
    assert!(near(film("skirt.h_tt"), 4.16e-6, 0.01), "skirt film {}", film("skirt.h_tt"));
    // The ring's mean gap is never negative (the average flow model), and small at firing TDC.
    let ring = film("ring.h_min");
    assert!(ring > 0.0 && ring < 0.3e-6, "ring mean gap {ring}");
}

#[test]
fn inadmissible_or_unphysical_parameters_are_refused_naming_them() {
    // Bad input is exit 2 with the parameter named, at instantiation, never a NaN
    // mid-run: an impossible rod inertia (0.045745 kg m^2 about the centre of mass
    // exceeds m a b = 0.0288), principal moments breaking the triangle inequality,
    // clearances and roughness that are not positive, an unknown model name.
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario_file(dir.path(), "e6_1800rpm_coupled.toml", short);
    for (set, name) in [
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
    ] {
        let out = dir.path().join(name);
        let (code, log) = run_args(&sc, &out, &["--set", set, "--stop", "1e-4"]);
        assert_eq!(code, 2, "{set}: {log}");
        assert!(log.contains(&format!("`{name}`")) || log.contains(name), "{set}: {log}");
        // `cosim check` refuses it too (it instantiates and initializes the units).
        let o = Command::new(cosim_bin()).arg("check").arg(&sc).args(["--set", set]).output().unwrap();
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
    let mut child = Command::new(cosim_bin()).arg("run").arg(&s).arg("--out").arg(&out).stdout(std::process::Stdio::null()).stderr(std::process::Stdio::null()).spawn().unwrap();
    let t0 = std::time::Instant::now();
    // Rows reach the file at least once a second; wait for two.
    while std::fs::read_to_string(out.join("results.csv")).map(|s| s.lines().count()).unwrap_or(0) < 3 {
        assert!(child.try_wait().unwrap().is_none(), "the run ended before the signal");
        assert!(t0.elapsed().as_secs() < 300, "no results after 300 s");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    assert!(Command::new("kill").arg("-INT").arg(child.id().to_string()).status().unwrap().success());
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
