//! One loaded run: the results table, the crank angle of every sample and the
//! analysed window (the last whole cycles), with column access that records
//! which columns were asked for and missing (the report lists them).
//!
//! Architecture invariant: read-only over the table; no I/O besides reading
//! `results.csv` and `summary.json`.

use crate::signal::{self, Window};
use crate::table::Table;
use crate::{ReportError, ReportOptions};
use std::cell::RefCell;
use std::collections::BTreeSet;
use std::path::Path;

/// A run folder loaded and placed in the engine cycle.
pub struct Run {
    pub table: Table,
    /// Unwrapped crank angle of every row [deg] (NaN where `theta` is not finite).
    pub phi: Vec<f64>,
    pub window: Window,
    /// `summary.json` of the run, when present and readable.
    pub summary: Option<serde_json::Value>,
    pub warnings: Vec<String>,
    missing: RefCell<BTreeSet<String>>,
}

impl Run {
    /// Reads `dir/results.csv` (and `dir/summary.json` if there) and picks the last
    /// `opts.cycles` whole cycles.
    pub fn load(dir: &Path, opts: &ReportOptions) -> Result<Run, ReportError> {
        let path = dir.join("results.csv");
        let table = Table::read(&path)?;
        let theta_name = format!("{}.theta", opts.crank);
        let theta = table
            .col(&theta_name)
            .ok_or_else(|| ReportError::MissingColumn {
                path: path.clone(),
                column: theta_name.clone(),
            })?;
        let phi: Vec<f64> = theta.iter().map(|t| t.to_degrees()).collect();
        let window = signal::choose_window(&phi, opts.cycles)
            .ok_or_else(|| ReportError::NoData { path: path.clone() })?;
        let mut warnings = table.warnings.clone();
        if window.whole_cycles == 0 {
            warnings.push(format!(
                "no complete engine cycle recorded: analysed the partial record from {:.1} to {:.1} deg (cycle means and spectra are not cycle averages)",
                window.phi_start, window.phi_end
            ));
        } else if window.whole_cycles < opts.cycles {
            warnings.push(format!(
                "only {} complete cycle(s) recorded ({} asked): analysed those",
                window.whole_cycles, opts.cycles
            ));
        }
        let summary = std::fs::read_to_string(dir.join("summary.json"))
            .ok()
            .and_then(|s| serde_json::from_str(&s).ok());
        Ok(Run {
            table,
            phi,
            window,
            summary,
            warnings,
            missing: RefCell::new(BTreeSet::new()),
        })
    }

    /// Column `name` restricted to the analysed window; records it as missing if absent
    /// or if it holds no finite value in the window.
    pub fn get(&self, name: &str) -> Option<&[f64]> {
        match self.table.col(name) {
            Some(c) => {
                let s = &c[self.window.rows.clone()];
                if s.iter().any(|v| v.is_finite()) {
                    Some(s)
                } else {
                    self.missing
                        .borrow_mut()
                        .insert(format!("{name} (no finite value)"));
                    None
                }
            }
            None => {
                self.missing.borrow_mut().insert(name.to_string());
                None
            }
        }
    }

    /// Whether the column exists (does not record a miss).
    pub fn has(&self, name: &str) -> bool {
        self.table.col(name).is_some()
    }

    /// Whether any column belongs to instance `inst`.
    pub fn has_instance(&self, inst: &str) -> bool {
        let prefix = format!("{inst}.");
        self.table.names.iter().any(|n| n.starts_with(&prefix))
    }

    /// Records a missing item for the report.
    pub fn note_missing(&self, what: String) {
        self.missing.borrow_mut().insert(what);
    }

    /// Unwrapped crank angle over the window [deg].
    pub fn phi(&self) -> &[f64] {
        &self.phi[self.window.rows.clone()]
    }

    /// Time over the window [s].
    pub fn time(&self) -> &[f64] {
        &self.table.columns[0][self.window.rows.clone()]
    }

    /// Time mean of window values `y` over exactly the window's angle span
    /// (its whole cycles; [`signal::mean_between`] in time, the ends placed by
    /// interpolating time in the crank angle); over the samples alone
    /// ([`signal::weighted_mean`]) for a partial window.
    pub fn window_mean(&self, y: &[f64]) -> Option<f64> {
        let (t, phi) = (self.time(), self.phi());
        if self.window.whole_cycles == 0 {
            return signal::weighted_mean(t, y);
        }
        let ta = signal::at_angle(phi, t, self.window.phi_start)?;
        let tb = signal::at_angle(phi, t, self.window.phi_end)?;
        signal::mean_between(t, y, ta, tb)
    }

    /// The columns asked for and not found so far, sorted.
    pub fn missing(&self) -> Vec<String> {
        self.missing.borrow().iter().cloned().collect()
    }

    /// Instances that have column `inst.var`, in file order.
    pub fn instances_with(&self, var: &str) -> Vec<String> {
        let suffix = format!(".{var}");
        self.table
            .names
            .iter()
            .filter_map(|n| n.strip_suffix(&suffix).map(str::to_string))
            .collect()
    }

    /// Splits the window into per-cycle segments of (cycle angle, value) for plotting,
    /// values mapped by `f`; points with a non-finite value break the line.
    pub fn segments(&self, y: &[f64], f: impl Fn(f64) -> f64) -> Vec<Vec<(f64, f64)>> {
        let phi = self.phi();
        let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
        let mut cur: Vec<(f64, f64)> = Vec::new();
        let mut cur_k = None;
        for i in 0..phi.len().min(y.len()) {
            let v = f(y[i]);
            if !phi[i].is_finite() || !v.is_finite() {
                if cur.len() > 1 {
                    out.push(std::mem::take(&mut cur));
                }
                cur.clear();
                continue;
            }
            let (k, a) = signal::cycle_of(phi[i]);
            if cur_k != Some(k) {
                if cur.len() > 1 {
                    out.push(std::mem::take(&mut cur));
                }
                cur.clear();
                cur_k = Some(k);
            }
            cur.push((a, v));
        }
        if cur.len() > 1 {
            out.push(cur);
        }
        out
    }
}
