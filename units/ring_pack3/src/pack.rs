//! The three-ring pack: top ring, second ring and twin-land oil control ring
//! against the liner, with the gas in the lands and grooves between them.
//!
//! Each ring is the single-ring physics of [`ring_pack::physics`] (average-flow
//! mixed lubrication, thermal loop, viscous/Eyring and boundary friction),
//! evaluated by [`ring_pack::physics::evaluate_with_load`] with the ring's own
//! data; nothing of it is copied here. What the pack adds:
//!
//! - Gas network ([`crate::gas`]; Namazian and Heywood 1982): cylinder (given),
//!   second land `p2`, third land `p3`, crankcase (given), and behind each ring
//!   its groove `g1, g2, g3`. Orifices: each ring's end gap (land above to
//!   land below, always open); the upper flank clearance (land above to the
//!   groove, open with the side-clearance area `2 pi r c_side` while the ring
//!   sits on the lower flank), the lower flank clearance (groove to the land
//!   below, open while the ring sits on the upper flank); the oil ring groove's
//!   drain holes to the crankcase. A seated flank seals. So gas passes a ring
//!   through its gap, and through its groove when the ring changes flank
//!   (the groove charged from above is emptied below: the flank flow of a
//!   lifted ring).
//! - Radial load of ring k: `F = T_k + (p_groove - p_below) B_k 2 pi r` (the
//!   groove pressure behind the ring, the land below as the reference, as the
//!   single-ring model with `p_below`); a twin-land ring shares it equally
//!   between its lands, each evaluated as a face of the land width.
//! - Flank of ring k from its axial force `N = (p_below - p_above) A_ax - m a -
//!   m g + F_friction` (`N <= 0`: lower flank). With the groove pressure given
//!   the radial load, and so the friction, does not depend on the flank: one
//!   evaluation per ring decides it.
//! - Flank switches are located to the gas sub-step: [`advance`] evaluates the
//!   rings at the start of every backward Euler sub-step (at most
//!   `max_substep`, 1e-5 s = 0.11 deg at 1800 rpm) with the inputs of that
//!   instant, and the flanks found hold over that sub-step only, whatever the
//!   macro step. Near its force balance a ring's flank chatters (seated on the
//!   lower flank its groove fills from the land above, which moves `N` up, and
//!   on the upper flank it empties below): the time it spends on each flank,
//!   and with it the groove pressure behind the ring and the ring's friction,
//!   is the sliding-mode (Filippov) average the sub-steps converge to at first
//!   order (measured on the synthetic cycle, second ring: 15.71 W with
//!   sub-steps of 1e-5 s, 15.68 W with 5e-6 s). Deciding the flank once per macro step and holding
//!   it over the step (the earlier rule) made that share, and the split of the
//!   friction between the rings, follow the master's step sizes (issue #34).
//!
//! Must never: panic, or return non-finite outputs for finite inputs.

use crate::gas::{Gas, Network, Node, Orifice, StepReport};
use e6_data::admissibility::Inadmissible;
use ring_pack::physics::{axial_force_without_friction, evaluate_with_load, RingInputs, RingOutputs, RingParams};
use serde::{Deserialize, Serialize};

/// The names of the three rings (parameter and output prefixes).
pub const RING_NAMES: [&str; 3] = ["top", "second", "oil"];

/// The parameters of `RingParams` that each ring has of its own (FMI names `<ring>_<name>`).
pub const PER_RING_PARAMETERS: [&str; 6] = ["tension", "face_radius", "height", "ring_position", "ring_mass", "radial_width"];

/// One ring of the pack.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PackRing {
    /// The face of one land: `tension` is the whole ring's, `height` the land's
    /// axial width (the whole ring for single-land rings); `ring_mass` and
    /// `radial_width` the whole ring's (axial balance).
    pub face: RingParams,
    /// Number of lands (1 compression ring, 2 twin-land oil ring).
    pub lands: u32,
    /// End gap flow area \[m^2\].
    pub gap_area: f64,
    /// Axial side clearance in the groove \[m\].
    pub side_clearance: f64,
}

impl PackRing {
    /// Flow area of an open flank clearance, `2 pi r c_side` \[m^2\].
    pub fn flank_area(&self) -> f64 {
        self.face.circumference() * self.side_clearance
    }

    /// The face parameters of one land (tension shared by the lands) with the land below.
    fn land_params(&self, p_below: f64) -> RingParams {
        RingParams { tension: self.face.tension / self.lands as f64, p_below, ..self.face.clone() }
    }
}

/// The pack: rings, gas and volumes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PackParams {
    pub rings: [PackRing; 3],
    pub gas: Gas,
    /// Discharge coefficient of the gaps and clearances.
    pub discharge_coefficient: f64,
    /// Second and third land volumes \[m^3\].
    pub land_volumes: [f64; 2],
    /// Groove volumes behind the rings \[m^3\].
    pub groove_volumes: [f64; 3],
    /// Oil ring groove drain area to the crankcase \[m^2\].
    pub oil_drain_area: f64,
    /// Crankcase pressure \[Pa\] (and the initial pressure of the lands).
    pub p_crankcase: f64,
    /// Longest backward Euler sub-step of the gas \[s\].
    pub max_substep: f64,
}

impl Default for PackParams {
    /// The E6 pack (every number from `e6_data`).
    fn default() -> Self {
        use e6_data::ring_pack as rp;
        let top = RingParams::default();
        let second = RingParams {
            tension: rp::SECOND_TENSION,
            face_radius: rp::SECOND_FACE_RADIUS,
            height: rp::SECOND_HEIGHT,
            ring_position: rp::SECOND_BELOW_CROWN,
            ..RingParams::default()
        };
        let oil = RingParams {
            tension: rp::OIL_TENSION,
            face_radius: rp::OIL_LAND_RADIUS,
            height: rp::OIL_LAND_WIDTH,
            ring_position: rp::OIL_BELOW_CROWN,
            ring_mass: rp::OIL_MASS,
            radial_width: rp::OIL_RADIAL_WIDTH,
            ..RingParams::default()
        };
        let mk = |face, lands, gap_area| PackRing { face, lands, gap_area, side_clearance: rp::SIDE_CLEARANCE };
        PackParams {
            rings: [mk(top, 1, rp::TOP_GAP_AREA), mk(second, 1, rp::SECOND_GAP_AREA), mk(oil, rp::OIL_LANDS, rp::OIL_GAP_AREA)],
            gas: Gas { r: rp::GAS_CONSTANT, gamma: rp::GAMMA, temperature: rp::GAS_TEMPERATURE },
            discharge_coefficient: rp::DISCHARGE_COEFFICIENT,
            land_volumes: [rp::LAND2_VOLUME, rp::LAND3_VOLUME],
            groove_volumes: [rp::GROOVE_VOLUME; 3],
            oil_drain_area: rp::OIL_DRAIN_AREA,
            p_crankcase: e6_data::engine::P_CRANKCASE,
            max_substep: 1e-5,
        }
    }
}

/// State node indices: second land, third land, the three grooves.
const LAND2: usize = 0;
const LAND3: usize = 1;
const fn groove(k: usize) -> usize {
    2 + k
}
/// Boundary indices: cylinder, crankcase.
const CYL: usize = 0;
const CRANKCASE: usize = 1;

/// The gas state of the pack.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PackState {
    /// Pressures \[Pa\]: second land, third land, grooves of the top, second and oil ring.
    pub p: [f64; 5],
    /// Each ring on its lower flank (decided at the start of the last gas sub-step, see [`advance`]).
    pub lower_flank: [bool; 3],
    /// Gas mass that entered the pack from the cylinder since the start (net) \[kg\].
    pub mass_in: f64,
    /// Gas mass that left the pack into the crankcase since the start (net blow-by) \[kg\].
    pub mass_blowby: f64,
    /// Sub-steps whose implicit solve fell back to the explicit step (0 in normal runs).
    pub unconverged: u32,
    /// Mean blow-by mass flow over the last gas step \[kg/s\] (mass into the crankcase / step).
    pub last_step_blowby: f64,
}

impl PackState {
    /// Everything at the crankcase pressure, the rings on their lower flanks.
    pub fn initial(p: &PackParams) -> Self {
        PackState { p: [p.p_crankcase; 5], lower_flank: [true; 3], mass_in: 0.0, mass_blowby: 0.0, unconverged: 0, last_step_blowby: 0.0 }
    }

    /// Gas mass in the lands and grooves \[kg\].
    pub fn gas_mass(&self, params: &PackParams) -> f64 {
        let v = params.volumes();
        self.p.iter().zip(v).map(|(p, v)| params.gas.mass(*p, v)).sum()
    }
}

/// Which orifice of the network is which (indices into `Network::orifices`).
#[derive(Clone, Copy, Debug)]
pub struct OrificeIndex {
    pub gap: [usize; 3],
    pub upper_flank: [usize; 3],
    pub lower_flank: [usize; 3],
    pub drain: usize,
}

/// One ring's evaluation in the pack.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PackRingOutputs {
    /// The land's evaluation (per land: loads and friction of one land).
    pub land: RingOutputs,
    /// Whole ring: friction force on the piston along +Y \[N\].
    pub friction: f64,
    /// Whole ring: friction power \[W\].
    pub power_loss: f64,
    /// Whole ring: net radial load \[N\].
    pub f_net: f64,
    /// Axial force without friction \[N\].
    pub f_axial: f64,
    /// Gas pressure behind the ring (its groove) \[Pa\].
    pub p_back: f64,
    pub on_lower_flank: bool,
}

/// The pack's evaluation at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PackOutputs {
    pub rings: [PackRingOutputs; 3],
    /// Sum of the rings' friction \[N\].
    pub friction: f64,
    /// Sum of the rings' friction power \[W\].
    pub power_loss: f64,
    pub p_land2: f64,
    pub p_land3: f64,
    /// Mass flow into the crankcase \[kg/s\] (at the current pressures and flanks).
    pub blowby: f64,
    /// Mass flow into the pack from the cylinder \[kg/s\].
    pub inflow: f64,
}

impl PackParams {
    /// Volumes of the state nodes in the order of [`PackState::p`].
    pub fn volumes(&self) -> [f64; 5] {
        [self.land_volumes[0], self.land_volumes[1], self.groove_volumes[0], self.groove_volumes[1], self.groove_volumes[2]]
    }

    /// The gas network with the flanks open or sealed as `lower_flank` says.
    pub fn network(&self, lower_flank: &[bool; 3]) -> (Network, OrificeIndex) {
        let land = |k: usize| match k {
            0 => Node::Boundary(CYL),
            1 => Node::State(LAND2),
            2 => Node::State(LAND3),
            _ => Node::Boundary(CRANKCASE),
        };
        let mut orifices = Vec::with_capacity(10);
        let mut idx = OrificeIndex { gap: [0; 3], upper_flank: [0; 3], lower_flank: [0; 3], drain: 0 };
        for (k, r) in self.rings.iter().enumerate() {
            let (above, below, g) = (land(k), land(k + 1), Node::State(groove(k)));
            let flank = r.flank_area();
            idx.gap[k] = orifices.len();
            orifices.push(Orifice { a: above, b: below, area: r.gap_area });
            idx.upper_flank[k] = orifices.len();
            orifices.push(Orifice { a: above, b: g, area: if lower_flank[k] { flank } else { 0.0 } });
            idx.lower_flank[k] = orifices.len();
            orifices.push(Orifice { a: g, b: below, area: if lower_flank[k] { 0.0 } else { flank } });
        }
        idx.drain = orifices.len();
        orifices.push(Orifice { a: Node::State(groove(2)), b: Node::Boundary(CRANKCASE), area: self.oil_drain_area });
        (Network { gas: self.gas, cd: self.discharge_coefficient, volumes: self.volumes().to_vec(), orifices }, idx)
    }

    /// Check the parameters; the error names the first bad one (`top_gap_area`, ...).
    pub fn validate(&self) -> Result<(), Inadmissible> {
        for (r, name) in self.rings.iter().zip(RING_NAMES) {
            // Per-ring parameters carry the ring's prefix (`oil_height`); the shared ones (`sigma`, ...) do not.
            r.face.validate().map_err(|e| {
                let own = PER_RING_PARAMETERS.contains(&e.parameter.as_str());
                Inadmissible::new(&if own { format!("{name}_{}", e.parameter) } else { e.parameter.clone() }, e.value, &e.reason)
            })?;
            if !(r.gap_area > 0.0 && r.gap_area.is_finite()) {
                return Err(Inadmissible::new(&format!("{name}_gap_area"), r.gap_area, "must be positive and finite: a ring has an end gap through which gas flows"));
            }
            if !(r.side_clearance >= 0.0 && r.side_clearance.is_finite()) {
                return Err(Inadmissible::new(&format!("{name}_side_clearance"), r.side_clearance, "must be >= 0 and finite"));
            }
            if !(1..=2).contains(&r.lands) {
                return Err(Inadmissible::new(&format!("{name}_lands"), r.lands as f64, "must be 1 (compression ring) or 2 (twin-land oil ring)"));
            }
        }
        let vols = [("land2_volume", self.land_volumes[0]), ("land3_volume", self.land_volumes[1]), ("top_groove_volume", self.groove_volumes[0]), ("second_groove_volume", self.groove_volumes[1]), ("oil_groove_volume", self.groove_volumes[2])];
        e6_data::admissibility::each(&vols, |v| v > 0.0 && v.is_finite(), "must be positive and finite (a gas volume)")?;
        let pos = [("gas_constant", self.gas.r), ("gas_temperature", self.gas.temperature), ("max_substep", self.max_substep), ("p_crankcase", self.p_crankcase)];
        e6_data::admissibility::each(&pos, |v| v > 0.0 && v.is_finite(), "must be positive and finite")?;
        if !(self.gas.gamma > 1.0 && self.gas.gamma < 2.0) {
            return Err(Inadmissible::new("gamma", self.gas.gamma, "must lie in (1, 2)"));
        }
        if !(self.discharge_coefficient > 0.0 && self.discharge_coefficient <= 1.0) {
            return Err(Inadmissible::new("discharge_coefficient", self.discharge_coefficient, "must lie in (0, 1]"));
        }
        if !(self.oil_drain_area >= 0.0 && self.oil_drain_area.is_finite()) {
            return Err(Inadmissible::new("oil_drain_area", self.oil_drain_area, "must be >= 0 and finite"));
        }
        Ok(())
    }
}

/// Pressures above and below ring k and behind it: `(p_above, p_below, p_groove)`.
fn ring_pressures(params: &PackParams, state: &PackState, p_cyl: f64, k: usize) -> (f64, f64, f64) {
    let lands = [p_cyl, state.p[LAND2], state.p[LAND3], params.p_crankcase];
    (lands[k], lands[k + 1], state.p[groove(k)])
}

/// Evaluate ring k of the pack with the given pressures above, below and behind it.
pub fn evaluate_ring(r: &PackRing, i: &RingInputs, p_above: f64, p_below: f64, p_groove: f64) -> PackRingOutputs {
    let face = r.land_params(p_below);
    let n = r.lands as f64;
    let f_land = face.tension + (p_groove - p_below) * face.height * face.circumference();
    let inputs = RingInputs { p_gas: p_above, ..*i };
    let mut land = evaluate_with_load(&face, &inputs, None, f_land);
    let f_axial = axial_force_without_friction(&face, &inputs);
    let friction = n * land.friction;
    let lower = f_axial + friction <= 0.0;
    land.on_lower_flank = lower;
    land.p_back = p_groove;
    land.f_axial = f_axial;
    PackRingOutputs { land, friction, power_loss: n * land.power_loss, f_net: n * f_land, f_axial, p_back: p_groove, on_lower_flank: lower }
}

/// Evaluate the pack at the current gas state (rings, flanks, flows).
pub fn evaluate(params: &PackParams, state: &PackState, i: &RingInputs) -> PackOutputs {
    let mut o = PackOutputs { p_land2: state.p[LAND2], p_land3: state.p[LAND3], ..PackOutputs::default() };
    for (k, r) in params.rings.iter().enumerate() {
        let (pa, pb, pg) = ring_pressures(params, state, i.p_gas, k);
        o.rings[k] = evaluate_ring(r, i, pa, pb, pg);
        o.friction += o.rings[k].friction;
        o.power_loss += o.rings[k].power_loss;
    }
    let flanks = [o.rings[0].on_lower_flank, o.rings[1].on_lower_flank, o.rings[2].on_lower_flank];
    let (net, idx) = params.network(&flanks);
    let f = net.flows(&state.p, &[i.p_gas, params.p_crankcase]);
    o.inflow = f[idx.gap[0]] + f[idx.upper_flank[0]];
    o.blowby = f[idx.gap[2]] + f[idx.lower_flank[2]] + f[idx.drain];
    o
}

/// Advance the gas over `h`, the inputs at `t` after the step start being
/// `inputs_at(t)`: sub-steps of at most `max_substep`, at the start of each the
/// rings evaluated at the inputs of that instant and their flanks decided
/// (`state.lower_flank`), which hold over that sub-step; the cylinder pressure
/// moves linearly over a sub-step between its values at the ends.
pub fn advance(params: &PackParams, state: &mut PackState, inputs_at: &dyn Fn(f64) -> RingInputs, h: f64) -> StepReport {
    let mut rep = StepReport::default();
    if !(h > 0.0) {
        return rep;
    }
    let n_sub = (h / params.max_substep).ceil().clamp(1.0, 1e6) as usize;
    let mut out = 0.0;
    let mut i0 = inputs_at(0.0);
    for k in 0..n_sub {
        let (t0, t1) = (h * k as f64 / n_sub as f64, h * (k + 1) as f64 / n_sub as f64);
        let i1 = inputs_at(t1);
        let o = evaluate(params, state, &i0);
        for (f, r) in state.lower_flank.iter_mut().zip(&o.rings) {
            *f = r.on_lower_flank;
        }
        let (net, idx) = params.network(&state.lower_flank);
        let dt = t1 - t0;
        let sub = net.advance(&mut state.p, &[i0.p_gas.max(0.0), params.p_crankcase], &[i1.p_gas.max(0.0), params.p_crankcase], dt, dt);
        let m = &sub.moved;
        state.mass_in += m[idx.gap[0]] + m[idx.upper_flank[0]];
        let o_k = m[idx.gap[2]] + m[idx.lower_flank[2]] + m[idx.drain];
        state.mass_blowby += o_k;
        out += o_k;
        state.unconverged += sub.unconverged;
        rep.moved.resize(m.len(), 0.0);
        for (a, b) in rep.moved.iter_mut().zip(m) {
            *a += b;
        }
        rep.substeps += sub.substeps;
        rep.unconverged += sub.unconverged;
        i0 = i1;
    }
    state.last_step_blowby = out / h;
    rep
}

/// Standard volume flow of a mass flow \[l/min\] at `p_std`, `t_std`: `mdot R T_std / p_std`.
pub fn standard_litres_per_minute(gas: &Gas, mdot: f64, p_std: f64, t_std: f64) -> f64 {
    mdot * gas.r * t_std / p_std * 1e3 * 60.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use ring_pack::physics::{evaluate as evaluate_single, synthetic_cycle_inputs};
    use std::f64::consts::PI;

    /// Every gap, flank and drain closed.
    fn sealed() -> PackParams {
        let mut p = PackParams::default();
        for r in &mut p.rings {
            r.gap_area = 0.0;
            r.side_clearance = 0.0;
        }
        p.oil_drain_area = 0.0;
        p
    }

    /// Run one synthetic E6 cycle (1800 rpm, 720 steps of 1 deg): evaluate, then advance the gas.
    fn cycle(p: &PackParams, state: &mut PackState, mut each: impl FnMut(f64, &PackOutputs)) {
        let omega = 1800.0 * 2.0 * PI / 60.0;
        let dth = 1f64.to_radians();
        let dt = dth / omega;
        for k in 0..720 {
            let th = (k as f64 - 360.0).to_radians();
            let i = synthetic_cycle_inputs(th);
            let o = evaluate(p, state, &i);
            each(th, &o);
            advance(p, state, &|t| synthetic_cycle_inputs(th + omega * t), dt);
        }
    }

    /// Mean friction power of each ring \[W\] over the third of three synthetic
    /// cycles, the gas advanced in macro steps of `macro_deg`, the rings sampled
    /// every 4 deg (the same points for every macro step) and the power taken
    /// by the test as friction force x sliding speed, `-F u`.
    fn ring_powers(p: &PackParams, macro_deg: f64) -> [f64; 3] {
        let omega = 1800.0 * 2.0 * PI / 60.0;
        let every = (4.0 / macro_deg).round() as usize;
        let n = (720.0 / macro_deg).round() as usize;
        let dt = macro_deg.to_radians() / omega;
        let mut st = PackState::initial(p);
        let mut w = [0.0; 3];
        for cycle in 0..3 {
            for k in 0..n {
                let th = (k as f64 * macro_deg - 360.0).to_radians();
                if cycle == 2 && k % every == 0 {
                    let i = synthetic_cycle_inputs(th);
                    let o = evaluate(p, &st, &i);
                    for (w, r) in w.iter_mut().zip(&o.rings) {
                        *w += -r.friction * i.u / 180.0;
                    }
                }
                advance(p, &mut st, &|t| synthetic_cycle_inputs(th + omega * t), dt);
            }
        }
        w
    }

    #[test]
    fn the_split_of_the_friction_between_the_rings_does_not_follow_the_macro_step() {
        // Issue #34: the second and oil rings change flank about every degree near
        // their force balance. Decided once per macro step and held over it, the
        // flank followed the master's steps (the old rule, measured with this test:
        // top ring 32.5 W with 4 deg steps, 35.7 W with 0.25 deg). Decided at every gas
        // sub-step, the powers with macro steps of 4 deg (the E6 scenarios' max_step,
        // 4e-4 s) and of 0.25 deg agree to 0.12 % (measured: second ring 15.726 /
        // 15.707 W, top 35.805 / 35.807 W, oil 44.420 / 44.422 W). The reference
        // is the limit the sub-steps converge to, checked at half the sub-step.
        let p = PackParams::default();
        let (coarse, fine) = (ring_powers(&p, 4.0), ring_powers(&p, 0.25));
        let half = ring_powers(&PackParams { max_substep: 0.5 * p.max_substep, ..p.clone() }, 0.25);
        for k in 0..3 {
            let rel = (coarse[k] - fine[k]).abs() / fine[k];
            assert!(rel < 3.5e-3, "{} ring: {} W with 4 deg macro steps, {} W with 0.25 deg ({rel:.2e})", RING_NAMES[k], coarse[k], fine[k]);
            // Sub-step 1e-5 s against 5e-6 s: first order, measured 0.18 % (second ring).
            let rel = (half[k] - fine[k]).abs() / half[k];
            assert!(rel < 5e-3, "{} ring: {} W at sub-step {} s, {} W at half of it ({rel:.2e})", RING_NAMES[k], fine[k], p.max_substep, half[k]);
        }
        eprintln!("ring powers: 4 deg {coarse:?}, 0.25 deg {fine:?}, half sub-step {half:?}");
    }

    #[test]
    fn the_e6_pack_is_admissible_and_bad_data_is_named() {
        PackParams::default().validate().unwrap();
        let named = |f: &dyn Fn(&mut PackParams)| {
            let mut p = PackParams::default();
            f(&mut p);
            p.validate().unwrap_err().parameter
        };
        assert_eq!(named(&|p| p.rings[1].gap_area = 0.0), "second_gap_area");
        assert_eq!(named(&|p| p.land_volumes[0] = -1e-7), "land2_volume");
        assert_eq!(named(&|p| p.rings[2].face.height = f64::NAN), "oil_height");
        assert_eq!(named(&|p| p.rings[0].face.tension = -1.0), "top_tension");
        assert_eq!(named(&|p| p.discharge_coefficient = 1.5), "discharge_coefficient");
        // A shared parameter keeps its own name.
        assert_eq!(named(&|p| p.rings[0].face.gt.sigma = 0.0), "sigma");
    }

    #[test]
    fn sealed_pack_has_no_blowby_and_the_single_ring_film() {
        // Gaps, flanks and drain closed: no flow anywhere, the pressures stay where they
        // are, no blow-by. With the cylinder pressure in the top groove (the lower flank
        // of the single-ring model) and the second land pressure as its p_below, the top
        // ring is the single-ring model's, to the bit.
        let mut p = sealed();
        let mut st = PackState::initial(&p);
        let (m0, p0) = (st.gas_mass(&p), st.p);
        let mut n_lower = 0;
        cycle(&p, &mut st, |_, o| {
            assert_eq!(o.blowby, 0.0);
            assert_eq!(o.inflow, 0.0);
        });
        assert_eq!((st.mass_in, st.mass_blowby, st.p), (0.0, 0.0, p0));
        assert_eq!(st.gas_mass(&p), m0);
        p.rings[0].face.p_below = p0[0];
        for k in (0..720).step_by(5) {
            let i = synthetic_cycle_inputs((k as f64 - 360.0).to_radians());
            let single = evaluate_single(&p.rings[0].face, &i, None);
            if !single.on_lower_flank {
                continue;
            }
            n_lower += 1;
            let mut s = st.clone();
            s.p[groove(0)] = i.p_gas;
            let o = evaluate(&p, &s, &i).rings[0];
            assert_eq!(o.land.h_min, single.h_min, "{} deg", k - 360);
            assert_eq!(o.friction, single.friction, "{} deg", k - 360);
            assert_eq!(o.f_net, single.f_net);
            assert!(o.on_lower_flank);
        }
        assert!(n_lower > 50, "{n_lower}");
    }

    #[test]
    fn twin_land_ring_is_two_lands_sharing_the_load() {
        // The oil ring: friction and load are twice one land carrying half the tension.
        let p = PackParams::default();
        let r = &p.rings[2];
        let i = RingInputs { u: 8.0, s: 0.05, p_gas: 1.2e5, a: 0.0 };
        let o = evaluate_ring(r, &i, 1.2e5, 1.1e5, 1.1e5);
        let land = RingParams { tension: r.face.tension / 2.0, p_below: 1.1e5, ..r.face.clone() };
        let one = evaluate_with_load(&land, &RingInputs { p_gas: 1.2e5, ..i }, None, land.tension);
        assert_eq!(o.friction, 2.0 * one.friction);
        assert_eq!(o.f_net, r.face.tension);
        assert!(o.friction < 0.0 && o.power_loss > 0.0);
    }

    #[test]
    fn a_cycle_conserves_mass_and_gives_plausible_pressures_and_blowby() {
        // Gas mass into the pack = blow-by + the change of the mass in the lands and grooves,
        // to the Newton tolerance (1e-10 of the largest pressure per sub-step, 720 x 7
        // sub-steps: < 1e-8 of the mass that passed).
        let p = PackParams::default();
        let mut st = PackState::initial(&p);
        let m0 = st.gas_mass(&p);
        let (mut p2_max, mut p3_max, mut pc_max) = (0.0f64, 0.0f64, 0.0f64);
        let mut friction_work = [0.0; 3];
        let dt = 1f64.to_radians() / (1800.0 * 2.0 * PI / 60.0);
        cycle(&p, &mut st, |th, o| {
            p2_max = p2_max.max(o.p_land2);
            p3_max = p3_max.max(o.p_land3);
            pc_max = pc_max.max(synthetic_cycle_inputs(th).p_gas);
            for (w, r) in friction_work.iter_mut().zip(&o.rings) {
                *w += r.power_loss * dt;
                assert!(r.power_loss >= 0.0 && r.friction.is_finite());
            }
        });
        let dm = st.gas_mass(&p) - m0;
        assert_eq!(st.unconverged, 0);
        assert!((st.mass_in - st.mass_blowby - dm).abs() < 1e-8 * st.mass_in, "in {} out {} dm {dm}", st.mass_in, st.mass_blowby);
        // The pressures fall down the pack.
        assert!(p2_max < pc_max && p3_max < p2_max && p3_max > p.p_crankcase, "{pc_max} {p2_max} {p3_max}");
        // Hand estimate of the blow-by: the top gap choked at the cylinder pressure,
        // Cd A psi* p / sqrt(R T) = 0.7 x 1e-7 x 0.6847 x p / 338.85, averaged over the synthetic
        // cycle: the pack delivers less (the second land's back pressure unchokes the gap late
        // in the expansion), but the same order.
        let flux = 0.7 * 1e-7 * 0.684_731 / (287.05f64 * 400.0).sqrt();
        let mean_p: f64 = (0..720).map(|k| (synthetic_cycle_inputs((k as f64 - 360.0).to_radians()).p_gas - 1.01325e5).max(0.0)).sum::<f64>() / 720.0;
        let hand = flux * mean_p * 720.0 * dt;
        assert!(st.mass_blowby > 0.2 * hand && st.mass_blowby < 1.5 * hand, "blow-by {} kg per cycle vs hand {hand}", st.mass_blowby);
        eprintln!("cycle: blow-by {:.3e} kg (hand {hand:.3e}), p2 max {p2_max:.0}, p3 max {p3_max:.0}, friction work {friction_work:?} J", st.mass_blowby);
    }
}
