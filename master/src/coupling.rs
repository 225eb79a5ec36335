//! Interface-Jacobian coupling of a force unit and a motion unit: large,
//! stable macro steps across stiff force laws (oil films, contacts) that live
//! in a different unit than the bodies they act on. Explicitly exchanged, a
//! link of stiffness `K` and damping `C` on a mass `m` is stable only for
//! `h < min(2 C / K, 2 m / C)`.
//!
//! At every attempt the master takes the force unit's Jacobian `J = dF/dk`
//! (`fmi2GetDirectionalDerivative`, knowns its coupled kinematic inputs) and
//! sets it on the motion unit's `<F_in>__d_<k>` inputs ([`partial_name`]); the
//! motion unit integrates `F(t) = F_in(t) + J (k(t) - k(t0))` implicitly. The
//! coupled force input is `F_in = P_F - J (P_k - k(t0))` (`P_F`, `P_k` the
//! extrapolations), and its defect is taken against the linearised prediction
//! `P_F(h) + J (k(t0 + h) - P_k(h))`. Sources: Kübler and Schiehlen, Math.
//! Comput. Model. Dyn. Syst. 6(2), 2000 (applied-force coupling with the force
//! Jacobian); Sadjina et al., "Interface Jacobian-based co-simulation" (2017)
//! and Engineering with Computers 33, 2017 (non-iterative step control). The
//! derivation, what the master does on a coupled interface and the method's
//! limits: docs/model.md section 9.
//!
//! Architecture invariant: no FMU calls and nothing imported from the rest of
//! the crate but the plain [`VarRef`] that names a variable: the method's data
//! and arithmetic only; [`crate::system`] validates a `[[coupling]]` into a
//! [`CouplingPlan`], [`crate::algorithm`] calls the units.

use crate::fmi::md::VarRef;

/// Separator of the linearisation inputs: `<F_in>__d_<k>`.
pub const SEPARATOR: &str = "__d_";

/// Name of the motion unit's input carrying `dF_in/dk`.
pub fn partial_name(force_input: &str, kinematic_output: &str) -> String {
    format!("{force_input}{SEPARATOR}{kinematic_output}")
}

/// A coupled force connection.
#[derive(Clone, Debug)]
pub struct CoupledForce {
    /// Index into the motion unit's `inputs` (the `F_in` it feeds).
    pub input: usize,
    /// Index into [`CouplingPlan::unknowns`].
    pub unknown: usize,
}

/// One `<F_in>__d_<k>` input of the motion unit.
#[derive(Clone, Debug)]
pub struct Partial {
    /// The input in the motion unit.
    pub vr: VarRef,
    /// Its name, `<F_in>__d_<k>`.
    pub name: String,
    /// Index into [`CouplingPlan::forces`].
    pub force: usize,
    /// Index into [`CouplingPlan::knowns`].
    pub known: usize,
}

/// A validated `[[coupling]]`.
#[derive(Clone, Debug)]
pub struct CouplingPlan {
    /// Index of the force unit (providing the directional derivatives) in `System::units`.
    pub force_unit: usize,
    /// Index of the motion unit (receiving the `__d_` inputs) in `System::units`.
    pub motion_unit: usize,
    /// Force unit outputs differentiated (value references).
    pub unknowns: Vec<VarRef>,
    /// Force unit inputs differentiated against (value references).
    pub knowns: Vec<VarRef>,
    /// For each known: the motion unit's output (index into its `outputs`) feeding it.
    pub known_src: Vec<usize>,
    /// Coupled force connections that have at least one partial input.
    pub forces: Vec<CoupledForce>,
    /// The motion unit's `<F_in>__d_<k>` inputs this coupling sets at every attempt.
    pub partials: Vec<Partial>,
    /// Scenario line, for messages.
    pub line: usize,
}

/// Runtime state of one coupling (owned by the master).
#[derive(Clone, Debug)]
pub(crate) struct CouplingState {
    /// `J[f][k]` flattened as `f * knowns + k` over `unknowns` x `knowns`.
    pub jac: Vec<f64>,
    pub seed: Vec<f64>,
    pub column: Vec<f64>,
    pub partial_vrs: Vec<VarRef>,
    pub partial_values: Vec<f64>,
}

impl CouplingState {
    pub fn new(p: &CouplingPlan) -> CouplingState {
        CouplingState {
            jac: vec![0.0; p.unknowns.len() * p.knowns.len()],
            seed: vec![0.0; p.knowns.len()],
            column: vec![0.0; p.unknowns.len()],
            partial_vrs: p.partials.iter().map(|q| q.vr).collect(),
            partial_values: vec![0.0; p.partials.len()],
        }
    }

    /// `dF_unknown / dk_known`.
    pub fn get(&self, p: &CouplingPlan, unknown: usize, known: usize) -> f64 {
        self.jac[unknown * p.knowns.len() + known]
    }
}

/// The linearised prediction of a coupled force at the step end:
/// `F(t0) + sum_k J[f][k] (k(t0 + h) - k(t0))` over the partials the motion unit has.
pub fn predict(f0: f64, terms: impl Iterator<Item = (f64, f64, f64)>) -> f64 {
    // Each term: (dF/dk, k(t0 + h), k(t0)).
    let mut f = f0;
    for (j, k1, k0) in terms {
        f += j * (k1 - k0);
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn partial_names_follow_the_convention() {
        // The naming convention: `<F_in>__d_<k>`.
        assert_eq!(partial_name("mb1_fx", "mb1_x"), "mb1_fx__d_mb1_x");
        assert_eq!(partial_name("f_c", "v1"), "f_c__d_v1");
    }

    #[test]
    fn prediction_is_the_first_order_taylor_polynomial() {
        // For a linear force F = 3 - 2 x - 5 v the linearisation is exact:
        // F(x = 0.5, v = 0.25) from F(0, 0) = 3 with J = (-2, -5).
        let f = |x: f64, v: f64| 3.0 - 2.0 * x - 5.0 * v;
        let p = predict(
            f(0.0, 0.0),
            [(-2.0, 0.5, 0.0), (-5.0, 0.25, 0.0)].into_iter(),
        );
        assert_eq!(p, f(0.5, 0.25));
    }
}
