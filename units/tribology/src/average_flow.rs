//! Mixed lubrication of a rough line contact by the **average flow model**
//! (Patir & Cheng 1978, 1979) with the Gaussian mean gap and contact factor
//! (Wu & Zheng 1989), for the ring pack (and any 1-D parabolic conjunction
//! whose film can close to asperity contact).
//!
//! The fluid flows through the *mean gap* `h_T(h) = E[max(h - delta, 0)] > 0`
//! of the rough surfaces, which never closes; the asperities
//! ([`crate::greenwood_tripp`]) carry the rest of the load. No floor, no
//! regularisation (why the smooth film needs one: docs/model.md section 7).
//!
//! **Equations** (all with `H = h / sigma`, `h` the nominal separation, which
//! may be negative, `sigma` the composite RMS roughness; the moving surface
//! slides at `u`, the other is at rest):
//!
//! - Mean gap of a Gaussian surface: `h_T / sigma = H Phi(H) + phi(H)`
//!   (`Phi`, `phi` the standard normal distribution and density), the contact
//!   factor `phi_c = d h_T / d h = Phi(H)`. Wu & Zheng (1989, ASME J. Tribol.
//!   111:188-191) fitted `phi_c = exp(-0.6912 + 0.782 H - 0.304 H^2 + 0.0401 H^3)`
//!   for `0 <= H < 3` (1 above); that fit is `Phi(H)` to 0.36 % ([`wu_zheng_contact_factor`],
//!   tested); this module uses the exact `Phi`.
//! - 1-D average Reynolds equation (Patir & Cheng 1978, ASME J. Lubr. Technol.
//!   100:12-17, eq. 19 with one moving surface, Wu & Zheng 1989 for the mean gap):
//!   `d/dx (phi_x h^3 / (12 eta) dp/dx) = u/2 d h_T/dx + u/2 sigma d phi_s/dx + d h_T/dt`,
//!   i.e. the volume flux per unit width
//!   `q = -phi_x h^3 / (12 eta) dp/dx + u/2 (h_T + sigma phi_s)` with `dq/dx = -phi_c dh/dt`.
//! - Pressure flow factor, isotropic roughness (`gamma = 1`), Patir & Cheng 1978
//!   Table 1: `phi_x = 1 - 0.90 exp(-0.56 H)`, fitted for `H > 0.5`.
//!   Below `H_0 = 0.5` the fit has no data (and `phi_x h^3` turns negative
//!   for `h < 0`). There the conductance `K = phi_x H^3` is continued as a
//!   power of the mean gap, `K = K_0 (h_T / h_T(H_0))^m`, with `K_0` and `m`
//!   matching the Patir-Cheng value and slope at `H_0` (C^1): the flow goes
//!   to zero with the mean gap (the channels between the contact spots close)
//!   and stays positive. This continuation is this module's closure, not a
//!   published fit (the Patir-Cheng data end at `H = 0.5`); it only matters
//!   when the film carries little of the load.
//! - Shear flow factor, Patir & Cheng 1979 (ASME J. Lubr. Technol. 101:220-229,
//!   Table 2, `gamma = 1`): `Phi_s = 1.899 H^0.98 exp(-0.92 H + 0.05 H^2)` for
//!   `H <= 5`, `1.126 exp(-0.25 H)` above; `phi_s = (V_r1 - V_r2) Phi_s` with
//!   `V_r1 = sigma_1^2 / sigma^2` the variance share of the *moving* surface
//!   (zero for equal roughness). Below `H_0` the same C^1 mean-gap continuation.
//! - Shear stress factor of the Couette stress, Patir & Cheng 1979 eq. (for the
//!   polynomial height density `35/(96 c) (1 - d^2/c^2)^3`, `c = 3 sigma`, which
//!   they use for `phi_f`), `z = H/3`:
//!   `phi_f = 35/32 z [ (1 - z^2)^3 ln(300 (1 + z)) + (-55 + z(132 + z(345 + z(-160 + z(-405 + z(60 + 147 z)))))) / 60 ]`
//!   for `z <= 1`, `phi_f = 35/32 z [ (1 - z^2)^3 ln((z + 1)/(z - 1)) + z/15 (66 + z^2 (30 z^2 - 80)) ]`
//!   for `z > 1` (`-> 1 + 1/H^2` for large `H`, used above `z = 20`). The
//!   mean Couette stress is `eta u phi_f / h = (eta u / sigma) phi_f / H`; the
//!   bracket times `z` is regular for `-1 < z <= 1` and `phi_f / H -> 0` at
//!   `z = -1` (`H = -3`: no fluid left in that density), 0 below. The constant
//!   300 is Patir & Cheng's cut of the logarithmic divergence of `E[1/gap]` (a
//!   published model constant, not a numerical floor of this code).
//!   The Poiseuille part of the shear (`phi_fp h/2 dp/dx`) and the stress
//!   correction `phi_fs` of unequal roughness are not included (the thesis
//!   friction has no Poiseuille part either; `phi_fs` vanishes for equal roughness).
//!
//! **Boundary conditions and cavitation.** Flow coordinate `x` (lubricant
//! entrained towards `+x`; for `u < 0` the face is mirrored), parabolic
//! profile `h = h_n + x^2 / (2R)`, fully flooded inlet `p(x_in) = 0`,
//! cavitation by the complementarity `p >= 0`. In 1-D this has one pressurised
//! interval `[x_in, x_e]` with the Reynolds (Swift-Stieber) exit `p = dp/dx = 0`,
//! or a full film to `p(x_out) = 0`, found directly: the first integral gives
//! `dp/dx = 12 eta (u/2 g - q(x)) / (sigma^3 K)`, `g = h_T + sigma phi_s`,
//! `q(x) = q_e + hdot int_x^{x_e} phi_c`, and `p(x_e) = 0` is a scalar equation
//! in cumulative integrals (composite Simpson on [`AverageFlowContact::NODES`]
//! nodes in `gamma = atan(xi / s)`, `xi = x / sqrt(2 R sigma)`,
//! `s = sqrt(|H_n| + 1)`; the exit refined by cubic Hermite interpolation): one
//! pass of flow-factor evaluations per solve, no active-set iteration. A
//! separating squeeze that makes the inlet pressure negative gives the
//! cavitated zero-pressure solution (no film reformation).
//!
//! Must never: return a negative mean gap, a negative load, or a non-finite
//! value for finite input; panic; allocate (fixed-size stack arrays).
//! A load that exceeds every finite value (a closing mean gap that no
//! longer conducts) is returned as `f64::INFINITY` in
//! [`AverageFlowSolution::load_per_width`] only, never as NaN, so that a
//! bracketing solver can use it.

use crate::greenwood_tripp::f_1;
use crate::roots::brent;
use crate::special::{normal_pdf, normal_q};
use std::sync::OnceLock;

/// Lower end of the Patir-Cheng fits (`H > 0.5`); below it the mean-gap continuation.
pub const H_0: f64 = 0.5;

/// Patir & Cheng (1978) isotropic pressure flow factor `phi_x = 1 - 0.9 exp(-0.56 H)`
/// (the fit itself, any `H`; valid for `H > 0.5`).
pub fn pressure_flow_factor_pc(h_ratio: f64) -> f64 {
    1.0 - 0.9 * (-0.56 * h_ratio).exp()
}

/// Patir & Cheng (1979) isotropic shear flow factor `Phi_s(H)` (the fit itself, `H > 0`).
pub fn shear_flow_factor_pc(h_ratio: f64) -> f64 {
    if h_ratio <= 5.0 {
        1.899 * h_ratio.powf(0.98) * (-0.92 * h_ratio + 0.05 * h_ratio * h_ratio).exp()
    } else {
        1.126 * (-0.25 * h_ratio).exp()
    }
}

/// Wu & Zheng (1989) fit of the contact factor, `0 <= H < 3` (1 above; `Phi(H)` below 0).
/// Kept as the published reference for [`contact_factor`].
pub fn wu_zheng_contact_factor(h_ratio: f64) -> f64 {
    if h_ratio >= 3.0 {
        1.0
    } else if h_ratio >= 0.0 {
        (-0.6912 + 0.782 * h_ratio - 0.304 * h_ratio * h_ratio + 0.0401 * h_ratio.powi(3)).exp()
    } else {
        normal_q(-h_ratio)
    }
}

const T_LO: f64 = -10.0;
const T_HI: f64 = 13.0;
const T_STEP: f64 = 0.01;

/// Hermite tables of `ln(h_T/sigma)` and `ln Phi` with exact node slopes.
struct GapTable {
    ln_ht: Vec<f64>,
    dln_ht: Vec<f64>,
    ln_c: Vec<f64>,
    dln_c: Vec<f64>,
}

fn gap_table() -> &'static GapTable {
    static T: OnceLock<GapTable> = OnceLock::new();
    T.get_or_init(|| {
        let n = ((T_HI - T_LO) / T_STEP).round() as usize + 1;
        let mut t = GapTable { ln_ht: Vec::with_capacity(n), dln_ht: Vec::with_capacity(n), ln_c: Vec::with_capacity(n), dln_c: Vec::with_capacity(n) };
        for i in 0..n {
            let h = T_LO + T_STEP * i as f64;
            let (ht, c, d) = (mean_gap_exact(h), normal_q(-h), normal_pdf(h));
            t.ln_ht.push(ht.ln());
            t.dln_ht.push(c / ht);
            t.ln_c.push(c.ln());
            t.dln_c.push(d / c);
        }
        t
    })
}

#[inline]
fn hermite(y: &[f64], dy: &[f64], i: usize, t: f64) -> f64 {
    let (y0, y1, m0, m1) = (y[i], y[i + 1], dy[i] * T_STEP, dy[i + 1] * T_STEP);
    let t2 = t * t;
    let t3 = t2 * t;
    (2.0 * t3 - 3.0 * t2 + 1.0) * y0 + (t3 - 2.0 * t2 + t) * m0 + (-2.0 * t3 + 3.0 * t2) * y1 + (t3 - t2) * m1
}

/// Mean gap `h_T / sigma = H Phi(H) + phi(H) = F_1(-H)` (the Greenwood-Tripp
/// `F_1` of the mirrored height), exact: closed form for `H >= -13`,
/// quadrature below (where it is below 1e-38).
pub fn mean_gap_exact(h_ratio: f64) -> f64 {
    if h_ratio > 40.0 {
        return h_ratio; // H Phi + phi = H to within phi(40) ~ 1e-349
    }
    f_1(-h_ratio)
}

/// Mean gap `h_T / sigma` and contact factor `Phi(H)` on the hot path: Hermite
/// splines of their logarithms (exact nodes and slopes, step 0.01) on
/// [-10, 13], exact outside (tested against [`mean_gap_exact`] to 1e-9).
#[inline]
pub fn mean_gap_and_contact_factor(h_ratio: f64) -> (f64, f64) {
    if h_ratio >= T_HI {
        return (h_ratio, 1.0);
    }
    if !(h_ratio >= T_LO) {
        return (mean_gap_exact(h_ratio), normal_q(-h_ratio));
    }
    let s = (h_ratio - T_LO) / T_STEP;
    let tb = gap_table();
    let i = (s as usize).min(tb.ln_ht.len() - 2); // s >= 0: truncation is floor
    let t = s - i as f64;
    (hermite(&tb.ln_ht, &tb.dln_ht, i, t).exp(), hermite(&tb.ln_c, &tb.dln_c, i, t).exp())
}

/// The mean gap `h_T / sigma` of [`mean_gap_and_contact_factor`] without the contact factor.
#[inline]
pub fn mean_gap(h_ratio: f64) -> f64 {
    if h_ratio >= T_HI {
        return h_ratio;
    }
    if !(h_ratio >= T_LO) {
        return mean_gap_exact(h_ratio);
    }
    let s = (h_ratio - T_LO) / T_STEP;
    let tb = gap_table();
    let i = (s as usize).min(tb.ln_ht.len() - 2); // s >= 0: truncation is floor
    hermite(&tb.ln_ht, &tb.dln_ht, i, s - i as f64).exp()
}

/// Contact factor `phi_c = d h_T / d h = Phi(H)` (exact; Wu & Zheng's quantity).
pub fn contact_factor(h_ratio: f64) -> f64 {
    normal_q(-h_ratio)
}

/// Patir & Cheng (1979) shear stress factor `phi_f(H)` for `H > 0` (polynomial
/// height density, module docs); `1 + 1/H^2` above `H = 60`.
pub fn shear_stress_factor_pc(h_ratio: f64) -> f64 {
    let z = h_ratio / 3.0;
    if z > 20.0 {
        return 1.0 + 1.0 / (h_ratio * h_ratio);
    }
    z * couette_bracket(z)
}

/// `35/32 [..]` of `phi_f = z * bracket`, regular for `z > -1`.
fn couette_bracket(z: f64) -> f64 {
    let a = 1.0 - z * z;
    let a3 = a * a * a;
    if z <= 1.0 {
        let poly = -55.0 + z * (132.0 + z * (345.0 + z * (-160.0 + z * (-405.0 + z * (60.0 + 147.0 * z)))));
        35.0 / 32.0 * (a3 * (300.0 * (1.0 + z)).ln() + poly / 60.0)
    } else {
        35.0 / 32.0 * (a3 * ((z + 1.0) / (z - 1.0)).ln() + z / 15.0 * (66.0 + z * z * (30.0 * z * z - 80.0)))
    }
}

/// Mean Couette stress per `eta u / sigma`: `phi_f(H) / H`, continuous for all
/// `H`, 0 for `H <= -3` (module docs).
pub fn couette_stress_factor(h_ratio: f64) -> f64 {
    let z = h_ratio / 3.0;
    if z > 20.0 {
        return (1.0 + 1.0 / (h_ratio * h_ratio)) / h_ratio;
    }
    if !(z > -1.0) {
        return 0.0;
    }
    couette_bracket(z) / 3.0
}

/// Upper bound of [`couette_stress_factor`] over `[H, inf)`: the factor rises from 0
/// at `H = -3` to its peak 1.820876 at `H = 0.38426` and falls from there on (both
/// tested by a dense scan), so the bound is the factor itself from `H = 0.5` on and
/// the peak, rounded up to 1.8209, below. A face whose minimum is at `H_n` has every
/// node at `H >= H_n`: where `(eta u / sigma)` times this bound is at most `tau0`, the
/// Eyring switch of [`AverageFlowContact::shear_force_per_width`] cannot act.
pub fn couette_stress_bound(h_ratio: f64) -> f64 {
    if h_ratio >= 0.5 {
        couette_stress_factor(h_ratio)
    } else {
        1.8209
    }
}

/// Rough surface pair: composite roughness and the variance share of the moving surface.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Roughness {
    /// Composite RMS roughness `sigma` \[m\].
    pub sigma: f64,
    /// `V_r1 = sigma_1^2 / sigma^2` of the moving surface, in \[0, 1\] (0.5: equal).
    pub moving_share: f64,
}

/// Flow factors at one film parameter (dimensionless).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlowFactors {
    /// Mean gap `h_T / sigma` (> 0).
    pub mean_gap: f64,
    /// Contact factor `Phi(H)`.
    pub contact: f64,
    /// Pressure-flow conductance `K = phi_x H^3` (continued below `H_0`; > 0 or 0 when it underflows).
    pub conductance: f64,
    /// Couette flux factor `g / sigma = h_T / sigma + phi_s`.
    pub couette: f64,
}

/// Constants of the C^1 continuation below `H_0` (module docs).
#[derive(Debug, Clone, Copy)]
struct Continuation {
    ln_ht0: f64,
    ln_k0: f64,
    m_k: f64,
    ln_s0: f64,
    m_s: f64,
}

fn continuation() -> &'static Continuation {
    static C: OnceLock<Continuation> = OnceLock::new();
    C.get_or_init(|| {
        let ht0 = mean_gap_exact(H_0);
        let phi0 = normal_q(-H_0);
        // d ln(h_T)/dH = Phi / h_T; d ln K/dH and d ln Phi_s/dH of the fits at H_0.
        let e = (-0.56 * H_0).exp();
        let dlnk = 0.9 * 0.56 * e / (1.0 - 0.9 * e) + 3.0 / H_0;
        let dlns = 0.98 / H_0 - 0.92 + 0.1 * H_0;
        Continuation {
            ln_ht0: ht0.ln(),
            ln_k0: (pressure_flow_factor_pc(H_0) * H_0.powi(3)).ln(),
            m_k: dlnk * ht0 / phi0,
            ln_s0: shear_flow_factor_pc(H_0).ln(),
            m_s: dlns * ht0 / phi0,
        }
    })
}

impl Roughness {
    /// Shear-flow factor `phi_s = (2 V_r1 - 1) Phi_s(H)` from the mean gap (continuation below `H_0`).
    fn phi_s(&self, h_ratio: f64, ht: f64) -> f64 {
        let w = 2.0 * self.moving_share - 1.0;
        if w == 0.0 {
            return 0.0;
        }
        let s = if h_ratio >= H_0 {
            shear_flow_factor_pc(h_ratio)
        } else {
            let c = continuation();
            (c.ln_s0 + c.m_s * (ht.ln() - c.ln_ht0)).exp()
        };
        w * s
    }

    /// The Couette flux factor alone, `h_T / sigma + phi_s` (as [`Self::factors`]`.couette`).
    #[inline]
    pub fn couette(&self, h_ratio: f64) -> f64 {
        let ht = mean_gap(h_ratio);
        ht + self.phi_s(h_ratio, ht)
    }

    /// All flow factors at `H = h / sigma`.
    #[inline]
    pub fn factors(&self, h_ratio: f64) -> FlowFactors {
        let (ht, c) = mean_gap_and_contact_factor(h_ratio);
        let k = if h_ratio >= H_0 {
            pressure_flow_factor_pc(h_ratio) * h_ratio * h_ratio * h_ratio
        } else {
            let co = continuation();
            (co.ln_k0 + co.m_k * (ht.ln() - co.ln_ht0)).exp()
        };
        FlowFactors { mean_gap: ht, contact: c, conductance: k, couette: ht + self.phi_s(h_ratio, ht) }
    }
}

/// A rough parabolic face `h = h_n + x^2 / (2R)` on `[x_in, x_out]` (measured
/// from the minimum along the direction of positive `u`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AverageFlowContact {
    /// Profile radius `R` \[m\].
    pub radius: f64,
    /// Face start and end \[m\] (`x_lo < 0 < x_hi` for a crowned face).
    pub x_lo: f64,
    pub x_hi: f64,
    pub roughness: Roughness,
}

/// Solution per unit width.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AverageFlowSolution {
    /// Hydrodynamic load per unit width \[N/m\] (>= 0; `INFINITY` if no finite load can balance).
    pub load_per_width: f64,
    /// Peak film pressure \[Pa\].
    pub p_max: f64,
    /// Exit (rupture) point in the flow coordinate \[m\] (face end for a full film).
    pub x_exit: f64,
    /// Couette flux factor at the exit `g_e / sigma` (cavitated film fraction `g_e / g` beyond).
    pub g_exit: f64,
    /// Full film to the trailing edge (no rupture on the face).
    pub full_film: bool,
    /// `u >= 0` (flow coordinate = face coordinate); mirrored otherwise.
    pub forward: bool,
    /// Nominal separation at the minimum \[m\] and the mean gap there \[m\] (> 0).
    pub h_nominal: f64,
    pub mean_gap: f64,
    pub viscosity: f64,
    pub speed: f64,
    pub squeeze_velocity: f64,
}

const N: usize = AverageFlowContact::NODES;

/// `tan(g0 + j dg)` for `j = 0, 1, ...` by the addition theorem
/// `tan(a + dg) = (tan a + T) / (1 - T tan a)`, `T = tan(dg)`, one division
/// per node instead of a `tan` (the nodes of both quadratures in `gamma`). The
/// recurrence restarts from an exact `tan` every [`TanNodes::RESTART`] nodes,
/// which bounds the accumulated rounding (tested: within 1e-13 relative of
/// the direct `tan` on the quadrature grids, `tan_recurrence_is_the_direct_tan`).
struct TanNodes {
    g0: f64,
    dg: f64,
    t_dg: f64,
    j: usize,
    t: f64,
}

impl TanNodes {
    const RESTART: usize = 16;

    fn new(g0: f64, dg: f64) -> Self {
        TanNodes { g0, dg, t_dg: dg.tan(), j: 0, t: 0.0 }
    }

    #[inline]
    fn next_tan(&mut self) -> f64 {
        self.t = if self.j.is_multiple_of(Self::RESTART) { (self.g0 + self.dg * self.j as f64).tan() } else { (self.t + self.t_dg) / (1.0 - self.t_dg * self.t) };
        self.j += 1;
        self.t
    }
}

impl AverageFlowContact {
    /// Simpson intervals of the quadrature in `gamma` (even).
    pub const NODES: usize = 64;

    fn scales(&self, h_n: f64) -> (f64, f64, f64) {
        let sigma = self.roughness.sigma;
        let ell = (2.0 * self.radius * sigma).sqrt();
        let s = (h_n.abs() / sigma + 1.0).sqrt();
        (sigma, ell, s)
    }

    /// Face ends in the flow coordinate for the sign of `u` (mirrored for `u < 0`).
    fn flow_ends(&self, u: f64) -> (f64, f64) {
        if u < 0.0 {
            (-self.x_hi, -self.x_lo)
        } else {
            (self.x_lo, self.x_hi)
        }
    }

    /// Solve for viscosity `eta`, sliding speed `u` (either sign), nominal
    /// separation `h_n` (any sign) and its rate `hdot`.
    pub fn solve(&self, eta: f64, u: f64, h_n: f64, hdot: f64) -> AverageFlowSolution {
        let mut sol = AverageFlowSolution { h_nominal: h_n, viscosity: eta, speed: u.abs(), squeeze_velocity: hdot, forward: !(u < 0.0), ..Default::default() };
        let (sigma, ell, s) = self.scales(h_n);
        let hr = h_n / sigma;
        sol.mean_gap = sigma * mean_gap(hr);
        let (x_in, x_out) = self.flow_ends(u);
        sol.x_exit = x_in;
        if !(eta > 0.0) || !u.is_finite() || !hdot.is_finite() || !h_n.is_finite() || !(x_out > x_in) {
            return sol;
        }
        let a = 0.5 * u.abs();
        let b = hdot * ell / sigma;
        if a == 0.0 && !(b < 0.0) {
            return sol; // rest or separation without sliding: cavitated, no load
        }
        let (g_in, g_out) = ((x_in / ell / s).atan(), (x_out / ell / s).atan());
        let dg = (g_out - g_in) / N as f64;
        // Node values: xi, dxi/dgamma, flow factors.
        let mut xi = [0.0; N + 1];
        let mut jac = [0.0; N + 1];
        let mut inv_k = [0.0; N + 1];
        let mut gg = [0.0; N + 1];
        let mut pc = [0.0; N + 1];
        let mut nodes = TanNodes::new(g_in, dg);
        for j in 0..=N {
            let t = nodes.next_tan();
            xi[j] = s * t;
            jac[j] = s * (1.0 + t * t);
            let f = self.roughness.factors(hr + xi[j] * xi[j]);
            inv_k[j] = 1.0 / f.conductance; // +inf where the conductance underflows
            gg[j] = f.couette;
            pc[j] = f.contact;
        }
        // Cumulative integrals over gamma (Simpson on pairs, the 3-point rule for odd nodes).
        let cum = |f: &dyn Fn(usize) -> f64, out: &mut [f64; N + 1]| {
            out[0] = 0.0;
            let mut j = 0;
            while j < N {
                let (f0, f1, f2) = (f(j), f(j + 1), f(j + 2));
                out[j + 1] = out[j] + dg / 12.0 * (5.0 * f0 + 8.0 * f1 - f2);
                out[j + 2] = out[j] + dg / 3.0 * (f0 + 4.0 * f1 + f2);
                j += 2;
            }
        };
        let mut c0 = [0.0; N + 1]; // int 1/K
        let mut c1 = [0.0; N + 1]; // int g/K
        let mut cx0 = [0.0; N + 1]; // int xi/K
        let mut cx1 = [0.0; N + 1]; // int xi g/K
        cum(&|j| jac[j] * inv_k[j], &mut c0);
        cum(&|j| jac[j] * gg[j] * inv_k[j], &mut c1);
        cum(&|j| jac[j] * xi[j] * inv_k[j], &mut cx0);
        cum(&|j| jac[j] * xi[j] * gg[j] * inv_k[j], &mut cx1);
        // Squeeze: the flux between x and the exit grows by hdot int phi_c; with
        // C_e - C(t) = (xi_e - t) - (D_e - D(t)), D = int (1 - phi_c) (decays: no
        // quadrature of a growing integrand), the squeeze terms are
        // E-moments: int (C_e - C)/K = xi_e G0 - Gx0 - D_e G0 + MD, and with t.
        let squeeze = b != 0.0;
        let mut cxx0 = [0.0; N + 1]; // int xi^2/K
        let mut cd = [0.0; N + 1]; // D = int (1 - phi_c)
        let mut cmd = [0.0; N + 1]; // int D/K
        let mut cmdx = [0.0; N + 1]; // int xi D/K
        if squeeze {
            cum(&|j| jac[j] * xi[j] * xi[j] * inv_k[j], &mut cxx0);
            cum(&|j| jac[j] * (1.0 - pc[j]), &mut cd);
            cum(&|j| jac[j] * cd[j] * inv_k[j], &mut cmd);
            cum(&|j| jac[j] * xi[j] * cd[j] * inv_k[j], &mut cmdx);
        }
        if !c0[N].is_finite() || !c1[N].is_finite() {
            sol.load_per_width = f64::INFINITY;
            return sol;
        }
        // Squeeze part of p(xi_e) at exit xi_e (values of the cumulatives at xi_e).
        let sq = |xe: f64, g0: f64, gx0: f64, de: f64, md: f64| xe * g0 - gx0 - de * g0 + md;
        // Exit function F(e) = a (G1 - g_e G0) - b sq (= p(x_e) / (12 eta ell / sigma^2)).
        let f_node = |j: usize| a * (c1[j] - gg[j] * c0[j]) - b * sq(xi[j], c0[j], cx0[j], cd[j], cmd[j]);
        // Start the scan at the minimum film unless the squeeze separates (the
        // exit is then possibly upstream); near the inlet the integrals are
        // tiny and their signs not meaningful against round-off.
        let j_start = if b > 0.0 { 1 } else { (1..=N).find(|&j| xi[j] >= 0.0).unwrap_or(N) };
        let mut exit_cell = None;
        for j in j_start..=N {
            let fj = f_node(j);
            let scale = a * (c1[j].abs() + gg[j] * c0[j]) + b.abs() * (xi[j].abs() * c0[j] + cx0[j].abs() + cd[j] * c0[j] + cmd[j]);
            let cut = if b > 0.0 && xi[j] < 0.0 { -1e-9 * scale } else { 0.0 };
            if !(fj > cut) {
                exit_cell = Some(j - 1);
                break;
            }
        }
        // Hermite interpolation of a cumulative integral inside cell k at fraction t.
        let herm = |c: &[f64; N + 1], d: &dyn Fn(usize) -> f64, k: usize, t: f64| {
            let (m0, m1) = (d(k) * dg, d(k + 1) * dg);
            let t2 = t * t;
            let t3 = t2 * t;
            (2.0 * t3 - 3.0 * t2 + 1.0) * c[k] + (t3 - 2.0 * t2 + t) * m0 + (-2.0 * t3 + 3.0 * t2) * c[k + 1] + (t3 - t2) * m1
        };
        // Exit state: xi_e, the moments at the exit and the exit flux factor q_e (= a g_e for the Reynolds exit).
        struct Exit {
            xi: f64,
            gx0: f64,
            gx1: f64,
            gxx0: f64,
            d: f64,
            mdx: f64,
            q: f64,
            full: bool,
        }
        let ex = match exit_cell {
            Some(0) => {
                // p < 0 at once: separating squeeze cavitates the inlet (documented limit).
                return sol;
            }
            Some(k) => {
                let at = |t: f64| {
                    let gam = g_in + dg * (k as f64 + t);
                    let x = s * gam.tan();
                    let f = self.roughness.factors(hr + x * x);
                    let v0 = herm(&c0, &|j| jac[j] * inv_k[j], k, t);
                    let v1 = herm(&c1, &|j| jac[j] * gg[j] * inv_k[j], k, t);
                    let vs = if squeeze {
                        sq(x, v0, herm(&cx0, &|j| jac[j] * xi[j] * inv_k[j], k, t), herm(&cd, &|j| jac[j] * (1.0 - pc[j]), k, t), herm(&cmd, &|j| jac[j] * cd[j] * inv_k[j], k, t))
                    } else {
                        0.0
                    };
                    (x, f.couette, a * (v1 - f.couette * v0) - b * vs)
                };
                let t = match brent(|t| at(t).2, 0.0, 1.0, 1e-13) {
                    Ok(r) => r.x,
                    Err(_) => 1.0, // the scan found F(k) > 0 >= F(k+1) up to round-off: take the cell end
                };
                let (x, g, _) = at(t);
                let h_ = |c: &[f64; N + 1], d: &dyn Fn(usize) -> f64| herm(c, d, k, t);
                Exit {
                    xi: x,
                    gx0: h_(&cx0, &|j| jac[j] * xi[j] * inv_k[j]),
                    gx1: h_(&cx1, &|j| jac[j] * xi[j] * gg[j] * inv_k[j]),
                    gxx0: if squeeze { h_(&cxx0, &|j| jac[j] * xi[j] * xi[j] * inv_k[j]) } else { 0.0 },
                    d: if squeeze { h_(&cd, &|j| jac[j] * (1.0 - pc[j])) } else { 0.0 },
                    mdx: if squeeze { h_(&cmdx, &|j| jac[j] * xi[j] * cd[j] * inv_k[j]) } else { 0.0 },
                    q: a * g,
                    full: false,
                }
            }
            None => {
                // Full film to the trailing edge: p(x_out) = 0 fixes the flux.
                let q = (a * c1[N] - b * sq(xi[N], c0[N], cx0[N], cd[N], cmd[N])) / c0[N];
                Exit { xi: xi[N], gx0: cx0[N], gx1: cx1[N], gxx0: cxx0[N], d: cd[N], mdx: cmdx[N], q, full: true }
            }
        };
        let (xi_e, q_e, full) = (ex.xi, ex.q, ex.full);
        // p(xi) = P0 [a G1(xi) - q_e G0(xi) - b (C_e G0(xi) - M(xi))], P0 = 12 eta ell / sigma^2.
        let p0 = 12.0 * eta * ell / (sigma * sigma);
        let p_at = |j: usize| a * c1[j] - q_e * c0[j] - b * sq(xi_e, c0[j], cx0[j], ex.d, cmd[j]);
        // Load: int p dx = ell int (xi_e - t) p'(t) dt = -ell p0 int t p' (p(xi_e) = 0), with
        // int t (C_e - C)/K = xi_e Gx0 - Gxx0 - D_e Gx0 + MDx.
        let int_t_dp = a * ex.gx1 - q_e * ex.gx0 - b * (xi_e * ex.gx0 - ex.gxx0 - ex.d * ex.gx0 + ex.mdx);
        let w = -ell * p0 * int_t_dp;
        // Peak pressure: largest node value before the exit, refined by a parabola in gamma.
        let last = exit_cell.unwrap_or(N);
        let mut jm = 0;
        let mut pm = 0.0;
        for j in 0..=last {
            let v = p_at(j);
            if v > pm {
                pm = v;
                jm = j;
            }
        }
        if jm > 0 && jm < last {
            let (y0, y1, y2) = (p_at(jm - 1), pm, p_at(jm + 1));
            let den = y0 - 2.0 * y1 + y2;
            if den < 0.0 {
                pm = y1 - 0.125 * (y2 - y0) * (y2 - y0) / den;
            }
        }
        sol.load_per_width = if w.is_nan() { f64::INFINITY } else { w.max(0.0) };
        sol.p_max = (p0 * pm).max(0.0);
        if !sol.p_max.is_finite() {
            sol.p_max = f64::MAX;
        }
        let x_e = ell * xi_e;
        sol.x_exit = if u < 0.0 { -x_e } else { x_e };
        sol.g_exit = q_e / a.max(f64::MIN_POSITIVE);
        sol.full_film = full;
        sol
    }

    /// Viscous (Couette) friction per unit width \[N/m\] (magnitude) of a solved
    /// contact over the whole face: mean stress `(eta u / sigma) phi_f/H`
    /// (Patir & Cheng 1979), Eyring `tau0 asinh(tau/tau0)` where it exceeds
    /// `tau0` (point by point, as the thesis flow chart) when `eyring`, times the
    /// film fraction `min(1, g_e / g)` behind the exit (Couette flux continuity).
    pub fn shear_force_per_width(&self, sol: &AverageFlowSolution, eyring: bool, tau0: f64) -> f64 {
        let (eta, u) = (sol.viscosity, sol.speed);
        if u == 0.0 || !(eta > 0.0) {
            return 0.0;
        }
        let (sigma, ell, s) = self.scales(sol.h_nominal);
        let hr = sol.h_nominal / sigma;
        let (x_in, x_out) = (self.x_lo, self.x_hi);
        let (g_in, g_out) = ((x_in / ell / s).atan(), (x_out / ell / s).atan());
        let dg = (g_out - g_in) / N as f64;
        let x_e = sol.x_exit; // in face coordinates (mirrored back)
        let tau_scale = eta * u / sigma;
        let mut sum = 0.0;
        let mut nodes = TanNodes::new(g_in, dg);
        for j in 0..=N {
            let t = nodes.next_tan();
            let xi = s * t;
            let hj = hr + xi * xi;
            let mut tau = tau_scale * couette_stress_factor(hj);
            if eyring && tau > tau0 {
                // asinh(r) for r > 1, where ln(r + sqrt(r^2 + 1)) has no cancellation.
                let r = tau / tau0;
                tau = tau0 * (r + (r * r + 1.0).sqrt()).ln();
            }
            let x = ell * xi;
            let behind = !sol.full_film && if sol.forward { x > x_e } else { x < x_e };
            let theta = if behind {
                let g = self.roughness.couette(hj);
                (sol.g_exit / g).min(1.0)
            } else {
                1.0
            };
            let wgt = if j == 0 || j == N { 1.0 } else if j % 2 == 1 { 4.0 } else { 2.0 };
            sum += wgt * theta * tau * s * (1.0 + t * t);
        }
        (sum * dg / 3.0 * ell).max(0.0)
    }
}

/// A positive function of the film parameter tabulated as `ln f` on a uniform
/// grid in `y = asinh(H)` (linear near contact, logarithmic for thick films)
/// and interpolated by cubic Hermite splines with central-difference slopes
/// (Catmull-Rom, third order). Built once per contact for the
/// inner loops of the units: the steady hydrodynamic load of an
/// [`AverageFlowContact`] is exactly `eta |u| W_1(H_n)` (linear in both when
/// there is no squeeze), so one table of `W_1` replaces every solve of a
/// force balance. Outside its range, or where the function is not positive
/// and finite, [`LogTable::eval`] returns `None` and the caller computes directly.
///
/// The nodes are computed in chunks of [`LogTable::CHUNK`] at the first
/// interpolation that needs them (a run visits part of the range: the E6
/// ring about half of it), each node exactly as a full build computes it, so
/// a lazily filled table interpolates bit for bit as a full one
/// (`lazy_table_is_the_full_build_bit_for_bit`). Tables cloned or made by one
/// [`LogTable::new_many`] share their nodes.
#[derive(Clone)]
pub struct LogTable {
    nodes: std::sync::Arc<LazyNodes>,
    /// Which of the functions evaluated together this table is.
    k: usize,
}

/// The nodes of [`LogTable::new_many`]: `len` nodes of `kinds` values each, `ln` taken, by chunk.
struct LazyNodes {
    y0: f64,
    dy: f64,
    /// `1 / dy` (for the spline's slope) and `len - 3` as a float (the last cell's end in `s`).
    inv_dy: f64,
    s_max: f64,
    len: usize,
    kinds: usize,
    /// `f(H, out)` writes the `kinds` values at `H` into `out`.
    f: Box<dyn Fn(f64, &mut [f64]) + Send + Sync>,
    chunks: Box<[OnceLock<Box<[f64]>>]>,
}

impl LazyNodes {
    /// Chunk `c` of the `ln` values (computing it if this is its first use).
    #[inline]
    fn chunk(&self, c: usize) -> &[f64] {
        match self.chunks[c].get() {
            Some(v) => v,
            None => self.fill_chunk(c),
        }
    }

    /// Compute chunk `c` (out of line: the hot path only reads).
    #[cold]
    #[inline(never)]
    fn fill_chunk(&self, c: usize) -> &[f64] {
        self.chunks[c].get_or_init(|| {
            let lo = c * LogTable::CHUNK;
            let hi = (lo + LogTable::CHUNK).min(self.len);
            let mut v = vec![0.0; (hi - lo) * self.kinds];
            for (node, out) in (lo..hi).zip(v.chunks_mut(self.kinds)) {
                // One node beyond each end of the range (node 0 and len - 1) for the end slopes.
                (self.f)((self.y0 + self.dy * (node as f64 - 1.0)).sinh(), out);
                for x in out.iter_mut() {
                    *x = x.ln();
                }
            }
            v.into_boxed_slice()
        })
    }

    /// `ln` of value `k` at node `j`.
    #[inline]
    fn ln(&self, j: usize, k: usize) -> f64 {
        let c = j / LogTable::CHUNK;
        self.chunk(c)[(j - c * LogTable::CHUNK) * self.kinds + k]
    }

    /// `ln` of value `k` at the four nodes `i .. i + 3` of a spline cell: one
    /// chunk read when they lie in one chunk (29 of 32 cells), else node by node.
    #[inline]
    fn ln4(&self, i: usize, k: usize) -> [f64; 4] {
        let c = i / LogTable::CHUNK;
        let off = i - c * LogTable::CHUNK;
        if off + 3 < LogTable::CHUNK {
            let n = self.kinds;
            let v = &self.chunk(c)[off * n + k..off * n + k + 3 * n + 1];
            [v[0], v[n], v[2 * n], v[3 * n]]
        } else {
            [self.ln(i, k), self.ln(i + 1, k), self.ln(i + 2, k), self.ln(i + 3, k)]
        }
    }
}

impl std::fmt::Debug for LogTable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let filled = self.nodes.chunks.iter().filter(|c| c.get().is_some()).count();
        write!(f, "LogTable {{ y0: {}, dy: {}, nodes: {}, function {} of {}, chunks filled: {filled} of {} }}", self.nodes.y0, self.nodes.dy, self.nodes.len, self.k, self.nodes.kinds, self.nodes.chunks.len())
    }
}

impl LogTable {
    /// Nodes per lazily computed chunk.
    pub const CHUNK: usize = 32;

    /// Tabulate `f` on `H in [h_lo, h_hi]` with grid step `dy` in `asinh(H)`.
    pub fn new(f: impl Fn(f64) -> f64 + Send + Sync + 'static, h_lo: f64, h_hi: f64, dy: f64) -> LogTable {
        let [t] = Self::new_many(move |h| [f(h)], h_lo, h_hi, dy);
        t
    }

    /// `K` functions tabulated together from one evaluation per node (`f`
    /// returns all `K` values at `H`), each exactly as [`LogTable::new`] would.
    pub fn new_many<const K: usize>(f: impl Fn(f64) -> [f64; K] + Send + Sync + 'static, h_lo: f64, h_hi: f64, dy: f64) -> [LogTable; K] {
        let (y0, y1) = (h_lo.asinh(), h_hi.asinh());
        let n = ((y1 - y0) / dy).ceil().max(3.0) as usize;
        let dy = (y1 - y0) / n as f64;
        let len = n + 3;
        let nodes = std::sync::Arc::new(LazyNodes {
            y0,
            dy,
            inv_dy: 1.0 / dy,
            s_max: (len - 3) as f64,
            len,
            kinds: K,
            f: Box::new(move |h, out| out.copy_from_slice(&f(h))),
            chunks: (0..len.div_ceil(Self::CHUNK)).map(|_| OnceLock::new()).collect(),
        });
        std::array::from_fn(|k| LogTable { nodes: nodes.clone(), k })
    }

    /// Compute every node now (what a full build costs; for timing).
    pub fn fill(&self) {
        for c in 0..self.nodes.chunks.len() {
            self.nodes.ln(c * Self::CHUNK, 0);
        }
    }

    /// `f(H)` by interpolation, `None` outside the table or where a node is not finite.
    #[inline]
    pub fn eval(&self, h_ratio: f64) -> Option<f64> {
        let (i, t) = self.locate(h_ratio)?;
        self.at(i, t)
    }

    /// `(self.eval(h), other.eval(h))` bit for bit, with one cell location when
    /// `other` is a table of the same [`LogTable::new_many`] (same nodes).
    #[inline]
    pub fn eval_with(&self, other: &LogTable, h_ratio: f64) -> (Option<f64>, Option<f64>) {
        if !std::sync::Arc::ptr_eq(&self.nodes, &other.nodes) {
            return (self.eval(h_ratio), other.eval(h_ratio));
        }
        match self.locate(h_ratio) {
            Some((i, t)) => (self.at(i, t), other.at(i, t)),
            None => (None, None),
        }
    }

    /// `f` at `H = sinh(y)`, given the grid coordinate `y = asinh(H)` itself
    /// (for solvers that iterate in `y`: no `asinh` per evaluation).
    #[inline]
    pub fn eval_asinh(&self, y: f64) -> Option<f64> {
        let (i, t) = self.locate_asinh(y)?;
        self.at(i, t)
    }

    /// The spline's `ln f` at `H = sinh(y)` and its slope `d ln f / dy` there, the
    /// exact derivative of the cubic (for Newton's method in `y`): `exp` of the first
    /// is [`LogTable::eval_asinh`] bit for bit. `None` where that is `None` or the
    /// slope is not finite.
    #[inline]
    pub fn ln_and_slope_asinh(&self, y: f64) -> Option<(f64, f64)> {
        let (i, t) = self.locate_asinh(y)?;
        let ln = self.nodes.ln4(i, self.k);
        let v = spline(ln, t);
        let [ym, y0, y1, y2] = ln;
        let (m0, m1) = (0.5 * (y1 - ym), 0.5 * (y2 - y0));
        let t2 = t * t;
        // d/dt of the Hermite form in `spline`, per unit y (t = (y - y_i) / dy).
        let dv_dt = (6.0 * t2 - 6.0 * t) * (y0 - y1) + (3.0 * t2 - 4.0 * t + 1.0) * m0 + (3.0 * t2 - 2.0 * t) * m1;
        let slope = dv_dt * self.nodes.inv_dy;
        if v.is_finite() && slope.is_finite() {
            Some((v, slope))
        } else {
            None
        }
    }

    /// Cell and fraction of `H` in the grid (`None` outside).
    #[inline]
    fn locate(&self, h_ratio: f64) -> Option<(usize, f64)> {
        // asinh as ln(|H| + sqrt(H^2 + 1)): within a few 1e-16 of `f64::asinh`
        // in absolute terms (what locating a cell needs), without log1p/hypot.
        let a = h_ratio.abs();
        let y = (a + (a * a + 1.0).sqrt()).ln();
        self.locate_asinh(if h_ratio < 0.0 { -y } else { y })
    }

    #[inline]
    fn locate_asinh(&self, y: f64) -> Option<(usize, f64)> {
        let len = self.nodes.len;
        let s = (y - self.nodes.y0) / self.nodes.dy;
        if !(s >= 0.0) || !(s <= self.nodes.s_max) {
            return None;
        }
        // s >= 0 here: the conversion truncates, which is `floor` (no libm call).
        let i = (s as usize).min(len - 4);
        Some((i, s - i as f64))
    }

    /// The spline in cell `i` at fraction `t` (from [`LogTable::locate`] of a table on the same grid).
    #[inline]
    fn at(&self, i: usize, t: f64) -> Option<f64> {
        spline_exp(self.nodes.ln4(i, self.k), t)
    }
}

/// The Catmull-Rom spline through the four `ln` values `[y_-1, y_0, y_1, y_2]` of
/// a cell at fraction `t` (cubic Hermite on the cell `[y_0, y_1]` with central-difference slopes).
#[inline]
fn spline(ln: [f64; 4], t: f64) -> f64 {
    let [ym, y0, y1, y2] = ln;
    let (m0, m1) = (0.5 * (y1 - ym), 0.5 * (y2 - y0));
    let t2 = t * t;
    let t3 = t2 * t;
    (2.0 * t3 - 3.0 * t2 + 1.0) * y0 + (t3 - 2.0 * t2 + t) * m0 + (-2.0 * t3 + 3.0 * t2) * y1 + (t3 - t2) * m1
}

/// `exp` of [`spline`]; `None` where the spline is not finite.
#[inline]
fn spline_exp(ln: [f64; 4], t: f64) -> Option<f64> {
    let v = spline(ln, t);
    if v.is_finite() {
        Some(v.exp())
    } else {
        None
    }
}

/// The steady solution (no squeeze) of one symmetric crowned face, tabulated
/// against `H_n`: without squeeze the exit condition `G1 - g_e G0 = 0` does not
/// involve `eta` or `u`, so the exit point and its flux factor are functions
/// of `H_n` alone, and the load and peak pressure are `eta |u|` times
/// functions of `H_n` alone (mirrored for `u < 0`). Four [`LogTable`]s on one
/// grid (step 0.004 in `asinh(H_n)`), built from one [`AverageFlowContact::solve`]
/// per node; [`SteadyTable::solution`] returns `None` (the caller solves
/// directly) outside the table, at rest, for a full film, or where any of the
/// four is not positive. Error against the direct solve (tested,
/// `steady_table_is_the_solver_off_its_nodes`, `H_n` from -6 to 120): load
/// within 2e-6 relative, exit within 1e-7 of the face half-width, its flux
/// factor within 1e-6, the viscous friction computed with the tabulated exit
/// within 1e-7 of that with the solved one; the peak pressure within 5e-4
/// (measured 2.2e-4: the solve's peak is its largest node refined by a
/// parabola, which is not smooth in `H_n` to better than that).
///
/// A fifth table holds the Newtonian Couette friction of the steady solution,
/// which is `eta |u|` times a function of `H_n` alone for the same reason
/// ([`SteadyTable::shear_force_per_width`]: the 65-node friction integral of
/// every thermal-loop pass becomes one interpolation): within 2e-6 of the
/// integral over the solved film (measured 1.1e-6, largest near `H_n = 5`; the
/// load table's bound), tested, where the integral over the tabulated exit
/// is within 1e-7. The table is Newtonian: where the Eyring switch could act it
/// declines and the caller integrates.
#[derive(Debug, Clone)]
pub struct SteadyTable {
    contact: AverageFlowContact,
    load: LogTable,
    p_max: LogTable,
    x_exit: LogTable,
    g_exit: LogTable,
    /// Newtonian friction per unit width and unit `eta |u|`; not finite at a node
    /// exactly where one of the four above is not, so that it is defined exactly
    /// where [`SteadyTable::solution`] is.
    shear: LogTable,
}

impl SteadyTable {
    /// Tabulate the steady solution of `contact` (symmetric: `x_lo = -x_hi`) on `H_n in [h_lo, h_hi]`.
    pub fn new(contact: AverageFlowContact, h_lo: f64, h_hi: f64) -> SteadyTable {
        let sigma = contact.roughness.sigma;
        let [load, p_max, x_exit, g_exit, shear] = LogTable::new_many(
            move |h| {
                let s = contact.solve(1.0, 1.0, h * sigma, 0.0);
                if s.full_film {
                    return [s.load_per_width, f64::NAN, f64::NAN, f64::NAN, f64::NAN];
                }
                let v = [s.load_per_width, s.p_max, s.x_exit, s.g_exit];
                // ln of a value that is not positive and finite is not finite (the table's `None`).
                let all = v.iter().all(|x| *x > 0.0 && x.is_finite());
                let shear = if all { contact.shear_force_per_width(&s, false, 0.0) } else { f64::NAN };
                [v[0], v[1], v[2], v[3], shear]
            },
            h_lo,
            h_hi,
            0.004,
        );
        SteadyTable { contact, load, p_max, x_exit, g_exit, shear }
    }

    /// Compute every node now (what a full build costs; for timing).
    pub fn fill(&self) {
        self.load.fill();
    }

    /// Viscous (Couette) friction per unit width \[N/m\] of the steady solution at
    /// `(eta, u, h_n)`, as [`AverageFlowContact::shear_force_per_width`] of
    /// [`SteadyTable::solution`] gives it, from the table: Newtonian, `eta |u|` times
    /// the tabulated function of `H_n`. `Some` only where [`SteadyTable::solution`] is
    /// `Some` and, with `eyring`, where no point of the face can exceed `tau0`
    /// ([`couette_stress_bound`]; the caller then integrates, with the switch, over
    /// the solution).
    #[inline]
    pub fn shear_force_per_width(&self, contact: &AverageFlowContact, eta: f64, u: f64, h_n: f64, eyring: bool, tau0: f64) -> Option<f64> {
        if *contact != self.contact || contact.x_lo != -contact.x_hi || u == 0.0 || !u.is_finite() || !(eta > 0.0) || !h_n.is_finite() {
            return None;
        }
        let sigma = contact.roughness.sigma;
        let hr = h_n / sigma;
        let eu = eta * u.abs();
        if eyring && !(eu / sigma * couette_stress_bound(hr) <= tau0) {
            return None;
        }
        Some(eu * self.shear.eval(hr)?)
    }

    /// The steady load per unit width and unit `eta |u|`, `W_1(H_n)` (as [`AverageFlowContact::load_table`]).
    #[inline]
    pub fn load1(&self, h_ratio: f64) -> Option<f64> {
        self.load.eval(h_ratio)
    }

    /// `ln W_1` and `d ln W_1 / dy` at `H = sinh(y)` ([`LogTable::ln_and_slope_asinh`]).
    #[inline]
    pub fn ln_load1_and_slope_asinh(&self, y: f64) -> Option<(f64, f64)> {
        self.load.ln_and_slope_asinh(y)
    }

    /// [`SteadyTable::load1`] at `H = sinh(y)` ([`LogTable::eval_asinh`]).
    #[inline]
    pub fn load1_asinh(&self, y: f64) -> Option<f64> {
        self.load.eval_asinh(y)
    }

    /// The steady solution of `contact` at `(eta, u, h_n)` from the tables, or
    /// `None` where the caller must call [`AverageFlowContact::solve`]: another
    /// contact, an asymmetric face, `u = 0` or not finite, `eta <= 0`, outside the table.
    pub fn solution(&self, contact: &AverageFlowContact, eta: f64, u: f64, h_n: f64) -> Option<AverageFlowSolution> {
        self.solution_and_load1(contact, eta, u, h_n).map(|(s, _)| s)
    }

    /// [`SteadyTable::solution`] with the tabulated `W_1(H_n)` it was made from
    /// (the bits [`SteadyTable::load1`] gives at `h_n / sigma`, without a second lookup).
    pub fn solution_and_load1(&self, contact: &AverageFlowContact, eta: f64, u: f64, h_n: f64) -> Option<(AverageFlowSolution, f64)> {
        if *contact != self.contact || contact.x_lo != -contact.x_hi || u == 0.0 || !u.is_finite() || !(eta > 0.0) || !h_n.is_finite() {
            return None;
        }
        let sigma = contact.roughness.sigma;
        let hr = h_n / sigma;
        let (i, t) = self.load.locate(hr)?;
        let (w1, p1, xe, ge) = (self.load.at(i, t)?, self.p_max.at(i, t)?, self.x_exit.at(i, t)?, self.g_exit.at(i, t)?);
        let eu = eta * u.abs();
        let sol = AverageFlowSolution {
            load_per_width: eu * w1,
            p_max: eu * p1,
            x_exit: if u < 0.0 { -xe } else { xe },
            g_exit: ge,
            full_film: false,
            forward: !(u < 0.0),
            h_nominal: h_n,
            mean_gap: sigma * mean_gap(hr),
            viscosity: eta,
            speed: u.abs(),
            squeeze_velocity: 0.0,
        };
        Some((sol, w1))
    }
}

impl AverageFlowContact {
    /// Table of the steady hydrodynamic load per unit width and per unit
    /// `eta |u|`, `W_1(H_n) = W'(eta = 1, u = 1, h_n = H_n sigma)`, on
    /// `H_n in [h_lo, h_hi]` (tested against [`Self::solve`] to 3e-6, the smoothness of the solve in `h_n` with 64 nodes).
    pub fn load_table(&self, h_lo: f64, h_hi: f64) -> LogTable {
        let (c, sigma) = (*self, self.roughness.sigma);
        LogTable::new(move |h| c.solve(1.0, 1.0, h * sigma, 0.0).load_per_width, h_lo, h_hi, 0.004)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reynolds::LineContact;
    use std::f64::consts::PI;

    const SMOOTH: Roughness = Roughness { sigma: 0.4e-6, moving_share: 0.5 };

    /// Independent value: Simpson in s of E[max(H - s, 0)], s ~ N(0,1), 200 000 intervals.
    fn simpson_mean_gap(h: f64) -> f64 {
        let (lo, hi) = ((h - 40.0).max(-12.0).min(h), h);
        let m = 200_000;
        let dx = (hi - lo) / m as f64;
        let g = |s: f64| (h - s) * normal_pdf(s);
        let mut sum = g(lo) + g(hi);
        for i in 1..m {
            sum += if i % 2 == 1 { 4.0 } else { 2.0 } * g(lo + dx * i as f64);
        }
        sum * dx / 3.0
    }

    #[test]
    fn mean_gap_is_the_gaussian_expectation_and_never_negative() {
        // h_T(0) = phi(0) = 1/sqrt(2 pi) (closed form); E[max(H - s, 0)] by Simpson elsewhere.
        assert!((mean_gap_exact(0.0) - 0.398_942_280_401_432_7).abs() < 1e-15);
        for h in [-6.0, -3.0, -1.0, -0.3, 0.4, 1.0, 2.5, 5.0] {
            let (got, want) = (mean_gap_exact(h), simpson_mean_gap(h));
            assert!(((got - want) / want).abs() < 1e-8, "H {h}: {got} vs {want}");
        }
        // Hot-path splines against the exact functions, off the nodes, and positivity everywhere.
        for i in 0..2300 {
            let h = -9.995 + 0.01 * i as f64 + 0.0031;
            let (ht, c) = mean_gap_and_contact_factor(h);
            assert!(((ht - mean_gap_exact(h)) / mean_gap_exact(h)).abs() < 1e-9, "{h}");
            assert!(((c - contact_factor(h)) / contact_factor(h)).abs() < 1e-9, "{h}");
        }
        for h in [-1e6, -300.0, -40.0, -12.0, 0.0, 14.0, 1e9] {
            let (ht, c) = mean_gap_and_contact_factor(h);
            assert!(ht >= 0.0 && ht.is_finite() && (0.0..=1.0).contains(&c), "{h}: {ht} {c}");
        }
        // Contact factor = d h_T / d h (central difference).
        for h in [-2.0, 0.0, 1.3] {
            let d = 1e-5;
            let fd = (mean_gap_exact(h + d) - mean_gap_exact(h - d)) / (2.0 * d);
            assert!((fd - contact_factor(h)).abs() < 1e-9);
        }
    }

    #[test]
    fn wu_zheng_fit_is_the_gaussian_contact_factor() {
        // Wu & Zheng (1989) fitted phi_c for 0 <= H < 3; it is Phi(H) to 0.36 % (largest near H = 2.5).
        for i in 0..300 {
            let h = 0.01 * i as f64;
            let (fit, exact) = (wu_zheng_contact_factor(h), contact_factor(h));
            assert!(((fit - exact) / exact).abs() < 3.6e-3, "H {h}: {fit} vs {exact}");
        }
    }

    #[test]
    fn patir_cheng_fits_reproduce_their_published_values() {
        // phi_x(4) = 1 - 0.9 e^-2.24 = 0.90419 (the brief's check value 0.904).
        assert!((pressure_flow_factor_pc(4.0) - 0.904_19).abs() < 1e-5);
        // Phi_s: the two branches meet at H = 5 to 0.1 % (0.3223 vs 0.3226, Patir & Cheng 1979 Table 2).
        let (lo, hi) = (shear_flow_factor_pc(5.0), 1.126 * (-1.25f64).exp());
        assert!(((lo - hi) / hi).abs() < 2e-3, "{lo} vs {hi}");
        // phi_f: both branches equal 35/32 * 16/15 = 7/6 at z = 1 (H = 3), and
        // phi_f -> 1 + 1/H^2 for large H (E[h/(h - d)] = 1 + sigma^2/h^2 + ...).
        assert!((shear_stress_factor_pc(3.0) - 7.0 / 6.0).abs() < 1e-12);
        assert!((shear_stress_factor_pc(3.0 + 1e-9) - 7.0 / 6.0).abs() < 1e-6);
        for h in [20.0, 40.0, 59.0] {
            let (f, a) = (shear_stress_factor_pc(h), 1.0 + 1.0 / (h * h));
            assert!((f - a).abs() < 3.0 / h.powi(4), "H {h}: {f} vs {a}");
        }
        // The Couette stress factor vanishes continuously at H = -3 (no fluid left).
        assert!(couette_stress_factor(-3.0 + 1e-9) < 1e-6 && couette_stress_factor(-3.0) == 0.0);
    }

    #[test]
    fn couette_stress_bound_bounds_the_factor_above_any_film() {
        // Dense scan: the factor peaks (1.8208761 at H = 0.38426) below 1.8209 and falls
        // monotonically from H = 0.5 through both branch switches (H = 3, 60) to H = 200;
        // so couette_stress_bound(H) >= couette_stress_factor(H') for all H' >= H.
        let mut peak = (0.0f64, 0.0);
        for i in 0..=350_000 {
            let h = -3.0 + 1e-5 * i as f64;
            let v = couette_stress_factor(h);
            if v > peak.0 {
                peak = (v, h);
            }
            assert!(v <= couette_stress_bound(h) && v <= 1.8209, "H {h}");
        }
        assert!(peak.0 > 1.82087 && (peak.1 - 0.38426).abs() < 1e-4, "{peak:?}");
        let mut prev = couette_stress_factor(0.5);
        for i in 1..=2_000_000 {
            let h = 0.5 + 1e-4 * i as f64;
            let v = couette_stress_factor(h);
            assert!(v <= prev, "not falling at H {h}");
            assert_eq!(couette_stress_bound(h), v);
            prev = v;
        }
        assert_eq!(couette_stress_bound(-10.0), 1.8209);
    }

    #[test]
    fn continuation_below_h0_is_c1_positive_and_vanishes_with_the_gap() {
        let r = Roughness { sigma: 1e-6, moving_share: 0.8 };
        let k = |h: f64| r.factors(h).conductance;
        let phis = |h: f64| r.factors(h).couette - r.factors(h).mean_gap;
        let d = 1e-6;
        for f in [&k as &dyn Fn(f64) -> f64, &phis] {
            let (below, above) = (f(H_0 - 1e-12), f(H_0));
            assert!(((below - above) / above).abs() < 1e-10, "value jump {below} vs {above}");
            let sl = (f(H_0 - d) - f(H_0 - 3.0 * d)) / (2.0 * d);
            let sr = (f(H_0 + 3.0 * d) - f(H_0 + d)) / (2.0 * d);
            assert!(((sl - sr) / sr).abs() < 1e-4, "slope jump {sl} vs {sr}");
        }
        let mut prev = f64::INFINITY;
        for i in 0..200 {
            let h = 0.5 - 0.05 * i as f64;
            let v = k(h);
            assert!(v >= 0.0 && v < prev, "not decreasing to zero at {h}");
            prev = v;
        }
        assert!(k(-9.0) < 1e-100);
    }

    fn wide(r: f64, half: f64, rough: Roughness) -> AverageFlowContact {
        AverageFlowContact { radius: r, x_lo: -half, x_hi: half, roughness: rough }
    }

    #[test]
    fn thick_film_is_martins_smooth_solution() {
        // H = 20: phi_x = 1 - 1e-5, h_T = h, phi_s = 0: the smooth line contact
        // (Martin 1916, tribology::reynolds LineContact) on a face 400 contact
        // lengths wide (inlet truncation ~ a^2/(1.2 L^2) = 5e-6).
        let (r, eta, u) = (0.01, 0.01, 10.0);
        let h = 20.0 * SMOOTH.sigma;
        let a = (2.0 * r * h).sqrt();
        let c = wide(r, 400.0 * a, SMOOTH);
        let s = c.solve(eta, u, h, 0.0);
        let m = LineContact { radius: r }.solve(eta, u, h, 0.0);
        assert!(((s.load_per_width - m.load_per_width) / m.load_per_width).abs() < 1e-3, "{} vs {}", s.load_per_width, m.load_per_width);
        assert!(((s.p_max - m.p_max) / m.p_max).abs() < 1e-3, "{} vs {}", s.p_max, m.p_max);
        assert!((s.x_exit - m.x_rupture).abs() < 1e-3 * a, "{} vs {}", s.x_exit, m.x_rupture);
        // Mirrored for u < 0.
        let sm = c.solve(eta, -u, h, 0.0);
        assert!((sm.load_per_width - s.load_per_width).abs() < 1e-12 * s.load_per_width && (sm.x_exit + s.x_exit).abs() < 1e-12);
    }

    #[test]
    fn pure_approach_is_the_closed_form_squeeze_film() {
        // u = 0, hdot < 0, thick film: W' = 3 sqrt2 pi eta R^1.5 (-hdot) / h^1.5 (Hamrock ch. 14),
        // face 400 contact lengths wide (truncation ~ (a/L)^3).
        let (r, eta, v) = (0.01, 0.01, -1e-3);
        let h = 20.0 * SMOOTH.sigma;
        let c = wide(r, 400.0 * (2.0 * r * h).sqrt(), SMOOTH);
        let s = c.solve(eta, 0.0, h, v);
        let want = 3.0 * 2f64.sqrt() * PI * eta * r.powf(1.5) * (-v) / h.powf(1.5);
        assert!(((s.load_per_width - want) / want).abs() < 2e-3, "{} vs {want}", s.load_per_width);
        assert!(s.full_film);
        assert_eq!(c.solve(eta, 0.0, h, 0.0).load_per_width, 0.0);
        assert_eq!(c.solve(eta, 0.0, h, 1e-3).load_per_width, 0.0);
    }

    #[test]
    fn at_h4_the_deviation_from_smooth_is_what_phi_x_predicts() {
        // phi_x(4) = 0.904, so "1 % of smooth above H = 4" is not what these fits give.
        // First-order prediction (fixed exit; the free-boundary shift is second order since
        // p = p' = 0 there): with p0' = 6 eta u (h - h_e)/h^3 the smooth gradient,
        // p1' = (1 - phi_x) p0' + c/h^3, c = -int (1 - phi_x) p0' / int h^-3, W1 = int (x_e - x) p1'.
        let (r, eta, u) = (0.01, 0.01, 10.0);
        let h = 4.0 * SMOOTH.sigma;
        let a = (2.0 * r * h).sqrt();
        let half = 400.0 * a;
        let c = wide(r, half, SMOOTH);
        let s = c.solve(eta, u, h, 0.0);
        let m = LineContact { radius: r }.solve(eta, u, h, 0.0);
        let xe = m.x_rupture;
        let hx = |x: f64| h + x * x / (2.0 * r);
        let dp0 = |x: f64| 6.0 * eta * u * (hx(x) - hx(xe)) / hx(x).powi(3);
        let om = |x: f64| 1.0 - pressure_flow_factor_pc(hx(x) / SMOOTH.sigma);
        let simpson = |f: &dyn Fn(f64) -> f64| {
            // in x = a tan(g): smooth integrands
            let (g0, g1) = ((-half / a).atan(), (xe / a).atan());
            let n = 20_000;
            let d = (g1 - g0) / n as f64;
            let mut sum = 0.0;
            for i in 0..=n {
                let g = g0 + d * i as f64;
                let w = if i == 0 || i == n { 1.0 } else if i % 2 == 1 { 4.0 } else { 2.0 };
                sum += w * f(a * g.tan()) * a / g.cos().powi(2);
            }
            sum * d / 3.0
        };
        let cc = -simpson(&|x| om(x) * dp0(x)) / simpson(&|x| hx(x).powi(-3));
        let w1 = simpson(&|x| (xe - x) * (om(x) * dp0(x) + cc / hx(x).powi(3)));
        let predicted = w1 / m.load_per_width;
        let got = s.load_per_width / m.load_per_width - 1.0;
        assert!(predicted > 0.01 && predicted < 0.1, "prediction {predicted}");
        // Second order: (1 - phi_x)^2 ~ 1e-2 relative to the first-order term.
        eprintln!("H = 4: average flow / smooth - 1 = {got:.5}, first-order phi_x prediction {predicted:.5}");
        assert!((got - predicted).abs() < 0.15 * predicted, "deviation {got} vs first-order {predicted}");
    }

    /// Independent solver: finite differences on a uniform x grid, tridiagonal
    /// solve with an active set for p >= 0 (Christopherson-type), same flow factors.
    fn fd_lcp(c: &AverageFlowContact, eta: f64, u: f64, h_n: f64, n: usize) -> (f64, f64) {
        let sig = c.roughness.sigma;
        let dx = (c.x_hi - c.x_lo) / n as f64;
        let x: Vec<f64> = (0..=n).map(|i| c.x_lo + dx * i as f64).collect();
        let f: Vec<FlowFactors> = x.iter().map(|x| c.roughness.factors((h_n + x * x / (2.0 * c.radius)) / sig)).collect();
        let kh: Vec<f64> = (0..n).map(|i| 0.5 * (f[i].conductance + f[i + 1].conductance) * sig.powi(3) / (12.0 * eta)).collect();
        let mut active = vec![false; n + 1];
        let mut p = vec![0.0; n + 1];
        for _ in 0..5000 {
            // Tridiagonal: kh[i-1](p[i-1]-p[i]) + kh[i](p[i+1]-p[i]) = u/2 sigma (g[i+1]-g[i-1]) dx / (2 dx) * dx... (flux form)
            let mut aa = vec![0.0; n + 1];
            let mut bb = vec![1.0; n + 1];
            let mut cc = vec![0.0; n + 1];
            let mut dd = vec![0.0; n + 1];
            for i in 1..n {
                if active[i] {
                    continue;
                }
                aa[i] = kh[i - 1];
                cc[i] = kh[i];
                bb[i] = -(kh[i - 1] + kh[i]);
                dd[i] = 0.5 * u * sig * 0.5 * (f[i + 1].couette - f[i - 1].couette) * dx;
            }
            // Thomas algorithm.
            for i in 1..=n {
                let m = aa[i] / bb[i - 1];
                bb[i] -= m * cc[i - 1];
                dd[i] -= m * dd[i - 1];
            }
            p[n] = dd[n] / bb[n];
            for i in (0..n).rev() {
                p[i] = (dd[i] - cc[i] * p[i + 1]) / bb[i];
            }
            let mut changed = false;
            for i in 1..n {
                if !active[i] && p[i] < 0.0 {
                    active[i] = true;
                    changed = true;
                }
            }
            for v in p.iter_mut() {
                *v = v.max(0.0);
            }
            // Release active nodes whose complementarity multiplier d - A p is negative.
            for i in 1..n {
                if active[i] {
                    let ap = kh[i - 1] * p[i - 1] - (kh[i - 1] + kh[i]) * p[i] + kh[i] * p[i + 1];
                    let di = 0.5 * u * sig * 0.5 * (f[i + 1].couette - f[i - 1].couette) * dx;
                    if di - ap < 0.0 {
                        active[i] = false;
                        changed = true;
                    }
                }
            }
            if !changed {
                break;
            }
        }
        let w: f64 = p.iter().sum::<f64>() * dx;
        (w, p.iter().cloned().fold(0.0, f64::max))
    }

    #[test]
    fn mixed_film_matches_an_independent_finite_difference_lcp_solver() {
        // Ring-like face (R = 10 mm, 3 mm wide, sigma 0.4 um), mixed regime H_n = -0.5 .. 3,
        // unequal roughness (shear flow on): against the FD/active-set solver with 20 000 cells
        // (second order: its error ~ 1e-4 here).
        for &(hr, share) in &[(3.0, 0.5), (1.0, 0.8), (0.2, 0.5), (-0.5, 0.3)] {
            let c = AverageFlowContact { radius: 0.01, x_lo: -1.5e-3, x_hi: 1.5e-3, roughness: Roughness { sigma: 0.4e-6, moving_share: share } };
            let s = c.solve(0.01, 5.0, hr * 0.4e-6, 0.0);
            let (w, pm) = fd_lcp(&c, 0.01, 5.0, hr * 0.4e-6, 20_000);
            assert!(((s.load_per_width - w) / w).abs() < 2e-3, "H {hr}: {} vs FD {w}", s.load_per_width);
            assert!(((s.p_max - pm) / pm).abs() < 5e-3, "H {hr}: p_max {} vs FD {pm}", s.p_max);
        }
    }

    #[test]
    fn load_falls_monotonically_with_the_separation_and_is_finite_or_infinite_never_nan() {
        let c = AverageFlowContact { radius: 0.01, x_lo: -1.5e-3, x_hi: 1.5e-3, roughness: Roughness { sigma: 0.4e-6, moving_share: 0.5 } };
        let mut prev = f64::INFINITY;
        for i in 0..400 {
            let h = 50e-6 - 0.13e-6 * i as f64; // 50 um down to -2 um
            let s = c.solve(0.01, 3.0, h, 0.0);
            assert!(!s.load_per_width.is_nan() && s.load_per_width >= 0.0 && s.mean_gap > 0.0);
            assert!(s.load_per_width >= prev * (1.0 - 1e-9) || prev == f64::INFINITY, "h {h}");
            prev = s.load_per_width;
        }
        for h in [-1e-3, -1e-5, 0.0, 1e-3, 1.0] {
            for u in [0.0, 1e-300, 1e-6, 30.0, -30.0, 1e6] {
                for v in [0.0, -1e-3, 1e-3] {
                    let s = c.solve(0.01, u, h, v);
                    assert!(!s.load_per_width.is_nan() && s.p_max.is_finite() && s.mean_gap >= 0.0, "h {h} u {u} v {v}: {s:?}");
                    let f = c.shear_force_per_width(&s, true, 2e6);
                    assert!(f.is_finite() && f >= 0.0);
                }
            }
        }
    }

    #[test]
    fn newtonian_shear_of_a_thick_film_is_the_smooth_couette_integral() {
        // H >= 20 everywhere: phi_f = 1 + 1/H^2 -> int eta u/h dx with cavitated fraction
        // h_e/h behind the exit, as tribology::friction for the smooth film (1e-3: 1/H^2 and Simpson).
        let (r, eta, u, h) = (0.01, 0.01, 10.0, 20.0 * SMOOTH.sigma);
        let c = AverageFlowContact { radius: r, x_lo: -1.5e-3, x_hi: 1.5e-3, roughness: SMOOTH };
        let s = c.solve(eta, u, h, 0.0);
        let got = c.shear_force_per_width(&s, false, 2e6);
        let n = 200_000;
        let dx = 3e-3 / n as f64;
        let he = h + s.x_exit * s.x_exit / (2.0 * r);
        let g = |x: f64| {
            let hx = h + x * x / (2.0 * r);
            eta * u / hx * if x > s.x_exit { (he / hx).min(1.0) } else { 1.0 }
        };
        let mut sum = g(-1.5e-3) + g(1.5e-3);
        for i in 1..n {
            sum += if i % 2 == 1 { 4.0 } else { 2.0 } * g(-1.5e-3 + dx * i as f64);
        }
        let want = sum * dx / 3.0;
        assert!(((got - want) / want).abs() < 3e-3, "{got} vs {want}");
    }

    #[test]
    fn steady_table_is_the_solver_off_its_nodes() {
        // Every quantity of the tabulated steady solution against a direct solve at
        // points between the nodes, both directions of sliding, from interference
        // (-6) to thick films (120), for equal and unequal roughness; and the
        // friction computed from each (Newtonian and Eyring) agrees too.
        let mut worst = [0.0f64; 6];
        let mut declined = 0;
        for share in [0.5, 0.7] {
            let c = AverageFlowContact { radius: 0.01, x_lo: -1.5e-3, x_hi: 1.5e-3, roughness: Roughness { sigma: 0.4e-6, moving_share: share } };
            let t = SteadyTable::new(c, -8.0, 126.0);
            for i in 0..2000 {
                let h = -5.99 + 125.9 * (i as f64 / 2000.0).powi(2) + 1.3e-4;
                for (eta, u) in [(0.007, -3.3), (0.012, 14.0)] {
                    let want = c.solve(eta, u, h * 0.4e-6, 0.0);
                    let Some(got) = t.solution(&c, eta, u, h * 0.4e-6) else {
                        assert!(want.full_film || !(want.p_max > 0.0), "H {h}: no table value for {want:?}");
                        continue;
                    };
                    let rel = |a: f64, b: f64| ((a - b) / b).abs();
                    worst[0] = worst[0].max(rel(got.load_per_width, want.load_per_width));
                    worst[1] = worst[1].max(rel(got.p_max, want.p_max));
                    worst[2] = worst[2].max((got.x_exit - want.x_exit).abs() / c.x_hi);
                    worst[3] = worst[3].max(rel(got.g_exit, want.g_exit));
                    assert_eq!((got.forward, got.full_film, got.mean_gap, got.h_nominal), (want.forward, want.full_film, want.mean_gap, want.h_nominal));
                    for (eyring, tau0) in [(false, 2e6), (true, 2e6), (true, 2e5), (true, 2e4)] {
                        let direct = c.shear_force_per_width(&want, eyring, tau0);
                        worst[4] = worst[4].max(rel(c.shear_force_per_width(&got, eyring, tau0), direct));
                        // The friction table: Newtonian, so it must decline wherever the
                        // switch acts (the direct Eyring integral differs from the Newtonian).
                        match t.shear_force_per_width(&c, eta, u, h * 0.4e-6, eyring, tau0) {
                            Some(v) => {
                                worst[5] = worst[5].max(rel(v, direct));
                                assert_eq!(direct, c.shear_force_per_width(&want, false, tau0), "H {h}: table used where the Eyring switch acts");
                            }
                            None => {
                                assert!(eyring, "H {h}: no Newtonian friction from the table where the solution is tabulated");
                                declined += 1;
                            }
                        }
                    }
                }
            }
            assert!(t.solution(&c, 0.01, 1.0, -8.1 * 0.4e-6).is_none() && t.solution(&c, 0.01, 0.0, 0.0).is_none());
            let other = AverageFlowContact { x_lo: -1e-3, ..c };
            assert!(t.solution(&other, 0.01, 1.0, 0.0).is_none());
        }
        eprintln!("steady table worst: load {:.2e} p_max {:.2e} exit {:.2e} g_exit {:.2e} shear {:.2e} shear table {:.2e} ({declined} declined)", worst[0], worst[1], worst[2], worst[3], worst[4], worst[5]);
        // The bounds stated on SteadyTable (measured values printed above).
        assert!(worst[0] < 2e-6 && worst[1] < 5e-4 && worst[2] < 1e-7 && worst[3] < 1e-6 && worst[4] < 1e-7 && worst[5] < 2e-6, "{worst:?}");
        // tau0 = 2e4 Pa is below the Couette stress of both cases near contact: the table declined there.
        assert!(declined > 100, "{declined}");
    }

    #[test]
    fn lazy_table_is_the_full_build_bit_for_bit() {
        // The same table filled at once and filled chunk by chunk as points are asked
        // for, in a scattered order (both directions, across chunk boundaries), give
        // the same bits everywhere; a node is the function itself (t = 0).
        let f = |h: f64| 1.0 / (1.0 + h * h) + (-h).exp() * 1e-3;
        let (full, lazy) = (LogTable::new(f, -8.0, 120.0, 0.004), LogTable::new(f, -8.0, 120.0, 0.004));
        full.fill();
        let pts: Vec<f64> = (0..4000).map(|i| -7.99 + 127.9 * (((i * 7919) % 4000) as f64 / 4000.0).powi(2)).collect();
        for &h in &pts {
            assert_eq!(full.eval(h).map(f64::to_bits), lazy.eval(h).map(f64::to_bits), "H {h}");
        }
        let (y0, dy) = (full.nodes.y0, full.nodes.dy);
        for j in [1usize, 31, 32, 33, 500, 1000] {
            let y = y0 + dy * (j as f64 - 1.0);
            let want = f(y.sinh());
            assert!((full.eval_asinh(y).unwrap() - want).abs() <= 1e-14 * want, "node {j}");
        }
        assert!(full.eval(-8.1).is_none() && lazy.eval(121.0).is_none() && lazy.eval(f64::NAN).is_none());
    }

    #[test]
    fn spline_cells_across_chunk_borders_are_the_hand_spline_of_the_function() {
        // Independent value: the Catmull-Rom spline of ln f written out here from f
        // at the nodes (y_j = y0 + dy (j - 1), H = sinh y_j), for both functions of a
        // two-function table, in every cell of the first chunks (the cells whose four
        // nodes straddle a chunk border included) at two fractions: the same bits.
        // And eval_with of two tables of one build is eval of each, bit for bit; of
        // tables on different nodes, too (then located twice).
        let f = |h: f64| [1.0 / (1.0 + h * h) + 1e-3, (0.2 * h).exp()];
        let [a, b] = LogTable::new_many(f, -8.0, 120.0, 0.004);
        let (y0, dy) = (a.nodes.y0, a.nodes.dy);
        let ln_at = |j: usize, k: usize| f((y0 + dy * (j as f64 - 1.0)).sinh())[k].ln();
        for i in 0..3 * LogTable::CHUNK {
            for t in [0.25, 0.8125] {
                for (k, table) in [(0, &a), (1, &b)] {
                    let (ym, v0, v1, v2) = (ln_at(i, k), ln_at(i + 1, k), ln_at(i + 2, k), ln_at(i + 3, k));
                    let (m0, m1) = (0.5 * (v1 - ym), 0.5 * (v2 - v0));
                    let (t2, t3) = (t * t, t * t * t);
                    let want = ((2.0 * t3 - 3.0 * t2 + 1.0) * v0 + (t3 - 2.0 * t2 + t) * m0 + (-2.0 * t3 + 3.0 * t2) * v1 + (t3 - t2) * m1).exp();
                    let got = table.eval_asinh(y0 + dy * (i as f64 + t)).unwrap();
                    // The cell's fraction is recomputed from y (one rounding): the spline's
                    // slope times a few ulps of t bounds the difference.
                    assert!((got - want).abs() <= 1e-12 * want, "cell {i} t {t} function {k}: {got} vs {want}");
                    let (i2, t2_) = table.locate_asinh(y0 + dy * (i as f64 + t)).unwrap();
                    assert_eq!(i2, i);
                    assert_eq!(table.at(i, t2_).unwrap().to_bits(), got.to_bits());
                    let want_exact = {
                        let (t2, t3) = (t2_ * t2_, t2_ * t2_ * t2_);
                        ((2.0 * t3 - 3.0 * t2 + 1.0) * v0 + (t3 - 2.0 * t2 + t2_) * m0 + (-2.0 * t3 + 3.0 * t2) * v1 + (t3 - t2) * m1).exp()
                    };
                    assert_eq!(got.to_bits(), want_exact.to_bits(), "cell {i} t {t} function {k}");
                }
            }
        }
        let other = LogTable::new(|h: f64| (0.2 * h).exp(), -9.0, 100.0, 0.005);
        for h in [-7.5, -1.0, 0.0, 0.37, 11.0, 119.0, 121.0, -8.5, f64::NAN] {
            let bits = |v: Option<f64>| v.map(f64::to_bits);
            let (wa, wb) = a.eval_with(&b, h);
            assert_eq!((bits(wa), bits(wb)), (bits(a.eval(h)), bits(b.eval(h))), "H {h}");
            let (wa, wo) = a.eval_with(&other, h);
            assert_eq!((bits(wa), bits(wo)), (bits(a.eval(h)), bits(other.eval(h))), "H {h}");
        }
    }

    #[test]
    fn spline_slope_is_the_derivative_of_the_spline_and_of_the_function() {
        // ln f of f(H) = exp(0.2 H) + 1 at H = sinh y has the closed-form slope
        // d ln f / dy = 0.2 exp(0.2 H) cosh(y) / f. The spline's ln value is the ln of
        // eval_asinh (its exp the same bits), its slope the central difference of that
        // ln value inside a cell (step 1e-7 in y: rounding of ln f ~ 8 over 1e-7, ~1e-8)
        // and the closed form to the spline's own accuracy (cubic Hermite with
        // central-difference slopes, step 0.004: O(dy^2) in the slope).
        let f = |h: f64| (0.2 * h).exp() + 1.0;
        let t = LogTable::new(f, -8.0, 40.0, 0.004);
        let (y0, dy) = (t.nodes.y0, t.nodes.dy);
        let (mut worst_fd, mut worst_exact) = (0.0f64, 0.0f64);
        for i in 1..1000 {
            let y = y0 + dy * (1.0 + 0.9 * (i as f64 / 1000.0) * (t.nodes.s_max - 2.0)) + 0.37 * dy;
            let (v, slope) = t.ln_and_slope_asinh(y).unwrap();
            assert_eq!(v.exp().to_bits(), t.eval_asinh(y).unwrap().to_bits(), "y {y}");
            let (s, _) = t.locate_asinh(y).unwrap();
            let d = 1e-7;
            let (a, b) = (y - d, y + d);
            if t.locate_asinh(a).unwrap().0 != s || t.locate_asinh(b).unwrap().0 != s {
                continue; // the difference would straddle a node, where the spline is only C1
            }
            let fd = (t.ln_and_slope_asinh(b).unwrap().0 - t.ln_and_slope_asinh(a).unwrap().0) / (2.0 * d);
            worst_fd = worst_fd.max((slope - fd).abs() / fd.abs().max(1e-3));
            let h = y.sinh();
            let exact = 0.2 * (0.2 * h).exp() * y.cosh() / f(h);
            worst_exact = worst_exact.max((slope - exact).abs() / exact.abs().max(1e-3));
        }
        eprintln!("spline slope: {worst_fd:.2e} from the central difference, {worst_exact:.2e} from the closed form");
        assert!(worst_fd < 4e-8, "{worst_fd:e}"); // measured 1.4e-8
        assert!(worst_exact < 1.3e-5, "{worst_exact:e}"); // measured 4.3e-6
        assert!(t.ln_and_slope_asinh(y0 - 0.1).is_none() && t.ln_and_slope_asinh(f64::NAN).is_none());
    }

    #[test]
    fn tan_recurrence_is_the_direct_tan() {
        // The quadrature nodes of both loops against the direct tan, over the
        // grids of the E6 ring face from interference to thick films.
        let c = AverageFlowContact { radius: 0.01, x_lo: -1.5e-3, x_hi: 1.5e-3, roughness: SMOOTH };
        for h in [-6.0, -1.0, 0.0, 0.3, 2.0, 20.0, 120.0] {
            let (_, ell, s) = c.scales(h * 0.4e-6);
            let (g_in, g_out) = ((c.x_lo / ell / s).atan(), (c.x_hi / ell / s).atan());
            let dg = (g_out - g_in) / N as f64;
            let mut nodes = TanNodes::new(g_in, dg);
            for j in 0..=N {
                let (got, want) = (nodes.next_tan(), (g_in + dg * j as f64).tan());
                assert!((got - want).abs() <= 1e-13 * want.abs().max(1.0), "H {h} node {j}: {got} vs {want}");
            }
        }
    }

    #[test]
    fn load_table_matches_the_solver_off_its_nodes() {
        // The table's steady load is the solver's, eta |u| W_1(H_n), to 3e-6 between nodes,
        // across contact (-6) to thick films (150); None outside.
        let c = AverageFlowContact { radius: 0.01, x_lo: -1.5e-3, x_hi: 1.5e-3, roughness: Roughness { sigma: 0.4e-6, moving_share: 0.7 } };
        let t = c.load_table(-6.0, 150.0);
        for i in 0..500 {
            let h = -5.99 + 155.9 * (i as f64 / 500.0).powi(2) + 1.3e-4;
            let (eta, u) = (0.007, -3.3);
            let want = c.solve(eta, u, h * 0.4e-6, 0.0).load_per_width;
            let got = eta * u.abs() * t.eval(h).unwrap();
            assert!(((got - want) / want).abs() < 3e-6, "H {h}: {got} vs {want}");
        }
        assert!(t.eval(-6.1).is_none() && t.eval(151.0).is_none() && t.eval(f64::NAN).is_none());
    }
}
