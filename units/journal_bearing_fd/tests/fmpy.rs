//! The finite-width bearing FMU in fmpy: validation, state round trip, two
//! instances, and fmpy's simulation against the Rust physics called directly.
//!
//! The FMU warm-starts each Reynolds solve from the previous field; the
//! active-set solver returns the exact solution of the discrete complementarity
//! problem (unique: the finite-volume matrix is symmetric positive definite), so
//! the result does not depend on that history and every row is compared with a
//! cold-start evaluation ([`evaluate_cold`]) of the same inputs.

use e2e_tests::{fmpy_whirl_orbit_equals, standard_fmpy_checks};
use journal_bearing_fd::physics::{evaluate_cold, FdParams};

#[test]
fn passes_fmpy_validation_state_roundtrip_and_two_instances() {
    standard_fmpy_checks("journal_bearing_fd", 1e-4, 20, &[("x", 6e-6), ("y", -12e-6), ("vx", 1e-3), ("vy", -2e-3), ("omega", 188.5)]);
}

#[test]
fn fmpy_simulation_equals_the_rust_physics() {
    let p = FdParams::default();
    fmpy_whirl_orbit_equals("journal_bearing_fd", |[x, y, vx, vy, omega]| {
        let o = evaluate_cold(&p, x, y, vx, vy, omega);
        [o.fx, o.fy, o.torque, o.attitude_angle, o.eccentricity_ratio, o.film_load, o.asperity_load]
    });
}
