//! The error estimate of a step from the coupling defects.
//!
//! After a step, for every connection the master compares the extrapolated
//! input the receiving unit used, evaluated at the step end, `P(t + h)`, with
//! the output the source actually produced there, `y(t + h)`. This defect is
//! the difference between the extrapolation of order `p` and the
//! interpolation of order `p` that includes the new point, i.e. an estimate of
//! the local error of the coupling variables of order `h^(p+1)` (Schierz,
//! Arnold, Clauss, "Co-simulation with communication step size control in an
//! FMI compatible master algorithm", Proc. 9th Int. Modelica Conf., 2012,
//! sec. 3). It is weighted component-wise by `atol + rtol * max(|y|, |P|)`
//! (`atol` per connection, [`crate::system::InputPlan::atol`]) and reduced to
//! one number `err` with the RMS norm (default) or the max norm. The
//! connection with the largest weighted defect is the one that limits the
//! step (`limiting_signals` in the summary). Discrete connections
//! (`InputPlan::discrete`) are held, not extrapolated: a jump there is an
//! event, not an error a smaller step would reduce, so they are left out.
//!
//! After a step accepted as carrying a jump, the history of the jumping
//! outputs is restarted at the jump ([`Master::restart_history_at_jump`]).
//!
//! Architecture invariant: reads values and writes nothing but the history
//! at a jump; never calls a unit and never decides on the step (the
//! [`super::controller`] does).

use super::Master;
use crate::scenario::{ErrorControl, Norm};

impl Master<'_> {

    /// `"src.output -> dst.input"` for input `j` of unit `u`.
    pub(super) fn connection_name(&self, u: usize, j: usize) -> String {
        let p = &self.sys.units[u];
        let i = &p.inputs[j];
        let src = &self.sys.units[i.src_unit];
        format!("{}.{} -> {}.{}", src.name, src.output_names[i.src_out], p.name, i.name)
    }

    /// Defect of input `j` of unit `u` after a step (the source's actual output
    /// minus the prediction the unit used) and the same weighted by
    /// `atol + rtol * max(|y|, |P|)`, signed.
    pub(super) fn defect(&self, u: usize, j: usize, c: &ErrorControl) -> (f64, f64) {
        let i = &self.sys.units[u].inputs[j];
        let y = self.out[i.src_unit][i.src_out];
        let pr = self.scratch[u].pred_end[j];
        let d = y - pr;
        (d, d / (i.atol + c.rtol * y.abs().max(pr.abs())).max(f64::MIN_POSITIVE))
    }

    /// The coupling variable with the largest weighted defect in the last step.
    pub(super) fn worst_connection(&self, c: &ErrorControl) -> (String, String) {
        let mut worst = (0.0, String::new(), String::new());
        for (u, p) in self.sys.units.iter().enumerate() {
            for j in (0..p.inputs.len()).filter(|&j| !p.inputs[j].discrete) {
                let (d, e) = self.defect(u, j, c);
                let e = e.abs();
                if e >= worst.0 {
                    let source = self.sys.units[p.inputs[j].src_unit].name.clone();
                    worst = (e, format!("{} (defect {d:e}, weighted {e:.3})", self.connection_name(u, j)), source);
                }
            }
        }
        (worst.1, worst.2)
    }

    /// Weighted error of the coupling defect after a step, and the (unit, input)
    /// with the largest weighted defect.
    pub(super) fn error_estimate(&self, c: &ErrorControl) -> (f64, Option<(usize, usize)>) {
        let mut sum = 0.0;
        let mut max: f64 = 0.0;
        let mut argmax = None;
        let mut count = 0usize;
        for (u, p) in self.sys.units.iter().enumerate() {
            // Discrete signals are held; their jumps are no coupling error.
            for j in (0..p.inputs.len()).filter(|&j| !p.inputs[j].discrete) {
                let e = self.defect(u, j, c).1;
                sum += e * e;
                if e.abs() > max {
                    max = e.abs();
                    argmax = Some((u, j));
                }
                count += 1;
            }
        }
        let e = match c.norm {
            Norm::Rms if count > 0 => (sum / count as f64).sqrt(),
            Norm::Rms => 0.0,
            Norm::Max => max,
        };
        (e, argmax)
    }

    /// After a step accepted as carrying a jump: restart the extrapolation
    /// of every source output whose connection failed the test (weighted
    /// defect above 1) at the jump, moving its older history points by the
    /// defect, so that no polynomial spans the jump and the order is kept.
    pub(super) fn restart_history_at_jump(&mut self, c: &ErrorControl) {
        let mut moved: Vec<(usize, usize)> = Vec::new();
        for (u, p) in self.sys.units.iter().enumerate() {
            for (j, i) in p.inputs.iter().enumerate().filter(|(_, i)| !i.discrete) {
                let (d, w) = self.defect(u, j, c);
                let src = (i.src_unit, i.src_out);
                if w.abs() > 1.0 && !moved.contains(&src) {
                    moved.push(src);
                    self.hist.shift_older(src.0, src.1, d);
                }
            }
        }
    }

    /// The `jumps` of [`Outcome`]: per connection with at least one, how many
    /// steps carried a jump of it, most first.
    pub(super) fn jump_summary(&self) -> Vec<(String, u64)> {
        let mut v = Vec::new();
        for (u, p) in self.sys.units.iter().enumerate() {
            for j in 0..p.inputs.len() {
                let n = self.scratch[u].jumps[j];
                if n > 0 {
                    v.push((self.connection_name(u, j), n));
                }
            }
        }
        v.sort_by(|x, y| y.1.cmp(&x.1).then_with(|| x.0.cmp(&y.0)));
        v
    }

    /// The `limiting` statistics of [`Outcome`], most frequent first.
    pub(super) fn limiting_summary(&self) -> Vec<(String, u64, u64)> {
        let mut v = Vec::new();
        for (u, p) in self.sys.units.iter().enumerate() {
            for j in 0..p.inputs.len() {
                let [a, r] = self.scratch[u].limiting[j];
                if a + r > 0 {
                    v.push((self.connection_name(u, j), a, r));
                }
            }
        }
        v.sort_by(|x, y| (y.1 + y.2).cmp(&(x.1 + x.2)).then_with(|| x.0.cmp(&y.0)));
        v
    }
}
