//! Objects: organized connected components, like PCL's
//! `OrganizedConnectedComponentSegmentation` with a Euclidean comparator (science §1.3).
//!
//! One raster pass over the image: each valid, non-excluded pixel is compared with its left and
//! its upper neighbour, and joined to it (union-find) when the two points are at most
//! `distance_m` apart in 3D. Clusters smaller than `min_points` are dropped. The result is
//! deterministic: clusters are ordered by size (largest first), ties by first pixel in raster
//! order, and each cluster's pixels are ascending.

use crate::cloud::CloudView;

/// The clusters of a frame.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Components {
    /// Per pixel: 0 for no kept cluster, else 1 + the cluster's index in `clusters`.
    pub labels: Vec<u32>,
    /// Pixel indices of each kept cluster, ascending; largest cluster first.
    pub clusters: Vec<Vec<usize>>,
}

/// Segments the valid pixels of `cloud` not marked in `excluded` (e.g. the table inliers).
///
/// `excluded` must have one entry per pixel; missing entries count as not excluded.
pub fn connected_components(
    cloud: CloudView<'_>,
    excluded: &[bool],
    distance_m: f64,
    min_points: usize,
) -> Components {
    let mut out = Components::default();
    connected_components_in(
        &mut ComponentScratch::default(),
        cloud,
        excluded,
        distance_m,
        min_points,
        &mut out,
    );
    out
}

/// [`connected_components`]'s working buffers, kept across frames.
#[derive(Debug, Default, Clone)]
pub struct ComponentScratch {
    parent: Vec<usize>,
    live: Vec<bool>,
    group_of_root: Vec<u32>,
    /// Every group of the frame (kept clusters are moved out to the result), and spare ones.
    groups: Vec<Vec<usize>>,
}

/// [`connected_components`] into `out` (overwritten; its buffers are reused) with working
/// buffers in `scratch`: no allocation once they have grown.
pub fn connected_components_in(
    scratch: &mut ComponentScratch,
    cloud: CloudView<'_>,
    excluded: &[bool],
    distance_m: f64,
    min_points: usize,
    out: &mut Components,
) {
    let (w, n) = (cloud.width(), cloud.len());
    let pts = cloud.points();
    let usable = |i: usize| cloud.valid(i).is_some() && !excluded.get(i).copied().unwrap_or(false);
    let close = |a: usize, b: usize| {
        let (p, q) = (pts[a], pts[b]);
        let d2: f64 = (0..3)
            .map(|k| (f64::from(p[k]) - f64::from(q[k])).powi(2))
            .sum();
        d2 <= distance_m * distance_m
    };
    let ComponentScratch {
        parent,
        live,
        group_of_root,
        groups,
    } = scratch;
    parent.clear();
    parent.extend(0..n);
    let mut sets = DisjointSets { parent };
    live.clear();
    live.resize(n, false);
    for i in 0..n {
        if !usable(i) {
            continue;
        }
        live[i] = true;
        if i % w > 0 && live[i - 1] && close(i, i - 1) {
            sets.union(i, i - 1);
        }
        if i >= w && live[i - w] && close(i, i - w) {
            sets.union(i, i - w);
        }
    }
    // Group by root; roots are the smallest pixel of their set, so groups come in raster order.
    group_of_root.clear();
    group_of_root.resize(n, u32::MAX);
    // The previous result's clusters become spare groups.
    groups.append(&mut out.clusters);
    let mut used = 0usize;
    for i in (0..n).filter(|&i| live[i]) {
        let root = sets.find(i);
        if group_of_root[root] == u32::MAX {
            group_of_root[root] = used as u32;
            if used == groups.len() {
                groups.push(Vec::new());
            }
            groups[used].clear();
            used += 1;
        }
        groups[group_of_root[root] as usize].push(i);
    }
    // Stable sort: kept groups first, largest first; equal sizes keep raster order of their
    // first pixel.
    let active = &mut groups[..used];
    active.sort_by_key(|g| (g.len() < min_points, std::cmp::Reverse(g.len())));
    let kept = active.iter().take_while(|g| g.len() >= min_points).count();
    out.clusters.extend(groups.drain(..kept));
    out.labels.clear();
    out.labels.resize(n, 0);
    for (k, g) in out.clusters.iter().enumerate() {
        for &i in g {
            out.labels[i] = k as u32 + 1;
        }
    }
}

/// Union-find over pixel indices; the root of a set is always its smallest member.
struct DisjointSets<'a> {
    parent: &'a mut Vec<usize>,
}

impl DisjointSets<'_> {
    fn find(&mut self, mut i: usize) -> usize {
        while self.parent[i] != i {
            // Path halving.
            self.parent[i] = self.parent[self.parent[i]];
            i = self.parent[i];
        }
        i
    }

    fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
        self.parent[hi] = lo;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cloud::OrganizedCloud;

    /// A cloud from a character map: '.' = NaN, digits = depth (m) of a fronto-parallel patch.
    fn map(rows: &[&str]) -> OrganizedCloud {
        let w = rows[0].len();
        let pts = rows
            .iter()
            .enumerate()
            .flat_map(|(r, row)| {
                row.chars()
                    .enumerate()
                    .map(move |(c, ch)| match ch.to_digit(10) {
                        Some(z) => [c as f32 * 0.002, r as f32 * 0.002, z as f32],
                        None => [f32::NAN; 3],
                    })
            })
            .collect();
        OrganizedCloud::new(w, rows.len(), pts).unwrap()
    }

    #[test]
    fn joins_left_and_upper_neighbours_only() {
        let c = map(&["11.22", "11.22", "....2", "3.3.."]);
        let cc = connected_components(c.view(), &[], 0.01, 1);
        // {0,1,5,6}, {3,4,8,9,14}, {15}, {17}; diagonal neighbours do not connect.
        assert_eq!(
            cc.clusters,
            vec![vec![3, 4, 8, 9, 14], vec![0, 1, 5, 6], vec![15], vec![17]]
        );
        assert_eq!(cc.labels[14], 1);
        assert_eq!(cc.labels[0], 2);
        assert_eq!(cc.labels[2], 0);
    }

    #[test]
    fn a_u_shape_merges_into_one_cluster() {
        // The two arms meet only at the bottom row: the union must merge labels seen earlier.
        let c = map(&["1.1", "1.1", "111"]);
        let cc = connected_components(c.view(), &[], 0.01, 1);
        assert_eq!(cc.clusters, vec![vec![0, 2, 3, 5, 6, 7, 8]]);
    }

    #[test]
    fn depth_jumps_split_and_exclusion_and_size_filter() {
        // Depth 1 m next to 2 m: 1 m apart, not joined.
        let c = map(&["1122", "1122"]);
        let cc = connected_components(c.view(), &[], 0.01, 1);
        assert_eq!(cc.clusters.len(), 2);
        // The distance test is 3D: 2 mm pixel spacing joins at 0.002 m, not below it.
        assert_eq!(
            connected_components(c.view(), &[], 0.0021, 1)
                .clusters
                .len(),
            2
        );
        assert_eq!(
            connected_components(c.view(), &[], 0.0019, 1)
                .clusters
                .len(),
            8
        );
        // Excluding column 1 (like table inliers) splits nothing but removes its pixels.
        let excluded = [false, true, false, false, false, true, false, false];
        let cc = connected_components(c.view(), &excluded, 0.01, 1);
        assert_eq!(cc.clusters, vec![vec![2, 3, 6, 7], vec![0, 4]]);
        let cc = connected_components(c.view(), &excluded, 0.01, 3);
        assert_eq!(cc.clusters, vec![vec![2, 3, 6, 7]]);
        assert_eq!(cc.labels, vec![0, 0, 1, 1, 0, 0, 1, 1]);
    }

    #[test]
    fn empty_and_nan_clouds_have_no_clusters() {
        let c = map(&["...", "..."]);
        assert!(
            connected_components(c.view(), &[], 0.01, 1)
                .clusters
                .is_empty()
        );
        let e = OrganizedCloud::new(0, 0, vec![]).unwrap();
        assert!(
            connected_components(e.view(), &[], 0.01, 1)
                .clusters
                .is_empty()
        );
    }
}
