//! The fixture file: a stored pair set of exactly the paper's size (science §2.7), as JSON.
//!
//! ```
//! use nalgebra::Point3;
//! use temper_grasp_planning::{GraspPair, PairFixture, Reference};
//! use temper_protocol::s0_world::ObjectKind;
//!
//! let pair = GraspPair::new(Point3::new(0.275, 0.0, 0.025), Point3::new(0.325, 0.0, 0.025), Reference::Centre);
//! let fixture = PairFixture::new(ObjectKind::Cube, vec![pair], "temper fixtures --object cube");
//! let json = fixture.to_json().unwrap();
//! assert!(json.contains("\"generated_by\": \"temper fixtures --object cube\""));
//! assert_eq!(PairFixture::from_json(&json).unwrap().pairs.len(), 1);
//! ```

use std::collections::HashSet;
use std::f64::consts::PI;
use std::path::Path;

use nalgebra::Point3;
use serde::{Deserialize, Serialize};
use temper_protocol::s0_world::ObjectKind;

use crate::{FixtureError, GraspPair, orientation};

/// How far a stored pair's derived fields may drift from its points (JSON float round trips are
/// within an ulp or two), m or rad.
const DERIVED_TOLERANCE: f64 = 1e-9;

/// A stored pair set: `{ object, count, pairs: [...], generated_by }`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PairFixture {
    /// The object the pairs belong to.
    pub object: ObjectKind,
    /// The number of pairs (must equal `pairs.len()`).
    pub count: usize,
    /// The pairs, table frame; the Q-table's pair index is the position in this list.
    pub pairs: Vec<GraspPair>,
    /// The command line that regenerates this file.
    pub generated_by: String,
}

impl PairFixture {
    /// A fixture holding these pairs (`count` set from them).
    pub fn new(object: ObjectKind, pairs: Vec<GraspPair>, generated_by: impl Into<String>) -> Self {
        Self {
            object,
            count: pairs.len(),
            pairs,
            generated_by: generated_by.into(),
        }
    }

    /// Checks `count`, that every number is finite, that each pair's derived fields match its
    /// points (midpoint, width, φ ∈ [0, π)), and that no pair appears twice.
    pub fn validate(&self) -> Result<(), FixtureError> {
        if self.count != self.pairs.len() {
            return Err(FixtureError::CountMismatch {
                count: self.count,
                pairs: self.pairs.len(),
            });
        }
        let mut seen = HashSet::new();
        for (index, pair) in self.pairs.iter().enumerate() {
            check_pair(pair).map_err(|why| FixtureError::BadPair { index, why })?;
            if !seen.insert(pair.key()) {
                return Err(FixtureError::BadPair {
                    index,
                    why: PairDefect::Duplicate,
                });
            }
        }
        Ok(())
    }

    /// Validated, pretty-printed JSON.
    pub fn to_json(&self) -> Result<String, FixtureError> {
        self.validate()?;
        Ok(serde_json::to_string_pretty(self)?)
    }

    /// Parses and validates JSON.
    pub fn from_json(text: &str) -> Result<Self, FixtureError> {
        let fixture: Self = serde_json::from_str(text)?;
        fixture.validate()?;
        Ok(fixture)
    }

    /// Writes the validated fixture to `path` (with a trailing newline).
    pub fn save(&self, path: &Path) -> Result<(), FixtureError> {
        let text = self.to_json()? + "\n";
        std::fs::write(path, text).map_err(|source| FixtureError::Io {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Reads and validates the fixture at `path`.
    pub fn load(path: &Path) -> Result<Self, FixtureError> {
        let text = std::fs::read_to_string(path).map_err(|source| FixtureError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_json(&text)
    }
}

/// What is wrong with one stored pair.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum PairDefect {
    /// A coordinate, the width or φ is NaN or infinite.
    #[error("a coordinate, the width or φ is not finite: {0:?}")]
    NonFinite(GraspPair),
    /// φ lies outside [0, π).
    #[error("φ = {0} is outside [0, π)")]
    PhiOutOfRange(f64),
    /// The stored width is not ‖p1 − p2‖ (or that is zero).
    #[error("width {stored} ≠ ‖p1 − p2‖ = {points}")]
    Width {
        /// The stored width, m.
        stored: f64,
        /// ‖p1 − p2‖, m.
        points: f64,
    },
    /// The stored midpoint is not (p1 + p2)/2.
    #[error("midpoint {stored:?} ≠ (p1 + p2)/2 = {points:?}")]
    Midpoint {
        /// The stored midpoint.
        stored: Point3<f64>,
        /// (p1 + p2)/2.
        points: Point3<f64>,
    },
    /// The stored φ is not the direction p1 → p2.
    #[error("φ = {stored} ≠ atan2(p2 − p1) wrapped = {points}")]
    Phi {
        /// The stored φ, rad.
        stored: f64,
        /// atan2(p2 − p1) wrapped to [0, π), rad.
        points: f64,
    },
    /// An earlier pair of the file is the same pair.
    #[error("the same pair appears twice")]
    Duplicate,
}

fn check_pair(pair: &GraspPair) -> Result<(), PairDefect> {
    let numbers = [pair.p1, pair.p2, pair.midpoint]
        .iter()
        .flat_map(|p| [p.x, p.y, p.z])
        .chain([pair.width, pair.phi])
        .collect::<Vec<_>>();
    if numbers.iter().any(|v| !v.is_finite()) {
        return Err(PairDefect::NonFinite(*pair));
    }
    if !(0.0..PI).contains(&pair.phi) {
        return Err(PairDefect::PhiOutOfRange(pair.phi));
    }
    let width = (pair.p2 - pair.p1).norm();
    if width <= 0.0 || (pair.width - width).abs() > DERIVED_TOLERANCE {
        return Err(PairDefect::Width {
            stored: pair.width,
            points: width,
        });
    }
    let mid = nalgebra::center(&pair.p1, &pair.p2);
    if (pair.midpoint - mid).norm() > DERIVED_TOLERANCE {
        return Err(PairDefect::Midpoint {
            stored: pair.midpoint,
            points: mid,
        });
    }
    let phi = orientation(&pair.p1, &pair.p2);
    let off = (pair.phi - phi).abs();
    if off.min(PI - off) > DERIVED_TOLERANCE {
        return Err(PairDefect::Phi {
            stored: pair.phi,
            points: phi,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Reference;

    fn fixture() -> PairFixture {
        let a = GraspPair::new(
            Point3::new(0.275, 0.0, 0.025),
            Point3::new(0.325, 0.0, 0.025),
            Reference::Centre,
        );
        let b = GraspPair::new(
            Point3::new(0.3, -0.025, 0.045),
            Point3::new(0.3, 0.025, 0.045),
            Reference::Top,
        );
        PairFixture::new(
            ObjectKind::Cube,
            vec![a, b],
            "cargo run -p temper -- fixtures --object cube",
        )
    }

    #[test]
    fn a_fixture_round_trips_through_a_file() {
        let f = fixture();
        let path =
            std::env::temp_dir().join(format!("temper-grasp-fixture-{}.json", std::process::id()));
        f.save(&path).unwrap();
        let back = PairFixture::load(&path);
        let _ = std::fs::remove_file(&path);
        assert_eq!(back.unwrap(), f);
    }

    #[test]
    fn the_format_is_the_documented_one() {
        let v: serde_json::Value = serde_json::from_str(&fixture().to_json().unwrap()).unwrap();
        assert_eq!(v["object"], "cube");
        assert_eq!(v["count"], 2);
        assert_eq!(v["pairs"][1]["reference"], "top");
        assert_eq!(v["pairs"][0]["p1"], serde_json::json!([0.275, 0.0, 0.025]));
        assert!(v["generated_by"].as_str().unwrap().contains("fixtures"));
    }

    #[test]
    fn a_wrong_count_is_refused() {
        let mut f = fixture();
        f.count = 3;
        assert!(matches!(
            f.validate(),
            Err(FixtureError::CountMismatch { count: 3, pairs: 2 })
        ));
        let text = serde_json::to_string(&f).unwrap();
        assert!(matches!(
            PairFixture::from_json(&text),
            Err(FixtureError::CountMismatch { .. })
        ));
    }

    #[test]
    fn non_finite_and_inconsistent_pairs_are_refused() {
        let mut f = fixture();
        f.pairs[1].p2.x = f64::NAN;
        assert!(matches!(
            f.to_json(),
            Err(FixtureError::BadPair { index: 1, .. })
        ));
        let mut f = fixture();
        f.pairs[0].width += 1e-3;
        assert!(matches!(
            f.validate(),
            Err(FixtureError::BadPair { index: 0, .. })
        ));
        let mut f = fixture();
        f.pairs[0].phi = PI;
        assert!(matches!(
            f.validate(),
            Err(FixtureError::BadPair {
                index: 0,
                why: PairDefect::PhiOutOfRange(_)
            })
        ));
        let mut f = fixture();
        f.pairs[1] = f.pairs[0];
        let e = f.validate().unwrap_err();
        assert!(
            matches!(
                e,
                FixtureError::BadPair {
                    index: 1,
                    why: PairDefect::Duplicate
                }
            ),
            "{e}"
        );
        assert_eq!(
            e.to_string(),
            "fixture pair 1 is invalid: the same pair appears twice"
        );
        // JSON has no NaN: serde_json writes null, which the loader refuses as a type error.
        let text = fixture().to_json().unwrap().replacen("0.275", "null", 1);
        assert!(matches!(
            PairFixture::from_json(&text),
            Err(FixtureError::Json(_))
        ));
        let text = fixture()
            .to_json()
            .unwrap()
            .replace("\"count\"", "\"extra\": 1, \"count\"");
        assert!(matches!(
            PairFixture::from_json(&text),
            Err(FixtureError::Json(_))
        ));
    }
}
