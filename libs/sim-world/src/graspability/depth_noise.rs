//! Fast seeded standard-normal draws for the depth renderer (science §1.9 axial noise, one draw per
//! valid pixel): the normal distribution discretised to 2¹⁶ equiprobable cells, each the
//! quantile of its cell's centre, Φ⁻¹((k + ½)/2¹⁶), so one 64-bit ChaCha8 output serves four
//! pixels. Against an exact normal sampler this truncates the tails at ±4.17 σ (the tail mass
//! past it is 3·10⁻⁵) and rounds each draw by at most 10⁻⁴ σ in the body: far below the
//! sensor's own quantisation step (2.9 mm at 1 m, where σ_z ≈ 1.9 mm). rand_distr's ziggurat
//! costs about 6 ns a draw here, a third of the frame budget; this costs under 1 ns.

use std::sync::OnceLock;

use rand::Rng;
use rand_chacha::ChaCha8Rng;

const CELLS: usize = 1 << 16;

/// Acklam's rational approximation of the standard normal quantile Φ⁻¹(p), 0 < p < 1
/// (relative error below 1.2·10⁻⁹). The coefficients are the published ones, digit for digit.
#[allow(clippy::excessive_precision)]
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.383577518672690e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    const LOW: f64 = 0.02425;
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < LOW {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - LOW {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

fn table() -> &'static [f32] {
    static TABLE: OnceLock<Vec<f32>> = OnceLock::new();
    TABLE.get_or_init(|| {
        (0..CELLS)
            .map(|k| normal_quantile((k as f64 + 0.5) / CELLS as f64) as f32)
            .collect()
    })
}

/// A seeded stream of standard-normal draws, four per ChaCha8 output.
pub struct NormalStream {
    rng: ChaCha8Rng,
    bits: u64,
    left: u32,
    table: &'static [f32],
}

impl NormalStream {
    /// A stream drawing from `rng`.
    pub fn new(rng: ChaCha8Rng) -> Self {
        Self {
            rng,
            bits: 0,
            left: 0,
            table: table(),
        }
    }

    /// The next draw.
    #[inline]
    pub fn draw(&mut self) -> f64 {
        if self.left == 0 {
            self.bits = self.rng.next_u64();
            self.left = 4;
        }
        let k = (self.bits & 0xffff) as usize;
        self.bits >>= 16;
        self.left -= 1;
        f64::from(self.table[k])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn the_quantile_matches_known_values() {
        assert!(normal_quantile(0.5).abs() < 1e-12);
        assert!((normal_quantile(0.975) - 1.959963984540054).abs() < 1e-8);
        assert!((normal_quantile(0.001) + 3.090232306167813).abs() < 1e-8);
    }

    #[test]
    fn draws_have_unit_variance_and_repeat_for_a_seed() {
        let mut a = NormalStream::new(ChaCha8Rng::seed_from_u64(5));
        let v: Vec<f64> = (0..200_000).map(|_| a.draw()).collect();
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64;
        assert!(
            mean.abs() < 0.01 && (var - 1.0).abs() < 0.01,
            "{mean} {var}"
        );
        let mut b = NormalStream::new(ChaCha8Rng::seed_from_u64(5));
        assert!(v.iter().take(100).all(|&x| x == b.draw()));
    }
}
