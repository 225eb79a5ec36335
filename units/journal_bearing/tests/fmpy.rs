//! The short-bearing FMU in fmpy: validation, state round trip, two
//! instances, and fmpy's simulation against the Rust physics called directly.

use e2e_tests::{fmpy_whirl_orbit_equals, standard_fmpy_checks};
use journal_bearing::physics::{evaluate, BearingParams};

#[test]
fn passes_fmpy_validation_state_roundtrip_and_two_instances() {
    standard_fmpy_checks("journal_bearing", 1e-4, 20, &[("x", 6e-6), ("y", -12e-6), ("vx", 1e-3), ("vy", -2e-3), ("omega", 188.5)]);
}

#[test]
fn fmpy_simulation_equals_the_rust_physics() {
    let p = BearingParams::default();
    fmpy_whirl_orbit_equals("journal_bearing", |[x, y, vx, vy, omega]| {
        let o = evaluate(&p, x, y, vx, vy, omega);
        [o.fx, o.fy, o.torque, o.attitude_angle, o.eccentricity_ratio, o.film_load, o.asperity_load]
    });
}
