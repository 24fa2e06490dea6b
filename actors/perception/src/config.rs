//! Perception's configuration: every \[I\] value of science §1, with its default in one place.

use serde::{Deserialize, Serialize};

use crate::error::PerceptionError;

/// Pixels of the VGA frame the resolution-dependent defaults refer to (640 × 480).
pub const VGA_PIXELS: usize = 640 * 480;

/// All of perception's parameters (JSON, `deny_unknown_fields`; missing fields take defaults).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields, default)]
pub struct PerceptionConfig {
    /// The table fit (science §1.2).
    pub table: TableConfig,
    /// Object segmentation (step 3).
    pub clusters: ClusterConfig,
    /// Edge extraction (step 5).
    pub edges: EdgeConfig,
}

/// RANSAC plane fit with PCL `SACSegmentation` semantics (science §1.2).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct TableConfig {
    /// Inlier distance to the plane, m (PCL: `setDistanceThreshold(0.01)`).
    pub distance_threshold_m: f64,
    /// Most models evaluated (PCL: `setMaxIterations(50)`).
    pub max_iterations: usize,
    /// Wanted probability of drawing one outlier-free sample, for the adaptive stop.
    pub probability: f64,
    /// Seed of the sample draws (ChaCha8).
    pub seed: u64,
    /// \[I\] Fewest inliers at 640×480 (scaled by pixel count) for the plane to be the table;
    /// fewer is [`PerceptionError::NoTable`].
    pub min_table_points: usize,
}

impl Default for TableConfig {
    fn default() -> Self {
        Self {
            distance_threshold_m: 0.01,
            max_iterations: 50,
            probability: 0.99,
            seed: 12345,
            min_table_points: 10_000,
        }
    }
}

/// Organized connected components (science §1.3).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ClusterConfig {
    /// Neighbouring points at most this far apart join one cluster, m (PCL's
    /// `EuclideanClusterComparator` distance).
    pub distance_m: f64,
    /// Smallest cluster kept at 640×480, scaled by pixel count for other resolutions (PCL idiom).
    pub min_cluster_points: usize,
    /// \[I\] Drop clusters lying entirely below the table top (floor, table legs, the room
    /// seen past the table's edge): they cannot be objects on the table.
    pub drop_below_table: bool,
}

impl Default for ClusterConfig {
    fn default() -> Self {
        Self {
            distance_m: 0.01,
            min_cluster_points: 1000,
            drop_below_table: true,
        }
    }
}

/// Edge pixels of a cluster (science §1.5).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct EdgeConfig {
    /// Relative depth jump to an 8-neighbour that makes an occluding boundary
    /// (PCL `setDepthDisconThreshold(0.02)`: |Δz| > 0.02·z).
    pub depth_discontinuity: f64,
    /// Also report HIGH_CURVATURE points.
    pub high_curvature: bool,
    /// \[I\] Half size of the square pixel window for the curvature PCA (5 → 11×11).
    pub curvature_radius_px: usize,
    /// \[I\] Curvature λ₀/Σλ above which a point is HIGH_CURVATURE (range 0 … 1/3).
    pub curvature_threshold: f64,
}

impl Default for EdgeConfig {
    fn default() -> Self {
        Self {
            depth_discontinuity: 0.02,
            high_curvature: true,
            curvature_radius_px: 5,
            curvature_threshold: 0.06,
        }
    }
}

impl PerceptionConfig {
    /// Checks every value's range once, at load.
    pub fn validate(&self) -> Result<(), PerceptionError> {
        let t = &self.table;
        positive("table.distance_threshold_m", t.distance_threshold_m)?;
        check(
            "table.max_iterations",
            t.max_iterations,
            t.max_iterations >= 1,
            "at least 1",
        )?;
        let p = t.probability;
        check(
            "table.probability",
            p,
            p > 0.0 && p < 1.0,
            "strictly between 0 and 1",
        )?;
        positive("clusters.distance_m", self.clusters.distance_m)?;
        let e = &self.edges;
        positive("edges.depth_discontinuity", e.depth_discontinuity)?;
        check(
            "edges.curvature_radius_px",
            e.curvature_radius_px,
            e.curvature_radius_px >= 1,
            "at least 1",
        )?;
        let c = e.curvature_threshold;
        check(
            "edges.curvature_threshold",
            c,
            c.is_finite() && c >= 0.0,
            "finite and ≥ 0",
        )
    }
}

fn positive(field: &'static str, v: f64) -> Result<(), PerceptionError> {
    check(field, v, v.is_finite() && v > 0.0, "finite and > 0")
}

fn check(
    field: &'static str,
    v: impl ToString,
    ok: bool,
    why: &'static str,
) -> Result<(), PerceptionError> {
    if ok {
        Ok(())
    } else {
        Err(PerceptionError::InvalidConfig {
            field,
            value: v.to_string(),
            why,
        })
    }
}

/// A count given at 640×480 scaled to `pixels` (at least 1): 1000 at VGA is 250 at 320×240.
pub fn scale_to_resolution(count_at_vga: usize, pixels: usize) -> usize {
    let scaled = (count_at_vga as f64 * pixels as f64 / VGA_PIXELS as f64).round();
    (scaled as usize).max(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_spec_values_and_json_is_strict() {
        let c = PerceptionConfig::default();
        assert_eq!(
            (
                c.table.distance_threshold_m,
                c.table.max_iterations,
                c.table.probability
            ),
            (0.01, 50, 0.99)
        );
        assert_eq!(
            (
                c.table.seed,
                c.clusters.distance_m,
                c.clusters.min_cluster_points
            ),
            (12345, 0.01, 1000)
        );
        assert_eq!(c.edges.depth_discontinuity, 0.02);
        assert!(c.validate().is_ok());
        let partial: PerceptionConfig = serde_json::from_str(r#"{"table": {"seed": 7}}"#).unwrap();
        assert_eq!(partial.table.seed, 7);
        assert_eq!(partial.clusters, ClusterConfig::default());
        assert!(serde_json::from_str::<PerceptionConfig>(r#"{"table": {"sed": 7}}"#).is_err());
    }

    #[test]
    fn bad_values_are_named() {
        let mut c = PerceptionConfig::default();
        c.table.probability = 1.0;
        let msg = c.validate().unwrap_err().to_string();
        assert!(msg.contains("table.probability = 1"), "{msg}");
        let mut c = PerceptionConfig::default();
        c.clusters.distance_m = f64::NAN;
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("clusters.distance_m = NaN")
        );
    }

    #[test]
    fn counts_scale_with_pixels() {
        assert_eq!(scale_to_resolution(1000, VGA_PIXELS), 1000);
        assert_eq!(scale_to_resolution(1000, 320 * 240), 250);
        assert_eq!(scale_to_resolution(1000, 1), 1);
        assert_eq!(scale_to_resolution(10_000, 1280 * 960), 40_000);
    }
}
