//! The inline-4 of E6 cylinders end to end: `scenarios/i4_1800rpm.toml` as shipped
//! (settled, two recorded cycles) over the exported FMUs, against hand checks of the
//! balance of a flat-plane inline-4, against the single-cylinder E6 run at the same
//! operating point, and against conservation of energy; the scenario with one
//! main bearing swapped for the finite-width unit by its one `fmu =` line; and
//! `scenarios/i4_1800rpm_damper.toml` (the same engine with a tuned torsional damper)
//! against Den Hartog's two-degree-of-freedom absorber and the twist's energy balance; and
//! `scenarios/i4_1800rpm_big_end.toml` (floating big ends on four big-end bearings) against
//! the slider crank's rod force, the ideal-big-end run's main-bearing loads, the energy
//! balance and Petroff's friction power.

use e2e_tests::{cosim, fmu, fmu_dir, workspace, Table};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const UNITS: [&str; 6] = ["combustion", "crank_train", "crank_train_inline", "journal_bearing", "journal_bearing_fd", "piston_skirt"];

/// `scenarios/<file>` with FMU and table paths made absolute, `edit` applied.
fn scenario_file(dir: &Path, file: &str, edit: impl Fn(String) -> String) -> PathBuf {
    for u in UNITS.into_iter().chain(["ring_pack"]) {
        fmu(u);
    }
    let text = std::fs::read_to_string(workspace().join("scenarios").join(file)).unwrap();
    let text = text.replace("\"../dist/", &format!("\"{}/", fmu_dir().display()));
    let text = ["e6_dyno_load.csv", "i4_dyno_load.csv"].iter().fold(text, |t, csv| t.replace(&format!("\"{csv}\""), &format!("\"{}\"", workspace().join("scenarios").join(csv).display())));
    let path = dir.join(file);
    std::fs::write(&path, edit(text)).unwrap();
    path
}

fn run(scenario: &Path, out: &Path, extra: &[&str]) -> (i32, String) {
    let o = cosim().arg("run").arg(scenario).arg("--out").arg(out).args(extra).output().unwrap();
    (o.status.code().unwrap_or(-1), format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr)))
}

/// `scenarios/<file>` as shipped with the `cosim run` arguments `extra`, into a kept
/// temporary folder: `(results, summary)`; a failed run fails the test, with its log.
fn shipped_run(file: &str, extra: &[&str]) -> (Table, serde_json::Value) {
    let dir = tempfile::tempdir().unwrap().keep();
    let sc = scenario_file(&dir, file, |t| t);
    let (code, log) = run(&sc, &dir.join("out"), extra);
    assert_eq!(code, 0, "{file} {extra:?}: {log}");
    let summary = serde_json::from_str(&std::fs::read_to_string(dir.join("out/summary.json")).unwrap()).unwrap();
    (Table::read(&dir.join("out/results.csv")), summary)
}

/// The shipped inline-4 and the shipped coupled E6 run once per test process:
/// `(i4 results, i4 summary, E6 summary)`.
fn runs() -> &'static (Table, serde_json::Value, serde_json::Value) {
    static RUNS: OnceLock<(Table, serde_json::Value, serde_json::Value)> = OnceLock::new();
    RUNS.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap().keep();
        let mut summaries = Vec::new();
        for (file, out) in [("i4_1800rpm.toml", "i4"), ("e6_1800rpm_coupled.toml", "e6")] {
            let sc = scenario_file(&dir, file, |t| t);
            let (code, log) = run(&sc, &dir.join(out), &[]);
            assert_eq!(code, 0, "{file}: {log}");
            summaries.push(serde_json::from_str::<serde_json::Value>(&std::fs::read_to_string(dir.join(out).join("summary.json")).unwrap()).unwrap());
        }
        let t = Table::read(&dir.join("i4/results.csv"));
        let e6 = summaries.pop().unwrap();
        (t, summaries.pop().unwrap(), e6)
    })
}

/// Amplitude of engine order `k` (per revolution) of `f` over the last recorded cycle
/// (720 deg), by the trapezoidal rule in the crank angle.
fn order(t: &Table, name: &str, k: f64) -> f64 {
    let th = t.col("crank.theta");
    let f = t.col(name);
    let end = th[th.len() - 1];
    let i0 = th.iter().position(|&x| x >= end - 4.0 * std::f64::consts::PI).unwrap();
    let (mut re, mut im) = (0.0, 0.0);
    for i in i0..th.len() - 1 {
        let d = 0.5 * (th[i + 1] - th[i]);
        for j in [i, i + 1] {
            re += d * f[j] * (k * th[j]).cos();
            im += d * f[j] * (k * th[j]).sin();
        }
    }
    re.hypot(im) / (2.0 * std::f64::consts::PI)
}

/// Time mean of `name` over the last recorded cycle (720 deg), by the trapezoidal rule.
fn cycle_mean(t: &Table, name: &str) -> f64 {
    cycle_mean_of(t, &t.col(name))
}

/// [`cycle_mean`] of a signal `y` sampled at the run's output points.
fn cycle_mean_of(t: &Table, y: &[f64]) -> f64 {
    let time = t.col("time");
    let th = t.col("crank.theta");
    let i0 = th.iter().position(|&x| x >= th[th.len() - 1] - 4.0 * std::f64::consts::PI).unwrap();
    (i0..time.len() - 1).map(|i| 0.5 * (y[i] + y[i + 1]) * (time[i + 1] - time[i])).sum::<f64>() / (time[time.len() - 1] - time[i0])
}

#[test]
fn the_inline_4_balances_as_the_hand_checks_say() {
    // Hand checks of the flat-plane inline-4 (textbook balance, Heywood sec. 2.2;
    // Taylor vol. 2 ch. 8), with the E6's parts (e6_data): reciprocating mass
    // m_rec = m_piston + m_rod a / L = 0.45 + 2.01 x 105.5 / 241.3 = 1.329 kg, crank
    // radius r = 55.5625 mm, lambda = r / L = 0.2303.
    let (t, _, _) = runs();
    let w = {
        let om = t.col("crank.omega");
        om.iter().sum::<f64>() / om.len() as f64
    };
    let (mp, mr, a, l, r): (f64, f64, f64, f64, f64) = (0.45, 2.01, 0.1055, 0.2413, 0.111125 / 2.0);
    let m_rec = mp + mr * a / l;
    let lambda = r / l;
    // one cylinder's first order: reciprocating, rotating rod share and the crank's
    // counterweight unbalance (14.96 kg at -6.8037 mm) at r w^2: 1,240 N at 1800 rpm
    let single_first = (m_rec * r + mr * (1.0 - a / l) * r + 14.96 * -6.8037e-3).abs() * w * w;
    // first order cancels: the issue asks below 2 % of four single cylinders'; measured
    // 0.18 % (9.1 N: the crank floating in its films and the pistons' secondary motion):
    // bound 0.6 %
    let first = order(t, "crank.shaking_fy", 1.0);
    assert!(first < 6e-3 * 4.0 * single_first, "first order {first} N against 4 x {single_first} N");
    // second order adds up: 4 m_rec r w^2 lambda (2,417 N at the run's 1800.1 rpm);
    // measured 1.31 % above it, the lambda^2 / 4 term of the exact slider crank
    // (1.33 %): bound 4 %, and against 4 m_rec r w^2 lambda (1 + lambda^2 / 4) measured
    // 1.8e-4: bound 6e-4
    let second = order(t, "crank.shaking_fy", 2.0);
    let hand = 4.0 * m_rec * r * w * w * lambda;
    assert!((second / hand - 1.0).abs() < 0.04, "second order {second} N against {hand} N");
    assert!((second / (hand * (1.0 + lambda * lambda / 4.0)) - 1.0).abs() < 6e-4, "second order {second} N against {hand} N (1 + lambda^2/4)");
    assert!((2350.0..2450.0).contains(&hand), "{hand}");
}

#[test]
fn four_cylinders_deliver_four_times_the_e6_torque_and_close_the_energy_balance() {
    let (_, s, e6) = runs();
    // the mean indicated torque is four times the single cylinder's at the same
    // operating point (the coupled E6 run, 37.11 N m): measured 8.5e-5 off, bound 2.6e-4
    // (the issue asks 1 %)
    let ti = s["engine"]["indicated_torque_nm"].as_f64().unwrap();
    let t1 = e6["engine"]["indicated_torque_nm"].as_f64().unwrap();
    assert!((ti / (4.0 * t1) - 1.0).abs() < 2.6e-4, "{ti} N m against 4 x {t1} N m");
    // conservation of energy per recorded cycle: indicated work = losses + dynamometer
    // + change of kinetic and potential energy; residual measured 3.2e-6 of the
    // indicated work (the issue asks 0.1 %): bound 1e-5
    let cycles = s["engine"]["energy"]["cycles"].as_array().unwrap();
    assert_eq!(cycles.len(), 2, "{}", s["engine"]["energy"]);
    for c in cycles {
        let w = c["indicated_work_j"].as_f64().unwrap();
        let res = c["residual_j"].as_f64().unwrap();
        assert!(res.abs() < 1e-5 * w, "{c}");
    }
    // the run settled (periodic orbit)
    assert_eq!(s["settling"]["converged"], true, "{}", s["settling"]);
}

#[test]
fn the_main_bearings_carry_the_weight_and_the_mean_gas_forces() {
    // statics of the throws over a periodic cycle (the inertia forces average out):
    // the mean vertical bearing forces on the journals sum to the weight of the moving
    // parts (four E6 crankshafts, rods and pistons and the flywheel, e6_data: 154.9 kg)
    // plus the mean gas forces less the mean axial frictions; measured 4.4e-4 off
    // (9,291 N; the trapezoidal means on the 2e-4 s grid): bound 1.3e-3
    let (t, _, _) = runs();
    let mean = |name: &str| cycle_mean(t, name);
    let bearings: f64 = (1..=5).map(|j| mean(&format!("bearing_{j}.fy"))).sum();
    let gas: f64 = (1..=4).map(|c| mean(&format!("combustion_{c}.f_gas"))).sum();
    let friction: f64 = (1..=4).map(|c| mean(&format!("skirt_{c}.friction")) + mean(&format!("ring_{c}.friction"))).sum();
    let weight = (4.0 * (14.96 + 2.01 + 0.45) + 85.23) * 9.81;
    let statics = weight + gas - friction;
    assert!((bearings / statics - 1.0).abs() < 1.3e-3, "{bearings} N against {statics} N");
    // every bearing carries a share (the rigid shaft on five films is statically
    // indeterminate: the shares follow the films, docs/model.md section 4.8)
    for j in 1..=5 {
        assert!(mean(&format!("bearing_{j}.fy")) > 0.1 * statics / 5.0, "bearing_{j}");
    }
}

#[test]
fn the_mean_twist_is_the_statics_of_the_shaft_and_absent_cylinders_are_not_recorded() {
    // statics of the torsional chain over a periodic cycle (the inertia torques average
    // out): each throw delivers a quarter of the mean load torque T, so the springs from
    // the front carry T/4, T/2, 3T/4 and the flywheel's T: the mean twist of the front
    // throw against the flywheel is T (1.5 / k + 1 / k_f), with Carter's stiffnesses by
    // hand (G J = 1.011e5 N m^2 over 249.9 mm: k = 4.045e5 N m/rad; over 125.0 + 110 mm:
    // k_f = 4.303e5 N m/rad; docs/model.md section 4.9). Measured 0.22 % above it (the
    // five bearings' friction torques, 4 N m, also pass through the springs): bound 0.7 %
    let (t, _, _) = runs();
    let mean = |name: &str| cycle_mean(t, name);
    let load = mean("crank.load_torque_applied");
    let hand = load * (1.5 / 4.045e5 + 1.0 / 4.303e5);
    let twist = mean("crank.twist");
    assert!((twist / hand - 1.0).abs() < 7e-3, "mean twist {twist} rad against {hand} rad (load {load} N m)");
    // the throws twist less towards the flywheel
    assert!(mean("crank.throw_twist_1") > mean("crank.throw_twist_2") && mean("crank.throw_twist_3") > mean("crank.throw_twist_4"));
    // the FMU declares six cylinders and seven bearings; the scenario records the four and five
    assert!(t.columns.iter().any(|n| n == "crank.piston_s_4") && t.columns.iter().any(|n| n == "crank.mb5_x"));
    for absent in ["crank.piston_s_5", "crank.theta_6", "crank.throw_twist_5", "crank.mb6_x", "crank.mb7_vy"] {
        assert!(!t.columns.iter().any(|n| n == absent), "{absent} recorded");
    }
}

#[test]
fn swapping_a_main_bearing_for_the_finite_width_unit_is_one_line_and_runs() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario_file(dir.path(), "i4_1800rpm.toml", |t| {
        // the one line: bearing_3's `fmu =`
        let mut out = Vec::new();
        let mut in_bearing_3 = false;
        for l in t.lines() {
            in_bearing_3 = if l.starts_with("name = ") { l == "name = \"bearing_3\"" } else { in_bearing_3 };
            out.push(if in_bearing_3 && l.starts_with("fmu = ") { l.replace("journal_bearing.fmu", "journal_bearing_fd.fmu") } else { l.to_string() });
        }
        out.join("\n")
    });
    let text = std::fs::read_to_string(&sc).unwrap();
    assert_eq!(text.matches("journal_bearing_fd.fmu").count(), 1, "exactly one line swapped");
    // no settling, a few degrees of crank angle (the finite-width unit solves the 2-D
    // Reynolds equation at every call)
    let text = text.replace("settle_cycles = 1", "settle_cycles = 0").lines().filter(|l| !l.starts_with("settle_") && !l.starts_with("max_settle")).collect::<Vec<_>>().join("\n");
    std::fs::write(&sc, text).unwrap();
    let out = dir.path().join("out");
    let (code, log) = run(&sc, &out, &["--stop", "0.003"]);
    assert_eq!(code, 0, "{log}");
    let t = Table::read(&out.join("results.csv"));
    let fy = t.col("bearing_3.fy");
    assert!(fy.iter().all(|x| x.is_finite()) && fy.iter().any(|x| x.abs() > 1.0), "{fy:?}");
}

/// `scenarios/i4_1800rpm_damper.toml` as shipped (settled, two recorded cycles), run once
/// per test process: `(results, summary)`.
fn damper_run() -> &'static (Table, serde_json::Value) {
    static RUN: OnceLock<(Table, serde_json::Value)> = OnceLock::new();
    RUN.get_or_init(|| shipped_run("i4_1800rpm_damper.toml", &[]))
}

/// The E6 inline-4's torsional chain by hand (docs/model.md section 4.9, as in the
/// mean-twist test above): four throws of 0.03561 kg m^2 and the flywheel's 2.454628
/// kg m^2 on Carter's springs 4.045e5 N m/rad (throw to throw) and 4.303e5 (to the
/// flywheel).
const CHAIN_INERTIA: [f64; 5] = [0.03561, 0.03561, 0.03561, 0.03561, 2.454628];
const CHAIN_SPRINGS: [f64; 4] = [4.045e5, 4.045e5, 4.045e5, 4.303e5];
/// The damper ring: 7850 kg/m^3 x pi x 25 mm x (80^4 - 55^4) mm^4 / 2 (e6_data's assumed
/// ring, by hand).
const RING_INERTIA: f64 = 0.0098058;
/// Damping ratio of the first mode without damper (e6_data: the thesis's 1 %).
const SHAFT_ZETA: f64 = 0.01;

/// Holzer's table of the free-free chain at `w` (Den Hartog, Mechanical Vibrations,
/// sec. 5.5): the amplitudes with 1 at the front throw and the residual torque beyond
/// the flywheel (zero at a natural frequency).
fn holzer(w: f64) -> (Vec<f64>, f64) {
    let (mut theta, mut torque) = (vec![1.0], 0.0);
    for (i, j) in CHAIN_INERTIA.iter().enumerate() {
        torque += j * w * w * theta[i];
        if i < CHAIN_SPRINGS.len() {
            theta.push(theta[i] - torque / CHAIN_SPRINGS[i]);
        }
    }
    (theta, torque)
}

/// The first mode by Holzer's table: its frequency (rad/s, bisection between 100 and
/// 300 Hz) and its modal inertia referred to the front throw, `sum J_i theta_i^2` with
/// `theta_0 = 1`.
fn first_mode_by_holzer() -> (f64, f64) {
    let (mut a, mut b) = (2.0 * std::f64::consts::PI * 100.0, 2.0 * std::f64::consts::PI * 300.0);
    assert!(holzer(a).1.signum() != holzer(b).1.signum());
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if holzer(m).1.signum() == holzer(a).1.signum() {
            a = m;
        } else {
            b = m;
        }
    }
    let w1 = 0.5 * (a + b);
    let (theta, _) = holzer(w1);
    (w1, CHAIN_INERTIA.iter().zip(&theta).map(|(j, t)| j * t * t).sum())
}

/// Complex numbers as `(re, im)` for the two-degree-of-freedom response below.
fn cmul(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}
fn cdiv(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    let d = b.0 * b.0 + b.1 * b.1;
    ((a.0 * b.0 + a.1 * b.1) / d, (a.1 * b.0 - a.0 * b.1) / d)
}

/// Den Hartog's damped absorber (Mechanical Vibrations, sec. 3.3) on the first mode as a
/// two-degree-of-freedom system: main inertia `J_m` (the modal inertia at the front
/// throw) on `k_m = J_m w1^2` with its 1 % damping `c_m = 2 zeta J_m w1`, the ring `J_d`
/// on Den Hartog's optimum `k_d = J_d (w1 / (1 + mu))^2`, `c_d = 2 J_d w1 sqrt(3 mu / (8
/// (1 + mu)^3))`. Returns `|X_with / X_without|` of the main inertia under a harmonic
/// torque at `w`, and `(k_d, c_d)`.
fn den_hartog_factor(w: f64) -> (f64, (f64, f64)) {
    let (w1, jm) = first_mode_by_holzer();
    let mu = RING_INERTIA / jm;
    let kd = RING_INERTIA * (w1 / (1.0 + mu)).powi(2);
    let cd = 2.0 * RING_INERTIA * w1 * (3.0 * mu / (8.0 * (1.0 + mu).powi(3))).sqrt();
    let (km, cm) = (jm * w1 * w1, 2.0 * SHAFT_ZETA * jm * w1);
    let main = (km - w * w * jm, w * cm);
    let coupling = (kd, w * cd);
    let ring = (kd - w * w * RING_INERTIA, w * cd);
    // (main + coupling) X - coupling Y = F, -coupling X + ring Y = 0
    let with = cdiv((1.0, 0.0), {
        let c2 = cdiv(cmul(coupling, coupling), ring);
        (main.0 + coupling.0 - c2.0, main.1 + coupling.1 - c2.1)
    });
    let without = cdiv((1.0, 0.0), main);
    (with.0.hypot(with.1) / without.0.hypot(without.1), (kd, cd))
}

#[test]
fn the_damper_changes_the_twists_orders_by_den_hartogs_factor() {
    // The hand estimate: the first torsional mode (Holzer, 193.5 Hz; modal inertia at the
    // front throw 0.0838 kg m^2, so mu = 0.117) with Den Hartog's optimally tuned ring,
    // against the same mode without it, at the engine orders next to the mode (order
    // 6.45 at 1800 rpm): orders 6 and 6.5 of the twist (front throw against the flywheel).
    // The twist's amplitude at an order near the mode is the mode's response to that
    // order's torque, and the torque is the same with and without the ring (the twist
    // does not act back), so the ratio of the two runs' amplitudes is the 2-DOF factor.
    let (t0, _, _) = runs();
    let (t1, _) = damper_run();
    let (w1, jm) = first_mode_by_holzer();
    assert!((w1 / (2.0 * std::f64::consts::PI) - 193.5).abs() < 0.1 && (jm - 0.0838).abs() < 1e-4, "{w1} {jm}");
    let omega = cycle_mean(t1, "crank.omega");
    // measured: order 6 (g = 0.930) 0.4687 against 0.4738 (-1.1 %), order 6.5 (g = 1.008)
    // 0.0953 against 0.0950 (+0.26 %; the twist there falls from 1.06 to 0.10 mrad):
    // bounds 3.3 % and 0.8 %
    // and below the mode the ring's own compliance raises the twist, by the same 2-DOF
    // calculation: order 4 (g = 0.620) 1.14259 against 1.14254 (4.7e-5), order 5.5
    // (g = 0.853) 1.0732 against 1.0824 (-0.86 %): bounds 1.5e-4 and 2.6 %
    for (k, bound) in [(6.0, 0.033), (6.5, 0.008), (4.0, 1.5e-4), (5.5, 0.026)] {
        let (hand, _) = den_hartog_factor(k * omega);
        let without = order(t0, "crank.twist", k);
        let with = order(t1, "crank.twist", k);
        let measured = with / without;
        eprintln!("order {k}: {without:e} -> {with:e} rad, factor {measured} against Den Hartog's {hand}");
        assert!((measured / hand - 1.0).abs() < bound, "order {k}: factor {measured} against Den Hartog's {hand}");
    }
}

/// Derivative of `y`, sampled `h` apart, at sample `i` (two to
/// `len - 3`): the five-point central difference, error `h^4 y^(5) / 30`.
fn rate(y: &[f64], h: f64, i: usize) -> f64 {
    (y[i - 2] - 8.0 * y[i - 1] + 8.0 * y[i + 1] - y[i + 2]) / (12.0 * h)
}

#[test]
fn with_the_damper_the_energy_balances_close() {
    let (t, s) = damper_run();
    // the engine's cycle energy balance, as without the damper (the twist and the ring do
    // not act back on the rigid crank train): residual below 1e-5 of the indicated work
    let cycles = s["engine"]["energy"]["cycles"].as_array().unwrap();
    assert_eq!(cycles.len(), 2, "{}", s["engine"]["energy"]);
    for c in cycles {
        let res = c["residual_j"].as_f64().unwrap();
        assert!(res.abs() < 1e-5 * c["indicated_work_j"].as_f64().unwrap(), "{c}");
    }
    // the twist's balance over the last recorded cycle: the work of the throws' torques
    // less the change of the twist's energy is what the shaft's damping and the damper's
    // dashpot dissipate. Dissipation by hand from the recorded twists: the damper's
    // c_d (d damper_twist / dt)^2 (c_d by Den Hartog's rule, above), the shaft's
    // stiffness-proportional damping beta k (d(twist difference) / dt)^2 over each
    // spring, beta = 2 zeta / w1 (w1 by Holzer), rates by five-point differences
    let time = t.col("time");
    let th = t.col("crank.theta");
    let i0 = th.iter().position(|&x| x >= th[th.len() - 1] - 4.0 * std::f64::consts::PI).unwrap();
    // the output grid is even (2e-4 s) up to the run's end, which may fall between
    let h = time[i0 + 1] - time[i0];
    let even = |i: usize| (time[i + 1] - time[i] - h).abs() < 1e-9 * h;
    assert!((i0 - 2..i0 + 2).all(even));
    let end = (i0..time.len() - 1).find(|&i| !even(i)).unwrap_or(time.len() - 1);
    assert!(time[end] > time[time.len() - 1] - 2.0 * h, "uneven output grid at {}", time[end]);
    let (w1, _) = first_mode_by_holzer();
    let (_, (_, cd)) = den_hartog_factor(w1);
    let beta = 2.0 * SHAFT_ZETA / w1;
    let throws: Vec<Vec<f64>> = (1..=4).map(|c| t.col(&format!("crank.throw_twist_{c}"))).collect();
    let ring = t.col("crank.damper_twist");
    let power = |i: usize| {
        let mut p = cd * rate(&ring, h, i).powi(2);
        for s in 0..4 {
            let rel = rate(&throws[s], h, i) - if s < 3 { rate(&throws[s + 1], h, i) } else { 0.0 };
            p += beta * CHAIN_SPRINGS[s] * rel * rel;
        }
        p
    };
    let last = end - 2;
    let hand: f64 = (i0..last).map(|i| 0.5 * (power(i) + power(i + 1)) * h).sum();
    let work = t.col("crank.torsion_work");
    let energy = t.col("crank.torsion_energy");
    let model = (work[last] - work[i0]) - (energy[last] - energy[i0]);
    eprintln!("dissipation over the cycle: model {model} J, by hand {hand} J; work {} J", work[last] - work[i0]);
    // measured: 0.41657 J against 0.41653 J by hand (9.6e-5; the five-point rates on the
    // 2e-4 s grid) of the throws' work 0.4265 J: bound 3e-4
    assert!((model / hand - 1.0).abs() < 3e-4, "dissipation {model} J against {hand} J by hand");
}

/// `scenarios/i4_1800rpm.toml` with the crankshaft's bending coupled in
/// (`--set crank.crankshaft_bending=true`, with the flywheel's tilt, the default;
/// docs/model.md section 4.10), settled, two recorded cycles, run once per test process:
/// `(results, summary)`.
fn bending_run() -> &'static (Table, serde_json::Value) {
    static RUN: OnceLock<(Table, serde_json::Value)> = OnceLock::new();
    RUN.get_or_init(|| shipped_run("i4_1800rpm.toml", &["--set", "crank.crankshaft_bending=true"]))
}

/// [`bending_run`] without the flywheel's tilt (`--set crank.flywheel_tilt=false`: the
/// slope condensed out, the coupling before the tilt), run once per test process.
fn untilted_bending_run() -> &'static (Table, serde_json::Value) {
    static RUN: OnceLock<(Table, serde_json::Value)> = OnceLock::new();
    RUN.get_or_init(|| shipped_run("i4_1800rpm.toml", &["--set", "crank.crankshaft_bending=true", "--set", "crank.flywheel_tilt=false"]))
}

#[test]
fn with_the_flywheels_tilt_the_bearing_loads_resonance_moves_from_order_6_to_order_4() {
    // Independent reference, the tilt analysis (TiltCoupling, docs/model.md section 4.10:
    // the outer journals held, 5e8 N/m films): the flywheel's mode, 184.6 Hz without the
    // tilt (2.6 % above order 6 at 1800 rpm), splits with it into 125.7 Hz forward (4.8 %
    // above order 4) and 86.3 Hz backward, so order 6 falls next to the flywheel (bearing 4:
    // -85 % per newton of in-phase pin force) and order 4 rises there. In the run the
    // outer journal next to the flywheel (bearing 5, held in the analysis) is on its film
    // and takes the order-4 whirl, vertically and, by the gyroscopic coupling,
    // horizontally. Pinned figures of the two runs (deterministic; ratios to 1 %):
    // bearing 4's fy order 6 293.3 -> 185.6 N (0.633), bearing 5's fy order 4 103.8 ->
    // 207.5 N (2.00) and fx order 4 9.6 -> 175.3 N (18.3); the means within 0.7 %.
    let (t, s) = bending_run();
    let (u, su) = untilted_bending_run();
    assert_eq!(s["settling"]["converged"], true, "{}", s["settling"]);
    assert_eq!(su["settling"]["converged"], true, "{}", su["settling"]);
    let ratio = |name: &str, k: f64| order(t, name, k) / order(u, name, k);
    let (b4_o6, b5_o4, b5x_o4) = (ratio("bearing_4.fy", 6.0), ratio("bearing_5.fy", 4.0), ratio("bearing_5.fx", 4.0));
    eprintln!("tilt against no tilt: bearing 4 fy order 6 x{b4_o6}, bearing 5 fy order 4 x{b5_o4}, fx order 4 x{b5x_o4}");
    for (got, pinned, what) in [(b4_o6, 0.633, "bearing 4's fy order 6"), (b5_o4, 2.00, "bearing 5's fy order 4"), (b5x_o4, 18.3, "bearing 5's fx order 4")] {
        assert!((got / pinned - 1.0).abs() < 0.01, "{what}: x{got} with the tilt against the pinned x{pinned}");
    }
    for j in 1..=5 {
        let (a, b) = (cycle_mean(t, &format!("bearing_{j}.fy")), cycle_mean(u, &format!("bearing_{j}.fy")));
        // measured: 0.69 % at most (bearing 4; statics do not see the tilt's inertia): bound 2 %
        assert!((a / b - 1.0).abs() < 0.02, "bearing {j}: mean {a} N with the tilt against {b} N");
    }
}

#[test]
fn with_the_crank_bending_the_mean_film_forces_are_the_beams_statics() {
    // Independent value: over a periodic cycle every body's mean acceleration is zero,
    // so the crankshaft as a beam is in equilibrium under the mean forces on it: at each
    // pin P_c, the mean gas force less the mean axial frictions plus the weight of the
    // segment, rod and piston (14.96 + 2.01 + 0.45 kg), and at each journal its mean film
    // force, and the flywheel's weight on its overhang. The force method (Timoshenko, Strength of Materials vol. 1, ch. 11) with the
    // run's mean journal positions as support settlements gives the three interior film
    // forces R_j: on the outer journals as simple supports, the interior journals' downward
    // deflections from the chord are delta_i = int M_0 m_i / EI - sum_j R_j int m_i m_j / EI
    // (M_0: the moment of the pin loads and the overhang, m_i: of a unit load at journal i; the unit-load
    // method), so the run's deflections fix R. Sections by hand (205 GPa; 60 mm journal,
    // 50 mm pin 36 mm long, webs 26 x 70 mm, 110.56 mm deep: docs/model.md section 4.10),
    // integrated exactly by Simpson's rule between breakpoints (the integrands are
    // quadratic there). A rigid crank's journals stay on a line, which makes R the
    // continuous beam's reactions, not the films'.
    let (t, s) = bending_run();
    // the means over the last 720 deg exactly: the window's start interpolated between the
    // output points (with the tilt the loads' order 4-6 content is larger, and a window
    // that starts at the first output point after 720 deg, up to 2e-4 s late, leaves up to
    // 1.5e-3 of a mean in bearing 4)
    let mean = |name: &str| {
        let (time, th, y) = (t.col("time"), t.col("crank.theta"), t.col(name));
        let start = th[th.len() - 1] - 4.0 * std::f64::consts::PI;
        let i0 = th.iter().position(|&x| x >= start).unwrap();
        let f = (start - th[i0 - 1]) / (th[i0] - th[i0 - 1]);
        let (t0, y0) = (time[i0 - 1] + f * (time[i0] - time[i0 - 1]), y[i0 - 1] + f * (y[i0] - y[i0 - 1]));
        let head = 0.5 * (y0 + y[i0]) * (time[i0] - t0);
        let body: f64 = (i0..time.len() - 1).map(|i| 0.5 * (y[i] + y[i + 1]) * (time[i + 1] - time[i])).sum();
        (head + body) / (time[time.len() - 1] - t0)
    };
    let g = 9.81;
    let pi = std::f64::consts::PI;
    let (ej, ep, ew) = (205e9 * pi * 0.06f64.powi(4) / 64.0, 205e9 * pi * 0.05f64.powi(4) / 64.0, 205e9 * 0.1105625 * 0.07f64.powi(3) / 12.0);
    let zb: Vec<f64> = (0..5).map(|j| -0.07 + 0.14 * j as f64).collect();
    let ei = |z: f64| {
        let d = (z - 0.14 * (z / 0.14).round()).abs();
        if d < 0.018 { ep } else if d < 0.044 { ew } else { ej }
    };
    let span = zb[4] - zb[0];
    // moment of a downward unit load at zu on the outer journals (sagging positive)
    let unit = |zu: f64, z: f64| if z <= zu { (zb[4] - zu) / span * (z - zb[0]) } else { (zu - zb[0]) / span * (zb[4] - z) };
    let pins: Vec<(f64, f64)> = (0..4)
        .map(|c| {
            let friction = mean(&format!("skirt_{}.friction", c + 1)) + mean(&format!("ring_{}.friction", c + 1));
            (0.14 * c as f64, mean(&format!("combustion_{}.f_gas", c + 1)) - friction + (14.96 + 2.01 + 0.45) * g)
        })
        .collect();
    // and the flywheel's weight (85.23 kg) on its overhang, 110 mm beyond the rear journal:
    // a hogging moment rising linearly from the front journal to W a at the rear one
    let overhang = 85.23 * g * 0.11;
    let m0 = |z: f64| pins.iter().map(|&(zc, p)| p * unit(zc, z)).sum::<f64>() - overhang * (z - zb[0]) / span;
    let mut breaks: Vec<f64> = zb.clone();
    for c in 0..4 {
        let zc = 0.14 * c as f64;
        breaks.extend([zc - 0.044, zc - 0.018, zc, zc + 0.018, zc + 0.044]);
    }
    breaks.sort_by(f64::total_cmp);
    // int f / EI, EI constant between breakpoints (taken at the middle)
    let integral = |f: &dyn Fn(f64) -> f64| {
        breaks.windows(2).map(|w| {
            let m = 0.5 * (w[0] + w[1]);
            (w[1] - w[0]) / 6.0 * (f(w[0]) + 4.0 * f(m) + f(w[1])) / ei(m)
        }).sum::<f64>()
    };
    let y = |j: usize| mean(&format!("crank.mb{}_y", j + 1));
    // sum_j f_ij R_j = delta0_i - deflection_i, i, j over the interior journals 2, 3, 4
    let mut a = [[0.0; 4]; 3];
    for i in 0..3 {
        for j in 0..3 {
            a[i][j] = integral(&|z| unit(zb[i + 1], z) * unit(zb[j + 1], z));
        }
        let chord = y(0) + (y(4) - y(0)) * (zb[i + 1] - zb[0]) / span;
        let down = -(y(i + 1) - chord);
        a[i][3] = integral(&|z| m0(z) * unit(zb[i + 1], z)) - down;
    }
    for c in 0..3 {
        for r in c + 1..3 {
            let f = a[r][c] / a[c][c];
            for k in c..4 {
                a[r][k] -= f * a[c][k];
            }
        }
    }
    let mut reaction = [0.0; 3];
    for r in (0..3).rev() {
        reaction[r] = (a[r][3] - (r + 1..3).map(|k| a[r][k] * reaction[k]).sum::<f64>()) / a[r][r];
    }
    for j in 0..3 {
        let film = mean(&format!("bearing_{}.fy", j + 2));
        eprintln!("bearing {}: mean film force {film} N, by the force method from the mean journal deflections {} N", j + 2, reaction[j]);
        // measured with the flywheel's tilt: +2.5e-4, +1.7e-4, +3.4e-4 (2,152.1 / 2,044.6 /
        // 2,031.0 N against 2,151.6 / 2,044.3 / 2,030.3 N; the trapezoidal means on the 2e-4 s
        // output grid from 720 deg exactly; from the first output point after it +1.05e-3,
        // -9.3e-4, +1.5e-3; without the tilt, from that point, +4.2e-4, -4.9e-5, +5.4e-4):
        // bound 1.05e-3. The rigid run's journals on their line give 2,596 / 2,137 / 1,559 N
        // here against its films' 1,511 / 1,550 / 1,855 N (-42 %).
        assert!((film / reaction[j] - 1.0).abs() < 1.05e-3, "bearing {}: {film} N against {} N", j + 2, reaction[j]);
    }
    assert_eq!(s["settling"]["converged"], true, "{}", s["settling"]);
}

#[test]
fn with_the_crank_bending_the_energy_balance_closes_and_the_master_takes_the_rigid_runs_steps() {
    let (t, s) = bending_run();
    let (t0, s0, _) = runs();
    // conservation of energy per recorded cycle, the beam's strain energy in
    // potential_energy: residual as for the rigid crank, below 1e-5 of the indicated work
    let residuals = |s: &serde_json::Value| s["engine"]["energy"]["cycles"].as_array().unwrap().iter().map(|c| c["residual_j"].as_f64().unwrap() / c["indicated_work_j"].as_f64().unwrap()).collect::<Vec<_>>();
    let (bent, rigid) = (residuals(s), residuals(s0));
    eprintln!("energy residual per cycle: bending {bent:?}, rigid {rigid:?}");
    assert_eq!(bent.len(), 2);
    for r in &bent {
        assert!(r.abs() < 1e-5, "{r:e}");
    }
    // the sum of the mean vertical bearing loads is still the statics of the throws
    let sum = |t: &Table| (1..=5).map(|j| cycle_mean(t, &format!("bearing_{j}.fy"))).sum::<f64>();
    assert!((sum(t) / sum(t0) - 1.0).abs() < 1.3e-3, "{} N against the rigid run's {} N", sum(t), sum(t0));
    // the cost (step counts: deterministic, unlike wall time): the macro steps per engine
    // cycle (settling and recording) and the crank train's internal steps per macro step (sampled at the
    // output points of the last recorded cycle), against the rigid run. Measured: 626.1
    // against 623.8 macro steps per cycle (+0.37 %: the master's steps are set by the rings'
    // and skirts' signals, not by the bending), 5.36 against 3.86 internal steps per macro
    // step (+39 %: the crank train resolves the flywheel's overhang mode, 185 Hz, and the
    // journals' bending on their films inside its steps): bounds +1.2 % and +60 %. With the
    // flywheel's tilt (this run): 627.3 macro steps per cycle (+0.56 %) and 5.29 internal
    // steps per macro step (+37 %: its modes at 86 and 126 Hz), the bounds as they were
    // (docs/model.md section 4.10)
    let per_cycle = |s: &serde_json::Value| s["macro_steps"].as_f64().unwrap() / (s["settling"]["cycles"].as_f64().unwrap() + 2.0);
    let internal = |t: &Table| {
        let th = t.col("crank.theta");
        let i0 = th.iter().position(|&x| x >= th[th.len() - 1] - 4.0 * std::f64::consts::PI).unwrap();
        let n = t.col("crank.internal_steps");
        n[i0 + 1..].iter().sum::<f64>() / (n.len() - i0 - 1) as f64
    };
    let (steps, steps0, inner, inner0) = (per_cycle(s), per_cycle(s0), internal(t), internal(t0));
    eprintln!("macro steps per cycle: bending {steps}, rigid {steps0}; crank internal steps per macro step: bending {inner}, rigid {inner0}");
    assert!(steps < 1.012 * steps0 && inner < 1.6 * inner0, "{steps} {steps0} {inner} {inner0}");
}

/// `scenarios/i4_1800rpm_big_end.toml` as shipped (floating big ends on four big-end
/// bearings; settled, two recorded cycles), run once per test process: `(results, summary)`.
fn big_end_run() -> &'static (Table, serde_json::Value) {
    static RUN: OnceLock<(Table, serde_json::Value)> = OnceLock::new();
    RUN.get_or_init(|| shipped_run("i4_1800rpm_big_end.toml", &[]))
}

#[test]
fn each_floating_big_end_carries_the_rod_force_of_the_slider_crank() {
    // Hand estimate (the kineto-statics of the slider crank with the two-mass rod, e.g.
    // Taylor vol. 2 ch. 8; written here from the E6 data, not from the model's code): the
    // reciprocating mass m_rec = m_piston + m_rod a / L at the piston pin, the rotating
    // mass m_rot = m_rod (1 - a / L) at the crank pin, a massless link between them. With
    // the cylinder's crank angle th (its theta_<c>: the pin at (-r sin th, r cos th)), the
    // pin's lateral distance from the eye dx = r sin th - delta and the rod angle
    // sin phi = -dx / L, the link's tension along the rod (rod-frame y, towards the small
    // end) balances the pin's axial forces, T = (-f_gas + f_skirt + f_ring - m_rec (a_p + g))
    // / cos phi, a_p = y_p''(th) w^2 of the exact pin height y_p = r cos th + sqrt(L^2 -
    // dx^2) (second difference here); the rotating mass adds -m_rot (a_pin + g) along the rod:
    // m_rot r w^2 cos(th - phi) - m_rot g cos phi (E6 parts as above; the E6 has no crank
    // offset, delta = 0, e6_data::engine). The film force on the pin along the
    // rod (bigend_<c>.fy) is T plus that; its cycle mean against the hand estimate's.
    let (t, _) = big_end_run();
    let (mp, mr, a, l, r, delta, g): (f64, f64, f64, f64, f64, f64, f64) = (0.45, 2.01, 0.1055, 0.2413, 0.111125 / 2.0, 0.0, 9.81);
    let (m_rec, m_rot) = (mp + mr * a / l, mr * (1.0 - a / l));
    let omega = t.col("crank.omega");
    for c in 1..=4 {
        let th = t.col(&format!("crank.theta_{c}"));
        let gas = t.col(&format!("combustion_{c}.f_gas"));
        let fric: Vec<f64> = t.col(&format!("skirt_{c}.friction")).iter().zip(t.col(&format!("ring_{c}.friction"))).map(|(s, r)| s + r).collect();
        let y_p = |th: f64| r * th.cos() + (l * l - (r * th.sin() - delta).powi(2)).sqrt();
        let hand: Vec<f64> = (0..th.len())
            .map(|i| {
                let (x, w) = (th[i], omega[i]);
                let dx = r * x.sin() - delta;
                let (sin_phi, cos_phi) = (-dx / l, (1.0 - (dx / l).powi(2)).sqrt());
                let h = 1e-4;
                let a_p = (y_p(x + h) - 2.0 * y_p(x) + y_p(x - h)) / (h * h) * w * w;
                let tension = (-gas[i] + fric[i] - m_rec * (a_p + g)) / cos_phi;
                // cos(th - phi) = cos th cos phi + sin th sin phi
                tension + m_rot * r * w * w * (x.cos() * cos_phi + x.sin() * sin_phi) - m_rot * g * cos_phi
            })
            .collect();
        let (model, by_hand) = (cycle_mean(t, &format!("bigend_{c}.fy")), cycle_mean_of(t, &hand));
        eprintln!("cylinder {c}: mean big-end load along the rod {model} N, by hand {by_hand} N ({:+.2e}); across {} N", model / by_hand - 1.0, cycle_mean(t, &format!("bigend_{c}.fx")));
        // measured: -9.5e-3 on each cylinder (-2,221 to -2,235 N against -2,242 to -2,256
        // N by hand; the two-mass rod leaves out the rod's own rotary inertia, and the hand
        // estimate the crank's speed fluctuation's acceleration): bound 2.8e-2
        assert!((model / by_hand - 1.0).abs() < 2.8e-2, "cylinder {c}: {model} N against {by_hand} N by hand");
    }
}

#[test]
fn floating_big_ends_leave_the_main_bearings_mean_loads() {
    let (t, _) = big_end_run();
    let (t0, _, _) = runs();
    // the big end only moves the load path by the films' micrometres: each main bearing's
    // mean load, X and Y, against the ideal-big-end run's
    for j in 1..=5 {
        for axis in ["fx", "fy"] {
            let name = format!("bearing_{j}.{axis}");
            let (m, m0) = (cycle_mean(t, &name), cycle_mean(t0, &name));
            eprintln!("{name}: mean {m} N with floating big ends, {m0} N ideal ({:+.2e} of the ideal mean Y load)", (m - m0) / cycle_mean(t0, &format!("bearing_{j}.fy")));
            // measured: 8.5e-4 at most (bearing_2.fx, 118.1 against 119.4 N; X and Y of the
            // five bearings 5.3e-5 to 8.5e-4 of the mean Y load; 2.9e-3 before the big ends'
            // forces settled, issue #33): bound 2.6e-3
            assert!((m - m0).abs() < 2.6e-3 * cycle_mean(t0, &format!("bearing_{j}.fy")), "{name}: {m} N against {m0} N");
        }
    }
}

#[test]
fn with_floating_big_ends_the_energy_balance_closes_as_for_the_rigid_run() {
    let (_, s) = big_end_run();
    let (_, s0, _) = runs();
    // conservation of energy per recorded cycle, the big-end films' work in work_be: residual
    // as for the rigid run (3.2e-6 of the indicated work there, whose bound is 1e-5).
    // Measured: -1.68e-6 and -1.56e-6, below the rigid run's (with the big ends' atol at 10
    // N it was 4.1e-8 and 1.07e-7: another step sequence, another residual): bound 5e-6
    let residuals = |s: &serde_json::Value| s["engine"]["energy"]["cycles"].as_array().unwrap().iter().map(|c| c["residual_j"].as_f64().unwrap() / c["indicated_work_j"].as_f64().unwrap()).collect::<Vec<_>>();
    let (floating, ideal) = (residuals(s), residuals(s0));
    eprintln!("energy residual per cycle: floating big ends {floating:?}, ideal {ideal:?}");
    assert_eq!(floating.len(), 2);
    for r in &floating {
        assert!(r.abs() < 5e-6, "{r:e}");
    }
    // settled on the crank speed and the film forces (the scenario's settle_signals)
    assert_eq!(s["settling"]["converged"], true, "{}", s["settling"]);
}

#[test]
fn with_their_own_atol_the_big_ends_forces_repeat_from_cycle_to_cycle() {
    // A periodic engine repeats every 720 deg (conservation of the settled state: nothing
    // in the model depends on the cycle count), so the two recorded cycles at equal crank
    // angle differ by the coupling's error alone. The scenario gives the big ends' forces
    // an atol of 0.3 N, below the 4 N that 0.2 % of their 2 kN fx peak asks; with the main
    // bearings' 10 N they differed by 1.5-3.5 % of their peaks (issue #33). Compared at
    // the first cycle's samples, the second interpolated linearly in the crank angle
    // (at_angle), more than 2 deg from a dead centre (there the ring friction reverses, a
    // step that the output grid samples at another phase in each cycle).
    let (t, _) = big_end_run();
    let th = t.col("crank.theta");
    let period = 4.0 * std::f64::consts::PI;
    let start = th[th.len() - 1] - 2.0 * period;
    let i0 = th.iter().position(|&x| x >= start).unwrap();
    let i1 = th.iter().position(|&x| x >= start + period).unwrap();
    let mut worst: f64 = 0.0;
    for name in ["bigend_1.fx", "bigend_2.fx", "bigend_3.fx", "bigend_4.fx", "bigend_1.fy", "bigend_2.fy", "bigend_3.fy", "bigend_4.fy", "bearing_1.fy", "bearing_3.fy", "bearing_5.fy"] {
        let y = t.col(name);
        let peak = y[i0..].iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        let mut diff: f64 = 0.0;
        for i in i0..i1 {
            let dead_centre = (th[i].rem_euclid(std::f64::consts::PI)).to_degrees();
            if !(2.0..178.0).contains(&dead_centre) {
                continue;
            }
            // the second cycle from the sample before its start: th[i] + period lies inside
            diff = diff.max((y[i] - at_angle(&th[i1 - 1..], &y[i1 - 1..], th[i] + period)).abs());
        }
        eprintln!("{name}: the recorded cycles {:.3} % of its peak {peak:.0} N apart", 100.0 * diff / peak);
        worst = worst.max(diff / peak);
    }
    // measured: 0.17 % at most (bigend_1.fy; the others 0.09-0.15 %), against 1.5-3.5 % of
    // the big ends' fx with their atol at the main bearings' 10 N: bound 0.5 %
    assert!(worst < 5e-3, "the recorded cycles differ by {:.3} % of a peak", 100.0 * worst);
}

#[test]
fn each_big_ends_friction_power_is_petroffs_in_magnitude() {
    let (t, _) = big_end_run();
    // Petroff's friction power of a concentric journal bearing, 2 pi mu R^3 L w^2 / c, with
    // the big end's data (e6_data::big_end: R = 25 mm, L = 22 mm, c = 30 um; the oil's
    // isothermal 0.018 Pa s, e6_data::bearing::VISCOSITY) at the pin's mean speed relative
    // to the rod, the crank speed: 46 W per big end. The loaded film runs eccentric, which
    // raises the shear dissipation by 1 / sqrt(1 - eps^2) (Couette flow of the short bearing),
    // so the film's mean power is Petroff's or more; stated factor: within 1 to 2 of it
    let (mu, rad, len, clr): (f64, f64, f64, f64) = (0.018, 0.025, 0.022, 30e-6);
    let w = cycle_mean(t, "crank.omega");
    let petroff = 2.0 * std::f64::consts::PI * mu * rad.powi(3) * len * w * w / clr;
    for c in 1..=4 {
        let p = cycle_mean(t, &format!("bigend_{c}.power_loss"));
        eprintln!("big end {c}: mean friction power {p} W, Petroff {petroff} W (x{:.3})", p / petroff);
        // measured: 73.9 W, 1.605 times Petroff's, on each big end
        assert!((1.0..2.0).contains(&(p / petroff)), "big end {c}: {p} W against Petroff's {petroff} W");
    }
}

/// `scenarios/i4_1800rpm.toml` with the twist coupled into the crank train's dynamics
/// (`--set crank.torsion_coupling=coupled`; shipped: superposed), run once per test process.
fn coupled_run() -> &'static (Table, serde_json::Value) {
    static RUN: OnceLock<(Table, serde_json::Value)> = OnceLock::new();
    RUN.get_or_init(|| shipped_run("i4_1800rpm.toml", &["--set", "crank.torsion_coupling=coupled"]))
}

/// `y` (sampled at the crank angles `th`, increasing) at the crank angle `x`, linearly.
fn at_angle(th: &[f64], y: &[f64], x: f64) -> f64 {
    let i = th.partition_point(|&a| a < x).clamp(1, th.len() - 1);
    y[i - 1] + (x - th[i - 1]) / (th[i] - th[i - 1]) * (y[i] - y[i - 1])
}

#[test]
fn the_coupled_twist_moves_the_main_bearings_loads_by_a_fraction_of_the_hand_estimate() {
    // The coupled run against the superposed one (as shipped), over the last recorded cycle
    // at equal crank angles (2,001 points): each main bearing's film force, the change's
    // vector peak and rms, the change of the peak of |F|, and of the mean. The hand estimate
    // of docs/model.md section 4.9 (the rods' and pistons' inertia under the twist's
    // acceleration, half to each neighbouring bearing) said 295 N peak / 132 N rms at the
    // centre bearing and 9 % of its peak. Measured (the numbers the docs give): the twist's
    // acceleration is the superposed run's (3,181 against 3,194 rad/s^2 at the front throw
    // on the 2e-4 s grid), but the extra load is 26 N peak / 10 N rms at the centre
    // bearing, and its peak moves by -0.30 %: the estimate left out that each throw's
    // segment twists with its pin, and its counterweight (14.96 kg at 6.8 mm opposite the
    // pin, 0.102 kg m against the rod's rotating 0.063 kg m) opposes the rods' tangential
    // inertia (with it the same estimate gives 92 N / 43 N); the rest is not
    // apportioned. The means are unaffected, as the estimate said (below 0.11 %).
    let (c, summary) = coupled_run();
    let (s, _, _) = runs();
    // the coupled run's cycle energy balance, its twist's damping among the losses
    // (work_torsion): measured 2.0e-6 of the indicated work per cycle (the superposed
    // run's 3.2e-6): bound 6e-6
    for cycle in summary["engine"]["energy"]["cycles"].as_array().unwrap() {
        let r = cycle["residual_j"].as_f64().unwrap() / cycle["indicated_work_j"].as_f64().unwrap();
        assert!(r.abs() < 6e-6, "coupled twist: energy residual {r:e} of the indicated work");
    }
    let (thc, ths) = (c.col("crank.theta"), s.col("crank.theta"));
    let end = thc[thc.len() - 1].min(ths[ths.len() - 1]);
    let grid: Vec<f64> = (0..=2000).map(|k| end - 4.0 * std::f64::consts::PI * (1.0 - k as f64 / 2000.0)).collect();
    let n = grid.len() as f64;
    // measured (N, %): [change's peak, its rms, |F| peak change %, mean change %]
    let measured = [[41.0, 15.0, -0.34, -0.107], [29.0, 11.0, -0.30, -0.078], [26.0, 10.0, -0.30, -0.051], [23.0, 10.0, 0.0, -0.030], [37.0, 14.0, -0.03, -0.012]];
    for j in 1..=5 {
        let force = |t: &Table, th: &[f64]| -> Vec<[f64; 2]> {
            let (fx, fy) = (t.col(&format!("bearing_{j}.fx")), t.col(&format!("bearing_{j}.fy")));
            grid.iter().map(|&g| [at_angle(th, &fx, g), at_angle(th, &fy, g)]).collect()
        };
        let (fc, fs) = (force(c, &thc), force(s, &ths));
        let change: Vec<f64> = fc.iter().zip(&fs).map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1])).collect();
        let peak_change = change.iter().fold(0.0f64, |m, &x| m.max(x));
        let rms_change = (change.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
        let peak = |f: &[[f64; 2]]| f.iter().fold(0.0f64, |m, x| m.max(x[0].hypot(x[1])));
        let mean = |f: &[[f64; 2]]| (f.iter().map(|x| x[0]).sum::<f64>() / n).hypot(f.iter().map(|x| x[1]).sum::<f64>() / n);
        let peak_pct = 100.0 * (peak(&fc) / peak(&fs) - 1.0);
        let mean_pct = 100.0 * (mean(&fc) / mean(&fs) - 1.0);
        eprintln!("bearing {j}: change {peak_change:.1} N peak, {rms_change:.1} N rms; |F| peak {:.0} -> {:.0} N ({peak_pct:+.2} %); mean {:+.3} %", peak(&fs), peak(&fc), mean_pct);
        let [mp, mr, mpk, mm] = measured[j - 1];
        // bounds: the change's peak and rms within a factor 3 of the measured either way
        // (the shipped tolerances' noise between two runs is a few newtons), the peak's and
        // the mean's change within 3 times the measured magnitude (or 0.1 %)
        assert!(peak_change < 3.0 * mp && peak_change > mp / 3.0 && rms_change < 3.0 * mr && rms_change > mr / 3.0, "bearing {j}: {peak_change} N, {rms_change} N");
        assert!(peak_pct.abs() < (3.0 * mpk.abs()).max(0.1) && mean_pct.abs() < (3.0 * mm.abs()).max(0.1), "bearing {j}: {peak_pct} %, {mean_pct} %");
        // far below the estimate's 9 % of the centre bearing's peak
        assert!(peak_pct.abs() < 1.0, "bearing {j}: {peak_pct} %");
    }
}
