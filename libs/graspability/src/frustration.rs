//! Frustration, science §3.3 Eq. 5 `df/dt = −L·f + A₀`, integrated exactly over one trial.

/// Below this leak the integrator is a pure sum (the limit of the exact step as L → 0).
pub const ZERO_LEAK: f64 = 1e-9;

/// One trial (one time unit) of Eq. 5 with the drive `a0` held constant: the exact
/// zero-order-hold step `f·e^{−L} + (A₀/L)(1 − e^{−L})`, and `f + A₀` when L < 1e-9.
///
/// science §3.3 forbids forward Euler (`f + (−L·f + A₀)`): it diverges for L > 2, and M4's leak
/// reaches 10. The exact step is stable for every L ≥ 0: f moves towards A₀/L and never past it.
pub fn integrate(f: f64, leak: f64, a0: f64) -> f64 {
    if leak < ZERO_LEAK {
        return f + a0;
    }
    let decay = (-leak).exp();
    // −expm1(−L) = 1 − e^{−L} without cancellation for small L.
    f * decay + a0 / leak * -(-leak).exp_m1()
}

/// The drive A₀ of a trial (science §3.3 \[I\]): `on_failure` (1 by default) on failure, 0 on
/// success.
pub fn drive(success: bool, on_failure: f64) -> f64 {
    if success { 0.0 } else { on_failure }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_leak_failures_follow_one_minus_e_to_the_minus_k() {
        // science §3.8 golden values: 0.6321, 0.8647, 0.9502, …
        let mut f = 0.0;
        for k in 1..=30 {
            f = integrate(f, 1.0, 1.0);
            let want = 1.0 - (-f64::from(k)).exp();
            assert!((f - want).abs() < 1e-12, "k = {k}: {f} vs {want}");
        }
        let mut f = 0.0;
        let firsts: Vec<f64> = (0..3)
            .map(|_| {
                f = integrate(f, 1.0, 1.0);
                f
            })
            .collect();
        for (got, want) in firsts.iter().zip([0.6321, 0.8647, 0.9502]) {
            assert!((got - want).abs() < 1e-4, "{got} vs {want}");
        }
    }

    #[test]
    fn with_unit_leak_frustration_never_reaches_the_limit() {
        // science §3.6: with L = 1, f < 1 < exp(1/√n) for every n, so M3 never reaches its limit.
        // In f64, 1 − e^{−k} rounds to exactly 1 from k ≈ 37 on, and the step never exceeds it.
        let mut f = 0.0;
        for k in 1..=10_000 {
            f = integrate(f, 1.0, 1.0);
            assert!(f <= 1.0, "k = {k}: {f}");
            if k <= 30 {
                assert!(f < 1.0, "k = {k}: {f}");
            }
        }
        // Even for a trillion pairs the limit exp(1/√n) = e^{1e-6} stays above 1.
        assert!(f < (1.0 / 1e12f64.sqrt()).exp());
    }

    #[test]
    fn a_leak_of_ten_stays_bounded_where_forward_euler_diverges() {
        let (mut exact, mut euler) = (0.0f64, 0.0f64);
        for _ in 0..40 {
            exact = integrate(exact, 10.0, 1.0);
            euler += -10.0 * euler + 1.0;
            assert!((0.0..=0.1 + 1e-15).contains(&exact), "{exact}");
        }
        // The exact step has converged to A₀/L; Euler has blown up (|1 − L| = 9 per step).
        assert!((exact - 0.1).abs() < 1e-12, "{exact}");
        assert!(euler.abs() > 1e30, "{euler}");
    }

    #[test]
    fn a_zero_leak_sums_the_drive_and_the_limit_is_continuous() {
        assert_eq!(integrate(0.25, 0.0, 1.0), 1.25);
        assert_eq!(integrate(0.25, 1e-10, 1.0), 1.25);
        // Just above the threshold the exact step agrees with the sum to ~L.
        let near = integrate(0.25, 2e-9, 1.0);
        assert!((near - 1.25).abs() < 1e-8, "{near}");
    }

    #[test]
    fn success_lets_frustration_decay() {
        let f = integrate(0.8, 1.0, drive(true, 1.0));
        assert!((f - 0.8 * (-1.0f64).exp()).abs() < 1e-15, "{f}");
        assert_eq!(drive(false, 1.0), 1.0);
        assert_eq!(drive(true, 1.0), 0.0);
    }
}
