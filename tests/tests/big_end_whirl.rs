//! Why the floating big end's film forces once did not repeat from cycle to
//! cycle (issue #33; docs/model.md section 4.7, "Cycle to cycle"), held by two
//! runs of `scenarios/e6_1800rpm_big_end.toml`.
//!
//! The finding: numerics, not physics and not a bug. With the main bearings'
//! atol (10 N) on the big end's forces the coupling's error made them differ by
//! 1.6 % of `bearing_big_end.fx`'s peak between cycles, more than the 0.2 % that
//! settling asks (4 N of the 2.05 kN peak); with their own atol (1 N, as
//! shipped now) the run settles to 0.2 % like the rigid run. At a fine step the
//! orbit of the pin in the eye repeats: its Poincare section (the rod-frame
//! eccentricity at fixed crank angles, cycle after cycle) stands still, its
//! spectrum has lines only at whole orders of the 720 deg cycle (no whirl; the
//! hand estimate of a half-speed whirl, half the pin's mean speed relative to
//! the rod, falls on the cycle's own first order), and what still differs
//! between cycles sits within half a degree of the dead centres, where the
//! ring's friction reverses.
//!
//! What this file must never do: run more than the single-cylinder engine, or
//! pin a figure that does not carry the finding.

use e2e_tests::{cosim, fmu, fmu_dir, workspace, Table};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// `scenarios/e6_1800rpm_big_end.toml` with FMU and table paths made absolute, `edit` applied.
fn big_end_scenario(dir: &Path, edit: impl Fn(String) -> String) -> PathBuf {
    for u in ["combustion", "crank_train", "journal_bearing", "piston_skirt", "ring_pack"] {
        fmu(u);
    }
    let text = std::fs::read_to_string(workspace().join("scenarios/e6_1800rpm_big_end.toml")).unwrap();
    let text = text
        .replace("\"../dist/", &format!("\"{}/", fmu_dir().display()))
        .replace("\"e6_dyno_load.csv\"", &format!("\"{}\"", workspace().join("scenarios/e6_dyno_load.csv").display()));
    let path = dir.join("e6_1800rpm_big_end.toml");
    std::fs::write(&path, edit(text)).unwrap();
    path
}

/// `cosim run` of `scenario` into `out`: the summary (the run must succeed).
fn run(scenario: &Path, out: &Path) -> serde_json::Value {
    let o = cosim().arg("run").arg(scenario).arg("--out").arg(out).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// The line giving the big end's forces their own atol in the shipped scenario.
const BIG_END_ATOL: &str = "\"bearing_big_end.*\" = 1.0\n";

#[test]
fn with_their_own_atol_the_big_end_forces_settle_to_the_rigid_runs_tolerance() {
    // The shipped settling (crank speed and the three bearings' forces to 0.2 % of their
    // peaks, the rigid run's criterion, at most 8 cycles). Measured: settled after 5 cycles,
    // 0.153 % apart (bearing_big_end.fx).
    let dir = tempfile::tempdir().unwrap();
    let shipped = big_end_scenario(dir.path(), |t| {
        assert!(t.contains(BIG_END_ATOL), "the shipped scenario gives the big end its own atol");
        t
    });
    let s = run(&shipped, &dir.path().join("shipped"))["settling"].clone();
    assert_eq!(s["converged"], true, "{s}");
    assert!(s["difference"].as_f64().unwrap() <= 2e-3, "{s}");
    assert!(s["cycles"].as_u64().unwrap() <= 6, "{s}");
    // The cause put back: the big end's forces under the main bearings' atol (10 N, more
    // than the 4 N that 0.2 % of fx's 2.05 kN peak asks). Measured: not settled after 8
    // cycles, the last two 1.57 % apart on bearing_big_end.fx.
    let loose = big_end_scenario(dir.path(), |t| t.replace(BIG_END_ATOL, ""));
    let s = run(&loose, &dir.path().join("loose"))["settling"].clone();
    assert_eq!(s["converged"], false, "{s}");
    assert_eq!(s["signal"], "bearing_big_end.fx", "{s}");
    assert!(s["difference"].as_f64().unwrap() > 1e-2, "{s}");
}

/// The shipped scenario unsettled, `cycles` recorded from the start of suction, sampled
/// (and so stepped) every 2e-5 s, 0.22 deg: a step at which the coupling's error is far
/// below the differences sought.
fn fine_step_run(dir: &Path, cycles: u32) -> Table {
    let sc = big_end_scenario(dir, |t| {
        let t: String = t
            .lines()
            .filter(|l| !["settle_tolerance", "settle_signals", "settle_energy", "max_settle_cycles"].iter().any(|k| l.starts_with(k)))
            .map(|l| match l {
                "settle_cycles = 1" => "settle_cycles = 0".to_string(),
                "interval = 2e-4" => "interval = 2e-5\nrecord = [\"crank.theta\", \"crank.omega\", \"crank.be_*\", \"bearing_big_end.fx\", \"bearing_big_end.fy\"]".to_string(),
                l if l.starts_with("cycles = 2 ") => format!("cycles = {cycles}"),
                l => l.to_string(),
            })
            .collect::<Vec<_>>()
            .join("\n");
        assert!(t.contains("interval = 2e-5") && t.contains("settle_cycles = 0"), "the scenario's lines changed: {t}");
        t
    });
    let out = dir.join("out");
    run(&sc, &out);
    Table::read(&out.join("results.csv"))
}

/// Cycle `k` of `column` on `n` equally spaced crank angles from the cycle start
/// `theta0 + 4 pi k`, linearly interpolated in the crank angle.
fn cycle(theta: &[f64], column: &[f64], theta0: f64, k: usize, n: usize) -> Vec<f64> {
    let mut j = 0;
    (0..n)
        .map(|i| {
            let a = theta0 + 4.0 * PI * (k as f64 + i as f64 / n as f64);
            while j + 2 < theta.len() && theta[j + 1] < a {
                j += 1;
            }
            let w = (a - theta[j]) / (theta[j + 1] - theta[j]);
            column[j] + w * (column[j + 1] - column[j])
        })
        .collect()
}

#[test]
fn at_a_fine_step_the_pin_orbit_repeats_without_a_whirl_line() {
    const CYCLES: usize = 8;
    const CLEARANCE: f64 = 30e-6; // e6_data::big_end::CLEARANCE, the scenario's `clearance`
    const N: usize = 7200; // 0.1 deg
    let dir = tempfile::tempdir().unwrap();
    let t = fine_step_run(dir.path(), CYCLES as u32);
    let theta = t.col("crank.theta");
    let theta0 = theta[0];
    assert!((theta0 + 2.0 * PI).abs() < 1e-12, "the run starts at the start of suction: {theta0}");
    let whole = ((theta[theta.len() - 1] - theta0) / (4.0 * PI)).floor() as usize;
    assert!(whole >= CYCLES, "{whole} whole cycles recorded");
    let cycles_of = |c: &str| -> Vec<Vec<f64>> {
        let col = t.col(c);
        (0..CYCLES).map(|k| cycle(&theta, &col, theta0, k, N)).collect()
    };
    let (ex, ey) = (cycles_of("crank.be_x"), cycles_of("crank.be_y"));

    // Poincare section: the rod-frame eccentricity at four crank angles (suction, compression,
    // expansion, exhaust: 90, 270, 450, 630 deg from the start of suction), last two cycles.
    // A periodic orbit stands still (independent value: 0); a whirl not locked to the cycle
    // would move it by a share of the clearance. Measured: 4.2e-6 c (at 90 deg, cycles
    // 7 to 8; 1.3e-1 c between the first two, the start transient).
    let mut moved: f64 = 0.0;
    for deg in [90.0, 270.0, 450.0, 630.0] {
        let i = (deg * 10.0) as usize;
        let (a, b) = (CYCLES - 2, CYCLES - 1);
        moved = moved.max((ex[b][i] - ex[a][i]).hypot(ey[b][i] - ey[a][i]) / CLEARANCE);
    }
    assert!(moved < 1.2e-5, "the Poincare section moved {moved:e} c between the last two cycles");

    // What still differs between the last two cycles, relative to each force's peak. Away
    // from the dead centres (more than 0.5 deg from -360, -180, 0, 180, 360 deg) it is the
    // coupling's error at the big end's atol (1 N, 4.9e-4 of fx's 2.05 kN peak), well inside
    // settling's 0.2 %: measured fx 8.0e-4 (1.6 N at the rod-load reversal, 21 deg before
    // firing TDC), fy 5.2e-5. Within them the ring's friction reverses and the floating big
    // end passes the step to its film within microseconds (fy: 220 N, 2.3 % of its peak, at
    // firing TDC), which sampling at equal crank angle catches at whatever phase the steps
    // give it: measured fy 1.5e-2 there.
    let near_dead_centre = |i: usize| {
        let deg = -360.0 + i as f64 * 720.0 / N as f64;
        [-360.0, -180.0, 0.0, 180.0, 360.0].iter().any(|dc: &f64| (deg - dc).abs() <= 0.5)
    };
    let mut near_fy = 0.0;
    for (force, away_bound) in [("bearing_big_end.fx", 2.4e-3), ("bearing_big_end.fy", 1.5e-4)] {
        let c = cycles_of(force);
        let peak = c.iter().flatten().fold(0.0_f64, |m, x| m.max(x.abs()));
        let (a, b) = (&c[CYCLES - 2], &c[CYCLES - 1]);
        let (mut away, mut near): (f64, f64) = (0.0, 0.0);
        for i in 0..N {
            let d = (b[i] - a[i]).abs() / peak;
            if near_dead_centre(i) {
                near = near.max(d);
            } else {
                away = away.max(d);
            }
        }
        assert!(away < away_bound, "{force}: cycles 7 and 8 differ by {away:e} of the peak away from the dead centres");
        if force.ends_with(".fy") {
            near_fy = near;
        }
    }
    assert!(near_fy > 5e-3, "bearing_big_end.fy: {near_fy:e} of the peak near the dead centres");

    // The spectrum of the pin's rod-frame position over cycles 3-8 (after the start
    // transient), as a function of crank angle: a Hann-windowed DFT at every multiple of
    // 1/6 of the cycle's order up to order 20. Lines stand only at whole orders (the
    // cycle's harmonics); a whirl not locked to the cycle would stand between them.
    // Measured: the largest line between whole orders (their two neighbours on each
    // side, the window's leakage, left out) is 1.6e-8 (be_x) and 3.0e-8 (be_y) of the
    // largest line.
    let skip = 2;
    let m = CYCLES - skip;
    for (name, c) in [("be_x", &ex), ("be_y", &ey)] {
        let x: Vec<f64> = c[skip..].iter().flatten().copied().collect();
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        let len = x.len() as f64;
        let amplitude = |bin: usize| {
            let (mut re, mut im) = (0.0, 0.0);
            for (j, v) in x.iter().enumerate() {
                let hann = 0.5 - 0.5 * (2.0 * PI * j as f64 / len).cos();
                let arg = 2.0 * PI * bin as f64 * j as f64 / len;
                re += hann * (v - mean) * arg.cos();
                im -= hann * (v - mean) * arg.sin();
            }
            re.hypot(im)
        };
        let spectrum: Vec<f64> = (0..=20 * m).map(amplitude).collect();
        let largest = spectrum.iter().fold(0.0_f64, |a, &b| a.max(b));
        let between = (0..spectrum.len()).filter(|b| (b % m).min(m - b % m) > 2).map(|b| spectrum[b]).fold(0.0_f64, f64::max);
        assert!(between < 1e-7 * largest, "{name}: a line between whole orders at {:e} of the largest", between / largest);
    }

    // The hand estimate of a half-speed whirl: half the pin's mean angular speed relative to
    // the bush (the rod), 0.5 mean(w3 - phi'), in the rod frame; phi is periodic, so its rate
    // averages out and the estimate is half the mean crank speed, w / 2 = 94.25 rad/s, the
    // angular frequency of the 720 deg cycle itself (2 pi / (4 pi / w)). A big end whirling at
    // half speed would repeat every cycle: whirl cannot be why cycles differ. Measured over
    // cycles 3-8: the ratio of the two is 1 - 1.0e-5.
    let time = t.col("time");
    let (be_omega, omega) = (t.col("crank.be_omega"), t.col("crank.omega"));
    let (t0, t1) = (theta0 + 4.0 * PI * skip as f64, theta0 + 4.0 * PI * CYCLES as f64);
    let (mut int_rel, mut int_w, mut span) = (0.0, 0.0, 0.0);
    for j in 0..time.len() - 1 {
        if theta[j] >= t0 && theta[j + 1] <= t1 {
            let dt = time[j + 1] - time[j];
            int_rel += 0.5 * (be_omega[j] + be_omega[j + 1]) * dt;
            int_w += 0.5 * (omega[j] + omega[j + 1]) * dt;
            span += dt;
        }
    }
    let whirl = 0.5 * int_rel / span;
    let cycle_frequency = 2.0 * PI / (4.0 * PI / (int_w / span));
    assert!((whirl / cycle_frequency - 1.0).abs() < 3e-5, "half-speed whirl {whirl} rad/s, the cycle {cycle_frequency} rad/s");
}
