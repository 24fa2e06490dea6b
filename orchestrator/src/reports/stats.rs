//! The statistics the report needs: OLS trend with its two-sided t-test, mean, median.

/// An ordinary-least-squares line y = a + b·x with the t-test of b = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trend {
    /// Slope b.
    pub slope: f64,
    /// Intercept a.
    pub intercept: f64,
    /// Standard error of the slope.
    pub slope_se: f64,
    /// t statistic b / SE(b), with n − 2 degrees of freedom.
    pub t: f64,
    /// Two-sided p-value of b = 0.
    pub p_value: f64,
    /// Number of points.
    pub n: usize,
}

impl Trend {
    /// True when the slope differs from 0 at the given level (e.g. 0.05 for 95 %).
    pub fn significant(&self, level: f64) -> bool {
        self.p_value < level
    }
}

/// Fits y against x = 0, 1, 2, …; `None` with fewer than 3 points or constant data.
pub fn trend(y: &[f64]) -> Option<Trend> {
    let n = y.len();
    if n < 3 {
        return None;
    }
    let nf = n as f64;
    let mean_x = (nf - 1.0) / 2.0;
    let mean_y = mean(y)?;
    let (mut sxx, mut sxy) = (0.0, 0.0);
    for (i, &yi) in y.iter().enumerate() {
        let dx = i as f64 - mean_x;
        sxx += dx * dx;
        sxy += dx * (yi - mean_y);
    }
    let slope = sxy / sxx;
    let intercept = mean_y - slope * mean_x;
    let sse: f64 = y
        .iter()
        .enumerate()
        .map(|(i, &yi)| (yi - intercept - slope * i as f64).powi(2))
        .sum();
    let df = nf - 2.0;
    let slope_se = (sse / df / sxx).sqrt();
    if slope_se == 0.0 || !slope_se.is_finite() {
        return None;
    }
    let t = slope / slope_se;
    // Two-sided p of Student's t: I_{df/(df+t²)}(df/2, 1/2).
    let p_value = incomplete_beta(df / 2.0, 0.5, df / (df + t * t));
    Some(Trend {
        slope,
        intercept,
        slope_se,
        t,
        p_value,
        n,
    })
}

/// Arithmetic mean; `None` when empty.
pub fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// Median; `None` when empty.
pub fn median(v: &[f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let m = s.len() / 2;
    Some(if s.len() % 2 == 1 {
        s[m]
    } else {
        (s[m - 1] + s[m]) / 2.0
    })
}

/// The `q` quantile (0 ≤ q ≤ 1) with linear interpolation between order statistics (R's
/// type 7, numpy's default); `None` when empty.
pub fn quantile(v: &[f64], q: f64) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let h = (s.len() - 1) as f64 * q.clamp(0.0, 1.0);
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    Some(s[lo] + (h - lo as f64) * (s[hi] - s[lo]))
}

/// The Wilson score interval at 95 % of `k` successes in `n` trials; `None` when n = 0.
pub fn wilson95(k: usize, n: usize) -> Option<(f64, f64)> {
    if n == 0 {
        return None;
    }
    let z = 1.959_963_984_540_054;
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let denom = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / denom;
    Some(((centre - half).max(0.0), (centre + half).min(1.0)))
}

fn ln_gamma(x: f64) -> f64 {
    // Lanczos approximation (g = 7, n = 9), accurate to ~1e-15 for x > 0.
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        return (std::f64::consts::PI / (std::f64::consts::PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + 7.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The regularized incomplete beta function I_x(a, b).
fn incomplete_beta(a: f64, b: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let front =
        (ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln()).exp();
    if x < (a + 1.0) / (a + b + 2.0) {
        front * beta_fraction(a, b, x) / a
    } else {
        1.0 - front * beta_fraction(b, a, 1.0 - x) / b
    }
}

/// Lentz's continued fraction for the incomplete beta function.
fn beta_fraction(a: f64, b: f64, x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let mut c = 1.0;
    let mut d = 1.0 - (a + b) * x / (a + 1.0);
    d = 1.0 / if d.abs() < TINY { TINY } else { d };
    let mut h = d;
    for m in 1..300 {
        let m = m as f64;
        for num in [
            m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m)),
            -(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0)),
        ] {
            d = 1.0 + num * d;
            d = 1.0 / if d.abs() < TINY { TINY } else { d };
            c = 1.0 + num / c;
            if c.abs() < TINY {
                c = TINY;
            }
            h *= d * c;
        }
        if (d * c - 1.0).abs() < 1e-15 {
            break;
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate_like_numpy() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&v, 0.25), Some(1.75));
        assert_eq!(quantile(&v, 0.5), Some(2.5));
        assert_eq!(quantile(&v, 1.0), Some(4.0));
        assert_eq!(quantile(&[], 0.5), None);
    }

    #[test]
    fn wilson_intervals_match_hand_values() {
        let (lo, hi) = wilson95(5, 20).unwrap();
        // Wilson (1927) by hand: p = 0.25, z = 1.96, n = 20 gives (0.111862, 0.468701).
        assert!(
            (lo - 0.111862).abs() < 1e-6 && (hi - 0.468701).abs() < 1e-6,
            "{lo} {hi}"
        );
        assert_eq!(wilson95(0, 0), None);
        assert!(wilson95(0, 20).unwrap().0.abs() < 1e-12);
    }

    #[test]
    fn student_t_p_values_match_tables() {
        // Critical values of the two-sided 95 % t-test: df = 10 → 2.228139, df = 498 → 1.964739.
        let p = |t: f64, df: f64| incomplete_beta(df / 2.0, 0.5, df / (df + t * t));
        assert!((p(2.228139, 10.0) - 0.05).abs() < 1e-6);
        assert!((p(1.964739, 498.0) - 0.05).abs() < 1e-6);
        assert!((p(0.0, 30.0) - 1.0).abs() < 1e-12);
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-12);
    }

    #[test]
    fn recovers_an_exact_line_and_tests_its_slope() {
        let y: Vec<f64> = (0..50)
            .map(|i| 2.0 + 0.5 * i as f64 + if i % 2 == 0 { 0.1 } else { -0.1 })
            .collect();
        let t = trend(&y).unwrap();
        assert!((t.slope - 0.5).abs() < 1e-3 && (t.intercept - 2.0).abs() < 0.05);
        assert!(t.significant(0.05));
        let flat: Vec<f64> = (0..50)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let t = trend(&flat).unwrap();
        assert!(!t.significant(0.05), "{t:?}");
        assert!(trend(&[1.0, 1.0, 1.0]).is_none());
    }

    #[test]
    fn mean_and_median() {
        assert_eq!(mean(&[1.0, 2.0, 6.0]), Some(3.0));
        assert_eq!(median(&[5.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert_eq!(median(&[]), None);
    }
}
