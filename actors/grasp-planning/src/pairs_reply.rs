//! The [`GraspPairs`] reply: a pair list on the wire, or a failure with its reason.

use temper_protocol::s0_trial::{GraspPairs, MAX_PAIRS, PairsOutcome};
use temper_protocol::{Header, Reason};

use crate::GraspPair;

/// A pair on the wire: (p₁, p₂), m.
pub fn pair_to_wire(pair: &GraspPair) -> [f64; 6] {
    [
        pair.p1.x, pair.p1.y, pair.p1.z, pair.p2.x, pair.p2.y, pair.p2.z,
    ]
}

/// `Planned` with `pairs` in order (index ρ = position), truncated at [`MAX_PAIRS`]; `total`
/// says how many there were before the cut.
pub fn planned(header: Header, pairs: &[GraspPair]) -> GraspPairs {
    let mut wire = [[0.0; 6]; MAX_PAIRS];
    let count = pairs.len().min(MAX_PAIRS);
    for (slot, pair) in wire.iter_mut().zip(&pairs[..count]) {
        *slot = pair_to_wire(pair);
    }
    GraspPairs {
        header,
        outcome: PairsOutcome::Planned as u32,
        count: count as u32,
        total: u32::try_from(pairs.len()).unwrap_or(u32::MAX),
        pairs: wire,
        reason: Reason::EMPTY,
    }
}

/// `Failed` with no pairs and `why` as the reason.
pub fn failed(header: Header, why: &str) -> GraspPairs {
    GraspPairs {
        header,
        outcome: PairsOutcome::Failed as u32,
        count: 0,
        total: 0,
        pairs: [[0.0; 6]; MAX_PAIRS],
        reason: Reason::new(why),
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::Point3;

    use super::*;
    use crate::Reference;

    fn pair(k: usize) -> GraspPair {
        let y = k as f64 * 1e-4;
        GraspPair::new(
            Point3::new(0.28, y, 0.02),
            Point3::new(0.32, y, 0.02),
            Reference::Centre,
        )
    }

    #[test]
    fn pairs_go_on_the_wire_in_order() {
        let pairs: Vec<_> = (0..3).map(pair).collect();
        let reply = planned(Header::new(7, 42), &pairs);
        assert_eq!(reply.header, Header::new(7, 42));
        assert_eq!(reply.outcome, PairsOutcome::Planned as u32);
        assert_eq!((reply.count, reply.total), (3, 3));
        assert_eq!(reply.pairs[2], [0.28, 2e-4, 0.02, 0.32, 2e-4, 0.02]);
        assert_eq!(reply.pairs[3], [0.0; 6]);
        assert!(reply.reason.is_empty());
    }

    #[test]
    fn more_than_max_pairs_are_cut_and_counted() {
        let pairs: Vec<_> = (0..MAX_PAIRS + 44).map(pair).collect();
        let reply = planned(Header::new(1, 1), &pairs);
        assert_eq!(reply.count as usize, MAX_PAIRS);
        assert_eq!(reply.total as usize, MAX_PAIRS + 44);
        assert_eq!(
            reply.pairs[MAX_PAIRS - 1],
            pair_to_wire(&pairs[MAX_PAIRS - 1])
        );
    }

    #[test]
    fn a_failure_carries_its_reason_and_no_pairs() {
        let reply = failed(Header::new(3, 9), "no fixture");
        assert_eq!(reply.outcome, PairsOutcome::Failed as u32);
        assert_eq!((reply.count, reply.total), (0, 0));
        assert_eq!(reply.reason.as_str(), "no fixture");
    }
}
