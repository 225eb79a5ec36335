//! Interface-Jacobian coupling of a force unit and a motion unit:
//! large, stable macro steps across stiff force laws (oil films, contacts)
//! that live in a different unit than the bodies they act on.
//!
//! # The problem
//! A stiff force law `F(k)` (stiffness `K = dF/dx`, damping `C = dF/dv`)
//! passed explicitly between units is held (or extrapolated) over the macro
//! step while the body it acts on moves. For a body of mass `m` on such a
//! link with zero-order hold the step map of (position, velocity) has the
//! characteristic polynomial `z^2 - (2 - a/2 - b) z + (1 + a/2 - b)` with
//! `a = K h^2 / m`, `b = C h / m` (exact integration of the body under the
//! held force, the far end of the link fixed), so the co-simulation is stable
//! only for `h < min(2 C / K, 2 m / C)` (Jury criterion), however accurate
//! the units are - the master's `tests/coupling.rs` checks this limit
//! numerically. For the E6 main bearings that is a few microseconds.
//!
//! # The method
//! The force unit (`force = "..."` in `[[coupling]]`) declares
//! `providesDirectionalDerivative`; the motion unit (`motion = "..."`) has,
//! for a force output `F_out` connected to its input `F_in` and a kinematic
//! output `k` of its own connected to an input `k_in` of the force unit, a
//! Real input named `<F_in>__d_<k>` ([`partial_name`]) meaning `dF/dk` at the
//! step start. At every step start `t0` (after the states are saved, before
//! any `fmi2DoStep`, and again on every retry, from the restored state) the
//! master calls `fmi2GetDirectionalDerivative` on the force unit at the current
//! point - unknowns its coupled force outputs, knowns its coupled kinematic
//! inputs, one call per known with a unit seed - and sets the columns of that
//! Jacobian `J` on the motion unit's `<F_in>__d_<k>` inputs. The motion unit
//! integrates its step with the linearised force
//!
//! `F(t) = F_in(t) + sum_k dF/dk (k(t) - k(t0))`, `t` in `[t0, t0 + h]`,
//!
//! with `F_in(t)` the input polynomial the master passes (value and, for
//! `canInterpolateInputs` units, derivatives) and `k(t0)` its own output at
//! the step start, inside its own implicit (or
//! exact) integrator, so the stiffness and damping of the link enter its
//! stability function implicitly: the link no longer limits the macro step.
//! This is the linearly implicit treatment of applied-force coupling of
//! Kübler and Schiehlen ("Two methods of simulator coupling", Math. Comput.
//! Model. Dyn. Syst. 6(2), 2000: applied-force coupling where the force
//! Jacobian is passed along with the force), with the interface Jacobian taken
//! from the force unit as in Sadjina, Kyllingstad, Pedersen, Skjong et al.,
//! "Interface Jacobian-based co-simulation" (2017); the step size stays
//! controlled by a non-iterative residual of the coupling at the step end, as
//! in Sadjina, Kyllingstad, Skjong, Pedersen, "Energy conservation and power
//! bonds in co-simulations: non-iterative adaptive step size control and
//! error estimation", Engineering with Computers 33, 2017 (there the energy
//! residual of a power bond; here the force defect below).
//!
//! # What the master does differently on a coupled interface
//! - Coupled force connections (force unit -> motion unit) get the polynomial
//!   `F_in(tau) = P_F(tau) - sum_k J (P_k(tau) - k(t0))`, with `P_F`, `P_k` the
//!   configured extrapolations (order `p`) of the force and of the kinematics
//!   from the accepted history, so the motion unit uses
//!   `F = P_F + sum_k J (k - P_k)`: the extrapolated force corrected by the
//!   linearisation for the deviation of the actual motion from the
//!   extrapolated one ("extrapolated force + K (q - q_ext) +
//!   C (v - v_ext)"). An extrapolated `F` plus `J (k - k(t0))` would count the
//!   motion twice; subtracting `J P_k` leaves in `F_in` only the part of the
//!   force's rate that the linearisation does not explain (kinematic inputs
//!   without a partial, e.g. the skirt's sliding speed, the force unit's own
//!   dynamics). With `extrapolation = 0` this is the zero-order hold
//!   `F_in = F(t0)`, no input derivatives. A unit that cannot interpolate
//!   inputs gets the polynomial's midpoint value, as for any input.
//! - Kinematic connections (motion unit -> force unit) keep the configured
//!   extrapolation: a force unit with internal states (film temperature, an
//!   averaged power loss) integrates them along the predicted motion, and for
//!   an algebraic force law the force at the step end is recomputed from the
//!   actual kinematics anyway (direct feedthrough, [`crate::algorithm`]).
//!   Their defect enters the error estimate as for any connection.
//! - Error estimate of a coupled force connection: the defect between the
//!   force the force unit actually produces at the step end (after the master
//!   has set the new kinematics there) and the linearised prediction
//!   `P_F(h) + J (k(t0 + h) - P_k(h))` the motion unit used (with zero-order
//!   hold: `F(t0) + J (k(t0 + h) - k(t0))`), weighted like every other defect
//!   (`atol + rtol |F|`).
//! - Rollback is unchanged: the Jacobian is recomputed from the restored state
//!   at every attempt, so a retried step is bit-identical to a direct one.
//! - Without any `[[coupling]]` table nothing of this runs (plain FMI 2.0).
//!
//! # Limits
//! - Linearisation error: `J` is frozen at `t0`; a strongly nonlinear film
//!   (eccentricity near 1) gives a defect of order `J' dk^2`, which the error
//!   estimate sees and answers with a smaller step.
//! - The force unit's own dynamics are not captured: `J` is the partial
//!   derivative at a frozen force-unit state. When the far end of the link is
//!   a body in the force unit (not ground, as the engine block is for the
//!   bearings and the liner for the skirt) and that body is light, the motion
//!   unit is tied to a frozen anchor: the scheme stays stable but the relative
//!   mode is wrong (the two masses trade places each step in Jacobi; with
//!   Gauss-Seidel the common motion is damped out). It is meant for force
//!   units that are algebraic on the time scale of the link (heavy or fixed
//!   far end).
//! - Accuracy order: with zero-order hold (`extrapolation = 0`) the motion of
//!   the far end and any drift of the force at fixed kinematics are lagged by
//!   one step (first order); with `extrapolation = p` that residual part is
//!   extrapolated at order `p` like any input, but the stiff feedback through
//!   `J` is only as good as the frozen Jacobian.
//! - The error estimate still includes the kinematic connections into the
//!   force unit; for a purely algebraic force unit they overestimate the error
//!   (its force at the step end is recomputed from the actual kinematics), so
//!   the E6 scenario switches them off with a large `atol_for`.
//! - What limits the coupled E6 step (`limiting_signals` in `summary.json`):
//!   the ring friction and the skirt's normal forces around the dead centres
//!   (the friction reverses with the sliding speed; the piston slaps across the
//!   clearance), i.e. the smooth-but-fast part of the forces that no
//!   linearisation removes, not the film stiffness. Linearising them in the
//!   sliding speed would not help: that speed is set by the crank angle, and
//!   the predicted force already follows it.
//!
//! Architecture invariant: no FMU calls and nothing imported from the rest of
//! the crate: the method's data and arithmetic only; [`crate::system`]
//! validates a `[[coupling]]` into a [`CouplingPlan`], [`crate::algorithm`]
//! calls the units.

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
    /// Its value reference in the motion unit.
    pub vr: u32,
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
    pub unknowns: Vec<u32>,
    /// Force unit inputs differentiated against (value references).
    pub knowns: Vec<u32>,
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
    pub partial_vrs: Vec<u32>,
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
