//! The numbers a tribologist reads off one run, computed over the analysed
//! whole cycles: bearing loads and eccentricities, minimum film of every
//! conjunction and where in the cycle it occurs, friction coefficient ranges,
//! friction power loss per conjunction and its share of the total (thesis
//! Fig. 7.29), indicated and brake torque, crank speed fluctuation and the
//! engine-order amplitudes of the crank speed.
//!
//! Definitions (all SI, angles in degrees of crank angle, cycle angle -360..360):
//! - bearing load `|F| = sqrt(fx^2 + fy^2)`; peak = max over the window, mean = time mean;
//! - mean power loss = time mean (trapezoid) of the unit's `power_loss`; share = mean / sum of means;
//! - mean indicated torque = work of the gas force per crank angle,
//!   `T_ind = -integral f_gas v dt / delta_theta` (`f_gas` acts along -Y, `v` is positive
//!   towards the head, so `-f_gas v` is the gas power into the crank train;
//!   equal to `integral f_gas ds / delta_theta` with `s` the distance below TDC);
//! - mean brake torque = crank-angle mean of `crank.load_torque_applied` (or
//!   `crank.load_torque`) as recorded;
//! - speed fluctuation = `(omega_max - omega_min) / omega_mean`;
//! - friction coefficient where a unit has no column: skirt `|friction| / sum of the
//!   four normal forces`, ring `|friction| / (w_hydro + w_asperity)`, both only
//!   where the normal load exceeds 1 % of its peak (the ratio is meaningless near
//!   zero load, where the skirt changes sides);
//! - skirt side force = net lateral force of the skirt on the piston,
//!   `(f_ta + f_ba) - (f_tt + f_bt)` (forces push the piston away from their wall).
//!
//! Architecture invariant: no I/O; every metric is `None` (or left out) when its
//! columns are missing, never a panic or a NaN.

use crate::run::Run;
use crate::signal;
use crate::ReportOptions;
use serde::{Deserialize, Serialize};

/// A value and the cycle angle where it occurs.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct AtAngle {
    pub value: f64,
    /// Cycle angle [deg], -360..360, 0 = firing TDC.
    pub angle_deg: f64,
}

/// A closed range of values.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct Range {
    pub min: f64,
    pub max: f64,
}

/// One main bearing.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct BearingMetrics {
    pub instance: String,
    /// Peak of the load magnitude [N] and where.
    pub peak_load_n: Option<AtAngle>,
    /// Time mean of the load magnitude [N].
    pub mean_load_n: Option<f64>,
    pub eccentricity_ratio: Option<Range>,
    pub sommerfeld: Option<Range>,
    pub friction_coefficient: Option<Range>,
    /// Radial clearance seen in the data, `e / eps` [m] (used for the orbit plot).
    pub clearance_m: Option<f64>,
}

/// The piston skirt.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct SkirtMetrics {
    /// Largest net lateral (side) force magnitude [N] and where.
    pub peak_side_force_n: Option<AtAngle>,
    /// Largest thrust-side normal force `f_tt + f_bt` [N].
    pub peak_thrust_force_n: Option<AtAngle>,
    /// Largest anti-thrust-side normal force `f_ta + f_ba` [N].
    pub peak_anti_thrust_force_n: Option<AtAngle>,
    /// Time mean of |friction| [N].
    pub mean_abs_friction_n: Option<f64>,
    /// Piston tilt range [rad].
    pub tilt_rad: Option<Range>,
}

/// The compression ring.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct RingMetrics {
    /// Peak lubricant pressure [Pa] and where.
    pub peak_pressure_pa: Option<AtAngle>,
    /// Highest contact temperature [K] and where.
    pub max_contact_temperature_k: Option<AtAngle>,
    /// Largest `t_contact - t_inlet` [K] and where.
    pub max_temperature_rise_k: Option<AtAngle>,
    pub viscosity_pa_s: Option<Range>,
    pub peclet: Option<Range>,
    /// Peak asperity load [N].
    pub peak_asperity_load_n: Option<AtAngle>,
    /// Time mean of |friction| [N].
    pub mean_abs_friction_n: Option<f64>,
}

/// One cylinder of a multi-cylinder run (instances `combustion_<c>`, `skirt_<c>`,
/// `ring_<c>`, as in `scenarios/i4_1800rpm.toml`).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct CylinderMetrics {
    /// Cylinder number (1-based).
    pub cylinder: usize,
    pub peak_gas_pressure_pa: Option<f64>,
    /// Minimum of the skirt's `h_min` [m].
    pub skirt_min_film_m: Option<f64>,
    /// Largest |skirt lateral force| [N].
    pub skirt_peak_side_force_n: Option<f64>,
    /// Time mean of the skirt's and the ring's `power_loss` [W].
    pub skirt_power_loss_w: Option<f64>,
    /// Minimum of the ring's `h_min` [m].
    pub ring_min_film_m: Option<f64>,
    pub ring_power_loss_w: Option<f64>,
}

/// Minimum film of one conjunction.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct FilmMinimum {
    /// e.g. `bearing_front`, `skirt top thrust`, `ring`.
    pub conjunction: String,
    /// The column it comes from.
    pub column: String,
    pub h_min_m: f64,
    pub angle_deg: f64,
}

/// Friction coefficient range of one conjunction.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct FrictionRange {
    pub conjunction: String,
    pub min: f64,
    pub max: f64,
    /// `column` or `computed` (see module docs).
    pub source: String,
}

/// Friction power loss of one conjunction.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct PowerShare {
    pub instance: String,
    /// Time mean of `power_loss` [W].
    pub mean_w: f64,
    /// `mean_w` / total of all conjunctions (None when the total is not positive).
    pub share: Option<f64>,
}

/// Amplitude of one engine order of a signal.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct OrderAmplitude {
    /// Engine order (1 = once per revolution).
    pub order: f64,
    /// Amplitude in the signal's unit (crank speed: rad/s; tilt acceleration: rad/s^2).
    pub amplitude: f64,
}

/// Cycle-to-cycle differences of the last two analysed cycles (see
/// [`EngineMetrics::cycle_to_cycle`]).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct CycleToCycle {
    pub speed: Option<f64>,
    pub bearing_load: Option<f64>,
}

/// Largest difference between the last two cycles of `y` at the same crank
/// angle (linear interpolation at the 720 half-degree midpoints of each
/// degree), divided by `scale(y)`. Angles the samples do not bracket are
/// skipped; None when more than a tenth of them are missing.
fn cycle_difference(phi: &[f64], y: &[f64], phi_end: f64, scale: impl Fn(&[f64]) -> f64) -> Option<f64> {
    let at = |target: f64| -> Option<f64> {
        let k = phi.windows(2).position(|w| w[0] <= target && target <= w[1])?;
        let (a, b) = (phi[k], phi[k + 1]);
        let s = if b > a { (target - a) / (b - a) } else { 0.0 };
        let v = y[k] + s * (y[k + 1] - y[k]);
        v.is_finite().then_some(v)
    };
    let (last, prev) = (phi_end - 720.0, phi_end - 1440.0);
    let mut worst: f64 = 0.0;
    let mut found = 0;
    for d in 0..720 {
        let off = d as f64 + 0.5;
        if let (Some(b), Some(a)) = (at(last + off), at(prev + off)) {
            worst = worst.max((b - a).abs());
            found += 1;
        }
    }
    let sc = scale(y);
    (sc > 0.0 && found >= 648).then(|| worst / sc)
}

/// Everything [`crate::engine_report`] returns; serialised under `"engine"` in summary.json.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct EngineMetrics {
    /// Whole cycles analysed (0: a partial record was analysed).
    pub cycles_analysed: usize,
    /// Unwrapped crank angle span analysed [deg].
    pub window_deg: [f64; 2],
    /// Time span analysed [s].
    pub window_time_s: [f64; 2],
    pub mean_speed_rpm: Option<f64>,
    /// (omega_max - omega_min) / omega_mean [-].
    pub speed_fluctuation: Option<f64>,
    /// Periodic steady state check: the largest difference between the last
    /// two analysed cycles at the same crank angle, of the crank speed
    /// (relative to its mean) and of each bearing's load magnitude
    /// (relative to its peak) [-]. None with fewer than two cycles.
    pub cycle_to_cycle: Option<CycleToCycle>,
    pub indicated_torque_nm: Option<f64>,
    pub brake_torque_nm: Option<f64>,
    pub peak_gas_pressure_pa: Option<AtAngle>,
    pub peak_gas_force_n: Option<AtAngle>,
    pub bearings: Vec<BearingMetrics>,
    pub skirt: Option<SkirtMetrics>,
    pub ring: Option<RingMetrics>,
    pub min_films: Vec<FilmMinimum>,
    pub friction_coefficients: Vec<FrictionRange>,
    pub power_loss: Vec<PowerShare>,
    pub power_loss_total_w: Option<f64>,
    /// Orders 0.5, 1, ..., 6 of the crank speed spectrum [rad/s].
    pub crank_speed_orders: Vec<OrderAmplitude>,
    /// Orders 0.5, 1, ..., 6 of the spectrum of the piston tilt acceleration
    /// `d2(piston_tilt)/dt2` [rad/s^2].
    pub tilt_acceleration_orders: Vec<OrderAmplitude>,
    /// Energy balance of each analysed cycle (empty without the crank train's work outputs).
    #[serde(default)]
    pub energy: crate::energy::EnergyBalance,
    /// Per cylinder of a multi-cylinder run (empty for a single cylinder).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cylinders: Vec<CylinderMetrics>,
    /// Orders 0.5, 1, ..., 12 of the crankshaft's torsional twist `<crank>.twist` (front
    /// throw against the flywheel) [rad]; empty without that column.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub twist_orders: Vec<OrderAmplitude>,
    /// Largest |twist| over the analysed cycles [rad].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub twist_peak_rad: Option<f64>,
    /// Columns the report looked for and did not find.
    pub missing_columns: Vec<String>,
    /// Repairs and limits of the analysis (dropped rows, partial cycles, failed plots).
    pub warnings: Vec<String>,
}

/// `y` with NaN where the sample has no crank angle (so extrema always have one).
fn placed(run: &Run, y: &[f64]) -> Vec<f64> {
    y.iter()
        .zip(run.phi())
        .map(|(v, p)| if p.is_finite() { *v } else { f64::NAN })
        .collect()
}

/// The largest value over the window and its cycle angle, refined to the vertex of
/// the parabola through the largest sample and its neighbours in crank angle
/// ([`signal::vertex`]), so that the figure does not depend on the output interval
/// to first order.
fn peak(run: &Run, y: &[f64]) -> Option<AtAngle> {
    let (_, (i, _)) = signal::min_max(&placed(run, y))?;
    Some(at_vertex(run, y, i))
}

/// The smallest value, refined as [`peak`].
fn lowest(run: &Run, y: &[f64]) -> Option<AtAngle> {
    let ((i, _), _) = signal::min_max(&placed(run, y))?;
    Some(at_vertex(run, y, i))
}

fn at_vertex(run: &Run, y: &[f64], i: usize) -> AtAngle {
    let (phi, value) = signal::vertex(run.phi(), y, i);
    AtAngle { value, angle_deg: signal::cycle_of(phi).1 }
}

fn range(y: &[f64]) -> Option<Range> {
    let ((_, lo), (_, hi)) = signal::min_max(y)?;
    Some(Range { min: lo, max: hi })
}

fn abs_mean(run: &Run, y: &[f64]) -> Option<f64> {
    let a: Vec<f64> = y.iter().map(|v| v.abs()).collect();
    run.window_mean(&a)
}

/// Friction coefficient range of a sliding conjunction: the unit's
/// `friction_coefficient` column if it has one, else `|friction| / load`; in both
/// cases only where the normal load exceeds 1 % of its peak (when the load is known).
fn coefficient_range(
    run: &Run,
    inst: &str,
    friction: Option<&[f64]>,
    load: Option<&[f64]>,
    load_name: &str,
) -> Option<FrictionRange> {
    let name = format!("{inst}.friction_coefficient");
    let (series, source): (Vec<f64>, String) = if run.has(&name) {
        let c = run.get(&name)?;
        match load {
            Some(l) => {
                let lmax = l
                    .iter()
                    .copied()
                    .filter(|v| v.is_finite())
                    .fold(0.0, f64::max);
                let masked = c
                    .iter()
                    .zip(l)
                    .map(|(v, w)| if *w > 0.01 * lmax { *v } else { f64::NAN })
                    .collect();
                (
                    masked,
                    "column (where the load exceeds 1 % of its peak)".into(),
                )
            }
            None => (c.to_vec(), "column".into()),
        }
    } else {
        (
            loaded_ratio(friction?, load?),
            format!("computed: |friction| / {load_name} (where it exceeds 1 % of its peak)"),
        )
    };
    let r = range(&series)?;
    Some(FrictionRange {
        conjunction: inst.to_string(),
        min: r.min,
        max: r.max,
        source,
    })
}

/// Ratio `|num| / den` where `den` exceeds 1 % of its peak; NaN elsewhere.
fn loaded_ratio(num: &[f64], den: &[f64]) -> Vec<f64> {
    let dmax = den
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    num.iter()
        .zip(den)
        .map(|(n, d)| {
            if *d > 0.01 * dmax && *d > 0.0 {
                n.abs() / d
            } else {
                f64::NAN
            }
        })
        .collect()
}

fn zip_map(a: &[f64], b: &[f64], f: impl Fn(f64, f64) -> f64) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| f(*x, *y)).collect()
}

/// Engine orders listed in the metrics: 0.5, 1, ..., 6.
pub fn listed_orders() -> Vec<f64> {
    (1..=12).map(|k| 0.5 * k as f64).collect()
}

/// The engine orders of the twist table: 0.5 to 12 (the first torsional mode of an
/// inline engine lies at several engine orders: the E6 inline-4's 193 Hz is order 6.5
/// at 1800 rpm).
pub fn twist_orders() -> Vec<f64> {
    (1..=24).map(|k| 0.5 * k as f64).collect()
}

/// Resolution of the uniform crank-angle grid used for spectra [deg]: the median
/// sample step, kept within 0.1..2 deg.
pub fn spectrum_step(run: &Run) -> f64 {
    let mut d: Vec<f64> = run
        .phi()
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|v| v.is_finite() && *v > 0.0)
        .collect();
    if d.is_empty() {
        return 1.0;
    }
    d.sort_by(f64::total_cmp);
    d[d.len() / 2].clamp(0.1, 2.0)
}

/// Spectrum of a window signal over the analysed angle span.
pub fn spectrum_of(run: &Run, y: &[f64]) -> Option<signal::Spectrum> {
    let span = run.window.phi_end - run.window.phi_start;
    let n = ((span / spectrum_step(run)).round() as usize).clamp(64, 1 << 20);
    signal::order_spectrum(run.phi(), y, run.window.phi_start, run.window.phi_end, n)
}

/// Computes all metrics of a loaded run.
pub fn compute(run: &Run, opts: &ReportOptions) -> EngineMetrics {
    let c = &opts.crank;
    let col = |inst: &str, var: &str| run.get(&format!("{inst}.{var}"));
    let time = run.time();
    let phi = run.phi();
    let (t0, t1) = (
        time.first().copied().unwrap_or(0.0),
        time.last().copied().unwrap_or(0.0),
    );

    // Crank speed.
    let omega = col(c, "omega");
    let mean_omega = match omega {
        Some(w) => run.window_mean(w),
        None => {
            let (p0, p1) = (
                phi.first().copied().unwrap_or(0.0),
                phi.last().copied().unwrap_or(0.0),
            );
            (t1 > t0).then(|| (p1 - p0).to_radians() / (t1 - t0))
        }
    };
    let mean_speed_rpm = mean_omega.map(|w| w * 60.0 / (2.0 * std::f64::consts::PI));
    let speed_fluctuation = omega.and_then(|w| {
        let ((_, lo), (_, hi)) = signal::min_max(w)?;
        let m = mean_omega?;
        (m.abs() > 0.0).then(|| (hi - lo) / m)
    });
    let cycle_to_cycle = (run.window.whole_cycles >= 2).then(|| {
        let end = run.window.phi_end;
        let speed = omega.and_then(|w| cycle_difference(phi, w, end, |y| signal::weighted_mean(time, y).unwrap_or(0.0).abs()));
        let bearing_load = opts
            .bearings
            .iter()
            .filter_map(|b| {
                let (fx, fy) = (col(&b.instance, "fx")?, col(&b.instance, "fy")?);
                let load: Vec<f64> = fx.iter().zip(fy).map(|(x, y)| x.hypot(*y)).collect();
                cycle_difference(phi, &load, end, |y| y.iter().cloned().filter(|v| v.is_finite()).fold(0.0, f64::max))
            })
            .reduce(f64::max);
        CycleToCycle { speed, bearing_load }
    });
    let orders_of = |s: Option<signal::Spectrum>| match s {
        Some(s) => listed_orders()
            .into_iter()
            .filter_map(|o| {
                Some(OrderAmplitude {
                    order: o,
                    amplitude: s.at_order(o)?,
                })
            })
            .collect(),
        None => Vec::new(),
    };
    let crank_speed_orders = orders_of(omega.and_then(|w| spectrum_of(run, w)));
    let tilt_acceleration_orders = orders_of(
        col(c, "piston_tilt").and_then(|t| spectrum_of(run, &signal::second_derivative(time, t))),
    );
    let twist = run.has(&format!("{c}.twist")).then(|| col(c, "twist")).flatten();
    let twist_orders = match twist.and_then(|t| spectrum_of(run, t)) {
        Some(s) => twist_orders().into_iter().filter_map(|o| Some(OrderAmplitude { order: o, amplitude: s.at_order(o)? })).collect(),
        None => Vec::new(),
    };
    let twist_peak_rad = twist.and_then(|t| {
        let abs: Vec<f64> = t.iter().map(|x| x.abs()).collect();
        peak(run, &abs).map(|a| a.value)
    });

    // Torques.
    let gas = &opts.combustion;
    let f_gas = col(gas, "f_gas");
    let dtheta =
        (phi.last().copied().unwrap_or(0.0) - phi.first().copied().unwrap_or(0.0)).to_radians();
    // From the crank train's cumulative gas work where it has one (exact: integrated
    // with its own steps); else the integral of the gas force's power over the
    // samples, whose trapezoid rule is off by O(dt^2) (at the E6's 2e-4 s output,
    // 1.4e-3 against the work output, measured).
    // Over the window's exact span (its whole cycles), the work interpolated at its ends.
    let work_gas = run.has(&format!("{c}.work_gas")).then(|| col(c, "work_gas")).flatten();
    let (a, b) = (run.window.phi_start, run.window.phi_end);
    let indicated_torque_nm = match work_gas {
        Some(w) if b > a && run.window.whole_cycles > 0 => {
            signal::at_angle(phi, w, a).zip(signal::at_angle(phi, w, b)).map(|(wa, wb)| (wb - wa) / (b - a).to_radians())
        }
        _ => None,
    }
    .or_else(|| f_gas.and_then(|f| {
        if dtheta <= 0.0 {
            return None;
        }
        if run.has(&format!("{c}.piston_v")) {
            let v = col(c, "piston_v")?;
            let p: Vec<f64> = zip_map(f, v, |a, b| -a * b);
            Some(signal::integral(time, &p) / dtheta)
        } else {
            let s = col(c, "piston_s")?;
            // integral f ds with s as the abscissa (s goes back and forth: integrate in samples).
            let mut w = 0.0;
            for i in 1..f.len().min(s.len()) {
                let t = 0.5 * (f[i] + f[i - 1]) * (s[i] - s[i - 1]);
                if t.is_finite() {
                    w += t;
                }
            }
            Some(w / dtheta)
        }
    }));
    // The crank-train unit reports the applied load as `load_torque_applied`; `load_torque`
    // is accepted too (a recorded constant parameter).
    let brake_torque_nm = ["load_torque_applied", "load_torque"]
        .iter()
        .find(|v| run.has(&format!("{c}.{v}")))
        .and_then(|v| col(c, v))
        // the crank-angle mean over the window's exact span: the dynamometer's work / angle
        .and_then(|t| signal::mean_between(phi, t, run.window.phi_start, run.window.phi_end));
    if brake_torque_nm.is_none() && !run.has(&format!("{c}.load_torque_applied")) {
        run.note_missing(format!(
            "{c}.load_torque_applied (or {c}.load_torque): no brake torque"
        ));
    }

    let peak_gas_pressure_pa = col(gas, "p_gas").and_then(|p| peak(run, p));
    let peak_gas_force_n = f_gas.and_then(|f| peak(run, f));

    let mut min_films = Vec::new();
    let mut friction_coefficients = Vec::new();
    let mut film = |conj: &str, column: String, y: Option<&[f64]>| {
        if let Some(a) = y.and_then(|y| lowest(run, y)) {
            min_films.push(FilmMinimum {
                conjunction: conj.to_string(),
                column,
                h_min_m: a.value,
                angle_deg: a.angle_deg,
            });
        }
    };

    // Bearings.
    let mut bearings = Vec::new();
    for b in &opts.bearings {
        let inst = &b.instance;
        if !run.has_instance(inst) {
            run.note_missing(format!("{inst}.* (no such instance in the results)"));
            continue;
        }
        let load = match (col(inst, "fx"), col(inst, "fy")) {
            (Some(fx), Some(fy)) => Some(zip_map(fx, fy, f64::hypot)),
            _ => None,
        };
        let eps = col(inst, "eccentricity_ratio");
        let clearance_m = match (
            col(c, &format!("{}_x", b.journal)),
            col(c, &format!("{}_y", b.journal)),
            eps,
        ) {
            (Some(x), Some(y), Some(e)) => {
                let mut r: Vec<f64> = (0..x.len().min(y.len()).min(e.len()))
                    .filter(|&i| e[i] > 0.02 && e[i].is_finite())
                    .map(|i| x[i].hypot(y[i]) / e[i])
                    .filter(|v| v.is_finite() && *v > 0.0)
                    .collect();
                r.sort_by(f64::total_cmp);
                r.get(r.len() / 2).copied()
            }
            _ => None,
        };
        film(inst, format!("{inst}.h_min"), col(inst, "h_min"));
        if let Some(r) = col(inst, "friction_coefficient").and_then(range) {
            friction_coefficients.push(FrictionRange {
                conjunction: inst.clone(),
                min: r.min,
                max: r.max,
                source: "column".into(),
            });
        }
        bearings.push(BearingMetrics {
            instance: inst.clone(),
            peak_load_n: load.as_deref().and_then(|l| peak(run, l)),
            mean_load_n: load.as_deref().and_then(|l| run.window_mean(l)),
            eccentricity_ratio: eps.and_then(range),
            sommerfeld: col(inst, "sommerfeld").and_then(range),
            friction_coefficient: col(inst, "friction_coefficient").and_then(range),
            clearance_m,
        });
    }

    // Skirt.
    let sk = &opts.skirt;
    let skirt = if run.has_instance(sk) {
        for (v, name) in [
            ("h_tt", "top thrust"),
            ("h_ta", "top anti-thrust"),
            ("h_bt", "bottom thrust"),
            ("h_ba", "bottom anti-thrust"),
        ] {
            film(&format!("{sk} {name}"), format!("{sk}.{v}"), col(sk, v));
        }
        let forces = (
            col(sk, "f_tt"),
            col(sk, "f_ta"),
            col(sk, "f_bt"),
            col(sk, "f_ba"),
        );
        let (mut side, mut thrust, mut anti, mut normal) = (None, None, None, None);
        if let (Some(tt), Some(ta), Some(bt), Some(ba)) = forces {
            let n = tt.len().min(ta.len()).min(bt.len()).min(ba.len());
            let th: Vec<f64> = (0..n).map(|i| tt[i] + bt[i]).collect();
            let an: Vec<f64> = (0..n).map(|i| ta[i] + ba[i]).collect();
            let sd: Vec<f64> = (0..n).map(|i| (an[i] - th[i]).abs()).collect();
            normal = Some(
                (0..n)
                    .map(|i| tt[i].abs() + ta[i].abs() + bt[i].abs() + ba[i].abs())
                    .collect::<Vec<f64>>(),
            );
            side = peak(run, &sd);
            thrust = peak(run, &th);
            anti = peak(run, &an);
        }
        let friction = col(sk, "friction");
        if let Some(fr) =
            coefficient_range(run, sk, friction, normal.as_deref(), "sum of normal forces")
        {
            friction_coefficients.push(fr);
        }
        Some(SkirtMetrics {
            peak_side_force_n: side,
            peak_thrust_force_n: thrust,
            peak_anti_thrust_force_n: anti,
            mean_abs_friction_n: friction.and_then(|f| abs_mean(run, f)),
            tilt_rad: col(c, "piston_tilt").and_then(range),
        })
    } else {
        run.note_missing(format!("{sk}.* (no such instance in the results)"));
        None
    };

    // Ring.
    let rg = &opts.ring;
    let ring = if run.has_instance(rg) {
        film(rg, format!("{rg}.h_min"), col(rg, "h_min"));
        let load = match (col(rg, "w_hydro"), col(rg, "w_asperity")) {
            (Some(h), Some(a)) => Some(zip_map(h, a, |x, y| x + y)),
            _ => None,
        };
        let friction = col(rg, "friction");
        if let Some(fr) =
            coefficient_range(run, rg, friction, load.as_deref(), "(w_hydro + w_asperity)")
        {
            friction_coefficients.push(fr);
        }
        let rise = match (col(rg, "t_contact"), col(rg, "t_inlet")) {
            (Some(tc), Some(ti)) => peak(run, &zip_map(tc, ti, |a, b| a - b)),
            _ => None,
        };
        Some(RingMetrics {
            peak_pressure_pa: col(rg, "p_max").and_then(|p| peak(run, p)),
            max_contact_temperature_k: col(rg, "t_contact").and_then(|t| peak(run, t)),
            max_temperature_rise_k: rise,
            viscosity_pa_s: col(rg, "viscosity").and_then(range),
            peclet: col(rg, "peclet").and_then(range),
            peak_asperity_load_n: col(rg, "w_asperity").and_then(|w| peak(run, w)),
            mean_abs_friction_n: friction.and_then(|f| abs_mean(run, f)),
        })
    } else {
        run.note_missing(format!("{rg}.* (no such instance in the results)"));
        None
    };

    // Power loss of every instance that reports one (thesis Fig. 7.29).
    let mut power_loss: Vec<PowerShare> = run
        .instances_with("power_loss")
        .into_iter()
        .filter_map(|inst| {
            let p = run.get(&format!("{inst}.power_loss"))?;
            Some(PowerShare {
                mean_w: run.window_mean(p)?,
                instance: inst,
                share: None,
            })
        })
        .collect();
    let total: f64 = power_loss.iter().map(|p| p.mean_w).sum();
    let power_loss_total_w = (!power_loss.is_empty()).then_some(total);
    if total > 0.0 {
        for p in &mut power_loss {
            p.share = Some(p.mean_w / total);
        }
    }
    if power_loss.is_empty() {
        run.note_missing("*.power_loss (no instance reports a power loss)".into());
    }

    let cylinders = cylinders(run, &mut min_films);
    let energy = crate::energy::balance(run, opts);
    let mut warnings = run.warnings.clone();
    for (k, e) in energy.cycles.iter().enumerate() {
        if e.kinetic_relative().abs() > crate::energy::PERIODIC_KINETIC_ENERGY {
            warnings.push(format!(
                "not periodic: in analysed cycle {} the kinetic energy changed by {:+.2} J, {:.3} % of the indicated work (a periodic steady state allows {} %); settle longer (settle_cycles, or settle_tolerance with settle_energy)",
                k + 1,
                e.kinetic_energy_change_j,
                100.0 * e.kinetic_relative(),
                100.0 * crate::energy::PERIODIC_KINETIC_ENERGY
            ));
        }
        if e.residual_relative().abs() > 1e-3 {
            warnings.push(format!(
                "the energy balance of analysed cycle {} does not close: residual {:+.3} J, {:.3} % of the indicated work",
                k + 1,
                e.residual_j,
                100.0 * e.residual_relative()
            ));
        }
    }
    if let Some(s) = &run.summary {
        if let Some(st) = s.get("status").and_then(|v| v.as_str()) {
            if st != "completed" {
                warnings.push(format!("run status: {st}{}", failure_text(s)));
            }
        }
    }

    EngineMetrics {
        cycles_analysed: run.window.whole_cycles,
        window_deg: [run.window.phi_start, run.window.phi_end],
        window_time_s: [t0, t1],
        mean_speed_rpm,
        speed_fluctuation,
        cycle_to_cycle,
        indicated_torque_nm,
        brake_torque_nm,
        peak_gas_pressure_pa,
        peak_gas_force_n,
        bearings,
        skirt,
        ring,
        min_films,
        friction_coefficients,
        power_loss,
        power_loss_total_w,
        crank_speed_orders,
        tilt_acceleration_orders,
        energy,
        cylinders,
        twist_orders,
        twist_peak_rad,
        missing_columns: run.missing(),
        warnings,
    }
}

/// The cylinders `c = 1, 2, ...` whose `combustion_<c>`, `skirt_<c>` or `ring_<c>` is in the
/// results; their skirt and ring minimum films also go to `min_films`.
fn cylinders(run: &Run, min_films: &mut Vec<FilmMinimum>) -> Vec<CylinderMetrics> {
    let mut out = Vec::new();
    for c in 1.. {
        let (gas, sk, rg) = (format!("combustion_{c}"), format!("skirt_{c}"), format!("ring_{c}"));
        if ![&gas, &sk, &rg].iter().any(|i| run.has_instance(i)) {
            break;
        }
        let col = |inst: &str, v: &str| run.has(&format!("{inst}.{v}")).then(|| run.get(&format!("{inst}.{v}"))).flatten();
        let mut low = |inst: &str| {
            let a = col(inst, "h_min").and_then(|y| lowest(run, y))?;
            min_films.push(FilmMinimum { conjunction: inst.to_string(), column: format!("{inst}.h_min"), h_min_m: a.value, angle_deg: a.angle_deg });
            Some(a.value)
        };
        let (skirt_min_film_m, ring_min_film_m) = (low(&sk), low(&rg));
        out.push(CylinderMetrics {
            cylinder: c,
            peak_gas_pressure_pa: col(&gas, "p_gas").and_then(|y| peak(run, y)).map(|a| a.value),
            skirt_min_film_m,
            skirt_peak_side_force_n: col(&sk, "lateral_force").and_then(|y| y.iter().map(|v| v.abs()).filter(|v| v.is_finite()).reduce(f64::max)),
            skirt_power_loss_w: col(&sk, "power_loss").and_then(|y| run.window_mean(y)),
            ring_min_film_m,
            ring_power_loss_w: col(&rg, "power_loss").and_then(|y| run.window_mean(y)),
        });
    }
    out
}

/// ": unit X failed at t = ..., cycle angle ... deg: message" from a summary's `failure`.
pub fn failure_text(summary: &serde_json::Value) -> String {
    let Some(f) = summary.get("failure") else {
        return String::new();
    };
    let mut s = String::new();
    if let Some(u) = f.get("unit").and_then(|v| v.as_str()) {
        s.push_str(&format!(": unit `{u}`"));
    }
    if let Some(t) = f.get("time").and_then(|v| v.as_f64()) {
        s.push_str(&format!(" at t = {t:.6} s"));
    }
    if let Some(a) = f.get("cycle_angle_deg").and_then(|v| v.as_f64()) {
        s.push_str(&format!(" (cycle angle {a:.1} deg)"));
    }
    if let Some(m) = f.get("message").and_then(|v| v.as_str()) {
        s.push_str(&format!(": {m}"));
    }
    s
}

#[cfg(test)]
mod cycle_tests {
    use super::cycle_difference;

    #[test]
    fn a_drifting_signal_differs_by_its_drift_per_cycle() {
        // y = 1 + phi / 7200 grows by 0.1 per 720 deg cycle: the difference of the
        // last two cycles is 0.1, relative to a scale of 2 -> 0.05.
        let phi: Vec<f64> = (0..=2160).map(|k| k as f64).collect();
        let y: Vec<f64> = phi.iter().map(|p| 1.0 + p / 7200.0).collect();
        let d = cycle_difference(&phi, &y, 2160.0, |_| 2.0).unwrap();
        assert!((d - 0.05).abs() < 1e-12, "{d}");
        // A periodic one: zero.
        let y: Vec<f64> = phi.iter().map(|p| (p / 720.0 * std::f64::consts::TAU).sin()).collect();
        assert!(cycle_difference(&phi, &y, 2160.0, |_| 1.0).unwrap() < 1e-12);
        // Fewer than two cycles of data: none.
        assert!(cycle_difference(&phi[..1000], &y[..1000], 999.0, |_| 1.0).is_none());
    }
}
