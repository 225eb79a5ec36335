//! Sampled designs over `--vary UNIT.VAR=lo:hi` ranges: Latin hypercube and
//! scrambled Sobol points in the unit cube, scaled onto the ranges.
//!
//! - Latin hypercube (`lhs`): each range cut into N equal strata, one point
//!   in each stratum of every range, the strata paired by independent random
//!   permutations and the point placed uniformly inside its stratum.
//! - Scrambled Sobol (`sobol`): the `sobol_burley` crate's Owen-scrambled
//!   Sobol sequence (Burley 2020), seeded; best with N a power of two, at most
//!   2^16 points and 256 ranges.
//!
//! The random numbers are this module's own SplitMix64 stream (Steele, Lea and
//! Flood 2014), so a seed gives the same design in every version of this
//! program and of its dependencies. A sampled value is rounded to 6
//! significant digits (clamped into its range): it is passed on as text and
//! names the point's folder.

use super::{Factor, Point};

/// How the ranges are sampled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Sampling {
    /// Latin hypercube.
    Lhs,
    /// Owen-scrambled Sobol sequence.
    Sobol,
}

impl std::str::FromStr for Sampling {
    type Err = String;
    fn from_str(s: &str) -> Result<Sampling, String> {
        match s {
            "lhs" => Ok(Sampling::Lhs),
            "sobol" => Ok(Sampling::Sobol),
            _ => Err(format!("--design `{s}`: expected lhs or sobol")),
        }
    }
}

/// SplitMix64: a 64-bit state, one multiply-xorshift output per step.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1) with 53 random bits.
    fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// Uniform in 0..n (n > 0), by rejection (no modulo bias).
    fn below(&mut self, n: u64) -> u64 {
        let zone = u64::MAX - u64::MAX % n;
        loop {
            let x = self.next();
            if x < zone {
                return x % n;
            }
        }
    }
}

/// `n` points in the unit cube [0, 1)^dims: `out[i][d]`.
pub fn unit_points(sampling: Sampling, n: usize, dims: usize, seed: u64) -> Result<Vec<Vec<f64>>, String> {
    if n == 0 {
        return Err("--samples 0: at least one sample is needed".into());
    }
    match sampling {
        Sampling::Lhs => {
            let mut rng = SplitMix64(seed);
            let mut out = vec![vec![0.0; dims]; n];
            for d in 0..dims {
                // Fisher-Yates: a random permutation of the strata for this range.
                let mut perm: Vec<usize> = (0..n).collect();
                for i in (1..n).rev() {
                    perm.swap(i, rng.below(i as u64 + 1) as usize);
                }
                for (i, p) in out.iter_mut().enumerate() {
                    p[d] = (perm[i] as f64 + rng.uniform()) / n as f64;
                }
            }
            Ok(out)
        }
        Sampling::Sobol => {
            if n > 1 << 16 {
                return Err(format!("--samples {n}: the Sobol design has at most 65536 points"));
            }
            if dims > sobol_burley::NUM_DIMENSIONS as usize {
                return Err(format!("{dims} ranges: the Sobol design has at most {} dimensions", sobol_burley::NUM_DIMENSIONS));
            }
            let seed = (seed ^ (seed >> 32)) as u32;
            Ok((0..n).map(|i| (0..dims).map(|d| f64::from(sobol_burley::sample(i as u32, d as u32, seed))).collect()).collect())
        }
    }
}

/// `lo + u (hi - lo)` rounded to 6 significant digits, kept inside [lo, hi].
pub fn scale(u: f64, lo: f64, hi: f64) -> f64 {
    let x = lo + u * (hi - lo);
    let r: f64 = format!("{x:.5e}").parse().unwrap_or(x);
    r.clamp(lo, hi)
}

/// The points of a design: the cartesian product of the lists (first slowest),
/// each combined with every one of the `samples` points over the ranges.
/// Without ranges, `samples` must be `None`; with ranges it is required.
pub fn design_points(factors: &[Factor], samples: Option<usize>, sampling: Sampling, seed: u64) -> Result<Vec<Point>, String> {
    let lists: Vec<_> = factors.iter().filter_map(|f| if let Factor::List(v) = f { Some(v.clone()) } else { None }).collect();
    let ranges: Vec<_> = factors.iter().filter_map(|f| if let Factor::Range(r) = f { Some(r.clone()) } else { None }).collect();
    let grid = super::points(&lists);
    match (ranges.is_empty(), samples) {
        (true, None) => Ok(grid),
        (true, Some(_)) => Err("--samples needs at least one range --vary UNIT.VAR=lo:hi".into()),
        (false, None) => Err(format!("--vary {}={}:{}: a range needs --samples N", ranges[0].target, ranges[0].lo, ranges[0].hi)),
        (false, Some(n)) => {
            let unit = unit_points(sampling, n, ranges.len(), seed)?;
            let sampled: Vec<Point> = unit.iter().map(|u| ranges.iter().zip(u).map(|(r, &x)| format!("{}={}", r.target, scale(x, r.lo, r.hi))).collect()).collect();
            Ok(grid.iter().flat_map(|g| sampled.iter().map(move |s| g.iter().chain(s).cloned().collect())).collect())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every range has exactly one point in each of its N strata.
    #[test]
    fn latin_hypercube_fills_every_stratum_once() {
        for (n, dims) in [(1, 1), (7, 3), (32, 2)] {
            let p = unit_points(Sampling::Lhs, n, dims, 42).unwrap();
            for d in 0..dims {
                let mut strata: Vec<usize> = p.iter().map(|q| (q[d] * n as f64).floor() as usize).collect();
                strata.sort_unstable();
                assert_eq!(strata, (0..n).collect::<Vec<_>>(), "n = {n}, dimension {d}");
            }
        }
    }

    #[test]
    fn designs_are_reproducible_by_seed() {
        for s in [Sampling::Lhs, Sampling::Sobol] {
            assert_eq!(unit_points(s, 16, 2, 7).unwrap(), unit_points(s, 16, 2, 7).unwrap());
            assert_ne!(unit_points(s, 16, 2, 7).unwrap(), unit_points(s, 16, 2, 8).unwrap());
        }
        // The stream is this module's own: pinned so that a dependency update cannot change a design.
        assert_eq!(SplitMix64(0).next(), 0xE220_A839_7B1D_CDAF);
    }

    /// A scrambled Sobol set of 2^m points is a (0, m, 2) net in its first two
    /// dimensions: every elementary box of volume 1/16 holds exactly one point.
    #[test]
    fn sobol_points_are_a_net() {
        let p = unit_points(Sampling::Sobol, 16, 2, 3).unwrap();
        for (a, b) in [(1usize, 16usize), (2, 8), (4, 4), (8, 2), (16, 1)] {
            let mut boxes: Vec<(usize, usize)> = p.iter().map(|q| ((q[0] * a as f64) as usize, (q[1] * b as f64) as usize)).collect();
            boxes.sort_unstable();
            boxes.dedup();
            assert_eq!(boxes.len(), 16, "boxes {a} x {b}");
        }
    }

    #[test]
    fn scaled_values_stay_in_range_with_six_digits() {
        assert_eq!(scale(0.0, 0.0, 0.004), 0.0);
        assert_eq!(scale(0.999_999_999, 0.0, 0.004), 0.004);
        assert_eq!(scale(1.0 / 3.0, 0.0, 0.004), 0.001_333_33);
        assert_eq!(scale(0.5, -1.0, 1.0), 0.0);
    }
}
