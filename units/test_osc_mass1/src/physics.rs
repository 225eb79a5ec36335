//! Mass 1 of the linear two-mass oscillator (the standard co-simulation
//! benchmark, e.g. Schweizer, Li, Lu 2016 and Arnold 2010):
//!
//! `m1 x1'' = -k1 x1 - d1 x1' + f_c(t)`
//!
//! with the coupling force `f_c(t)` an input polynomial over each step
//! (Taylor coefficients from the master). Integrated with classical RK4 on
//! `substeps` equal substeps per macro step (global error O((h/n)^4)).
//!
//! With interface-Jacobian coupling (the master's `coupling`
//! module) the force over the step is linearised in the mass's own motion,
//! `f_c(t) = f_c(t0 + tau) + jx (x - x(t0)) + jv (v - v(t0))` with
//! `jx = df_c/dx1`, `jv = df_c/dv1`; the step is then solved exactly
//! ([`exact_linear`]): the linear ODE with polynomial forcing is autonomous in
//! the augmented state `(x, v, 1, tau, tau^2, tau^3)`, whose propagator over
//! `h` is the matrix exponential `exp(A h)` (Moler and Van Loan, "Nineteen
//! dubious ways to compute the exponential of a matrix, twenty-five years
//! later", SIAM Review 45(1), 2003: scaling and squaring with a Taylor
//! polynomial). Exact in time, so any stiffness `-jx` and damping `-jv` of
//! the link is stable at any step.
//!
//! Never panics; plain numbers in SI units.

/// State `(x [m], v [m/s])`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct State {
    pub x: f64,
    pub v: f64,
}

/// Acceleration of a mass `m` on a spring `k` and damper `d` to ground under external force `f`.
pub fn acceleration(m: f64, k: f64, d: f64, s: State, f: f64) -> f64 {
    (-k * s.x - d * s.v + f) / m
}

/// Advance `s` by `h` with `n` RK4 substeps under the force `force(tau)`, `tau` in `[0, h]`.
pub fn rk4(
    m: f64,
    k: f64,
    d: f64,
    s: State,
    h: f64,
    n: usize,
    force: impl Fn(f64) -> f64,
) -> State {
    let n = n.max(1);
    let dt = h / n as f64;
    let mut s = s;
    for i in 0..n {
        let t = i as f64 * dt;
        let f = |tau: f64, st: State| (st.v, acceleration(m, k, d, st, force(tau)));
        let (a1, b1) = f(t, s);
        let s2 = State {
            x: s.x + 0.5 * dt * a1,
            v: s.v + 0.5 * dt * b1,
        };
        let (a2, b2) = f(t + 0.5 * dt, s2);
        let s3 = State {
            x: s.x + 0.5 * dt * a2,
            v: s.v + 0.5 * dt * b2,
        };
        let (a3, b3) = f(t + 0.5 * dt, s3);
        let s4 = State {
            x: s.x + dt * a3,
            v: s.v + dt * b3,
        };
        let (a4, b4) = f(t + dt, s4);
        s = State {
            x: s.x + dt / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
            v: s.v + dt / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4),
        };
    }
    s
}

/// `exp(a)` of a 6x6 matrix by scaling and squaring: `a / 2^s` with norm
/// <= 1/2, Taylor polynomial to 20 terms (remainder < 2^-20 / 20! relative), then `s` squarings.
pub fn expm6(a: &[[f64; 6]; 6]) -> [[f64; 6]; 6] {
    let norm = a
        .iter()
        .map(|r| r.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let mut s = 0u32;
    while norm / 2f64.powi(s as i32) > 0.5 && s < 1000 {
        s += 1;
    }
    let scale = 2f64.powi(-(s as i32));
    let mut b = *a;
    b.iter_mut().flatten().for_each(|x| *x *= scale);
    let mul = |x: &[[f64; 6]; 6], y: &[[f64; 6]; 6]| {
        let mut z = [[0.0; 6]; 6];
        for i in 0..6 {
            for k in 0..6 {
                let xik = x[i][k];
                if xik != 0.0 {
                    for j in 0..6 {
                        z[i][j] += xik * y[k][j];
                    }
                }
            }
        }
        z
    };
    let mut e = [[0.0; 6]; 6];
    let mut term = [[0.0; 6]; 6];
    for i in 0..6 {
        e[i][i] = 1.0;
        term[i][i] = 1.0;
    }
    for n in 1..=20 {
        term = mul(&term, &b);
        let inv = 1.0 / n as f64;
        term.iter_mut().flatten().for_each(|x| *x *= inv);
        for i in 0..6 {
            for j in 0..6 {
                e[i][j] += term[i][j];
            }
        }
    }
    for _ in 0..s {
        e = mul(&e, &e);
    }
    e
}

/// Exact step of `m x'' = -k x - d v + f(tau) + jx (x - x0) + jv (v - v0)` over `h`
/// from `s = (x0, v0)`, with `f(tau) = f0 + f1 tau + f2 tau^2 / 2 + f3 tau^3 / 6`
/// (`f = [f0, f1, f2, f3]`, the value and time derivatives of the input at the step start)
/// and `j = [jx, jv]`.
pub fn exact_linear(m: f64, k: f64, d: f64, j: [f64; 2], s: State, f: [f64; 4], h: f64) -> State {
    let [jx, jv] = j;
    // Augmented state z = (x, v, 1, tau, tau^2, tau^3), z' = A z.
    let mut a = [[0.0; 6]; 6];
    a[0][1] = 1.0;
    a[1][0] = -(k - jx) / m;
    a[1][1] = -(d - jv) / m;
    a[1][2] = (f[0] - jx * s.x - jv * s.v) / m;
    a[1][3] = f[1] / m;
    a[1][4] = f[2] / (2.0 * m);
    a[1][5] = f[3] / (6.0 * m);
    a[3][2] = 1.0;
    a[4][3] = 2.0;
    a[5][4] = 3.0;
    a.iter_mut().flatten().for_each(|x| *x *= h);
    let e = expm6(&a);
    // z(0) = (x0, v0, 1, 0, 0, 0).
    State {
        x: e[0][0] * s.x + e[0][1] * s.v + e[0][2],
        v: e[1][0] * s.x + e[1][1] * s.v + e[1][2],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_step_matches_the_damped_oscillator_closed_form() {
        // Closed form of m x'' + c x' + K x = 0 (underdamped): x = e^(-sigma t)
        // (x0 cos(wd t) + (v0 + sigma x0)/wd sin(wd t)), sigma = c/2m, wd = sqrt(K/m - sigma^2).
        // Here the stiffness and damping come entirely through the linearisation
        // (jx = -1e8, jv = -1e4, f0 = jx x0 + jv v0 so the force is jx x + jv v), as in the stiff test.
        let (m, kk, c) = (1.0f64, 1e8f64, 1e4f64);
        let (x0, v0) = (1e-3, 0.5);
        let sigma = c / (2.0 * m);
        let wd = (kk / m - sigma * sigma).sqrt();
        for h in [1e-5, 3e-4, 2e-2] {
            let s = exact_linear(
                m,
                0.0,
                0.0,
                [-kk, -c],
                State { x: x0, v: v0 },
                [-kk * x0 - c * v0, 0.0, 0.0, 0.0],
                h,
            );
            let ex = (-sigma * h).exp()
                * (x0 * (wd * h).cos() + (v0 + sigma * x0) / wd * (wd * h).sin());
            let dex = -sigma * ex
                + (-sigma * h).exp()
                    * (-x0 * wd * (wd * h).sin() + (v0 + sigma * x0) * (wd * h).cos());
            assert!(
                (s.x - ex).abs() < 1e-12 + 1e-9 * x0,
                "h {h}: {} vs {ex}",
                s.x
            );
            assert!(
                (s.v - dex).abs() < 1e-9 * v0.abs().max(1e-3),
                "h {h}: {} vs {dex}",
                s.v
            );
        }
    }

    #[test]
    fn exact_step_follows_a_cubic_force_on_a_free_mass() {
        // Closed form: a free mass (k = d = jx = jv = 0) under f = f0 + f1 t + f2 t^2/2 + f3 t^3/6
        // has x = x0 + v0 t + (f0 t^2/2 + f1 t^3/6 + f2 t^4/24 + f3 t^5/120)/m.
        let (m, f, h) = (2.0, [1.0, -3.0, 5.0, 7.0], 0.7f64);
        let s = exact_linear(m, 0.0, 0.0, [0.0, 0.0], State { x: 0.1, v: -0.2 }, f, h);
        let x = 0.1 - 0.2 * h
            + (f[0] * h.powi(2) / 2.0
                + f[1] * h.powi(3) / 6.0
                + f[2] * h.powi(4) / 24.0
                + f[3] * h.powi(5) / 120.0)
                / m;
        let v = -0.2
            + (f[0] * h
                + f[1] * h.powi(2) / 2.0
                + f[2] * h.powi(3) / 6.0
                + f[3] * h.powi(4) / 24.0)
                / m;
        assert!(
            (s.x - x).abs() < 1e-14 && (s.v - v).abs() < 1e-14,
            "{s:?} vs {x} {v}"
        );
    }

    #[test]
    fn free_oscillation_matches_cosine() {
        // Closed form: x(t) = x0 cos(w t), w = sqrt(k/m) for d = 0, f = 0.
        let (m, k) = (2.0f64, 8.0f64);
        let w = (k / m).sqrt();
        let s = rk4(m, k, 0.0, State { x: 0.1, v: 0.0 }, 1.0, 200, |_| 0.0);
        assert!((s.x - 0.1 * (w * 1.0).cos()).abs() < 1e-10, "{}", s.x);
        assert!((s.v + 0.1 * w * (w * 1.0).sin()).abs() < 1e-9, "{}", s.v);
    }

    #[test]
    fn constant_force_gives_static_offset() {
        // Closed form: with force F and no motion at x = F/k, the mass stays put.
        let s = rk4(1.0, 4.0, 0.5, State { x: 0.25, v: 0.0 }, 3.0, 30, |_| 1.0);
        assert!((s.x - 0.25).abs() < 1e-14 && s.v.abs() < 1e-14);
    }
}
