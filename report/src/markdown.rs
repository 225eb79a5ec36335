//! `report.md`: the metrics as tables, the plots embedded by relative path
//! (`plots/NAME.png`, SVG linked beside), and what was missing or repaired.
//!
//! Architecture invariant: formatting only; every number printed is from
//! [`EngineMetrics`] (so the report and summary.json never disagree).

use crate::figures::Planned;
use crate::metrics::{failure_text, AtAngle, EngineMetrics, Range};
use crate::run::Run;
use std::fmt::Write;

/// `v` with a unit scale and decimals, or a dash.
pub fn num(v: Option<f64>, scale: f64, dec: usize) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{:.*}", dec, x * scale),
        _ => "-".into(),
    }
}

fn at(v: Option<AtAngle>, scale: f64, dec: usize) -> String {
    match v {
        Some(a) => format!(
            "{} at {:.1} deg",
            num(Some(a.value), scale, dec),
            a.angle_deg
        ),
        None => "-".into(),
    }
}

fn rng(r: Option<Range>, scale: f64, dec: usize) -> String {
    match r {
        Some(r) => format!(
            "{} .. {}",
            num(Some(r.min), scale, dec),
            num(Some(r.max), scale, dec)
        ),
        None => "-".into(),
    }
}

/// Escapes `|` for a markdown table cell.
fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}

/// Significant-figure formatting for quantities spanning decades (coefficients, Sommerfeld).
fn sig(x: f64) -> String {
    if !x.is_finite() {
        "-".into()
    } else if x == 0.0 || (x.abs() >= 0.01 && x.abs() < 1e4) {
        format!("{:.4}", x)
    } else {
        format!("{:.3e}", x)
    }
}

/// The engine the report is about: `Inline-<n> engine` for a run with numbered cylinders
/// (`combustion_<c>`, `skirt_<c>`, `ring_<c>`), else the single-cylinder `E6 engine`.
pub fn engine_name(m: &EngineMetrics) -> String {
    match m.cylinders.len() {
        n if n > 1 => format!("Inline-{n} engine"),
        _ => "E6 engine".to_string(),
    }
}

pub fn report(
    title: &str,
    run: &Run,
    m: &EngineMetrics,
    planned: &[Planned],
    drawn: &[Result<(), String>],
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# {} report: {title}\n", engine_name(m));

    // Run.
    let _ = writeln!(s, "## Run\n");
    if let Some(sum) = &run.summary {
        if let Some(st) = sum.get("status").and_then(|v| v.as_str()) {
            let _ = writeln!(s, "- status: **{st}**{}", failure_text(sum));
        }
        for k in ["stop_time", "macro_steps", "rejected_steps", "wall_time_s"] {
            if let Some(v) = sum.get(k) {
                let _ = writeln!(s, "- {k}: {v}");
            }
        }
    } else {
        let _ = writeln!(s, "- no readable summary.json beside results.csv");
    }
    let _ = writeln!(s, "- rows read: {}", run.table.rows());
    if m.cycles_analysed > 0 {
        let _ = writeln!(
            s,
            "- analysed: the last {} complete cycle(s) (cycle numbers {} .. {} of the record, counted from the cycle holding theta = 0), crank angle {:.0} .. {:.0} deg (unwrapped), t = {:.5} .. {:.5} s",
            m.cycles_analysed,
            run.window.first_cycle,
            run.window.first_cycle + m.cycles_analysed as i64 - 1,
            m.window_deg[0],
            m.window_deg[1],
            m.window_time_s[0],
            m.window_time_s[1]
        );
    } else {
        let _ = writeln!(s, "- analysed: a **partial** cycle, crank angle {:.1} .. {:.1} deg (no complete cycle recorded)", m.window_deg[0], m.window_deg[1]);
    }
    let _ = writeln!(s, "- crank angle convention: cycle angle -360..360 deg, 0 = firing TDC; suction -360..-180, compression -180..0, power 0..180, exhaust 180..360\n");
    if !m.warnings.is_empty() {
        let _ = writeln!(s, "Warnings:\n");
        for w in &m.warnings {
            let _ = writeln!(s, "- {w}");
        }
        let _ = writeln!(s);
    }

    // Speed and torque.
    let _ = writeln!(s, "## Speed and torque\n");
    let _ = writeln!(s, "| quantity | value |\n|---|---|");
    let _ = writeln!(
        s,
        "| mean crank speed [rpm] | {} |",
        num(m.mean_speed_rpm, 1.0, 1)
    );
    let _ = writeln!(
        s,
        "| crank speed fluctuation (max-min)/mean [%] | {} |",
        num(m.speed_fluctuation, 100.0, 3)
    );
    if let Some(c) = &m.cycle_to_cycle {
        let _ = writeln!(
            s,
            "| periodic steady state: last two cycles differ by, crank speed [% of mean] / bearing load [% of peak] | {} / {} |",
            num(c.speed, 100.0, 4),
            num(c.bearing_load, 100.0, 3)
        );
    }
    let _ = writeln!(
        s,
        "| mean indicated torque [N m] | {} |",
        num(m.indicated_torque_nm, 1.0, 2)
    );
    let _ = writeln!(
        s,
        "| mean brake (load) torque [N m] | {} |",
        num(m.brake_torque_nm, 1.0, 2)
    );
    let _ = writeln!(
        s,
        "| peak gas pressure [bar] | {} |",
        at(m.peak_gas_pressure_pa, 1e-5, 2)
    );
    let _ = writeln!(
        s,
        "| peak gas force [kN] | {} |\n",
        at(m.peak_gas_force_n, 1e-3, 2)
    );
    let _ = writeln!(s, "Indicated torque: work of the gas force over the analysed crank angle, `-integral(f_gas * piston_v dt) / delta_theta`.\n");

    // Energy balance.
    if let Some(last) = m.energy.cycles.last() {
        let _ = writeln!(s, "## Energy balance\n");
        let _ = writeln!(
            s,
            "Last analysed cycle ({:.0} to {:.0} deg), from the crank train's cumulative work outputs at the exact cycle boundaries: indicated work = losses per conjunction + dynamometer work + change of kinetic and potential energy + residual.\n",
            last.window_deg[0], last.window_deg[1]
        );
        let w = last.indicated_work_j;
        let pct = |x: f64| if w.abs() > 0.0 { format!("{:.2}", 100.0 * x / w) } else { "-".into() };
        let _ = writeln!(s, "| term | energy per cycle [J] | share of the indicated work [%] |\n|---|---|---|");
        let _ = writeln!(s, "| indicated work (gas force on the piston) | {w:.2} | 100 |");
        for t in &last.losses {
            let _ = writeln!(s, "| loss: {} | {:.3} | {} |", cell(&t.name), t.loss_j, pct(t.loss_j));
        }
        let _ = writeln!(s, "| dynamometer work | {:.2} | {} |", last.dyno_work_j, pct(last.dyno_work_j));
        let _ = writeln!(s, "| change of kinetic energy | {:+.3} | {} |", last.kinetic_energy_change_j, pct(last.kinetic_energy_change_j));
        let _ = writeln!(s, "| change of potential energy | {:+.3} | {} |", last.potential_energy_change_j, pct(last.potential_energy_change_j));
        let _ = writeln!(s, "| residual | {:+.4} | {} |\n", last.residual_j, pct(last.residual_j));
        if let Some(t) = m.energy.mean_friction_torque_nm {
            let _ = writeln!(s, "Mean friction torque over the analysed cycles: {t:.3} N m (total losses / 4 pi per cycle).\n");
        }
        let ke: Vec<String> = m.energy.cycles.iter().map(|c| format!("{:+.3} %", 100.0 * c.kinetic_relative())).collect();
        let _ = writeln!(
            s,
            "Periodic steady state: change of kinetic energy per analysed cycle, relative to its indicated work: {} (a periodic state: within +-{} %).\n",
            ke.join(", "),
            100.0 * crate::energy::PERIODIC_KINETIC_ENERGY
        );
    }

    // Bearings.
    let _ = writeln!(s, "## Main bearings\n");
    if m.bearings.is_empty() {
        let _ = writeln!(s, "No bearing instance in the results.\n");
    } else {
        let _ = writeln!(s, "| bearing | peak load [N] | mean load [N] | eccentricity ratio | Sommerfeld number | friction coefficient |\n|---|---|---|---|---|---|");
        for b in &m.bearings {
            let som = b
                .sommerfeld
                .map_or("-".into(), |r| format!("{} .. {}", sig(r.min), sig(r.max)));
            let fc = b
                .friction_coefficient
                .map_or("-".into(), |r| format!("{} .. {}", sig(r.min), sig(r.max)));
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} |",
                b.instance,
                at(b.peak_load_n, 1.0, 0),
                num(b.mean_load_n, 1.0, 0),
                rng(b.eccentricity_ratio, 1.0, 3),
                som,
                fc
            );
        }
        let _ = writeln!(s);
    }

    // Cylinders of a multi-cylinder run.
    if !m.cylinders.is_empty() {
        let _ = writeln!(s, "## Cylinders\n");
        let _ = writeln!(s, "| cylinder | peak gas pressure [bar] | skirt minimum film [um] | skirt peak side force [N] | skirt power loss [W] | ring minimum film [um] | ring power loss [W] |\n|---|---|---|---|---|---|---|");
        for c in &m.cylinders {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} |",
                c.cylinder,
                num(c.peak_gas_pressure_pa, 1e-5, 2),
                num(c.skirt_min_film_m, 1e6, 3),
                num(c.skirt_peak_side_force_n, 1.0, 0),
                num(c.skirt_power_loss_w, 1.0, 2),
                num(c.ring_min_film_m, 1e6, 4),
                num(c.ring_power_loss_w, 1.0, 2)
            );
        }
        let _ = writeln!(s);
    }

    // Films.
    let _ = writeln!(s, "## Minimum films\n");
    if m.min_films.is_empty() {
        let _ = writeln!(s, "No film column in the results.\n");
    } else {
        let _ = writeln!(s, "| conjunction | minimum film [um] | at cycle angle [deg] | column |\n|---|---|---|---|");
        for f in &m.min_films {
            let _ = writeln!(
                s,
                "| {} | {:.4} | {:.1} | `{}` |",
                f.conjunction,
                f.h_min_m * 1e6,
                f.angle_deg,
                f.column
            );
        }
        let _ = writeln!(s);
    }

    // Friction coefficients.
    let _ = writeln!(s, "## Friction coefficients\n");
    if m.friction_coefficients.is_empty() {
        let _ = writeln!(s, "No friction data in the results.\n");
    } else {
        let _ = writeln!(s, "| conjunction | min | max | source |\n|---|---|---|---|");
        for f in &m.friction_coefficients {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} |",
                f.conjunction,
                sig(f.min),
                sig(f.max),
                cell(&f.source)
            );
        }
        let _ = writeln!(s);
    }

    // Power loss.
    let _ = writeln!(s, "## Friction power loss\n");
    if m.power_loss.is_empty() {
        let _ = writeln!(s, "No instance reports a `power_loss`.\n");
    } else {
        let _ = writeln!(s, "Time mean over the analysed cycles; share of the total as in the thesis's Fig. 7.29.\n");
        let _ = writeln!(
            s,
            "| conjunction | mean power loss [W] | share [%] |\n|---|---|---|"
        );
        for p in &m.power_loss {
            let _ = writeln!(
                s,
                "| {} | {:.2} | {} |",
                p.instance,
                p.mean_w,
                num(p.share, 100.0, 1)
            );
        }
        let _ = writeln!(
            s,
            "| **total** | {} | 100 |\n",
            num(m.power_loss_total_w, 1.0, 2)
        );
    }

    // Skirt and ring.
    let _ = writeln!(s, "## Piston skirt\n");
    match &m.skirt {
        Some(k) => {
            let _ = writeln!(s, "| quantity | value |\n|---|---|");
            let _ = writeln!(
                s,
                "| peak side force [N] | {} |",
                at(k.peak_side_force_n, 1.0, 1)
            );
            let _ = writeln!(
                s,
                "| peak thrust-side force f_tt + f_bt [N] | {} |",
                at(k.peak_thrust_force_n, 1.0, 1)
            );
            let _ = writeln!(
                s,
                "| peak anti-thrust-side force f_ta + f_ba [N] | {} |",
                at(k.peak_anti_thrust_force_n, 1.0, 1)
            );
            let _ = writeln!(
                s,
                "| mean abs friction [N] | {} |",
                num(k.mean_abs_friction_n, 1.0, 3)
            );
            let _ = writeln!(s, "| piston tilt [mrad] | {} |\n", rng(k.tilt_rad, 1e3, 3));
        }
        None => {
            let _ = writeln!(s, "No skirt instance in the results.\n");
        }
    }
    let _ = writeln!(s, "## Compression ring\n");
    match &m.ring {
        Some(r) => {
            let _ = writeln!(s, "| quantity | value |\n|---|---|");
            let _ = writeln!(
                s,
                "| peak film pressure [MPa] | {} |",
                at(r.peak_pressure_pa, 1e-6, 3)
            );
            let _ = writeln!(
                s,
                "| max contact temperature [C] | {} |",
                r.max_contact_temperature_k.map_or("-".into(), |a| format!(
                    "{:.2} at {:.1} deg",
                    a.value - 273.15,
                    a.angle_deg
                ))
            );
            let _ = writeln!(
                s,
                "| max temperature rise t_contact - t_inlet [K] | {} |",
                at(r.max_temperature_rise_k, 1.0, 3)
            );
            let _ = writeln!(
                s,
                "| viscosity [mPa s] | {} |",
                rng(r.viscosity_pa_s, 1e3, 3)
            );
            let _ = writeln!(
                s,
                "| Peclet number [-] | {} |",
                r.peclet
                    .map_or("-".into(), |p| format!("{} .. {}", sig(p.min), sig(p.max)))
            );
            let _ = writeln!(
                s,
                "| peak asperity load [N] | {} |",
                at(r.peak_asperity_load_n, 1.0, 2)
            );
            let _ = writeln!(
                s,
                "| mean abs friction [N] | {} |\n",
                num(r.mean_abs_friction_n, 1.0, 3)
            );
        }
        None => {
            let _ = writeln!(s, "No ring instance in the results.\n");
        }
    }

    // Orders.
    let _ = writeln!(s, "## Crank speed engine orders\n");
    if m.crank_speed_orders.is_empty() {
        let _ = writeln!(s, "No crank speed column in the results.\n");
    } else {
        let _ = writeln!(s, "Amplitude of the crank speed at each engine order (1 = once per revolution), Hann window over whole cycles.\n");
        let _ = writeln!(
            s,
            "| order | amplitude [rad/s] | amplitude [rpm] |\n|---|---|---|"
        );
        for o in &m.crank_speed_orders {
            let _ = writeln!(
                s,
                "| {:.1} | {:.5} | {:.4} |",
                o.order,
                o.amplitude,
                o.amplitude * 60.0 / (2.0 * std::f64::consts::PI)
            );
        }
        let _ = writeln!(s);
    }
    if !m.twist_orders.is_empty() {
        let _ = writeln!(s, "## Crankshaft twist engine orders\n");
        let _ = writeln!(s, "Amplitude of the torsional twist of the front throw against the flywheel (`twist`) at each engine order, Hann window over whole cycles; largest |twist| {} mdeg.\n", num(m.twist_peak_rad, 1e3 * 180.0 / std::f64::consts::PI, 1));
        let _ = writeln!(s, "| order | amplitude [mrad] | amplitude [mdeg] |\n|---|---|---|");
        for o in &m.twist_orders {
            let _ = writeln!(s, "| {:.1} | {:.4} | {:.3} |", o.order, o.amplitude * 1e3, o.amplitude.to_degrees() * 1e3);
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s, "## Skirt tilt acceleration engine orders\n");
    if m.tilt_acceleration_orders.is_empty() {
        let _ = writeln!(s, "No piston tilt column in the results.\n");
    } else {
        let _ = writeln!(
            s,
            "Amplitude of `d2(piston_tilt)/dt2` at each engine order.\n"
        );
        let _ = writeln!(s, "| order | amplitude [rad/s^2] |\n|---|---|");
        for o in &m.tilt_acceleration_orders {
            let _ = writeln!(s, "| {:.1} | {:.4} |", o.order, o.amplitude);
        }
        let _ = writeln!(s);
    }

    // Plots.
    let _ = writeln!(s, "## Plots\n");
    for (p, d) in planned.iter().zip(drawn) {
        let _ = writeln!(s, "### {}\n", p.heading);
        match d {
            Ok(()) => {
                let _ = writeln!(
                    s,
                    "![{}](plots/{}.png)\n\n[SVG](plots/{}.svg)\n",
                    p.figure.title, p.figure.stem, p.figure.stem
                );
            }
            Err(e) => {
                let _ = writeln!(s, "Plot skipped: {e}.\n");
            }
        }
        if !p.missing.is_empty() {
            let _ = writeln!(
                s,
                "Not in the results (left out of this plot): {}\n",
                p.missing
                    .iter()
                    .map(|c| format!("`{c}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
    }

    // Missing.
    let _ = writeln!(s, "## Missing columns\n");
    if m.missing_columns.is_empty() {
        let _ = writeln!(s, "None: every column the report uses was present.");
    } else {
        let _ = writeln!(s, "The report looked for these and did not find them (the metrics and plot lines that need them are left out):\n");
        for c in &m.missing_columns {
            let _ = writeln!(s, "- `{c}`");
        }
    }
    s
}
