//! Physics of the crank-train unit: plain functions and data, SI units, no
//! FMI types. See [`model`] for the bodies, coordinates and equations,
//! [`integrator`] for the time integration, [`sim`] for the stepped state.
//!
//! Formulation (why minimal coordinates): the crank train is a single closed
//! loop whose closure has an exact explicit solution (the piston axial
//! position from the crank-pin position and the lateral pin position), so a
//! minimal-coordinate Lagrangian formulation has no constraint equations, no
//! drift and no stabilisation to tune, and it is the smallest system to
//! solve (seven rigid-body coordinates, plus the flywheel twist, two
//! crankshaft bending modes and one connecting-rod bending mode when `flexible`). Body contributions are projected onto
//! the coordinates through Jacobians computed by forward jets ([`jet`]), so
//! the equations are exactly consistent with the kinetic energy.
//!
//! Modal bodies: the jets carry gradients of fixed length
//! [`jet::N`] = 13 (seven rigid coordinates, the flywheel twist [`model::ET`],
//! the crankshaft bending modes [`model::B1`], [`model::B2`], the connecting-rod
//! bending mode [`model::RB`], locked when rigid, and the floating big end
//! [`model::BX`], [`model::BY`], locked with `ideal_big_end`:
//! the extra zero gradient entries leave rigid runs bit-identical). The bending
//! modes map the interface points as `O + R (rho_0 + Phi b)` with the same jet
//! arithmetic (the Jacobian columns `R Phi` and their convective terms come out of
//! the chain rule) and add `K_modal b + C_modal b'` to the generalised forces and
//! to Newton's `k`, `c` matrices exactly as the linear force elements do; see
//! docs/model.md sections 4.3-4.4 for the mean-axis frame and the neglected terms. The connecting rod's
//! mode enters the loop closure instead: the rod's mean-axis frame is placed so that
//! its deflected end centres sit on the crank pin and the piston pin (see [`model`]).
//! A further modal body (flywheel) would follow the same pattern (raise `N`). Jets
//! ([`jet::JetK`]), the LU ([`linalg::LuK`]) and the integrator ([`integrator::MechSystem`])
//! are generic over the coordinate count; this model is their `N` = 13 instance (so
//! its arithmetic is unchanged) and [`inline`], the N-cylinder inline crank train
//! (docs/model.md section 4.8), their 29-coordinate one (17 rigid, 12 of the crankshaft's
//! bending across the throws, locked unless `crankshaft_bending`).
//!
//! Sources: thesis ch. 3 and 5 (bodies, joints, the ADAMS rigid model of
//! Table 5.1, data of Table 5.2); docs/model.md sections 1, 2, 4, 8;
//! projected equations as in Schiehlen / Kane (TMT method); TR-BDF2 after
//! Hosea & Shampine (1996).
//!
//! Architecture invariant: no FMI types, no `unsafe`, no I/O except parsing
//! the text of a load table handed in by the shell.

// Index loops over small fixed-size arrays read like the equations they implement.
#![allow(clippy::needless_range_loop)]

pub mod crank_beam;
pub mod integrator;
pub mod kinematics;
pub mod inline;
pub mod jet;
pub mod linalg;
pub mod model;
pub mod sim;
pub mod table;
pub mod torsion;

#[cfg(test)]
mod tests;
