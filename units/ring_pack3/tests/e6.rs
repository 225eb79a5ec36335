//! The E6 with the three-ring pack (scenarios/e6_1800rpm_ring_pack.toml, the
//! shipped tolerances), one settling and one recorded cycle per run (the
//! README's figures are from the shipped run, two settled cycles; this short
//! run agrees with them to the bounds below), and the same run at rtol 1e-5
//! and at atols ten times smaller.
//!
//! Checked: the pack's mass balance over the recorded cycle (gas in = blow-by
//! plus the change of the gas held, to the solver tolerance), the blow-by against
//! the hand estimate (top gap choked at the cylinder pressure, averaged over
//! the cycle), the pressures falling down the pack, each ring's friction power
//! against its friction force times the piston speed integrated here from
//! results.csv, the per-ring friction powers of the README's table, and that
//! they do not move with the tolerances (issue #34).

use e2e_tests::{cosim, fmu, fmu_dir, workspace, Table};

/// What one run gives: per-ring mean friction power from the unit's
/// `power_loss` outputs and from `-friction x piston speed`, and the run folder.
struct Run {
    power: [f64; 3],
    force_times_speed: [f64; 3],
    out: std::path::PathBuf,
    table: Table,
    rows: Vec<usize>,
}

const RINGS: [&str; 3] = ["top", "second", "oil"];

/// Run the shortened scenario with `edit` applied to its lines, which must change `changed` of them.
fn run(dir: &std::path::Path, name: &str, changed: usize, edit: &dyn Fn(&str) -> String) -> Run {
    let text = std::fs::read_to_string(workspace().join("scenarios/e6_1800rpm_ring_pack.toml")).unwrap();
    let settle = ["settle_tolerance", "settle_signals", "settle_energy =", "settle_energy_tolerance", "max_settle_cycles"];
    let text: String = text
        .replace("\"../dist/", &format!("\"{}/", fmu_dir().display()))
        .replace("\"e6_dyno_load.csv\"", &format!("\"{}\"", workspace().join("scenarios/e6_dyno_load.csv").display()))
        .lines()
        .filter(|l| !settle.iter().any(|k| l.starts_with(k)))
        .map(|l| l.replace("cycles = 2 ", "cycles = 1 "))
        .collect::<Vec<_>>()
        .join("\n");
    let edited: Vec<String> = text.lines().map(edit).collect();
    assert_eq!(text.lines().zip(&edited).filter(|(a, b)| a != b).count(), changed, "{name}: lines edited");
    let text = edited.join("\n");
    let sc = dir.join(format!("{name}.toml"));
    std::fs::write(&sc, text).unwrap();
    let out = dir.join(name);
    let o = cosim().arg("run").arg(&sc).arg("--out").arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{name}: {}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let w = &summary["engine"]["window_time_s"];
    let (t0, t1) = (w[0].as_f64().unwrap(), w[1].as_f64().unwrap());
    let table = Table::read(&out.join("results.csv"));
    let time = table.col("time");
    let rows: Vec<usize> = (0..time.len()).filter(|&k| time[k] >= t0 - 1e-12 && time[k] <= t1 + 1e-12).collect();
    // Trapezoidal mean over the recorded cycle.
    let mean = |v: &dyn Fn(usize) -> f64| rows.windows(2).map(|w| 0.5 * (v(w[0]) + v(w[1])) * (time[w[1]] - time[w[0]])).sum::<f64>() / (time[rows[rows.len() - 1]] - time[rows[0]]);
    let speed = table.col("crank.piston_v");
    let power = RINGS.map(|r| {
        let p = table.col(&format!("ring.{r}_power_loss"));
        mean(&|k| p[k])
    });
    let force_times_speed = RINGS.map(|r| {
        let f = table.col(&format!("ring.{r}_friction"));
        mean(&|k| -f[k] * speed[k])
    });
    Run { power, force_times_speed, out, table, rows }
}

#[test]
fn e6_with_the_three_ring_pack() {
    for u in ["combustion", "crank_train", "journal_bearing", "piston_skirt", "ring_pack3"] {
        fmu(u);
    }
    let dir = tempfile::tempdir().unwrap();
    let base = run(dir.path(), "shipped", 0, &|l| l.to_string());
    let (t, rows) = (&base.table, &base.rows);
    let time = t.col("time");
    let (a, b) = (rows[0], *rows.last().unwrap());
    let period = time[b] - time[a];
    let delta = |c: &str| t.col(c)[b] - t.col(c)[a];
    // Mass balance of the recorded cycle (the unit's integrated masses).
    let (m_in, m_out, held) = (delta("ring.mass_in"), delta("ring.mass_blowby"), delta("ring.gas_mass"));
    // Measured: 5.7e-9 of the gas in (the implicit gas step's tolerance); bound 3x that.
    assert!(m_in > 0.0 && ((m_in - m_out - held) / m_in).abs() < 1.7e-8, "in {m_in} out {m_out} held {held}");
    // Blow-by against the hand estimate: Cd A psi* / sqrt(R T) x mean((p_gas - p_cc)+)
    // = 0.7 x 1e-7 x 0.684731 / 338.851 x ~4.5e5 Pa ~ 6.4e-5 kg/s (README).
    let flux = 0.7 * 1e-7 * 0.684_731 / (287.05f64 * 400.0).sqrt();
    let p = t.col("combustion.p_gas");
    let mean_dp = rows.windows(2).map(|w| 0.5 * ((p[w[0]] - 1.01325e5).max(0.0) + (p[w[1]] - 1.01325e5).max(0.0)) * (time[w[1]] - time[w[0]])).sum::<f64>() / period;
    let hand = flux * mean_dp;
    let blowby = m_out / period;
    assert!(blowby > 0.7 * hand && blowby < 1.3 * hand, "blow-by {blowby} kg/s, hand {hand}");
    // (The sampled instantaneous `blowby` is not compared: its spikes where the oil ring
    // changes flank are shorter than the output interval; the integrated mass is exact.)
    // Pressures fall down the pack; the land pressures stay far below the cylinder's.
    let peak = |c: &str| rows.iter().map(|&k| t.col(c)[k]).fold(f64::MIN, f64::max);
    let (pc, p2, p3) = (peak("combustion.p_gas"), peak("ring.p_land2"), peak("ring.p_land3"));
    assert!(pc > 30e5 && p2 < pc && p3 < p2 && p3 > 1.01325e5, "{pc} {p2} {p3}");
    // Each ring's friction power is its friction force times the sliding speed (the
    // crank train's piston speed, integrated here over the cycle): they agree to the
    // last digit (measured, below 1e-15); a wrong land count or a power taken at
    // another speed than the friction's would show here.
    for (k, ring) in RINGS.iter().enumerate() {
        let (p, fv) = (base.power[k], base.force_times_speed[k]);
        assert!((p - fv).abs() < 1e-9 * fv, "{ring} ring: power_loss {p} W, friction x speed {fv} W");
    }
    // Per-ring powers as in the README (the shipped run, two settled cycles: 44.42 /
    // 16.41 / 44.56 W); this one-cycle run is within 0.09 % of them (measured: 44.46 /
    // 16.41 / 44.58 W), bound 3x that.
    for (k, want) in [44.42, 16.41, 44.56].into_iter().enumerate() {
        let got = base.power[k];
        assert!((got - want).abs() < 3e-3 * want, "{} ring friction power {got} W, README {want} W", RINGS[k]);
    }
    // Issue #34: the split between the rings does not move with the tolerances
    // (it did by 27 % on the second ring before the flanks were decided at every
    // gas sub-step). rtol 1e-5 (the master's and the crank train's) and the
    // force atols ten times smaller: measured 0.034 % at most (second ring 16.410 W
    // shipped, 16.405 W at rtol 1e-5; the full two-cycle runs 0.12 %), bound 3x that.
    let rtol = run(dir.path(), "rtol_1e-5", 2, &|l| if l.starts_with("rtol = 1e-4") { l.replacen("1e-4", "1e-5", 1) } else { l.to_string() });
    let atol = run(dir.path(), "atol_tenth", 4, &|l| {
        for (from, to) in [("\"skirt.*\" = 1.0", "\"skirt.*\" = 0.1"), ("\"bearing_*.*\" = 10.0", "\"bearing_*.*\" = 1.0"), ("\"ring.*\" = 1.0", "\"ring.*\" = 0.1"), ("\"combustion.*\" = 10.0", "\"combustion.*\" = 1.0")] {
            if l.starts_with(from) {
                return l.replacen(from, to, 1);
            }
        }
        l.to_string()
    });
    for other in [&rtol, &atol] {
        for (k, ring) in RINGS.iter().enumerate() {
            let rel = (other.power[k] - base.power[k]).abs() / base.power[k];
            assert!(rel < 1e-3, "{ring} ring: {} W in {}, {} W shipped ({rel:.2e})", other.power[k], other.out.display(), base.power[k]);
        }
    }
    eprintln!(
        "blow-by {blowby:.3e} kg/s (hand {hand:.3e}), sampled mean {:.2} l/min; land peaks {p2:.0} / {p3:.0} Pa; powers shipped {:?}, rtol 1e-5 {:?}, atols / 10 {:?}; friction x speed {:?}",
        t.col("ring.blowby_lpm").iter().sum::<f64>() / time.len() as f64,
        base.power,
        rtol.power,
        atol.power,
        base.force_times_speed
    );
}
