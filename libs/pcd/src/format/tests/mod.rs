//! PCD tests: formats that must read and write exactly, and malformed input that must fail
//! with a named error and never panic.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::*;

mod formats;
mod fuzz;
mod malformed;

pub(super) const ENCODINGS: [DataEncoding; 3] = [
    DataEncoding::Ascii,
    DataEncoding::Binary,
    DataEncoding::BinaryCompressed,
];

/// A 16×12 organized cloud with awkward values: NaN rows and holes, signed zero, extremes,
/// subnormals and a smooth surface.
pub(super) fn awkward_cloud() -> OrganizedCloud {
    let (w, h) = (16, 12);
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let mut pts = Vec::with_capacity(w * h);
    for r in 0..h {
        for c in 0..w {
            let p = match (r, c % 5) {
                (0, _) => [f32::NAN; 3],
                (_, 0) => [f32::NAN, f32::NAN, f32::NAN],
                (1, _) => [-0.0, f32::MIN_POSITIVE / 8.0, f32::MAX],
                (2, _) => [f32::MIN, 1e-30, -1e30],
                _ => [
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(0.5..3.5),
                ],
            };
            pts.push(p);
        }
    }
    OrganizedCloud::new(w, h, pts).unwrap()
}

pub(super) fn bits(c: &OrganizedCloud) -> Vec<[u32; 3]> {
    c.points().iter().map(|p| p.map(f32::to_bits)).collect()
}
