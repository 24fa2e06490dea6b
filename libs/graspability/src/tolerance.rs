//! Pair tolerance, science §3.6 Eq. 7: how much frustration a pair may cause before it is dropped.

/// `Tolerance = exp(−‖O_v‖·φ)` (science §3.6 Eq. 7 \[I\]): ‖O_v‖ in cm, φ the 1-based trial counter
/// on the current object. After a failure, M3/M4 drop the pair if f ≥ Tolerance.
pub fn tolerance(ov_cm: f64, phi: u32) -> f64 {
    (-ov_cm * f64::from(phi)).exp()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq7_by_hand() {
        assert_eq!(tolerance(0.0, 7), 1.0);
        assert!((tolerance(1.5, 1) - 0.223_130_160_1).abs() < 1e-10);
        assert!((tolerance(0.5, 4) - (-2.0f64).exp()).abs() < 1e-15);
        // Tolerance shrinks as trials on the object accumulate.
        assert!(tolerance(0.5, 5) < tolerance(0.5, 4));
    }
}
