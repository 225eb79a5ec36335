//! Second-order kinematic jets: a quantity `p(q)` together with its gradient
//! `dp/dq`, its rate `dp/dt = (dp/dq) v` and its convective acceleration
//! `(d/dt (dp/dq)) v` (the acceleration of `p` when `q'' = 0`).
//!
//! Writing the kinematic map `q -> body poses` once with [`Jet`] arithmetic
//! gives, by the chain rule, everything the projected (TMT / Kane) equations
//! of motion need: body velocity Jacobians `J` and bias accelerations `J' v`.
//! This keeps the equations of motion exactly consistent with the kinetic
//! energy of the map (no hand-derived Coriolis terms to get wrong), and a
//! flexible (modal) body only extends `q` and the map.
//!
//! Architecture invariant: plain arithmetic on `f64`; no allocation.

use std::ops::{Add, Mul, Neg, Sub};

/// Number of generalised coordinates of the crank train (see
/// [`crate::physics::model`] for their meaning): seven rigid-body coordinates,
/// the flywheel twist, two crankshaft bending modes and one connecting-rod bending
/// mode (locked unless `flexible`), and the two coordinates of the floating big end
/// (locked unless `ideal_big_end = false`).
pub const N: usize = 13;

/// The crank train's jet (gradients over its [`N`] coordinates).
pub type Jet = JetK<N>;
/// The crank train's rate (gradients over its [`N`] coordinates).
pub type Rate = RateK<N>;

/// A position-level quantity `p(q)` along the motion `q(t)` with `q' = v`, `q'' = 0`.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct JetK<const K: usize> {
    /// Value `p(q)`.
    pub v: f64,
    /// Rate `dp/dt = g . v`.
    pub d: f64,
    /// Convective acceleration `d2p/dt2` with `q'' = 0`, i.e. `v^T (d2p/dq2) v`.
    pub dd: f64,
    /// Gradient `dp/dq` (one row of a Jacobian).
    pub g: [f64; K],
}

impl<const K: usize> JetK<K> {
    /// A constant.
    pub const fn c(v: f64) -> JetK<K> {
        JetK { v, d: 0.0, dd: 0.0, g: [0.0; K] }
    }
    /// Generalised coordinate number `k` with value `q` and rate `qd`.
    pub fn coord(k: usize, q: f64, qd: f64) -> JetK<K> {
        let mut g = [0.0; K];
        g[k] = 1.0;
        JetK { v: q, d: qd, dd: 0.0, g }
    }
    /// `f(self)` given `f`, `f'` and `f''` at `self.v` (chain rule).
    #[inline]
    pub fn chain(self, f: f64, f1: f64, f2: f64) -> JetK<K> {
        let mut g = self.g;
        for x in &mut g {
            *x *= f1;
        }
        JetK { v: f, d: f1 * self.d, dd: f1 * self.dd + f2 * self.d * self.d, g }
    }
    pub fn sin(self) -> JetK<K> {
        let (s, c) = self.v.sin_cos();
        self.chain(s, c, -s)
    }
    pub fn cos(self) -> JetK<K> {
        let (s, c) = self.v.sin_cos();
        self.chain(c, -s, -c)
    }
    /// Square root; the caller guarantees `self.v > 0`.
    pub fn sqrt(self) -> JetK<K> {
        let r = self.v.sqrt();
        self.chain(r, 0.5 / r, -0.25 / (r * self.v))
    }
    /// `self * k` for a constant `k`.
    pub fn scale(self, k: f64) -> JetK<K> {
        let mut g = self.g;
        for x in &mut g {
            *x *= k;
        }
        JetK { v: self.v * k, d: self.d * k, dd: self.dd * k, g }
    }
    /// `atan2(self, x)` (angle of the vector `(x, self)`).
    pub fn atan2(self, x: JetK<K>) -> JetK<K> {
        let (a, b) = (self, x);
        let s = a.v * a.v + b.v * b.v;
        let n = b.v * a.d - a.v * b.d;
        let sd = 2.0 * (a.v * a.d + b.v * b.d);
        let mut g = [0.0; K];
        for k in 0..K {
            g[k] = (b.v * a.g[k] - a.v * b.g[k]) / s;
        }
        JetK { v: a.v.atan2(b.v), d: n / s, dd: (b.v * a.dd - a.v * b.dd) / s - n * sd / (s * s), g }
    }
}

impl<const K: usize> Add for JetK<K> {
    type Output = JetK<K>;
    #[inline]
    fn add(self, o: JetK<K>) -> JetK<K> {
        let mut g = self.g;
        for k in 0..K {
            g[k] += o.g[k];
        }
        JetK { v: self.v + o.v, d: self.d + o.d, dd: self.dd + o.dd, g }
    }
}
impl<const K: usize> Sub for JetK<K> {
    type Output = JetK<K>;
    #[inline]
    fn sub(self, o: JetK<K>) -> JetK<K> {
        let mut g = self.g;
        for k in 0..K {
            g[k] -= o.g[k];
        }
        JetK { v: self.v - o.v, d: self.d - o.d, dd: self.dd - o.dd, g }
    }
}
impl<const K: usize> Neg for JetK<K> {
    type Output = JetK<K>;
    fn neg(self) -> JetK<K> {
        self.scale(-1.0)
    }
}
impl<const K: usize> Mul for JetK<K> {
    type Output = JetK<K>;
    #[inline]
    fn mul(self, o: JetK<K>) -> JetK<K> {
        let mut g = [0.0; K];
        for k in 0..K {
            g[k] = self.g[k] * o.v + self.v * o.g[k];
        }
        JetK {
            v: self.v * o.v,
            d: self.d * o.v + self.v * o.d,
            dd: self.dd * o.v + 2.0 * self.d * o.d + self.v * o.dd,
            g,
        }
    }
}

/// A velocity-level quantity linear in `v`, `w = g(q) . v` (e.g. a body angular
/// velocity component), with its convective derivative `dw/dt` at `q'' = 0`.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct RateK<const K: usize> {
    /// Value `w`.
    pub w: f64,
    /// `dw/dv` (row of the angular-velocity Jacobian).
    pub g: [f64; K],
    /// `dw/dt` with `q'' = 0`.
    pub bias: f64,
}

impl<const K: usize> RateK<K> {
    /// The rate of coordinate `k`, `v_k`.
    pub fn coord(k: usize, qd: f64) -> RateK<K> {
        let mut g = [0.0; K];
        g[k] = 1.0;
        RateK { w: qd, g, bias: 0.0 }
    }
    /// `self * p(q)`.
    pub fn times(self, p: JetK<K>) -> RateK<K> {
        let mut g = self.g;
        for x in &mut g {
            *x *= p.v;
        }
        RateK { w: self.w * p.v, g, bias: self.bias * p.v + self.w * p.d }
    }
    /// The rate of a position jet, `dp/dt`.
    pub fn of(p: JetK<K>) -> RateK<K> {
        RateK { w: p.d, g: p.g, bias: p.dd }
    }
}

impl<const K: usize> Add for RateK<K> {
    type Output = RateK<K>;
    fn add(self, o: RateK<K>) -> RateK<K> {
        let mut g = self.g;
        for k in 0..K {
            g[k] += o.g[k];
        }
        RateK { w: self.w + o.w, g, bias: self.bias + o.bias }
    }
}
impl<const K: usize> Sub for RateK<K> {
    type Output = RateK<K>;
    fn sub(self, o: RateK<K>) -> RateK<K> {
        let mut g = self.g;
        for k in 0..K {
            g[k] -= o.g[k];
        }
        RateK { w: self.w - o.w, g, bias: self.bias - o.bias }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Evaluate a function along q(t) = q0 + v t and compare the jet's rate and
    /// convective acceleration with central finite differences in t (an
    /// independent numerical derivative).
    fn check(f: impl Fn([Jet; 2]) -> Jet) {
        let q0 = [0.7, -0.3];
        let v = [1.3, 0.4];
        let eval = |t: f64| {
            let a = Jet::coord(0, q0[0] + v[0] * t, v[0]);
            let b = Jet::coord(1, q0[1] + v[1] * t, v[1]);
            f([a, b])
        };
        let j = eval(0.0);
        let h = 1e-4;
        let (p, m) = (eval(h).v, eval(-h).v);
        let d_fd = (p - m) / (2.0 * h);
        let dd_fd = (p - 2.0 * j.v + m) / (h * h);
        assert!((j.d - d_fd).abs() < 1e-7, "rate {} vs {}", j.d, d_fd);
        assert!((j.dd - dd_fd).abs() < 1e-5, "accel {} vs {}", j.dd, dd_fd);
        // gradient . v equals the rate
        assert!((j.g[0] * v[0] + j.g[1] * v[1] - j.d).abs() < 1e-12);
    }

    #[test]
    fn jet_rules_match_finite_differences() {
        // expected: second-order central differences of the same function
        check(|[a, b]| a.sin() * b.cos());
        check(|[a, b]| (Jet::c(2.0) - (a * b).sin() * (a * b).sin()).sqrt());
        check(|[a, b]| b.sin().atan2(a.cos() + Jet::c(0.5)));
        check(|[a, b]| (a - b).scale(3.0) * a + (-b));
    }

    #[test]
    fn rate_times_jet_bias() {
        // w = qd0 * cos(q1): dw/dt at q''=0 is -qd0 sin(q1) qd1 (product rule by hand)
        let r = Rate::coord(0, 1.5).times(Jet::coord(1, 0.3, 2.0).cos());
        assert!((r.w - 1.5 * 0.3f64.cos()).abs() < 1e-15);
        assert!((r.bias - (-1.5 * 0.3f64.sin() * 2.0)).abs() < 1e-15);
    }
}
