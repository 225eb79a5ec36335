//! Shell tests: declaration, the ring_pack interface, parameter checks, the gas state over steps.

use super::*;
use fmu_export::testing::{check_spec, Harness};

#[test]
fn spec_is_valid_and_has_the_ring_pack_interface() {
    let spec = RingPack3Unit::spec();
    check_spec(&spec).unwrap();
    // The inputs and the friction output of ring_pack, by name and causality: a scenario swaps the unit by one line.
    let single = ring_pack::RingPackUnit::spec();
    for n in ["u", "s", "p_gas", "a"] {
        assert_eq!(spec.find(n).unwrap().causality, fmu_export::Causality::Input, "{n}");
        assert_eq!(single.find(n).unwrap().causality, fmu_export::Causality::Input, "{n}");
    }
    for n in ["friction", "power_loss", "h_min", "top_friction", "second_friction", "oil_friction", "top_h_min", "oil_on_lower_flank", "p_land2", "p_land3", "blowby", "blowby_lpm", "mass_in", "mass_blowby", "gas_mass"] {
        assert_eq!(spec.find(n).unwrap().causality, fmu_export::Causality::Output, "{n}");
    }
    for n in ["top_tension", "second_gap_area", "oil_height", "land2_volume", "groove_volume", "gas_temperature"] {
        assert_eq!(spec.find(n).unwrap().causality, fmu_export::Causality::Parameter, "{n}");
    }
    let d = Harness::<RingPack3Unit>::new(|_| {}).unwrap();
    assert_eq!(d.unit.params, PackParams::default(), "FMI start values = physics defaults (both from e6_data)");
}

/// The parameter named in the refusal of an instantiation.
fn refused(set: impl FnOnce(&mut Store)) -> String {
    match Harness::<RingPack3Unit>::new(set) {
        Err(UnitError::Parameter { name, .. }) => name,
        Err(e) => panic!("not a parameter error: {e}"),
        Ok(_) => panic!("accepted"),
    }
}

#[test]
fn bad_parameters_name_the_parameter() {
    assert_eq!(refused(|s| s.set_real(TOP.gap_area, 0.0)), "top_gap_area");
    assert_eq!(refused(|s| s.set_real(OIL.gap_area, -1e-7)), "oil_gap_area");
    assert_eq!(refused(|s| s.set_real(LAND3_VOLUME, -1e-7)), "land3_volume");
    assert_eq!(refused(|s| s.set_real(GROOVE_VOLUME, 0.0)), "top_groove_volume");
    assert_eq!(refused(|s| s.set_real(SECOND.height, 0.0)), "second_height");
    assert_eq!(refused(|s| s.set_real(OIL.tension, f64::NAN)), "oil_tension");
    assert_eq!(refused(|s| s.set_real(GAMMA, 1.0)), "gamma");
}

#[test]
fn steps_move_gas_conserve_mass_and_the_outputs_are_the_physics() {
    let mut h = Harness::<RingPack3Unit>::new(|s| {
        s.set_real(U, -9.0);
        s.set_real(S, 0.01);
        s.set_real(P_GAS, 30e5);
    })
    .unwrap();
    let mut state = PackState::initial(&h.unit.params);
    for _ in 0..20 {
        h.step(1e-4).unwrap();
        h.refresh().unwrap();
    }
    // The same sequence through the physics directly.
    let i = RingInputs { u: -9.0, s: 0.01, p_gas: 30e5, a: 0.0 };
    for _ in 0..20 {
        pack::advance(&h.unit.params, &mut state, &|_| i, 1e-4);
    }
    assert_eq!(h.unit.state.p, state.p);
    let o = pack::evaluate(&h.unit.params, &state, &i);
    assert_eq!(h.store.real(FRICTION), o.friction);
    assert_eq!(h.store.real(TOP_OUT.friction), o.rings[0].friction);
    assert_eq!(h.store.real(P_LAND2), state.p[0]);
    assert!(h.store.real(P_LAND2) > 1.5e5 && h.store.real(MASS_IN) > 0.0);
    let m0 = PackState::initial(&h.unit.params).gas_mass(&h.unit.params);
    let closure = h.store.real(MASS_IN) - h.store.real(MASS_BLOWBY) - (h.store.real(GAS_MASS) - m0);
    assert!(closure.abs() < 1e-8 * h.store.real(MASS_IN), "{closure}");
    // l/min at 0 C, 1.01325 bar: mdot R T / p x 60000.
    let lpm = h.store.real(BLOWBY) * 287.05 * 273.15 / 1.01325e5 * 6e4;
    assert!((h.store.real(BLOWBY_LPM) - lpm).abs() <= 1e-12 * lpm.abs().max(1e-30));
    // The step mean of the blow-by is the last step's mass into the crankcase over the step.
    let before = h.store.real(MASS_BLOWBY);
    h.step(1e-4).unwrap();
    h.refresh().unwrap();
    let step_mean = (h.store.real(MASS_BLOWBY) - before) / 1e-4;
    assert!((h.store.real(BLOWBY_STEP_MEAN) - step_mean).abs() <= 1e-9 * step_mean && step_mean > 0.0, "{step_mean}");
    // Outputs are a function of the state and inputs: refreshing again changes nothing.
    let f = h.store.real(FRICTION);
    h.refresh().unwrap();
    assert_eq!(h.store.real(FRICTION), f);
}
