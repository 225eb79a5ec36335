//! Load torque against crank speed: a constant, or an Akima spline through a
//! table (the thesis applies the dynamometer torque in ADAMS as
//! `AKISPL(ang_vel, 0, spl_trq, 0)`, sec. 5.5.2).
//!
//! Akima spline (H. Akima, "A new method of interpolation and smooth curve
//! fitting based on local procedures", J. ACM 17, 1970): node slopes
//! `t_i = (|m_{i+1} - m_i| m_{i-1} + |m_{i-1} - m_{i-2}| m_i) / (|m_{i+1} - m_i| + |m_{i-1} - m_{i-2}|)`
//! from the chord slopes `m`, two extra chords extrapolated linearly at each
//! end, the plain mean where both weights vanish, and cubic Hermite pieces.
//! Outside the table the end values are held (documented, never extrapolated).
//!
//! CSV format: two columns `omega [rad/s], torque [N m]`, comma or whitespace
//! separated; lines starting with `#` and a first non-numeric header line are
//! skipped; speeds strictly increasing, at least two rows. The torque is the
//! resisting torque: it acts on the crank as `-T(omega)` about +Z.
//!
//! Architecture invariant: the table is plain data once loaded (it is part
//! of the serialised unit state; no file is read again on a state restore).

use serde::{Deserialize, Serialize};

/// The Akima spline is the workspace's one implementation (`interp`).
pub use interp::Akima;

/// Parse the two-column CSV text of a load table. Errors carry the 1-based line number.
pub fn parse_table(text: &str) -> Result<Akima, (usize, String)> {
    let (mut x, mut y) = (Vec::new(), Vec::new());
    let mut seen_data = false;
    for (ln, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let cols: Vec<&str> = l.split(|c: char| c == ',' || c == ';' || c.is_whitespace()).filter(|s| !s.is_empty()).collect();
        let parsed: Result<Vec<f64>, _> = cols.iter().map(|c| c.parse::<f64>()).collect();
        match parsed {
            Ok(v) if v.len() >= 2 => {
                if let Some(bad) = v[..2].iter().find(|a| !a.is_finite()) {
                    return Err((ln + 1, format!("`{bad}` is not a finite number, in `{l}`")));
                }
                if let Some(&last) = x.last() {
                    if !(v[0] > last) {
                        return Err((ln + 1, format!("omega = {} does not increase (the previous row has {last})", v[0])));
                    }
                }
                x.push(v[0]);
                y.push(v[1]);
                seen_data = true;
            }
            Err(_) if !seen_data => continue, // header line
            _ => return Err((ln + 1, format!("expected two numbers `omega, torque`, found `{l}`"))),
        }
    }
    // Line 0: the table as a whole (e.g. too few rows).
    Akima::new(x, y).map_err(|e| (0, e))
}

/// The load torque law.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub enum LoadTorque {
    /// Constant resisting torque [N m].
    Constant(f64),
    /// Resisting torque from an Akima spline of (omega [rad/s], torque [N m]).
    Table(Akima),
}

impl LoadTorque {
    /// Resisting torque and its derivative with respect to omega.
    pub fn eval(&self, omega: f64) -> (f64, f64) {
        match self {
            LoadTorque::Constant(t) => (*t, 0.0),
            LoadTorque::Table(a) => a.eval_with_derivative(omega),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_parsing_and_errors() {
        // header skipped, end values held outside the range
        let a = parse_table("omega,torque\n# comment\n100, 30\n200, 40\n300, 35\n").unwrap();
        assert_eq!(a.eval_with_derivative(50.0).0, 30.0);
        assert_eq!(a.eval_with_derivative(400.0).0, 35.0);
        assert!((a.eval_with_derivative(200.0).0 - 40.0).abs() < 1e-12);
        let e = parse_table("100, 30\n200, x\n").unwrap_err();
        assert_eq!(e.0, 2);
        // A repeated omega and a NaN are refused at their own line (3 and 4 counting the header).
        assert_eq!(parse_table("omega,torque\n100, 30\n100, 31\n").unwrap_err().0, 3);
        let e = parse_table("omega,torque\n100, 30\n200, 31\n300, nan\n").unwrap_err();
        assert!(e.0 == 4 && e.1.contains("not a finite number"), "{e:?}");
    }
}
