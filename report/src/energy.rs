//! The energy balance of each analysed engine cycle, from the crank train's
//! cumulative work outputs (`crank.work_*`, integrated inside the unit over its
//! own steps) and its `kinetic_energy` and `potential_energy`:
//!
//! ```text
//! indicated work = sum of conjunction losses + dynamometer work + dKE + dPE + residual
//! W_gas          = -(W_mb1 + W_mb2 + W_skirt + W_ring + W_other) - W_load + dKE + dPE + residual
//! ```
//!
//! (each `W_x` is the work the input `x` did on the crank train over the cycle;
//! a loss is minus it). All terms are taken at the exact cycle boundaries by
//! linear interpolation in the crank angle, so the kinetic energy's swing
//! within a cycle cancels. The periodic steady state is judged by `dKE / W_gas`
//! per cycle (below 0.1 %: [`PERIODIC_KINETIC_ENERGY`]).
//!
//! Must never: read anything but the run's columns, or panic on missing ones
//! (no balance then).

use crate::run::Run;
use crate::signal;
use crate::ReportOptions;
use serde::{Deserialize, Serialize};

/// The kinetic energy may change by at most this fraction of the indicated work
/// per cycle in a periodic steady state.
pub const PERIODIC_KINETIC_ENERGY: f64 = 1e-3;

/// One term of the balance.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct EnergyTerm {
    /// What it is: an instance (`bearing_front`, `skirt`, `ring`) or a named internal loss.
    pub name: String,
    /// The crank-train column it comes from.
    pub column: String,
    /// Energy dissipated over the cycle [J] (minus the work done on the crank train).
    pub loss_j: f64,
}

/// The balance of one cycle.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct CycleEnergy {
    /// Unwrapped crank angle of the cycle [deg].
    pub window_deg: [f64; 2],
    /// Indicated work: work of the gas force on the piston [J].
    pub indicated_work_j: f64,
    /// Losses per conjunction (and internal damping) [J].
    pub losses: Vec<EnergyTerm>,
    /// Work absorbed by the dynamometer [J].
    pub dyno_work_j: f64,
    /// Change of kinetic energy over the cycle [J].
    pub kinetic_energy_change_j: f64,
    /// Change of potential energy (gravity, springs, strain) over the cycle [J].
    pub potential_energy_change_j: f64,
    /// Indicated work minus everything it went into [J].
    pub residual_j: f64,
}

impl CycleEnergy {
    /// Total conjunction losses [J].
    pub fn total_loss_j(&self) -> f64 {
        self.losses.iter().map(|t| t.loss_j).sum()
    }
    /// Residual relative to the indicated work.
    pub fn residual_relative(&self) -> f64 {
        self.residual_j / self.indicated_work_j.abs().max(f64::MIN_POSITIVE)
    }
    /// Kinetic energy change relative to the indicated work.
    pub fn kinetic_relative(&self) -> f64 {
        self.kinetic_energy_change_j / self.indicated_work_j.abs().max(f64::MIN_POSITIVE)
    }
}

/// The balance of every analysed whole cycle (empty when the columns are missing).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
pub struct EnergyBalance {
    pub cycles: Vec<CycleEnergy>,
    /// Mean friction torque over the analysed cycles [N m]: total losses / (4 pi per cycle).
    pub mean_friction_torque_nm: Option<f64>,
}

/// The energy balance of the analysed cycles of `run`.
pub fn balance(run: &Run, opts: &ReportOptions) -> EnergyBalance {
    let c = &opts.crank;
    let phi = run.phi();
    // `has` first: a run without the energy outputs is not "missing" anything.
    let col = |v: &str| {
        let name = format!("{c}.{v}");
        if run.has(&name) {
            run.get(&name)
        } else {
            None
        }
    };
    let (Some(gas), Some(ke)) = (col("work_gas"), col("kinetic_energy")) else {
        return EnergyBalance::default();
    };
    let pe = col("potential_energy");
    let load = col("work_load");
    // Every other cumulative work output is a loss term, named after what it comes from.
    let prefix = format!("{c}.work_");
    let mut loss_columns: Vec<(String, String)> = run
        .table
        .names
        .iter()
        .filter_map(|n| n.strip_prefix(&prefix).map(|s| (s.to_string(), n.clone())))
        .filter(|(s, _)| s != "gas" && s != "load")
        .collect();
    loss_columns.sort();
    let label = |short: &str| -> String {
        if let Some(b) = opts.bearings.iter().find(|b| b.journal == short) {
            return b.instance.clone();
        }
        match short {
            "skirt" => opts.skirt.clone(),
            "ring" => opts.ring.clone(),
            other => other.replace('_', " "),
        }
    };
    let mut cycles = Vec::new();
    for k in 0..run.window.whole_cycles {
        let a = run.window.phi_start + 720.0 * k as f64;
        let b = a + 720.0;
        let d = |y: &[f64]| Some(signal::at_angle(phi, y, b)? - signal::at_angle(phi, y, a)?);
        let (Some(w_gas), Some(dke)) = (d(gas), d(ke)) else { continue };
        let dpe = pe.and_then(d).unwrap_or(0.0);
        let w_load = load.and_then(d).unwrap_or(0.0);
        let mut losses = Vec::new();
        for (short, name) in &loss_columns {
            if let Some(w) = run.get(name).and_then(d) {
                losses.push(EnergyTerm { name: label(short), column: name.clone(), loss_j: -w });
            }
        }
        let total_loss: f64 = losses.iter().map(|t| t.loss_j).sum();
        let dyno = -w_load;
        cycles.push(CycleEnergy {
            window_deg: [a, b],
            indicated_work_j: w_gas,
            losses,
            dyno_work_j: dyno,
            kinetic_energy_change_j: dke,
            potential_energy_change_j: dpe,
            residual_j: w_gas - total_loss - dyno - dke - dpe,
        });
    }
    let mean_friction_torque_nm = (!cycles.is_empty())
        .then(|| cycles.iter().map(CycleEnergy::total_loss_j).sum::<f64>() / (cycles.len() as f64 * 4.0 * std::f64::consts::PI));
    EnergyBalance { cycles, mean_friction_torque_nm }
}
