//! The frustration limit, science §3.6 Eq. 8: the frustration at which M3/M4 give up on an object.

/// `FrustrationLimit = exp(1/√n)` (science §3.6 Eq. 8), n = the object's number of grasp pairs.
/// `n = 0` gives +∞ (no pairs: the run is exhausted before any limit matters).
pub fn frustration_limit(n: usize) -> f64 {
    (1.0 / (n as f64).sqrt()).exp()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq8_for_the_papers_objects() {
        // science §3.6: cube 84, pin 116, ball 92 (the paper prints 1.115 for the cube).
        for (n, want) in [(84, 1.115_284), (116, 1.097_295), (92, 1.109_886)] {
            let got = frustration_limit(n);
            assert!((got - want).abs() < 1e-6, "n = {n}: {got}");
        }
        assert!(frustration_limit(1_000_000) > 1.0);
        assert_eq!(frustration_limit(0), f64::INFINITY);
    }
}
