//! # tribology: contact physics shared by the piston-skirt, ring-pack and journal-bearing units
//!
//! Plain functions and structs in SI units, no FMI types, no `unsafe`, no I/O.
//! The model is the one of docs/model.md sections 6-7 (after the thesis
//! "multi-physics engine", sections 4.3-4.5 and 5.5.5-5.5.7):
//!
//! - [`reynolds`]: 1-D Reynolds equation of a parabolic line contact
//!   `h(x) = h_m + x^2 / (2 R)` under sliding and squeeze, fully flooded inlet,
//!   Reynolds exit condition; analytic solution by the substitution
//!   `x = sqrt(2 R h_m) tan(gamma)` (thesis eqs 4.28-4.40) and an independent
//!   numerical integration in `x` used to check it.
//! - [`greenwood_tripp`]: the statistical functions `F_n(lambda)` evaluated exactly
//!   (closed form for `F_2`, quadrature and an exact-derivative Hermite spline for
//!   `F_5/2`), the Teodorescu polynomial fits as an option within their range,
//!   asperity load and area (uniform or integrated over the parabolic profile),
//!   the asperity pressure of a local film `p_a(h)` and its integral over a
//!   journal bearing's contact arc (used by `journal_bearing` and `journal_bearing_fd`).
//! - [`friction`]: viscous (Newtonian) and Eyring shear over the film, boundary
//!   friction `tau0 A_a + varsigma W_a` (thesis Fig. 5.21 flow chart).
//! - [`lubricant`]: Vogel viscosity, the linear TDC -> BDC liner temperature profile.
//! - [`special`], [`quadrature`], [`roots`]: erfc, Gauss-Legendre, bracketed root solver;
//!   [`lazy_grid`]: table nodes computed by chunk when first read (the spline tables above).
//!
//! Architecture invariant: no FMI code and no unit state here; every function is
//! a pure function of its arguments and never panics on finite input.

#![forbid(unsafe_code)]
// `!(x > 0.0)` is deliberate throughout: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod average_flow;
pub mod friction;
pub mod greenwood_tripp;
pub mod journal;
pub mod lazy_grid;
pub mod lubricant;
pub mod quadrature;
pub mod reynolds;
pub mod roots;
pub mod special;

pub use friction::{boundary_friction, shear_force_per_width, BoundaryFriction, ShearModel};
pub use greenwood_tripp::{f_n_quadrature, f_2, f_2_fast, f_3_2, f_5_2, teodorescu_f_2, teodorescu_f_5_2, composite_modulus, AsperityModel, GreenwoodTripp, StatFunctions, PRESSURE_LAMBDA_CUT};
pub use lubricant::{LinerTemperature, Vogel};
pub use reynolds::{LineContact, LineContactSolution};
pub use roots::{brent, RootError};
