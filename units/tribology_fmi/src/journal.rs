//! The variable interface of the journal-bearing units (docs/model.md
//! section 8): the shared parameters, the inputs `x, y, vx, vy, omega,
//! oil_temperature` and the twelve outputs, declared by
//! [`declare_journal_bearing_variables!`] with each unit's own parameters and
//! outputs in between; [`read_params`] and [`output_values`] map them.

use fmu_export::{Store, UnitError, Vr};
use tribology::journal::{JournalOutputs, JournalParams};

/// Declares `pub fn variables` of a journal-bearing unit: the shared
/// parameters `RADIUS .. BOUNDARY_SHEAR`, then the unit's `parameters`, the
/// inputs `X .. OIL_TEMPERATURE`, the shared outputs `FX .. VISCOSITY_USED`,
/// then the unit's `outputs` (entries as in `declare_variables!`); and
/// `const INPUTS` (the inputs in order) and `const JOURNAL` (the shared
/// value references, for [`read_params`] and [`output_values`]).
#[macro_export]
macro_rules! declare_journal_bearing_variables {
    (parameters { $($parameters:tt)* } outputs { $($outputs:tt)* }) => {
        $crate::fmu_export::declare_variables! {
            pub fn variables;
            RADIUS = $crate::fmu_export::real("radius").parameter().start($crate::e6_data::bearing::RADIUS).unit("m").describe("journal radius R");
            LENGTH = $crate::fmu_export::real("length").parameter().start($crate::e6_data::bearing::LENGTH).unit("m").describe("bearing length L");
            CLEARANCE = $crate::fmu_export::real("clearance").parameter().start($crate::e6_data::bearing::CLEARANCE).unit("m").describe("radial clearance c");
            VISCOSITY = $crate::fmu_export::real("viscosity").parameter().start($crate::e6_data::bearing::VISCOSITY).unit("Pa.s").describe("dynamic viscosity (isothermal; unused when use_vogel)");
            USE_VOGEL = $crate::fmu_export::boolean("use_vogel").parameter().start_bool(false).describe("viscosity from oil_temperature by the Vogel law of the SAE 15W-40 oil");
            SIGMA = $crate::groups::sigma($crate::e6_data::bearing::SIGMA, "composite RMS roughness (Greenwood-Tripp)");
            ZETA_BETA_SIGMA = $crate::groups::zeta_beta_sigma();
            SIGMA_OVER_BETA = $crate::groups::sigma_over_beta();
            E_STAR = $crate::fmu_export::real("e_star").parameter().start($crate::tribology::journal::JournalParams::default().roughness.e_star).unit("Pa").describe("composite modulus E*, 1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2");
            BOUNDARY_SHEAR = $crate::fmu_export::real("boundary_shear_coefficient").parameter().start($crate::e6_data::friction::VARSIGMA).describe("pressure coefficient of boundary shear strength (asperity friction)");
            $($parameters)*
            X = $crate::fmu_export::real("x").input().start(0.0).unit("m").describe("journal centre X relative to the bushing centre");
            Y = $crate::fmu_export::real("y").input().start(0.0).unit("m").describe("journal centre Y relative to the bushing centre");
            VX = $crate::fmu_export::real("vx").input().start(0.0).unit("m/s").describe("journal centre velocity X");
            VY = $crate::fmu_export::real("vy").input().start(0.0).unit("m/s").describe("journal centre velocity Y");
            OMEGA = $crate::fmu_export::real("omega").input().start(0.0).unit("rad/s").describe("journal speed about +Z (bushing fixed)");
            OIL_TEMPERATURE = $crate::fmu_export::real("oil_temperature").input().start(373.15).unit("K").describe("oil temperature (used with use_vogel)");
            FX = $crate::fmu_export::real("fx").output().unit("N").describe("force on the journal, X (film + asperity)");
            FY = $crate::fmu_export::real("fy").output().unit("N").describe("force on the journal, Y (film + asperity)");
            TORQUE = $crate::fmu_export::real("torque").output().unit("N.m").describe("friction torque about +Z on the journal (opposes omega)");
            ECCENTRICITY_RATIO = $crate::fmu_export::real("eccentricity_ratio").output().describe("e / c");
            H_MIN = $crate::fmu_export::real("h_min").output().unit("m").describe("minimum film c - e (negative: interference)");
            ATTITUDE_ANGLE = $crate::fmu_export::real("attitude_angle").output().unit("rad").describe("angle from the load line to the line of centres, positive with omega");
            FRICTION_COEFFICIENT = $crate::fmu_export::real("friction_coefficient").output().describe("|torque| / (R W)");
            POWER_LOSS = $crate::fmu_export::real("power_loss").output().unit("W").describe("friction power -torque*omega");
            SOMMERFELD = $crate::fmu_export::real("sommerfeld").output().describe("eta N L D (R/c)^2 / W");
            ASPERITY_LOAD = $crate::fmu_export::real("asperity_load").output().unit("N").describe("asperity contact force magnitude (> 0: contact active)");
            FILM_LOAD = $crate::fmu_export::real("film_load").output().unit("N").describe("film force magnitude");
            VISCOSITY_USED = $crate::fmu_export::real("viscosity_used").output().unit("Pa.s").describe("viscosity used").depends_on(&["oil_temperature"]);
            $($outputs)*
        }

        /// The inputs, in declaration order: `[x, y, vx, vy, omega, oil_temperature]`.
        const INPUTS: [$crate::fmu_export::Vr; 6] = [X, Y, VX, VY, OMEGA, OIL_TEMPERATURE];

        /// The value references of the shared journal-bearing variables.
        const JOURNAL: $crate::journal::JournalVars = $crate::journal::JournalVars {
            radius: RADIUS,
            length: LENGTH,
            clearance: CLEARANCE,
            viscosity: VISCOSITY,
            use_vogel: USE_VOGEL,
            roughness: $crate::GreenwoodTrippVars { sigma: SIGMA, zeta_beta_sigma: ZETA_BETA_SIGMA, sigma_over_beta: SIGMA_OVER_BETA },
            e_star: E_STAR,
            boundary_shear: BOUNDARY_SHEAR,
            outputs: [FX, FY, TORQUE, ECCENTRICITY_RATIO, H_MIN, ATTITUDE_ANGLE, FRICTION_COEFFICIENT, POWER_LOSS, SOMMERFELD, ASPERITY_LOAD, FILM_LOAD, VISCOSITY_USED],
        };
    };
}

/// The value references of the shared journal-bearing variables (the
/// `JOURNAL` constant [`declare_journal_bearing_variables!`] declares).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct JournalVars {
    pub radius: Vr,
    pub length: Vr,
    pub clearance: Vr,
    pub viscosity: Vr,
    pub use_vogel: Vr,
    pub roughness: crate::GreenwoodTrippVars,
    pub e_star: Vr,
    pub boundary_shear: Vr,
    /// `fx, fy, torque, eccentricity_ratio, h_min, attitude_angle,
    /// friction_coefficient, power_loss, sommerfeld, asperity_load, film_load,
    /// viscosity_used`.
    pub outputs: [Vr; 12],
}

/// The shared parameters from the store (no checks; [`JournalParams::validate`] does them).
pub fn read_params(v: &JournalVars, store: &Store) -> JournalParams {
    let mut p = JournalParams {
        radius: store.real(v.radius),
        length: store.real(v.length),
        clearance: store.real(v.clearance),
        viscosity: store.real(v.viscosity),
        use_vogel: store.boolean(v.use_vogel),
        boundary_shear_coefficient: store.real(v.boundary_shear),
        ..JournalParams::default()
    };
    v.roughness.read(store, &mut p.roughness);
    p.roughness.e_star = store.real(v.e_star);
    p
}

/// The shared outputs with their value references, in declaration order.
pub fn output_values(v: &JournalVars, o: &JournalOutputs) -> [(Vr, f64); 12] {
    let values = [
        o.fx,
        o.fy,
        o.torque,
        o.eccentricity_ratio,
        o.h_min,
        o.attitude_angle,
        o.friction_coefficient,
        o.power_loss,
        o.sommerfeld,
        o.asperity_load,
        o.film_load,
        o.viscosity,
    ];
    std::array::from_fn(|i| (v.outputs[i], values[i]))
}

/// Directional derivative of the outputs `unknowns` along the input seed
/// `du` by a central difference of step `t` about `u0` (step from
/// [`tribology::journal::central_difference_step`]; zero for a zero seed, and
/// then the derivatives are zero). `eval` maps an input vector to the outputs
/// with their value references; an unknown that is not among them is an error
/// naming its value reference.
pub fn central_difference<const N: usize>(
    u0: &[f64; 6],
    du: &[f64; 6],
    t: f64,
    unknowns: &[Vr],
    out: &mut [f64],
    mut eval: impl FnMut(&[f64; 6]) -> [(Vr, f64); N],
) -> Result<(), UnitError> {
    let (mut up, mut um) = (*u0, *u0);
    for i in 0..6 {
        up[i] += t * du[i];
        um[i] -= t * du[i];
    }
    let (op, om) = (eval(&up), eval(&um));
    for (k, &vr) in unknowns.iter().enumerate() {
        let i = op
            .iter()
            .position(|(v, _)| *v == vr)
            .ok_or_else(|| UnitError::Other(format!("directional derivative: value reference {} is not an output", vr.0)))?;
        out[k] = if t > 0.0 { (op[i].1 - om[i].1) / (2.0 * t) } else { 0.0 };
    }
    Ok(())
}

/// `d(fx, fy) / d(x, y, vx, vy, omega)` of a journal bearing, rows `fx`, `fy`.
pub type ForceJacobian = [[f64; 5]; 2];

/// The force Jacobian at the inputs of the last directional derivative (bit
/// patterns of the six inputs), `None` when never asked: the master asks for one
/// direction per call, all at the same inputs. A cache of a function of the
/// inputs, not state.
pub type ForceJacobianCache = Option<([u64; 6], Option<ForceJacobian>)>;

/// The force Jacobian for a directional derivative along the input seed `du`
/// at `u0`, and the cache to keep: from `cache` when it holds `u0` (to the
/// bit), else `compute()` (the unit's Jacobian, `None` where it is undefined).
/// `None` for a seed along the oil temperature (`du[5] != 0`), which the
/// Jacobian does not cover.
pub fn cached_force_jacobian(cache: ForceJacobianCache, u0: &[f64; 6], du: &[f64; 6], compute: impl FnOnce() -> Option<ForceJacobian>) -> (Option<ForceJacobian>, ForceJacobianCache) {
    if du[5] != 0.0 {
        return (None, cache);
    }
    let key = u0.map(f64::to_bits);
    match cache {
        Some((k, j)) if k == key => (j, cache),
        _ => {
            let j = compute();
            (j, Some((key, j)))
        }
    }
}

/// Whether the directional derivative of `unknowns` needs finite differences:
/// without a Jacobian, or for an unknown other than the forces `fx`, `fy`.
pub fn needs_finite_difference(jac: Option<&ForceJacobian>, unknowns: &[Vr], [fx, fy]: [Vr; 2]) -> bool {
    jac.is_none() || !unknowns.iter().all(|&vr| vr == fx || vr == fy)
}

/// `J . du` into the entries of `out` whose unknown is `fx` or `fy` (the others
/// are left as they are).
pub fn apply_force_jacobian(j: &ForceJacobian, du: &[f64; 6], unknowns: &[Vr], [fx, fy]: [Vr; 2], out: &mut [f64]) {
    for (k, &vr) in unknowns.iter().enumerate() {
        if vr == fx {
            out[k] = (0..5).map(|i| j[0][i] * du[i]).sum();
        } else if vr == fy {
            out[k] = (0..5).map(|i| j[1][i] * du[i]).sum();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cache serves the same inputs without computing, recomputes for others,
    /// and a temperature seed gets no Jacobian; `J . du` goes to the force
    /// unknowns only (expected: the matrix-vector product by hand).
    #[test]
    fn the_force_jacobian_is_cached_per_input_point_and_applied_to_the_forces() {
        let j: ForceJacobian = [[1.0, 2.0, 3.0, 4.0, 5.0], [-1.0, 0.5, 0.0, 0.0, 2.0]];
        let (u0, du) = ([1e-6, 2e-6, 0.0, 0.0, 188.0, 350.0], [1.0, 0.0, 0.0, 0.0, 2.0, 0.0]);
        let (got, cache) = cached_force_jacobian(None, &u0, &du, || Some(j));
        assert_eq!((got, cache), (Some(j), Some((u0.map(f64::to_bits), Some(j)))));
        let (again, _) = cached_force_jacobian(cache, &u0, &du, || panic!("served from the cache"));
        assert_eq!(again, Some(j));
        let other = [1e-6, 2e-6, 0.0, 0.0, 189.0, 350.0];
        let (none, kept) = cached_force_jacobian(cache, &other, &du, || None);
        assert_eq!((none, kept), (None, Some((other.map(f64::to_bits), None))));
        let (temp, same) = cached_force_jacobian(cache, &u0, &[0.0, 0.0, 0.0, 0.0, 0.0, 1.0], || panic!("not for a temperature seed"));
        assert_eq!((temp, same), (None, cache));
        let (fx, fy, other_vr) = (Vr(1), Vr(2), Vr(9));
        assert!(!needs_finite_difference(Some(&j), &[fx, fy], [fx, fy]));
        assert!(needs_finite_difference(Some(&j), &[fx, other_vr], [fx, fy]));
        assert!(needs_finite_difference(None, &[fx], [fx, fy]));
        let mut out = [7.0; 3];
        apply_force_jacobian(&j, &du, &[fy, other_vr, fx], [fx, fy], &mut out);
        assert_eq!(out, [-1.0 + 4.0, 7.0, 1.0 + 10.0]);
    }

    /// A central difference is exact for a quadratic (its truncation error is
    /// t^2/6 f''' = 0): d/ds [x^2 + 3 y] along du = (1, 2) at x = 2 is
    /// 2 x + 6 = 10; an unknown that is not an output is an error naming it;
    /// a zero step gives zero.
    #[test]
    fn central_difference_is_exact_for_a_quadratic_and_names_a_bad_unknown() {
        let eval = |u: &[f64; 6]| [(Vr(1), u[0] * u[0] + 3.0 * u[1]), (Vr(2), u[4])];
        let (u0, du) = ([2.0, 1.0, 0.0, 0.0, 5.0, 0.0], [1.0, 2.0, 0.0, 0.0, 0.0, 0.0]);
        let mut out = [0.0; 2];
        central_difference(&u0, &du, 0.25, &[Vr(1), Vr(2)], &mut out, eval).unwrap();
        assert!((out[0] - 10.0).abs() < 1e-12 && out[1] == 0.0, "{out:?}");
        let err = central_difference(&u0, &du, 0.25, &[Vr(7)], &mut out, eval).unwrap_err();
        assert!(format!("{err:?}").contains("value reference 7"), "{err:?}");
        central_difference(&u0, &du, 0.0, &[Vr(1)], &mut out, eval).unwrap();
        assert_eq!(out[0], 0.0);
    }
}
