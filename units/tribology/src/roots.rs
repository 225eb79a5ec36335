//! A bracketed scalar root solver that cannot fail to converge once a sign
//! change is given: Brent's method (inverse quadratic interpolation and secant
//! steps, falling back to bisection whenever they do not shrink the bracket
//! fast enough; Brent 1973, "Algorithms for minimization without derivatives",
//! ch. 4). At most `log2((b-a)/xtol)` bisections are ever needed, so the
//! iteration cap is a safety net, not a convergence criterion.
//!
//! Must never: return a point outside the bracket, or loop without bound.

/// Why a root solve was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RootError {
    /// `f(a)` and `f(b)` have the same sign.
    #[error("no sign change on [{a}, {b}]: f(a) = {fa}, f(b) = {fb}")]
    NoBracket { a: f64, b: f64, fa: f64, fb: f64 },
    /// The function returned a non-finite value.
    #[error("function not finite at x = {x}")]
    NonFinite { x: f64 },
}

/// A root and how it was found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Root {
    pub x: f64,
    pub fx: f64,
    pub iterations: u32,
}

/// Root of `f` in `[a, b]` where `f(a)` and `f(b)` differ in sign, to an
/// absolute tolerance `xtol` on `x` (plus a few ulps). Returns the point of the
/// final bracket with the smaller `|f|`.
pub fn brent<F: FnMut(f64) -> f64>(mut f: F, a: f64, b: f64, xtol: f64) -> Result<Root, RootError> {
    let fa = f(a);
    let fb = f(b);
    brent_from(f, a, fa, b, fb, xtol)
}

/// [`brent`] with the end values already known: `fa = f(a)`, `fb = f(b)` (a
/// caller that evaluated them to find the bracket saves two evaluations; given
/// the same values, the same iterates and the same root bit for bit).
pub fn brent_from<F: FnMut(f64) -> f64>(mut f: F, a: f64, fa: f64, b: f64, fb: f64, xtol: f64) -> Result<Root, RootError> {
    let (mut a, mut b) = (a, b);
    let (mut fa, mut fb) = (fa, fb);
    if !fa.is_finite() {
        return Err(RootError::NonFinite { x: a });
    }
    if !fb.is_finite() {
        return Err(RootError::NonFinite { x: b });
    }
    if fa == 0.0 {
        return Ok(Root { x: a, fx: fa, iterations: 0 });
    }
    if fb == 0.0 {
        return Ok(Root { x: b, fx: fb, iterations: 0 });
    }
    if (fa > 0.0) == (fb > 0.0) {
        return Err(RootError::NoBracket { a, b, fa, fb });
    }
    let mut c = a;
    let mut fc = fa;
    let mut d = b - a;
    let mut e = d;
    for it in 1..=400u32 {
        if (fb > 0.0) == (fc > 0.0) {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol = 2.0 * f64::EPSILON * b.abs() + 0.5 * xtol;
        let m = 0.5 * (c - b);
        if m.abs() <= tol || fb == 0.0 {
            return Ok(Root { x: b, fx: fb, iterations: it });
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * m * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * m * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * m * q - (tol * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol { d } else { tol.copysign(m) };
        fb = f(b);
        if !fb.is_finite() {
            return Err(RootError::NonFinite { x: b });
        }
    }
    Ok(Root { x: b, fx: fb, iterations: 400 })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_cube_root_of_two() {
        // x^3 - 2 = 0 has the root 2^(1/3).
        let r = brent(|x| x * x * x - 2.0, 0.0, 5.0, 1e-15).unwrap();
        assert!((r.x - 2f64.cbrt()).abs() < 1e-14, "{r:?}");
    }

    #[test]
    fn brent_from_known_ends_is_brent_with_two_evaluations_fewer() {
        // cos x = x has the root 0.739085133215160641655... (the Dottie number, a
        // published constant); from the ends' values the solver takes the same
        // iterates: the same root bit for bit, with two calls fewer.
        let dottie = 0.739_085_133_215_160_6;
        let mut calls = [0u32; 2];
        let r = brent(|x| { calls[0] += 1; x.cos() - x }, 0.0, 1.0, 1e-15).unwrap();
        let r2 = brent_from(|x| { calls[1] += 1; x.cos() - x }, 0.0, 1.0, 1.0, 1f64.cos() - 1.0, 1e-15).unwrap();
        assert!((r.x - dottie).abs() < 2e-16, "{r:?}");
        assert_eq!((r2.x.to_bits(), r2.fx.to_bits(), r2.iterations), (r.x.to_bits(), r.fx.to_bits(), r.iterations));
        assert_eq!(calls[1] + 2, calls[0]);
        // The known values are checked as brent checks its own.
        assert!(matches!(brent_from(|x| x.cos() - x, 0.0, 1.0, 1.0, 0.5, 1e-12), Err(RootError::NoBracket { .. })));
        assert!(matches!(brent_from(|x| x, -1.0, f64::NAN, 1.0, 1.0, 1e-12), Err(RootError::NonFinite { .. })));
    }

    #[test]
    fn refuses_a_missing_bracket() {
        assert!(matches!(brent(|x| x * x + 1.0, -1.0, 1.0, 1e-12), Err(RootError::NoBracket { .. })));
    }

    #[test]
    fn converges_on_a_step_function_by_bisection() {
        // A discontinuous sign change at 0.3: the bracket must close on it.
        let r = brent(|x| if x < 0.3 { -1.0 } else { 1.0 }, 0.0, 1.0, 1e-12).unwrap();
        assert!((r.x - 0.3).abs() < 1e-11, "{r:?}");
    }
}
