//! Lubricant viscosity and the liner temperature seen by a contact.
//!
//! - Vogel equation (thesis eq. 4.67 / 5.7, Hamrock et al. 2004), SAE 15W-40:
//!   `ln(eta [cP]) = a + b / (T [K] - c)` with `a = -1.845`, `b = 700.81 K`, `c = 203 K`.
//! - Liner temperature (thesis Fig. 5.19, linear variation assumed): `T_tdc` at the
//!   top of the stroke falling linearly to `T_bdc` after one stroke, clamped outside.
//!
//! Must never: return a non-positive or non-finite viscosity for a temperature
//! above the Vogel pole (`T > c`); below the pole the temperature is clamped to
//! `c + 1 K` (documented fallback; units validate their temperatures anyway).


use e6_data::admissibility::Inadmissible;
/// Vogel viscosity law `eta = 1e-3 exp(a + b / (T - c))` Pa s.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Vogel {
    /// Constant `a` of `ln(eta[cP])` \[-\].
    pub a: f64,
    /// Constant `b` \[K\].
    pub b: f64,
    /// Pole temperature `c` \[K\].
    pub c: f64,
}

impl Default for Vogel {
    /// SAE 15W-40 as in the thesis: a = -1.845, b = 700.81 K, c = 203 K.
    fn default() -> Self {
        Vogel { a: -1.845, b: 700.81, c: 203.0 }
    }
}

impl Vogel {
    /// Dynamic viscosity \[Pa s\] at temperature `t` \[K\].
    pub fn viscosity(&self, t: f64) -> f64 {
        let dt = (t - self.c).max(1.0);
        1e-3 * (self.a + self.b / dt).exp()
    }

    /// `d eta / d T` \[Pa s / K\].
    pub fn dviscosity_dt(&self, t: f64) -> f64 {
        let dt = (t - self.c).max(1.0);
        -self.viscosity(t) * self.b / (dt * dt)
    }
}

/// Linear liner temperature profile along the stroke.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LinerTemperature {
    /// Liner temperature at the top of the ring/skirt travel \[K\].
    pub t_tdc: f64,
    /// Liner temperature one stroke further down \[K\].
    pub t_bdc: f64,
    /// Stroke \[m\].
    pub stroke: f64,
}

impl LinerTemperature {
    /// Check the profile: `stroke` positive and finite, both temperatures
    /// above the pole of the oil's Vogel law (`vogel.c + 1 K`) and below 1000 K.
    pub fn validate(&self, vogel: &Vogel) -> Result<(), Inadmissible> {
        if !(self.stroke > 0.0 && self.stroke.is_finite()) {
            return Err(Inadmissible::new("stroke", self.stroke, "must be positive and finite"));
        }
        for (n, t) in [("t_liner_tdc", self.t_tdc), ("t_liner_bdc", self.t_bdc)] {
            if !(t > vogel.c + 1.0 && t < 1000.0) {
                return Err(Inadmissible::new(n, t, "must lie above the Vogel pole temperature vogel_c + 1 K and below 1000 K"));
            }
        }
        Ok(())
    }

    /// Temperature \[K\] at distance `z` \[m\] below the TDC position, linear
    /// between `t_tdc` (z = 0) and `t_bdc` (z = stroke), constant beyond.
    pub fn at(&self, z: f64) -> f64 {
        if !(self.stroke > 0.0) {
            return self.t_tdc;
        }
        let f = (z / self.stroke).clamp(0.0, 1.0);
        self.t_tdc + (self.t_bdc - self.t_tdc) * f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The default Vogel pole is c = 203 K (thesis eq. 4.67): 204 K and more
    /// is accepted, 203.5 K is refused, as are a zero stroke and 1000 K.
    #[test]
    fn liner_validate_refuses_temperatures_at_the_vogel_pole() {
        let v = Vogel::default();
        let ok = LinerTemperature { t_tdc: 204.5, t_bdc: 400.0, stroke: 0.1 };
        assert!(ok.validate(&v).is_ok());
        assert_eq!(LinerTemperature { t_tdc: 203.5, ..ok }.validate(&v).unwrap_err().parameter, "t_liner_tdc");
        assert_eq!(LinerTemperature { t_bdc: 1000.0, ..ok }.validate(&v).unwrap_err().parameter, "t_liner_bdc");
        assert_eq!(LinerTemperature { stroke: 0.0, ..ok }.validate(&v).unwrap_err().parameter, "stroke");
    }

    #[test]
    fn vogel_matches_its_defining_equation_at_100_c() {
        // ln(eta[cP]) = -1.845 + 700.81 / (373.15 - 203) evaluated by hand:
        // 700.81 / 170.15 = 4.118777..., minus 1.845 -> 2.273777..., exp -> 9.7167 cP.
        let eta = Vogel::default().viscosity(373.15);
        let want = 1e-3 * (-1.845f64 + 700.81 / 170.15).exp();
        assert!((eta - want).abs() < 1e-15);
        assert!((eta - 9.7167e-3).abs() < 1e-6, "{eta}");
    }

    #[test]
    fn vogel_viscosity_falls_with_temperature_and_derivative_matches() {
        let v = Vogel::default();
        let (t, dt) = (380.0, 1e-3);
        assert!(v.viscosity(300.0) > v.viscosity(400.0));
        // Central difference as the independent value.
        let fd = (v.viscosity(t + dt) - v.viscosity(t - dt)) / (2.0 * dt);
        assert!(((v.dviscosity_dt(t) - fd) / fd).abs() < 1e-6);
    }

    #[test]
    fn liner_profile_is_linear_and_clamped() {
        // E6: 125 C at TDC, 90 C at BDC (thesis Fig. 5.19); mid-stroke is the mean.
        let l = LinerTemperature { t_tdc: 398.15, t_bdc: 363.15, stroke: 0.111125 };
        assert!((l.at(0.0) - 398.15).abs() < 1e-12);
        assert!((l.at(0.111125 / 2.0) - 380.65).abs() < 1e-9);
        assert!((l.at(0.2) - 363.15).abs() < 1e-12);
        assert!((l.at(-0.01) - 398.15).abs() < 1e-12);
    }
}
